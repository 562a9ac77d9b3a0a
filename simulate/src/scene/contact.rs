//! The `[contact]` table: the pair contact law (linear spring-dashpot or, through
//! `crate::contact::resolve`, Hertz), the tangential force and rolling resistance, and
//! which parts the scene ends up using.

use super::container::Boundary;
use super::spring_dashpot::{damping_for_restitution, spring_dashpot, stiffness_for_contact_time};
use super::{Check, D, Damping, Elastic, Rolling, walls};
use crate::contact::raw::RawContact;
use crate::contact::resolve as resolve_contact;
use crate::contact::{ContactLaw, Tangential};

/// The resolved contact laws.
pub(super) struct Contacts {
    pub(super) pair: ContactLaw,
    pub(super) plates: ContactLaw,
    pub(super) side_wall: Option<ContactLaw>,
    pub(super) tangential: Tangential,
    pub(super) no_attraction: bool,
}

/// One contact law from its parameters; records problems under `prefix`.
#[allow(clippy::type_complexity)]
/// The allowed tangential spring stiffness ratio k_t/(dF_n/dδ), and its description:
/// above 1 the tangential oscillation would be faster than √(7/2) times the normal one,
/// which the time step is not chosen for.
pub(super) const SPRING_RATIO: (fn(f64) -> bool, &str) = (|x| x > 0.0 && x <= 1.0, "0 < ratio ≤ 1");

pub(super) fn contact_law(
    c: &mut Check,
    prefix: &str,
    effective_mass: f64,
    stiffness: Option<f64>,
    contact_time: Option<f64>,
    damping: Option<f64>,
    restitution: Option<f64>,
    fallback: Option<&ContactLaw>,
    friction: f64,
    tangential_damping: f64,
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
    let stiffness = c.opt(&k_key, stiffness, |x| x > 0.0, "> 0 N/m");
    let mut contact_time = c.opt(&t_key, contact_time, |x| x > 0.0, "> 0 s");
    if fallback.is_none() && stiffness.is_none() && contact_time.is_none() {
        // The steel calibration of docs/physics.md §2: a 0.5 ms pair contact.
        contact_time = Some(D.contact_time);
    }
    let damping = c.opt(&g_key, damping, |x| x >= 0.0, "≥ 0 1/s");
    let restitution = c.opt(&e_key, restitution, |x| x > 0.0 && x <= 1.0, "0 < e ≤ 1");

    // Default contact time and damping are the steel calibration (docs/physics.md §2).
    let (default_k, default_gamma) = match fallback {
        Some(f) => (f.stiffness, f.damping),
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
        stiffness: k,
        damping: gamma,
        friction,
        tangential_damping,
        omega0: (k / effective_mass).sqrt(),
        contact_time: t_c,
        restitution: e,
        elastic: Elastic::Linear,
        damping_model: Damping::Viscous,
        hertz_stiffness: 0.0,
        hertz_damping: 0.0,
        tangential_stiffness: 0.0,
        calibration_speed: D.calibration_speed,
        rolling: Rolling::None,
        rolling_coefficient: 0.0,
    }
}

/// `mass` and `diameter` are the particles', kg and m.
pub(super) fn resolve(
    c: &mut Check,
    ct: &RawContact,
    mass: f64,
    diameter: f64,
    boundary: Boundary,
) -> Contacts {
    let tangential = c.choice(
        "contact.tangential",
        &ct.tangential,
        D.tangential,
        &["none", "coulomb_viscous", crate::contact::spring::NAME],
    );
    let spring = tangential == crate::contact::spring::NAME;
    let mut tangential_stiffness = 0.0;
    if spring {
        tangential_stiffness = c.num(
            "contact.tangential_stiffness",
            ct.tangential_stiffness,
            D.tangential_stiffness,
            SPRING_RATIO.0,
            SPRING_RATIO.1,
        );
    } else if let Some(v) = ct.tangential_stiffness {
        c.fail(
            "contact.tangential_stiffness",
            v,
            "only with tangential = \"spring\"",
        );
    }
    let mut friction = c.num(
        "contact.friction",
        ct.friction,
        D.friction,
        |x| x >= 0.0,
        "≥ 0",
    );
    let no_attraction = ct.no_attraction.unwrap_or(D.no_attraction);
    let pair_gamma_guess = ct.damping.filter(|x| x.is_finite()).unwrap_or(D.damping);
    let mut tangential_damping = c.num(
        "contact.tangential_damping",
        ct.tangential_damping,
        pair_gamma_guess / 2.0,
        |x| x >= 0.0,
        "≥ 0 1/s",
    );
    if tangential == "none" {
        for (key, v) in [
            ("contact.friction", ct.friction),
            ("contact.tangential_damping", ct.tangential_damping),
        ] {
            if let Some(v) = v {
                c.fail(
                    key,
                    v,
                    "only with tangential = \"coulomb_viscous\" or \"spring\"",
                );
            }
        }
        friction = 0.0;
        tangential_damping = 0.0;
    }
    let (elastic, damping_model) = resolve_contact::normal_parts(c, ct);
    let hertz = (elastic == Elastic::Hertz).then(|| {
        let circular = matches!(boundary, Boundary::Circular { .. });
        resolve_contact::hertz_laws(c, ct, damping_model, mass, diameter / 2.0, circular)
    });
    let mut pair = match &hertz {
        Some(h) => ContactLaw {
            friction,
            tangential_damping,
            tangential_stiffness,
            ..h.pair
        },
        None => contact_law(
            c,
            "contact",
            mass / 2.0,
            ct.stiffness,
            ct.contact_time,
            ct.damping,
            ct.restitution,
            None,
            friction,
            tangential_damping,
        ),
    };
    if ct.tangential_damping.is_none() && tangential != "none" {
        pair.tangential_damping = pair.damping / 2.0;
    }
    pair.tangential_stiffness = tangential_stiffness;
    let (mut plates, mut side_wall) =
        walls::resolve(c, ct, boundary, mass, &pair, tangential, hertz);
    resolve_contact::rolling(
        c,
        ct,
        tangential == "none",
        [
            (Some(&mut pair), diameter / 4.0),
            (Some(&mut plates), diameter / 2.0),
            (side_wall.as_mut(), diameter / 2.0),
        ],
    );
    // A model part that does nothing is left out: no spins without a tangential force.
    let any_tangential = pair.has_tangential()
        || plates.has_tangential()
        || side_wall.as_ref().is_some_and(ContactLaw::has_tangential);
    if !any_tangential && tangential != "none" && pair.rolling != Rolling::None {
        c.fail(
            "contact.rolling",
            format!("\"{}\"", pair.rolling.name()),
            "rolling resistance needs spins, which need a tangential force: friction > 0 and tangential_damping > 0",
        );
    }
    let tangential = match (any_tangential, spring) {
        (false, _) => Tangential::None,
        (true, false) => Tangential::CoulombViscous,
        (true, true) => Tangential::Spring,
    };
    Contacts {
        pair,
        plates,
        side_wall,
        tangential,
        no_attraction,
    }
}
