//! Writing a run analysis to a directory: the tables, a provenance record
//! (`analysis.json`: inputs, tool version, every option, transition points, warnings)
//! and the figures. Also the per-particle export of selected frames.

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::error::{Error, Result};
use crate::phase::analyze_frame;
use crate::pipeline::{FrameSelection, RunAnalysis, RunOptions};
use crate::plot::{plot_levels, plot_profile, plot_snapshot};
use crate::ramp::transition_gammas;
use crate::read::RunFrames;
use crate::table::{
    TableFormat, TableStream, frames_table, levels_table, particles_table, profiles_table,
    write_table,
};

/// What [`write_report`] writes besides the tables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReportOptions {
    pub format: TableFormat,
    /// Whether to draw the figures (PNG).
    pub plots: bool,
    /// A_c/A_p above which a level counts as crystalline for the transition points.
    pub transition_threshold: f64,
}

impl Default for ReportOptions {
    fn default() -> Self {
        Self {
            format: TableFormat::Parquet,
            plots: true,
            transition_threshold: 0.05,
        }
    }
}

fn options_json(o: &RunOptions) -> serde_json::Value {
    let p = &o.phase;
    json!({
        "selection": match o.selection { FrameSelection::Measured => "measured", FrameSelection::All => "all" },
        "every": o.every,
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
        "lindemann": { "phase": o.lindemann.phase.name(), "bond_cutoff": o.lindemann.bond_cutoff },
    })
}

/// Writes `frames`, `levels`, `profiles` tables, `analysis.json` and (optionally)
/// `levels.png`, `profile.png`, `snapshot.png` into `dir` (created if needed). Returns
/// the files written.
pub fn write_report(
    analysis: &RunAnalysis,
    inputs: &[PathBuf],
    options: &RunOptions,
    report: &ReportOptions,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_owned(),
        source,
    })?;
    let ext = report.format.extension();
    let mut written = Vec::new();
    let mut table = |name: &str, mut df: polars::prelude::DataFrame| -> Result<()> {
        let path = dir.join(format!("{name}.{ext}"));
        write_table(&mut df, &path)?;
        written.push(path);
        Ok(())
    };
    table("frames", frames_table(&analysis.rows, &options.phase)?)?;
    table("levels", levels_table(&analysis.levels, &options.phase)?)?;
    table("profiles", profiles_table(&analysis.profiles)?)?;

    let (nucleation, melting) = transition_gammas(&analysis.levels, report.transition_threshold);
    let g = analysis.geometry;
    let record = json!({
        "tool": "analyze",
        "tool_version": env!("CARGO_PKG_VERSION"),
        "inputs": inputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "geometry": { "sigma": g.sigma, "mass": g.mass, "gap": g.gap, "region": format!("{:?}", g.region) },
        "options": options_json(options),
        "frames_read": analysis.frames_read,
        "frames_analysed": analysis.rows.len(),
        "repeated_frames_skipped": analysis.repeated_frames,
        "levels": analysis.levels.len(),
        "transition_threshold_area_fraction": report.transition_threshold,
        "nucleation_gamma": nucleation,
        "melting_gamma": melting,
        "warnings": analysis.warnings,
    });
    let path = dir.join("analysis.json");
    let text = serde_json::to_string_pretty(&record).expect("a JSON value serializes");
    std::fs::write(&path, text + "\n").map_err(|source| Error::Io {
        path: path.clone(),
        source,
    })?;
    written.push(path);

    if report.plots {
        let path = dir.join("levels.png");
        plot_levels(&analysis.levels, &path)?;
        written.push(path);
        if let Some(p) = &analysis.pooled_profile {
            let path = dir.join("profile.png");
            plot_profile(p, "Edge profile, all analysed frames", &path)?;
            written.push(path);
        }
        if let Some(a) = &analysis.largest_crystal {
            let path = dir.join("snapshot.png");
            plot_snapshot(a, &path)?;
            written.push(path);
        }
    }
    Ok(written)
}

/// Which frames [`export_particles`] writes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportOptions {
    pub selection: FrameSelection,
    /// Every n-th selected frame.
    pub every: usize,
    /// Time window, s (inclusive).
    pub from: f64,
    pub to: f64,
}

/// Writes one row per particle and exported frame (positions, velocities, phase, ψ₄,
/// ψ₆, coherences, layer, Voronoi area, cluster, edge distance) to `out`, streaming
/// frame by frame. Returns the number of frames written.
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
    let mut stream = TableStream::new(out)?;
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
        stream.write(&particles_table(&analyzed)?)?;
        written += 1;
    }
    stream.finish()?;
    if written == 0 {
        return Err(Error::NoFrames {
            accumulator: "export",
            reason: "no frame matched the selection and time window",
        });
    }
    Ok(written)
}
