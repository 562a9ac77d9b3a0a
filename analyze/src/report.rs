//! Writing a run analysis to a directory: the tables, a provenance record
//! (`analysis.json`: inputs, tool version, every option, transition points, warnings)
//! and the figures. Also the per-particle export of selected frames.

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::columns::Units;
use crate::error::{Error, Result};
use crate::extxyz::{ExtxyzWriter, LengthUnit};
use crate::phase::analyze_frame;
use crate::pipeline::{FrameSelection, RunAnalysis, RunOptions};
use crate::plot::{drive_phase_note, plot_levels, plot_profiles, plot_snapshot, plot_timeline};
use crate::ramp::{disappearance, transition_gammas};
use crate::read::{ProtocolKind, RunFrames};
use crate::step::step_response;
use crate::table::{
    TableFormat, TableStream, frames_table, lindemann_convergence_table, lindemann_particles_table,
    lindemann_table, particles_table, profile_table, ramp_table, write_table_in,
};
use crate::view::ViewWriter;

/// Both table formats, the default of [`ReportOptions::formats`].
pub const BOTH_FORMATS: &[TableFormat] = &[TableFormat::Parquet, TableFormat::Csv];

/// How [`write_report`] writes its tables, and what it writes besides them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReportOptions {
    /// Each table is written once per format, same columns. Default both.
    pub formats: &'static [TableFormat],
    /// Whether to draw the figures (each as PNG and SVG).
    pub plots: bool,
    /// A_c/A_p above which a level counts as crystalline for the transition points.
    pub transition_threshold: f64,
    /// Units of the tables ([`crate::columns`]). Default SI.
    pub units: Units,
}

impl Default for ReportOptions {
    fn default() -> Self {
        Self {
            formats: BOTH_FORMATS,
            plots: true,
            transition_threshold: 0.05,
            units: Units::Si,
        }
    }
}

fn options_json(o: &RunOptions) -> serde_json::Value {
    let p = &o.phase;
    json!({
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
        "profile": { "bin_width_sigma": o.profile.bin_width, "min_sigma": o.profile.min, "max_sigma": o.profile.max },
        "lindemann": {
            "phase": "square",
            "min_share": o.lindemann.min_share,
            "bond_cutoff_lattice_spacings": o.lindemann.bond_cutoff,
            "min_crystallite": o.lindemann.min_crystallite,
            "min_particles": o.lindemann.min_particles,
            "min_frames": o.lindemann.min_frames,
        },
    })
}

/// Writes into `dir` (created if needed), for the chosen analyses
/// ([`RunOptions::analyses`]), the tables `frames`, `profile`, `lindemann` (with
/// `lindemann_convergence` and `lindemann_particles`), `ramp` in
/// every format of `report.formats`, `analysis.json`, and (optionally) the figures,
/// each as PNG and SVG: `area_vs_time` (frames), `area_vs_gamma` (ramp), `profile`
/// (profile) and `snapshot`. Returns the files written.
pub fn write_report(
    analysis: &RunAnalysis,
    inputs: &[PathBuf],
    options: &RunOptions,
    report: &ReportOptions,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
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
    let mut table = |name: &str, mut df: polars::prelude::DataFrame| -> Result<()> {
        for format in report.formats {
            let path = dir.join(format!("{name}.{}", format.extension()));
            write_table_in(&mut df, &path, &report.units)?;
            written.push(path);
        }
        Ok(())
    };
    if chosen.frames {
        table("frames", frames_table(&analysis.rows, &options.phase)?)?;
    }
    if chosen.profile {
        table(
            "profile",
            profile_table(&analysis.profiles, &analysis.levels)?,
        )?;
    }
    if chosen.lindemann {
        table("lindemann", lindemann_table(&analysis.levels)?)?;
        table(
            "lindemann_convergence",
            lindemann_convergence_table(&analysis.levels)?,
        )?;
        table(
            "lindemann_particles",
            lindemann_particles_table(&analysis.levels)?,
        )?;
    }
    if chosen.ramp {
        table("ramp", ramp_table(&analysis.levels, &options.phase)?)?;
    }

    let g = analysis.geometry;
    // Nucleation and melting Γ are readings of a ramp; a step has its own.
    let is_ramp = g.protocol == ProtocolKind::Ramp;
    let (nucleation, melting) = if chosen.ramp && is_ramp {
        transition_gammas(&analysis.levels, report.transition_threshold)
    } else {
        (None, None)
    };
    let ramp_reading = if chosen.ramp && is_ramp {
        let steady = analysis
            .rows
            .iter()
            .filter(|r| r.measuring)
            .map(|r| r.level)
            .collect::<std::collections::BTreeSet<_>>()
            .len();
        let gone = disappearance(&analysis.levels, report.transition_threshold);
        json!({
            "levels": analysis.levels.len(),
            "levels_reaching_steady_state": steady,
            "disappearance": gone.map(|d| json!({
                "gamma_max": d.gamma_max,
                "max_area_fraction": d.max_area_fraction,
                "gamma_gone": d.gamma_gone,
                "width": d.width,
                "levels": d.levels,
            })),
            "disappearance_note": if gone.is_some() {
                "from the level of largest mean A_c/A_p to the first later level below the threshold".to_owned()
            } else {
                "the square phase did not fall below the threshold after its maximum".to_owned()
            },
        })
    } else {
        serde_json::Value::Null
    };
    let step = match g.protocol {
        ProtocolKind::Step {
            gamma,
            gamma_after,
            step_time,
        } if chosen.frames => {
            let r = step_response(&analysis.rows, gamma, gamma_after, step_time);
            let last = r.after.last().map(|a| a.0);
            let not_yet = |t: Option<f64>| match (t, last) {
                (Some(_), _) => serde_json::Value::Null,
                (None, Some(l)) => json!(format!(
                    "not reached by the last analysed frame, {l} s after the step"
                )),
                (None, None) => {
                    json!("no analysed frame after the step (use --all-frames for the transient)")
                }
            };
            json!({
                "gamma": r.gamma,
                "gamma_after": r.gamma_after,
                "step_time": r.step_time,
                "reference_area_fraction": r.reference,
                "time_to_half": r.time_to_half,
                "time_to_half_note": not_yet(r.time_to_half),
                "time_to_zero": r.time_to_zero,
                "time_to_zero_note": not_yet(r.time_to_zero),
                "area_fraction_after": r.after.iter().map(|a| json!({"t_after_step": a.0, "square_area_fraction": a.1})).collect::<Vec<_>>(),
            })
        }
        _ => serde_json::Value::Null,
    };
    let region = match g.region {
        crate::PlaneBox::Periodic { lx, ly } => json!({ "kind": "periodic", "lx": lx, "ly": ly }),
        crate::PlaneBox::Disk { diameter } => json!({ "kind": "disk", "diameter": diameter }),
    };
    let record = json!({
        "tool": "analyze",
        "tool_version": env!("CARGO_PKG_VERSION"),
        "inputs": inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "geometry": { "sigma": g.sigma, "mass": g.mass, "gap": g.gap, "region": region },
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
        "nucleation_gamma": nucleation,
        "melting_gamma": melting,
        "ramp_reading": ramp_reading,
        "step_response": step,
        "figures_not_drawn": figures_not_drawn(analysis, options, report)
            .into_iter()
            .map(|(f, why)| json!({ "figure": f, "reason": why }))
            .collect::<Vec<_>>(),
        "warnings": analysis.warnings,
    });
    let mut record = record;
    without_negative_zero(&mut record);
    let path = dir.join("analysis.json");
    let text = serde_json::to_string_pretty(&record).expect("a JSON value serializes");
    std::fs::write(&path, text + "\n").map_err(|source| Error::Io {
        path: path.clone(),
        source,
    })?;
    written.push(path);

    if report.plots {
        let not_drawn = figures_not_drawn(analysis, options, report);
        let drawn = |figure: &str| !not_drawn.iter().any(|(f, _)| *f == figure);
        // The profile's frames are the tables' frames of the levels with an edge.
        let profile_phases: Vec<f64> = analysis
            .rows
            .iter()
            .filter(|r| analysis.profiles.iter().any(|p| p.0 == r.level))
            .map(|r| r.drive_phase)
            .collect();
        let profile_note = format!(
            "{} frames of the tables' selection ({}); {}",
            profile_phases.len(),
            selection_note(options.selection),
            drive_phase_note(&profile_phases)
        );
        for ext in ["png", "svg"] {
            if chosen.frames && drawn("area_vs_time") {
                let path = dir.join(format!("area_vs_time.{ext}"));
                plot_timeline(&analysis.timeline, &path)?;
                written.push(path);
            }
            if chosen.ramp && drawn("area_vs_gamma") {
                let path = dir.join(format!("area_vs_gamma.{ext}"));
                plot_levels(&analysis.levels, &path)?;
                written.push(path);
            }
            if chosen.profile && drawn("profile") {
                let path = dir.join(format!("profile.{ext}"));
                plot_profiles(&analysis.profiles, &profile_note, &path)?;
                written.push(path);
            }
            if let Some(a) = &analysis.largest_crystal {
                let path = dir.join(format!("snapshot.{ext}"));
                plot_snapshot(a, &path)?;
                written.push(path);
            }
        }
    }
    Ok(written)
}

/// Why `area_vs_gamma` has nothing to show, if it has not: a run that is not a ramp
/// (a step would get a straight line between its two Γ), or fewer than two levels.
fn area_vs_gamma_reason(analysis: &RunAnalysis) -> Option<String> {
    let protocol = analysis.geometry.protocol;
    if protocol != ProtocolKind::Ramp {
        return Some(format!(
            "the run's protocol is {}, not a ramp: A_c/A_p against Γ is a ramp's reading",
            protocol.name()
        ));
    }
    let gammas = analysis
        .levels
        .iter()
        .map(|l| l.gamma.to_bits())
        .collect::<std::collections::BTreeSet<_>>();
    (gammas.len() < 2).then(|| format!("{} Γ value(s): a curve needs two", gammas.len()))
}

/// The figures [`write_report`] leaves out although their analysis was chosen, with the
/// reason (printed by `analyze run`, and listed in `analysis.json`).
pub fn figures_not_drawn(
    analysis: &RunAnalysis,
    options: &RunOptions,
    report: &ReportOptions,
) -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    if !report.plots {
        return out;
    }
    if options.analyses.frames && analysis.timeline.is_empty() {
        out.push((
            "area_vs_time",
            "the run was analysed without its timeline (RunOptions::timeline off)".to_owned(),
        ));
    }
    if options.analyses.ramp
        && let Some(why) = area_vs_gamma_reason(analysis)
    {
        out.push(("area_vs_gamma", why));
    }
    if options.analyses.profile && analysis.profiles.is_empty() {
        out.push((
            "profile",
            "no level had a crystal edge (no square cluster with a boundary)".to_owned(),
        ));
    }
    out
}

/// Which frames the tables use, in words.
fn selection_note(selection: FrameSelection) -> &'static str {
    match selection {
        FrameSelection::Measured => "measurement windows only, the steady state",
        FrameSelection::All => "every frame (--all-frames)",
    }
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
/// cluster, edge distance), as extended XYZ, one block per frame, or as a Foxglove
/// viewer file ([`crate::view`]). Returns the number
/// of frames written.
pub fn export_particles(
    paths: &[PathBuf],
    options: &RunOptions,
    export: &ExportOptions,
    out: &Path,
) -> Result<u64> {
    if export.every == 0 {
        return Err(Error::InvalidParameter {
            name: "every",
            value: 0.0,
            allowed: "≥ 1",
        });
    }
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
    let mut sink = match format {
        ExportFormat::Table(f) => {
            Sink::Table(TableStream::with_format(out, f).in_units(export.units))
        }
        ExportFormat::Extxyz => Sink::Extxyz(ExtxyzWriter::new(out, export.lengths, export.units)),
        ExportFormat::Foxglove => {
            if paths.iter().any(|p| p.as_path() == out) {
                return Err(Error::OutputFormat {
                    path: out.to_owned(),
                    allowed: "a file other than the run's own archives",
                });
            }
            Sink::Foxglove(ViewWriter::new(out, export.units)?)
        }
    };
    let (mut selected, mut written) = (0u64, 0u64);
    for stamped in RunFrames::open(paths)? {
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
    match sink {
        Sink::Table(t) => t.finish()?,
        Sink::Extxyz(x) => x.finish()?,
        Sink::Foxglove(v) => v.finish()?,
    };
    if written == 0 {
        return Err(Error::NoFrames {
            accumulator: "export",
            reason: "no frame matched the selection and time window",
        });
    }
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
