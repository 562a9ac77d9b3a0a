//! One run of a sweep, idempotently: `simulate sweep-task DIR ID` (what each Slurm array
//! task and each local worker executes) finds out from the run's chain of archives what
//! is left to do: nothing (finished), a fresh run, or a resume from the last checkpoint
//! into the next archive of the chain.
//!
//! A trailing archive that holds no complete checkpoint (its writer was killed within
//! the first checkpoint interval) is removed first: everything in it is written again by
//! the run that replaces it.
//!
//! Before that, every archive of the chain is checked for damage
//! (`schemas::sweep_dir::check_chain`). A damaged archive is never counted as done and
//! never deleted: it is renamed `<name>.damaged` (the archives after it in the chain,
//! which were resumed from it, `<name>.superseded`), and the run goes on from the last
//! checkpoint of the archive before it, or from the start. A finished run comes out the
//! same either way, since a resumed chain carries the messages of an uninterrupted run.

use super::SweepDir;
use crate::lock::LockState;
use schemas::sweep_dir::{ChainCheck, check_chain};
use schemas::{ArchiveReader, Message, ReadError};
use std::path::{Path, PathBuf};

/// How the run written to one archive ended (the shared interface's final state).
pub use schemas::RunState;

#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// The run is finished; nothing to do.
    Done { archive: PathBuf },
    /// No usable archive yet: run the scene into `out`.
    Fresh { scene: PathBuf, out: PathBuf },
    /// Resume from the last checkpoint of `from` into `out`.
    Resume { from: PathBuf, out: PathBuf },
}

#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    #[error("sweep {}: {reason}", dir.display())]
    BadId {
        dir: PathBuf,
        reason: schemas::sweep_dir::IdError,
    },
    #[error("sweep {}: no run {id} (no {})", dir.display(), scene.display())]
    NoRun {
        dir: PathBuf,
        id: String,
        scene: PathBuf,
    },
    #[error("run {id}: {} is being written by PID {}", archive.display(), pid.map_or("?".into(), |p| p.to_string()))]
    Running {
        id: String,
        archive: PathBuf,
        pid: Option<u32>,
    },
    #[error("run {id} failed earlier (its archive {} ends with run_failed); pass --retry-failed to resume it from its last checkpoint", archive.display())]
    Failed { id: String, archive: PathBuf },
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error("cannot remove {}: {source}", path.display())]
    Remove {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("run {id}: cannot set the damaged archive {} aside as {}: {source}", from.display(), to.display())]
    SetAside {
        id: String,
        from: PathBuf,
        to: PathBuf,
        source: std::io::Error,
    },
}

/// An archive that [`prepare`] renamed because it (or an archive before it in the
/// chain) is damaged.
#[derive(Debug, Clone, PartialEq)]
pub struct SetAside {
    pub from: PathBuf,
    pub to: PathBuf,
    /// Why: the damage found, or that it was resumed from a damaged archive.
    pub reason: String,
}

/// Suffixes of the names [`prepare`] gives to archives it sets aside.
pub const SET_ASIDE_SUFFIXES: [&str; 2] = [".damaged", ".superseded"];

/// The names of the files in run `id`'s directory that were set aside (sorted).
pub fn set_aside_files(dir: &SweepDir, id: &str) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir.run_dir(id))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| {
            SET_ASIDE_SUFFIXES
                .iter()
                .any(|s| n.contains(&format!(".mcap{s}")))
        })
        .collect();
    names.sort();
    names
}

/// `path` with `suffix` appended, or with `suffix.1`, `suffix.2`, … if that exists: a
/// name no file has, so nothing is overwritten.
fn free_name(path: &Path, suffix: &str) -> PathBuf {
    let base = path.as_os_str().to_owned();
    (0..)
        .map(|k| {
            let mut name = base.clone();
            name.push(suffix);
            if k > 0 {
                name.push(format!(".{k}"));
            }
            PathBuf::from(name)
        })
        .find(|p| !p.exists() && std::fs::symlink_metadata(p).is_err())
        .expect("some name is free")
}

/// The final state of one archive.
pub fn final_state(path: &Path) -> Result<RunState, ReadError> {
    ArchiveReader::open(path)?.final_state()
}

/// Whether an archive holds at least one complete checkpoint.
fn has_checkpoint(path: &Path) -> Result<bool, ReadError> {
    for m in ArchiveReader::open(path)?.messages()? {
        match m {
            Ok(Message::Checkpoint(_)) => return Ok(true),
            Ok(_) => {}
            Err(ReadError::Truncated { .. }) => return Ok(false),
            Err(e) => return Err(e),
        }
    }
    Ok(false)
}

/// The archive of the chain being written now, if any.
pub fn writer(chain: &[PathBuf]) -> Option<(PathBuf, Option<u32>)> {
    chain.iter().find_map(|p| match crate::lock::probe(p) {
        LockState::HeldBy(pid) => Some((p.clone(), pid)),
        LockState::Free => None,
    })
}

/// Decides what run `id` of sweep `dir` needs, as [`prepare`] does (which see), without
/// the list of the archives set aside.
pub fn plan(dir: &SweepDir, id: &str, retry_failed: bool) -> Result<Action, TaskError> {
    prepare(dir, id, retry_failed).map(|(action, _)| action)
}

/// Decides what run `id` of sweep `dir` needs: sets aside a damaged archive and those
/// after it, then removes a trailing archive without a checkpoint (see the module's
/// doc). A failed run is resumed only with `retry_failed`. Returns the action and the
/// archives set aside.
pub fn prepare(
    dir: &SweepDir,
    id: &str,
    retry_failed: bool,
) -> Result<(Action, Vec<SetAside>), TaskError> {
    // Before any path is made of it: `../../x` would lead outside the sweep.
    schemas::sweep_dir::check_id(id).map_err(|reason| TaskError::BadId {
        dir: dir.root.clone(),
        reason,
    })?;
    let scene = dir.scene(id);
    if !scene.is_file() {
        return Err(TaskError::NoRun {
            dir: dir.root.clone(),
            id: id.into(),
            scene,
        });
    }
    let mut chain = dir.chain(id);
    if let Some((archive, pid)) = writer(&chain) {
        return Err(TaskError::Running {
            id: id.into(),
            archive,
            pid,
        });
    }
    let mut set_aside = Vec::new();
    // The state of the last archive, while the chain is as checked.
    let mut known = match check_chain(&chain)? {
        ChainCheck::Empty => None,
        ChainCheck::Intact(state) => Some(state),
        ChainCheck::Damaged {
            index,
            archive,
            error,
        } => {
            let damaged = archive.file_name().unwrap_or_default().to_string_lossy();
            for (k, from) in chain.drain(index..).enumerate() {
                let (suffix, reason) = if k == 0 {
                    (".damaged", error.to_string())
                } else {
                    (".superseded", format!("resumed from the damaged {damaged}"))
                };
                let to = free_name(&from, suffix);
                std::fs::rename(&from, &to).map_err(|source| TaskError::SetAside {
                    id: id.into(),
                    from: from.clone(),
                    to: to.clone(),
                    source,
                })?;
                set_aside.push(SetAside { from, to, reason });
            }
            None
        }
    };
    while let Some(last) = chain.last() {
        if has_checkpoint(last)? {
            break;
        }
        std::fs::remove_file(last).map_err(|source| TaskError::Remove {
            path: last.clone(),
            source,
        })?;
        chain.pop();
        known = None;
    }
    let Some(last) = chain.last().cloned() else {
        return Ok((
            Action::Fresh {
                scene,
                out: dir.archive(id, 0),
            },
            set_aside,
        ));
    };
    let next = dir.archive(id, chain.len());
    let state = match known {
        Some(state) => state,
        None => final_state(&last)?,
    };
    let action = match state {
        RunState::Finished => Action::Done { archive: last },
        RunState::Failed if !retry_failed => {
            return Err(TaskError::Failed {
                id: id.into(),
                archive: last,
            });
        }
        RunState::Failed | RunState::Interrupted | RunState::Incomplete => Action::Resume {
            from: last,
            out: next,
        },
    };
    Ok((action, set_aside))
}
