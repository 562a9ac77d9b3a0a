//! The profile analysis's table: `profile`, the edge profiles of the levels in long
//! format, one row per (level, bin).

use polars::prelude::*;

use super::compute::ProfileTable;
use crate::error::Result;
use crate::ramp::LevelSummary;
use crate::table::{build, col, col_opt, col_u64};

/// Edge profiles of several levels, one row per (level, bin).
pub fn profile_table(
    profiles: &[(usize, f64, ProfileTable)],
    levels: &[LevelSummary],
) -> Result<DataFrame> {
    let mut level = Vec::new();
    let mut gamma = Vec::new();
    let mut phase = Vec::new();
    let (mut d, mut n, mut txy, mut tz, mut rho, mut psi4) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    let opt = |x: f64| x.is_finite().then_some(x);
    for (l, g, p) in profiles {
        for k in 0..p.distance.len() {
            level.push(*l as u64);
            gamma.push(*g);
            phase.push(levels.iter().find(|s| s.level == *l).map(|s| s.drive_phase));
            d.push(p.distance[k]);
            n.push(p.count[k]);
            txy.push(opt(p.t_xy[k]));
            tz.push(opt(p.t_z[k]));
            rho.push(opt(p.density[k]));
            psi4.push(opt(p.psi4[k]));
        }
    }
    build(
        "profile",
        vec![
            col_u64("level", level),
            col("gamma", gamma),
            col_opt("drive_phase", phase),
            col("distance_sigma", d),
            col_u64("count", n),
            col_opt("t_xy", txy),
            col_opt("t_z", tz),
            col_opt("density", rho),
            col_opt("psi4", psi4),
        ],
    )
}
