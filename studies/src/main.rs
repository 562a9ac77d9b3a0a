//! `studies`: command line of the engine studies (argument parsing only).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use studies::accuracy;

/// Counts heap bytes for the accuracy report's memory per particle.
#[global_allocator]
static ALLOCATOR: accuracy::alloc::Counting = accuracy::alloc::Counting;

#[derive(Parser)]
#[command(
    name = "studies",
    version,
    about = "Studies of the vibrated-layer engine: speed against error, model ingredients"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true, value_parser = simulate::cli::thread_count)]
    threads: Option<usize>,
}

#[derive(Subcommand)]
enum Command {
    /// Speed against error: sweep steps per contact and contact time for a scene and a
    /// dilute gas scene, and write the error of each observable against cost, the
    /// contact's convergence order, f32 against f64 frames and cost against N
    /// (`report.md`, CSV tables, PNG figures).
    Accuracy {
        /// The scene to sweep.
        #[arg(default_value = "data/scenes/steel.toml")]
        scene: PathBuf,
        /// The dilute gas scene.
        #[arg(long, default_value = "data/scenes/gas.toml")]
        gas: PathBuf,
        /// Small and short: checks the machinery in a minute (N = 300 and 100, 3
        /// settings per sweep), not for conclusions.
        #[arg(long)]
        quick: bool,
        /// Output directory.
        #[arg(long = "output", short, alias = "out", default_value = "out/accuracy")]
        out: PathBuf,
    },
    /// The model-ingredient study (docs/model-study.md): every row of a plan, each a
    /// change of the reference scene, run as a step protocol for several seeds; writes
    /// `table.md` and `runs.csv` into the output directory after every row, keeping the
    /// lines of rows an earlier call ran there. Re-running the same command skips the runs
    /// already complete.
    Model {
        /// The study plan.
        #[arg(default_value = "data/studies/model-study.toml")]
        plan: PathBuf,
        /// Only these rows (by name, repeatable).
        #[arg(long)]
        row: Vec<String>,
        /// Output directory (one sub-directory per row and seed).
        #[arg(
            long = "output",
            short,
            alias = "out",
            default_value = "out/model-study"
        )]
        out: PathBuf,
        /// Only validate the plan and print each row's cost.
        #[arg(long)]
        check: bool,
    },
    /// The step verdicts (docs/model-study.md's definitions) of archives of a step
    /// protocol, ours or imported from LAMMPS: one CSV line per archive, then the counts
    /// with the melt fraction's 95 % Wilson interval.
    Measure {
        /// Time of the step, s (finite, > 0).
        #[arg(long, value_parser = step_time)]
        step_time: f64,
        /// The archives (one run each).
        #[arg(required = true)]
        archives: Vec<PathBuf>,
    },
    /// LAMMPS as a second integrator of one of our runs (studies/lammps/).
    Lammps {
        #[command(subcommand)]
        action: Lammps,
    },
}

#[derive(Subcommand)]
enum Lammps {
    /// Writes DIR/state.data (the archive's t = 0 state, f64, in the plates' frame) and
    /// DIR/protocol.in (constants and the archive's schedule of Γ changes and frames) for
    /// `lmp -in studies/lammps/in.from_state -var deck studies/lammps -var dir DIR`.
    Deck {
        /// Our archive of the run (finished, not a continuation).
        archive: PathBuf,
        /// Output directory.
        #[arg(long = "output", short, alias = "out")]
        out: PathBuf,
    },
    /// Writes a deck (DIR/state.data, DIR/protocol.in) whose only run is `run 0` on the
    /// archive's last checkpoint, for the same `lmp -in studies/lammps/in.from_state`; its
    /// forces (DIR/forces.dump) must be ours.
    ForceDeck {
        /// Our archive (with a checkpoint).
        archive: PathBuf,
        /// Output directory.
        #[arg(long = "output", short, alias = "out")]
        out: PathBuf,
    },
    /// Compares LAMMPS's forces and torques on the checkpoint's state (DIR/forces.dump)
    /// with ours.
    Forces {
        /// Our archive the force deck was written from.
        archive: PathBuf,
        /// LAMMPS's forces.dump.
        dump: PathBuf,
    },
    /// Writes an archive of ours from the LAMMPS dump: the template's frames replaced by
    /// LAMMPS's snapshots of the same steps (in our lab frame), its plate samples and
    /// events kept, its diagnostics and checkpoints left out.
    Import {
        /// Our archive the deck was written from.
        archive: PathBuf,
        /// LAMMPS's dump.lammpstrj.
        dump: PathBuf,
        /// LAMMPS's log (its version line is recorded).
        #[arg(long)]
        log: PathBuf,
        /// The archive to write.
        #[arg(long = "output", short, alias = "out")]
        out: PathBuf,
    },
}

/// Parses `--step-time`: with a NaN or infinite step time every window of the verdicts
/// would be the run's last half second, with a negative one no window holds a frame;
/// either way the verdicts would come from the wrong frames.
fn step_time(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 => Ok(t),
        Ok(t) => Err(format!(
            "{t} is not a time of the step: a finite number of simulated seconds, > 0"
        )),
        Err(e) => Err(format!("{e}; a number of simulated seconds, > 0")),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", simulate::cli::error_message(&e));
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    // The engine must step inside the pool (a step handed to a worker from outside
    // costs more than the step).
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = cli.threads {
        pool = pool.num_threads(n);
    }
    let pool = pool.build()?;
    let (scene, gas, quick, out) = match cli.command {
        Command::Accuracy {
            scene,
            gas,
            quick,
            out,
        } => (scene, gas, quick, out),
        Command::Model {
            plan,
            row,
            check: true,
            ..
        } => {
            print!("{}", studies::model::check(&plan, &row)?);
            return Ok(());
        }
        Command::Measure {
            step_time,
            archives,
        } => {
            print!(
                "{}",
                pool.install(|| studies::model::measure_archives(&archives, step_time))?
            );
            return Ok(());
        }
        Command::Lammps { action } => {
            use studies::lammps;
            match action {
                Lammps::Deck { archive, out } => {
                    lammps::write_deck(&lammps::template(&archive)?, &out)?;
                    println!("{}", out.display());
                }
                Lammps::ForceDeck { archive, out } => {
                    lammps::write_force_deck(&archive, &out)?;
                    println!("{}", out.display());
                }
                Lammps::Forces { archive, dump } => {
                    let c = lammps::compare_forces(&archive, &dump)?;
                    println!(
                        "step {}, {} particles ({} in contact): max |ΔF| / max |F| = {:.3e}, max |Δτ| / max |τ| = {:.3e}",
                        c.step, c.particles, c.in_contact, c.force, c.torque
                    );
                }
                Lammps::Import {
                    archive,
                    dump,
                    log,
                    out,
                } => {
                    let version = lammps::lammps_version(&log)?;
                    let done = lammps::import(&archive, &dump, &out, &version)?;
                    println!("{}: {} frames from {version}", out.display(), done.frames);
                }
            }
            return Ok(());
        }
        Command::Model { plan, row, out, .. } => {
            std::fs::create_dir_all(&out)?;
            pool.install(|| studies::model::study(&plan, &row, &out, &|m| eprintln!("{m}")))?;
            println!("{}", out.join("table.md").display());
            return Ok(());
        }
    };
    let plan = if quick {
        accuracy::Plan::quick()
    } else {
        accuracy::Plan::full()
    };
    // The program by its name, not the path it was started from.
    let command = std::iter::once("studies".to_owned())
        .chain(std::env::args().skip(1))
        .collect::<Vec<_>>()
        .join(" ");
    let mut report = pool.install(|| accuracy::run(&scene, &gas, &plan, |m| eprintln!("{m}")))?;
    report.quick = quick;
    accuracy::output::write(&report, &out, &command)?;
    println!("{}", out.join("report.md").display());
    Ok(())
}
