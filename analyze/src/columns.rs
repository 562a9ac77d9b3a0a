//! What every column of every table means and its unit: the one list from which
//! `docs/tables.md` ([`tables_markdown`]) and the Parquet files' unit metadata
//! ([`unit_metadata`]) derive. A test checks that every table written has exactly the
//! columns listed here, in order, and that `docs/tables.md` is what this list renders.
//!
//! Units are SI, as in the run archive: m, s, kg, J (temperatures m⟨δv²⟩ are
//! energies), rad. `1` marks a dimensionless number, `count` a number of things, `σ`
//! lengths in sphere diameters, `text` and `bool` non-numeric columns.

/// One column: name, unit, meaning.
pub type ColumnDoc = (&'static str, &'static str, &'static str);

/// A table: name, what a row is, its columns.
pub type TableDoc = (&'static str, &'static str, &'static [ColumnDoc]);

const LEVEL: [ColumnDoc; 6] = [
    (
        "level",
        "count",
        "position of the Γ level in the run (0, 1, …)",
    ),
    (
        "stage",
        "count",
        "protocol stage of the level (null without protocol events)",
    ),
    ("gamma", "1", "commanded Γ = Aω²/g of the level"),
    ("frames", "count", "analysed frames in the level"),
    (
        "time_start",
        "s",
        "simulated time of the level's first analysed frame",
    ),
    (
        "time_end",
        "s",
        "simulated time of the level's last analysed frame",
    ),
];

const PHASE: ColumnDoc = (
    "drive_phase",
    "rad",
    "drive phase ωt + φ of the frame in [0, 2π): where the plates are in their stroke",
);

const LEVEL_PHASE: [ColumnDoc; 2] = [
    (
        "drive_phase",
        "rad",
        "drive phase ωt + φ of the level's first frame, in [0, 2π)",
    ),
    (
        "drive_phase_spread",
        "rad",
        "largest angular distance of another frame's drive phase from it (0: all at one phase)",
    ),
];

const RULES: [ColumnDoc; 2] = [
    (
        "square_rule",
        "text",
        "neighbour rule of ψ₄, layers, coherence and clusters",
    ),
    ("hexagonal_rule", "text", "neighbour rule of ψ₆"),
];

const FRAMES: &[ColumnDoc] = &[
    ("time", "s", "simulated time of the frame"),
    ("step", "count", "integration step of the frame"),
    ("gamma", "1", "commanded Γ at the frame"),
    PHASE,
    LEVEL[1],
    (
        "measuring",
        "bool",
        "whether the frame lies in a measurement window (steady state)",
    ),
    LEVEL[0],
    ("particles", "count", "particles in the frame"),
    ("square_fraction", "1", "share of particles labelled square"),
    (
        "hexagonal_fraction",
        "1",
        "share of particles labelled hexagonal",
    ),
    ("liquid_fraction", "1", "share of particles labelled liquid"),
    (
        "square_area",
        "m²",
        "A_c, sum of the square particles' Voronoi cell areas",
    ),
    ("plate_area", "m²", "A_p, the plate area"),
    ("square_area_fraction", "1", "A_c / A_p"),
    ("cluster_count", "count", "square clusters in the frame"),
    (
        "largest_cluster_size",
        "count",
        "particles in the largest square cluster",
    ),
    (
        "largest_cluster_area",
        "m²",
        "Voronoi area of the largest square cluster",
    ),
    ("mean_psi4", "1", "mean |ψ₄| over all particles"),
    ("mean_psi6", "1", "mean |ψ₆| over all particles"),
    (
        "t_xy_all",
        "J",
        "in-plane temperature m⟨|δv_xy|²⟩/2 of all particles",
    ),
    (
        "t_z_all",
        "J",
        "vertical temperature m⟨δv_z²⟩ of all particles",
    ),
    (
        "t_xy_square",
        "J",
        "in-plane temperature of the square particles",
    ),
    (
        "t_z_square",
        "J",
        "vertical temperature of the square particles",
    ),
    (
        "t_xy_liquid",
        "J",
        "in-plane temperature of the liquid particles",
    ),
    (
        "t_z_liquid",
        "J",
        "vertical temperature of the liquid particles",
    ),
    RULES[0],
    RULES[1],
];

const PROFILE: &[ColumnDoc] = &[
    LEVEL[0],
    LEVEL[2],
    LEVEL_PHASE[0],
    (
        "distance_sigma",
        "σ",
        "centre of the bin of signed distance to the crystal boundary (negative inside)",
    ),
    ("count", "count", "particle samples in the bin"),
    ("t_xy", "J", "in-plane temperature of the bin's samples"),
    ("t_z", "J", "vertical temperature of the bin's samples"),
    (
        "density",
        "1",
        "local density in units of the packing fraction ρ = N/N_max",
    ),
    ("psi4", "1", "mean |ψ₄| of the bin's samples"),
];

const LINDEMANN: &[ColumnDoc] = &[
    LEVEL[0],
    LEVEL[1],
    LEVEL[2],
    LEVEL[3],
    LEVEL[4],
    LEVEL[5],
    LEVEL_PHASE[0],
    LEVEL_PHASE[1],
    (
        "lindemann_classic",
        "1",
        "√⟨|δ|²⟩ / a, about the time-averaged sites, each crystallite's rigid motion removed",
    ),
    (
        "lindemann_relative",
        "1",
        "γ_L = ⟨|Δu_i − Δu_j|²⟩ / (2a²) over bonds within a crystallite",
    ),
    (
        "lattice_spacing",
        "m",
        "a, mean bond length between the time-averaged sites",
    ),
    (
        "crystalline_particles",
        "count",
        "particles measured: square in at least min_share of the frames, in a crystallite",
    ),
    (
        "fragment_particles",
        "count",
        "particles square often enough but in no crystallite of the minimum size",
    ),
    ("bonds", "count", "directed bonds of the relative ratio"),
    (
        "crystallites",
        "count",
        "crystallites whose rigid motion was removed",
    ),
    (
        "max_rotation",
        "rad",
        "largest rotation removed from a crystallite over the window",
    ),
    (
        "max_drift",
        "m",
        "largest centroid displacement removed from a crystallite over the window",
    ),
    (
        "crystallite_splits",
        "count",
        "crystallite splits in the window",
    ),
    (
        "crystallite_merges",
        "count",
        "crystallite merges in the window",
    ),
    (
        "crystallite_events",
        "text",
        "the splits and merges: kind, time (s), crystallite numbers",
    ),
    (
        "lindemann_note",
        "text",
        "why the level has no ratio (empty when it has one)",
    ),
];

const LINDEMANN_CONVERGENCE: &[ColumnDoc] = &[
    LEVEL[0],
    LEVEL[2],
    LEVEL_PHASE[0],
    ("window_frames", "count", "frames per sub-window"),
    ("window_duration", "s", "mean duration of the sub-windows"),
    ("windows", "count", "sub-windows of this length"),
    ("windows_measured", "count", "sub-windows that gave a ratio"),
    (
        "lindemann_classic",
        "1",
        "mean classic ratio over the measured sub-windows",
    ),
    (
        "lindemann_relative",
        "1",
        "mean γ_L over the measured sub-windows",
    ),
];

const LINDEMANN_PARTICLES: &[ColumnDoc] = &[
    LEVEL[0],
    LEVEL[2],
    LEVEL_PHASE[0],
    ("id", "count", "particle id"),
    ("crystallite", "count", "the particle's crystallite number"),
    (
        "square_share",
        "1",
        "share of the window's frames in which the particle was square",
    ),
    ("lindemann_classic", "1", "√⟨|δ_i|²⟩_t / a"),
    (
        "lindemann_relative",
        "1",
        "T/(T−1)⟨|δ_i − δ_j|²⟩/a² over the particle's bonds (null without a bond)",
    ),
    ("bonds", "count", "bonds of the particle"),
    ("x", "m", "time-averaged position x"),
    ("y", "m", "time-averaged position y"),
];

const RAMP: &[ColumnDoc] = &[
    LEVEL[0],
    LEVEL[1],
    LEVEL[2],
    LEVEL[3],
    LEVEL[4],
    LEVEL[5],
    LEVEL_PHASE[0],
    LEVEL_PHASE[1],
    ("square_fraction", "1", "mean share of square particles"),
    ("square_fraction_se", "1", SE),
    (
        "hexagonal_fraction",
        "1",
        "mean share of hexagonal particles",
    ),
    ("hexagonal_fraction_se", "1", SE),
    ("liquid_fraction", "1", "mean share of liquid particles"),
    ("liquid_fraction_se", "1", SE),
    ("square_area_fraction", "1", "mean A_c / A_p"),
    ("square_area_fraction_se", "1", SE),
    (
        "largest_cluster_area_fraction",
        "1",
        "mean area of the largest square cluster over A_p",
    ),
    ("largest_cluster_area_fraction_se", "1", SE),
    (
        "t_xy_all",
        "J",
        "mean in-plane temperature of all particles",
    ),
    ("t_xy_all_se", "J", SE),
    ("t_z_all", "J", "mean vertical temperature of all particles"),
    ("t_z_all_se", "J", SE),
    (
        "t_xy_square",
        "J",
        "mean in-plane temperature of the square particles",
    ),
    ("t_xy_square_se", "J", SE),
    (
        "t_z_square",
        "J",
        "mean vertical temperature of the square particles",
    ),
    ("t_z_square_se", "J", SE),
    (
        "t_xy_liquid",
        "J",
        "mean in-plane temperature of the liquid particles",
    ),
    ("t_xy_liquid_se", "J", SE),
    (
        "t_z_liquid",
        "J",
        "mean vertical temperature of the liquid particles",
    ),
    ("t_z_liquid_se", "J", SE),
    RULES[0],
    RULES[1],
];

const SE: &str =
    "standard error of the mean before it, s/√n over frames (a lower bound: frames are correlated)";

const PARTICLES: &[ColumnDoc] = &[
    FRAMES[0],
    FRAMES[1],
    FRAMES[2],
    PHASE,
    ("id", "count", "particle id"),
    ("x", "m", "position x"),
    ("y", "m", "position y"),
    ("z", "m", "height z"),
    ("vx", "m/s", "velocity x"),
    ("vy", "m/s", "velocity y"),
    ("vz", "m/s", "velocity z"),
    ("phase", "text", "square, hexagonal or liquid"),
    ("psi4_abs", "1", "|ψ₄|"),
    ("psi4_arg", "rad", "arg ψ₄"),
    ("psi6_abs", "1", "|ψ₆|"),
    ("psi6_arg", "rad", "arg ψ₆"),
    ("psi4_coherence", "1", "local ψ₄ coherence c₄"),
    ("psi6_coherence", "1", "local ψ₆ coherence c₆"),
    (
        "layer",
        "1",
        "−1 below mid-gap, 0 in the mid-gap band, +1 above",
    ),
    (
        "other_layer_fraction",
        "1",
        "weighted share of square-rule bonds into the other layer",
    ),
    (
        "same_layer_fraction",
        "1",
        "weighted share of hexagonal-rule bonds within the own layer",
    ),
    ("cell_area", "m²", "Voronoi cell area"),
    (
        "cluster",
        "count",
        "square cluster index, largest first (null for a non-square particle)",
    ),
    (
        "edge_distance_sigma",
        "σ",
        "signed distance to the crystal boundary, negative inside (null without a boundary)",
    ),
];

/// Every table, in the order of `docs/tables.md`.
pub const TABLES: &[TableDoc] = &[
    ("frames", "one row per analysed frame", FRAMES),
    (
        "profile",
        "one row per (level, bin) of the edge profile",
        PROFILE,
    ),
    (
        "lindemann",
        "one row per measurement window (Γ level)",
        LINDEMANN,
    ),
    (
        "lindemann_convergence",
        "one row per (level, sub-window length), the full window first",
        LINDEMANN_CONVERGENCE,
    ),
    (
        "lindemann_particles",
        "one row per (level, measured particle)",
        LINDEMANN_PARTICLES,
    ),
    ("ramp", "one row per Γ level", RAMP),
    (
        "particles",
        "`analyze export` to .parquet/.csv: one row per (frame, particle)",
        PARTICLES,
    ),
];

/// The unit of a column name (the same in every table that has it).
pub fn unit_of(column: &str) -> Option<&'static str> {
    TABLES
        .iter()
        .flat_map(|t| t.2.iter())
        .find(|c| c.0 == column)
        .map(|c| c.1)
}

/// The Parquet key-value metadata of a table with these columns: `unit.<column>` =
/// unit for every column, and `units` = all of them as a JSON object.
pub fn unit_metadata<'a>(columns: impl Iterator<Item = &'a str>) -> Vec<(String, String)> {
    let mut all = serde_json::Map::new();
    let mut out = Vec::new();
    for c in columns {
        let unit = unit_of(c).unwrap_or("undocumented");
        all.insert(c.to_owned(), unit.into());
        out.push((format!("unit.{c}"), unit.to_owned()));
    }
    out.push((
        "units".to_owned(),
        serde_json::Value::Object(all).to_string(),
    ));
    out
}

/// `docs/tables.md`.
pub fn tables_markdown() -> String {
    let mut s = String::from(
        "# Tables written by `analyze`\n\n\
         Generated from `analyze/src/columns.rs` (a test keeps the two in step). Units are\n\
         SI as in the run archive: m, s, kg, J (temperatures m⟨δv²⟩ are energies), rad;\n\
         `1` is a dimensionless number, `count` a number of things, `σ` a length in sphere\n\
         diameters. Every Parquet file carries the same units in its key-value metadata:\n\
         `unit.<column>` for each column and `units`, all of them as a JSON object. Missing\n\
         values are nulls.\n",
    );
    for (name, rows, columns) in TABLES {
        s.push_str(&format!(
            "\n## `{name}`\n\n{}{}.\n\n| column | unit | meaning |\n|---|---|---|\n",
            rows[..1].to_uppercase(),
            &rows[1..]
        ));
        for (c, unit, meaning) in *columns {
            s.push_str(&format!("| `{c}` | {unit} | {meaning} |\n"));
        }
    }
    s
}
