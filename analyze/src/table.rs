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
//! profile are in σ. Parquet files carry the units in their key-value metadata. Missing
//! values (a group without particles, an empty bin) are nulls. The neighbour rules are
//! columns of the frame and level tables, so every row says how its ψ_k were computed.

use std::path::{Path, PathBuf};

use polars::io::csv::write::BatchedWriter as CsvBatched;
use polars::io::parquet::write::BatchedWriter as ParquetBatched;
use polars::io::parquet::write::KeyValueMetadata;
use polars::prelude::*;

use crate::columns::{Col, LEVEL, LEVEL_PHASE, PHASE, TableDef, UnitSystem, Units, Value};
use crate::error::{Error, Result};
use crate::partial::{Opener, Partial, PartialWriter, create_partial};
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

/// Writes a whole table to `path` (format from the extension).
///
/// The table is written to a hidden partial file beside `path` and renamed into place
/// once complete, so a failure (a full disk, say) leaves no partial table under the
/// final name; the error is then the file system's ("No space left on device"), not the
/// encoder's reading of it.
pub fn write_table(df: &mut DataFrame, path: &Path) -> Result<()> {
    write_table_in(df, path, &Units::Si)
}

/// [`write_table`] of the SI table `df` in `units` ([`in_units`]); a Parquet file's
/// unit metadata states them.
pub fn write_table_in(df: &mut DataFrame, path: &Path, units: &Units) -> Result<()> {
    write_table_through(df, path, units, create_partial)
}

/// The SI table `df` in `units`: every real column whose unit ([`crate::columns`])
/// differs between the systems is divided by its scale ([`Units::divisor`]).
pub fn in_units(df: &DataFrame, units: &Units) -> Result<DataFrame> {
    if *units == Units::Si {
        return Ok(df.clone());
    }
    let columns = df
        .columns()
        .iter()
        .map(|c| {
            let scale =
                crate::columns::unit_of(c.name().as_str()).map_or(1.0, |u| units.divisor(u));
            match c.f64() {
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
fn write_table_through(df: &mut DataFrame, path: &Path, units: &Units, open: Opener) -> Result<()> {
    let mut converted;
    let df = if *units == Units::Si {
        df
    } else {
        converted = in_units(df, units)?;
        &mut converted
    };
    let format = TableFormat::of_path(path)?;
    let (output, mut file) = Partial::open(path, open)?;
    let written = match format {
        TableFormat::Csv => CsvWriter::new(&mut file).finish(df),
        TableFormat::Parquet => parquet_writer(&mut file, df, units.system())
            .finish(df)
            .map(|_| ()),
    }
    .and_then(|()| std::io::Write::flush(&mut file).map_err(PolarsError::from));
    drop(file);
    match written {
        Err(e) => Err(output.error(table_err(path.display().to_string())(e))),
        Ok(()) => output.commit(),
    }
}

/// A Parquet writer that stores every column's unit ([`crate::columns::unit_metadata`]).
fn parquet_writer<W: std::io::Write>(
    file: W,
    df: &DataFrame,
    system: UnitSystem,
) -> ParquetWriter<W> {
    let units = crate::columns::unit_metadata(
        df.get_column_names().into_iter().map(|c| c.as_str()),
        system,
    );
    ParquetWriter::new(file).with_key_value_metadata(Some(KeyValueMetadata::from_static(units)))
}

enum Batched {
    Csv(CsvBatched<PartialWriter>),
    Parquet(Box<ParquetBatched<PartialWriter>>),
}

/// A table written in batches (one per frame, say) with a fixed schema: the schema of
/// the first batch. It is written to its partial file ([`crate::partial`]) and renamed
/// into place by [`TableStream::finish`]; a stream dropped unfinished (the input failed
/// half-way) leaves no file.
pub struct TableStream {
    path: PathBuf,
    format: TableFormat,
    writer: Option<Batched>,
    rows: u64,
    /// The units the (SI) batches are written in.
    units: Units,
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
            open: create_partial,
            output: None,
        }
    }

    /// The same stream, writing its SI batches in `units` ([`in_units`]).
    pub fn in_units(self, units: Units) -> Self {
        Self { units, ..self }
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
            let writer = match self.format {
                TableFormat::Csv => CsvWriter::new(file).batched(&schema).map(Batched::Csv),
                TableFormat::Parquet => parquet_writer(file, df, self.units.system())
                    .batched(&schema)
                    .map(|w| Batched::Parquet(Box::new(w))),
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
        self.output
            .take()
            .expect("opened with the writer")
            .commit()?;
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

    #[test]
    fn a_full_disk_is_named_and_leaves_no_partial_table() {
        use crate::partial::full_disk::{full_after, names_in, scratch};
        let dir = scratch("table");
        let column = Column::new("x".into(), (0..20_000).map(f64::from).collect::<Vec<_>>());
        for name in ["t.parquet", "t.csv"] {
            let path = dir.join(name);
            let mut df = DataFrame::new_infer_height(vec![column.clone()]).unwrap();
            let err =
                write_table_through(&mut df, &path, &Units::Si, full_after::<1000>).unwrap_err();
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
            write_table(&mut df, &path).unwrap();
            assert!(path.exists());
        }
        assert_eq!(names_in(&dir), ["t.csv", "t.parquet"]);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
