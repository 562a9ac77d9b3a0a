//! Writing a run analysis to a directory: the tables, a provenance record
//! (`analysis.json`: inputs, tool version, every option, transition points, warnings)
//! and the figures. Also the per-particle export of selected frames.

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::analyses::ANALYSES;
use crate::analyses::{AnalysisOptions, RunAnalysis};
use crate::columns::Units;
use crate::error::{Error, Result};
use crate::extxyz::{ExtxyzWriter, LengthUnit};
use crate::partial::{Opener, create_partial, write_whole};
use crate::phase::analyze_frame;
pub use crate::pipeline::{BOTH_FORMATS, ReportOptions};
use crate::pipeline::{FrameSelection, selection_note};
use crate::plot::plot_snapshot;
use crate::read::RunFrames;
use crate::table::{
    PARTICLES, TableFormat, TableStream, particles_table, units_sidecar, write_table_in,
};
use crate::view::ViewWriter;

fn options_json(o: &AnalysisOptions) -> serde_json::Value {
    let p = &o.phase;
    let mut options = json!({
        "selection": match o.selection { FrameSelection::Measured => "measured", FrameSelection::All => "all" },
        "every": o.every,
        // Inclusive, simulated seconds; null for an open end.
        "window": {
            "from": o.from.is_finite().then_some(o.from),
            "to": o.to.is_finite().then_some(o.to),
        },
        "analyses": o.analyses.names(),
        "phase": {
            "square_neighbors": p.square_neighbors.label(),
            "hexagonal_neighbors": p.hexagonal_neighbors.label(),
            "psi4_min": p.psi4_min,
            "psi6_min": p.psi6_min,
            "other_layer_min": p.other_layer_min,
            "same_layer_min": p.same_layer_min,
            "square_coherence_min": p.square_coherence_min,
            "hexagonal_coherence_min": p.hexagonal_coherence_min,
            "layer_dead_zone_sigma": p.layer_dead_zone,
        },
    });
    // Every analysis's options, chosen or not.
    for a in o.analyses.list() {
        if let Some(v) = a.options_record(o) {
            options[a.name()] = v;
        }
    }
    options
}

/// Refuses `dir` as the output of `analyze run` if it exists and holds anything, unless
/// `overwrite`: a second analysis into the same directory replaced the first silently.
pub fn check_output_dir(dir: &Path, overwrite: bool) -> Result<()> {
    if overwrite || !dir.is_dir() {
        return Ok(());
    }
    let io = |source| Error::Io {
        path: dir.to_owned(),
        source,
    };
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map_err(io)?
        .map(|e| e.map(|e| e.file_name().to_string_lossy().into_owned()))
        .collect::<std::io::Result<_>>()
        .map_err(io)?;
    names.sort();
    match names.first() {
        None => Ok(()),
        Some(first) => Err(Error::OutputNotEmpty {
            path: dir.to_owned(),
            entries: names.len(),
            first: first.clone(),
        }),
    }
}

/// Every file name [`write_report`] can write in some run: each table of `analyze run`
/// (those of [`crate::columns::TABLES`] but `analyze export`'s `particles`) in both
/// formats with the CSV's units sidecar, `analysis.json`, and every figure, `snapshot`
/// included, as PNG and SVG.
fn report_file_names() -> Vec<String> {
    let tables = crate::columns::TABLES
        .iter()
        .map(|t| t.0)
        .filter(|name| *name != "particles")
        .flat_map(|name| {
            BOTH_FORMATS
                .iter()
                .map(move |f| format!("{name}.{}", f.extension()))
                .chain([format!("{name}.units.csv")])
        });
    let figures = ANALYSES
        .iter()
        .flat_map(|a| a.figures().iter().map(|f| f.name))
        .chain([SNAPSHOT])
        .flat_map(|name| ["png", "svg"].map(|ext| format!("{name}.{ext}")));
    tables
        .chain(figures)
        .chain(["analysis.json".to_string()])
        .collect()
}

/// The figure of the largest crystal, drawn with the `frames` analysis.
const SNAPSHOT: &str = "snapshot";

/// Writes into `dir` (created if needed) the tables of the chosen analyses
/// ([`AnalysisOptions::analyses`], in the order of [`ANALYSES`]; see
/// [`crate::analyses::Analysis::tables`]) in every format of `report.formats`,
/// `analysis.json`, and (optionally) the chosen analyses' figures and, with the `frames`
/// analysis, the `snapshot` of the largest crystal, each as PNG and SVG. Files of an
/// earlier report in `dir` that this one does not write (another format, analysis or
/// `--no-plots`) are removed, so that `dir` holds this analysis only; other files are
/// kept. Returns the files written.
pub fn write_report(
    analysis: &RunAnalysis,
    inputs: &[PathBuf],
    options: &AnalysisOptions,
    report: &ReportOptions,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    crate::ramp::check_transition_threshold(report.transition_threshold)?;
    vlayer_cli::make_dir(dir).map_err(|source| Error::Io {
        path: dir.to_owned(),
        source,
    })?;
    if report.formats.is_empty() {
        return Err(Error::OutputFormat {
            path: dir.to_owned(),
            allowed: "at least one table format",
        });
    }
    let chosen = options.analyses;
    let mut written = Vec::new();
    for a in chosen.iter() {
        for (name, mut df) in a.tables(analysis, options)? {
            for format in report.formats {
                let path = dir.join(format!("{name}.{}", format.extension()));
                write_table_in(&mut df, &path, &report.units, &[name])?;
                if *format == TableFormat::Csv {
                    written.push(units_sidecar(&path));
                }
                written.push(path);
            }
        }
    }

    let g = &analysis.geometry;
    let region = match g.region {
        crate::PlaneBox::Periodic { lx, ly } => json!({ "kind": "periodic", "lx": lx, "ly": ly }),
        crate::PlaneBox::Disk { diameter } => json!({ "kind": "disk", "diameter": diameter }),
    };
    let mut record = json!({
        "tool": "analyze",
        "tool_version": env!("CARGO_PKG_VERSION"),
        "inputs": inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "geometry": { "sigma": g.sigma, "mass": g.mass, "gap": g.gap, "region": region },
        "geometry_source": analysis.geometry_source,
        "protocol": g.protocol.name(),
        "options": options_json(options),
        "tables_frames": selection_note(options.selection),
        "time_plot_frames": "every frame of the time window (each `every`-th), transients included",
        "frames_read": analysis.frames_read,
        "frames_analysed": analysis.rows.len(),
        "repeated_frames_skipped": analysis.repeated_frames,
        "levels": analysis.levels.len(),
        "table_formats": report.formats.iter().map(|f| f.extension()).collect::<Vec<_>>(),
        // The tables' units; the rest of this record is in SI.
        "units": report.units.json(),
        "transition_threshold_area_fraction": report.transition_threshold,
        "transition_criterion": format!(
            "square phase present at a level when its mean A_c/A_p ≥ {}; nucleation Γ: first level where present; melting Γ: first level after the last one where present (null if still present at the end)",
            report.transition_threshold
        ),
        "figures_not_drawn": figures_not_drawn(analysis, options, report)
            .into_iter()
            .map(|(f, why)| json!({ "figure": f, "reason": why }))
            .collect::<Vec<_>>(),
        "warnings": analysis.warnings,
    });
    // The analyses' own entries: null unless chosen and given.
    for a in chosen.list() {
        for key in a.record_keys() {
            record[*key] = serde_json::Value::Null;
        }
    }
    for a in chosen.iter() {
        for (key, value) in a.record(analysis, options, report) {
            record[key] = value;
        }
    }
    without_negative_zero(&mut record);
    let path = dir.join("analysis.json");
    let text = serde_json::to_string_pretty(&record).expect("a JSON value serializes");
    write_whole(&path, (text + "\n").as_bytes(), create_partial)?;
    written.push(path);

    if report.plots {
        let not_drawn = figures_not_drawn(analysis, options, report);
        for ext in ["png", "svg"] {
            for figure in chosen.figures() {
                if not_drawn.iter().any(|(f, _)| *f == figure.name) {
                    continue;
                }
                let path = dir.join(format!("{}.{ext}", figure.name));
                (figure.draw)(analysis, options, &report.units, &path)?;
                written.push(path);
            }
            if let Some(a) = analysis
                .largest_crystal
                .as_ref()
                .filter(|_| chosen.has("frames"))
            {
                let path = dir.join(format!("{SNAPSHOT}.{ext}"));
                plot_snapshot(a, &path)?;
                written.push(path);
            }
        }
    }
    for name in report_file_names() {
        let path = dir.join(&name);
        if !written.contains(&path) && path.is_file() {
            std::fs::remove_file(&path).map_err(|source| Error::Io {
                path: path.clone(),
                source,
            })?;
        }
    }
    Ok(written)
}

/// The figures [`write_report`] leaves out although their analysis was chosen, with the
/// reason (printed by `analyze run`, and listed in `analysis.json`).
pub fn figures_not_drawn(
    analysis: &RunAnalysis,
    options: &AnalysisOptions,
    report: &ReportOptions,
) -> Vec<(&'static str, String)> {
    if !report.plots {
        return Vec::new();
    }
    options
        .analyses
        .figures()
        .into_iter()
        .filter_map(|f| Some((f.name, (f.left_out)(analysis, options)?)))
        .collect()
}

/// Replaces every −0.0 in a JSON value by 0.0.
fn without_negative_zero(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) if n.as_f64() == Some(0.0) && n.is_f64() => {
            *v = json!(0.0);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(without_negative_zero),
        serde_json::Value::Object(o) => o.values_mut().for_each(without_negative_zero),
        _ => {}
    }
}

/// File format of [`export_particles`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// One table, a row per particle and frame ([`particles_table`]'s columns).
    Table(TableFormat),
    /// Extended XYZ, a block per frame ([`crate::extxyz`]), for OVITO and ASE.
    Extxyz,
    /// An MCAP file for Foxglove and Lichtblick ([`crate::view`]).
    Foxglove,
}

impl ExportFormat {
    /// The format of a file name: `.parquet`, `.csv`, `.xyz`, `.extxyz` or `.mcap`
    /// (the viewer file; `RUN.view.mcap` by convention).
    pub fn of_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("xyz" | "extxyz") => Ok(Self::Extxyz),
            Some("mcap") => Ok(Self::Foxglove),
            Some("csv") => Ok(Self::Table(TableFormat::Csv)),
            Some("parquet") => Ok(Self::Table(TableFormat::Parquet)),
            _ => Err(Error::OutputFormat {
                path: path.to_owned(),
                allowed: "`.parquet`, `.csv`, `.xyz`, `.extxyz`, `.mcap` (or give the format)",
            }),
        }
    }
}

/// The table whose columns an export's table holds.
const PARTICLE_TABLES: &[&str] = &[PARTICLES.name];

enum Sink {
    Table(TableStream),
    Extxyz(ExtxyzWriter),
    Foxglove(ViewWriter),
}

/// Which frames [`export_particles`] writes, and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportOptions {
    /// File format; `None`: from the output file's extension ([`ExportFormat::of_path`]).
    pub format: Option<ExportFormat>,
    pub selection: FrameSelection,
    /// Every n-th selected frame.
    pub every: usize,
    /// Time window, s (inclusive).
    pub from: f64,
    pub to: f64,
    /// Length unit of an extended-XYZ export in SI units. Default metres.
    pub lengths: LengthUnit,
    /// Units of a table or extended-XYZ export, and of the viewer file's readings
    /// (its scene is always in σ). Default SI.
    pub units: Units,
}

/// Writes the particles of every exported frame to `out`, streaming frame by frame
/// (each frame is written as soon as it is analysed): as a table, one row per particle
/// and frame (positions, velocities, phase, ψ₄, ψ₆, coherences, layer, Voronoi area,
/// cluster, edge distance; a CSV table with its units sidecar,
/// [`crate::table::units_sidecar`]), as extended XYZ, one block per frame, or as a Foxglove
/// viewer file ([`crate::view`]). Returns the number
/// of frames written.
///
/// The file is written under a hidden partial name and renamed to `out` once complete
/// (`partial.rs`): an export that fails (a full disk, a damaged archive, no frame
/// selected) leaves no file, and a file already at `out` as it was.
pub fn export_particles(
    paths: &[PathBuf],
    options: &AnalysisOptions,
    export: &ExportOptions,
    out: &Path,
) -> Result<u64> {
    export_through(paths, options, export, out, create_partial)
}

/// [`export_particles`], opening the partial file with `open`.
fn export_through(
    paths: &[PathBuf],
    options: &AnalysisOptions,
    export: &ExportOptions,
    out: &Path,
    open: Opener,
) -> Result<u64> {
    AnalysisOptions {
        every: export.every,
        from: export.from,
        to: export.to,
        ..*options
    }
    .validate()?;
    let format = match export.format {
        Some(f) => f,
        None => ExportFormat::of_path(out)?,
    };
    if export.lengths != LengthUnit::Metre && format != ExportFormat::Extxyz {
        return Err(Error::OutputFormat {
            path: out.to_owned(),
            allowed: "extended XYZ (`.xyz`, `.extxyz`) for lengths in σ; tables take `--units reduced` for σ, and the viewer file's scene is always in σ",
        });
    }
    // Before anything is opened: the foxglove writer truncates its file at once.
    vlayer_cli::output::check_output(out, paths.iter().map(PathBuf::as_path), "archive")?;
    let frames = RunFrames::open(paths)?;
    // A polydisperse run's spheres are drawn at their own sizes.
    let diameters = frames.geometry().diameters;
    let mut sink = match format {
        ExportFormat::Table(f) => Sink::Table(
            TableStream::with_format(out, f)
                .in_units(export.units)
                .documented_by(PARTICLE_TABLES)
                .through(open),
        ),
        ExportFormat::Extxyz => Sink::Extxyz(
            ExtxyzWriter::new(out, export.lengths, export.units)
                .through(open)
                .with_diameters(diameters),
        ),
        ExportFormat::Foxglove => {
            Sink::Foxglove(ViewWriter::through(out, export.units, open)?.with_diameters(diameters))
        }
    };
    let (mut selected, mut written) = (0u64, 0u64);
    for stamped in frames {
        let stamped = stamped?;
        let t = stamped.frame.time;
        if (export.selection == FrameSelection::Measured && !stamped.measuring)
            || t < export.from
            || t > export.to
        {
            continue;
        }
        selected += 1;
        if (selected - 1) % export.every as u64 != 0 {
            continue;
        }
        let analyzed = analyze_frame(stamped.frame, &options.phase)?;
        match &mut sink {
            Sink::Table(t) => t.write(&particles_table(&analyzed)?)?,
            Sink::Extxyz(x) => x.write(&analyzed)?,
            Sink::Foxglove(v) => v.write(&analyzed)?,
        }
        written += 1;
    }
    // Dropped unfinished, the sink leaves no file (a viewer file of no frame would be
    // one).
    if written == 0 {
        return Err(Error::NoFrames {
            accumulator: "export",
            reason: "no frame matched the selection and time window",
        });
    }
    match sink {
        Sink::Table(t) => t.finish()?,
        Sink::Extxyz(x) => x.finish()?,
        Sink::Foxglove(v) => v.finish()?,
    };
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_zero_leaves_json_as_zero() {
        let mut v = json!({ "a": -0.0, "b": [1.5, -0.0, { "c": -0.0 }], "d": -2.0, "e": 0 });
        without_negative_zero(&mut v);
        let text = v.to_string();
        assert!(!text.contains("-0"), "{text}");
        assert_eq!(v["d"], -2.0);
        assert_eq!(v["b"][1].as_f64().map(f64::is_sign_positive), Some(true));
    }
}

#[cfg(test)]
mod export_tests {
    use super::*;
    use crate::partial::full_disk::{full_after, names_in, scratch};

    fn fixture() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/fixtures/v1/ramp-tiny.mcap")
    }

    fn every_frame(format: ExportFormat) -> ExportOptions {
        ExportOptions {
            format: Some(format),
            selection: FrameSelection::All,
            every: 1,
            from: f64::NEG_INFINITY,
            to: f64::INFINITY,
            lengths: LengthUnit::Metre,
            units: Units::Si,
        }
    }

    const FORMATS: [(ExportFormat, &str); 4] = [
        (ExportFormat::Extxyz, "p.xyz"),
        (ExportFormat::Foxglove, "p.view.mcap"),
        (ExportFormat::Table(TableFormat::Csv), "p.csv"),
        (ExportFormat::Table(TableFormat::Parquet), "p.parquet"),
    ];

    #[test]
    fn an_export_on_a_full_disk_names_the_cause_and_leaves_no_file() {
        let dir = scratch("export-full");
        let input = [fixture()];
        for (format, name) in FORMATS {
            let out = dir.join(name);
            let export = every_frame(format);
            // The disk fills up in the first frame, or after a few.
            for open in [full_after::<100>, full_after::<20_000>] {
                let err = export_through(&input, &AnalysisOptions::default(), &export, &out, open)
                    .unwrap_err()
                    .to_string();
                assert!(
                    err.contains("No space left on device") && err.contains(name),
                    "{name}: {err}"
                );
                assert!(names_in(&dir).is_empty(), "{name}: {:?}", names_in(&dir));
            }
            // With room, the same export lands under its name.
            let frames =
                export_particles(&input, &AnalysisOptions::default(), &export, &out).unwrap();
            assert!(frames > 3, "{frames}");
            if format == ExportFormat::Table(TableFormat::Csv) {
                // A CSV table with its units sidecar.
                assert_eq!(names_in(&dir), [name, "p.units.csv"], "{name}");
                std::fs::remove_file(dir.join("p.units.csv")).unwrap();
            } else {
                assert_eq!(names_in(&dir), [name], "{name}");
            }
            std::fs::remove_file(&out).unwrap();
        }
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn an_export_of_a_damaged_archive_leaves_no_file() {
        let dir = scratch("export-damaged");
        let bytes = std::fs::read(fixture()).unwrap();
        // Not an archive at all: refused when it is opened, after the viewer file was
        // started.
        let foreign = dir.join("foreign.mcap");
        std::fs::write(&foreign, b"not an archive, not even MCAP").unwrap();
        // An archive damaged in its second half: refused after some frames were written.
        let damaged = dir.join("damaged.mcap");
        let mut broken = bytes.clone();
        let at = broken.len() * 2 / 3;
        for b in &mut broken[at..at + 64] {
            *b ^= 0x5a;
        }
        std::fs::write(&damaged, broken).unwrap();
        let out_dir = dir.join("out");
        for input in [foreign, damaged] {
            for (format, name) in FORMATS {
                let out = out_dir.join(name);
                let err = export_particles(
                    std::slice::from_ref(&input),
                    &AnalysisOptions::default(),
                    &every_frame(format),
                    &out,
                )
                .unwrap_err()
                .to_string();
                let file = input.file_name().unwrap().to_str().unwrap();
                assert!(err.contains(file), "{name}: {err}");
                let left = if out_dir.exists() {
                    names_in(&out_dir)
                } else {
                    Vec::new()
                };
                assert!(left.is_empty(), "{file} → {name}: {left:?}");
            }
        }
        // A file already under the name is kept as it was.
        std::fs::create_dir_all(&out_dir).unwrap();
        let out = out_dir.join("p.view.mcap");
        std::fs::write(&out, "an earlier export").unwrap();
        let export = every_frame(ExportFormat::Foxglove);
        let input = [dir.join("damaged.mcap")];
        export_particles(&input, &AnalysisOptions::default(), &export, &out).unwrap_err();
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "an earlier export");
        assert_eq!(names_in(&out_dir), ["p.view.mcap"]);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
