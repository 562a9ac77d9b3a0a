//! The `ramp` table: one row per Γ level.

use polars::prelude::DataFrame;

use crate::error::Result;
use crate::phase::PhaseParams;
use crate::ramp::{LevelSummary, MeanSe};
use crate::table::{build, col_opt, col_str, level_columns};

/// A level's mean of one quantity, if it has one.
type LevelMean = dyn Fn(&LevelSummary) -> Option<MeanSe>;

/// The ramp summary, one row per Γ level (steady-state frames of a measurement window
/// by default): fractions, A_c/A_p and temperatures; every mean `x` comes with `x_se`,
/// its standard error. The Lindemann ratios are in [`crate::analyses::lindemann::table::lindemann_table`].
pub fn ramp_table(levels: &[LevelSummary], params: &PhaseParams) -> Result<DataFrame> {
    let mut columns = level_columns(levels);
    let means: [(&str, &LevelMean); 11] = [
        ("square_fraction", &|l| Some(l.square_fraction)),
        ("hexagonal_fraction", &|l| Some(l.hexagonal_fraction)),
        ("liquid_fraction", &|l| Some(l.liquid_fraction)),
        ("square_area_fraction", &|l| Some(l.square_area_fraction)),
        ("largest_cluster_area_fraction", &|l| {
            Some(l.largest_cluster_area_fraction)
        }),
        ("t_xy_all", &|l| l.t_xy_all),
        ("t_z_all", &|l| l.t_z_all),
        ("t_xy_square", &|l| l.t_xy_square),
        ("t_z_square", &|l| l.t_z_square),
        ("t_xy_liquid", &|l| l.t_xy_liquid),
        ("t_z_liquid", &|l| l.t_z_liquid),
    ];
    for (name, get) in means {
        columns.push(col_opt(
            name,
            levels.iter().map(|l| get(l).map(|m| m.mean)).collect(),
        ));
        columns.push(col_opt(
            &format!("{name}_se"),
            levels
                .iter()
                .map(|l| get(l).map(|m| m.std_error).filter(|s| s.is_finite()))
                .collect(),
        ));
    }
    columns.extend([
        col_str(
            "square_rule",
            vec![params.square_neighbors.label(); levels.len()],
        ),
        col_str(
            "hexagonal_rule",
            vec![params.hexagonal_neighbors.label(); levels.len()],
        ),
    ]);
    build("ramp", columns)
}
