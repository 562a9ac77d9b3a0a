//! The Lindemann analysis's tables: `lindemann` (one row per measurement window),
//! `lindemann_convergence` (per window length) and `lindemann_particles` (per measured
//! particle).

use polars::prelude::*;

use super::LevelRatio;
use crate::columns::{Col, TableDef, Value};
use crate::error::Result;
use crate::lindemann::{ConvergenceRow, CrystalLindemann, LindemannResult, ParticleLindemann};
use crate::ramp::LevelSummary;
use crate::table::LevelRow;

/// A row of [`LINDEMANN`]: a level and its ratios, or why it has none.
pub type LindemannRow = (LevelSummary, LevelRatio);

fn ratio(r: &LindemannRow) -> Option<&LindemannResult> {
    r.1.as_ref().ok()
}

fn crystal(r: &LindemannRow) -> Option<&CrystalLindemann> {
    ratio(r)?.crystal.as_ref()
}

const SQRT_2: f64 = std::f64::consts::SQRT_2;

const LINDEMANN_COLUMNS: &[Col<LindemannRow>] = &[
    Col::new(
        (
            "lindemann_classic",
            "1",
            "√⟨|δ|²⟩ / a, about the time-averaged sites, each crystallite's rigid motion removed",
        ),
        Value::OptReal(|r| ratio(r).map(|r| r.classic)),
    ),
    Col::new(
        (
            "lindemann_relative",
            "1",
            "γ_L = ⟨|Δu_i − Δu_j|²⟩ / (2a²) over bonds within a crystallite",
        ),
        Value::OptReal(|r| ratio(r).map(|r| r.relative)),
    ),
    Col::new(
        (
            "lindemann_classic_all",
            "1",
            "the classic ratio over every particle of the crystallites of the window's mean positions (null without one of min_crystallite)",
        ),
        Value::OptReal(|r| crystal(r).map(|c| c.classic)),
    ),
    Col::new(
        (
            "lindemann_relative_all",
            "1",
            "γ_L over every particle of the crystallites of the window's mean positions",
        ),
        Value::OptReal(|r| crystal(r).map(|c| c.relative)),
    ),
    Col::new(
        (
            "lindemann_classic_layer",
            "1",
            "lindemann_classic over the in-layer spacing √2 a instead of a",
        ),
        Value::OptReal(|r| ratio(r).map(|r| r.classic / SQRT_2)),
    ),
    Col::new(
        (
            "lindemann_classic_all_layer",
            "1",
            "lindemann_classic_all over the in-layer spacing √2 a instead of a",
        ),
        Value::OptReal(|r| crystal(r).map(|c| c.classic / SQRT_2)),
    ),
    Col::new(
        (
            "population_share",
            "1",
            "crystalline_particles / crystal_particles: the share of the crystal the population keeps",
        ),
        Value::OptReal(|r| ratio(r).and_then(|r| r.population_share())),
    ),
    Col::new(
        (
            "lattice_spacing",
            "m",
            "a, mean bond length between the time-averaged sites (projected: to the other layer's nearest site)",
        ),
        Value::OptReal(|r| ratio(r).map(|r| r.lattice_spacing)),
    ),
    Col::new(
        (
            "layer_spacing",
            "m",
            "√2 a, the spacing of each layer's own square lattice",
        ),
        Value::OptReal(|r| ratio(r).map(|r| r.lattice_spacing * SQRT_2)),
    ),
    Col::new(
        (
            "crystalline_particles",
            "count",
            "particles measured: square in at least min_share of the frames, in a crystallite",
        ),
        Value::OptCount(|r| ratio(r).map(|r| r.particles as u64)),
    ),
    Col::new(
        (
            "crystal_particles",
            "count",
            "particles of the square crystallites (at least min_crystallite) of the frame of the window's mean positions",
        ),
        Value::OptCount(|r| crystal(r).map(|c| c.particles as u64)),
    ),
    Col::new(
        (
            "fragment_particles",
            "count",
            "particles square often enough but in no crystallite of the minimum size",
        ),
        Value::OptCount(|r| ratio(r).map(|r| r.fragment_particles as u64)),
    ),
    Col::new(
        ("bonds", "count", "directed bonds of the relative ratio"),
        Value::OptCount(|r| ratio(r).map(|r| r.bonds as u64)),
    ),
    Col::new(
        (
            "crystallites",
            "count",
            "crystallites whose rigid motion was removed",
        ),
        Value::OptCount(|r| ratio(r).map(|r| r.crystallites as u64)),
    ),
    Col::new(
        (
            "spanning_crystallites",
            "count",
            "of those, crystallites that span the periodic box (cannot be made whole): only their drift was removed, not their rotation",
        ),
        Value::OptCount(|r| ratio(r).map(|r| r.spanning_crystallites as u64)),
    ),
    Col::new(
        (
            "crystallites_all",
            "count",
            "crystallites of the window's mean positions",
        ),
        Value::OptCount(|r| crystal(r).map(|c| c.crystallites as u64)),
    ),
    Col::new(
        (
            "spanning_crystallites_all",
            "count",
            "of those, crystallites that span the periodic box (drift removed, not rotation)",
        ),
        Value::OptCount(|r| crystal(r).map(|c| c.spanning_crystallites as u64)),
    ),
    Col::new(
        (
            "max_rotation",
            "rad",
            "largest rotation removed from a crystallite over the window",
        ),
        Value::OptReal(|r| ratio(r).map(|r| r.max_rotation)),
    ),
    Col::new(
        (
            "max_drift",
            "m",
            "largest centroid displacement removed from a crystallite over the window",
        ),
        Value::OptReal(|r| ratio(r).map(|r| r.max_drift)),
    ),
    Col::new(
        (
            "crystallite_splits",
            "count",
            "crystallite splits in the window",
        ),
        Value::OptCount(|r| ratio(r).map(|r| r.splits() as u64)),
    ),
    Col::new(
        (
            "crystallite_merges",
            "count",
            "crystallite merges in the window",
        ),
        Value::OptCount(|r| ratio(r).map(|r| r.merges() as u64)),
    ),
    Col::new(
        (
            "crystallite_events",
            "text",
            "the splits and merges: kind, time (s), crystallite numbers",
        ),
        Value::Text(|r| r.1.as_ref().map(events_text).unwrap_or_default()),
    ),
    Col::new(
        (
            "lindemann_note",
            "text",
            "why the level has no ratio (empty when it has one)",
        ),
        Value::Text(|r| r.1.as_ref().err().cloned().unwrap_or_default()),
    ),
];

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
pub const LINDEMANN: TableDef<LindemannRow> = TableDef {
    name: "lindemann",
    rows: "one row per measurement window (Γ level)",
    columns: &[&LindemannRow::LEVEL, LINDEMANN_COLUMNS],
};

/// The [`LINDEMANN`] table of these levels and their ratios (one per level).
pub fn lindemann_table(levels: &[LevelSummary], ratios: &[LevelRatio]) -> Result<DataFrame> {
    let rows: Vec<LindemannRow> = levels.iter().cloned().zip(ratios.iter().cloned()).collect();
    LINDEMANN.build(&rows)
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
                crate::columns::recorded_time(e.time),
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

/// A row of [`LINDEMANN_CONVERGENCE`]: a level and one sub-window length.
pub type ConvergenceTableRow = (LevelSummary, ConvergenceRow);

/// The Lindemann ratios of every level against sub-window length: one row per (level,
/// length), the full window first (see [`crate::lindemann`], "Convergence").
pub const LINDEMANN_CONVERGENCE: TableDef<ConvergenceTableRow> = TableDef {
    name: "lindemann_convergence",
    rows: "one row per (level, sub-window length), the full window first",
    columns: &[
        &ConvergenceTableRow::ROW_LEVEL,
        &[
            Col::new(
                ("window_frames", "count", "frames per sub-window"),
                Value::Count(|r| r.1.frames as u64),
            ),
            Col::new(
                ("window_duration", "s", "mean duration of the sub-windows"),
                Value::Real(|r| r.1.duration),
            ),
            Col::new(
                ("windows", "count", "sub-windows of this length"),
                Value::Count(|r| r.1.windows as u64),
            ),
            Col::new(
                ("windows_measured", "count", "sub-windows that gave a ratio"),
                Value::Count(|r| r.1.measured as u64),
            ),
            Col::new(
                (
                    "lindemann_classic",
                    "1",
                    "mean classic ratio over the measured sub-windows",
                ),
                Value::OptReal(|r| r.1.classic),
            ),
            Col::new(
                (
                    "lindemann_relative",
                    "1",
                    "mean γ_L over the measured sub-windows",
                ),
                Value::OptReal(|r| r.1.relative),
            ),
            Col::new(
                (
                    "windows_measured_all",
                    "count",
                    "sub-windows that gave the ratios of every particle of the window's crystal",
                ),
                Value::Count(|r| r.1.measured_all as u64),
            ),
            Col::new(
                (
                    "lindemann_classic_all",
                    "1",
                    "mean classic ratio over those sub-windows, every particle of the crystallites of the whole window's mean positions",
                ),
                Value::OptReal(|r| r.1.classic_all),
            ),
            Col::new(
                (
                    "lindemann_relative_all",
                    "1",
                    "mean γ_L over those sub-windows, the same particles",
                ),
                Value::OptReal(|r| r.1.relative_all),
            ),
        ],
    ],
};

/// The [`LINDEMANN_CONVERGENCE`] table of these levels and their ratios.
pub fn lindemann_convergence_table(
    levels: &[LevelSummary],
    ratios: &[LevelRatio],
) -> Result<DataFrame> {
    let rows: Vec<ConvergenceTableRow> = levels
        .iter()
        .zip(ratios)
        .filter_map(|(l, r)| r.as_ref().ok().map(|r| (l, r)))
        .flat_map(|(l, r)| r.convergence.iter().map(move |c| (l.clone(), *c)))
        .collect();
    LINDEMANN_CONVERGENCE.build(&rows)
}

/// A row of [`LINDEMANN_PARTICLES`]: a level and one measured particle.
pub type ParticleRow = (LevelSummary, ParticleLindemann);

/// Per-window, per-particle Lindemann ratios: one row per (level, measured particle).
pub const LINDEMANN_PARTICLES: TableDef<ParticleRow> = TableDef {
    name: "lindemann_particles",
    rows: "one row per (level, measured particle)",
    columns: &[
        &ParticleRow::ROW_LEVEL,
        &[
            Col::new(
                ("id", "count", "particle id"),
                Value::Count(|r| r.1.id as u64),
            ),
            Col::new(
                ("crystallite", "count", "the particle's crystallite number"),
                Value::Count(|r| r.1.crystallite as u64),
            ),
            Col::new(
                (
                    "crystallite_spans_box",
                    "bool",
                    "its crystallite spans the periodic box: only its drift was removed",
                ),
                Value::Bool(|r| r.1.crystallite_spans_box),
            ),
            Col::new(
                (
                    "square_share",
                    "1",
                    "share of the window's frames in which the particle was square",
                ),
                Value::Real(|r| r.1.square_share),
            ),
            Col::new(
                ("lindemann_classic", "1", "√⟨|δ_i|²⟩_t / a"),
                Value::Real(|r| r.1.classic),
            ),
            Col::new(
                (
                    "lindemann_relative",
                    "1",
                    "T/(T−1)⟨|δ_i − δ_j|²⟩/a² over the particle's bonds (null without a bond)",
                ),
                Value::OptReal(|r| r.1.relative),
            ),
            Col::new(
                ("bonds", "count", "bonds of the particle"),
                Value::Count(|r| r.1.bonds as u64),
            ),
            Col::new(
                ("x", "m", "time-averaged position x"),
                Value::Real(|r| r.1.position[0]),
            ),
            Col::new(
                ("y", "m", "time-averaged position y"),
                Value::Real(|r| r.1.position[1]),
            ),
        ],
    ],
};

/// The [`LINDEMANN_PARTICLES`] table of these levels and their ratios.
pub fn lindemann_particles_table(
    levels: &[LevelSummary],
    ratios: &[LevelRatio],
) -> Result<DataFrame> {
    let rows: Vec<ParticleRow> = levels
        .iter()
        .zip(ratios)
        .filter_map(|(l, r)| r.as_ref().ok().map(|r| (l, r)))
        .flat_map(|(l, r)| r.per_particle.iter().map(move |p| (l.clone(), *p)))
        .collect();
    LINDEMANN_PARTICLES.build(&rows)
}
