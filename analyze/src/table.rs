//! The analysis results as polars tables, and writing them as CSV or Parquet (chosen
//! by the file extension).
//!
//! Each analysis builds its own tables in its folder (`crate::analyses::*::table`,
//! e.g. [`crate::analyses::frames::table::frames_table`]) from the column builders here;
//! this module holds the per-particle table of one frame ([`particles_table`], for
//! `analyze export`) and the writers. Units are those of the run (SI); distances in the
//! profile are in σ. Every column's unit and meaning is in [`crate::columns`] (and
//! `docs/tables.md`); Parquet files carry the units in their key-value metadata. Missing values (a group without particles, an empty bin) are nulls.
//! The neighbour rules are columns of the frame and level tables, so every row says how
//! its ψ_k were computed.

use std::path::{Path, PathBuf};

use polars::io::csv::write::BatchedWriter as CsvBatched;
use polars::io::parquet::write::BatchedWriter as ParquetBatched;
use polars::io::parquet::write::KeyValueMetadata;
use polars::prelude::*;

use crate::columns::{UnitSystem, Units};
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

pub(crate) fn build(name: &str, columns: Vec<Column>) -> Result<DataFrame> {
    DataFrame::new_infer_height(columns).map_err(table_err(name))
}

/// A real column; −0.0 is written as 0.0 (adding +0.0 maps −0.0 to +0.0 and leaves
/// every other value, NaN included, as it is).
pub(crate) fn col(name: &str, values: Vec<f64>) -> Column {
    let values: Vec<f64> = values.into_iter().map(|v| v + 0.0).collect();
    Series::new(name.into(), values).into()
}

pub(crate) fn col_u64(name: &str, values: Vec<u64>) -> Column {
    Series::new(name.into(), values).into()
}

pub(crate) fn col_opt(name: &str, values: Vec<Option<f64>>) -> Column {
    let values: Vec<Option<f64>> = values.into_iter().map(|v| v.map(|v| v + 0.0)).collect();
    Series::new(name.into(), values).into()
}

pub(crate) fn col_str(name: &str, values: Vec<String>) -> Column {
    Series::new(name.into(), values).into()
}

pub(crate) fn col_bool(name: &str, values: Vec<bool>) -> Column {
    Series::new(name.into(), values).into()
}

pub(crate) fn col_opt_u32(name: &str, values: Vec<Option<u32>>) -> Column {
    Series::new(name.into(), values).into()
}

/// The columns that identify a level: index, stage, Γ, frames and time span.
/// The columns that say which level a row of a per-row table (one row per window
/// length, per particle, …) belongs to: `level`, `gamma`, `drive_phase`.
pub(crate) fn row_level_columns<'a>(levels: impl Iterator<Item = &'a LevelSummary>) -> Vec<Column> {
    let levels: Vec<&LevelSummary> = levels.collect();
    vec![
        col_u64("level", levels.iter().map(|l| l.level as u64).collect()),
        col("gamma", levels.iter().map(|l| l.gamma).collect::<Vec<_>>()),
        col(
            "drive_phase",
            levels.iter().map(|l| l.drive_phase).collect::<Vec<_>>(),
        ),
    ]
}

pub(crate) fn level_columns(levels: &[LevelSummary]) -> Vec<Column> {
    vec![
        col_u64("level", levels.iter().map(|l| l.level as u64).collect()),
        col_opt_u32("stage", levels.iter().map(|l| l.stage).collect()),
        col("gamma", levels.iter().map(|l| l.gamma).collect::<Vec<_>>()),
        col_u64("frames", levels.iter().map(|l| l.frames as u64).collect()),
        col(
            "time_start",
            levels.iter().map(|l| l.time_start).collect::<Vec<_>>(),
        ),
        col(
            "time_end",
            levels.iter().map(|l| l.time_end).collect::<Vec<_>>(),
        ),
        col(
            "drive_phase",
            levels.iter().map(|l| l.drive_phase).collect::<Vec<_>>(),
        ),
        col(
            "drive_phase_spread",
            levels
                .iter()
                .map(|l| l.drive_phase_spread)
                .collect::<Vec<_>>(),
        ),
    ]
}

/// One row per particle of an analysed frame.
pub fn particles_table(a: &AnalyzedFrame) -> Result<DataFrame> {
    let (f, s) = (&a.frame, &a.structure);
    let n = f.len();
    let p = |k: usize| f.positions.iter().map(|p| p[k]).collect::<Vec<f64>>();
    let v = |k: usize| f.velocities.iter().map(|v| v[k]).collect::<Vec<f64>>();
    build(
        "particles",
        vec![
            col("time", vec![f.time; n]),
            col_u64("step", vec![f.step; n]),
            col("gamma", vec![f.gamma; n]),
            col("drive_phase", vec![f.drive_phase; n]),
            col_u64("id", f.ids.iter().map(|&i| i as u64).collect()),
            col("x", p(0)),
            col("y", p(1)),
            col("z", p(2)),
            col("vx", v(0)),
            col("vy", v(1)),
            col("vz", v(2)),
            col_str(
                "phase",
                s.phase.iter().map(|p| p.name().to_owned()).collect(),
            ),
            col(
                "psi4_abs",
                s.psi4.iter().map(|p| p.norm()).collect::<Vec<_>>(),
            ),
            col(
                "psi4_arg",
                s.psi4.iter().map(|p| p.arg()).collect::<Vec<_>>(),
            ),
            col(
                "psi6_abs",
                s.psi6.iter().map(|p| p.norm()).collect::<Vec<_>>(),
            ),
            col(
                "psi6_arg",
                s.psi6.iter().map(|p| p.arg()).collect::<Vec<_>>(),
            ),
            col("psi4_coherence", s.psi4_coherence.clone()),
            col("psi6_coherence", s.psi6_coherence.clone()),
            Series::new(
                "layer".into(),
                s.layer.iter().map(|&l| l as i32).collect::<Vec<_>>(),
            )
            .into(),
            col("other_layer_fraction", s.other_layer_fraction.clone()),
            col("same_layer_fraction", s.same_layer_fraction.clone()),
            col("cell_area", s.cell_area.clone()),
            col_opt_u32("cluster", s.cluster.clone()),
            col_opt(
                "edge_distance_sigma",
                match &s.edge_distance {
                    Some(d) => d.iter().map(|d| Some(d / f.sigma)).collect(),
                    None => vec![None; n],
                },
            ),
        ],
    )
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
