//! What an output path may not be: one of the command's own inputs (the same file by
//! device and inode, whatever the spelling: another path, a symlink, a hard link), or a
//! run's lock file (`OUT.lock`, which `simulate` holds while it writes `OUT`). Both
//! binaries check every output file against this before they open it.

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// What `simulate` appends to an output's name for its lock file. Names ending in it are
/// never outputs: writing one would replace a running writer's lock (a second writer
/// would then be let in) and be deleted when that writer ends.
pub const LOCK_SUFFIX: &str = ".lock";

/// Symbolic links followed before an output is said to be a loop (Linux's own limit).
const MAX_LINKS: usize = 40;

/// Why a path cannot be written as an output.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("output {} is the {what} {}: writing it would destroy the input; choose another output", out.display(), input.display())]
    IsInput {
        out: PathBuf,
        input: PathBuf,
        what: &'static str,
    },
    #[error("output {}{}: a name ending in `{LOCK_SUFFIX}` is the lock file of a run writing {} (replacing it would let a second writer in, and the run deletes it when it ends); choose another output", out.display(), via(out, written), locked.display())]
    IsLock {
        out: PathBuf,
        /// The file the output path leads to.
        written: PathBuf,
        /// The output whose lock it would be.
        locked: PathBuf,
    },
    #[error("output {}: cannot find the file it leads to: {source}", out.display())]
    Resolve {
        out: PathBuf,
        source: std::io::Error,
    },
}

fn via(out: &Path, written: &Path) -> String {
    if out == written {
        String::new()
    } else {
        format!(" (which leads to {})", written.display())
    }
}

/// Whether two paths name the same file (same device and inode, so also through a
/// symlink or a hard link); false if either is missing.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// The file that writing `out` would write: symbolic links of the last component
/// followed (a dangling one to where it points), the directory made canonical when it
/// exists (absolute otherwise).
pub fn written_path(out: &Path) -> std::io::Result<PathBuf> {
    let mut path = std::path::absolute(out)?;
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&path)?;
                let dir = path.parent().unwrap_or(Path::new("/"));
                path = dir.join(target);
            }
            _ => {
                let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else {
                    return Ok(path);
                };
                return Ok(match std::fs::canonicalize(dir) {
                    Ok(dir) => dir.join(name),
                    Err(_) => path.clone(),
                });
            }
        }
    }
    Err(std::io::Error::other(format!(
        "more than {MAX_LINKS} symbolic links in a row"
    )))
}

/// The output a lock file `path` belongs to (`a.mcap` for `a.mcap.lock`), if its name
/// is one.
pub fn locked_by(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?.to_str()?;
    let stem = name.strip_suffix(LOCK_SUFFIX)?;
    (!stem.is_empty()).then(|| path.with_file_name(stem))
}

/// Checks that `out` may be written by a command reading `inputs` (`what` says what they
/// are: "archive", "scene file"): it is none of them, by device and inode, and neither
/// it nor the file it leads to is named like a lock file. Returns the file it leads to.
pub fn check_output<'a>(
    out: &Path,
    inputs: impl IntoIterator<Item = &'a Path>,
    what: &'static str,
) -> Result<PathBuf, OutputError> {
    if let Some(input) = inputs.into_iter().find(|i| same_file(out, i)) {
        return Err(OutputError::IsInput {
            out: out.to_owned(),
            input: input.to_owned(),
            what,
        });
    }
    let written = written_path(out).map_err(|source| OutputError::Resolve {
        out: out.to_owned(),
        source,
    })?;
    if let Some(locked) = locked_by(out).or_else(|| locked_by(&written)) {
        return Err(OutputError::IsLock {
            out: out.to_owned(),
            written,
            locked,
        });
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::symlink;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("vlayer-cli-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn an_input_under_any_spelling_is_refused() {
        let dir = scratch("input");
        let input = dir.join("a.mcap");
        std::fs::write(&input, "archive").unwrap();
        symlink(&input, dir.join("a.view.mcap")).unwrap();
        std::fs::hard_link(&input, dir.join("hard.parquet")).unwrap();
        for out in [
            input.clone(),
            dir.join(".").join("a.mcap"),
            dir.join("a.view.mcap"),
            dir.join("hard.parquet"),
        ] {
            let err = check_output(&out, [input.as_path()], "archive").unwrap_err();
            assert!(matches!(err, OutputError::IsInput { .. }), "{err}");
            assert!(err.to_string().contains("is the archive"), "{err}");
        }
        assert_eq!(
            check_output(&dir.join("b.parquet"), [input.as_path()], "archive").unwrap(),
            std::fs::canonicalize(&dir).unwrap().join("b.parquet")
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_lock_file_name_is_refused_also_behind_a_link() {
        let dir = scratch("lock");
        let err = check_output(&dir.join("a.mcap.lock"), [], "archive").unwrap_err();
        assert!(
            matches!(&err, OutputError::IsLock { locked, .. } if locked.ends_with("a.mcap")),
            "{err}"
        );
        symlink("b.mcap.lock", dir.join("innocent.mcap")).unwrap();
        let err = check_output(&dir.join("innocent.mcap"), [], "archive").unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("leads to") && text.contains("b.mcap"),
            "{text}"
        );
        // A file called only `.lock` is no run's lock.
        assert!(check_output(&dir.join(".lock"), [], "archive").is_ok());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn the_written_path_follows_links_to_where_they_point() {
        let dir = scratch("links");
        let real = std::fs::canonicalize(&dir).unwrap();
        // A dangling link: the file it would create.
        symlink("target.mcap", dir.join("link.mcap")).unwrap();
        assert_eq!(
            written_path(&dir.join("link.mcap")).unwrap(),
            real.join("target.mcap")
        );
        // A chain of two, the second absolute.
        symlink(real.join("link.mcap"), dir.join("link2.mcap")).unwrap();
        assert_eq!(
            written_path(&dir.join("link2.mcap")).unwrap(),
            real.join("target.mcap")
        );
        symlink("loop", dir.join("loop")).unwrap();
        assert!(written_path(&dir.join("loop")).is_err());
        std::fs::remove_dir_all(dir).unwrap();
    }
}
