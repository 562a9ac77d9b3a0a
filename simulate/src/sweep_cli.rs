//! Command line of `simulate sweep`, `simulate sweep status` and `simulate sweep-task`
//! (part of the binary: argument parsing and printing; the work is in `simulate::sweep`).

use crate::{RunArgs, SetArgs, execute};
use anyhow::Context;
use clap::{Subcommand, ValueEnum};
use simulate::run::RunEnd;
use simulate::sweep::slurm::{self, SlurmOptions};
use simulate::sweep::task::{self, Action};
use simulate::sweep::{Sweep, SweepDir, cost, local, status};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    sub: Option<SweepSub>,
    /// Sweep file (base scene, axes, [[zip]] groups, seeds; see docs/sweeps.md).
    #[arg(required = true)]
    file: Option<PathBuf>,
    /// Sweep directory: runs/<id>/scene.toml, manifest.csv, archives.
    #[arg(short, long, required = true)]
    output: Option<PathBuf>,
    /// Print the number of runs and their cost in core-hours (the engine timed once per
    /// particle count), and write nothing.
    #[arg(long)]
    check: bool,
    #[command(flatten)]
    set: SetArgs,
    /// Most runs the sweep may expand to; a larger one is refused before anything is
    /// built.
    #[arg(long, default_value_t = simulate::sweep::spec::MAX_RUNS)]
    max_runs: usize,
    /// Run the sweep here, or write (and with --submit submit) a Slurm job array.
    /// Without a backend the sweep is only expanded.
    #[arg(long, value_enum)]
    backend: Option<Backend>,
    /// Local backend: runs at once.
    #[arg(short = 'j', long, default_value_t = 1, value_parser = simulate::cli::thread_count)]
    jobs: usize,
    /// Threads per run (local backend; Slurm: --cpus-per-task) [default: 1].
    #[arg(long, value_parser = simulate::cli::thread_count)]
    threads: Option<usize>,
    /// Resume runs whose archive ends with run_failed too (otherwise they are skipped).
    #[arg(long)]
    retry_failed: bool,
    /// Slurm: submit the script with sbatch.
    #[arg(long)]
    submit: bool,
    /// Slurm partition (names of A-Z a-z 0-9 . _ -, several separated by `,`).
    #[arg(long, value_parser = slurm::flag(slurm::check_partition))]
    partition: Option<String>,
    /// Slurm time limit per task (e.g. 02:00:00, 1-00:00:00).
    #[arg(long, value_parser = slurm::flag(slurm::check_time))]
    time: Option<String>,
    /// Slurm memory per task (e.g. 2G).
    #[arg(long, value_parser = slurm::flag(slurm::check_mem))]
    mem: Option<String>,
    /// Slurm account (A-Z a-z 0-9 . _ -).
    #[arg(long, value_parser = slurm::flag(slurm::check_account))]
    account: Option<String>,
    /// Slurm: most array tasks running at once (--array=…%N), at least 1.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    throttle: Option<u32>,
    /// Slurm: seconds before the time limit at which the task gets SIGTERM (default 120,
    /// at most 65535).
    #[arg(long, value_parser = slurm::signal_flag)]
    signal_seconds: Option<u32>,
}

#[derive(Subcommand)]
enum SweepSub {
    /// Where each run of a sweep is: done / running / failed / damaged / interrupted /
    /// pending (every archive is checked for damage: one pass over the file).
    Status { dir: PathBuf },
}

#[derive(Clone, Copy, ValueEnum)]
enum Backend {
    Local,
    Slurm,
}

#[derive(clap::Args)]
pub struct TaskArgs {
    /// Sweep directory.
    dir: PathBuf,
    /// Run id (as in manifest.csv).
    id: String,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = simulate::cli::thread_count)]
    threads: Option<usize>,
    /// No progress display.
    #[arg(short, long)]
    quiet: bool,
    /// Resume a run whose archive ends with run_failed.
    #[arg(long)]
    retry_failed: bool,
    /// Stop, as if interrupted, at the first drive-period end after this simulated time (s).
    #[arg(long, allow_negative_numbers = true, value_parser = simulate::cli::stop_after_seconds)]
    stop_after: Option<f64>,
}

impl SweepArgs {
    /// The directory of `simulate sweep status DIR`, if that is the command.
    pub fn status_dir(&self) -> Option<&std::path::Path> {
        match &self.sub {
            Some(SweepSub::Status { dir }) => Some(dir),
            None => None,
        }
    }
}

/// What `simulate sweep status` exits with, from its rows: 0 when every run is done, 1
/// when a run failed or is damaged (it needs a look: `--retry-failed`, or the sweep sets
/// a damaged file aside), [`STATUS_NOT_DONE`] when runs are still running, interrupted
/// or pending and none is broken (run the sweep again to go on). A script can then
/// chain `simulate sweep status DIR && analyze sweep DIR`.
pub fn status_exit(rows: &[status::RunRow]) -> (u8, Option<String>) {
    use status::RunStatus::{Damaged, Done, Failed};
    let n = rows.len();
    let broken = rows
        .iter()
        .filter(|r| matches!(r.status, Failed | Damaged))
        .count();
    let left = rows.iter().filter(|r| r.status != Done).count();
    if broken > 0 {
        (
            1,
            Some(format!("{broken} of {n} runs failed or are damaged")),
        )
    } else if left > 0 {
        (
            STATUS_NOT_DONE,
            Some(format!(
                "{left} of {n} runs are not done yet (running, interrupted or pending)"
            )),
        )
    } else {
        (0, None)
    }
}

/// `simulate sweep status`'s exit code when runs are left and none is broken: 3, as a
/// run stopped by `--stop-after` (interrupted, resumable).
pub const STATUS_NOT_DONE: u8 = 3;

/// `simulate sweep status DIR`: prints the table, and exits as [`status_exit`] says.
pub fn status_command(dir: &std::path::Path) -> std::process::ExitCode {
    match status::status(&SweepDir::new(dir.to_path_buf())) {
        Ok(rows) => {
            print!("{}", status::report(&rows));
            let (code, why) = status_exit(&rows);
            if let Some(why) = why {
                eprintln!("{}: {why}", dir.display());
            }
            std::process::ExitCode::from(code)
        }
        Err(e) => {
            eprintln!(
                "error: {}",
                simulate::cli::error_message(&anyhow::Error::from(e))
            );
            std::process::ExitCode::FAILURE
        }
    }
}

/// `simulate sweep`; a sweep that leaves runs unfinished is an error.
pub fn sweep(a: SweepArgs) -> anyhow::Result<RunEnd> {
    let (Some(file), Some(out)) = (a.file, a.output) else {
        anyhow::bail!("a sweep file and -o DIR are required");
    };
    let sweep = Sweep::from_file(&file, &a.set.overrides)?;
    let runs = sweep.expand(a.max_runs)?;
    if a.check {
        println!(
            "sweep {}: {} runs of {} ({} swept key(s): {})",
            file.display(),
            runs.len(),
            sweep.scene_path.display(),
            sweep.keys().len(),
            sweep.keys().join(", ")
        );
        // The threads each run will use: --threads, else the [slurm] table's
        // cpus_per_task for the Slurm backend, else 1 (both backends' default).
        let threads = match (a.threads, a.backend, &sweep.slurm) {
            (Some(t), _, _) => t,
            (None, Some(Backend::Slurm), Some(t)) => SlurmOptions::from_table(t, &file)?
                .cpus_per_task
                .unwrap_or(1),
            _ => 1,
        };
        let rows = cost::estimate(&runs, threads).map_err(anyhow::Error::msg)?;
        print!("{}", cost::report(&rows));
        return Ok(RunEnd::Finished);
    }
    let dir = SweepDir::new(&out);
    // The job script's values are checked before anything is written.
    let slurm_options = match a.backend {
        Some(Backend::Slurm) => {
            let table = match &sweep.slurm {
                Some(t) => SlurmOptions::from_table(t, &file)?,
                None => SlurmOptions::default(),
            };
            let options = table.overridden_by(SlurmOptions {
                partition: a.partition,
                time: a.time,
                cpus_per_task: a.threads,
                mem: a.mem,
                account: a.account,
                throttle: a.throttle.map(|t| t as usize),
                signal_seconds: a.signal_seconds,
                ..Default::default()
            });
            slurm::check(&dir, &options)?;
            options
        }
        _ => SlurmOptions::default(),
    };
    simulate::sweep::write(&dir, &sweep, &runs)?;
    eprintln!(
        "sweep {}: {} runs in {}",
        file.display(),
        runs.len(),
        out.display()
    );
    let ids: Vec<String> = runs.iter().map(|r| r.id.clone()).collect();
    match a.backend {
        None => Ok(RunEnd::Finished),
        Some(Backend::Local) => {
            let interrupt = Arc::new(AtomicBool::new(false));
            for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
                signal_hook::flag::register(signal, interrupt.clone())?;
            }
            let options = local::LocalOptions {
                jobs: a.jobs,
                threads: a.threads.unwrap_or(1),
                retry_failed: a.retry_failed,
                interrupt,
                exe: std::env::current_exe().context("cannot find this simulate binary")?,
            };
            let (_, not_started) = local::run_all(&dir, &ids, &options)
                .with_context(|| format!("running the sweep in {}", out.display()))?;
            let rows = status::status(&dir)?;
            print!("{}", status::report(&rows));
            let unfinished = rows
                .iter()
                .filter(|r| r.status != status::RunStatus::Done)
                .count();
            if unfinished > 0 {
                anyhow::bail!(
                    "{unfinished} of {} runs are not done ({} not started); each run's log.txt says why; \
                     run the same command again to resume them",
                    rows.len(),
                    not_started.len()
                );
            }
            Ok(RunEnd::Finished)
        }
        Some(Backend::Slurm) => {
            let options = slurm_options;
            let rows = status::status(&dir)?;
            let todo: Vec<usize> = runs
                .iter()
                .zip(&rows)
                .filter(|(_, s)| {
                    !matches!(
                        s.status,
                        status::RunStatus::Done | status::RunStatus::Running
                    ) && s.slurm.is_none()
                        && (a.retry_failed || s.status != status::RunStatus::Failed)
                })
                .map(|(r, _)| r.index)
                .collect();
            if todo.is_empty() {
                eprintln!("every run is done, queued, running or failed: nothing to submit");
                return Ok(RunEnd::Finished);
            }
            let exe = std::env::current_exe().context("cannot find this simulate binary")?;
            let script = slurm::script(&dir, &exe, &todo, &options)?;
            let path = slurm::script_path(&dir);
            std::fs::create_dir_all(dir.root.join("logs"))
                .with_context(|| format!("cannot create {}/logs", out.display()))?;
            std::fs::write(&path, script)
                .with_context(|| format!("cannot write {}", path.display()))?;
            eprintln!("{} tasks in {}", todo.len(), path.display());
            if a.submit {
                let job = slurm::submit(&dir).map_err(anyhow::Error::msg)?;
                println!("{job}");
            }
            Ok(RunEnd::Finished)
        }
    }
}

/// `simulate sweep-task`: ends as the run does (exit 0 only when it is finished).
pub fn sweep_task(a: TaskArgs) -> anyhow::Result<RunEnd> {
    let dir = SweepDir::new(&a.dir);
    let (action, set_aside) = task::prepare(&dir, &a.id, a.retry_failed)?;
    for s in &set_aside {
        eprintln!(
            "run {}: {} is kept as {} and not used: {}",
            a.id,
            s.from.display(),
            s.to.display(),
            s.reason
        );
    }
    let args = |output: PathBuf| RunArgs {
        output,
        threads: a.threads,
        quiet: a.quiet,
        overwrite: false,
        stop_after: a.stop_after,
    };
    match action {
        Action::Done { archive } => {
            eprintln!("run {}: finished already ({})", a.id, archive.display());
            Ok(RunEnd::Finished)
        }
        Action::Fresh { scene, out } => {
            eprintln!("run {}: starting {}", a.id, out.display());
            let args = args(out.clone());
            execute(&args, Vec::new(), |o| simulate::run::run(&scene, &out, o))
        }
        Action::Resume { from, out } => {
            eprintln!(
                "run {}: resuming {} into {}",
                a.id,
                from.display(),
                out.display()
            );
            let args = args(out.clone());
            execute(&args, Vec::new(), |o| simulate::run::resume(&from, &out, o))
        }
    }
}
