//! The layout of a sweep directory, which `simulate sweep` writes and `simulate sweep
//! status` and `analyze sweep` read: where each run's scene and chain of archives are,
//! and the manifest of swept values.
//!
//! ```text
//! DIR/sweep.toml              copy of the sweep file it was expanded from
//! DIR/manifest.csv            id, then every swept key (one row per run)
//! DIR/runs/<id>/scene.toml    the run's resolved scene (overrides applied)
//! DIR/runs/<id>/run.mcap      its archive; a resumed run continues into run-1.mcap,
//!                             run-2.mcap, …: the chain, read in that order
//! DIR/runs/<id>/log.txt       what the local backend's run printed
//! DIR/sweep.sbatch            the Slurm backend's job-array script
//! DIR/logs/                   Slurm's per-task output
//! ```

use std::path::{Path, PathBuf};

use crate::read::{ArchiveReader, ReadError};
use crate::state::RunState;

/// Why a sweep directory's manifest could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SweepDirError {
    #[error("cannot read sweep manifest {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: is not a sweep manifest (its first column must be `id`)")]
    NotManifest { path: String },
    #[error("{path}: line {row}: {reason}")]
    BadId {
        path: String,
        /// 1-based line of the manifest.
        row: usize,
        reason: IdError,
    },
}

/// Why a text is not a run id: ids are names of a directory under `runs/`, never paths.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdError {
    #[error(
        "run id {id:?} is not a name: {why}; a run id is 1 to {MAX_ID_LEN} of the characters A-Z a-z 0-9 . _ - and does not begin with `.` (`simulate sweep` writes 0000, 0001, …)"
    )]
    NotAName { id: String, why: &'static str },
    #[error("run id {id:?} is given twice; every row of a manifest is its own run")]
    Repeated { id: String },
}

/// Longest run id.
pub const MAX_ID_LEN: usize = 64;

/// Checks that `id` is a run id: a single path component of a documented character set,
/// so `runs/<id>` and anything made of it stays inside its directory (no `/`, no `..`,
/// no hidden or empty name, no control characters).
pub fn check_id(id: &str) -> Result<(), IdError> {
    let why = if id.is_empty() {
        Some("it is empty")
    } else if id.len() > MAX_ID_LEN {
        Some("it is too long")
    } else if id.contains(['/', '\\']) {
        Some("it holds a path separator")
    } else if id.starts_with('.') {
        Some("it begins with `.` (`..` would leave the directory)")
    } else if !id
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
    {
        Some("it holds a character outside the allowed set")
    } else {
        None
    };
    match why {
        Some(why) => Err(IdError::NotAName {
            id: id.to_owned(),
            why,
        }),
        None => Ok(()),
    }
}

/// The file name of the manifest in a sweep directory.
pub const MANIFEST: &str = "manifest.csv";

/// A sweep directory.
#[derive(Debug, Clone)]
pub struct SweepDir {
    pub root: PathBuf,
}

impl SweepDir {
    pub fn new(root: impl Into<PathBuf>) -> Self {
        SweepDir { root: root.into() }
    }

    pub fn manifest(&self) -> PathBuf {
        self.root.join(MANIFEST)
    }

    pub fn run_dir(&self, id: &str) -> PathBuf {
        self.root.join("runs").join(id)
    }

    pub fn scene(&self, id: &str) -> PathBuf {
        self.run_dir(id).join("scene.toml")
    }

    /// The `k`-th archive of run `id`'s chain: `run.mcap`, then `run-k.mcap`.
    pub fn archive(&self, id: &str, k: usize) -> PathBuf {
        let name = if k == 0 {
            "run.mcap".to_string()
        } else {
            format!("run-{k}.mcap")
        };
        self.run_dir(id).join(name)
    }

    /// The archives of run `id` that exist, in chain order.
    pub fn chain(&self, id: &str) -> Vec<PathBuf> {
        (0..)
            .map(|k| self.archive(id, k))
            .take_while(|p| p.exists())
            .collect()
    }

    /// The run ids of the manifest, in order.
    pub fn ids(&self) -> Result<Vec<String>, SweepDirError> {
        Ok(self
            .read_manifest()?
            .1
            .into_iter()
            .map(|r| r[0].clone())
            .collect())
    }

    /// The manifest's header and rows (each row starts with the run id).
    pub fn read_manifest(&self) -> Result<(Vec<String>, Vec<Vec<String>>), SweepDirError> {
        let path = self.manifest();
        let text = std::fs::read_to_string(&path).map_err(|source| SweepDirError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut lines = text.lines().map(csv_fields);
        let header = lines.next().unwrap_or_default();
        if header.first().map(String::as_str) != Some("id") {
            return Err(SweepDirError::NotManifest {
                path: path.display().to_string(),
            });
        }
        let rows: Vec<Vec<String>> = lines.filter(|r| !r.is_empty()).collect();
        let mut seen = std::collections::BTreeSet::new();
        for (i, row) in rows.iter().enumerate() {
            let id = &row[0];
            let bad = |reason| SweepDirError::BadId {
                path: path.display().to_string(),
                row: i + 2,
                reason,
            };
            check_id(id).map_err(bad)?;
            if !seen.insert(id.as_str()) {
                return Err(bad(IdError::Repeated { id: id.clone() }));
            }
        }
        Ok((header, rows))
    }
}

/// What a check of a run's chain of archives found (see [`check_chain`]).
#[derive(Debug)]
pub enum ChainCheck {
    /// No archive yet.
    Empty,
    /// Every archive of the chain reads without damage; the state of the last one.
    Intact(RunState),
    /// Archive `index` of the chain (`archive`) is damaged, or is not an archive at
    /// all; the archives before it are intact.
    Damaged {
        index: usize,
        archive: PathBuf,
        error: ReadError,
    },
}

/// Checks every archive of a chain with [`ArchiveReader::verified_state`], in chain
/// order, up to the first damaged one. Finding damage is not an error (it is
/// [`ChainCheck::Damaged`]); failing to open or read a file is.
///
/// It costs one pass over each archive (every chunk decompressed and CRC-checked,
/// only the protocol events decoded). Do not run it on an archive being written: its
/// open chunk reads as a truncation, which is not damage, but the file changes under
/// the check.
pub fn check_chain(chain: &[PathBuf]) -> Result<ChainCheck, ReadError> {
    let mut state = None;
    for (index, archive) in chain.iter().enumerate() {
        match ArchiveReader::open(archive).and_then(|r| r.verified_state()) {
            Ok(s) => state = Some(s),
            Err(error) if error.is_damage() => {
                return Ok(ChainCheck::Damaged {
                    index,
                    archive: archive.clone(),
                    error,
                });
            }
            Err(error) => return Err(error),
        }
    }
    Ok(state.map_or(ChainCheck::Empty, ChainCheck::Intact))
}

/// A reading error about `archive` in at most `max` characters, for a table: the
/// file's path (which the table names already) is left out of the message and the
/// rest is cut with `…`.
pub fn brief_reason(error: &ReadError, archive: &Path, max: usize) -> String {
    let path = archive.display().to_string();
    let text = error.to_string();
    let text = text
        .replace(&format!("{path}: "), "")
        .replace(&format!("{path} "), "")
        .replace(&path, "the file");
    let text = text.trim();
    if text.chars().count() <= max {
        text.to_string()
    } else {
        let cut: String = text.chars().take(max.saturating_sub(1)).collect();
        format!("{}…", cut.trim_end())
    }
}

/// One CSV field: quoted (with `"` doubled) when it holds a comma, a quote or a newline.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Splits one CSV line (fields quoted as [`csv_field`] writes them).
pub fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(std::mem::take(&mut field)),
            (c, _) => field.push(c),
        }
    }
    if !line.is_empty() {
        fields.push(field);
    }
    fields
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_id_is_a_name_never_a_path() {
        for good in ["0000", "0017", "run-a_b.2", "a..b"] {
            assert_eq!(check_id(good), Ok(()), "{good}");
        }
        for bad in [
            "",
            ".",
            "..",
            "../../escape-run",
            "a/b",
            "/abs",
            "a\\b",
            ".hidden",
            "a b",
            "x\ntouch",
            "é",
            &"9".repeat(MAX_ID_LEN + 1),
        ] {
            assert!(check_id(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn a_manifest_with_a_traversing_or_repeated_id_is_refused() {
        let root = std::env::temp_dir().join(format!("vlayer-sweepdir-{}", std::process::id()));
        std::fs::create_dir_all(&root).unwrap();
        let dir = SweepDir::new(&root);
        std::fs::write(dir.manifest(), "id,x\n0000,1\n../../escape-run,2\n").unwrap();
        let err = dir.read_manifest().unwrap_err().to_string();
        assert!(
            err.contains("line 3") && err.contains("escape-run"),
            "{err}"
        );
        std::fs::write(dir.manifest(), "id,x\n0000,1\n0000,2\n").unwrap();
        let err = dir.read_manifest().unwrap_err().to_string();
        assert!(err.contains("given twice"), "{err}");
        std::fs::write(dir.manifest(), "id,x\n0000,1\n0001,2\n").unwrap();
        assert_eq!(dir.ids().unwrap(), ["0000", "0001"]);
        std::fs::remove_dir_all(root).unwrap();
    }

    #[test]
    fn csv_fields_round_trip() {
        for row in [
            vec!["id", "a.b", "x"],
            vec!["0001", "with, comma", "\"quoted\""],
        ] {
            let line = row
                .iter()
                .map(|f| csv_field(f))
                .collect::<Vec<_>>()
                .join(",");
            assert_eq!(csv_fields(&line), row);
        }
    }
}
