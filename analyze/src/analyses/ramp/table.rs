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
    Col::new(RULES[0], Value::Text(|r| r.1.square_neighbors.label())),
    Col::new(RULES[1], Value::Text(|r| r.1.hexagonal_neighbors.label())),
];

/// The ramp summary, one row per Γ level (steady-state frames of a measurement window
/// by default): fractions, A_c/A_p and temperatures; every mean `x` comes with `x_se`,
/// its standard error. The Lindemann ratios are in [`crate::analyses::lindemann::table::LINDEMANN`].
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
