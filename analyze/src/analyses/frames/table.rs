//! The `frames` table: one row per analysed frame of the tables' selection.

use polars::prelude::DataFrame;

use crate::error::Result;
use crate::phase::PhaseParams;
use crate::pipeline::FrameRow;
use crate::table::{build, col, col_bool, col_opt, col_opt_u32, col_str, col_u64};
use crate::temperature::GroupTemperature;

/// One row per analysed frame.
pub fn frames_table(rows: &[FrameRow], params: &PhaseParams) -> Result<DataFrame> {
    let f = |g: &dyn Fn(&FrameRow) -> f64| rows.iter().map(g).collect::<Vec<f64>>();
    let t = |g: &dyn Fn(&FrameRow) -> Option<GroupTemperature>, z: bool| {
        rows.iter()
            .map(|r| g(r).map(|t| if z { t.t_z } else { t.t_xy }))
            .collect::<Vec<_>>()
    };
    let u = |g: &dyn Fn(&FrameRow) -> usize| rows.iter().map(|r| g(r) as u64).collect::<Vec<u64>>();
    build(
        "frames",
        vec![
            col("time", f(&|r| r.time)),
            col_u64("step", rows.iter().map(|r| r.step).collect()),
            col("gamma", f(&|r| r.gamma)),
            col("drive_phase", f(&|r| r.drive_phase)),
            col_opt_u32("stage", rows.iter().map(|r| r.stage).collect()),
            col_bool("measuring", rows.iter().map(|r| r.measuring).collect()),
            col_u64("level", u(&|r| r.level)),
            col_u64("particles", u(&|r| r.summary.particles)),
            col("square_fraction", f(&|r| r.summary.square_fraction)),
            col("hexagonal_fraction", f(&|r| r.summary.hexagonal_fraction)),
            col("liquid_fraction", f(&|r| r.summary.liquid_fraction)),
            col("square_area", f(&|r| r.summary.square_area)),
            col("plate_area", f(&|r| r.summary.plate_area)),
            col(
                "square_area_fraction",
                f(&|r| r.summary.square_area_fraction),
            ),
            col_u64("cluster_count", u(&|r| r.summary.cluster_count)),
            col_u64(
                "largest_cluster_size",
                u(&|r| r.summary.largest_cluster_size),
            ),
            col(
                "largest_cluster_area",
                f(&|r| r.summary.largest_cluster_area),
            ),
            col("mean_psi4", f(&|r| r.summary.mean_psi4)),
            col("mean_psi6", f(&|r| r.summary.mean_psi6)),
            col_opt("t_xy_all", t(&|r| r.summary.temperature_all, false)),
            col_opt("t_z_all", t(&|r| r.summary.temperature_all, true)),
            col_opt("t_xy_square", t(&|r| r.summary.temperature_square, false)),
            col_opt("t_z_square", t(&|r| r.summary.temperature_square, true)),
            col_opt("t_xy_liquid", t(&|r| r.summary.temperature_liquid, false)),
            col_opt("t_z_liquid", t(&|r| r.summary.temperature_liquid, true)),
            col_str(
                "square_rule",
                vec![params.square_neighbors.label(); rows.len()],
            ),
            col_str(
                "hexagonal_rule",
                vec![params.hexagonal_neighbors.label(); rows.len()],
            ),
        ],
    )
}
