//! Rolling resistance: a torque against the relative rolling of two surfaces,
//! ω_roll = (ω_i − ω_j) − ((ω_i − ω_j)·n) n (for a wall, ω_j = 0).
//!
//! - Constant torque (model A of Ai et al. 2011, Powder Technol. 206, 269):
//!   M = −μ_r R_eff |F_n| ω̂_roll. A sphere rolling on a plane then decelerates at
//!   (5/7) μ_r g whatever its speed.
//! - Viscous: M = −γ_r m_eff R_eff² ω_roll. A sphere rolling on a plane slows as
//!   exp(−(5/7) γ_r t).
//!
//! Each end of a pair evaluates its own torque; ω_roll is odd in the exchange of the
//! two spheres, so the torques are equal and opposite.

use super::raw::RawContact;
use super::{NoCoefficients, dot};
use crate::defaults::{DocDefault::*, KeyDoc, key};

/// The constant torque's key.
pub const CONSTANT_TORQUE_KEYS: &[KeyDoc] = &[key!(
    "contact.rolling_friction",
    "",
    Text("required (constant_torque)"),
    "≥ 0",
    "rolling friction coefficient μ_r"
)];

/// The viscous rolling resistance's key.
pub const VISCOUS_KEYS: &[KeyDoc] = &[key!(
    "contact.rolling_damping",
    "1/s",
    Text("required (viscous rolling)"),
    "≥ 0",
    "viscous rolling coefficient γ_r"
)];

/// A rolling-resistance part: the torque on the particle for coefficient `c` (in the
/// part's unit), normal force `f_n` (N) and rolling angular velocity `w` (rad/s).
pub trait RollingPart {
    /// Spelling in `contact.rolling`.
    const NAME: &'static str;
    /// Its coefficients in a resolved law.
    type Law: Copy + std::fmt::Debug + PartialEq;
    fn torque(c: f64, f_n: f64, w: [f64; 3]) -> [f64; 3];
    /// The key of its coefficient, with its value in `ct` (none for no rolling
    /// resistance); the other parts refuse it.
    fn key(ct: &RawContact) -> Option<(&'static str, Option<f64>)>;
    /// Its calibration: its law from the key's `value`, for a contact of effective mass
    /// `m_eff` (kg) and radius `r_eff` (m).
    fn calibrate(value: f64, m_eff: f64, r_eff: f64) -> Self::Law;
    /// The coefficient [`RollingPart::torque`] takes (the `rolling_coefficient` of an
    /// archive's law).
    fn coefficient(l: &Self::Law) -> f64;
    /// The factor on that coefficient for a pair of unequal spheres whose effective mass
    /// and radius are `s_m` and `s_r` times the law's: how the part scales with size.
    fn size_scale(s_m: f64, s_r: f64) -> f64;
    /// The law of that coefficient (an archive's law read back).
    fn of_coefficient(c: f64) -> Self::Law;
    /// Its rows of the key table (`docs/scene.md`).
    fn docs() -> &'static [KeyDoc];
}

/// The coefficient of a rolling resistance with one (in its part's unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingCoefficient {
    /// μ_r R_eff (m) for the constant torque, γ_r m_eff R_eff² (kg m²/s) for the
    /// viscous one.
    pub c: f64,
}

/// No rolling resistance.
pub struct NoRolling;
impl RollingPart for NoRolling {
    const NAME: &'static str = "none";
    type Law = NoCoefficients;
    #[inline(always)]
    fn torque(_: f64, _: f64, _: [f64; 3]) -> [f64; 3] {
        [0.0; 3]
    }
    fn key(_: &RawContact) -> Option<(&'static str, Option<f64>)> {
        None
    }
    fn calibrate(_: f64, _: f64, _: f64) -> NoCoefficients {
        NoCoefficients
    }
    fn size_scale(_: f64, _: f64) -> f64 {
        1.0
    }
    fn coefficient(_: &NoCoefficients) -> f64 {
        0.0
    }
    fn of_coefficient(_: f64) -> NoCoefficients {
        NoCoefficients
    }
    fn docs() -> &'static [KeyDoc] {
        &[]
    }
}

/// M = −c |F_n| ω̂_roll with c = μ_r R_eff (m); zero when the surfaces do not roll.
pub struct ConstantTorque;
impl RollingPart for ConstantTorque {
    const NAME: &'static str = "constant_torque";
    type Law = RollingCoefficient;
    #[inline(always)]
    fn torque(c: f64, f_n: f64, w: [f64; 3]) -> [f64; 3] {
        let speed = dot(w, w).sqrt();
        if speed == 0.0 {
            return [0.0; 3];
        }
        let s = -c * f_n.abs() / speed;
        [s * w[0], s * w[1], s * w[2]]
    }
    fn key(ct: &RawContact) -> Option<(&'static str, Option<f64>)> {
        Some(("contact.rolling_friction", ct.rolling_friction))
    }
    /// μ_r R_eff.
    fn calibrate(value: f64, _: f64, r_eff: f64) -> RollingCoefficient {
        RollingCoefficient { c: value * r_eff }
    }
    /// μ_r R_eff.
    fn size_scale(_: f64, s_r: f64) -> f64 {
        s_r
    }
    fn coefficient(l: &RollingCoefficient) -> f64 {
        l.c
    }
    fn of_coefficient(c: f64) -> RollingCoefficient {
        RollingCoefficient { c }
    }
    fn docs() -> &'static [KeyDoc] {
        CONSTANT_TORQUE_KEYS
    }
}

/// M = −c ω_roll with c = γ_r m_eff R_eff² (kg m²/s).
pub struct ViscousRolling;
impl RollingPart for ViscousRolling {
    const NAME: &'static str = "viscous";
    type Law = RollingCoefficient;
    #[inline(always)]
    fn torque(c: f64, _: f64, w: [f64; 3]) -> [f64; 3] {
        [-c * w[0], -c * w[1], -c * w[2]]
    }
    fn key(ct: &RawContact) -> Option<(&'static str, Option<f64>)> {
        Some(("contact.rolling_damping", ct.rolling_damping))
    }
    /// γ_r m_eff R_eff².
    fn calibrate(value: f64, m_eff: f64, r_eff: f64) -> RollingCoefficient {
        RollingCoefficient {
            c: value * m_eff * r_eff * r_eff,
        }
    }
    /// γ_r m_eff R_eff².
    fn size_scale(s_m: f64, s_r: f64) -> f64 {
        s_m * s_r * s_r
    }
    fn coefficient(l: &RollingCoefficient) -> f64 {
        l.c
    }
    fn of_coefficient(c: f64) -> RollingCoefficient {
        RollingCoefficient { c }
    }
    fn docs() -> &'static [KeyDoc] {
        VISCOUS_KEYS
    }
}
