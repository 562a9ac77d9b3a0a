//! One run of a sweep, idempotently: `simulate sweep-task DIR ID` (what each Slurm array
//! task and each local worker executes) finds out from the run's chain of archives what
//! is left to do: nothing (finished), a fresh run, or a resume from the last checkpoint
//! into the next archive of the chain.
//!
//! A trailing archive that holds no complete checkpoint (its writer was killed within
//! the first checkpoint interval) is removed first: everything in it is written again by
//! the run that replaces it.

use super::SweepDir;
use crate::lock::LockState;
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

/// Decides what run `id` of sweep `dir` needs (removing a trailing archive without a
/// checkpoint, see the module's doc). A failed run is resumed only with `retry_failed`.
pub fn plan(dir: &SweepDir, id: &str, retry_failed: bool) -> Result<Action, TaskError> {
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
    while let Some(last) = chain.last() {
        if has_checkpoint(last)? {
            break;
        }
        std::fs::remove_file(last).map_err(|source| TaskError::Remove {
            path: last.clone(),
            source,
        })?;
        chain.pop();
    }
    let Some(last) = chain.last().cloned() else {
        return Ok(Action::Fresh {
            scene,
            out: dir.archive(id, 0),
        });
    };
    let next = dir.archive(id, chain.len());
    match final_state(&last)? {
        RunState::Finished => Ok(Action::Done { archive: last }),
        RunState::Failed if !retry_failed => Err(TaskError::Failed {
            id: id.into(),
            archive: last,
        }),
        RunState::Failed | RunState::Interrupted | RunState::Incomplete => Ok(Action::Resume {
            from: last,
            out: next,
        }),
    }
}
