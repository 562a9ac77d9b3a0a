//! The reading of a step protocol: how the square phase answers a sudden change of Γ.
//!
//! The reference is the mean A_c/A_p of the analysed frames before the step (the
//! steady window at the first Γ), or, without such frames, that of the first frame
//! after it. After the step, A_c/A_p(t) is listed against t − t_step for every analysed
//! frame at the new Γ, with the first times at which it has fallen to half the
//! reference and to nothing (no square particle). Transients are analysed only with
//! `--all-frames`: by default only the measurement windows are, and the response
//! starts when the new Γ's window does.

use crate::pipeline::FrameRow;

/// A_c/A_p after the step and when it fell.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResponse {
    pub gamma: f64,
    pub gamma_after: f64,
    /// Simulated time of the step, s.
    pub step_time: f64,
    /// The reference A_c/A_p (see the module docs); `None` without frames.
    pub reference: Option<f64>,
    /// (t − t_step in s, A_c/A_p) of each analysed frame at the new Γ; t − t_step
    /// rounded as recorded times are ([`crate::columns::time_between`]).
    pub after: Vec<(f64, f64)>,
    /// First t − t_step with A_c/A_p ≤ reference/2, and with A_c/A_p = 0 (`None`: not
    /// by the last frame).
    pub time_to_half: Option<f64>,
    pub time_to_zero: Option<f64>,
}

/// The step response of a run's frame rows.
pub fn step_response(
    rows: &[FrameRow],
    gamma: f64,
    gamma_after: f64,
    step_time: f64,
) -> StepResponse {
    let before: Vec<f64> = rows
        .iter()
        .filter(|r| r.time < step_time && r.gamma == gamma)
        .map(|r| r.summary.square_area_fraction)
        .collect();
    let after: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.time >= step_time && r.gamma == gamma_after)
        .map(|r| {
            let t = crate::columns::time_between(r.time, step_time);
            (t, r.summary.square_area_fraction)
        })
        .collect();
    let reference = if before.is_empty() {
        after.first().map(|a| a.1)
    } else {
        Some(before.iter().sum::<f64>() / before.len() as f64)
    };
    let first = |keep: &dyn Fn(f64) -> bool| after.iter().find(|a| keep(a.1)).map(|a| a.0);
    StepResponse {
        gamma,
        gamma_after,
        step_time,
        reference,
        time_to_half: reference.and_then(|r| first(&|a| a <= 0.5 * r)),
        time_to_zero: first(&|a| a == 0.0),
        after,
    }
}
