//! `--backend local`: runs a sweep on this machine, up to K runs at once, each a child
//! process of this same binary (`simulate sweep-task DIR ID --threads T`), so a run
//! here is exactly what a Slurm array task runs. Re-invoking it skips finished runs and
//! resumes the others from their last checkpoint (see `task.rs`).
//!
//! SIGINT or SIGTERM stops starting runs and passes SIGTERM on to the running ones,
//! which checkpoint at their next drive-period end and stop.

use super::SweepDir;
use std::fs::OpenOptions;
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How one run of a local sweep ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub id: String,
    /// Exit code of its task (`None`: killed by a signal).
    pub code: Option<i32>,
}

impl Outcome {
    pub fn ok(&self) -> bool {
        self.code == Some(0)
    }
}

/// Options of a local sweep.
#[derive(Debug, Clone)]
pub struct LocalOptions {
    /// Runs at once.
    pub jobs: usize,
    /// Threads per run.
    pub threads: usize,
    pub retry_failed: bool,
    /// Set to stop (signal handlers set it).
    pub interrupt: Arc<AtomicBool>,
    /// This binary.
    pub exe: PathBuf,
}

/// Runs every run of `ids` (a finished one's task returns at once); returns how each
/// ended, in id order, and the ids not started because of an interruption.
pub fn run_all(
    dir: &SweepDir,
    ids: &[String],
    o: &LocalOptions,
) -> std::io::Result<(Vec<Outcome>, Vec<String>)> {
    let mut queue = ids.iter();
    let mut running: Vec<(String, Child)> = Vec::new();
    let mut outcomes = Vec::new();
    let mut forwarded = false;
    loop {
        let stopping = o.interrupt.load(Ordering::Relaxed);
        if stopping && !forwarded {
            for (_, child) in &running {
                terminate(child);
            }
            forwarded = true;
        }
        while !stopping && running.len() < o.jobs.max(1) {
            let Some(id) = queue.next() else { break };
            running.push((id.clone(), spawn(dir, id, o)?));
        }
        if running.is_empty() {
            break;
        }
        let mut k = 0;
        while k < running.len() {
            if let Some(status) = running[k].1.try_wait()? {
                let (id, _) = running.swap_remove(k);
                outcomes.push(finished(id, status));
            } else {
                k += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    outcomes.sort_by(|a, b| a.id.cmp(&b.id));
    Ok((outcomes, queue.cloned().collect()))
}

fn spawn(dir: &SweepDir, id: &str, o: &LocalOptions) -> std::io::Result<Child> {
    let log = dir.run_dir(id).join("log.txt");
    let file = OpenOptions::new().create(true).append(true).open(&log)?;
    let mut cmd = Command::new(&o.exe);
    cmd.arg("sweep-task")
        .arg(&dir.root)
        .arg(id)
        .args(["--threads", &o.threads.to_string()])
        .stdin(Stdio::null())
        .stdout(file.try_clone()?)
        .stderr(file);
    if o.retry_failed {
        cmd.arg("--retry-failed");
    }
    // Its own process group: a Ctrl-C in the terminal reaches this process only, which
    // passes it on once (the children would otherwise get it twice).
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    cmd.spawn()
}

fn terminate(child: &Child) {
    // SAFETY: kill(2) on the PID of our own child, which has not been reaped yet.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
    }
}

fn finished(id: String, status: ExitStatus) -> Outcome {
    Outcome {
        id,
        code: status.code(),
    }
}
