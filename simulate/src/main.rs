//! Command line of `simulate`: parses arguments and calls the library.

use clap::{Parser, Subcommand};
use simulate::run::{RunEnd, RunOptions, RunSummary};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};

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
    output: PathBuf,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = simulate::cli::thread_count)]
    threads: Option<usize>,
    /// No progress display.
    #[arg(short, long)]
    quiet: bool,
    /// Replace the output file if it exists.
    #[arg(long)]
    overwrite: bool,
    /// Stop, as if interrupted, at the first drive-period end after this simulated time
    /// (s); the exit status is then 3.
    #[arg(long, allow_negative_numbers = true, value_parser = simulate::cli::stop_after_seconds)]
    stop_after: Option<f64>,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scene and print its resolved constants and the run's cost.
    Check { scene: PathBuf },
    /// Run a scene into an archive.
    Run {
        scene: PathBuf,
        #[command(flatten)]
        args: RunArgs,
    },
    /// Continue an interrupted or killed run from the last checkpoint of its archive
    /// (from the start if it was killed before its first); a finished run only with
    /// --extend.
    Resume {
        archive: PathBuf,
        /// Continue a finished run this many more simulated seconds at its last Γ.
        #[arg(long, value_parser = simulate::cli::stop_after_seconds)]
        extend: Option<f64>,
        #[command(flatten)]
        args: RunArgs,
    },
    /// Print the scene-file reference (docs/scene.md).
    SceneDoc,
}

/// Runs `job` in a pool of the chosen size, with SIGINT and SIGTERM handled; says how
/// the run ended.
fn execute(
    args: &RunArgs,
    job: impl FnOnce(&RunOptions) -> Result<RunSummary, simulate::run::RunError> + Send,
) -> anyhow::Result<RunEnd> {
    // Installed before the pool starts. The first SIGINT or SIGTERM finishes the archive
    // properly at the next drive-period end; a second one ends the process at once (a
    // run that cannot reach that period end stays stoppable), its archive then readable
    // up to its last complete chunk and resumable.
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
        extend: None,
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
        Command::Check { scene } => simulate::scene::Scene::from_file(&scene)
            .map_err(anyhow::Error::from)
            .and_then(|(s, _)| {
                let report = simulate::check::report(&s, &scene.display().to_string())
                    .map_err(anyhow::Error::msg)?;
                print!("{report}");
                Ok(RunEnd::Finished)
            }),
        Command::Run { scene, args } => {
            let out = args.output.clone();
            execute(&args, |o| simulate::run::run(&scene, &out, o))
        }
        Command::Resume {
            archive,
            extend,
            args,
        } => {
            let out = args.output.clone();
            execute(&args, |o| {
                let o = RunOptions {
                    extend,
                    ..o.clone()
                };
                simulate::run::resume(&archive, &out, &o)
            })
        }
        Command::SceneDoc => {
            print!("{}", simulate::scene::reference_markdown());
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
