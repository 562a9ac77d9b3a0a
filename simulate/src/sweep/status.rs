//! `simulate sweep status DIR`: where each run of a sweep is. Running is read from the
//! output lock of its archives, done / failed / interrupted from the final state of the
//! last archive of its chain, and, where Slurm is present, queued and running tasks from
//! `squeue`.

use super::SweepDir;
use super::task::{RunState, final_state, writer};
use std::fmt::Write;

/// Where one run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum RunStatus {
    /// Finished.
    Done,
    /// Being written now (its output lock is held), or running according to Slurm.
    Running,
    /// Its archive ends with run_failed.
    Failed,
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
}

/// The status of every run of the sweep in `dir`.
pub fn status(dir: &SweepDir) -> Result<Vec<RunRow>, super::SweepError> {
    let ids = dir.ids()?;
    let queue = super::slurm::queue(dir);
    Ok(ids
        .iter()
        .enumerate()
        .map(|(index, id)| {
            let chain = dir.chain(id);
            let slurm = queue.get(&index);
            let with_slurm = |s: String| match slurm {
                Some(q) if s.is_empty() => format!("slurm: {q}"),
                Some(q) => format!("{s}; slurm: {q}"),
                None => s,
            };
            let (status, detail) = if let Some((archive, pid)) = writer(&chain) {
                let who = pid.map_or("a PID not yet written".into(), |p| format!("PID {p}"));
                let name = archive.file_name().unwrap_or_default().to_string_lossy();
                (RunStatus::Running, format!("{name} written by {who}"))
            } else if let Some(last) = chain.last() {
                match final_state(last) {
                    Ok(RunState::Finished) => (RunStatus::Done, String::new()),
                    Ok(RunState::Failed) => (RunStatus::Failed, "ends with run_failed".into()),
                    Ok(RunState::Interrupted) => (RunStatus::Interrupted, String::new()),
                    Ok(RunState::Incomplete) => (
                        RunStatus::Interrupted,
                        "incomplete archive (its writer was killed)".into(),
                    ),
                    Err(e) => (RunStatus::Failed, format!("unreadable: {e}")),
                }
            } else {
                (RunStatus::Pending, String::new())
            };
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
        let _ = writeln!(
            out,
            "{:<6} {:<12} {:>8}  {}",
            r.id,
            r.status.name(),
            r.archives,
            r.detail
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
    out
}
