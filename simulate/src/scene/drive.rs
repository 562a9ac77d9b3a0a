//! The `[drive]` table: the plates' frequency ν and phase φ.

use super::raw::RawDrive;
use super::{Check, D};
use std::f64::consts::PI;

/// Drive amplitude A = Γ g/ω², m: the one place Γ becomes A (the scene's
/// [`super::Scene::amplitude`] and the engine's drive call it, so both give the same bits).
pub fn amplitude(gamma: f64, gravity: f64, omega: f64) -> f64 {
    gamma * gravity / (omega * omega)
}

/// The resolved `[drive]` table: (ν Hz, φ rad, ω = 2πν rad/s).
pub(super) fn resolve(c: &mut Check, drive: &RawDrive) -> (f64, f64, f64) {
    let frequency = c.num(
        "drive.frequency",
        drive.frequency,
        D.frequency,
        |x| x > 0.0,
        "> 0 Hz",
    );
    let phase = c.num(
        "drive.phase",
        drive.phase,
        D.phase,
        |_| true,
        "any finite angle in rad",
    );
    let omega = 2.0 * PI * frequency;
    (frequency, phase, omega)
}
