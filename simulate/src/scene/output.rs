//! The `[output]` table: frame precision and timing, plate samples and checkpoints.

use super::raw::RawOutput;
use super::{Check, D};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Precision {
    F32,
    F64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Output {
    pub precision: Precision,
    pub frame_every_periods: u32,
    /// Drive phase at which frames are taken, rad.
    pub frame_phase: f64,
    pub plate_samples_per_period: u32,
    /// Simulated seconds between checkpoints.
    pub checkpoint_every: f64,
}

/// `phase` is the drive phase φ, rad (frames default to it).
pub(super) fn resolve(c: &mut Check, o: &RawOutput, phase: f64) -> Output {
    Output {
        precision: match c.choice(
            "output.precision",
            &o.precision,
            D.precision,
            &["f32", "f64"],
        ) {
            "f64" => Precision::F64,
            _ => Precision::F32,
        },
        frame_every_periods: c.int(
            "output.frame_every_periods",
            o.frame_every_periods,
            D.frame_every_periods,
            1,
            1_000_000,
        ) as u32,
        frame_phase: c.num(
            "output.frame_phase",
            o.frame_phase,
            phase.rem_euclid(2.0 * PI),
            |x| (0.0..2.0 * PI).contains(&x),
            "0 ≤ phase < 2π rad",
        ),
        plate_samples_per_period: c.int(
            "output.plate_samples_per_period",
            o.plate_samples_per_period,
            D.plate_samples_per_period,
            4,
            10_000,
        ) as u32,
        checkpoint_every: c.num(
            "output.checkpoint_every",
            o.checkpoint_every,
            D.checkpoint_every,
            |x| x > 0.0,
            "> 0 s",
        ),
    }
}
