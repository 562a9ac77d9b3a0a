//! Viscous normal damping, F = −γ_n m_eff v_n, the linear spring-dashpot's damping
//! (its calibration from a restitution is in `linear.rs`).

use super::damping::{DampingPart, HertzDamping};
use super::raw::RawContact;
use super::{ContactGeometry, ContactLaw, Elastic, FlatLaw};
use crate::defaults::KeyDoc;

/// The viscous damping's coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViscousLaw {
    /// γ_n, 1/s.
    pub damping: f64,
}

/// Viscous damping, F = −c v_n with c = γ_n m_eff (kg/s).
pub struct Viscous;
impl DampingPart for Viscous {
    const NAME: &'static str = "viscous";
    type Law = ViscousLaw;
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
    /// c = γ_n m_eff.
    /// γ_n m_eff with γ_n the same for every pair (LAMMPS `gran/hooke`).
    fn size_scale(s_m: f64, _: f64) -> f64 {
        s_m
    }
    fn coefficient(l: &ViscousLaw, m_eff: f64) -> f64 {
        l.damping * m_eff
    }
    fn of_coefficient(c: f64, m_eff: f64) -> ViscousLaw {
        ViscousLaw { damping: c / m_eff }
    }
    /// Its own γ_n (its impact's −2 ln e/t_c, without the rounding).
    fn equivalent_damping(l: &ViscousLaw, _: f64, _: f64) -> f64 {
        l.damping
    }
    fn hertz() -> Option<HertzDamping> {
        None
    }
    fn describe(l: &ViscousLaw, _: &ContactLaw) -> (&'static str, f64) {
        ("γ_n", l.damping)
    }
    /// γ_n is the flat layout's `damping` (the equivalent damping).
    fn of_flat(f: &FlatLaw) -> ViscousLaw {
        ViscousLaw { damping: f.damping }
    }
    fn flat(_: &ViscousLaw, f: FlatLaw) -> FlatLaw {
        f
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
