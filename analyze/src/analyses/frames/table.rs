//! The `frames` table: one row per analysed frame of the tables' selection.

use polars::prelude::DataFrame;

use crate::columns::{Col, LEVEL, PHASE, RULES, TableDef, Value};
use crate::error::Result;
use crate::phase::PhaseParams;
use crate::pipeline::FrameRow;

/// A row of [`FRAMES`]: a frame, and the phase parameters it was analysed with.
pub type FramesRow = (FrameRow, PhaseParams);

/// The in-plane or vertical temperature of a group, if it has enough particles
/// ([`crate::temperature::MIN_PARTICLES`]).
fn t(g: Option<crate::temperature::GroupTemperature>, z: bool) -> Option<f64> {
    g.map(|t| if z { t.t_z } else { t.t_xy })
}

/// Whether the frame has enough particles for a mean over them
/// ([`crate::temperature::MIN_PARTICLES`]).
fn enough(r: &FramesRow) -> bool {
    r.0.summary.particles >= crate::temperature::MIN_PARTICLES
}

/// One row per analysed frame.
pub const FRAMES: TableDef<FramesRow> = TableDef {
    name: "frames",
    rows: "one row per analysed frame",
    columns: &[&[
        Col::new(
            ("time", "s", "simulated time of the frame"),
            Value::Real(|r| r.0.time),
        ),
        Col::new(
            ("step", "count", "integration step of the frame"),
            Value::Count(|r| r.0.step),
        ),
        Col::new(
            ("gamma", "1", "commanded Γ at the frame"),
            Value::Real(|r| r.0.gamma),
        ),
        Col::new(PHASE, Value::Real(|r| r.0.drive_phase)),
        Col::new(LEVEL[1], Value::OptU32(|r| r.0.stage)),
        Col::new(
            (
                "measuring",
                "bool",
                "whether the frame lies in a measurement window (steady state)",
            ),
            Value::Bool(|r| r.0.measuring),
        ),
        Col::new(LEVEL[0], Value::Count(|r| r.0.level as u64)),
        Col::new(
            ("particles", "count", "particles in the frame"),
            Value::Count(|r| r.0.summary.particles as u64),
        ),
        Col::new(
            ("square_fraction", "1", "share of particles labelled square"),
            Value::Real(|r| r.0.summary.square_fraction),
        ),
        Col::new(
            (
                "hexagonal_fraction",
                "1",
                "share of particles labelled hexagonal",
            ),
            Value::Real(|r| r.0.summary.hexagonal_fraction),
        ),
        Col::new(
            ("liquid_fraction", "1", "share of particles labelled liquid"),
            Value::Real(|r| r.0.summary.liquid_fraction),
        ),
        Col::new(
            (
                "square_area",
                "m²",
                "A_c, sum of the square particles' Voronoi cell areas",
            ),
            Value::Real(|r| r.0.summary.square_area),
        ),
        Col::new(
            ("plate_area", "m²", "A_p, the plate area"),
            Value::Real(|r| r.0.summary.plate_area),
        ),
        Col::new(
            ("square_area_fraction", "1", "A_c / A_p"),
            Value::Real(|r| r.0.summary.square_area_fraction),
        ),
        Col::new(
            ("cluster_count", "count", "square clusters in the frame"),
            Value::Count(|r| r.0.summary.cluster_count as u64),
        ),
        Col::new(
            (
                "largest_cluster_size",
                "count",
                "particles in the largest square cluster",
            ),
            Value::Count(|r| r.0.summary.largest_cluster_size as u64),
        ),
        Col::new(
            (
                "largest_cluster_area",
                "m²",
                "Voronoi area of the largest square cluster",
            ),
            Value::Real(|r| r.0.summary.largest_cluster_area),
        ),
        Col::new(
            (
                "mean_psi4",
                "1",
                "mean |ψ₄| over all particles (null for fewer than 10)",
            ),
            Value::OptReal(|r| enough(r).then_some(r.0.summary.mean_psi4)),
        ),
        Col::new(
            (
                "mean_psi6",
                "1",
                "mean |ψ₆| over all particles (null for fewer than 10)",
            ),
            Value::OptReal(|r| enough(r).then_some(r.0.summary.mean_psi6)),
        ),
        Col::new(
            (
                "t_xy_all",
                "J",
                "in-plane temperature m⟨|δv_xy|²⟩/2 of all particles (null for fewer than 10)",
            ),
            Value::OptReal(|r| t(r.0.summary.temperature_all, false)),
        ),
        Col::new(
            (
                "t_z_all",
                "J",
                "vertical temperature m⟨δv_z²⟩ of all particles (null for fewer than 10)",
            ),
            Value::OptReal(|r| t(r.0.summary.temperature_all, true)),
        ),
        Col::new(
            (
                "t_xy_square",
                "J",
                "in-plane temperature of the square particles (null for fewer than 10)",
            ),
            Value::OptReal(|r| t(r.0.summary.temperature_square, false)),
        ),
        Col::new(
            (
                "t_z_square",
                "J",
                "vertical temperature of the square particles (null for fewer than 10)",
            ),
            Value::OptReal(|r| t(r.0.summary.temperature_square, true)),
        ),
        Col::new(
            (
                "t_xy_liquid",
                "J",
                "in-plane temperature of the liquid particles (null for fewer than 10)",
            ),
            Value::OptReal(|r| t(r.0.summary.temperature_liquid, false)),
        ),
        Col::new(
            (
                "t_z_liquid",
                "J",
                "vertical temperature of the liquid particles (null for fewer than 10)",
            ),
            Value::OptReal(|r| t(r.0.summary.temperature_liquid, true)),
        ),
        Col::new(RULES[0], Value::Text(|r| r.1.square_neighbors.label())),
        Col::new(RULES[1], Value::Text(|r| r.1.hexagonal_neighbors.label())),
    ]],
};

/// One row per analysed frame ([`FRAMES`]).
pub fn frames_table(rows: &[FrameRow], params: &PhaseParams) -> Result<DataFrame> {
    let rows: Vec<FramesRow> = rows.iter().map(|r| (*r, *params)).collect();
    FRAMES.build(&rows)
}
