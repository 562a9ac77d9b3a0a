//! Per-Γ-level summaries of a run: the frames of one protocol level averaged into one
//! row (phase fractions, A_c/A_p, temperatures; the `lindemann` analysis measures the
//! level's Lindemann ratios, and the `profile` analysis its edge profile, each in its
//! own result, see [`crate::analyses`]). A Γ ramp then reads as a table with one row per
//! level.
//!
//! A level is a maximal run of consecutive analysed frames with the same protocol stage
//! and Γ. Means come with the standard error of the mean over frames, s/√n, which
//! treats frames as independent; frames a drive period apart are correlated, so read it
//! as a lower bound.

use crate::error::{Error, Result};
use crate::phase::{AnalyzedFrame, FrameSummary};
use crate::temperature::GroupTemperature;

/// A mean over frames with its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanSe {
    pub mean: f64,
    /// s/√n (NaN for a single sample).
    pub std_error: f64,
    /// Frames that had the quantity.
    pub count: usize,
}

impl MeanSe {
    /// Mean and standard error of the samples; `None` when there are none.
    pub fn of(samples: &[f64]) -> Option<Self> {
        let n = samples.len();
        if n == 0 {
            return None;
        }
        let mean = samples.iter().sum::<f64>() / n as f64;
        let std_error = if n > 1 {
            let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            (var / n as f64).sqrt()
        } else {
            f64::NAN
        };
        Some(Self {
            mean,
            std_error,
            count: n,
        })
    }
}

/// Everything a level row holds.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelSummary {
    /// Position of the level in the run (0, 1, …).
    pub level: usize,
    pub stage: Option<u32>,
    pub gamma: f64,
    pub frames: usize,
    pub time_start: f64,
    pub time_end: f64,
    /// Drive phase of the level's first frame, rad, and the largest angular distance of
    /// another frame's phase from it (0 when every frame is at the same phase).
    pub drive_phase: f64,
    pub drive_phase_spread: f64,
    pub square_fraction: MeanSe,
    pub hexagonal_fraction: MeanSe,
    pub liquid_fraction: MeanSe,
    /// A_c / A_p.
    pub square_area_fraction: MeanSe,
    /// Largest square cluster's area over A_p.
    pub largest_cluster_area_fraction: MeanSe,
    /// Temperatures (J) of all, square and liquid particles, over the frames that had
    /// such particles.
    pub t_xy_all: Option<MeanSe>,
    pub t_z_all: Option<MeanSe>,
    pub t_xy_square: Option<MeanSe>,
    pub t_z_square: Option<MeanSe>,
    pub t_xy_liquid: Option<MeanSe>,
    pub t_z_liquid: Option<MeanSe>,
}

/// Accumulates the frames of one level.
#[derive(Debug, Clone)]
pub struct LevelAccumulator {
    level: usize,
    stage: Option<u32>,
    gamma: f64,
    times: Vec<f64>,
    phases: Vec<f64>,
    summaries: Vec<FrameSummary>,
}

impl LevelAccumulator {
    /// The accumulator of the level at position `level` in the run, of this stage and Γ.
    pub fn new(level: usize, stage: Option<u32>, gamma: f64) -> Self {
        Self {
            level,
            stage,
            gamma,
            times: Vec::new(),
            phases: Vec::new(),
            summaries: Vec::new(),
        }
    }

    /// Whether a frame of this stage and Γ belongs to the level.
    pub fn holds(&self, stage: Option<u32>, gamma: f64) -> bool {
        self.stage == stage && self.gamma == gamma
    }

    pub fn accumulate(&mut self, analyzed: &AnalyzedFrame) {
        self.times.push(analyzed.frame.time);
        self.phases.push(analyzed.frame.drive_phase);
        self.summaries.push(analyzed.structure.summary);
    }

    /// The level's row.
    pub fn finish(self) -> Result<LevelSummary> {
        let s = &self.summaries;
        let (Some(&time_start), Some(&time_end)) = (self.times.first(), self.times.last()) else {
            return Err(Error::NoFrames {
                accumulator: "level",
                reason: "a level needs at least one frame",
            });
        };
        let each = |f: &dyn Fn(&FrameSummary) -> f64| {
            MeanSe::of(&s.iter().map(f).collect::<Vec<_>>()).expect("non-empty")
        };
        let temp = |g: &dyn Fn(&FrameSummary) -> Option<GroupTemperature>, z: bool| {
            MeanSe::of(
                &s.iter()
                    .filter_map(g)
                    .map(|t| if z { t.t_z } else { t.t_xy })
                    .collect::<Vec<_>>(),
            )
        };
        Ok(LevelSummary {
            level: self.level,
            stage: self.stage,
            gamma: self.gamma,
            frames: s.len(),
            time_start,
            time_end,
            drive_phase: self.phases[0],
            drive_phase_spread: phase_spread(&self.phases),
            square_fraction: each(&|f| f.square_fraction),
            hexagonal_fraction: each(&|f| f.hexagonal_fraction),
            liquid_fraction: each(&|f| f.liquid_fraction),
            square_area_fraction: each(&|f| f.square_area_fraction),
            largest_cluster_area_fraction: each(&|f| f.largest_cluster_area / f.plate_area),
            t_xy_all: temp(&|f| f.temperature_all, false),
            t_z_all: temp(&|f| f.temperature_all, true),
            t_xy_square: temp(&|f| f.temperature_square, false),
            t_z_square: temp(&|f| f.temperature_square, true),
            t_xy_liquid: temp(&|f| f.temperature_liquid, false),
            t_z_liquid: temp(&|f| f.temperature_liquid, true),
        })
    }
}

/// Checks a transition threshold (a mean A_c/A_p): finite and in [0, 1]. NaN would
/// compare false everywhere and no transition would ever be found.
pub fn check_transition_threshold(threshold: f64) -> Result<f64> {
    if (0.0..=1.0).contains(&threshold) {
        Ok(threshold)
    } else {
        Err(Error::InvalidParameter {
            name: "transition threshold (--transition-threshold)",
            value: threshold,
            allowed: "a mean area fraction in [0, 1]",
        })
    }
}

/// Transition points of a ramp from its level rows in run order, with the square phase
/// "present" at a level when its mean A_c/A_p is at least `threshold`:
/// nucleation = Γ of the first level where it is present; melting = Γ of the first level
/// after the last one where it is present (where it disappears), `None` when it is
/// still present at the end of the run.
pub fn transition_gammas(levels: &[LevelSummary], threshold: f64) -> (Option<f64>, Option<f64>) {
    let present = |l: &LevelSummary| l.square_area_fraction.mean >= threshold;
    let nucleation = levels.iter().find(|l| present(l)).map(|l| l.gamma);
    let melting = levels
        .iter()
        .rposition(present)
        .and_then(|last| levels.get(last + 1))
        .map(|l| l.gamma);
    (nucleation, melting)
}

/// The A_c/A_p at or below which the crystal counts as gone (docs/paper.md (c)).
pub const GONE_AREA_FRACTION: f64 = 0.005;

/// Γ of the first level from which the crystal is gone for good: the level after the
/// last one whose mean A_c/A_p is above `gone` (so it and every later level are at or
/// below it). `None` when no level is above `gone` (there was never a crystal to lose)
/// or the last level still is (it is not gone by the end of the run).
pub fn crystal_gone_gamma(levels: &[LevelSummary], gone: f64) -> Option<f64> {
    let last = levels
        .iter()
        .rposition(|l| l.square_area_fraction.mean > gone)?;
    levels.get(last + 1).map(|l| l.gamma)
}

/// How the square phase disappears along a ramp: from the level where its mean
/// A_c/A_p is largest (the first such) to the first later level where it is below the
/// threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disappearance {
    pub gamma_max: f64,
    pub max_area_fraction: f64,
    /// Γ of the first later level below the threshold.
    pub gamma_gone: f64,
    /// gamma_gone − gamma_max.
    pub width: f64,
    /// Levels from the maximum to that level, both included.
    pub levels: usize,
}

/// The disappearance of the square phase (see [`Disappearance`]); `None` when no level
/// after the maximum falls below `threshold` (or there is no level).
pub fn disappearance(levels: &[LevelSummary], threshold: f64) -> Option<Disappearance> {
    let area = |l: &LevelSummary| l.square_area_fraction.mean;
    let top = (0..levels.len()).fold(None, |best: Option<usize>, k| match best {
        Some(b) if area(&levels[b]) >= area(&levels[k]) => best,
        _ => Some(k),
    })?;
    let gone = (top + 1..levels.len()).find(|&k| area(&levels[k]) < threshold)?;
    Some(Disappearance {
        gamma_max: levels[top].gamma,
        max_area_fraction: area(&levels[top]),
        gamma_gone: levels[gone].gamma,
        width: levels[gone].gamma - levels[top].gamma,
        levels: gone - top + 1,
    })
}

/// The largest angular distance of a drive phase from the first one, rad in [0, π]
/// (0 when every phase is the first; 0 for no phase).
pub fn phase_spread(phases: &[f64]) -> f64 {
    let Some(&first) = phases.first() else {
        return 0.0;
    };
    phases
        .iter()
        .map(|p| {
            let d = (p - first).rem_euclid(std::f64::consts::TAU);
            d.min(std::f64::consts::TAU - d)
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level(k: usize, gamma: f64, area: f64) -> LevelSummary {
        let m = MeanSe::of(&[area]).unwrap();
        LevelSummary {
            level: k,
            stage: Some(k as u32),
            gamma,
            frames: 1,
            time_start: 0.0,
            time_end: 0.0,
            drive_phase: 0.0,
            drive_phase_spread: 0.0,
            square_fraction: m,
            hexagonal_fraction: m,
            liquid_fraction: m,
            square_area_fraction: m,
            largest_cluster_area_fraction: m,
            t_xy_all: None,
            t_z_all: None,
            t_xy_square: None,
            t_z_square: None,
            t_xy_liquid: None,
            t_z_liquid: None,
        }
    }

    #[test]
    fn disappearance_runs_from_the_maximum_to_the_first_level_below_the_threshold() {
        let areas = [0.0, 0.3, 0.6, 0.4, 0.2, 0.01, 0.3];
        let levels: Vec<_> = areas
            .iter()
            .enumerate()
            .map(|(k, &a)| level(k, [1.8, 1.9, 2.0, 2.1, 2.2, 2.3, 2.4][k], a))
            .collect();
        let d = disappearance(&levels, 0.05).unwrap();
        assert_eq!((d.gamma_max, d.max_area_fraction, d.levels), (2.0, 0.6, 4));
        assert!((d.gamma_gone - 2.3).abs() < 1e-12 && (d.width - 0.3).abs() < 1e-12);
        // Today's definitions are kept: melting is after the *last* level present.
        assert_eq!(transition_gammas(&levels, 0.05), (Some(1.9), None));
        assert!(disappearance(&levels[..5], 0.05).is_none());
        // Gone: the level after the last one above 0.005; not while the last is above.
        assert_eq!(crystal_gone_gamma(&levels, GONE_AREA_FRACTION), None);
        let tail = [0.0, 0.2, 0.004, 0.03, 0.005, 0.001];
        let falling: Vec<_> = tail
            .iter()
            .enumerate()
            .map(|(k, &a)| level(k, 2.0 + 0.2 * k as f64, a))
            .collect();
        assert_eq!(
            crystal_gone_gamma(&falling, GONE_AREA_FRACTION),
            Some(falling[4].gamma)
        );
        let never: Vec<_> = (0..3).map(|k| level(k, 2.0, 0.005)).collect();
        assert_eq!(crystal_gone_gamma(&never, GONE_AREA_FRACTION), None);
        assert!(disappearance(&[], 0.05).is_none());
    }

    #[test]
    fn mean_and_standard_error() {
        let m = MeanSe::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(m.mean, 2.5);
        assert!((m.std_error - (5.0f64 / 3.0 / 4.0).sqrt()).abs() < 1e-15);
        assert!(MeanSe::of(&[2.0]).unwrap().std_error.is_nan());
        assert!(MeanSe::of(&[]).is_none());
    }
}
