//! The profile analysis's table: `profile`, the edge profiles of the levels in long
//! format, one row per (level, bin).

use polars::prelude::*;

use super::compute::ProfileTable;
use crate::columns::{Col, LEVEL, LEVEL_PHASE, TableDef, Value};
use crate::error::Result;
use crate::ramp::LevelSummary;

/// One bin of one level's edge profile: a row of [`PROFILE`]. Means of bins of fewer
/// than [`crate::temperature::MIN_PARTICLES`] samples are `None`.
pub struct ProfileRow {
    pub level: usize,
    pub gamma: f64,
    pub drive_phase: Option<f64>,
    pub distance: f64,
    pub count: u64,
    pub t_xy: Option<f64>,
    pub t_z: Option<f64>,
    pub density: Option<f64>,
    pub psi4: Option<f64>,
}

/// Edge profiles of several levels, one row per (level, bin).
pub const PROFILE: TableDef<ProfileRow> = TableDef {
    name: "profile",
    rows: "one row per (level, bin) of the edge profile",
    columns: &[&[
        Col::new(LEVEL[0], Value::Count(|r| r.level as u64)),
        Col::new(LEVEL[2], Value::Real(|r| r.gamma)),
        Col::new(LEVEL_PHASE[0], Value::OptReal(|r| r.drive_phase)),
        Col::new(
            (
                "distance_sigma",
                "σ",
                "centre of the bin of signed distance to the crystal boundary (negative inside)",
            ),
            Value::Real(|r| r.distance),
        ),
        Col::new(
            ("count", "count", "particle samples in the bin"),
            Value::Count(|r| r.count),
        ),
        Col::new(
            (
                "t_xy",
                "J",
                "in-plane temperature of the bin's samples (null for fewer than 10 samples)",
            ),
            Value::OptReal(|r| r.t_xy),
        ),
        Col::new(
            (
                "t_z",
                "J",
                "vertical temperature of the bin's samples (null for fewer than 10 samples)",
            ),
            Value::OptReal(|r| r.t_z),
        ),
        Col::new(
            (
                "density",
                "1",
                "local density in units of the packing fraction ρ = N/N_max (null for fewer than 10 samples)",
            ),
            Value::OptReal(|r| r.density),
        ),
        Col::new(
            (
                "psi4",
                "1",
                "mean |ψ₄| of the bin's samples (null for fewer than 10 samples)",
            ),
            Value::OptReal(|r| r.psi4),
        ),
    ]],
};

/// Edge profiles of several levels, one row per (level, bin) ([`PROFILE`]).
pub fn profile_table(
    profiles: &[(usize, f64, ProfileTable)],
    levels: &[LevelSummary],
) -> Result<DataFrame> {
    let opt = |x: f64| x.is_finite().then_some(x);
    let mut rows = Vec::new();
    for (l, g, p) in profiles {
        let drive_phase = levels.iter().find(|s| s.level == *l).map(|s| s.drive_phase);
        for k in 0..p.distance.len() {
            rows.push(ProfileRow {
                level: *l,
                gamma: *g,
                drive_phase,
                distance: p.distance[k],
                count: p.count[k],
                t_xy: opt(p.t_xy[k]),
                t_z: opt(p.t_z[k]),
                density: opt(p.density[k]),
                psi4: opt(p.psi4[k]),
            });
        }
    }
    PROFILE.build(&rows)
}
