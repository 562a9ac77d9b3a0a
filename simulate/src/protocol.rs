//! Run protocols: fixed Γ, a sudden step Γ₁ → Γ₂, and a Γ ramp that waits for a steady
//! state at each level, measures, then steps.
//!
//! Decisions are taken at drive-period boundaries (drive phase ωt + φ crossing a
//! multiple of 2π), where sin = 0, so a change of amplitude never makes the plates jump.
//!
//! Every protocol looks for a steady state after each change of Γ (and after the start)
//! and opens a measurement window once it finds one: a ramp level is then measured for
//! `measure` seconds and the ramp steps on; a fixed run, or each half of a step run,
//! measures until its end. Windows are logged as `measurement_started` / `_ended`.
//!
//! **Steady-state rule.** At each period end the granular temperature
//! T = T_xy + T_z of the whole layer is recorded. Once at least `settle_min` has passed
//! at a level and 2W periods have been recorded there (W = `steady_window_periods`),
//! the means of the last two windows of W periods are compared: the level is steady
//! when they differ by less than `steady_tolerance` combined standard errors,
//! |m₁ − m₂| < tol · √(s₁²/W + s₂²/W). Period samples are correlated, so the standard
//! errors are optimistic and the rule strict rather than lax. When `settle_max` passes
//! without a steady state, a `steady_state_not_reached` event says so and the level is
//! measured anyway.

use crate::scene::{Protocol, Scene};
use schemas::EventKind;
use serde::{Deserialize, Serialize};

/// Where the protocol is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Fixed Γ, or before the step.
    Running,
    /// After the step of a step protocol.
    After,
    /// Waiting for a steady state at a ramp level.
    Settling,
    /// Measuring at a ramp level.
    Measuring,
    Done,
}

/// The protocol's position, saved in every checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProtocolState {
    /// Index of the Γ level.
    pub stage: u32,
    pub phase: Phase,
    pub gamma: f64,
    /// Step at which the current phase began.
    pub phase_start: u64,
    /// Per-period temperatures since the level began (ramps), J.
    pub history: Vec<f64>,
    /// Step of the last checkpoint written.
    pub last_checkpoint: u64,
    /// Whether a measurement window is open (fixed and step protocols).
    pub measuring: bool,
}

/// An event the protocol asks the recorder to log.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub kind: EventKind,
    pub detail: String,
}

impl ProtocolState {
    pub fn new(scene: &Scene) -> Self {
        let phase = match scene.protocol {
            Protocol::Ramp { .. } => Phase::Settling,
            _ => Phase::Running,
        };
        ProtocolState {
            stage: 0,
            phase,
            gamma: scene.protocol.initial_gamma(),
            phase_start: 0,
            history: Vec::new(),
            last_checkpoint: 0,
            measuring: false,
        }
    }

    /// Refuses a saved state (a checkpoint's) that this scene's protocol cannot be in: a
    /// phase of another kind of protocol, a phase or checkpoint begun after the
    /// checkpoint's step `step`, a ramp stage beyond the ramp's levels, or a Γ that is not
    /// its stage's (a ramp's level, a step protocol's Γ before or after the step, a fixed
    /// one's Γ). A fixed protocol's stage is not checked: `--extend` keeps the ramp's.
    pub fn check(&self, scene: &Scene, step: u64) -> Result<(), String> {
        use Phase::*;
        let (kind, phases): (&str, &[Phase]) = match scene.protocol {
            Protocol::Fixed { .. } => ("fixed", &[Running, Done]),
            Protocol::Step { .. } => ("step", &[Running, After, Done]),
            Protocol::Ramp { .. } => ("ramp", &[Settling, Measuring, Done]),
        };
        if !phases.contains(&self.phase) {
            return Err(format!(
                "its checkpoint's protocol state is in phase {:?}, which a {kind} protocol does not have (its phases: {phases:?})",
                self.phase
            ));
        }
        for (name, at) in [
            ("phase_start", self.phase_start),
            ("last_checkpoint", self.last_checkpoint),
        ] {
            if at > step {
                return Err(format!(
                    "its checkpoint's protocol state has {name} = step {at}, after the checkpoint's own step {step}"
                ));
            }
        }
        let expected = match scene.protocol {
            Protocol::Fixed { gamma, .. } => gamma,
            Protocol::Step {
                gamma, gamma_after, ..
            } => match (self.stage, self.phase) {
                (0, Running) => gamma,
                (1, After | Done) => gamma_after,
                (stage, phase) => {
                    return Err(format!(
                        "its checkpoint's protocol state is at stage {stage} in phase {phase:?}; a step protocol is at stage 0 before the step (Running) and 1 after it (After, Done)"
                    ));
                }
            },
            Protocol::Ramp { .. } => {
                let levels = scene.protocol.levels();
                match levels.get(self.stage as usize) {
                    Some(&g) => g,
                    None => {
                        return Err(format!(
                            "its checkpoint's protocol state is at stage {}, but the scene's ramp has {} levels (stages 0 to {})",
                            self.stage,
                            levels.len(),
                            levels.len().saturating_sub(1)
                        ));
                    }
                }
            }
        };
        // Γ is copied from the level, not computed again: equal to within rounding.
        if (self.gamma - expected).abs() > 1e-12 * expected.abs().max(1.0) {
            return Err(format!(
                "its checkpoint's protocol state has gamma = {} at stage {}, but that stage of the scene's {kind} protocol is at Γ = {expected}",
                self.gamma, self.stage
            ));
        }
        Ok(())
    }

    /// Records a period's temperature; true once the last 2W periods are steady and
    /// `settle_min` has passed since `phase_start`.
    fn settle(&mut self, scene: &Scene, step: u64, temperature: f64) -> bool {
        let w = scene.steady.window_periods as usize;
        self.history.push(temperature);
        if self.history.len() > 2 * w {
            self.history.remove(0);
        }
        let elapsed = (step - self.phase_start) as f64 * scene.dt;
        elapsed >= scene.steady.settle_min - 0.5 * scene.dt
            && self.history.len() == 2 * w
            && steady(&self.history, w, scene.steady.tolerance)
    }

    /// Closes an open measurement window of a fixed or step run (at its end).
    pub fn close_window(&mut self) -> Option<Event> {
        std::mem::take(&mut self.measuring).then(|| Event {
            kind: EventKind::MeasurementEnded,
            detail: format!("level {} (Γ = {})", self.stage, self.gamma),
        })
    }

    /// The measurement window of the current ramp level, s (a ramp's last level may
    /// have its own, `protocol.measure_last`).
    fn measure(&self, scene: &Scene) -> f64 {
        scene
            .protocol
            .measure_at(u64::from(self.stage))
            .unwrap_or(0.0)
    }

    pub fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// Step at which the run ends, when already known (fixed runs, after a step).
    pub fn end_step(&self, scene: &Scene) -> Option<u64> {
        let steps = |t: f64| (t / scene.dt).round() as u64;
        match (&scene.protocol, self.phase) {
            (Protocol::Fixed { duration, .. }, _) => Some(steps(*duration)),
            (Protocol::Step { duration_after, .. }, Phase::After) => {
                Some(self.phase_start + steps(*duration_after))
            }
            _ => None,
        }
    }

    /// Called at the end of every drive period (step `step`, whole-layer temperature
    /// `temperature`): advances the protocol and returns the events to log. A new Γ, if
    /// any, is in `self.gamma` and applies from the next step.
    pub fn period_end(&mut self, scene: &Scene, step: u64, temperature: f64) -> Vec<Event> {
        let mut events = Vec::new();
        let elapsed = (step - self.phase_start) as f64 * scene.dt;
        match (scene.protocol.clone(), self.phase) {
            (
                Protocol::Step {
                    duration,
                    gamma_after,
                    ..
                },
                Phase::Running,
            ) if step as f64 * scene.dt >= duration - 0.5 * scene.dt => {
                events.extend(self.close_window());
                self.stage = 1;
                self.phase = Phase::After;
                self.phase_start = step;
                self.history.clear();
                self.gamma = gamma_after;
                events.push(Event {
                    kind: EventKind::GammaChanged,
                    detail: format!("sudden step to Γ = {gamma_after}"),
                });
            }
            (Protocol::Fixed { .. } | Protocol::Step { .. }, Phase::Running | Phase::After)
                if !self.measuring && self.settle(scene, step, temperature) =>
            {
                events.push(Event {
                    kind: EventKind::SteadyStateReached,
                    detail: format!("after {elapsed:.3} s at Γ = {}", self.gamma),
                });
                events.push(Event {
                    kind: EventKind::MeasurementStarted,
                    detail: format!(
                        "level {} (Γ = {}) until the end of the stage",
                        self.stage, self.gamma
                    ),
                });
                self.measuring = true;
            }
            (Protocol::Ramp { settle_max, .. }, Phase::Settling) => {
                let measure = self.measure(scene);
                let steady = self.settle(scene, step, temperature);
                let timed_out = elapsed >= settle_max - 0.5 * scene.dt;
                if steady || timed_out {
                    let (kind, detail) = if steady {
                        (
                            EventKind::SteadyStateReached,
                            format!("after {elapsed:.3} s at Γ = {}", self.gamma),
                        )
                    } else {
                        (
                            EventKind::SteadyStateNotReached,
                            format!(
                                "no steady state within settle_max = {settle_max} s at Γ = {}; measuring anyway",
                                self.gamma
                            ),
                        )
                    };
                    events.push(Event { kind, detail });
                    events.push(Event {
                        kind: EventKind::MeasurementStarted,
                        detail: format!(
                            "level {} (Γ = {}) for {measure} s",
                            self.stage, self.gamma
                        ),
                    });
                    self.phase = Phase::Measuring;
                    self.phase_start = step;
                }
            }
            (Protocol::Ramp { .. }, Phase::Measuring)
                if elapsed >= self.measure(scene) - 0.5 * scene.dt =>
            {
                events.push(Event {
                    kind: EventKind::MeasurementEnded,
                    detail: format!("level {} (Γ = {}), {elapsed:.3} s", self.stage, self.gamma),
                });
                let levels = scene.protocol.levels();
                if (self.stage as usize + 1) < levels.len() {
                    self.stage += 1;
                    self.gamma = levels[self.stage as usize];
                    self.phase = Phase::Settling;
                    self.phase_start = step;
                    self.history.clear();
                    events.push(Event {
                        kind: EventKind::GammaChanged,
                        detail: format!("ramp level {} of {}", self.stage + 1, levels.len()),
                    });
                } else {
                    self.phase = Phase::Done;
                }
            }
            _ => {}
        }
        events
    }
}

/// The steady-state test on the last two windows of `w` samples.
pub fn steady(history: &[f64], w: usize, tolerance: f64) -> bool {
    let n = history.len();
    if n < 2 * w || w < 2 {
        return false;
    }
    let stats = |s: &[f64]| {
        let m = s.iter().sum::<f64>() / s.len() as f64;
        let var = s.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (s.len() - 1) as f64;
        (m, var / s.len() as f64)
    };
    let (m1, e1) = stats(&history[n - 2 * w..n - w]);
    let (m2, e2) = stats(&history[n - w..]);
    (m1 - m2).abs() < tolerance * (e1 + e2).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_accepts_noise_and_refuses_a_trend() {
        let noise: Vec<f64> = (0..50)
            .map(|i| 1.0 + 0.01 * ((i * 7919 % 13) as f64 - 6.0))
            .collect();
        assert!(steady(&noise, 25, 2.0));
        let trend: Vec<f64> = (0..50).map(|i| 1.0 + 0.01 * i as f64).collect();
        assert!(!steady(&trend, 25, 2.0));
    }
}
