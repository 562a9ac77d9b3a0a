//! Viscous normal damping, F = −γ_n m_eff v_n, the linear spring-dashpot's damping
//! (its calibration from a restitution is in `linear.rs`).

use super::damping::{DampingPart, HertzDamping};
use super::raw::RawContact;
use super::{ContactGeometry, ContactLaw, Elastic};
use crate::defaults::KeyDoc;

/// Viscous damping, F = −c v_n with c = γ_n m_eff (kg/s).
pub struct Viscous;
impl DampingPart for Viscous {
    const NAME: &'static str = "viscous";
    #[inline(always)]
    fn force(c: f64, _: &ContactGeometry, v_n: f64) -> f64 {
        -c * v_n
    }
    fn partners() -> &'static [Elastic] {
        &[Elastic::Linear]
    }
    fn title() -> &'static str {
        "linear spring-dashpot, F_n = k_n δ − γ_n m_eff v_n"
    }
    fn coefficient(l: &ContactLaw) -> f64 {
        l.damping * l.effective_mass
    }
    fn hertz() -> Option<HertzDamping> {
        None
    }
    fn describe(l: &ContactLaw) -> (&'static str, f64) {
        ("γ_n", l.damping)
    }
    fn keys(_: &RawContact) -> Vec<(&'static str, Option<f64>)> {
        Vec::new()
    }
    fn docs() -> &'static [KeyDoc] {
        &[]
    }
    fn summary() -> &'static str {
        "viscous −γ_n m_eff v_n"
    }
}
