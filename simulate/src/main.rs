//! Command line of `simulate`: parses arguments and calls the library.

use clap::{Parser, Subcommand};
use simulate::run::{RunEnd, RunOptions, RunSummary};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};

mod sweep_cli;

#[derive(Parser)]
#[command(
    name = "simulate",
    version,
    about = "Soft-sphere MD of a vibrated, confined layer of spheres"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Output archive (MCAP).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = simulate::cli::thread_count)]
    pub threads: Option<usize>,
    /// No progress display.
    #[arg(short, long)]
    pub quiet: bool,
    /// Replace the output file if it exists.
    #[arg(long)]
    pub overwrite: bool,
    /// Stop, as if interrupted, at the first drive-period end after this simulated time
    /// (s); the exit status is then 3.
    #[arg(long, allow_negative_numbers = true, value_parser = simulate::cli::stop_after_seconds)]
    pub stop_after: Option<f64>,
}

#[derive(clap::Args)]
struct SetArgs {
    /// Override a scene key, validated like the file: `--set contact.damping=262.5`
    /// (dotted key, TOML value; a bare word is a string). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = OverrideParser)]
    pub overrides: Vec<simulate::overrides::Override>,
}

/// Parses `--set`. A parser of its own, not a function: clap quotes a function's
/// rejected value whole in its message (a 100 kB value printed in full), while
/// [`simulate::overrides::OverrideError`] quotes only the start of it.
#[derive(Clone)]
struct OverrideParser;

impl clap::builder::TypedValueParser for OverrideParser {
    type Value = simulate::overrides::Override;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        _arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<Self::Value, clap::Error> {
        let refuse =
            |kind, message: String| clap::Error::raw(kind, format!("{message}\n")).with_cmd(cmd);
        let text = value.to_str().ok_or_else(|| {
            refuse(
                clap::error::ErrorKind::InvalidUtf8,
                "--set: the value is not UTF-8".into(),
            )
        })?;
        simulate::overrides::Override::parse(text)
            .map_err(|e| refuse(clap::error::ErrorKind::ValueValidation, e.to_string()))
    }
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scene and print its resolved constants and the run's cost.
    Check {
        /// Scene file (TOML; every key is in docs/scene.md and `simulate scene-doc`).
        scene: PathBuf,
        #[command(flatten)]
        set: SetArgs,
        /// Threads to time the run's cost on (default: all cores, as `run` uses).
        #[arg(long, value_parser = simulate::cli::thread_count)]
        threads: Option<usize>,
    },
    /// Run a scene into an archive.
    Run {
        /// Scene file (TOML; every key is in docs/scene.md and `simulate scene-doc`).
        scene: PathBuf,
        #[command(flatten)]
        set: SetArgs,
        #[command(flatten)]
        args: RunArgs,
    },
    /// Continue an interrupted or killed run from the last checkpoint of its archive
    /// (from the start if it was killed before its first); a finished run only with
    /// --extend.
    Resume {
        /// Archive of the run to continue (the last of its chain).
        archive: PathBuf,
        /// Continue a finished run this many more simulated seconds at its last Γ.
        #[arg(long, value_parser = simulate::cli::stop_after_seconds, conflicts_with = "remeasure")]
        extend: Option<f64>,
        /// Measure one level of a ramp again, longer: run from the last checkpoint before
        /// the level at this Γ was measured, end the ramp there, and measure it for
        /// --measure seconds (its earlier levels replay the original run exactly).
        #[arg(
            long,
            value_name = "GAMMA",
            requires = "measure",
            allow_negative_numbers = true
        )]
        remeasure: Option<f64>,
        /// The re-measured level's window, simulated seconds (with --remeasure).
        #[arg(long, value_name = "SECONDS", requires = "remeasure", value_parser = simulate::cli::stop_after_seconds)]
        measure: Option<f64>,
        #[command(flatten)]
        args: RunArgs,
    },
    /// Expand a sweep file into one scene per run, and run it here or as a Slurm job
    /// array; `sweep status DIR` says where each run is.
    Sweep(sweep_cli::SweepArgs),
    /// Run (or resume, or skip if finished) one run of a sweep directory: what each
    /// local worker and each Slurm array task executes.
    SweepTask(sweep_cli::TaskArgs),
    /// Print the scene-file reference (docs/scene.md).
    SceneDoc,
    /// Print a completion script for SHELL (e.g. `simulate completions bash >
    /// ~/.local/share/bash-completion/completions/simulate`).
    Completions {
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
}

/// Runs `job` in a pool of the chosen size, with SIGINT and SIGTERM handled; says how
/// the run ended.
fn execute(
    args: &RunArgs,
    overrides: Vec<simulate::overrides::Override>,
    job: impl FnOnce(&RunOptions) -> Result<RunSummary, simulate::run::RunError> + Send,
) -> anyhow::Result<RunEnd> {
    // Installed before the pool starts. The first SIGINT or SIGTERM finishes the archive
    // properly at the next drive-period end; a second one ends the process at once (a
    // run that cannot reach that period end stays stoppable), its archive then readable
    // up to its last complete chunk and resumable.
    if !args.quiet {
        simulate::progress::plain_interval().map_err(anyhow::Error::msg)?;
    }
    let interrupt = Arc::new(AtomicUsize::new(0));
    let armed = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(signal, 128 + signal, armed.clone())?;
        signal_hook::flag::register(signal, armed.clone())?;
        signal_hook::flag::register_usize(signal, interrupt.clone(), signal as usize)?;
    }
    let options = RunOptions {
        quiet: args.quiet,
        overwrite: args.overwrite,
        stop_after: args.stop_after,
        interrupt: Some(interrupt),
        overrides,
        extend: None,
        remeasure: None,
    };
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = args.threads {
        pool = pool.num_threads(t);
    }
    let summary = pool.build()?.install(|| job(&options))?;
    if !args.quiet {
        eprintln!(
            "{} {} steps, {:.4} s simulated, {} frames, {:.1} s wall → {}",
            match summary.end {
                RunEnd::Finished => "finished:".to_string(),
                RunEnd::Signal(2) => "stopped by SIGINT after".to_string(),
                RunEnd::Signal(15) => "stopped by SIGTERM after".to_string(),
                RunEnd::Signal(n) => format!("stopped by signal {n} after"),
                RunEnd::StopAfter => "stopped by --stop-after after".to_string(),
            },
            summary.steps,
            summary.time,
            summary.frames,
            summary.wall_seconds,
            args.output.display()
        );
    }
    Ok(summary.end)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: anyhow::Result<RunEnd> = match cli.command {
        Command::Check {
            scene,
            set,
            threads,
        } => simulate::overrides::scene_from_file(&scene, &set.overrides)
            .map_err(anyhow::Error::from)
            .and_then(|(s, _)| {
                let report = simulate::check::report(&s, &scene.display().to_string(), threads)
                    .map_err(anyhow::Error::msg)?;
                print!("{report}");
                Ok(RunEnd::Finished)
            }),
        Command::Run { scene, set, args } => {
            let out = args.output.clone();
            execute(&args, set.overrides, |o| {
                simulate::run::run(&scene, &out, o)
            })
        }
        Command::Resume {
            archive,
            extend,
            remeasure,
            measure,
            args,
        } => {
            let out = args.output.clone();
            let remeasure = remeasure
                .zip(measure)
                .map(|(gamma, seconds)| simulate::run::Remeasure { gamma, seconds });
            execute(&args, Vec::new(), |o| {
                let o = RunOptions {
                    extend,
                    remeasure,
                    ..o.clone()
                };
                simulate::run::resume(&archive, &out, &o)
            })
        }
        Command::Sweep(a) => match a.status_dir() {
            Some(dir) => return sweep_cli::status_command(dir),
            None => sweep_cli::sweep(a),
        },
        Command::SweepTask(a) => sweep_cli::sweep_task(a),
        Command::SceneDoc => {
            print!("{}", simulate::scene::reference_markdown());
            Ok(RunEnd::Finished)
        }
        Command::Completions { shell } => {
            let mut cli = <Cli as clap::CommandFactory>::command();
            clap_complete::generate(shell, &mut cli, "simulate", &mut std::io::stdout());
            Ok(RunEnd::Finished)
        }
    };
    match result {
        Ok(end) => ExitCode::from(end.exit_code()),
        Err(e) => {
            eprintln!("error: {}", simulate::cli::error_message(&e));
            ExitCode::FAILURE
        }
    }
}
