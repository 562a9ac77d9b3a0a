//! Resolving the `contact.*` keys that choose the normal parts (`normal`,
//! `damping_model`) and the Hertz laws' parameters, into [`ContactLaw`]s. The linear
//! spring-dashpot is resolved in `linear.rs`; this file only adds the choice and
//! the non-linear laws, with each problem reported under its key.
//!
//! A Hertz law's stiffness comes from exactly one of `young_modulus` (with
//! `poisson_ratio`), `hertz_stiffness` (pair k_h) or `contact_time` (pair contact time
//! at `calibration_speed`, the default). Its damping comes from `restitution` (at
//! `calibration_speed`) or, for the viscoelastic form, `viscoelastic_constant`. Walls
//! share the spheres' E* (k_h = (4/3) E* √R, R_eff = R) and damping material
//! constant (α or A) unless `contact.plates.*` / `contact.side_wall.*` give their own
//! `contact_time` or `restitution`, which are met at the calibration speed.

use super::ContactLaw;
use super::hertz;
use super::raw::{RawContact, RawWallContact};
use super::{Damping, Elastic, Rolling};
use crate::defaults::DEFAULTS as D;
use crate::problems::Check;

/// Validates `contact.normal` and `contact.damping_model` and refuses the keys the
/// chosen normal part does not use. Returns the elastic and damping parts.
pub(crate) fn normal_parts(c: &mut Check, ct: &RawContact) -> (Elastic, Damping) {
    let name = c.choice("contact.normal", &ct.normal, D.normal, Elastic::NAMES);
    let elastic = Elastic::from_name(name).unwrap_or(Elastic::Linear);
    let allowed: &[&str] = match elastic {
        Elastic::Linear => &["viscous"],
        Elastic::Hertz => &["tsuji", "viscoelastic"],
    };
    let default = allowed[0];
    let damping = match &ct.damping_model {
        Some(m) if !allowed.contains(&m.as_str()) => {
            let known = Damping::from_name(m).is_some();
            c.fail(
                "contact.damping_model",
                format!("\"{m}\""),
                format!(
                    "{} with contact.normal = \"{name}\": one of {}",
                    if known { "not available" } else { "unknown" },
                    allowed
                        .iter()
                        .map(|a| format!("\"{a}\""))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            );
            Damping::from_name(default)
        }
        Some(m) => Damping::from_name(m),
        None => Damping::from_name(default),
    }
    .unwrap_or(Damping::Viscous);
    let hertz_only = [
        ("contact.young_modulus", ct.young_modulus),
        ("contact.poisson_ratio", ct.poisson_ratio),
        ("contact.hertz_stiffness", ct.hertz_stiffness),
        ("contact.viscoelastic_constant", ct.viscoelastic_constant),
        ("contact.calibration_speed", ct.calibration_speed),
    ];
    let linear_only = [
        ("contact.stiffness", ct.stiffness),
        ("contact.damping", ct.damping),
        ("contact.plates.stiffness", ct.plates.stiffness),
        ("contact.plates.damping", ct.plates.damping),
        ("contact.side_wall.stiffness", ct.side_wall.stiffness),
        ("contact.side_wall.damping", ct.side_wall.damping),
    ];
    let (refused, why) = match elastic {
        Elastic::Linear => (&hertz_only[..], "only with contact.normal = \"hertz\""),
        Elastic::Hertz => (
            &linear_only[..],
            "only with contact.normal = \"linear\" (a Hertz law takes young_modulus, hertz_stiffness or contact_time, and restitution)",
        ),
    };
    for (key, v) in refused {
        if let Some(v) = v {
            c.fail(key, v, why);
        }
    }
    if elastic == Elastic::Hertz
        && damping == Damping::Tsuji
        && let Some(a) = ct.viscoelastic_constant
    {
        c.fail(
            "contact.viscoelastic_constant",
            a,
            "only with contact.damping_model = \"viscoelastic\"",
        );
    }
    (elastic, damping)
}

/// The Hertz laws of pair, plates and (circular cells) side wall.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HertzLaws {
    pub pair: ContactLaw,
    pub plates: ContactLaw,
    pub side_wall: Option<ContactLaw>,
}

/// What sets a law's damping.
#[derive(Clone, Copy)]
enum DampingSource {
    Restitution(f64),
    /// The viscoelastic material time A, s.
    Constant(f64),
}

/// A Hertz law from its stiffness k_h and damping source; problems under `prefix`.
fn law(
    c: &mut Check,
    prefix: &str,
    damping: Damping,
    effective_mass: f64,
    k_h: Option<f64>,
    contact_time: Option<f64>,
    source: DampingSource,
    v: f64,
) -> ContactLaw {
    let p = hertz::exponent(damping);
    let e_key = format!("{prefix}.restitution");
    let d = match source {
        DampingSource::Restitution(e) => {
            hertz::damping_for_restitution(p, e).unwrap_or_else(|| {
                c.fail(&e_key, e, "0 < e ≤ 1, reachable by this damping form");
                f64::NAN
            })
        }
        DampingSource::Constant(a) => match k_h {
            // d = (3/2) A/t₀.
            Some(k) => 1.5 * a / hertz::scales(effective_mass, k, v).1,
            None => f64::NAN,
        },
    };
    if d.is_nan() {
        // Already reported.
        return nan_law(effective_mass, damping, v);
    }
    let Some(imp) = hertz::impact(p, d) else {
        c.fail(
            &e_key,
            "(from the damping)",
            format!("the contact sticks at {v} m/s: lower the damping"),
        );
        return nan_law(effective_mass, damping, v);
    };
    let k_h = match (k_h, contact_time) {
        (Some(k), _) => k,
        (None, Some(t_c)) => hertz::stiffness_for_contact_time(effective_mass, imp.time, t_c, v),
        (None, None) => f64::NAN,
    };
    let (delta0, t0) = hertz::scales(effective_mass, k_h, v);
    let t_c = imp.time * t0;
    let e = imp.restitution;
    let stiffness = k_h * (imp.max_overlap * delta0).sqrt();
    ContactLaw {
        effective_mass,
        stiffness,
        damping: -2.0 * e.ln() / t_c,
        friction: 0.0,
        tangential_damping: 0.0,
        omega0: (stiffness / effective_mass).sqrt(),
        contact_time: t_c,
        restitution: e,
        elastic: Elastic::Hertz,
        damping_model: damping,
        hertz_stiffness: k_h,
        hertz_damping: hertz::coefficient(damping, d, effective_mass, k_h, v),
        calibration_speed: v,
        rolling: Rolling::None,
        rolling_coefficient: 0.0,
        tangential_stiffness: 0.0,
    }
}

fn nan_law(effective_mass: f64, damping: Damping, v: f64) -> ContactLaw {
    ContactLaw {
        effective_mass,
        stiffness: f64::NAN,
        damping: f64::NAN,
        friction: 0.0,
        tangential_damping: 0.0,
        omega0: f64::NAN,
        contact_time: f64::NAN,
        restitution: f64::NAN,
        elastic: Elastic::Hertz,
        damping_model: damping,
        hertz_stiffness: f64::NAN,
        hertz_damping: f64::NAN,
        calibration_speed: v,
        rolling: Rolling::None,
        rolling_coefficient: 0.0,
        tangential_stiffness: 0.0,
    }
}

/// Resolves the Hertz laws. `radius` is the spheres' R, `mass` their m.
pub(crate) fn hertz_laws(
    c: &mut Check,
    ct: &RawContact,
    damping: Damping,
    mass: f64,
    radius: f64,
    circular: bool,
) -> HertzLaws {
    let v = c.num(
        "contact.calibration_speed",
        ct.calibration_speed,
        D.calibration_speed,
        |x| x > 0.0,
        "> 0 m/s",
    );
    let young = c.opt(
        "contact.young_modulus",
        ct.young_modulus,
        |x| x > 0.0,
        "> 0 Pa",
    );
    let poisson = c.opt(
        "contact.poisson_ratio",
        ct.poisson_ratio,
        |x| x > -1.0 && x < 0.5,
        "−1 < ν < 0.5",
    );
    let k_direct = c.opt(
        "contact.hertz_stiffness",
        ct.hertz_stiffness,
        |x| x > 0.0,
        "> 0 N/m^{3/2}",
    );
    let t_c = c.opt(
        "contact.contact_time",
        ct.contact_time,
        |x| x > 0.0,
        "> 0 s",
    );
    let given = [
        ("contact.young_modulus", ct.young_modulus.is_some()),
        ("contact.hertz_stiffness", ct.hertz_stiffness.is_some()),
        ("contact.contact_time", ct.contact_time.is_some()),
    ];
    for (i, a) in given.iter().enumerate() {
        for b in &given[i + 1..] {
            c.exclusive(*a, *b);
        }
    }
    if ct.young_modulus.is_some() != ct.poisson_ratio.is_some() {
        let (key, other) = if ct.young_modulus.is_some() {
            ("contact.poisson_ratio", "young_modulus")
        } else {
            ("contact.young_modulus", "poisson_ratio")
        };
        c.fail(key, "(missing)", format!("required with contact.{other}"));
    }
    // Pair k_h, when known before the damping is: k_h = (4/3) E* √(R/2).
    let pair_r = radius / 2.0;
    let k_pair = match (young, poisson, k_direct) {
        (Some(e), Some(nu), _) => Some(4.0 / 3.0 * e / (2.0 * (1.0 - nu * nu)) * pair_r.sqrt()),
        (_, _, Some(k)) => Some(k),
        _ => None,
    };
    let t_pair = match (k_pair, t_c) {
        (Some(_), _) => None,
        (None, Some(t)) => Some(t),
        (None, None) if young.is_none() && k_direct.is_none() => Some(D.contact_time),
        (None, None) => None,
    };
    c.exclusive(
        ("contact.restitution", ct.restitution.is_some()),
        (
            "contact.viscoelastic_constant",
            ct.viscoelastic_constant.is_some(),
        ),
    );
    let e_pair = c.opt(
        "contact.restitution",
        ct.restitution,
        |x| x > 0.0 && x <= 1.0,
        "0 < e ≤ 1",
    );
    let a = c.opt(
        "contact.viscoelastic_constant",
        ct.viscoelastic_constant,
        |x| x >= 0.0,
        "≥ 0 s",
    );
    let source = match (a, damping) {
        (Some(a), Damping::Viscoelastic) => {
            if k_pair.is_none() {
                c.fail(
                    "contact.viscoelastic_constant",
                    a,
                    "needs contact.young_modulus or contact.hertz_stiffness (with contact_time the stiffness would depend on A: give restitution instead)",
                );
            }
            DampingSource::Constant(a)
        }
        (Some(_), Damping::Tsuji | Damping::Viscous) | (None, _) => {
            DampingSource::Restitution(e_pair.unwrap_or(D.hertz_restitution))
        }
    };
    let pair = law(c, "contact", damping, mass / 2.0, k_pair, t_pair, source, v);
    // Walls: same E*, R_eff = R, so k_h = pair k_h √2; the same material damping.
    let k_wall = pair.hertz_stiffness * std::f64::consts::SQRT_2;
    let wall_source = match source {
        DampingSource::Constant(a) => DampingSource::Constant(a),
        // Tsuji: the same α (e does not depend on m_eff or k_h); viscoelastic: the
        // pair's A.
        DampingSource::Restitution(e) => match damping {
            Damping::Tsuji => DampingSource::Restitution(e),
            Damping::Viscoelastic | Damping::Viscous => {
                DampingSource::Constant(pair.hertz_damping / (1.5 * pair.hertz_stiffness))
            }
        },
    };
    let wall = |c: &mut Check, prefix: &str, w: &RawWallContact| {
        let t = c.opt(
            &format!("{prefix}.contact_time"),
            w.contact_time,
            |x| x > 0.0,
            "> 0 s",
        );
        let e = c.opt(
            &format!("{prefix}.restitution"),
            w.restitution,
            |x| x > 0.0 && x <= 1.0,
            "0 < e ≤ 1",
        );
        let source = match (e, t, wall_source) {
            (Some(e), _, _) => DampingSource::Restitution(e),
            // A wall contact time with the pair's A would make k_h depend on A: the
            // wall then keeps the pair's restitution at the calibration speed.
            (None, Some(_), DampingSource::Constant(_)) => {
                DampingSource::Restitution(pair.restitution)
            }
            (None, _, s) => s,
        };
        match t {
            Some(t) => law(c, prefix, damping, mass, None, Some(t), source, v),
            None => law(c, prefix, damping, mass, Some(k_wall), None, source, v),
        }
    };
    let plates = wall(c, "contact.plates", &ct.plates);
    let side_wall = circular.then(|| wall(c, "contact.side_wall", &ct.side_wall));
    HertzLaws {
        pair,
        plates,
        side_wall,
    }
}

/// Validates `contact.rolling` and its coefficient and sets the rolling part of every
/// law, each given with its effective radius (pair R/2, walls R).
pub(crate) fn rolling(
    c: &mut Check,
    ct: &RawContact,
    no_tangential: bool,
    laws: [(Option<&mut ContactLaw>, f64); 3],
) {
    let name = c.choice("contact.rolling", &ct.rolling, D.rolling, Rolling::NAMES);
    let part = Rolling::from_name(name).unwrap_or(Rolling::None);
    let (needed, unused) = match part {
        Rolling::None => (
            None,
            [
                ("contact.rolling_friction", ct.rolling_friction),
                ("contact.rolling_damping", ct.rolling_damping),
            ],
        ),
        Rolling::ConstantTorque => (
            Some(("contact.rolling_friction", ct.rolling_friction)),
            [("contact.rolling_damping", ct.rolling_damping), ("", None)],
        ),
        Rolling::Viscous => (
            Some(("contact.rolling_damping", ct.rolling_damping)),
            [
                ("contact.rolling_friction", ct.rolling_friction),
                ("", None),
            ],
        ),
    };
    for (key, v) in unused {
        if let Some(v) = v {
            c.fail(key, v, format!("not used by contact.rolling = \"{name}\""));
        }
    }
    let Some((key, value)) = needed else {
        return;
    };
    if no_tangential {
        c.fail(
            "contact.rolling",
            format!("\"{name}\""),
            "rolling resistance needs spins: contact.tangential = \"coulomb_viscous\"",
        );
    }
    let coefficient = c.required(key, value, |x| x >= 0.0, "≥ 0");
    for (law, r_eff) in laws {
        if let Some(law) = law {
            law.rolling = part;
            law.rolling_coefficient = match part {
                Rolling::ConstantTorque => coefficient * r_eff,
                Rolling::Viscous | Rolling::None => {
                    coefficient * law.effective_mass * r_eff * r_eff
                }
            };
        }
    }
}
