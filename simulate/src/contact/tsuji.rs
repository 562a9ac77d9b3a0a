//! Tsuji-form damping for a Hertz spring (Tsuji, Tanaka and Ishida 1992):
//! F = −α √(m_eff k_h) δ^{1/4} v_n. Its scaled damping is α at every impact speed, so
//! the restitution does not depend on the speed.

use super::damping::{DampingPart, HertzDamping};
use super::raw::RawContact;
use super::{ContactGeometry, ContactLaw, Elastic};
use crate::defaults::KeyDoc;

/// F = −c δ^{1/4} v_n with c = α √(m_eff k_h).
pub struct Tsuji;
impl DampingPart for Tsuji {
    const NAME: &'static str = "tsuji";
    #[inline(always)]
    fn force(c: f64, g: &ContactGeometry, v_n: f64) -> f64 {
        -c * g.overlap.sqrt().sqrt() * v_n
    }
    fn partners() -> &'static [Elastic] {
        &[Elastic::Hertz]
    }
    fn title() -> &'static str {
        "Hertz with Tsuji damping, F_n = k_h δ^{3/2} − α √(m_eff k_h) δ^{1/4} v_n"
    }
    fn coefficient(l: &ContactLaw) -> f64 {
        l.hertz_damping
    }
    /// c = α √(m k_h): d = α at every speed. The walls keep the pair's restitution
    /// (the same α: e depends on nothing else).
    fn hertz() -> Option<HertzDamping> {
        Some(HertzDamping {
            exponent: 0.25,
            scaled: |c, m, k_h, _| c / (m * k_h).sqrt(),
            coefficient: |d, m, k_h, _| d * (m * k_h).sqrt(),
            constant: None,
        })
    }
    fn describe(l: &ContactLaw) -> (&'static str, f64) {
        (
            "α",
            l.hertz_damping / (l.effective_mass * l.hertz_stiffness).sqrt(),
        )
    }
    fn keys(_: &RawContact) -> Vec<(&'static str, Option<f64>)> {
        Vec::new()
    }
    fn docs() -> &'static [KeyDoc] {
        &[]
    }
    fn summary() -> &'static str {
        "Tsuji −α√(m_eff k_h) δ^{1/4} v_n (e independent of speed)"
    }
}
