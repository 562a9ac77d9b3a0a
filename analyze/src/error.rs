//! The one error type of the analysis library.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong while reading, analysing and writing.
#[derive(Debug, Error)]
pub enum Error {
    /// Two per-particle arrays of one frame disagree in length.
    #[error("frame has {expected} particle ids but {found} {what}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{what} of particle {index} is not finite")]
    NonFinite { what: &'static str, index: usize },
    /// A particle id appears twice in one frame.
    #[error("particle id {id} appears twice in one frame")]
    DuplicateId { id: u32 },
    /// A scalar parameter is out of its allowed range.
    #[error("{name} = {value} is out of range: must be {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// A run whose scales cannot give reduced units.
    #[error(
        "{}: reduced units need the run's {field}, which is {value}: must be {allowed}",
        path.display()
    )]
    ReducedUnits {
        path: PathBuf,
        field: &'static str,
        value: String,
        allowed: &'static str,
    },
    /// A particle lies outside the circular plate.
    #[error(
        "particle {index} is {distance:.6e} from the plate centre, outside the plate of radius {radius:.6e}"
    )]
    OutsidePlate {
        index: usize,
        distance: f64,
        radius: f64,
    },
    /// A query needs a radius beyond half the periodic box, where minimum-image
    /// distances stop being unique.
    #[error(
        "{what} needs a search radius of {needed:.6e}, more than half the smallest periodic box side ({half_box:.6e}); the box is too small or too sparse for it"
    )]
    BoxTooSmall {
        what: &'static str,
        needed: f64,
        half_box: f64,
    },
    /// A k-nearest query asked for more neighbours than can be found.
    #[error("particle {index} has only {found} neighbours within reach, {k} were asked for")]
    NotEnoughNeighbors {
        index: usize,
        k: usize,
        found: usize,
    },
    /// An accumulator was finished before it saw any usable frame.
    #[error("{accumulator}: no usable frame was accumulated ({reason})")]
    NoFrames {
        accumulator: &'static str,
        reason: &'static str,
    },
    /// The frame selection (`--from`/`--to`, measurement windows) left no frame: what
    /// was selected and what the run holds.
    #[error("run: no frame selected: {selected}; {holds}")]
    NothingSelected { selected: String, holds: String },
    /// An accumulator saw frames but nothing in them qualifies for the measurement.
    #[error("{accumulator}: nothing to measure ({reason})")]
    NothingToMeasure {
        accumulator: &'static str,
        reason: String,
    },
    /// An accumulator's frames do not fit together.
    #[error("{accumulator}: {reason}")]
    Inconsistent {
        accumulator: &'static str,
        reason: String,
    },
    /// The archive could not be read (the message names the file).
    #[error(transparent)]
    Archive(#[from] schemas::ReadError),
    /// The run's resolved scene (metadata `scene_json`) lacks what the analysis needs.
    #[error("{}: the resolved scene in the `run` metadata {reason}", path.display())]
    Scene { path: PathBuf, reason: String },
    /// The run's `/geometry` record does not describe a run.
    #[error("{}: the run's geometry record (channel /geometry) is unusable: {reason}", path.display())]
    Geometry { path: PathBuf, reason: String },
    /// An output that is one of the inputs, or a lock file.
    #[error(transparent)]
    Output(#[from] vlayer_cli::output::OutputError),
    /// Two files given as one run describe different runs.
    #[error("{} does not continue {}: {reason}", second.display(), first.display())]
    NotOneRun {
        first: PathBuf,
        second: PathBuf,
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A table could not be built or written (`table` names it or its file).
    #[error("table {table}: {source}")]
    Table {
        table: String,
        source: polars::error::PolarsError,
    },
    /// `analyze run` into a directory that already holds files, without `--overwrite`.
    #[error("output directory {} is not empty (it holds {entries} entries, {first} among them); pass --overwrite to replace the analysis there (the files analyze run writes; other files are kept), or choose another directory", path.display())]
    OutputNotEmpty {
        path: PathBuf,
        entries: usize,
        first: String,
    },
    /// An output file name has an extension this tool does not write.
    #[error("{}: unknown output format; use one of {allowed}", path.display())]
    OutputFormat {
        path: PathBuf,
        allowed: &'static str,
    },
    /// The viewer file could not be written.
    #[error("viewer file {}: {reason}", path.display())]
    Viewer { path: PathBuf, reason: String },
    /// A sweep directory (its manifest, or one of its runs) could not be analysed.
    #[error("sweep {}: {reason}", path.display())]
    Sweep { path: PathBuf, reason: String },
    /// A plot could not be drawn or saved.
    #[error("plot {}: {reason}", path.display())]
    Plot { path: PathBuf, reason: String },
}

/// Result with the library's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::InvalidParameter {
            name,
            value,
            allowed: "finite and > 0",
        })
    }
}

/// Checks that `value` lies in [0, 1].
pub(crate) fn unit_interval(name: &'static str, value: f64) -> Result<f64> {
    if (0.0..=1.0).contains(&value) {
        Ok(value)
    } else {
        Err(Error::InvalidParameter {
            name,
            value,
            allowed: "in [0, 1]",
        })
    }
}
