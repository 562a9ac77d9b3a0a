//! One run, end to end: stream the frames of its files, analyse the selected ones, group
//! them into Γ levels, collect per-frame rows and level summaries, and hand every
//! analysed frame to the chosen analyses' accumulators, which leave their results in
//! [`RunAnalysis::results`]. The CLI's `run` command is this function plus writing its
//! results.
//!
//! # Typed results without naming an analysis
//!
//! The pipeline is generic over `R`, the results of the analyses of one list: a plain
//! struct with one typed field per analysis, defined with the list
//! ([`crate::analyses::Results`]: `Option<…>` per analysis, `None` unless it ran), and
//! `Default` (all empty) before the first accumulator finishes. An analysis's
//! accumulator fills its own field in [`FrameAccumulator::finish`]; its tables and
//! figures read that field back. So each result keeps its type, with no downcast and
//! no field of an analysis here, and the pipeline names no analysis. The crate fixes `R`
//! once, with type aliases ([`crate::analyses::RunAnalysis`] and the others), so code
//! outside the pipeline writes no type parameter.

use std::path::PathBuf;

mod analysis;

use crate::error::{Error, Result};
use crate::lindemann::LindemannParams;
use crate::phase::{AnalyzedFrame, FrameSummary, PhaseParams, analyze_frame};
use crate::profile::ProfileParams;
use crate::ramp::{LevelAccumulator, LevelSummary};
use crate::read::{RunFrames, RunGeometry};
pub use analysis::{
    Analyses, Analysis, BOTH_FORMATS, Figure, FrameAccumulator, FramePlace, ReportOptions,
};

/// Which frames are analysed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameSelection {
    /// Only frames inside the protocol's measurement windows (steady state).
    Measured,
    /// Every frame.
    All,
}

/// Options of a run analysis, for the analyses of a list whose results are `R`.
pub struct AnalysisOptions<R: 'static> {
    pub phase: PhaseParams,
    pub profile: ProfileParams,
    pub lindemann: LindemannParams,
    /// Default [`FrameSelection::Measured`].
    pub selection: FrameSelection,
    /// Analyse every `every`-th selected frame. Default 1.
    pub every: usize,
    /// Time window, simulated seconds, inclusive: frames outside it are dropped before
    /// any other selection (measurement windows, stride). Default −∞..∞.
    pub from: f64,
    pub to: f64,
    /// Which analyses to run, among which list ([`Analyses`]; the default is every
    /// analysis of [`crate::analyses::ANALYSES`]).
    pub analyses: Analyses<R>,
    /// Whether to collect the readings of every frame for the time plot, transients
    /// included (the `frames` analysis's timeline). Default `true`.
    pub timeline: bool,
}

// By hand, not derived: a derive would ask `R` (the results, not stored here) to be
// `Copy`, `PartialEq` and `Debug`.
impl<R> Clone for AnalysisOptions<R> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<R> Copy for AnalysisOptions<R> {}

impl<R> PartialEq for AnalysisOptions<R> {
    fn eq(&self, o: &Self) -> bool {
        let Self {
            phase,
            profile,
            lindemann,
            selection,
            every,
            from,
            to,
            analyses,
            timeline,
        } = self;
        (phase, profile, lindemann, selection, every)
            == (&o.phase, &o.profile, &o.lindemann, &o.selection, &o.every)
            && (from, to, analyses, timeline) == (&o.from, &o.to, &o.analyses, &o.timeline)
    }
}

impl<R> std::fmt::Debug for AnalysisOptions<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AnalysisOptions")
            .field("phase", &self.phase)
            .field("profile", &self.profile)
            .field("lindemann", &self.lindemann)
            .field("selection", &self.selection)
            .field("every", &self.every)
            .field("from", &self.from)
            .field("to", &self.to)
            .field("analyses", &self.analyses)
            .field("timeline", &self.timeline)
            .finish()
    }
}

impl<R> AnalysisOptions<R> {
    /// Checks every option before anything is read: the phase thresholds, each
    /// analysis's own parameters (the edge profile's bin count among them), the stride
    /// and the time window (NaN refused).
    pub fn validate(&self) -> Result<()> {
        self.phase.validate()?;
        for a in self.analyses.list() {
            a.validate(self)?;
        }
        if self.every == 0 {
            return Err(Error::InvalidParameter {
                name: "every",
                value: 0.0,
                allowed: "≥ 1",
            });
        }
        for (name, value) in [("from", self.from), ("to", self.to)] {
            if value.is_nan() {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    allowed: "a time in s (not NaN), from ≤ to",
                });
            }
        }
        if self.from > self.to {
            return Err(Error::InvalidParameter {
                name: "from/to",
                value: self.from,
                allowed: "from ≤ to",
            });
        }
        Ok(())
    }
}

/// The numbers of one analysed frame, with its place in the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameRow {
    pub time: f64,
    pub step: u64,
    pub gamma: f64,
    /// Drive phase of the frame, rad in [0, 2π).
    pub drive_phase: f64,
    pub stage: Option<u32>,
    pub measuring: bool,
    /// Index of the level (see [`crate::ramp`]) the frame belongs to.
    pub level: usize,
    pub summary: FrameSummary,
}

/// Everything a run analysis produces: the run's own data, and the analyses' results
/// `R` ([`RunAnalysis::results`]).
#[derive(Debug, Clone)]
pub struct RunAnalysis<R> {
    pub geometry: RunGeometry,
    /// Where the geometry came from ([`crate::read::RunFrames::geometry_source`]).
    pub geometry_source: String,
    pub rows: Vec<FrameRow>,
    pub levels: Vec<LevelSummary>,
    /// The analysed frame with the largest square area (for a snapshot plot).
    pub largest_crystal: Option<AnalyzedFrame>,
    /// Frames read from the files (selected or not, repeats excluded).
    pub frames_read: u64,
    /// Frames skipped as repeats of already-read times (resumed runs).
    pub repeated_frames: u64,
    pub warnings: Vec<String>,
    /// The chosen analyses' results, each in its analysis's field (module
    /// documentation), put there by its accumulator.
    pub results: R,
}

/// Analyses the run stored in `paths` (in order). `progress` sees every row as it is
/// made.
///
/// Every selected frame is analysed once ([`analyze_frame`]) and handed to the
/// accumulator of every chosen analysis ([`crate::analyses`]).
pub fn analyze_run<R: Default>(
    paths: &[PathBuf],
    options: &AnalysisOptions<R>,
    mut progress: impl FnMut(&FrameRow),
) -> Result<RunAnalysis<R>> {
    options.validate()?;
    let mut frames = RunFrames::open(paths)?;
    let geometry = frames.geometry();
    let mut rows = Vec::new();
    let mut levels = Vec::new();
    let mut accumulators = Vec::new();
    for a in options.analyses.iter() {
        accumulators.extend(a.accumulator(options)?);
    }
    let mut current: Option<LevelAccumulator> = None;
    let mut largest: Option<AnalyzedFrame> = None;
    let (mut read, mut selected, mut in_window) = (0u64, 0u64, 0u64);
    let with_timeline = accumulators.iter().any(|a| a.wants_timeline());
    let close = |level: LevelAccumulator,
                 accumulators: &mut [Box<dyn FrameAccumulator<R>>],
                 levels: &mut Vec<LevelSummary>|
     -> Result<()> {
        let mut summary = level.finish()?;
        for a in accumulators {
            a.end_level(&mut summary)?;
        }
        levels.push(summary);
        Ok(())
    };
    // What the run holds, for the message when the selection leaves nothing.
    let (mut span, mut measured_span, mut measured) = (None, None, 0u64);
    let widen = |s: &mut Option<(f64, f64)>, t: f64| {
        *s = Some(s.map_or((t, t), |(a, b): (f64, f64)| (a.min(t), b.max(t))));
    };
    for stamped in frames.by_ref() {
        let stamped = stamped?;
        read += 1;
        let t = stamped.frame.time;
        widen(&mut span, t);
        if stamped.measuring {
            measured += 1;
            widen(&mut measured_span, t);
        }
        if t < options.from || t > options.to {
            continue;
        }
        in_window += 1;
        let on_timeline = with_timeline && (in_window - 1) % options.every as u64 == 0;
        let for_tables = (options.selection == FrameSelection::All || stamped.measuring) && {
            selected += 1;
            (selected - 1) % options.every as u64 == 0
        };
        if !(on_timeline || for_tables) {
            continue;
        }
        let analyzed = analyze_frame(stamped.frame, &options.phase)?;
        let place = FramePlace {
            stage: stamped.stage,
            measuring: stamped.measuring,
        };
        if on_timeline {
            for a in accumulators.iter_mut().filter(|a| a.wants_timeline()) {
                a.timeline(&analyzed, &place);
            }
        }
        if !for_tables {
            continue;
        }
        let gamma = analyzed.frame.gamma;
        if !current
            .as_ref()
            .is_some_and(|l| l.holds(stamped.stage, gamma))
        {
            if let Some(done) = current.take() {
                close(done, &mut accumulators, &mut levels)?;
            }
            current = Some(LevelAccumulator::new(levels.len(), stamped.stage, gamma));
        }
        current.as_mut().expect("set above").accumulate(&analyzed);
        for a in &mut accumulators {
            a.accumulate(&analyzed, &place)?;
        }
        let row = FrameRow {
            time: analyzed.frame.time,
            step: analyzed.frame.step,
            gamma,
            drive_phase: analyzed.frame.drive_phase,
            stage: stamped.stage,
            measuring: stamped.measuring,
            level: levels.len(),
            summary: analyzed.structure.summary,
        };
        progress(&row);
        rows.push(row);
        let area = analyzed.structure.summary.square_area;
        if largest
            .as_ref()
            .is_none_or(|l| area > l.structure.summary.square_area)
        {
            largest = Some(analyzed);
        }
    }
    if let Some(done) = current.take() {
        close(done, &mut accumulators, &mut levels)?;
    }
    if rows.is_empty() {
        let window = time_window(options.from, options.to);
        let frames_at = |n: u64, (a, b): (f64, f64)| format!("{n} frames at t = {a:.4} … {b:.4} s");
        return Err(match (span, measured_span, window) {
            (None, _, _) => Error::NoFrames {
                accumulator: "run",
                reason: "the files hold no particle frame",
            },
            (Some(all), _, Some(window)) if in_window == 0 => Error::NothingSelected {
                selected: format!("{window} holds none of the run's frames"),
                holds: format!("the run holds {}", frames_at(read, all)),
            },
            (Some(_), Some(m), Some(window)) if options.selection == FrameSelection::Measured => {
                Error::NothingSelected {
                    selected: format!(
                        "{window} holds {in_window} frames, none in a measurement window"
                    ),
                    holds: format!(
                        "the run's measurement windows hold {}; widen the window or pass --all-frames",
                        frames_at(measured, m)
                    ),
                }
            }
            (Some(_), None, _) if options.selection == FrameSelection::Measured => {
                Error::NoFrames {
                    accumulator: "run",
                    reason: "no frame lies in a measurement window (the protocol wrote no MeasurementStarted event); analyse all frames instead",
                }
            }
            _ => Error::NoFrames {
                accumulator: "run",
                reason: "no frame was selected",
            },
        });
    }
    let mut run = RunAnalysis {
        geometry,
        rows,
        levels,
        largest_crystal: largest,
        frames_read: read,
        repeated_frames: frames.repeated_frames(),
        geometry_source: frames.geometry_source(),
        warnings: frames.warnings().to_vec(),
        results: R::default(),
    };
    for a in accumulators {
        a.finish(&mut run)?;
    }
    Ok(run)
}

/// Which frames the tables use, in words.
pub fn selection_note(selection: FrameSelection) -> &'static str {
    match selection {
        FrameSelection::Measured => "measurement windows only, the steady state",
        FrameSelection::All => "every frame (--all-frames)",
    }
}

/// The `--from`/`--to` window as the command line gave it, or `None` for all of the run.
fn time_window(from: f64, to: f64) -> Option<String> {
    match (from > f64::NEG_INFINITY, to < f64::INFINITY) {
        (false, false) => None,
        (true, false) => Some(format!("--from {from} s")),
        (false, true) => Some(format!("--to {to} s")),
        (true, true) => Some(format!("--from {from} s --to {to} s")),
    }
}
