//! The `ramp` table: one row per Γ level.

use polars::prelude::DataFrame;

use crate::columns::{Col, RULES, TableDef, Value};
use crate::error::Result;
use crate::phase::PhaseParams;
use crate::ramp::{LevelSummary, MeanSe};
use crate::table::LevelRow;

/// A row of [`RAMP`]: a level, and the phase parameters its frames were analysed with.
pub type RampRow = (LevelSummary, PhaseParams);

const SE: &str =
    "standard error of the mean before it, s/√n over frames (a lower bound: frames are correlated)";

fn mean(m: Option<MeanSe>) -> Option<f64> {
    m.map(|m| m.mean)
}

/// The frames a mean is over (0 without one).
fn frames(m: Option<MeanSe>) -> u64 {
    m.map_or(0, |m| m.count as u64)
}

/// The standard error, null if not finite (a single frame).
fn se(m: Option<MeanSe>) -> Option<f64> {
    m.map(|m| m.std_error).filter(|s| s.is_finite())
}

/// The level's means and their standard errors.
const MEANS: &[Col<RampRow>] = &[
    Col::new(
        ("square_fraction", "1", "mean share of square particles"),
        Value::OptReal(|r| mean(Some(r.0.square_fraction))),
    ),
    Col::new(
        ("square_fraction_se", "1", SE),
        Value::OptReal(|r| se(Some(r.0.square_fraction))),
    ),
    Col::new(
        (
            "hexagonal_fraction",
            "1",
            "mean share of hexagonal particles",
        ),
        Value::OptReal(|r| mean(Some(r.0.hexagonal_fraction))),
    ),
    Col::new(
        ("hexagonal_fraction_se", "1", SE),
        Value::OptReal(|r| se(Some(r.0.hexagonal_fraction))),
    ),
    Col::new(
        ("liquid_fraction", "1", "mean share of liquid particles"),
        Value::OptReal(|r| mean(Some(r.0.liquid_fraction))),
    ),
    Col::new(
        ("liquid_fraction_se", "1", SE),
        Value::OptReal(|r| se(Some(r.0.liquid_fraction))),
    ),
    Col::new(
        ("square_area_fraction", "1", "mean A_c / A_p"),
        Value::OptReal(|r| mean(Some(r.0.square_area_fraction))),
    ),
    Col::new(
        ("square_area_fraction_se", "1", SE),
        Value::OptReal(|r| se(Some(r.0.square_area_fraction))),
    ),
    Col::new(
        (
            "largest_cluster_area_fraction",
            "1",
            "mean area of the largest square cluster over A_p",
        ),
        Value::OptReal(|r| mean(Some(r.0.largest_cluster_area_fraction))),
    ),
    Col::new(
        ("largest_cluster_area_fraction_se", "1", SE),
        Value::OptReal(|r| se(Some(r.0.largest_cluster_area_fraction))),
    ),
    Col::new(
        (
            "t_xy_all",
            "J",
            "mean in-plane temperature of all particles",
        ),
        Value::OptReal(|r| mean(r.0.t_xy_all)),
    ),
    Col::new(
        ("t_xy_all_se", "J", SE),
        Value::OptReal(|r| se(r.0.t_xy_all)),
    ),
    Col::new(
        ("t_z_all", "J", "mean vertical temperature of all particles"),
        Value::OptReal(|r| mean(r.0.t_z_all)),
    ),
    Col::new(("t_z_all_se", "J", SE), Value::OptReal(|r| se(r.0.t_z_all))),
    Col::new(
        (
            "t_all_frames",
            "count",
            "frames the t_xy_all and t_z_all means are over: those with at least 10 particles (a frame with fewer has no temperature)",
        ),
        Value::Count(|r| frames(r.0.t_xy_all)),
    ),
    Col::new(
        (
            "t_xy_square",
            "J",
            "mean in-plane temperature of the square particles",
        ),
        Value::OptReal(|r| mean(r.0.t_xy_square)),
    ),
    Col::new(
        ("t_xy_square_se", "J", SE),
        Value::OptReal(|r| se(r.0.t_xy_square)),
    ),
    Col::new(
        (
            "t_z_square",
            "J",
            "mean vertical temperature of the square particles",
        ),
        Value::OptReal(|r| mean(r.0.t_z_square)),
    ),
    Col::new(
        ("t_z_square_se", "J", SE),
        Value::OptReal(|r| se(r.0.t_z_square)),
    ),
    Col::new(
        (
            "t_square_frames",
            "count",
            "frames the t_xy_square and t_z_square means are over: those with at least 10 square particles (a frame with fewer has no temperature)",
        ),
        Value::Count(|r| frames(r.0.t_xy_square)),
    ),
    Col::new(
        (
            "t_xy_liquid",
            "J",
            "mean in-plane temperature of the liquid particles",
        ),
        Value::OptReal(|r| mean(r.0.t_xy_liquid)),
    ),
    Col::new(
        ("t_xy_liquid_se", "J", SE),
        Value::OptReal(|r| se(r.0.t_xy_liquid)),
    ),
    Col::new(
        (
            "t_z_liquid",
            "J",
            "mean vertical temperature of the liquid particles",
        ),
        Value::OptReal(|r| mean(r.0.t_z_liquid)),
    ),
    Col::new(
        ("t_z_liquid_se", "J", SE),
        Value::OptReal(|r| se(r.0.t_z_liquid)),
    ),
    Col::new(
        (
            "t_liquid_frames",
            "count",
            "frames the t_xy_liquid and t_z_liquid means are over: those with at least 10 liquid particles (a frame with fewer has no temperature)",
        ),
        Value::Count(|r| frames(r.0.t_xy_liquid)),
    ),
    Col::new(RULES[0], Value::Text(|r| r.1.square_neighbors.label())),
    Col::new(RULES[1], Value::Text(|r| r.1.hexagonal_neighbors.label())),
];

/// The ramp summary, one row per Γ level (steady-state frames of a measurement window
/// by default): fractions, A_c/A_p and temperatures; every mean `x` comes with `x_se`,
/// its standard error, and each group's temperatures with the frames they are over
/// (`t_square_frames`, …: a frame whose group has fewer than
/// [`crate::temperature::MIN_PARTICLES`] particles has no temperature, and the mean
/// skips it). The Lindemann ratios are in [`crate::analyses::lindemann::table::LINDEMANN`].
pub const RAMP: TableDef<RampRow> = TableDef {
    name: "ramp",
    rows: "one row per Γ level",
    columns: &[&RampRow::LEVEL, MEANS],
};

/// The ramp summary ([`RAMP`]).
pub fn ramp_table(levels: &[LevelSummary], params: &PhaseParams) -> Result<DataFrame> {
    let rows: Vec<RampRow> = levels.iter().map(|l| (l.clone(), *params)).collect();
    RAMP.build(&rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_groups_temperatures_say_how_many_frames_they_are_over() {
        let m = |v: &[f64]| MeanSe::of(v);
        let one = m(&[0.5]).unwrap();
        let level = LevelSummary {
            level: 0,
            stage: None,
            gamma: 2.0,
            frames: 4,
            time_start: 0.0,
            time_end: 0.3,
            drive_phase: 0.0,
            drive_phase_spread: 0.0,
            square_fraction: one,
            hexagonal_fraction: one,
            liquid_fraction: one,
            square_area_fraction: one,
            largest_cluster_area_fraction: one,
            t_xy_all: m(&[1.0, 2.0, 3.0, 4.0]),
            t_z_all: m(&[1.0, 2.0, 3.0, 4.0]),
            // Two of the four frames had at least 10 square particles.
            t_xy_square: m(&[1.0, 3.0]),
            t_z_square: m(&[2.0, 4.0]),
            t_xy_liquid: None,
            t_z_liquid: None,
        };
        let df = ramp_table(&[level], &PhaseParams::default()).unwrap();
        let count = |c: &str| df.column(c).unwrap().u64().unwrap().get(0);
        assert_eq!(count("t_all_frames"), Some(4));
        assert_eq!(count("t_square_frames"), Some(2));
        assert_eq!(count("t_liquid_frames"), Some(0));
        let real = |c: &str| df.column(c).unwrap().f64().unwrap().get(0);
        assert_eq!(real("t_xy_square"), Some(2.0));
        assert_eq!((real("t_xy_liquid"), real("t_xy_liquid_se")), (None, None));
    }
}
