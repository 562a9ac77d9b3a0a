//! The analysis results as polars tables, and writing them as CSV or Parquet (chosen
//! by the file extension).
//!
//! A table is a [`TableDef`] ([`crate::columns`]): each column defined once, with its
//! unit, meaning and getter from the table's row type. Each analysis defines its tables
//! in its folder (`crate::analyses::*::table`, e.g.
//! [`crate::analyses::frames::table::FRAMES`]) and builds them here
//! ([`TableDef::build`]); the columns that identify a level are shared ([`LevelRow`]).
//! This module also holds the per-particle table of one frame ([`PARTICLES`], for
//! `analyze export`) and the writers. Units are those of the run (SI); distances in the
//! profile are in σ. Every written table states its columns' units and meanings
//! ([`crate::columns::stated`]): a Parquet file in each column's Arrow field metadata
//! (`unit`, `description`; what pyarrow reads) and in its key-value metadata
//! ([`crate::columns::unit_metadata`], with `PANDAS_ATTRS` for pandas), a CSV file in
//! its sidecar `NAME.units.csv` ([`units_sidecar`]), so that the CSV itself stays
//! plain. Times are written as recorded ([`crate::columns::recorded_time`]). Missing
//! values (a group of fewer than [`crate::temperature::MIN_PARTICLES`] particles, an
//! empty bin) are nulls. The neighbour rules are columns of the frame and level tables,
//! so every row says how its ψ_k were computed.

use std::path::{Path, PathBuf};

use polars::io::csv::write::BatchedWriter as CsvBatched;
use polars::io::parquet::write::BatchedWriter as ParquetBatched;
use polars::io::parquet::write::KeyValueMetadata;
use polars::prelude::*;
use polars_parquet::write::KeyValue;

use crate::columns::{
    Col, LEVEL, LEVEL_PHASE, PHASE, Stated, TableDef, UnitSystem, Units, Value, stated,
};
use crate::error::{Error, Result};
use crate::partial::{Opener, Partial, PartialWriter, create_partial, prepare_whole};
use crate::phase::AnalyzedFrame;
use crate::ramp::LevelSummary;

/// Output table format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableFormat {
    Csv,
    Parquet,
}

impl TableFormat {
    /// The format named by a path's extension (`.csv` or `.parquet`).
    pub fn of_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("csv") => Ok(Self::Csv),
            Some("parquet") => Ok(Self::Parquet),
            _ => Err(Error::OutputFormat {
                path: path.to_owned(),
                allowed: "`.csv`, `.parquet`",
            }),
        }
    }

    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Csv => "csv",
            Self::Parquet => "parquet",
        }
    }
}

fn table_err(table: impl Into<String>) -> impl FnOnce(PolarsError) -> Error {
    let table = table.into();
    move |source| Error::Table { table, source }
}

fn build(name: &str, columns: Vec<Column>) -> Result<DataFrame> {
    DataFrame::new_infer_height(columns).map_err(table_err(name))
}

/// A real column; −0.0 is written as 0.0 (adding +0.0 maps −0.0 to +0.0 and leaves
/// every other value, NaN included, as it is).
pub(crate) fn col(name: &str, values: Vec<f64>) -> Column {
    let values: Vec<f64> = values.into_iter().map(|v| v + 0.0).collect();
    Series::new(name.into(), values).into()
}

/// A nullable real column, −0.0 written as 0.0 (as [`col`]).
pub(crate) fn col_opt(name: &str, values: Vec<Option<f64>>) -> Column {
    let values: Vec<Option<f64>> = values.into_iter().map(|v| v.map(|v| v + 0.0)).collect();
    Series::new(name.into(), values).into()
}

impl<T> Col<T> {
    /// The column of these rows.
    fn column(&self, rows: &[T]) -> Column {
        let name = self.name;
        let series = |s: Series| -> Column { s.into() };
        match self.value {
            Value::Real(g) => col(name, rows.iter().map(g).collect()),
            Value::OptReal(g) => col_opt(name, rows.iter().map(g).collect()),
            Value::Count(g) => series(Series::new(
                name.into(),
                rows.iter().map(g).collect::<Vec<_>>(),
            )),
            Value::OptCount(g) => series(Series::new(
                name.into(),
                rows.iter().map(g).collect::<Vec<_>>(),
            )),
            Value::OptU32(g) => series(Series::new(
                name.into(),
                rows.iter().map(g).collect::<Vec<_>>(),
            )),
            Value::Int(g) => series(Series::new(
                name.into(),
                rows.iter().map(g).collect::<Vec<_>>(),
            )),
            Value::Bool(g) => series(Series::new(
                name.into(),
                rows.iter().map(g).collect::<Vec<_>>(),
            )),
            Value::Text(g) => series(Series::new(
                name.into(),
                rows.iter().map(g).collect::<Vec<_>>(),
            )),
        }
    }
}

impl<T> TableDef<T> {
    /// The table of these rows, a column per [`Col`], in order.
    pub fn build(&self, rows: &[T]) -> Result<DataFrame> {
        build(self.name, self.columns().map(|c| c.column(rows)).collect())
    }
}

/// A row of a table with one row per Γ level (or per level and something else): it has
/// its level's summary, from which the shared level columns read.
pub trait LevelRow: Sized + 'static {
    fn summary(&self) -> &LevelSummary;

    /// The columns that identify a level: index, stage, Γ, frames, time span, drive
    /// phase and its spread.
    const LEVEL: [Col<Self>; 8] = [
        Col::new(LEVEL[0], Value::Count(|r| r.summary().level as u64)),
        Col::new(LEVEL[1], Value::OptU32(|r| r.summary().stage)),
        Col::new(LEVEL[2], Value::Real(|r| r.summary().gamma)),
        Col::new(LEVEL[3], Value::Count(|r| r.summary().frames as u64)),
        Col::new(LEVEL[4], Value::Real(|r| r.summary().time_start)),
        Col::new(LEVEL[5], Value::Real(|r| r.summary().time_end)),
        Col::new(LEVEL_PHASE[0], Value::Real(|r| r.summary().drive_phase)),
        Col::new(
            LEVEL_PHASE[1],
            Value::Real(|r| r.summary().drive_phase_spread),
        ),
    ];

    /// The columns that say which level a row of a per-row table (one row per window
    /// length, per particle, …) belongs to: `level`, `gamma`, `drive_phase`.
    const ROW_LEVEL: [Col<Self>; 3] = [
        Col::new(LEVEL[0], Value::Count(|r| r.summary().level as u64)),
        Col::new(LEVEL[2], Value::Real(|r| r.summary().gamma)),
        Col::new(LEVEL_PHASE[0], Value::Real(|r| r.summary().drive_phase)),
    ];
}

/// A level and something of it (its neighbour rules, its Lindemann ratios, one
/// particle's, …).
impl<X: 'static> LevelRow for (LevelSummary, X) {
    fn summary(&self) -> &LevelSummary {
        &self.0
    }
}

/// One particle of an analysed frame, with the frame's time: a row of [`PARTICLES`].
pub struct ParticleRow {
    pub time: f64,
    pub step: u64,
    pub gamma: f64,
    pub drive_phase: f64,
    pub id: u32,
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    pub phase: crate::phase::Phase,
    pub psi4: nalgebra::Complex<f64>,
    pub psi6: nalgebra::Complex<f64>,
    pub psi4_coherence: f64,
    pub psi6_coherence: f64,
    pub layer: i8,
    pub other_layer_fraction: f64,
    pub same_layer_fraction: f64,
    pub cell_area: f64,
    pub cluster: Option<u32>,
    /// Signed distance to the crystal boundary, σ.
    pub edge_distance_sigma: Option<f64>,
}

/// `analyze export`'s table: one row per particle of a frame.
pub const PARTICLES: TableDef<ParticleRow> = TableDef {
    name: "particles",
    rows: "`analyze export` to .parquet/.csv: one row per (frame, particle)",
    columns: &[&[
        Col::new(
            ("time", "s", "simulated time of the frame"),
            Value::Real(|r| r.time),
        ),
        Col::new(
            ("step", "count", "integration step of the frame"),
            Value::Count(|r| r.step),
        ),
        Col::new(
            ("gamma", "1", "commanded Γ at the frame"),
            Value::Real(|r| r.gamma),
        ),
        Col::new(PHASE, Value::Real(|r| r.drive_phase)),
        Col::new(
            ("id", "count", "particle id"),
            Value::Count(|r| r.id as u64),
        ),
        Col::new(("x", "m", "position x"), Value::Real(|r| r.position[0])),
        Col::new(("y", "m", "position y"), Value::Real(|r| r.position[1])),
        Col::new(("z", "m", "height z"), Value::Real(|r| r.position[2])),
        Col::new(("vx", "m/s", "velocity x"), Value::Real(|r| r.velocity[0])),
        Col::new(("vy", "m/s", "velocity y"), Value::Real(|r| r.velocity[1])),
        Col::new(("vz", "m/s", "velocity z"), Value::Real(|r| r.velocity[2])),
        Col::new(
            ("phase", "text", "square, hexagonal or liquid"),
            Value::Text(|r| r.phase.name().to_owned()),
        ),
        Col::new(("psi4_abs", "1", "|ψ₄|"), Value::Real(|r| r.psi4.norm())),
        Col::new(("psi4_arg", "rad", "arg ψ₄"), Value::Real(|r| r.psi4.arg())),
        Col::new(("psi6_abs", "1", "|ψ₆|"), Value::Real(|r| r.psi6.norm())),
        Col::new(("psi6_arg", "rad", "arg ψ₆"), Value::Real(|r| r.psi6.arg())),
        Col::new(
            ("psi4_coherence", "1", "local ψ₄ coherence c₄"),
            Value::Real(|r| r.psi4_coherence),
        ),
        Col::new(
            ("psi6_coherence", "1", "local ψ₆ coherence c₆"),
            Value::Real(|r| r.psi6_coherence),
        ),
        Col::new(
            (
                "layer",
                "1",
                "−1 below mid-gap, 0 in the mid-gap band, +1 above",
            ),
            Value::Int(|r| r.layer as i32),
        ),
        Col::new(
            (
                "other_layer_fraction",
                "1",
                "weighted share of square-rule bonds into the other layer",
            ),
            Value::Real(|r| r.other_layer_fraction),
        ),
        Col::new(
            (
                "same_layer_fraction",
                "1",
                "weighted share of hexagonal-rule bonds within the own layer",
            ),
            Value::Real(|r| r.same_layer_fraction),
        ),
        Col::new(
            ("cell_area", "m²", "Voronoi cell area"),
            Value::Real(|r| r.cell_area),
        ),
        Col::new(
            (
                "cluster",
                "count",
                "square cluster index, largest first (null for a non-square particle)",
            ),
            Value::OptU32(|r| r.cluster),
        ),
        Col::new(
            (
                "edge_distance_sigma",
                "σ",
                "signed distance to the crystal boundary, negative inside (null without a boundary)",
            ),
            Value::OptReal(|r| r.edge_distance_sigma),
        ),
    ]],
};

/// One row per particle of an analysed frame ([`PARTICLES`]).
pub fn particles_table(a: &AnalyzedFrame) -> Result<DataFrame> {
    let (f, s) = (&a.frame, &a.structure);
    let rows: Vec<ParticleRow> = (0..f.len())
        .map(|k| ParticleRow {
            time: f.time,
            step: f.step,
            gamma: f.gamma,
            drive_phase: f.drive_phase,
            id: f.ids[k],
            position: f.positions[k],
            velocity: f.velocities[k],
            phase: s.phase[k],
            psi4: s.psi4[k],
            psi6: s.psi6[k],
            psi4_coherence: s.psi4_coherence[k],
            psi6_coherence: s.psi6_coherence[k],
            layer: s.layer[k],
            other_layer_fraction: s.other_layer_fraction[k],
            same_layer_fraction: s.same_layer_fraction[k],
            cell_area: s.cell_area[k],
            cluster: s.cluster[k],
            edge_distance_sigma: s.edge_distance.as_ref().map(|d| d[k] / f.sigma),
        })
        .collect();
    PARTICLES.build(&rows)
}

/// Writes a whole table to `path` (format from the extension), its columns' meanings
/// looked up in the tables named `tables` ([`crate::columns::stated`]); a CSV file gets
/// its units sidecar ([`units_sidecar`]).
///
/// The table is written to a hidden partial file beside `path` and renamed into place
/// once complete, so a failure (a full disk, say) leaves no partial table under the
/// final name; the error is then the file system's ("No space left on device"), not the
/// encoder's reading of it.
pub fn write_table(df: &mut DataFrame, path: &Path, tables: &[&str]) -> Result<()> {
    write_table_in(df, path, &Units::Si, tables)
}

/// [`write_table`] of the SI table `df` in `units` ([`in_units`]); its unit metadata
/// (or sidecar) states them.
pub fn write_table_in(
    df: &mut DataFrame,
    path: &Path,
    units: &Units,
    tables: &[&str],
) -> Result<()> {
    write_table_through(df, path, units, tables, create_partial)
}

/// The units sidecar of the CSV table `path`: `NAME.units.csv` beside `NAME.csv`, a
/// CSV with one row per column of the table: `column`, `unit`, `meaning`. The table
/// itself has no comment line, so `pandas.read_csv` and polars read it without options.
pub fn units_sidecar(path: &Path) -> PathBuf {
    path.with_extension("units.csv")
}

/// The bytes of a units sidecar ([`units_sidecar`]) of these columns.
fn sidecar_bytes(columns: &[Stated]) -> std::result::Result<Vec<u8>, PolarsError> {
    let text = |f: &dyn Fn(&Stated) -> &str| columns.iter().map(f).collect::<Vec<_>>();
    let mut df = DataFrame::new_infer_height(vec![
        Column::new("column".into(), text(&|c| c.name.as_str())),
        Column::new("unit".into(), text(&|c| c.unit)),
        Column::new("meaning".into(), text(&|c| c.meaning)),
    ])?;
    let mut bytes = Vec::new();
    CsvWriter::new(&mut bytes).finish(&mut df)?;
    Ok(bytes)
}

/// The columns of `df` as its file states them.
fn stated_columns(df: &DataFrame, system: UnitSystem, tables: &[&str]) -> Vec<Stated> {
    stated(
        df.get_column_names().into_iter().map(|c| c.as_str()),
        system,
        tables,
    )
}

/// The SI table `df` in `units`: every real column whose unit ([`crate::columns`])
/// differs between the systems is divided by its scale ([`Units::divisor`]), and every
/// time (unit `s`) is then rounded as recorded ([`crate::columns::recorded_time`]), in
/// either system.
pub fn in_units(df: &DataFrame, units: &Units) -> Result<DataFrame> {
    let columns = df
        .columns()
        .iter()
        .map(|c| {
            let unit = crate::columns::unit_of(c.name().as_str());
            let scale = unit.map_or(1.0, |u| units.divisor(u));
            let time = unit == Some("s");
            match c.f64() {
                Ok(values) if time => values
                    .apply_values(|v| crate::columns::recorded_time(v / scale + 0.0))
                    .into_series()
                    .into_column(),
                Ok(values) if scale != 1.0 => values
                    .apply_values(|v| v / scale + 0.0)
                    .into_series()
                    .into_column(),
                _ => c.clone(),
            }
        })
        .collect();
    build("units", columns)
}

/// [`write_table_in`] through the partial file `open` opens.
fn write_table_through(
    df: &mut DataFrame,
    path: &Path,
    units: &Units,
    tables: &[&str],
    open: Opener,
) -> Result<()> {
    let df = &mut in_units(df, units)?;
    let format = TableFormat::of_path(path)?;
    let columns = stated_columns(df, units.system(), tables);
    let (output, mut file) = Partial::open(path, open)?;
    let written = match format {
        TableFormat::Csv => CsvWriter::new(&mut file).finish(df),
        TableFormat::Parquet => parquet_writer(&mut file, df, &columns, units.system())
            .and_then(|w| w.finish(df))
            .map(|_| ()),
    }
    .and_then(|()| std::io::Write::flush(&mut file).map_err(PolarsError::from));
    drop(file);
    if let Err(e) = written {
        return Err(output.error(table_err(path.display().to_string())(e)));
    }
    commit_with_sidecar(output, format, &columns, open)
}

/// Commits a complete table; a CSV table with its units sidecar, which is written
/// first, so that a failure to write it leaves the table (and any earlier one) as it
/// was.
fn commit_with_sidecar(
    output: Partial,
    format: TableFormat,
    columns: &[Stated],
    open: Opener,
) -> Result<()> {
    if format != TableFormat::Csv {
        return output.commit();
    }
    let sidecar = units_sidecar(output.path());
    let bytes = sidecar_bytes(columns).map_err(table_err(sidecar.display().to_string()))?;
    let sidecar = prepare_whole(&sidecar, &bytes, open)?;
    output.commit()?;
    sidecar.commit()
}

/// The Arrow schema of `df` as polars writes it to Parquet (`ARROW:schema`), with each
/// column's unit and meaning in its field metadata (`unit`, `description`).
fn documented_arrow_schema(df: &DataFrame, columns: &[Stated]) -> ArrowSchema {
    df.schema()
        .to_arrow(CompatLevel::newest())
        .iter_values()
        .zip(columns)
        .map(|(field, c)| {
            let mut metadata = field.metadata.as_deref().cloned().unwrap_or_default();
            metadata.insert("unit".into(), c.unit.into());
            metadata.insert("description".into(), c.meaning.into());
            let field = field.clone().with_metadata(metadata);
            (field.name.clone(), field)
        })
        .collect()
}

/// A Parquet writer that states every column's unit and meaning: in its Arrow field
/// metadata and in the file's key-value metadata ([`crate::columns::unit_metadata`]).
///
/// Polars keeps no metadata on its fields, but writes a file's Arrow schema (the
/// `ARROW:schema` key, which pyarrow reads its fields from) from the key-value metadata
/// it is given when that holds one: so this writer gives the schema polars would write
/// ([`documented_arrow_schema`]), with the field metadata added.
fn parquet_writer<W: std::io::Write>(
    file: W,
    df: &DataFrame,
    columns: &[Stated],
    system: UnitSystem,
) -> std::result::Result<ParquetWriter<W>, PolarsError> {
    polars_ensure!(
        columns.len() == df.width(),
        ComputeError: "{} columns stated for a table of {}", columns.len(), df.width()
    );
    let units = crate::columns::unit_metadata(columns, system);
    let schema = arrow_schema_entry(&documented_arrow_schema(df, columns), &units);
    let entries = std::iter::once(schema)
        .chain(units.into_iter().map(|(key, value)| KeyValue {
            key,
            value: Some(value),
        }))
        .collect();
    Ok(ParquetWriter::new(file).with_key_value_metadata(Some(KeyValueMetadata::Static(entries))))
}

/// The `ARROW:schema` entry of a Parquet file: `schema`, with `metadata` as its schema
/// metadata, as an IPC schema message, length-prefixed and base64-encoded, as polars
/// writes it (`polars_parquet::write::schema_to_metadata_key`, which has no schema
/// metadata: pyarrow takes a file's schema metadata from there, not from the file's
/// key-value metadata, when the entry is present).
fn arrow_schema_entry(schema: &ArrowSchema, metadata: &[(String, String)]) -> KeyValue {
    use base64::Engine as _;
    use polars_arrow::io::ipc::write::{default_ipc_fields, schema_to_bytes};
    let metadata = metadata
        .iter()
        .map(|(k, v)| (k.as_str().into(), v.as_str().into()))
        .collect();
    let fields = default_ipc_fields(schema.iter_values());
    let bytes = schema_to_bytes(schema, &fields, Some(&metadata));
    let mut prefixed = Vec::with_capacity(bytes.len() + 8);
    prefixed.extend_from_slice(&[255u8; 4]);
    prefixed.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
    prefixed.extend_from_slice(&bytes);
    KeyValue {
        key: "ARROW:schema".to_owned(),
        value: Some(base64::engine::general_purpose::STANDARD.encode(&prefixed)),
    }
}

enum Batched {
    Csv(CsvBatched<PartialWriter>),
    Parquet(Box<ParquetBatched<PartialWriter>>),
}

/// A table written in batches (one per frame, say) with a fixed schema: the schema of
/// the first batch. A CSV stream writes its units sidecar ([`units_sidecar`]) when it
/// finishes. It is written to its partial file (`partial.rs`) and renamed
/// into place by [`TableStream::finish`]; a stream dropped unfinished (the input failed
/// half-way) leaves no file.
pub struct TableStream {
    path: PathBuf,
    format: TableFormat,
    writer: Option<Batched>,
    rows: u64,
    /// The units the (SI) batches are written in.
    units: Units,
    /// The tables the columns' meanings are looked up in ([`crate::columns::stated`]).
    tables: &'static [&'static str],
    /// The columns as the file states them (known with the first batch).
    columns: Vec<Stated>,
    /// Opens the partial file.
    open: Opener,
    /// The partial file being written (dropped after `writer`, which writes to it).
    output: Option<Partial>,
}

impl TableStream {
    /// Prepares to write `path`; the file is created with the first batch.
    pub fn new(path: &Path) -> Result<Self> {
        Ok(Self::with_format(path, TableFormat::of_path(path)?))
    }

    /// Prepares to write `path` in `format`, whatever its extension.
    pub fn with_format(path: &Path, format: TableFormat) -> Self {
        Self {
            format,
            path: path.to_owned(),
            writer: None,
            rows: 0,
            units: Units::Si,
            tables: &[],
            columns: Vec::new(),
            open: create_partial,
            output: None,
        }
    }

    /// The same stream, writing its SI batches in `units` ([`in_units`]).
    pub fn in_units(self, units: Units) -> Self {
        Self { units, ..self }
    }

    /// The same stream, its columns' meanings looked up in the tables named `tables`.
    pub fn documented_by(self, tables: &'static [&'static str]) -> Self {
        Self { tables, ..self }
    }

    /// The same stream, opening its partial file with `open`.
    pub(crate) fn through(self, open: Opener) -> Self {
        Self { open, ..self }
    }

    /// The error of a failed write: the file system's if it had one. The partial file
    /// is removed, so no partial table is left under any name.
    fn failed(&mut self, e: PolarsError) -> Error {
        self.writer = None;
        let other = table_err(self.path.display().to_string())(e);
        match self.output.take() {
            Some(output) => output.error(other),
            None => other,
        }
    }

    pub fn write(&mut self, df: &DataFrame) -> Result<()> {
        let converted = in_units(df, &self.units)?;
        let df = &converted;
        if self.writer.is_none() {
            let (output, file) = Partial::open(&self.path, self.open)?;
            self.output = Some(output);
            let schema = df.schema().as_ref().clone();
            self.columns = stated_columns(df, self.units.system(), self.tables);
            let writer = match self.format {
                TableFormat::Csv => CsvWriter::new(file).batched(&schema).map(Batched::Csv),
                TableFormat::Parquet => {
                    parquet_writer(file, df, &self.columns, self.units.system())
                        .and_then(|w| w.batched(&schema))
                        .map(|w| Batched::Parquet(Box::new(w)))
                }
            };
            let writer = writer.map_err(|e| self.failed(e))?;
            self.writer = Some(writer);
        }
        let written = match self.writer.as_mut().expect("created above") {
            Batched::Csv(w) => w.write_batch(df),
            Batched::Parquet(w) => w.write_batch(df),
        };
        written.map_err(|e| self.failed(e))?;
        self.rows += df.height() as u64;
        Ok(())
    }

    /// Closes the file; returns the rows written. A stream that saw no batch writes no
    /// file.
    pub fn finish(mut self) -> Result<u64> {
        let finished = match self.writer.take() {
            None => return Ok(self.rows),
            Some(Batched::Csv(mut w)) => w.finish(),
            Some(Batched::Parquet(w)) => w.finish().map(|_| ()),
        };
        finished.map_err(|e| self.failed(e))?;
        let output = self.output.take().expect("opened with the writer");
        commit_with_sidecar(output, self.format, &self.columns, self.open)?;
        Ok(self.rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_columns_write_negative_zero_as_zero() {
        let c = col("x", vec![-0.0, -1.0, f64::NAN]);
        let v = c.f64().unwrap();
        assert!(v.get(0).unwrap().is_sign_positive() && v.get(0) == Some(0.0));
        assert_eq!(v.get(1), Some(-1.0));
        assert!(v.get(2).unwrap().is_nan());
        let o = col_opt("y", vec![Some(-0.0), None]);
        assert!(o.f64().unwrap().get(0).unwrap().is_sign_positive());
        assert_eq!(o.f64().unwrap().get(1), None);
    }

    /// A small `frames`-like table: a time with the product's noise, a count, a text.
    fn timed() -> DataFrame {
        DataFrame::new_infer_height(vec![
            col("time", vec![30000.0 * 1e-5, 18333.0 * 1e-5, 7.0 / 60.0]),
            Column::new("step".into(), vec![30000u64, 18333, 7000]),
            Column::new("square_rule".into(), vec!["a", "b", "c"]),
            Column::new("not_a_column".into(), vec![1.0f64, 2.0, 3.0]),
        ])
        .unwrap()
    }

    /// The field metadata of a Parquet file as polars reads its Arrow schema.
    fn field_metadata(path: &Path) -> Vec<(String, Option<String>, Option<String>)> {
        let mut reader = ParquetReader::new(std::fs::File::open(path).unwrap());
        let schema = reader.schema().unwrap();
        schema
            .iter_values()
            .map(|f| {
                let get = |k: &str| {
                    f.metadata
                        .as_ref()
                        .and_then(|m| m.get(k))
                        .map(|v| v.to_string())
                };
                (f.name.to_string(), get("unit"), get("description"))
            })
            .collect()
    }

    #[test]
    fn parquet_fields_carry_their_unit_and_meaning_in_their_arrow_metadata() {
        let dir = crate::partial::full_disk::scratch("field-metadata");
        let (path, plain) = (dir.join("t.parquet"), dir.join("plain.parquet"));
        let mut df = timed();
        write_table(&mut df, &path, &["frames"]).unwrap();
        let some = |s: &str| Some(s.to_owned());
        assert_eq!(
            field_metadata(&path),
            [
                (
                    "time".into(),
                    some("s"),
                    some("simulated time of the frame")
                ),
                (
                    "step".into(),
                    some("count"),
                    some("integration step of the frame")
                ),
                (
                    "square_rule".into(),
                    some("text"),
                    some("neighbour rule of ψ₄, layers, coherence and clusters")
                ),
                ("not_a_column".into(), some("undocumented"), some("")),
            ]
        );
        // The schema is polars' own but for the metadata: the file reads back the same.
        ParquetWriter::new(std::fs::File::create(&plain).unwrap())
            .finish(&mut in_units(&df, &Units::Si).unwrap())
            .unwrap();
        let schema = |p: &Path| {
            let mut r = ParquetReader::new(std::fs::File::open(p).unwrap());
            let s = r.schema().unwrap();
            s.iter_values()
                .map(|f| (f.name.clone(), f.dtype.clone(), f.is_nullable))
                .collect::<Vec<_>>()
        };
        assert_eq!(schema(&path), schema(&plain));
        assert!(field_metadata(&plain).iter().all(|f| f.1.is_none()));
        let back = ParquetReader::new(std::fs::File::open(&path).unwrap())
            .finish()
            .unwrap();
        assert!(back.equals_missing(&in_units(&df, &Units::Si).unwrap()));
        // A column's meaning is its table's: `drive_phase` of a level, not of a frame.
        let mut levels = DataFrame::new_infer_height(vec![col("drive_phase", vec![0.5])]).unwrap();
        write_table(&mut levels, &path, &["ramp"]).unwrap();
        assert_eq!(
            field_metadata(&path)[0].2.as_deref(),
            Some(crate::columns::LEVEL_PHASE[0].2)
        );
        // In reduced units, the reduced unit.
        let reduced = Units::Reduced(crate::columns::Scales {
            sigma: 1e-3,
            mass: 1e-6,
            gravity: 9.81,
            period: 0.02,
        });
        write_table_in(&mut df, &path, &reduced, &["frames"]).unwrap();
        assert_eq!(field_metadata(&path)[0].1.as_deref(), Some("period"));
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_csv_table_has_a_units_sidecar_beside_it() {
        let dir = crate::partial::full_disk::scratch("sidecar");
        let path = dir.join("t.csv");
        write_table(&mut timed(), &path, &["frames"]).unwrap();
        let sidecar = dir.join("t.units.csv");
        assert_eq!(units_sidecar(&path), sidecar);
        let read = |p: &Path| {
            CsvReadOptions::default()
                .try_into_reader_with_file_path(Some(p.to_owned()))
                .unwrap()
                .finish()
                .unwrap()
        };
        let units = read(&sidecar);
        let text = |c: &str| -> Vec<String> {
            let c = units.column(c).unwrap().str().unwrap();
            (0..c.len())
                .map(|k| c.get(k).unwrap_or("").to_owned())
                .collect()
        };
        assert_eq!(
            text("column"),
            ["time", "step", "square_rule", "not_a_column"]
        );
        assert_eq!(text("unit"), ["s", "count", "text", "undocumented"]);
        // Meanings with commas are quoted, and read back whole.
        assert_eq!(
            text("meaning")[2],
            "neighbour rule of ψ₄, layers, coherence and clusters"
        );
        // The table itself is plain: its header is its first line.
        assert_eq!(read(&path).get_column_names().len(), 4);
        // A streamed CSV gets its sidecar too, and a stream that fails leaves none.
        std::fs::remove_file(&sidecar).unwrap();
        let mut stream = TableStream::new(&path)
            .unwrap()
            .documented_by(&["particles"]);
        stream.write(&timed()).unwrap();
        stream.finish().unwrap();
        assert!(sidecar.exists());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn times_are_written_as_recorded_without_the_products_last_bit() {
        use crate::columns::{recorded_time, time_between};
        assert_eq!(30000.0 * 1e-5, 0.30000000000000004);
        assert_eq!(recorded_time(30000.0 * 1e-5), 0.3);
        assert_eq!(recorded_time(18333.0 * 1e-5), 0.18333);
        assert_eq!(recorded_time(-0.0), 0.0);
        assert!(recorded_time(-0.0).is_sign_positive());
        assert_eq!(time_between(0.38333, 0.28333), 0.1);
        // Consecutive steps stay apart, and a time already short is unchanged.
        for steps in [1u64, 1_000_000_000, 9_999_999_999] {
            let (t, next) = (steps as f64 * 1e-5, (steps + 1) as f64 * 1e-5);
            assert!(recorded_time(t) < recorded_time(next), "{steps}");
            assert!((recorded_time(t) - t).abs() <= 5e-15 * t, "{steps}");
        }
        for t in [0.28333, 7.0 / 60.0, 1e-300, f64::MAX] {
            assert!((recorded_time(t) - t).abs() <= 5e-15 * t, "{t}");
        }
        assert!(recorded_time(f64::NAN).is_nan());
        // In the written tables, SI and reduced.
        let dir = crate::partial::full_disk::scratch("times");
        let path = dir.join("t.csv");
        write_table(&mut timed(), &path, &[]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.contains("\n0.3,30000,") && text.contains("\n0.18333,"),
            "{text}"
        );
        let reduced = Units::Reduced(crate::columns::Scales {
            sigma: 1e-3,
            mass: 1e-6,
            gravity: 9.81,
            period: 1.0 / 60.0,
        });
        write_table_in(&mut timed(), &path, &reduced, &[]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\n18.0,30000,"), "{text}");
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_full_disk_is_named_and_leaves_no_partial_table() {
        use crate::partial::full_disk::{full_after, names_in, scratch};
        let dir = scratch("table");
        let column = Column::new("x".into(), (0..20_000).map(f64::from).collect::<Vec<_>>());
        for name in ["t.parquet", "t.csv"] {
            let path = dir.join(name);
            let mut df = DataFrame::new_infer_height(vec![column.clone()]).unwrap();
            let err = write_table_through(&mut df, &path, &Units::Si, &[], full_after::<1000>)
                .unwrap_err();
            let text = err.to_string();
            assert!(
                text.contains("No space left on device") && text.contains(name),
                "{text}"
            );
            assert!(!path.exists(), "a partial {name} under its final name");
            assert!(names_in(&dir).iter().all(|n| !n.ends_with(".partial")));
            // So does a table written in batches, whichever batch meets the full disk.
            for room in [full_after::<100>, full_after::<200_000>] {
                let mut stream = TableStream::new(&path).unwrap().through(room);
                let mut outcome = Ok(());
                for _ in 0..20 {
                    outcome = stream.write(&df);
                    if outcome.is_err() {
                        break;
                    }
                }
                let text = outcome.and_then(|()| stream.finish().map(|_| ()));
                let text = text.unwrap_err().to_string();
                assert!(
                    text.contains("No space left on device") && text.contains(name),
                    "{text}"
                );
                assert!(!path.exists(), "a partial {name} under its final name");
                assert!(names_in(&dir).iter().all(|n| !n.ends_with(".partial")));
            }
            // A stream dropped half-way (its input failed) leaves no file either.
            let mut stream = TableStream::new(&path).unwrap();
            stream.write(&df).unwrap();
            drop(stream);
            assert!(!path.exists());
            // With room, the same table lands under its name and nothing else is left.
            write_table(&mut df, &path, &[]).unwrap();
            assert!(path.exists());
        }
        assert_eq!(names_in(&dir), ["t.csv", "t.parquet", "t.units.csv"]);
        // A CSV table that fits when its sidecar does not: neither is written, and the
        // table already there stays as it was.
        let path = dir.join("t.csv");
        let before = std::fs::read(&path).unwrap();
        let mut small = DataFrame::new_infer_height(vec![col("x", vec![1.0])]).unwrap();
        let err =
            write_table_through(&mut small, &path, &Units::Si, &[], full_after::<20>).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("No space left on device") && text.contains("t.units.csv"),
            "{text}"
        );
        assert_eq!(std::fs::read(&path).unwrap(), before);
        assert_eq!(names_in(&dir), ["t.csv", "t.parquet", "t.units.csv"]);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
