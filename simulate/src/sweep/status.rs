//! `simulate sweep status DIR`: where each run of a sweep is. Running is read from the
//! output lock of its archives; done / failed / interrupted from the final state of the
//! last archive of its chain, after every archive of the chain has been checked for
//! damage (`schemas::sweep_dir::check_chain`: the CRC of every chunk, of the data and
//! of the summary section; a damaged archive makes the run `damaged`, never `done`);
//! and, where Slurm is present, queued and running tasks from `squeue`. How far each
//! run has come is its chain's last message time against the longest its scene's
//! protocol can take.

use super::SweepDir;
use super::task::{RunState, set_aside_files, writer};
use rayon::prelude::*;
use schemas::sweep_dir::{ChainCheck, brief_reason, check_chain};
use std::fmt::Write;

/// Longest reason for a damaged archive in the status table, characters.
pub const REASON_CHARS: usize = 90;

/// Where one run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum RunStatus {
    /// Finished.
    Done,
    /// Being written now (its output lock is held), or running according to Slurm.
    Running,
    /// Its archive ends with run_failed (or cannot be read at all).
    Failed,
    /// An archive of its chain is damaged (a CRC fails, a record does not parse) or is
    /// not an archive; re-running the sweep sets it aside and runs it again from the
    /// archive before it.
    Damaged,
    /// Stopped before finishing (a signal, `--stop-after`, or a killed writer: the
    /// archive is incomplete); resumable.
    Interrupted,
    /// Not started (possibly queued in Slurm).
    Pending,
}

impl RunStatus {
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Done => "done",
            RunStatus::Running => "running",
            RunStatus::Failed => "failed",
            RunStatus::Damaged => "damaged",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Pending => "pending",
        }
    }
}

/// One row of the status table.
#[derive(Debug, Clone)]
pub struct RunRow {
    pub id: String,
    pub status: RunStatus,
    /// Archives in its chain.
    pub archives: usize,
    /// Detail: the writer's PID, the Slurm state, an incomplete archive, a read error.
    pub detail: String,
    /// The state of its Slurm array task, while Slurm knows it (`PENDING`, `RUNNING`).
    pub slurm: Option<String>,
    /// Simulated time its chain has reached, s (the last message's time; none for a
    /// pending run or an archive without a complete chunk).
    pub time: Option<f64>,
    /// The longest its protocol can take, s (none if its scene cannot be read).
    pub budget: Option<f64>,
}

impl RunRow {
    /// The share of its protocol's longest duration done: 1 once done.
    pub fn fraction(&self) -> Option<f64> {
        match (self.status, self.budget) {
            (RunStatus::Done, _) => Some(1.0),
            (RunStatus::Pending, _) => Some(0.0),
            (_, Some(b)) if b > 0.0 => Some((self.time.unwrap_or(0.0) / b).clamp(0.0, 1.0)),
            _ => None,
        }
    }
}

/// The last message time of an archive, s, read by a scan (a file being written has no
/// summary section yet); `None` if it holds no complete chunk or cannot be read.
fn last_time(archive: &std::path::Path) -> Option<f64> {
    let summary = schemas::ArchiveReader::open(archive).ok()?.summary().ok()?;
    summary.time_span().map(|(_, end)| end)
}

/// The status of every run of the sweep in `dir`.
pub fn status(dir: &SweepDir) -> Result<Vec<RunRow>, super::SweepError> {
    let ids = dir.ids()?;
    let queue = super::slurm::queue(dir);
    // Runs are checked in parallel (each check reads its chain once); the rows keep
    // the manifest's order.
    Ok(ids
        .par_iter()
        .enumerate()
        .map(|(index, id)| {
            let chain = dir.chain(id);
            let slurm = queue.get(&index);
            let with_slurm = |s: String| match slurm {
                Some(q) if s.is_empty() => format!("slurm: {q}"),
                Some(q) => format!("{s}; slurm: {q}"),
                None => s,
            };
            let mut time = None;
            let (status, detail) = if let Some((archive, pid)) = writer(&chain) {
                let who = pid.map_or("a PID not yet written".into(), |p| format!("PID {p}"));
                let name = archive.file_name().unwrap_or_default().to_string_lossy();
                // An archive just started holds no chunk yet: its predecessor's end.
                time = chain
                    .iter()
                    .rev()
                    .skip_while(|p| **p != archive)
                    .find_map(|p| last_time(p));
                (RunStatus::Running, format!("{name} written by {who}"))
            } else {
                match check_chain(&chain) {
                    Ok(ChainCheck::Empty) => (RunStatus::Pending, String::new()),
                    Ok(ChainCheck::Intact(RunState::Finished)) => {
                        let aside = set_aside_files(dir, id);
                        let detail = if aside.is_empty() {
                            String::new()
                        } else {
                            format!("kept aside: {}", aside.join(", "))
                        };
                        (RunStatus::Done, detail)
                    }
                    Ok(ChainCheck::Intact(RunState::Failed)) => {
                        (RunStatus::Failed, "ends with run_failed".into())
                    }
                    Ok(ChainCheck::Intact(RunState::Interrupted)) => {
                        (RunStatus::Interrupted, String::new())
                    }
                    Ok(ChainCheck::Intact(RunState::Incomplete)) => (
                        RunStatus::Interrupted,
                        "incomplete archive (its writer was killed)".into(),
                    ),
                    Ok(ChainCheck::Damaged {
                        index,
                        archive,
                        error,
                    }) => {
                        // What survives is the chain before the damaged archive.
                        time = chain[..index].iter().rev().find_map(|p| last_time(p));
                        let name = archive.file_name().unwrap_or_default().to_string_lossy();
                        (
                            RunStatus::Damaged,
                            format!(
                                "{name}: {}; `simulate sweep` keeps it as {name}.damaged and runs it again",
                                brief_reason(&error, &archive, REASON_CHARS)
                            ),
                        )
                    }
                    Err(e) => (RunStatus::Failed, format!("unreadable: {e}")),
                }
            };
            if matches!(status, RunStatus::Failed | RunStatus::Interrupted) {
                time = chain.iter().rev().find_map(|p| last_time(p));
            }
            // Slurm knows a task is running before its run takes the lock.
            let status = match slurm.map(String::as_str) {
                Some("RUNNING" | "COMPLETING" | "CONFIGURING") if status != RunStatus::Done => {
                    RunStatus::Running
                }
                _ => status,
            };
            RunRow {
                id: id.clone(),
                status,
                archives: chain.len(),
                detail: with_slurm(detail),
                slurm: slurm.cloned(),
                time,
                budget: crate::scene::Scene::from_file(&dir.scene(id))
                    .ok()
                    .map(|(scene, _)| scene.protocol.max_duration()),
            }
        })
        .collect())
}

/// The table `sweep status` prints, with a count per status.
pub fn report(rows: &[RunRow]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<6} {:<12} {:>8}  detail",
        "run", "status", "archives"
    );
    for r in rows {
        // How far a started, unfinished run has come.
        let reached = match (r.status, r.time, r.budget, r.fraction()) {
            (
                RunStatus::Running
                | RunStatus::Interrupted
                | RunStatus::Failed
                | RunStatus::Damaged,
                t,
                Some(b),
                Some(f),
            ) => {
                format!(
                    "t = {:.3} s of ≤ {b:.3} s ({:.0} %)",
                    t.unwrap_or(0.0),
                    100.0 * f
                )
            }
            _ => String::new(),
        };
        let detail = match (reached.is_empty(), r.detail.is_empty()) {
            (true, _) => r.detail.clone(),
            (false, true) => reached,
            (false, false) => format!("{reached}; {}", r.detail),
        };
        let _ = writeln!(
            out,
            "{:<6} {:<12} {:>8}  {}",
            r.id,
            r.status.name(),
            r.archives,
            detail
        );
    }
    let mut counts = std::collections::BTreeMap::new();
    for r in rows {
        *counts.entry(r.status).or_insert(0usize) += 1;
    }
    let summary: Vec<String> = counts
        .iter()
        .map(|(s, n)| format!("{n} {}", s.name()))
        .collect();
    let _ = writeln!(out, "{} runs: {}", rows.len(), summary.join(", "));
    let _ = writeln!(out, "{}", total(rows));
    out
}

/// The sweep's simulated time done against the longest all its runs can take (a run
/// that is done counts in full: its protocol may have ended early).
fn total(rows: &[RunRow]) -> String {
    let (mut done, mut budget, mut unknown) = (0.0, 0.0, 0);
    for r in rows {
        match (r.budget, r.fraction()) {
            (Some(b), Some(f)) => {
                done += f * b;
                budget += b;
            }
            _ => unknown += 1,
        }
    }
    let share = if budget > 0.0 {
        100.0 * done / budget
    } else {
        0.0
    };
    let mut line = format!(
        "simulated: {done:.3} s of ≤ {budget:.3} s ({share:.0} %; a run that is done counts in full)"
    );
    if unknown > 0 {
        let _ = write!(line, "; {unknown} run(s) left out (scene unreadable)");
    }
    line
}
