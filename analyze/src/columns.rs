//! What every column of every table means and its unit: the one list from which
//! `docs/tables.md` ([`tables_markdown`]) and the Parquet files' unit metadata
//! ([`unit_metadata`]) derive. A test checks that every table written has exactly the
//! columns listed here, in order, and that `docs/tables.md` is what this list renders.
//!
//! Units are SI, as in the run archive: m, s, kg, J (temperatures m⟨δv²⟩ are
//! energies), rad. `1` marks a dimensionless number, `count` a number of things, `σ`
//! lengths in sphere diameters, `text` and `bool` non-numeric columns.
//!
//! The same tables in reduced units ([`Units::Reduced`], `--units reduced`): lengths in
//! σ, times in drive periods 1/ν, velocities in σ per period, areas in σ² and
//! energies (temperatures) in m g σ. [`REDUCED`] says what each SI unit becomes;
//! [`Units::divisor`] is the scale a value is divided by.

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
        "lindemann_classic_all",
        "1",
        "the classic ratio over every particle of the crystallites of the window's mean positions (null without one of min_crystallite)",
    ),
    (
        "lindemann_relative_all",
        "1",
        "γ_L over every particle of the crystallites of the window's mean positions",
    ),
    (
        "lindemann_classic_layer",
        "1",
        "lindemann_classic over the in-layer spacing √2 a instead of a",
    ),
    (
        "lindemann_classic_all_layer",
        "1",
        "lindemann_classic_all over the in-layer spacing √2 a instead of a",
    ),
    (
        "population_share",
        "1",
        "crystalline_particles / crystal_particles: the share of the crystal the population keeps",
    ),
    (
        "lattice_spacing",
        "m",
        "a, mean bond length between the time-averaged sites (projected: to the other layer's nearest site)",
    ),
    (
        "layer_spacing",
        "m",
        "√2 a, the spacing of each layer's own square lattice",
    ),
    (
        "crystalline_particles",
        "count",
        "particles measured: square in at least min_share of the frames, in a crystallite",
    ),
    (
        "crystal_particles",
        "count",
        "particles of the square crystallites (at least min_crystallite) of the frame of the window's mean positions",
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
        "spanning_crystallites",
        "count",
        "of those, crystallites that span the periodic box (cannot be made whole): only their drift was removed, not their rotation",
    ),
    (
        "crystallites_all",
        "count",
        "crystallites of the window's mean positions",
    ),
    (
        "spanning_crystallites_all",
        "count",
        "of those, crystallites that span the periodic box (drift removed, not rotation)",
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
    (
        "windows_measured_all",
        "count",
        "sub-windows that gave the ratios of every particle of the window's crystal",
    ),
    (
        "lindemann_classic_all",
        "1",
        "mean classic ratio over those sub-windows, every particle of the crystallites of the whole window's mean positions",
    ),
    (
        "lindemann_relative_all",
        "1",
        "mean γ_L over those sub-windows, the same particles",
    ),
];

const LINDEMANN_PARTICLES: &[ColumnDoc] = &[
    LEVEL[0],
    LEVEL[2],
    LEVEL_PHASE[0],
    ("id", "count", "particle id"),
    ("crystallite", "count", "the particle's crystallite number"),
    (
        "crystallite_spans_box",
        "bool",
        "its crystallite spans the periodic box: only its drift was removed",
    ),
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

/// What each SI unit of a column becomes in reduced units: (SI unit, reduced unit). Units
/// not listed (`1`, `count`, `rad`, `σ`, `text`, `bool`) are the same in both.
pub const REDUCED: [(&str, &str); 5] = [
    ("m", "σ"),
    ("m²", "σ²"),
    ("s", "period"),
    ("m/s", "σ/period"),
    ("J", "m g σ"),
];

/// A unit system's name, as `--units` and `analysis.json` spell it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UnitSystem {
    /// The archive's SI units (default).
    #[default]
    Si,
    /// σ, drive periods, m g σ.
    Reduced,
}

impl UnitSystem {
    pub fn name(self) -> &'static str {
        match self {
            Self::Si => "si",
            Self::Reduced => "reduced",
        }
    }
}

/// The scales of the reduced units of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// Sphere diameter σ, m.
    pub sigma: f64,
    /// Sphere mass m, kg.
    pub mass: f64,
    /// Gravitational acceleration g, m/s².
    pub gravity: f64,
    /// Drive period 1/ν, s.
    pub period: f64,
}

impl Scales {
    /// The run's scales: σ, m, g and the drive frequency ν from its geometry (the
    /// `/geometry` record, or the resolved scene of an older file); every one must be
    /// finite and > 0.
    pub fn new(
        path: &std::path::Path,
        sigma: f64,
        mass: f64,
        gravity: Option<f64>,
        frequency: Option<f64>,
    ) -> crate::Result<Self> {
        let check = |field: &'static str, v: Option<f64>, allowed: &'static str| match v {
            Some(v) if v.is_finite() && v > 0.0 => Ok(v),
            _ => Err(crate::Error::ReducedUnits {
                path: path.to_owned(),
                field,
                value: v.map_or_else(|| "missing".to_owned(), |v| v.to_string()),
                allowed,
            }),
        };
        Ok(Self {
            sigma: check("diameter", Some(sigma), "> 0 m")?,
            mass: check("mass", Some(mass), "> 0 kg")?,
            gravity: check("gravity", gravity, "> 0 m/s² (energies are in m g σ)")?,
            period: 1.0
                / check(
                    "frequency",
                    frequency,
                    "> 0 Hz (times are in drive periods)",
                )?,
        })
    }
}

/// The units a table or export is written in.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Units {
    /// SI, as in the archive.
    #[default]
    Si,
    /// σ, drive periods, m g σ of a run.
    Reduced(Scales),
}

impl Units {
    pub fn system(&self) -> UnitSystem {
        match self {
            Self::Si => UnitSystem::Si,
            Self::Reduced(_) => UnitSystem::Reduced,
        }
    }

    /// `system` for the run archived in `path`: its scales for reduced units, read from
    /// its geometry (σ, m) and resolved scene (`gravity`, `frequency`).
    pub fn of_archive(system: UnitSystem, path: &std::path::Path) -> crate::Result<Self> {
        if system == UnitSystem::Si {
            return Ok(Self::Si);
        }
        let info = crate::read::inspect(path)?;
        let g = &info.geometry;
        Scales::new(path, g.sigma, g.mass, g.gravity, g.frequency).map(Self::Reduced)
    }

    /// The record of these units in `analysis.json`: the system and, for reduced
    /// units, the SI value of each reduced unit.
    pub fn json(&self) -> serde_json::Value {
        match self {
            Self::Si => serde_json::json!({ "system": "si" }),
            Self::Reduced(s) => serde_json::json!({
                "system": "reduced",
                "sigma_m": s.sigma,
                "period_s": s.period,
                "velocity_m_per_s": s.sigma / s.period,
                "energy_j": s.mass * s.gravity * s.sigma,
                "mass_kg": s.mass,
                "gravity_m_per_s2": s.gravity,
            }),
        }
    }

    /// What the SI unit `si` is in these units.
    pub fn unit(&self, si: &'static str) -> &'static str {
        match self {
            Self::Si => si,
            Self::Reduced(_) => reduced_unit(si),
        }
    }

    /// The scale a value in the SI unit `si` is divided by to be in these units (1 for
    /// SI, and for units that are the same in both).
    pub fn divisor(&self, si: &str) -> f64 {
        let Self::Reduced(s) = self else {
            return 1.0;
        };
        match si {
            "m" => s.sigma,
            "m²" => s.sigma * s.sigma,
            "s" => s.period,
            "m/s" => s.sigma / s.period,
            "J" => s.mass * s.gravity * s.sigma,
            _ => 1.0,
        }
    }

    /// The value `v` of `column` (in SI) in these units.
    pub fn value(&self, column: &str, v: f64) -> f64 {
        v / unit_of(column).map_or(1.0, |u| self.divisor(u)) + 0.0
    }
}

/// The reduced unit of the SI unit `si` ([`REDUCED`]).
pub fn reduced_unit(si: &'static str) -> &'static str {
    REDUCED
        .iter()
        .find(|(s, _)| *s == si)
        .map_or(si, |(_, r)| r)
}

/// The unit of a column name (the same in every table that has it).
pub fn unit_of(column: &str) -> Option<&'static str> {
    TABLES
        .iter()
        .flat_map(|t| t.2.iter())
        .find(|c| c.0 == column)
        .map(|c| c.1)
}

/// The Parquet key-value metadata of a table with these columns in `system`:
/// `unit.<column>` = unit for every column, `units` = all of them as a JSON object, and
/// `unit_system` = `si` or `reduced`.
pub fn unit_metadata<'a>(
    columns: impl Iterator<Item = &'a str>,
    system: UnitSystem,
) -> Vec<(String, String)> {
    let mut all = serde_json::Map::new();
    let mut out = vec![("unit_system".to_owned(), system.name().to_owned())];
    for c in columns {
        let unit = unit_of(c).map_or("undocumented", |u| match system {
            UnitSystem::Si => u,
            UnitSystem::Reduced => reduced_unit(u),
        });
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
         `unit.<column>` for each column, `units`, all of them as a JSON object, and\n\
         `unit_system` (`si` or `reduced`). Missing values are nulls.\n\n\
         With `--units reduced` (`analyze run` and `analyze export`) every table is in the\n\
         run's reduced units instead, given in the column `reduced`: lengths in σ, areas in\n\
         σ², times in drive periods 1/ν (`period`), velocities in σ per period, energies and\n\
         temperatures in m g σ (m the sphere mass, g gravity); dimensionless numbers,\n\
         counts and angles are unchanged. A value in reduced units is the SI value divided\n\
         by σ, σ², 1/ν, σν or m g σ. `analysis.json` records the choice and the scales\n\
         (`units`). Times inside text (`crystallite_events`) stay in s.\n",
    );
    for (name, rows, columns) in TABLES {
        s.push_str(&format!(
            "\n## `{name}`\n\n{}{}.\n\n| column | unit | reduced | meaning |\n|---|---|---|---|\n",
            rows[..1].to_uppercase(),
            &rows[1..]
        ));
        for (c, unit, meaning) in *columns {
            s.push_str(&format!(
                "| `{c}` | {unit} | {} | {meaning} |\n",
                reduced_unit(unit)
            ));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reduced_values_are_si_values_over_the_scales() {
        let s = Scales {
            sigma: 2e-3,
            mass: 3e-5,
            gravity: 9.81,
            period: 1.0 / 50.0,
        };
        let r = Units::Reduced(s);
        assert_eq!(r.value("time", 0.1), 0.1 / 0.02);
        assert_eq!(r.value("x", 4e-3), 2.0);
        assert_eq!(r.value("vx", 0.1), 0.1 / (2e-3 * 50.0));
        assert_eq!(r.value("t_xy_all", 1e-7), 1e-7 / (3e-5 * 9.81 * 2e-3));
        assert_eq!(r.value("square_area", 8e-6), 8e-6 / 4e-6);
        for c in ["gamma", "drive_phase", "distance_sigma", "level"] {
            assert_eq!(r.value(c, 0.7), 0.7, "{c}");
        }
        assert_eq!(Units::Si.value("time", 0.1), 0.1);
        assert_eq!(r.unit("J"), "m g σ");
        assert_eq!(Units::Si.unit("J"), "J");
        assert!(r.value("x", -0.0).is_sign_positive());
    }
}
