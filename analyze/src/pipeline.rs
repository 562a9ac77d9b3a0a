//! One run, end to end: stream the frames of its files, analyse the selected ones, group
//! them into Γ levels, and collect per-frame rows, level summaries and edge profiles.
//! The CLI's `run` command is this function plus writing its results.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::lindemann::LindemannParams;
use crate::phase::{AnalyzedFrame, FrameSummary, PhaseParams, analyze_frame};
use crate::profile::{EdgeProfile, ProfileParams, ProfileTable};
use crate::ramp::{LevelAccumulator, LevelSummary};
use crate::read::{RunFrames, RunGeometry};

/// Which frames are analysed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameSelection {
    /// Only frames inside the protocol's measurement windows (steady state).
    Measured,
    /// Every frame.
    All,
}

/// Which analyses a run computes (and which tables and figures it writes).
///
/// Every analysed frame is always analysed (phases, A_c/A_p, temperatures): the other
/// analyses are accumulators over those frames, and a disabled one is not accumulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Analyses {
    /// The `frames` table (one row per analysed frame) and A_c/A_p against time.
    pub frames: bool,
    /// Edge profiles: the `profile` table and the temperature-profile figure.
    pub profile: bool,
    /// Lindemann ratios per window: the `lindemann` table.
    pub lindemann: bool,
    /// Per-level means: the `ramp` table, A_c/A_p against Γ, the transition points.
    pub ramp: bool,
}

impl Analyses {
    /// All analyses (the default).
    pub const ALL: Self = Self {
        frames: true,
        profile: true,
        lindemann: true,
        ramp: true,
    };
    /// No analysis; enable some with [`Analyses::with`].
    pub const NONE: Self = Self {
        frames: false,
        profile: false,
        lindemann: false,
        ramp: false,
    };
    /// The analysis names, in table order.
    pub const NAMES: [&'static str; 4] = ["frames", "profile", "lindemann", "ramp"];

    /// These analyses with `name` switched to `on`; `None` for an unknown name.
    pub fn with(mut self, name: &str, on: bool) -> Option<Self> {
        match name {
            "frames" => self.frames = on,
            "profile" => self.profile = on,
            "lindemann" => self.lindemann = on,
            "ramp" => self.ramp = on,
            _ => return None,
        }
        Some(self)
    }

    /// Whether the analysis `name` is enabled (`false` for unknown names).
    pub fn has(&self, name: &str) -> bool {
        match name {
            "frames" => self.frames,
            "profile" => self.profile,
            "lindemann" => self.lindemann,
            "ramp" => self.ramp,
            _ => false,
        }
    }

    /// The enabled analyses' names, in table order.
    pub fn names(&self) -> Vec<&'static str> {
        Self::NAMES.into_iter().filter(|n| self.has(n)).collect()
    }
}

impl Default for Analyses {
    fn default() -> Self {
        Self::ALL
    }
}

/// Options of a run analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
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
    /// Which analyses to run. Default all.
    pub analyses: Analyses,
    /// Whether to collect [`RunAnalysis::timeline`], the readings of every frame for the
    /// time plot, transients included (with the `frames` analysis). Default `true`.
    pub timeline: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            phase: PhaseParams::default(),
            profile: ProfileParams::default(),
            lindemann: LindemannParams::default(),
            selection: FrameSelection::Measured,
            every: 1,
            from: f64::NEG_INFINITY,
            to: f64::INFINITY,
            analyses: Analyses::ALL,
            timeline: true,
        }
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

/// The readings of one frame on the time plot ([`RunAnalysis::timeline`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimePoint {
    pub time: f64,
    pub gamma: f64,
    /// Drive phase of the frame, rad in [0, 2π).
    pub drive_phase: f64,
    pub stage: Option<u32>,
    /// Whether the frame lies in a measurement window.
    pub measuring: bool,
    pub summary: FrameSummary,
}

/// The times at which Γ (or the protocol stage) changes along a timeline, with the new
/// Γ: the first point of every stretch after the first.
pub fn gamma_changes(timeline: &[TimePoint]) -> Vec<(f64, f64)> {
    timeline
        .windows(2)
        .filter(|w| w[0].gamma != w[1].gamma || w[0].stage != w[1].stage)
        .map(|w| (w[1].time, w[1].gamma))
        .collect()
}

/// Everything a run analysis produces.
#[derive(Debug, Clone)]
pub struct RunAnalysis {
    pub geometry: RunGeometry,
    pub rows: Vec<FrameRow>,
    pub levels: Vec<LevelSummary>,
    /// Edge profile per level that had a crystal edge: (level, Γ, profile).
    pub profiles: Vec<(usize, f64, ProfileTable)>,
    /// Edge profile pooled over every analysed frame.
    pub pooled_profile: Option<ProfileTable>,
    /// The analysed frame with the largest square area (for a snapshot plot).
    pub largest_crystal: Option<AnalyzedFrame>,
    /// The readings of every frame in the `from`..`to` window (each `every`-th of them),
    /// measured or not, transients included: the time plot's data. The tables use
    /// `rows`, the frames of the selection. Empty unless [`RunOptions::timeline`] and
    /// the `frames` analysis are chosen.
    pub timeline: Vec<TimePoint>,
    /// Frames read from the files (selected or not, repeats excluded).
    pub frames_read: u64,
    /// Frames skipped as repeats of already-read times (resumed runs).
    pub repeated_frames: u64,
    pub warnings: Vec<String>,
}

/// Analyses the run stored in `paths` (in order). `progress` sees every row as it is
/// made.
pub fn analyze_run(
    paths: &[PathBuf],
    options: &RunOptions,
    mut progress: impl FnMut(&FrameRow),
) -> Result<RunAnalysis> {
    options.phase.validate()?;
    options.lindemann.validate()?;
    if options.every == 0 {
        return Err(Error::InvalidParameter {
            name: "every",
            value: 0.0,
            allowed: "≥ 1",
        });
    }
    let mut frames = RunFrames::open(paths)?;
    let geometry = frames.geometry();
    let mut rows = Vec::new();
    let mut levels = Vec::new();
    let mut profiles = Vec::new();
    if options.from.is_nan() || options.to.is_nan() || options.from > options.to {
        return Err(Error::InvalidParameter {
            name: "from/to",
            value: options.from,
            allowed: "from ≤ to",
        });
    }
    let analyses = options.analyses;
    let mut pooled = EdgeProfile::new(options.profile)?;
    let mut current: Option<LevelAccumulator> = None;
    let mut largest: Option<AnalyzedFrame> = None;
    let (mut read, mut selected, mut in_window) = (0u64, 0u64, 0u64);
    let mut timeline = Vec::new();
    let with_timeline = options.timeline && analyses.frames;
    let close = |acc: LevelAccumulator,
                 levels: &mut Vec<LevelSummary>,
                 profiles: &mut Vec<_>|
     -> Result<()> {
        let (summary, profile) = acc.finish()?;
        if let Some(p) = profile {
            profiles.push((summary.level, summary.gamma, p));
        }
        levels.push(summary);
        Ok(())
    };
    for stamped in frames.by_ref() {
        let stamped = stamped?;
        read += 1;
        let t = stamped.frame.time;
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
        let gamma = analyzed.frame.gamma;
        if on_timeline {
            timeline.push(TimePoint {
                time: analyzed.frame.time,
                gamma,
                drive_phase: analyzed.frame.drive_phase,
                stage: stamped.stage,
                measuring: stamped.measuring,
                summary: analyzed.structure.summary,
            });
        }
        if !for_tables {
            continue;
        }
        if !current
            .as_ref()
            .is_some_and(|l| l.holds(stamped.stage, gamma))
        {
            if let Some(done) = current.take() {
                close(done, &mut levels, &mut profiles)?;
            }
            current = Some(LevelAccumulator::new(
                levels.len(),
                stamped.stage,
                gamma,
                analyses.profile.then_some(options.profile),
                analyses.lindemann.then_some(options.lindemann),
            )?);
        }
        let level = current.as_mut().expect("set above");
        level.accumulate(&analyzed);
        if analyses.profile {
            pooled.accumulate(&analyzed);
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
        close(done, &mut levels, &mut profiles)?;
    }
    if rows.is_empty() {
        return Err(Error::NoFrames {
            accumulator: "run",
            reason: match (read, options.selection) {
                (0, _) => "the files hold no particle frame",
                (_, FrameSelection::Measured) => {
                    "no frame lies in a measurement window (the protocol wrote no MeasurementStarted event); analyse all frames instead"
                }
                _ if options.from > f64::NEG_INFINITY || options.to < f64::INFINITY => {
                    "no frame was selected in the --from/--to time window"
                }
                _ => "no frame was selected",
            },
        });
    }
    let mut warnings = frames.warnings().to_vec();
    warnings.extend(levels.iter().filter_map(|l| match &l.lindemann {
        Err(reason)
            if reason != crate::ramp::LINDEMANN_NOT_CHOSEN && l.square_fraction.mean > 0.0 =>
        {
            Some(format!(
                "level {} (Γ = {}): no Lindemann ratio: {reason}",
                l.level, l.gamma
            ))
        }
        _ => None,
    }));
    Ok(RunAnalysis {
        geometry,
        rows,
        levels,
        profiles,
        pooled_profile: pooled.finish().ok(),
        largest_crystal: largest,
        timeline,
        frames_read: read,
        repeated_frames: frames.repeated_frames(),
        warnings,
    })
}
