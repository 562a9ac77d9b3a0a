//! The Lindemann analysis's tables: `lindemann` (one row per measurement window),
//! `lindemann_convergence` (per window length) and `lindemann_particles` (per measured
//! particle).

use polars::prelude::*;

use super::LevelRatio;
use crate::error::Result;
use crate::ramp::LevelSummary;

/// A level and its Lindemann ratios (or why it has none).
pub type RatedLevel<'a> = (&'a LevelSummary, &'a LevelRatio);
use crate::table::{
    build, col, col_bool, col_opt, col_str, col_u64, level_columns, row_level_columns,
};

/// One row per measurement window (Γ level): the classic Lindemann ratio (about the
/// time-averaged sites, each crystallite's rigid motion removed) and the relative one
/// γ_L, the lattice spacing a used, the particles measured (square in at least
/// `min_share` of the window's frames, see [`crate::lindemann`]), the crystallites fitted
/// (those spanning the periodic box counted apart: only their drift was removed) with
/// the largest rotation and drift removed, and their splits and merges (counts, and
/// `crystallite_events` saying when and which). Beside them, the same ratios over every
/// particle of the crystallites of the window's mean positions (`_all`), and the
/// population's share of those particles. The spacing a is the projected one (a
/// particle to its nearest neighbour in the other layer, seen from above); the
/// `_layer` ratios are the classic ones over the in-layer spacing √2 a
/// (`layer_spacing`), the spacing of each layer's own square lattice. Levels without ratios have nulls and say why
/// in `lindemann_note`.
pub fn lindemann_table(rated: &[RatedLevel]) -> Result<DataFrame> {
    let levels: Vec<LevelSummary> = rated.iter().map(|(l, _)| (*l).clone()).collect();
    let lind = |g: &dyn Fn(&crate::LindemannResult) -> f64| {
        rated
            .iter()
            .map(|(_, l)| l.as_ref().ok().map(g))
            .collect::<Vec<_>>()
    };
    let count = |name: &str, g: &dyn Fn(&crate::LindemannResult) -> usize| -> Column {
        Series::new(
            name.into(),
            rated
                .iter()
                .map(|(_, l)| l.as_ref().ok().map(|r| g(r) as u64))
                .collect::<Vec<_>>(),
        )
        .into()
    };
    let crystal = |g: &dyn Fn(&crate::CrystalLindemann) -> f64| {
        rated
            .iter()
            .map(|(_, l)| l.as_ref().ok().and_then(|r| r.crystal.as_ref().map(g)))
            .collect::<Vec<_>>()
    };
    let crystal_count = |name: &str, g: &dyn Fn(&crate::CrystalLindemann) -> usize| -> Column {
        let values: Vec<Option<u64>> = rated
            .iter()
            .map(|(_, l)| {
                let r = l.as_ref().ok()?;
                r.crystal.as_ref().map(|c| g(c) as u64)
            })
            .collect();
        Series::new(name.into(), values).into()
    };
    let mut columns = level_columns(&levels);
    columns.extend([
        col_opt("lindemann_classic", lind(&|r| r.classic)),
        col_opt("lindemann_relative", lind(&|r| r.relative)),
        col_opt("lindemann_classic_all", crystal(&|c| c.classic)),
        col_opt("lindemann_relative_all", crystal(&|c| c.relative)),
        col_opt(
            "lindemann_classic_layer",
            lind(&|r| r.classic / std::f64::consts::SQRT_2),
        ),
        col_opt(
            "lindemann_classic_all_layer",
            crystal(&|c| c.classic / std::f64::consts::SQRT_2),
        ),
        col_opt(
            "population_share",
            rated
                .iter()
                .map(|(_, l)| l.as_ref().ok().and_then(|r| r.population_share()))
                .collect(),
        ),
        col_opt("lattice_spacing", lind(&|r| r.lattice_spacing)),
        col_opt(
            "layer_spacing",
            lind(&|r| r.lattice_spacing * std::f64::consts::SQRT_2),
        ),
        count("crystalline_particles", &|r| r.particles),
        crystal_count("crystal_particles", &|c| c.particles),
        count("fragment_particles", &|r| r.fragment_particles),
        count("bonds", &|r| r.bonds),
        count("crystallites", &|r| r.crystallites),
        count("spanning_crystallites", &|r| r.spanning_crystallites),
        crystal_count("crystallites_all", &|c| c.crystallites),
        crystal_count("spanning_crystallites_all", &|c| c.spanning_crystallites),
        col_opt("max_rotation", lind(&|r| r.max_rotation)),
        col_opt("max_drift", lind(&|r| r.max_drift)),
        count("crystallite_splits", &|r| r.splits()),
        count("crystallite_merges", &|r| r.merges()),
        col_str(
            "crystallite_events",
            rated
                .iter()
                .map(|(_, l)| l.as_ref().map(events_text).unwrap_or_default())
                .collect(),
        ),
        col_str(
            "lindemann_note",
            rated
                .iter()
                .map(|(_, l)| l.as_ref().err().cloned().unwrap_or_default())
                .collect(),
        ),
    ]);
    build("lindemann", columns)
}

/// The splits and merges of a window as text, "split t=1.25: 0→3; merge t=1.5: 3→0",
/// the first [`EVENTS_LISTED`] of them and how many more.
fn events_text(r: &crate::LindemannResult) -> String {
    let mut parts: Vec<String> = r
        .events
        .iter()
        .take(EVENTS_LISTED)
        .map(|e| {
            format!(
                "{} t={}: {}→{}",
                e.event.kind.name(),
                e.time,
                e.event.from,
                e.event.into
            )
        })
        .collect();
    if r.events.len() > EVENTS_LISTED {
        parts.push(format!("… {} more", r.events.len() - EVENTS_LISTED));
    }
    parts.join("; ")
}

/// How many crystallite events a `lindemann` row lists.
pub const EVENTS_LISTED: usize = 20;

/// The Lindemann ratios of every level against sub-window length: one row per (level,
/// length), the full window first (see [`crate::lindemann`], "Convergence").
pub fn lindemann_convergence_table(rated: &[RatedLevel]) -> Result<DataFrame> {
    let rows: Vec<(&LevelSummary, &crate::ConvergenceRow)> = rated
        .iter()
        .filter_map(|(l, r)| r.as_ref().ok().map(|r| (*l, r)))
        .flat_map(|(l, r)| r.convergence.iter().map(move |c| (l, c)))
        .collect();
    let u = |g: &dyn Fn(&crate::ConvergenceRow) -> usize| {
        rows.iter().map(|(_, c)| g(c) as u64).collect::<Vec<_>>()
    };
    let ratio = |g: &dyn Fn(&crate::ConvergenceRow) -> Option<f64>| {
        rows.iter().map(|(_, c)| g(c)).collect::<Vec<_>>()
    };
    let mut columns = row_level_columns(rows.iter().map(|(l, _)| *l));
    columns.extend([
        col_u64("window_frames", u(&|c| c.frames)),
        col(
            "window_duration",
            rows.iter().map(|(_, c)| c.duration).collect::<Vec<_>>(),
        ),
        col_u64("windows", u(&|c| c.windows)),
        col_u64("windows_measured", u(&|c| c.measured)),
        col_opt("lindemann_classic", ratio(&|c| c.classic)),
        col_opt("lindemann_relative", ratio(&|c| c.relative)),
        col_u64("windows_measured_all", u(&|c| c.measured_all)),
        col_opt("lindemann_classic_all", ratio(&|c| c.classic_all)),
        col_opt("lindemann_relative_all", ratio(&|c| c.relative_all)),
    ]);
    build("lindemann_convergence", columns)
}

/// Per-window, per-particle Lindemann ratios: one row per (level, measured particle).
pub fn lindemann_particles_table(rated: &[RatedLevel]) -> Result<DataFrame> {
    let rows: Vec<(&LevelSummary, &crate::ParticleLindemann)> = rated
        .iter()
        .filter_map(|(l, r)| r.as_ref().ok().map(|r| (*l, r)))
        .flat_map(|(l, r)| r.per_particle.iter().map(move |p| (l, p)))
        .collect();
    let f = |g: &dyn Fn(&crate::ParticleLindemann) -> f64| {
        rows.iter().map(|(_, p)| g(p)).collect::<Vec<_>>()
    };
    let mut columns = row_level_columns(rows.iter().map(|(l, _)| *l));
    columns.extend([
        col_u64("id", rows.iter().map(|(_, p)| p.id as u64).collect()),
        col_u64(
            "crystallite",
            rows.iter().map(|(_, p)| p.crystallite as u64).collect(),
        ),
        col_bool(
            "crystallite_spans_box",
            rows.iter().map(|(_, p)| p.crystallite_spans_box).collect(),
        ),
        col("square_share", f(&|p| p.square_share)),
        col("lindemann_classic", f(&|p| p.classic)),
        col_opt(
            "lindemann_relative",
            rows.iter().map(|(_, p)| p.relative).collect(),
        ),
        col_u64("bonds", rows.iter().map(|(_, p)| p.bonds as u64).collect()),
        col("x", f(&|p| p.position[0])),
        col("y", f(&|p| p.position[1])),
    ]);
    build("lindemann_particles", columns)
}
