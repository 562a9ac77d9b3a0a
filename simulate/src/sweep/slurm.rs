//! `--backend slurm`: writes `DIR/sweep.sbatch`, a job array with one task per run not
//! yet finished, and (with `--submit`) submits it with `sbatch`.
//!
//! Each task `exec`s `simulate sweep-task DIR ID`, so the batch shell *is* `simulate` and
//! the warning signal Slurm sends it before the time limit (`--signal=B:TERM@SECONDS`)
//! reaches it: the run checkpoints at its next drive-period end, finishes its archive
//! with a run_interrupted event and exits 143, which Slurm records as a failed task. The
//! task is idempotent (it resumes from its last checkpoint), so the job is `--requeue`able
//! and re-submitting the sweep after a maintenance window continues where it stopped.

use super::SweepDir;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Resources and options of the array job; from the sweep file's `[slurm]` table,
/// overridden by command-line flags.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlurmOptions {
    pub partition: Option<String>,
    /// Time limit per task, in any form sbatch accepts (`02:00:00`, `1-00:00:00`).
    pub time: Option<String>,
    pub cpus_per_task: Option<usize>,
    pub mem: Option<String>,
    pub account: Option<String>,
    /// Most tasks running at once (`--array=…%N`).
    pub throttle: Option<usize>,
    /// Seconds before the time limit at which Slurm sends SIGTERM (default 120).
    pub signal_seconds: Option<u32>,
    /// Shell lines run before the task (`module load …`).
    pub setup: Vec<String>,
    /// Extra `#SBATCH` options, verbatim (`--qos=long`).
    pub extra: Vec<String>,
}

/// Seconds of warning before the time limit by default: enough for a run to reach its
/// next drive-period end and write a checkpoint.
pub const DEFAULT_SIGNAL_SECONDS: u32 = 120;

#[derive(Debug, thiserror::Error)]
#[error("sweep file {path}: [slurm] {key}: {message}")]
pub struct SlurmTableError {
    pub path: String,
    pub key: String,
    pub message: String,
}

impl SlurmOptions {
    /// Reads the `[slurm]` table of the sweep file `path`.
    pub fn from_table(t: &toml_edit::Table, path: &Path) -> Result<Self, SlurmTableError> {
        let err = |key: &str, message: &str| SlurmTableError {
            path: path.display().to_string(),
            key: key.into(),
            message: message.into(),
        };
        let mut o = SlurmOptions::default();
        for (key, item) in t.iter() {
            let text = || {
                item.as_str()
                    .map(str::to_string)
                    .ok_or_else(|| err(key, "must be a string"))
            };
            let count = || {
                item.as_integer()
                    .filter(|n| *n >= 1)
                    .map(|n| n as usize)
                    .ok_or_else(|| err(key, "must be a whole number ≥ 1"))
            };
            let lines = || {
                item.as_array()
                    .and_then(|a| {
                        a.iter()
                            .map(|v| v.as_str().map(str::to_string))
                            .collect::<Option<Vec<_>>>()
                    })
                    .ok_or_else(|| err(key, "must be a list of strings"))
            };
            match key {
                "partition" => o.partition = Some(text()?),
                "time" => o.time = Some(text()?),
                "mem" => o.mem = Some(text()?),
                "account" => o.account = Some(text()?),
                "cpus_per_task" => o.cpus_per_task = Some(count()?),
                "throttle" => o.throttle = Some(count()?),
                "signal_seconds" => o.signal_seconds = Some(count()? as u32),
                "setup" => o.setup = lines()?,
                "extra" => o.extra = lines()?,
                _ => {
                    return Err(err(
                        key,
                        "unknown key; allowed: partition, time, cpus_per_task, mem, account, throttle, signal_seconds, setup, extra",
                    ));
                }
            }
        }
        Ok(o)
    }

    /// These options with every option set in `flags` taken from there.
    pub fn overridden_by(mut self, flags: SlurmOptions) -> Self {
        macro_rules! take {
            ($($f:ident),*) => { $( if flags.$f.is_some() { self.$f = flags.$f; } )* };
        }
        take!(
            partition,
            time,
            cpus_per_task,
            mem,
            account,
            throttle,
            signal_seconds
        );
        self.setup.extend(flags.setup);
        self.extra.extend(flags.extra);
        self
    }
}

/// `--array` indices in ranges, `0-3,7,9-12`.
pub fn array_spec(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            indices[i].to_string()
        } else {
            format!("{}-{}", indices[i], indices[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

/// Single-quotes a path for the shell.
fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

/// The job-array script for the runs of `indices` (run ids are the indices,
/// zero-padded as [`super::spec::run_id`] makes them).
pub fn script(dir: &SweepDir, exe: &Path, indices: &[usize], o: &SlurmOptions) -> String {
    let root = std::path::absolute(&dir.root).unwrap_or_else(|_| dir.root.clone());
    let name = root
        .file_name()
        .map_or("sweep".into(), |n| n.to_string_lossy().into_owned());
    let cpus = o.cpus_per_task.unwrap_or(1);
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(
        s,
        "# Written by `simulate sweep --backend slurm`: one array task per run of {} not yet finished.\n\
         # Re-submitting the sweep writes this again for the runs still to do.",
        root.display()
    );
    let mut opt = |text: String| {
        let _ = writeln!(s, "#SBATCH {text}");
    };
    opt(format!("--job-name=vlayer-{name}"));
    let mut array = format!("--array={}", array_spec(indices));
    if let Some(t) = o.throttle {
        let _ = write!(array, "%{t}");
    }
    opt(array);
    opt(format!("--cpus-per-task={cpus}"));
    opt("--ntasks=1".into());
    if let Some(t) = &o.time {
        opt(format!("--time={t}"));
    }
    if let Some(m) = &o.mem {
        opt(format!("--mem={m}"));
    }
    if let Some(p) = &o.partition {
        opt(format!("--partition={p}"));
    }
    if let Some(a) = &o.account {
        opt(format!("--account={a}"));
    }
    opt(format!(
        "--output={}",
        root.join("logs").join("%A_%a.out").display()
    ));
    opt("--open-mode=append".into());
    opt("--requeue".into());
    opt(format!(
        "--signal=B:TERM@{}",
        o.signal_seconds.unwrap_or(DEFAULT_SIGNAL_SECONDS)
    ));
    for e in &o.extra {
        opt(e.clone());
    }
    s.push_str("set -euo pipefail\n");
    for line in &o.setup {
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(
        s,
        "id=$(printf '%04d' \"$SLURM_ARRAY_TASK_ID\")\n\
         # exec: the batch shell becomes simulate, so Slurm's signals reach the run itself.\n\
         exec {} sweep-task {} \"$id\" --threads \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" --quiet",
        quote(exe),
        quote(&root)
    );
    s
}

/// Where the script goes.
pub fn script_path(dir: &SweepDir) -> PathBuf {
    dir.root.join("sweep.sbatch")
}

/// Job ids submitted for this sweep, one a line (read by `sweep status`).
pub fn jobs_path(dir: &SweepDir) -> PathBuf {
    dir.root.join("slurm-jobs.txt")
}

/// Submits the script with `sbatch --parsable` and records the job id.
pub fn submit(dir: &SweepDir) -> Result<String, String> {
    let script = script_path(dir);
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(&script)
        .output()
        .map_err(|e| format!("cannot run sbatch (is Slurm installed here?): {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "sbatch {} failed ({}): {}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let job = text.trim().split(';').next().unwrap_or("").to_string();
    let path = jobs_path(dir);
    let mut all = std::fs::read_to_string(&path).unwrap_or_default();
    all.push_str(&job);
    all.push('\n');
    std::fs::write(&path, all).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(job)
}

/// Array tasks of this sweep's jobs that Slurm still knows, by run index: their state
/// (`PENDING`, `RUNNING`, `COMPLETING`, …). Empty when Slurm is absent.
pub fn queue(dir: &SweepDir) -> std::collections::BTreeMap<usize, String> {
    let mut states = std::collections::BTreeMap::new();
    let Ok(jobs) = std::fs::read_to_string(jobs_path(dir)) else {
        return states;
    };
    let jobs: Vec<&str> = jobs.lines().filter(|l| !l.trim().is_empty()).collect();
    if jobs.is_empty() {
        return states;
    }
    let Ok(out) = std::process::Command::new("squeue")
        .args(["-h", "-r", "-o", "%i %T", "-j", &jobs.join(",")])
        .output()
    else {
        return states;
    };
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let mut f = line.split_whitespace();
        if let (Some(id), Some(state)) = (f.next(), f.next())
            && let Some(task) = id.split_once('_').and_then(|(_, t)| t.parse().ok())
        {
            states.insert(task, state.to_string());
        }
    }
    states
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_ranges() {
        assert_eq!(array_spec(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_spec(&[0, 2, 3, 4, 7]), "0,2-4,7");
        assert_eq!(array_spec(&[5]), "5");
    }

    #[test]
    fn the_script_execs_the_task_with_a_warning_signal() {
        let dir = SweepDir::new("/tmp/a sweep");
        let o = SlurmOptions {
            time: Some("01:00:00".into()),
            throttle: Some(2),
            setup: vec!["module load gcc".into()],
            ..Default::default()
        };
        let s = script(&dir, Path::new("/opt/bin/simulate"), &[0, 1, 3], &o);
        for want in [
            "#SBATCH --array=0-1,3%2",
            "#SBATCH --time=01:00:00",
            "#SBATCH --requeue",
            "#SBATCH --signal=B:TERM@120",
            "module load gcc",
            "exec '/opt/bin/simulate' sweep-task '/tmp/a sweep' \"$id\"",
        ] {
            assert!(s.contains(want), "{want} not in\n{s}");
        }
    }
}
