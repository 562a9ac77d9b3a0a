//! The linear spring-dashpot: the elastic part F = k_n δ ([`LinearSpring`]), its
//! formulas (contact time and restitution from k_n and γ_n, and back,
//! docs/physics.md §2) and the resolution of its keys into a [`ContactLaw`], for the
//! pair and for each wall. Its damping part is `viscous.rs`.

use super::elastic::ElasticPart;
use super::raw::RawContact;
use super::viscous::ViscousLaw;
use super::{
    ContactGeometry, ContactLaw, DampingLaw, ElasticLaw, FlatLaw, NoCoefficients, RollingLaw,
    TangentialLaw,
};
use crate::defaults::DEFAULTS as D;
use crate::defaults::{DocDefault::*, KeyDoc, key};
use crate::problems::Check;
use std::f64::consts::PI;

/// The linear spring-dashpot's keys (contact_time and restitution also calibrate a Hertz law).
pub const KEYS: &[KeyDoc] = &[
    key!(
        "contact.stiffness",
        "N/m",
        Text("from contact_time"),
        "> 0, giving a contact of 1e-9 to 1 s",
        "normal spring k_n (give this or contact_time)"
    ),
    key!(
        "contact.contact_time",
        "s",
        Number(D.contact_time),
        "1e-9 to 1",
        "duration t_c of a pair contact (damped); sets k_n (hertz: at calibration_speed; sets k_h)"
    ),
    key!(
        "contact.damping",
        "1/s",
        Number(D.damping),
        "≥ 0, not overdamped",
        "normal damping γ_n (F = k_n δ − γ_n m_eff v_n); give this or restitution"
    ),
    key!(
        "contact.restitution",
        "",
        ForHertz(D.hertz_restitution),
        "0 < e ≤ 1",
        "pair restitution e; sets γ_n (hertz: at calibration_speed; sets α or A)"
    ),
];

/// The linear spring, F = k_n δ.
pub struct LinearSpring;

/// The linear spring's coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearLaw {
    /// k_n, N/m.
    pub stiffness: f64,
}

impl ElasticPart for LinearSpring {
    const NAME: &'static str = "linear";
    type Law = LinearLaw;
    #[inline(always)]
    fn force(k: f64, g: &ContactGeometry) -> (f64, f64, f64) {
        let f = k * g.overlap;
        (f, 0.5 * f * g.overlap, k)
    }
    fn stiffness(l: &LinearLaw) -> f64 {
        l.stiffness
    }
    /// k_n is the same for every pair, as in LAMMPS `gran/hooke` (so t_c and e vary
    /// with the pair's effective mass).
    fn size_scale(_: f64) -> f64 {
        1.0
    }
    /// π √(m_eff/k_n).
    fn contact_time_scale(s_m: f64, s_k: f64) -> f64 {
        (s_m / s_k).sqrt()
    }
    /// k_n: the spring is its own secant.
    fn secant_stiffness(l: &LinearLaw) -> f64 {
        l.stiffness
    }
    /// A linear contact's restitution and duration do not depend on the speed.
    fn impact(_: &LinearLaw, contact: &ContactLaw, _: f64) -> Option<(f64, f64)> {
        Some((contact.restitution, contact.contact_time))
    }
    fn describe(l: &LinearLaw, contact: &ContactLaw, dt: f64) -> String {
        format!(
            "m_eff = {:.4e} kg   k_n = {:.4} N/m   γ_n = {:.4} 1/s   t_c = {:.4e} s ({:.1} steps)   e = {:.4}",
            contact.effective_mass,
            l.stiffness,
            contact.equivalent_damping(),
            contact.contact_time,
            contact.contact_time / dt,
            contact.restitution,
        )
    }
    fn tangent_stiffness(l: &LinearLaw, ratio: f64) -> String {
        format!("   k_t = {:.4} k_n = {:.4} N/m", ratio, ratio * l.stiffness)
    }
    /// k_n is the flat layout's `stiffness` (the secant stiffness).
    fn of_flat(f: &FlatLaw) -> LinearLaw {
        LinearLaw {
            stiffness: f.stiffness,
        }
    }
    fn flat(_: &LinearLaw, f: FlatLaw) -> FlatLaw {
        f
    }
    fn keys(ct: &RawContact) -> Vec<(&'static str, Option<f64>)> {
        vec![
            ("contact.stiffness", ct.stiffness),
            ("contact.damping", ct.damping),
            ("contact.plates.stiffness", ct.plates.stiffness),
            ("contact.plates.damping", ct.plates.damping),
            ("contact.side_wall.stiffness", ct.side_wall.stiffness),
            ("contact.side_wall.damping", ct.side_wall.damping),
        ]
    }
    fn hint() -> &'static str {
        ""
    }
    fn docs() -> &'static [KeyDoc] {
        KEYS
    }
}

/// Contact duration and restitution of a linear spring-dashpot, or `None` when
/// overdamped (ω₀ ≤ γ_n/2).
pub fn spring_dashpot(stiffness: f64, damping: f64, effective_mass: f64) -> Option<(f64, f64)> {
    let omega0_sq = stiffness / effective_mass;
    let omega_d_sq = omega0_sq - damping * damping / 4.0;
    if omega_d_sq.is_nan() || omega_d_sq <= 0.0 {
        return None;
    }
    let t_c = PI / omega_d_sq.sqrt();
    Some((t_c, (-damping * t_c / 2.0).exp()))
}

/// Stiffness giving contact time `t_c` with damping `damping`.
pub fn stiffness_for_contact_time(t_c: f64, damping: f64, effective_mass: f64) -> f64 {
    let omega_d = PI / t_c;
    effective_mass * (omega_d * omega_d + damping * damping / 4.0)
}

/// Damping γ_n giving restitution `e` with spring `stiffness`: 2ω₀|ln e|/√(π² + ln² e).
pub fn damping_for_restitution(e: f64, stiffness: f64, effective_mass: f64) -> f64 {
    let omega0 = (stiffness / effective_mass).sqrt();
    let l = e.ln();
    2.0 * omega0 * l.abs() / (PI * PI + l * l).sqrt()
}

/// The allowed tangential spring stiffness ratio k_t/(dF_n/dδ), and its description:
/// above 1 the tangential oscillation would be faster than √(7/2) times the normal one,
/// which the time step is not chosen for.
#[allow(clippy::type_complexity)]
pub(crate) const SPRING_RATIO: (fn(f64) -> bool, &str) = (|x| x > 0.0 && x <= 1.0, "0 < ratio ≤ 1");

/// One linear spring-dashpot law from its parameters (the keys `{prefix}.stiffness`,
/// `.contact_time`, `.damping`, `.restitution`), without a tangential force or rolling
/// resistance (the scene adds them); records problems under `prefix`.
pub(crate) fn contact_law(
    c: &mut Check,
    prefix: &str,
    effective_mass: f64,
    stiffness: Option<f64>,
    contact_time: Option<f64>,
    damping: Option<f64>,
    restitution: Option<f64>,
    fallback: Option<&ContactLaw>,
) -> ContactLaw {
    let k_key = format!("{prefix}.stiffness");
    let t_key = format!("{prefix}.contact_time");
    let g_key = format!("{prefix}.damping");
    let e_key = format!("{prefix}.restitution");
    c.exclusive(
        (&k_key, stiffness.is_some()),
        (&t_key, contact_time.is_some()),
    );
    c.exclusive((&g_key, damping.is_some()), (&e_key, restitution.is_some()));
    // The stiffness's own range: that of the undamped contact time π √(m_eff/k) it
    // gives, checked before anything is derived from it (a stiffness of 1e-300 N/m was
    // reported as overdamped, or as a bad drive.frequency at a dt of 1.8e146 s).
    let (t_lo, t_hi) = super::CONTACT_TIME_RANGE;
    let k_allowed = format!(
        "> 0 N/m and a contact lasting {t_lo:e} to {t_hi} s (π √(m_eff/k) at m_eff = {effective_mass:.4e} kg), i.e. about {:.3e} to {:.3e} N/m",
        effective_mass * (PI / t_hi).powi(2),
        effective_mass * (PI / t_lo).powi(2)
    );
    let stiffness = c.opt(
        &k_key,
        stiffness,
        |x| x > 0.0 && !super::contact_time_out_of_range(PI * (effective_mass / x).sqrt()),
        &k_allowed,
    );
    let mut contact_time = c.opt(
        &t_key,
        contact_time,
        |x| !super::contact_time_out_of_range(x) && x > 0.0,
        super::CONTACT_TIME_ALLOWED,
    );
    if fallback.is_none() && stiffness.is_none() && contact_time.is_none() {
        // The steel calibration of docs/physics.md §2: a 0.5 ms pair contact.
        contact_time = Some(D.contact_time);
    }
    let damping = c.opt(&g_key, damping, |x| x >= 0.0, "≥ 0 1/s");
    let restitution = c.opt(&e_key, restitution, |x| x > 0.0 && x <= 1.0, "0 < e ≤ 1");

    // Default contact time and damping are the steel calibration (docs/physics.md §2).
    let (default_k, default_gamma) = match fallback {
        Some(f) => (f.secant_stiffness(), f.equivalent_damping()),
        None => (f64::NAN, D.damping),
    };
    let (k, gamma) = match (stiffness, contact_time, damping, restitution) {
        (Some(k), _, Some(g), _) => (k, g),
        (Some(k), _, None, Some(e)) => (k, damping_for_restitution(e, k, effective_mass)),
        (Some(k), _, None, None) => (k, default_gamma),
        (None, Some(t), Some(g), _) => (stiffness_for_contact_time(t, g, effective_mass), g),
        (None, Some(t), None, Some(e)) => {
            let g = -2.0 * e.ln() / t;
            (stiffness_for_contact_time(t, g, effective_mass), g)
        }
        (None, Some(t), None, None) => (
            stiffness_for_contact_time(t, default_gamma, effective_mass),
            default_gamma,
        ),
        (None, None, g, e) => {
            let k = default_k;
            let g = match (g, e) {
                (Some(g), _) => g,
                (None, Some(e)) => damping_for_restitution(e, k, effective_mass),
                (None, None) => default_gamma,
            };
            (k, g)
        }
    };
    let (t_c, e) = match spring_dashpot(k, gamma, effective_mass) {
        Some(v) => v,
        None => {
            let omega0 = (k / effective_mass).sqrt();
            c.fail(
                &g_key,
                format!("{gamma:.6} 1/s"),
                format!(
                    "overdamped: γ_n/2 = {:.6} ≥ ω₀ = √(k_n/m_eff) = {:.6} rad/s (k_n = {k:.6} N/m, m_eff = {effective_mass:.6e} kg), so this contact never bounces; lower the damping below {:.6} 1/s or stiffen the contact",
                    gamma / 2.0,
                    omega0,
                    2.0 * omega0
                ),
            );
            (f64::NAN, f64::NAN)
        }
    };
    ContactLaw {
        effective_mass,
        elastic: ElasticLaw::Linear(LinearLaw { stiffness: k }),
        damping: DampingLaw::Viscous(ViscousLaw { damping: gamma }),
        contact_time: t_c,
        restitution: e,
        calibration_speed: D.calibration_speed,
        tangential: TangentialLaw::None(NoCoefficients),
        rolling: RollingLaw::None(NoCoefficients),
    }
}
