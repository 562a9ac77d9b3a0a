//! `analyze`: command-line front end of the analysis library (argument parsing only).

use std::path::PathBuf;
use std::process::ExitCode;

use analyze::analyses::ANALYSES;
use analyze::columns::{UnitSystem, Units};
use analyze::extxyz::LengthUnit;
use analyze::report::{
    BOTH_FORMATS, ExportFormat, ExportOptions, ReportOptions, export_particles, write_report,
};
use analyze::table::TableFormat;
use analyze::{
    Analyses, AnalysisOptions, FrameSelection, LindemannParams, NeighborRule, PhaseParams,
    ProfileParams, analyze_run,
};
use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Parser)]
#[command(
    name = "analyze",
    version,
    about = "Phases, square-phase area, temperature profiles and Lindemann ratios of vibrated-layer runs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true, value_parser = vlayer_cli::thread_count)]
    threads: Option<usize>,
}

#[derive(Subcommand)]
enum Command {
    /// Describe run archives: metadata, geometry, channels, whether finished.
    Info {
        /// Run archives (MCAP, as `simulate run` writes them).
        files: Vec<PathBuf>,
    },
    /// Analyse one run (a file and its resumed continuations, in order) into tables,
    /// `analysis.json` and figures.
    Run {
        /// The run's archives: the first, then each resumed continuation in order.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Output directory.
        #[arg(long = "output", short, alias = "out")]
        out: PathBuf,
        /// Table formats: each table is written as Parquet and CSV (same columns) unless
        /// restricted to one.
        #[arg(long, value_enum, default_value_t = Format::Both)]
        format: Format,
        /// Run only these analyses (comma-separated), and write only their tables and
        /// figures.
        #[arg(long, value_parser = analysis_names(), value_delimiter = ',', conflicts_with = "skip")]
        only: Vec<String>,
        /// Run every analysis but these (comma-separated).
        #[arg(long, value_parser = analysis_names(), value_delimiter = ',')]
        skip: Vec<String>,
        /// Skip the figures.
        #[arg(long)]
        no_plots: bool,
        /// Write into an output directory that is not empty, replacing the files of an
        /// earlier analysis there (other files are kept).
        #[arg(long)]
        overwrite: bool,
        /// Mean A_c/A_p above which a level counts as crystalline (nucleation/melting Γ).
        #[arg(long, default_value_t = 0.05)]
        transition_threshold: f64,
        /// Units of the tables: SI (the archive's) or reduced (lengths in σ, times in
        /// drive periods, temperatures and energies in m g σ; see docs/tables.md).
        #[arg(long, value_enum, default_value_t = UnitsArg::Si)]
        units: UnitsArg,
        #[command(flatten)]
        analysis: AnalysisArgs,
    },
    /// Analyse every finished run of a sweep directory (`simulate sweep`), in parallel and
    /// incrementally (unchanged runs are not read again), into one table of run × Γ
    /// level with the swept values (`levels`), a per-run summary with nucleation and
    /// melting Γ (`runs`), and a phase diagram.
    Sweep {
        /// Sweep directory (holds manifest.csv and runs/).
        dir: PathBuf,
        /// Output directory.
        #[arg(long = "output", short, alias = "out")]
        out: PathBuf,
        /// Swept key on the phase diagram's x axis [default: the first numeric swept key
        /// other than particles.count and initial.seed].
        #[arg(long)]
        x: Option<String>,
        /// Skip the figure.
        #[arg(long)]
        no_plots: bool,
        /// Mean A_c/A_p above which a level counts as crystalline (nucleation/melting Γ).
        #[arg(long, default_value_t = 0.05)]
        transition_threshold: f64,
        #[command(flatten)]
        analysis: AnalysisArgs,
    },
    /// Write the particles (positions, velocities, phase, ψ₄, ψ₆, layer, cluster, …) of
    /// selected frames, streaming frame by frame: a Parquet or CSV table, extended XYZ
    /// (one block per frame) for OVITO and ASE, or an MCAP viewer file for Foxglove and
    /// Lichtblick.
    Export {
        /// The run's archives: the first, then each resumed continuation in order.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Output file.
        #[arg(long = "output", short, alias = "out")]
        out: PathBuf,
        /// Output format [default: from the extension of --output: .parquet, .csv,
        /// .xyz or .extxyz, .mcap (viewer file)].
        #[arg(long, value_enum)]
        format: Option<ExportFormatArg>,
        /// Lengths of an extended-XYZ export: metres (the archive's) or sphere
        /// diameters σ (for OVITO; velocities then σ/s).
        #[arg(long, value_enum, default_value_t = Lengths::M)]
        lengths: Lengths,
        /// Units of a table or extended-XYZ export and of the viewer file's readings:
        /// SI or reduced (lengths in σ, times in drive periods, velocities σ per period,
        /// temperatures in m g σ). The viewer's 3D scene is in σ either way.
        #[arg(long, value_enum, default_value_t = UnitsArg::Si)]
        units: UnitsArg,
        #[command(flatten)]
        analysis: AnalysisArgs,
    },
    /// Print a completion script for SHELL (e.g. `analyze completions bash >
    /// ~/.local/share/bash-completion/completions/analyze`).
    Completions {
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Both,
    Parquet,
    Csv,
}

/// Formats of `analyze export`.
#[derive(Clone, Copy, ValueEnum)]
enum ExportFormatArg {
    Parquet,
    Csv,
    Extxyz,
    /// An MCAP file for Foxglove / Lichtblick (3D scene and plottable readings).
    Foxglove,
}

impl From<ExportFormatArg> for ExportFormat {
    fn from(f: ExportFormatArg) -> Self {
        match f {
            ExportFormatArg::Parquet => Self::Table(TableFormat::Parquet),
            ExportFormatArg::Csv => Self::Table(TableFormat::Csv),
            ExportFormatArg::Extxyz => Self::Extxyz,
            ExportFormatArg::Foxglove => Self::Foxglove,
        }
    }
}

/// `--units`.
#[derive(Clone, Copy, ValueEnum)]
enum UnitsArg {
    Si,
    Reduced,
}

impl UnitsArg {
    /// These units for the run whose first file is `files[0]`.
    fn of_run(self, files: &[PathBuf]) -> anyhow::Result<Units> {
        let system = match self {
            Self::Si => UnitSystem::Si,
            Self::Reduced => UnitSystem::Reduced,
        };
        Ok(Units::of_archive(system, &files[0])?)
    }
}

/// Length units of `analyze export --format extxyz`.
#[derive(Clone, Copy, ValueEnum)]
enum Lengths {
    M,
    Sigma,
}

/// The values of `--only` and `--skip`: the names of the analyses, with their help.
fn analysis_names() -> PossibleValuesParser {
    PossibleValuesParser::new(
        ANALYSES
            .iter()
            .map(|a| PossibleValue::new(a.name()).help(a.about())),
    )
}

fn chosen_analyses(only: &[String], skip: &[String]) -> Analyses {
    let (mut chosen, list, on) = if only.is_empty() {
        (Analyses::ALL, skip, false)
    } else {
        (Analyses::NONE, only, true)
    };
    for name in list {
        chosen = chosen
            .with(name, on)
            .expect("clap allows only the analyses' names");
    }
    chosen
}

/// Options of the per-frame analysis; defaults are the library's documented ones.
#[derive(Args)]
struct AnalysisArgs {
    /// Analyse every frame, not only those in measurement windows.
    #[arg(long)]
    all_frames: bool,
    /// Analyse every n-th selected frame.
    #[arg(long, default_value_t = 1)]
    every: usize,
    /// Start of the time window, simulated s (inclusive), applied before any other
    /// frame selection.
    #[arg(long, default_value_t = f64::NEG_INFINITY, allow_negative_numbers = true)]
    from: f64,
    /// End of the time window, simulated s (inclusive).
    #[arg(long, default_value_t = f64::INFINITY, allow_negative_numbers = true)]
    to: f64,
    /// Neighbours for ψ₄, layers, coherence, clusters: nearest:K, ball:R (R in σ), voronoi, voronoi-weighted.
    #[arg(long, default_value = "voronoi-weighted")]
    square_rule: String,
    /// Neighbours for ψ₆.
    #[arg(long, default_value = "voronoi-weighted")]
    hexagonal_rule: String,
    #[arg(long, default_value_t = PhaseParams::default().psi4_min)]
    psi4_min: f64,
    #[arg(long, default_value_t = PhaseParams::default().psi6_min)]
    psi6_min: f64,
    #[arg(long, default_value_t = PhaseParams::default().other_layer_min)]
    other_layer_min: f64,
    #[arg(long, default_value_t = PhaseParams::default().same_layer_min)]
    same_layer_min: f64,
    #[arg(long, default_value_t = PhaseParams::default().square_coherence_min)]
    square_coherence_min: f64,
    #[arg(long, default_value_t = PhaseParams::default().hexagonal_coherence_min)]
    hexagonal_coherence_min: f64,
    /// Half-width of the mid-gap band in no layer, σ.
    #[arg(long, default_value_t = PhaseParams::default().layer_dead_zone)]
    layer_dead_zone: f64,
    /// Edge-profile bin width, σ.
    #[arg(long, default_value_t = ProfileParams::default().bin_width)]
    bin_width: f64,
    /// Edge-profile range, σ.
    #[arg(long, default_value_t = ProfileParams::default().min, allow_negative_numbers = true)]
    profile_min: f64,
    #[arg(long, default_value_t = ProfileParams::default().max, allow_negative_numbers = true)]
    profile_max: f64,
    /// Lindemann population: smallest share of a window's frames a particle must be
    /// square in.
    #[arg(long, default_value_t = LindemannParams::default().min_share)]
    lindemann_min_share: f64,
    /// Lindemann: smallest crystallite whose rigid motion is fitted (particles);
    /// smaller square clusters are fragments.
    #[arg(long, default_value_t = LindemannParams::default().min_crystallite)]
    lindemann_min_crystallite: usize,
    /// Lindemann: fewest particles that give a ratio (else a warning and no value).
    #[arg(long, default_value_t = LindemannParams::default().min_particles)]
    lindemann_min_particles: usize,
    /// Lindemann: fewest frames in a window that give a ratio.
    #[arg(long, default_value_t = LindemannParams::default().min_frames)]
    lindemann_min_frames: usize,
}

impl AnalysisArgs {
    fn options(&self, files: &[PathBuf]) -> anyhow::Result<AnalysisOptions> {
        let sigma = analyze::read::inspect(&files[0])?.geometry.sigma;
        let rule = |s: &str| NeighborRule::parse(s, sigma).map_err(anyhow::Error::msg);
        Ok(AnalysisOptions {
            phase: PhaseParams {
                square_neighbors: rule(&self.square_rule)?,
                hexagonal_neighbors: rule(&self.hexagonal_rule)?,
                psi4_min: self.psi4_min,
                psi6_min: self.psi6_min,
                other_layer_min: self.other_layer_min,
                same_layer_min: self.same_layer_min,
                square_coherence_min: self.square_coherence_min,
                hexagonal_coherence_min: self.hexagonal_coherence_min,
                layer_dead_zone: self.layer_dead_zone,
            },
            profile: ProfileParams {
                bin_width: self.bin_width,
                min: self.profile_min,
                max: self.profile_max,
            },
            lindemann: LindemannParams {
                min_share: self.lindemann_min_share,
                min_crystallite: self.lindemann_min_crystallite,
                min_particles: self.lindemann_min_particles,
                min_frames: self.lindemann_min_frames,
                ..LindemannParams::default()
            },
            selection: if self.all_frames {
                FrameSelection::All
            } else {
                FrameSelection::Measured
            },
            every: self.every,
            from: self.from,
            to: self.to,
            ..AnalysisOptions::default()
        })
    }
}

/// One line on standard output. A reader that went away (`analyze info … | head`) ends
/// the command quietly with status 0, its output having been what the reader wanted;
/// any other write error is reported and fails the command.
fn say(text: impl std::fmt::Display) {
    use std::io::Write;
    if let Err(e) = writeln!(std::io::stdout().lock(), "{text}") {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to standard output: {e}");
        std::process::exit(1);
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", vlayer_cli::error_message(&e));
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    if let Some(n) = cli.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()?;
    }
    match cli.command {
        Command::Completions { shell } => {
            let mut cli = <Cli as clap::CommandFactory>::command();
            clap_complete::generate(shell, &mut cli, "analyze", &mut std::io::stdout());
        }
        Command::Info { files } => {
            for f in files {
                say(analyze::read::inspect(&f)?);
            }
        }
        Command::Run {
            files,
            out,
            format,
            only,
            skip,
            no_plots,
            overwrite,
            transition_threshold,
            units,
            analysis,
        } => {
            analyze::ramp::check_transition_threshold(transition_threshold)?;
            let units = units.of_run(&files)?;
            let options = AnalysisOptions {
                analyses: chosen_analyses(&only, &skip),
                timeline: !no_plots,
                ..analysis.options(&files)?
            };
            analyze::report::check_output_dir(&out, overwrite)?;
            if options.selection == FrameSelection::Measured {
                eprintln!(
                    "note: the tables use the frames of measurement windows (steady state; --all-frames for every frame); the time plot shows every frame"
                );
            }
            let mut count = 0usize;
            let result = analyze_run(&files, &options, |row| {
                count += 1;
                if count % 50 == 1 {
                    eprintln!(
                        "frame {count}: t = {:.4} s, Γ = {:.4}, square {:.1} %",
                        row.time,
                        row.gamma,
                        100.0 * row.summary.square_fraction
                    );
                }
            })?;
            for w in &result.warnings {
                eprintln!("warning: {w}");
            }
            let report = ReportOptions {
                formats: match format {
                    Format::Both => BOTH_FORMATS,
                    Format::Parquet => &[TableFormat::Parquet],
                    Format::Csv => &[TableFormat::Csv],
                },
                plots: !no_plots,
                transition_threshold,
                units,
            };
            for (figure, why) in analyze::report::figures_not_drawn(&result, &options, &report) {
                eprintln!("note: figure {figure} not drawn: {why}");
            }
            let written = write_report(&result, &files, &options, &report, &out)?;
            eprintln!(
                "{} frames analysed in {} levels",
                result.rows.len(),
                result.levels.len()
            );
            for p in written {
                say(p.display());
            }
        }
        Command::Sweep {
            dir,
            out,
            x,
            no_plots,
            transition_threshold,
            analysis,
        } => {
            let sweep = schemas::sweep_dir::SweepDir::new(&dir);
            // The analysis options' lengths are in σ of the first archive that reads (a
            // damaged one is reported with its run, below, not here).
            let firsts: Vec<PathBuf> = sweep
                .ids()?
                .iter()
                .filter_map(|id| sweep.chain(id).into_iter().next())
                .collect();
            let first = match firsts
                .iter()
                .find(|p| analyze::read::inspect(p).is_ok())
                .or(firsts.first())
            {
                Some(p) => p.clone(),
                None => anyhow::bail!("sweep {}: no run has an archive yet", dir.display()),
            };
            let options = analyze::sweep::SweepOptions {
                // A sweep draws no time plot.
                run: AnalysisOptions {
                    timeline: false,
                    ..analysis.options(&[first])?
                },
                transition_threshold,
                x_key: x,
                plots: !no_plots,
            };
            let report = analyze::sweep::analyze_sweep(&dir, &out, &options)?;
            eprintln!(
                "{} runs analysed, {} unchanged since the last analysis, {}{} not finished{}",
                report.analysed.len(),
                report.cached.len(),
                match report.bad.len() {
                    0 => String::new(),
                    n => format!("{n} could not be used, "),
                },
                report.skipped.len(),
                if report.skipped.is_empty() {
                    String::new()
                } else {
                    format!(
                        " ({})",
                        report
                            .skipped
                            .iter()
                            .map(|(id, s)| format!("{id}: {s}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                }
            );
            for note in &report.notes {
                eprintln!("note: {note}");
            }
            for bad in &report.bad {
                eprintln!("{bad}");
            }
            for p in report.written {
                say(p.display());
            }
            if !report.bad.is_empty() {
                anyhow::bail!(
                    "{} of {} runs could not be used ({}; listed above and in the `problem` \
                     column of runs.csv); the tables hold the other runs",
                    report.bad.len(),
                    report.analysed.len()
                        + report.cached.len()
                        + report.skipped.len()
                        + report.bad.len(),
                    report
                        .bad
                        .iter()
                        .map(|b| format!("{} {}", b.id, b.state))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
        Command::Export {
            files,
            out,
            format,
            lengths,
            units,
            analysis,
        } => {
            let options = analysis.options(&files)?;
            let units = units.of_run(&files)?;
            let export = ExportOptions {
                format: format.map(ExportFormat::from),
                selection: options.selection,
                every: options.every,
                from: options.from,
                to: options.to,
                lengths: match lengths {
                    Lengths::M => LengthUnit::Metre,
                    Lengths::Sigma => LengthUnit::Sigma,
                },
                units,
            };
            let n = export_particles(&files, &options, &export, &out)?;
            eprintln!("{n} frames exported to {}", out.display());
            // The exported phase, ψ and cell columns are those analyses' too.
            let geometry = analyze::read::RunFrames::open(&files)?.geometry();
            if let Some(w) = analyze::read::polydisperse_warning(&files[0], &geometry) {
                eprintln!("warning: {w}");
            }
            let written = export
                .format
                .map_or_else(|| ExportFormat::of_path(&out), Ok)?;
            if written == ExportFormat::Table(TableFormat::Csv) {
                let sidecar = analyze::table::units_sidecar(&out);
                eprintln!("its columns' units in {}", sidecar.display());
            }
        }
    }
    Ok(())
}
