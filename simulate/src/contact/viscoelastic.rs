//! Viscoelastic damping for a Hertz spring (Kuwabara–Kono, Brilliantov et al. 1996):
//! F = −(3/2) A k_h √δ v_n, A a material time (s). The restitution falls with the
//! impact speed, 1 − e ∝ v^{1/5} at small speeds. The scene gives A directly
//! (`contact.viscoelastic_constant`) or a restitution at the calibration speed; the
//! walls share the pair's A.

use super::damping::{DampingCoefficient, DampingPart, HertzDamping, MaterialConstant};
use super::hertz::scales;
use super::raw::RawContact;
use super::{ContactGeometry, ContactLaw, Elastic, FlatLaw};
use crate::defaults::{DocDefault::*, KeyDoc, key};

/// The viscoelastic damping's key.
pub const KEYS: &[KeyDoc] = &[key!(
    "contact.viscoelastic_constant",
    "s",
    Text("—"),
    "≥ 0",
    "viscoelastic: the material time A directly (instead of restitution; needs young_modulus or hertz_stiffness)"
)];

/// F = −c √δ v_n with c = (3/2) A k_h.
pub struct Viscoelastic;
impl DampingPart for Viscoelastic {
    const NAME: &'static str = "viscoelastic";
    type Law = DampingCoefficient;
    #[inline(always)]
    fn force(c: f64, g: &ContactGeometry, v_n: f64) -> f64 {
        -c * g.overlap.sqrt() * v_n
    }
    fn partners() -> &'static [Elastic] {
        &[Elastic::Hertz]
    }
    fn title() -> &'static str {
        "Hertz with viscoelastic damping, F_n = k_h δ^{3/2} − (3/2) A k_h √δ v_n"
    }
    /// c = (3/2) A k_h with A a material constant.
    fn size_scale(_: f64, s_k: f64) -> f64 {
        s_k
    }
    fn coefficient(l: &DampingCoefficient, _: f64) -> f64 {
        l.c
    }
    fn of_coefficient(c: f64, _: f64) -> DampingCoefficient {
        DampingCoefficient { c }
    }
    /// c = (3/2) A k_h: d = (3/2) A/t₀ = c/(k_h t₀).
    fn hertz() -> Option<HertzDamping> {
        Some(HertzDamping {
            exponent: 0.5,
            scaled: |c, m, k_h, v| c / (k_h * scales(m, k_h, v).1),
            coefficient: |d, m, k_h, v| d * k_h * scales(m, k_h, v).1,
            constant: Some(MaterialConstant {
                key: "contact.viscoelastic_constant",
                symbol: "A",
                value: |ct| ct.viscoelastic_constant,
                allowed: (|x| x >= 0.0, "≥ 0 s"),
                scaled: |a, m, k_h, v| 1.5 * a / scales(m, k_h, v).1,
                of_coefficient: |c, k_h| c / (1.5 * k_h),
            }),
        })
    }
    fn describe(l: &DampingCoefficient, contact: &ContactLaw) -> (&'static str, f64) {
        ("A", l.c / (1.5 * contact.elastic.stiffness()))
    }
    fn of_flat(f: &FlatLaw) -> DampingCoefficient {
        DampingCoefficient::of_flat(f)
    }
    fn flat(l: &DampingCoefficient, f: FlatLaw) -> FlatLaw {
        l.flat(f)
    }
    fn keys(ct: &RawContact) -> Vec<(&'static str, Option<f64>)> {
        vec![("contact.viscoelastic_constant", ct.viscoelastic_constant)]
    }
    fn docs() -> &'static [KeyDoc] {
        KEYS
    }
    fn summary() -> &'static str {
        "viscoelastic −(3/2) A k_h √δ v_n (e falls with speed)"
    }
}
