//! Hertz's normal force F = k_h δ^{3/2} with k_h = (4/3) E* √R_eff, and the impact
//! that calibrates it and its dampings (each damping part gives its exponent p and its
//! scaled damping d, [`HertzDamping`]): the Tsuji form (`tsuji.rs`), whose restitution
//! does not depend on the impact speed, and the viscoelastic (Kuwabara–Kono /
//! Brilliantov) form (`viscoelastic.rs`), whose restitution falls with the impact speed.
//!
//! Scaling an impact of speed v by the overlap δ₀ = (m_eff v²/k_h)^{2/5} and the time
//! t₀ = δ₀/v leaves one equation, x'' = −x^{3/2} − d x^p x' (x(0) = 0, x'(0) = 1), with
//! p = 1/4, d = α (Tsuji, F_d = −α √(m_eff k_h) δ^{1/4} v_n) or p = 1/2,
//! d = (3/2) A/t₀ (viscoelastic, F_d = −(3/2) A k_h √δ v_n). [`impact`] integrates it;
//! the restitution and contact time of any impact, and the calibration of a law to a
//! given restitution and contact time at a given speed, follow from it. Undamped,
//! t_c = 3.2181 t₀ = 2.868 (m_eff²/(R_eff E*² v))^{1/5}.

use super::damping::HertzDamping;
use super::elastic::ElasticPart;
use super::raw::RawContact;
use super::{ContactGeometry, ContactLaw, FlatLaw};
use crate::defaults::{DocDefault::*, KeyDoc, key};

/// The Hertz spring's keys.
pub const KEYS: &[KeyDoc] = &[
    key!(
        "contact.young_modulus",
        "Pa",
        Text("—"),
        "> 0, giving a pair contact of 1e-9 to 1 s",
        "hertz: Young's modulus E of the spheres and walls, with poisson_ratio; E* = E/(2(1−ν²)) (give this, hertz_stiffness or contact_time)"
    ),
    key!(
        "contact.poisson_ratio",
        "",
        Text("required with young_modulus"),
        "−1 < ν < 0.5",
        "hertz: Poisson ratio ν"
    ),
    key!(
        "contact.hertz_stiffness",
        "N/m^{3/2}",
        Text("—"),
        "> 0, giving a pair contact of 1e-9 to 1 s",
        "hertz: pair k_h directly; walls get k_h √2 (same E*, R_eff = R)"
    ),
];

/// Hertz's spring: F = k_h δ^{3/2}, stored energy (2/5) k_h δ^{5/2}, tangent stiffness
/// (3/2) k_h √δ; k_h in N/m^{3/2}.
pub struct HertzSpring;

/// The Hertz spring's coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzLaw {
    /// k_h = (4/3) E* √R_eff, N/m^{3/2}.
    pub stiffness: f64,
    /// F/δ at the deepest overlap of the calibrated impact, N/m (from the impact's
    /// integration, so kept rather than recomputed).
    pub secant_stiffness: f64,
}

impl ElasticPart for HertzSpring {
    const NAME: &'static str = "hertz";
    type Law = HertzLaw;
    #[inline(always)]
    fn force(k: f64, g: &ContactGeometry) -> (f64, f64, f64) {
        let root = g.overlap.sqrt();
        let f = k * g.overlap * root;
        (f, 0.4 * f * g.overlap, 1.5 * k * root)
    }
    fn stiffness(l: &HertzLaw) -> f64 {
        l.stiffness
    }
    /// k_h = (4/3) E* √R_eff.
    fn size_scale(s_r: f64) -> f64 {
        s_r.sqrt()
    }
    /// t₀ ∝ (m_eff²/(k_h² v))^{1/5}.
    fn contact_time_scale(s_m: f64, s_k: f64) -> f64 {
        (s_m / s_k).powf(0.4)
    }
    fn secant_stiffness(l: &HertzLaw) -> f64 {
        l.secant_stiffness
    }
    fn impact(l: &HertzLaw, contact: &ContactLaw, v: f64) -> Option<(f64, f64)> {
        // Every damping that pairs with Hertz has a Hertz calibration.
        let damping = contact.damping.part().hertz()?;
        restitution_and_time(
            damping,
            contact.damping_coefficient(),
            contact.effective_mass,
            l.stiffness,
            v,
        )
    }
    fn describe(l: &HertzLaw, contact: &ContactLaw, dt: f64) -> String {
        let (what, value) = contact.damping.describe(contact);
        format!(
            "m_eff = {:.4e} kg   k_h = {:.4e} N/m^1.5   {what} = {value:.4e}   at {:.4} m/s: t_c = {:.4e} s ({:.1} steps), e = {:.4}",
            contact.effective_mass,
            l.stiffness,
            contact.calibration_speed,
            contact.contact_time,
            contact.contact_time / dt,
            contact.restitution,
        )
    }
    fn tangent_stiffness(_: &HertzLaw, ratio: f64) -> String {
        format!("   k_t = {:.4} dF_n/dδ = {:.4} k_h √δ", ratio, 1.5 * ratio)
    }
    /// k_h is the flat layout's `hertz_stiffness`.
    fn of_flat(f: &FlatLaw) -> HertzLaw {
        HertzLaw {
            stiffness: f.hertz_stiffness,
            secant_stiffness: f.stiffness,
        }
    }
    fn flat(l: &HertzLaw, f: FlatLaw) -> FlatLaw {
        FlatLaw {
            hertz_stiffness: l.stiffness,
            ..f
        }
    }
    fn keys(ct: &RawContact) -> Vec<(&'static str, Option<f64>)> {
        vec![
            ("contact.young_modulus", ct.young_modulus),
            ("contact.poisson_ratio", ct.poisson_ratio),
            ("contact.hertz_stiffness", ct.hertz_stiffness),
            ("contact.calibration_speed", ct.calibration_speed),
        ]
    }
    fn hint() -> &'static str {
        " (a Hertz law takes young_modulus, hertz_stiffness or contact_time, and restitution)"
    }
    fn docs() -> &'static [KeyDoc] {
        KEYS
    }
}

/// Dimensionless contact time of an undamped Hertz impact, t_c/t₀ =
/// 2 (5/4)^{2/5} √π Γ(7/5)/Γ(9/10).
pub const UNDAMPED_TIME: f64 = 3.218_065_459_719_045;

/// One scaled impact (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impact {
    /// Rebound over impact speed.
    pub restitution: f64,
    /// Contact time over t₀.
    pub time: f64,
    /// Largest overlap over δ₀.
    pub max_overlap: f64,
}

/// Integrates x'' = −x^{3/2} − d x^p x' from x = 0, x' = 1 (classical RK4, 40 000 steps
/// per undamped contact time: the restitution and time converge to ~1e-9, checked by a
/// test) until x returns to 0. `None` when it does not within 20 undamped contact times
/// (the contact sticks).
pub fn impact(p: f64, d: f64) -> Option<Impact> {
    let h = UNDAMPED_TIME / 40_000.0;
    let acc = |x: f64, u: f64| {
        if x <= 0.0 {
            0.0
        } else {
            -x * x.sqrt() - d * x.powf(p) * u
        }
    };
    let (mut x, mut u, mut t, mut top) = (0.0f64, 1.0f64, 0.0f64, 0.0f64);
    for _ in 0..800_000 {
        let (k1x, k1u) = (u, acc(x, u));
        let (k2x, k2u) = (u + 0.5 * h * k1u, acc(x + 0.5 * h * k1x, u + 0.5 * h * k1u));
        let (k3x, k3u) = (u + 0.5 * h * k2u, acc(x + 0.5 * h * k2x, u + 0.5 * h * k2u));
        let (k4x, k4u) = (u + h * k3u, acc(x + h * k3x, u + h * k3u));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let un = u + h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
        if xn <= 0.0 {
            // The last step's crossing, by linear interpolation of x and x'.
            let f = x / (x - xn);
            return Some(Impact {
                restitution: -(u + f * (un - u)),
                time: t + f * h,
                max_overlap: top,
            });
        }
        x = xn;
        u = un;
        t += h;
        top = top.max(x);
    }
    None
}

/// The scaled damping d that gives restitution `e` with exponent `p` (bisection;
/// restitution falls monotonically with d). `None` when no d gives it.
pub fn damping_for_restitution(p: f64, e: f64) -> Option<f64> {
    if !(e > 0.0 && e <= 1.0) {
        return None;
    }
    if e == 1.0 {
        return Some(0.0);
    }
    let rest = |d: f64| impact(p, d).map_or(0.0, |i| i.restitution);
    let mut hi = 0.5;
    while rest(hi) > e {
        hi *= 2.0;
        if hi > 1e3 {
            return None;
        }
    }
    let mut lo = 0.0;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if rest(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Overlap and time scales δ₀ = (m v²/k_h)^{2/5}, t₀ = δ₀/v of an impact at speed `v`.
pub fn scales(effective_mass: f64, k_h: f64, v: f64) -> (f64, f64) {
    let delta0 = (effective_mass * v * v / k_h).powf(0.4);
    (delta0, delta0 / v)
}

/// The Hertz stiffness k_h that gives an impact of scaled duration `time` the duration
/// `t_c` at speed `v`: from t₀ = (m²/(k_h² v))^{1/5}.
pub fn stiffness_for_contact_time(effective_mass: f64, time: f64, t_c: f64, v: f64) -> f64 {
    let t0 = t_c / time;
    (effective_mass * effective_mass / (t0.powi(5) * v)).sqrt()
}

/// Restitution and contact time (s) of a Hertz law with damping part `damping` of
/// coefficient `c` at impact speed `v`; `None` when the contact sticks.
pub fn restitution_and_time(
    damping: HertzDamping,
    c: f64,
    effective_mass: f64,
    k_h: f64,
    v: f64,
) -> Option<(f64, f64)> {
    let d = (damping.scaled)(c, effective_mass, k_h, v);
    let (_, t0) = scales(effective_mass, k_h, v);
    impact(damping.exponent, d).map(|i| (i.restitution, i.time * t0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Undamped: e = 1 and the classical duration 2 (5/4)^{2/5} √π Γ(7/5)/Γ(9/10) t₀
    /// (Hertz 1882; Landau–Lifshitz, Theory of Elasticity §9), to 1e-8 (the step's
    /// error; the crossing is interpolated linearly).
    #[test]
    fn undamped_impact_is_elastic_with_the_classical_duration() {
        let i = impact(0.5, 0.0).unwrap();
        assert!((i.restitution - 1.0).abs() < 1e-9, "{i:?}");
        assert!((i.time - UNDAMPED_TIME).abs() < 1e-8, "{}", i.time);
        // Largest overlap (5/4)^{2/5} δ₀ (energy balance).
        assert!((i.max_overlap - 1.25f64.powf(0.4)).abs() < 1e-6, "{i:?}");
    }

    /// The viscoelastic restitution against the Schwager–Pöschel series in the scaled
    /// damping d = β v^{1/5}: e = 1 − 1.15344 d + 0.79826 d² + O(d³), to d³ plus the
    /// rounding of the coefficients to 6 digits (5e-6 (d + d²)) and the integration's
    /// 1e-8.
    #[test]
    fn viscoelastic_impact_follows_the_series() {
        for d in [0.002, 0.005, 0.01, 0.02, 0.04] {
            let e = impact(0.5, d).unwrap().restitution;
            let series = 1.0 - 1.153_44 * d + 0.798_26 * d * d;
            let tolerance = d * d * d + 5e-6 * (d + d * d) + 1e-8;
            assert!((e - series).abs() < tolerance, "d = {d}: {e} vs {series}");
        }
    }

    #[test]
    fn calibration_inverts_the_impact() {
        for p in [0.25, 0.5] {
            for e in [0.5, 0.8, 0.95, 0.99] {
                let d = damping_for_restitution(p, e).unwrap();
                let got = impact(p, d).unwrap().restitution;
                assert!((got - e).abs() < 1e-9, "p = {p}, e = {e}: {got}");
            }
        }
        assert!(damping_for_restitution(0.25, 0.0).is_none());
    }
}
