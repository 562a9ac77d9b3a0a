//! Tsuji-form damping for a Hertz spring (Tsuji, Tanaka and Ishida 1992):
//! F = −α √(m_eff k_h) δ^{1/4} v_n. Its scaled damping is α at every impact speed, so
//! the restitution does not depend on the speed.

use super::damping::{DampingCoefficient, DampingPart, HertzDamping};
use super::raw::RawContact;
use super::{ContactGeometry, ContactLaw, Elastic, FlatLaw};
use crate::defaults::KeyDoc;

/// F = −c δ^{1/4} v_n with c = α √(m_eff k_h).
pub struct Tsuji;
impl DampingPart for Tsuji {
    const NAME: &'static str = "tsuji";
    type Law = DampingCoefficient;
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
    /// c = α √(m_eff k_h) with α fixed by the restitution (which is then the same for
    /// every pair).
    fn size_scale(s_m: f64, s_k: f64) -> f64 {
        (s_m * s_k).sqrt()
    }
    fn coefficient(l: &DampingCoefficient, _: f64) -> f64 {
        l.c
    }
    fn of_coefficient(c: f64, _: f64) -> DampingCoefficient {
        DampingCoefficient { c }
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
    fn describe(l: &DampingCoefficient, contact: &ContactLaw) -> (&'static str, f64) {
        (
            "α",
            l.c / (contact.effective_mass * contact.elastic.stiffness()).sqrt(),
        )
    }
    fn of_flat(f: &FlatLaw) -> DampingCoefficient {
        DampingCoefficient::of_flat(f)
    }
    fn flat(l: &DampingCoefficient, f: FlatLaw) -> FlatLaw {
        l.flat(f)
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
