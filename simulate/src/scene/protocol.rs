//! The `[protocol]` table: fixed, step and ramp protocols, their Γ levels (a ramp's on an
//! exact decimal grid) and the steady-state rule's parameters.

use super::raw::RawProtocol;
use super::{Check, D, shown};
use serde::{Deserialize, Serialize};

/// Run protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Protocol {
    Fixed {
        gamma: f64,
        duration: f64,
    },
    Step {
        gamma: f64,
        duration: f64,
        gamma_after: f64,
        duration_after: f64,
    },
    Ramp {
        gamma_start: f64,
        gamma_end: f64,
        gamma_step: f64,
        settle_max: f64,
        measure: f64,
        /// Measurement window of the last level, s (`None`: `measure`). Set by
        /// `protocol.measure_last`, and by `simulate resume --remeasure`, which ends a
        /// ramp at one of its levels and measures it longer.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        measure_last: Option<f64>,
    },
}

/// The steady-state rule's parameters (see `protocol`), shared by every protocol.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Steady {
    /// Shortest wait at a Γ before a steady state may be declared, s.
    pub settle_min: f64,
    /// Drive periods per averaging window.
    pub window_periods: u32,
    /// Allowed difference of two window means, in combined standard errors.
    pub tolerance: f64,
}

impl Protocol {
    /// The Γ at t = 0.
    pub fn initial_gamma(&self) -> f64 {
        match *self {
            Protocol::Fixed { gamma, .. } | Protocol::Step { gamma, .. } => gamma,
            Protocol::Ramp { gamma_start, .. } => gamma_start,
        }
    }

    /// The number of Γ levels, computed without building them (a ramp's count is
    /// bounded by [`MAX_RAMP_LEVELS`] when the scene is validated).
    pub fn level_count(&self) -> u64 {
        match *self {
            Protocol::Fixed { .. } => 1,
            Protocol::Step { .. } => 2,
            Protocol::Ramp {
                gamma_start,
                gamma_end,
                gamma_step,
                ..
            } => {
                let intervals = RampGrid::new(gamma_start, gamma_end, gamma_step).intervals;
                // Saturates for absurd steps (refused by validation).
                (intervals + 1.0).min(u64::MAX as f64) as u64
            }
        }
    }

    /// The Γ levels of a ramp (inclusive of both ends), or the levels of the other kinds.
    pub fn levels(&self) -> Vec<f64> {
        match *self {
            Protocol::Fixed { gamma, .. } => vec![gamma],
            Protocol::Step {
                gamma, gamma_after, ..
            } => vec![gamma, gamma_after],
            Protocol::Ramp {
                gamma_start,
                gamma_end,
                gamma_step,
                ..
            } => {
                let grid = RampGrid::new(gamma_start, gamma_end, gamma_step);
                let n = self.level_count().min(MAX_RAMP_LEVELS);
                (0..n).map(|i| grid.level(i)).collect()
            }
        }
    }

    /// Largest Γ the protocol commands.
    pub fn max_gamma(&self) -> f64 {
        self.levels().into_iter().fold(0.0, f64::max)
    }

    /// Simulated time the protocol takes, s, at most (ramps: every level waiting settle_max).
    pub fn max_duration(&self) -> f64 {
        match *self {
            Protocol::Fixed { duration, .. } => duration,
            Protocol::Step {
                duration,
                duration_after,
                ..
            } => duration + duration_after,
            Protocol::Ramp {
                settle_max,
                measure,
                measure_last,
                ..
            } => {
                self.level_count() as f64 * (settle_max + measure)
                    + measure_last.map_or(0.0, |last| (last - measure).max(0.0))
            }
        }
    }

    /// The measurement window at ramp level `stage`, s (`None` for the other kinds).
    pub fn measure_at(&self, stage: u64) -> Option<f64> {
        match *self {
            Protocol::Ramp {
                measure,
                measure_last,
                ..
            } => Some(match measure_last {
                Some(last) if stage + 1 >= self.level_count() => last,
                _ => measure,
            }),
            _ => None,
        }
    }
}

/// Most Γ levels a ramp may have (each level is at least settle_min + measure long).
pub const MAX_RAMP_LEVELS: u64 = 10_000;

/// The levels of a ramp as exact decimals of its grid: level i is
/// (start·K ± i·step·K)/K for the smallest decimal scale K = 10^d (d ≤ 9) at which start
/// and step are whole numbers, so that 1.8 + 4 × 0.025 is the Γ written 1.9, not
/// 1.9000000000000001. Ends or steps of more digits fall back to start ± i·step.
#[derive(Debug, Clone, Copy)]
struct RampGrid {
    start: f64,
    step: f64,
    sign: f64,
    /// Number of steps from start to end (not rounded to a whole number when huge).
    intervals: f64,
    /// (start·K, step·K, K) when both are decimals of at most 9 digits.
    decimal: Option<(f64, f64, f64)>,
}

impl RampGrid {
    fn new(start: f64, end: f64, step: f64) -> Self {
        let span = end - start;
        let sign = if span < 0.0 { -1.0 } else { 1.0 };
        let whole = |x: f64, k: f64| {
            let xk = (x * k).round();
            (xk.abs() < 2f64.powi(52) && xk / k == x).then_some(xk)
        };
        let decimal = (0..=9).find_map(|d| {
            let k = 10f64.powi(d);
            Some((whole(start, k)?, whole(step, k)?, k))
        });
        let intervals = match decimal.and_then(|(_, step_k, k)| Some((whole(end, k)?, step_k))) {
            // Exact on the grid: whole numbers of at most 2^52.
            Some((end_k, step_k)) if step_k > 0.0 => {
                let start_k = decimal.map_or(0.0, |(s, _, _)| s);
                ((end_k - start_k).abs() / step_k).floor()
            }
            _ => (span.abs() / step + 1e-9).floor(),
        };
        RampGrid {
            start,
            step,
            sign,
            intervals,
            decimal,
        }
    }

    /// Level i, from the integer index (never by summing steps).
    fn level(&self, i: u64) -> f64 {
        match self.decimal {
            Some((start_k, step_k, k)) => (start_k + self.sign * step_k * i as f64) / k,
            None => self.start + self.sign * self.step * i as f64,
        }
    }
}

pub(super) fn resolve(c: &mut Check, pr: &RawProtocol) -> (Protocol, Steady) {
    let gamma_ok = |x: f64| (0.0..=50.0).contains(&x);
    let gamma_allowed = "0 ≤ Γ ≤ 50";
    let pkind = c.choice(
        "protocol.kind",
        &pr.kind,
        D.protocol_kind,
        &["fixed", "step", "ramp"],
    );
    let not_for = |c: &mut Check, keys: &[(&str, Option<f64>)]| {
        for (key, v) in keys {
            if let Some(v) = v {
                c.fail(
                    &format!("protocol.{key}"),
                    v,
                    format!("not used by protocol.kind = \"{pkind}\""),
                );
            }
        }
    };
    let ramp_keys = [
        ("gamma_end", pr.gamma_end),
        ("gamma_step", pr.gamma_step),
        ("settle_max", pr.settle_max),
        ("measure", pr.measure),
        ("measure_last", pr.measure_last),
    ];
    let steady = Steady {
        settle_min: c.num(
            "protocol.settle_min",
            pr.settle_min,
            D.settle_min,
            |x| x >= 0.0,
            "≥ 0 s",
        ),
        window_periods: c.int(
            "protocol.steady_window_periods",
            pr.steady_window_periods,
            D.steady_window_periods,
            2,
            1_000_000,
        ) as u32,
        tolerance: c.num(
            "protocol.steady_tolerance",
            pr.steady_tolerance,
            D.steady_tolerance,
            |x| x > 0.0,
            "> 0 standard errors",
        ),
    };
    let step_keys = [
        ("gamma_after", pr.gamma_after),
        ("duration_after", pr.duration_after),
    ];
    let gamma = c.required("protocol.gamma", pr.gamma, gamma_ok, gamma_allowed);
    let protocol = match pkind {
        "fixed" | "step" => {
            not_for(c, &ramp_keys);
            let duration = c.required("protocol.duration", pr.duration, |x| x > 0.0, "> 0 s");
            if pkind == "fixed" {
                not_for(c, &step_keys);
                Protocol::Fixed { gamma, duration }
            } else {
                Protocol::Step {
                    gamma,
                    duration,
                    gamma_after: c.required(
                        "protocol.gamma_after",
                        pr.gamma_after,
                        gamma_ok,
                        gamma_allowed,
                    ),
                    duration_after: c.required(
                        "protocol.duration_after",
                        pr.duration_after,
                        |x| x > 0.0,
                        "> 0 s",
                    ),
                }
            }
        }
        _ => {
            not_for(c, &[("duration", pr.duration)]);
            not_for(c, &step_keys);
            let settle_min = steady.settle_min;
            let settle_max = c.num(
                "protocol.settle_max",
                pr.settle_max,
                D.settle_max.max(settle_min),
                |x| x >= settle_min,
                "≥ settle_min s",
            );
            Protocol::Ramp {
                gamma_start: gamma,
                gamma_end: c.required("protocol.gamma_end", pr.gamma_end, gamma_ok, gamma_allowed),
                gamma_step: c.num(
                    "protocol.gamma_step",
                    pr.gamma_step,
                    D.gamma_step,
                    |x| x > 0.0,
                    "> 0",
                ),
                settle_max,
                measure: c.num(
                    "protocol.measure",
                    pr.measure,
                    D.measure,
                    |x| x > 0.0,
                    "> 0 s",
                ),
                measure_last: c.opt(
                    "protocol.measure_last",
                    pr.measure_last,
                    |x| x > 0.0,
                    "> 0 s",
                ),
            }
        }
    };
    if let Protocol::Ramp {
        gamma_start,
        gamma_end,
        gamma_step,
        ..
    } = protocol
        && gamma_start.is_finite()
        && gamma_end.is_finite()
    {
        let levels = RampGrid::new(gamma_start, gamma_end, gamma_step).intervals + 1.0;
        if levels > MAX_RAMP_LEVELS as f64 {
            let smallest = (gamma_end - gamma_start).abs() / (MAX_RAMP_LEVELS - 1) as f64;
            let levels = if levels < 1e12 {
                format!("{levels:.0}")
            } else {
                format!("{levels:.3e}")
            };
            c.fail(
                "protocol.gamma_step",
                shown(gamma_step),
                format!(
                    "makes {levels} levels from gamma = {gamma_start} to gamma_end = {gamma_end}, more than the {MAX_RAMP_LEVELS} allowed; use a gamma_step of at least {smallest}"
                ),
            );
        }
    }
    (protocol, steady)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(start: f64, end: f64, step: f64) -> Protocol {
        Protocol::Ramp {
            gamma_start: start,
            gamma_end: end,
            gamma_step: step,
            settle_max: 1.0,
            measure: 1.0,
            measure_last: None,
        }
    }

    #[test]
    fn ramp_levels_are_the_decimals_of_the_grid() {
        let levels = ramp(1.8, 1.9, 0.025).levels();
        assert_eq!(levels, [1.8, 1.825, 1.85, 1.875, 1.9]);
        // Summed or multiplied in binary, the last would be 1.9000000000000001.
        assert_ne!(1.8 + 4.0 * 0.025, 1.9);
        assert_eq!(ramp(2.0, 1.7, 0.1).levels(), [2.0, 1.9, 1.8, 1.7]);
        assert_eq!(ramp(0.3, 0.6, 0.1).levels(), [0.3, 0.4, 0.5, 0.6]);
        // A step of more digits than the grid allows still gives the float levels.
        let odd = ramp(1.0, 1.0 + 3.0 * std::f64::consts::PI, std::f64::consts::PI);
        assert_eq!(odd.level_count(), 4);
    }

    #[test]
    fn absurd_ramp_steps_are_counted_without_building_the_levels() {
        let tiny = ramp(1.8, 1.9, 1e-300);
        assert_eq!(tiny.level_count(), u64::MAX);
        // Never more than the bound is built, should one reach here unvalidated.
        assert_eq!(tiny.levels().len() as u64, MAX_RAMP_LEVELS);
        assert_eq!(ramp(1.8, 1.9, 1e-9).level_count(), 100_000_001);
    }
}
