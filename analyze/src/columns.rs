//! What every column of every table means and its unit. Each column is defined once, a
//! [`Col`] in its table's [`TableDef`] (in the analysis's `table.rs`, or
//! [`crate::table::PARTICLES`]): name, unit, meaning and how its value is read from a
//! row. The polars tables ([`TableDef::build`]), the list of every table and its
//! columns ([`TABLES`]), `docs/tables.md` ([`tables_markdown`]) and the Parquet files'
//! unit metadata ([`unit_metadata`]) derive from those definitions. A test checks that
//! `docs/tables.md` is what this list renders.
//!
//! Units are SI, as in the run archive: m, s, kg, J (temperatures m⟨δv²⟩ are
//! energies), rad. `1` marks a dimensionless number, `count` a number of things, `σ`
//! lengths in sphere diameters, `text` and `bool` non-numeric columns.
//!
//! The same tables in reduced units ([`Units::Reduced`], `--units reduced`): lengths in
//! σ, times in drive periods 1/ν, velocities in σ per period, areas in σ² and
//! energies (temperatures) in m g σ. [`REDUCED`] says what each SI unit becomes;
//! [`Units::divisor`] is the scale a value is divided by.

/// One column's documentation: name, unit, meaning.
pub type ColumnDoc = (&'static str, &'static str, &'static str);

/// A table's documentation: name, what a row is, its columns in order.
pub type TableDoc = (&'static str, &'static str, Vec<ColumnDoc>);

/// One column of a table whose rows are `T`, defined once: its documentation (name,
/// unit, meaning) and how its value is read from a row. The polars table
/// ([`TableDef::build`], in [`crate::table`]), `docs/tables.md` and the Parquet unit
/// metadata all derive from it.
pub struct Col<T: 'static> {
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
    pub value: Value<T>,
}

impl<T> Col<T> {
    pub const fn new(doc: ColumnDoc, value: Value<T>) -> Self {
        Self {
            name: doc.0,
            unit: doc.1,
            meaning: doc.2,
            value,
        }
    }
}

/// How a column's value is read from a row, and so its type in the table: reals (−0.0
/// written as 0.0), counts (u64), small integers, flags, text; `Opt…` may be null.
pub enum Value<T: 'static> {
    Real(fn(&T) -> f64),
    OptReal(fn(&T) -> Option<f64>),
    Count(fn(&T) -> u64),
    OptCount(fn(&T) -> Option<u64>),
    OptU32(fn(&T) -> Option<u32>),
    Int(fn(&T) -> i32),
    Bool(fn(&T) -> bool),
    Text(fn(&T) -> String),
}

/// A table whose rows are `T`: its name, what a row is, and its columns, in order, as
/// consecutive groups (so groups shared by several tables, [`crate::table::LevelRow`],
/// are defined once).
pub struct TableDef<T: 'static> {
    pub name: &'static str,
    pub rows: &'static str,
    pub columns: &'static [&'static [Col<T>]],
}

impl<T> TableDef<T> {
    /// Its columns, in order.
    pub fn columns(&self) -> impl Iterator<Item = &'static Col<T>> {
        self.columns.iter().flat_map(|group| group.iter())
    }

    /// Its documentation (`docs/tables.md`).
    pub fn doc(&self) -> TableDoc {
        let columns = self
            .columns()
            .map(|c| (c.name, c.unit, c.meaning))
            .collect();
        (self.name, self.rows, columns)
    }
}

/// Columns that several tables share (each table reads them from its own rows).
pub const LEVEL: [ColumnDoc; 6] = [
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

/// The drive phase of a frame.
pub const PHASE: ColumnDoc = (
    "drive_phase",
    "rad",
    "drive phase ωt + φ of the frame in [0, 2π): where the plates are in their stroke",
);

/// The drive phase of a level, and its spread.
pub const LEVEL_PHASE: [ColumnDoc; 2] = [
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

/// The neighbour rules of the frame and level tables.
pub const RULES: [ColumnDoc; 2] = [
    (
        "square_rule",
        "text",
        "neighbour rule of ψ₄, layers, coherence and clusters",
    ),
    ("hexagonal_rule", "text", "neighbour rule of ψ₆"),
];

/// Every table, in the order of `docs/tables.md`: the tables of every analysis of
/// [`crate::analyses::ANALYSES`], in list order, then `analyze export`'s `particles`.
pub static TABLES: std::sync::LazyLock<Vec<TableDoc>> = std::sync::LazyLock::new(|| {
    let analyses = crate::analyses::ANALYSES.iter();
    let mut tables: Vec<TableDoc> = analyses.flat_map(|a| a.table_docs()).collect();
    tables.push(crate::table::PARTICLES.doc());
    tables
});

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

/// A column as a written table states it: its name, its unit in the table's unit system
/// (`undocumented` for a column no table of [`TABLES`] has) and its meaning (empty when
/// none of the tables it is looked up in has it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Stated {
    pub name: String,
    pub unit: &'static str,
    pub meaning: &'static str,
}

/// The columns `columns` of a table in `system`, their meanings looked up in the tables
/// named `tables`, in order (a column name means different things in different tables:
/// `drive_phase` is a frame's in `frames` and a level's first frame's in `ramp`).
pub fn stated<'a>(
    columns: impl Iterator<Item = &'a str>,
    system: UnitSystem,
    tables: &[&str],
) -> Vec<Stated> {
    columns
        .map(|c| {
            let unit = unit_of(c).map_or("undocumented", |u| match system {
                UnitSystem::Si => u,
                UnitSystem::Reduced => reduced_unit(u),
            });
            let meaning = tables
                .iter()
                .filter_map(|t| TABLES.iter().find(|d| d.0 == *t))
                .find_map(|d| d.2.iter().find(|doc| doc.0 == c))
                .map_or("", |doc| doc.2);
            Stated {
                name: c.to_owned(),
                unit,
                meaning,
            }
        })
        .collect()
}

/// The Parquet key-value metadata of a table with these columns ([`stated`]) in
/// `system`: `unit.<column>` = unit for every column, `units` = all of them as a JSON
/// object, `unit_system` = `si` or `reduced`, and `PANDAS_ATTRS`, which pandas reads
/// into `DataFrame.attrs`: a JSON object with `unit_system`, `units` and `descriptions`
/// (column → meaning). Each column's unit and meaning are also in its Arrow field
/// metadata ([`crate::table`]).
pub fn unit_metadata(columns: &[Stated], system: UnitSystem) -> Vec<(String, String)> {
    let mut units = serde_json::Map::new();
    let mut descriptions = serde_json::Map::new();
    let mut out = vec![("unit_system".to_owned(), system.name().to_owned())];
    for c in columns {
        units.insert(c.name.clone(), c.unit.into());
        descriptions.insert(c.name.clone(), c.meaning.into());
        out.push((format!("unit.{}", c.name), c.unit.to_owned()));
    }
    let attrs = serde_json::json!({
        "unit_system": system.name(),
        "units": units,
        "descriptions": descriptions,
    });
    out.push((
        "units".to_owned(),
        serde_json::Value::Object(units).to_string(),
    ));
    out.push(("PANDAS_ATTRS".to_owned(), attrs.to_string()));
    out
}

/// The significant digits a time is written with ([`recorded_time`]).
pub const TIME_DIGITS: usize = 15;

/// `v` rounded at the decimal place of the [`TIME_DIGITS`]-th significant digit of
/// `scale` (`v` itself when `scale` is 0 or not finite).
fn round_at(v: f64, scale: f64) -> f64 {
    if !(v.is_finite() && scale.is_finite() && scale != 0.0) {
        return v + 0.0;
    }
    // The decimal exponent of `scale` as written with TIME_DIGITS digits (so 9.99…95
    // rounding up to 10 counts as 10).
    let written = format!("{:.*e}", TIME_DIGITS - 1, scale.abs());
    let exponent: i32 = written[written.find('e').expect("an exponent") + 1..]
        .parse()
        .expect("an integer exponent");
    let decimals = TIME_DIGITS as i32 - 1 - exponent;
    if decimals < 0 {
        return v;
    }
    format!("{:.*}", decimals as usize, v)
        .parse::<f64>()
        .expect("a formatted number parses")
        + 0.0
}

/// A recorded time as the tables and `analysis.json` give it: rounded to
/// [`TIME_DIGITS`] significant digits. A frame's time is step × dt in f64, and the
/// product carries the rounding of the last bit: 30000 × 1e-5 is 0.30000000000000004
/// (and 0.18333000000000002 for 18333 × 1e-5). Fifteen digits, the decimal precision
/// of an f64, drop that noise and keep every step apart (a step of 1e-5 s is the
/// 15th digit only after 10¹⁰ steps).
pub fn recorded_time(t: f64) -> f64 {
    round_at(t, t)
}

/// The duration `later − earlier` of two recorded times, rounded at the place of the
/// 15th significant digit of the larger one (the difference is no more precise than
/// its operands).
pub fn time_between(later: f64, earlier: f64) -> f64 {
    let (later, earlier) = (recorded_time(later), recorded_time(earlier));
    round_at(later - earlier, later.abs().max(earlier.abs()))
}

/// `docs/tables.md`.
pub fn tables_markdown() -> String {
    let mut s = String::from(
        "# Tables written by `analyze`\n\n\
         Generated from `analyze/src/columns.rs` (a test keeps the two in step). Units are\n\
         SI as in the run archive: m, s, kg, J (temperatures m⟨δv²⟩ are energies), rad;\n\
         `1` is a dimensionless number, `count` a number of things, `σ` a length in sphere\n\
         diameters. Missing values are nulls.\n\n\
         Each file states its units. In a Parquet file, each column's Arrow field metadata\n\
         holds its `unit` and `description` (the meaning below), as pyarrow reads them\n\
         (`pq.read_schema(f).field(\"time\").metadata`); the file's metadata (its\n\
         key-value metadata, and pyarrow's `schema.metadata`) holds `unit.<column>` for\n\
         each column, `units`, all of them as a JSON object, `unit_system` (`si` or\n\
         `reduced`), and `PANDAS_ATTRS`, which pandas reads into `DataFrame.attrs`\n\
         (`pd.read_parquet(f).attrs[\"units\"]`, and `descriptions`). A\n\
         CSV file `NAME.csv` has a sidecar `NAME.units.csv` with one row per column\n\
         (`column`, `unit`, `meaning`): a comment line in the CSV itself would need an\n\
         option in `pandas.read_csv` and polars, the sidecar needs none.\n\n\
         Times (unit s; periods in reduced units) are written rounded to 15 significant\n\
         digits: a frame's time is step × dt in floating point, and the product's last\n\
         bit (30000 × 1e-5 = 0.30000000000000004) is noise, not resolution. A mean over\n\
         particles (a temperature, `mean_psi4`, a bin of the edge profile) is null when it\n\
         would be over fewer than 10 particles (or samples), never 0; a mean over frames\n\
         skips the frames where the quantity is null and says how many it used\n\
         (`t_square_frames`, …).\n\n\
         With `--units reduced` (`analyze run` and `analyze export`) every table is in the\n\
         run's reduced units instead, given in the column `reduced`: lengths in σ, areas in\n\
         σ², times in drive periods 1/ν (`period`), velocities in σ per period, energies and\n\
         temperatures in m g σ (m the sphere mass, g gravity); dimensionless numbers,\n\
         counts and angles are unchanged. A value in reduced units is the SI value divided\n\
         by σ, σ², 1/ν, σν or m g σ. `analysis.json` records the choice and the scales\n\
         (`units`). Times inside text (`crystallite_events`) stay in s.\n",
    );
    for (name, rows, columns) in TABLES.iter() {
        s.push_str(&format!(
            "\n## `{name}`\n\n{}{}.\n\n| column | unit | reduced | meaning |\n|---|---|---|---|\n",
            rows[..1].to_uppercase(),
            &rows[1..]
        ));
        for (c, unit, meaning) in columns {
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
