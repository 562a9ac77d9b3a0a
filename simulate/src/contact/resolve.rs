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
use super::damping::HertzDamping;
use super::hertz::{self, HertzLaw};
use super::raw::{RawContact, RawWallContact};
use super::{Damping, Elastic, ElasticLaw, NoCoefficients, Rolling, RollingLaw, TangentialLaw};
use crate::defaults::DEFAULTS as D;
use crate::problems::Check;

/// Validates `contact.normal` and `contact.damping_model` and refuses the keys the
/// chosen parts do not use (each part declares its own). Returns the elastic and
/// damping parts.
pub(crate) fn normal_parts(c: &mut Check, ct: &RawContact) -> (Elastic, Damping) {
    let name = c.choice("contact.normal", &ct.normal, D.normal, Elastic::NAMES);
    let elastic = Elastic::from_name(name).unwrap_or(Elastic::Linear);
    // The dampings that name this elastic part as a partner; the first is the default.
    let allowed: Vec<Damping> = Damping::ALL
        .iter()
        .copied()
        .filter(|d| d.partners().contains(&elastic))
        .collect();
    let default = allowed.first().copied().unwrap_or(Damping::Viscous);
    let damping = match &ct.damping_model {
        Some(m) => match Damping::from_name(m) {
            Some(d) if allowed.contains(&d) => d,
            known => {
                c.fail(
                    "contact.damping_model",
                    format!("\"{m}\""),
                    format!(
                        "{} with contact.normal = \"{name}\": one of {}",
                        if known.is_some() {
                            "not available"
                        } else {
                            "unknown"
                        },
                        allowed
                            .iter()
                            .map(|a| format!("\"{}\"", a.name()))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                );
                default
            }
        },
        None => default,
    };
    let hint = elastic.hint();
    for other in Elastic::ALL.iter().filter(|e| **e != elastic) {
        for (key, v) in other.keys(ct) {
            if let Some(v) = v {
                c.fail(
                    key,
                    v,
                    format!("only with contact.normal = \"{}\"{hint}", other.name()),
                );
            }
        }
    }
    for other in Damping::ALL.iter().filter(|d| **d != damping) {
        for (key, v) in other.keys(ct) {
            let Some(v) = v else { continue };
            let partners = other.partners();
            if partners.contains(&elastic) {
                c.fail(
                    key,
                    v,
                    format!("only with contact.damping_model = \"{}\"", other.name()),
                );
            } else {
                let owner = partners.first().map_or("", |e| e.name());
                c.fail(
                    key,
                    v,
                    format!("only with contact.normal = \"{owner}\"{hint}"),
                );
            }
        }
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
    /// The damping part's material constant ([`MaterialConstant`](super::damping::MaterialConstant)).
    Constant(f64),
}

/// A Hertz law from its stiffness k_h and damping source; problems under `prefix`.
fn law(
    c: &mut Check,
    prefix: &str,
    (damping, cal): (Damping, HertzDamping),
    effective_mass: f64,
    k_h: Option<f64>,
    contact_time: Option<f64>,
    source: DampingSource,
    v: f64,
) -> ContactLaw {
    let p = cal.exponent;
    let e_key = format!("{prefix}.restitution");
    let d = match source {
        DampingSource::Restitution(e) => {
            hertz::damping_for_restitution(p, e).unwrap_or_else(|| {
                c.fail(&e_key, e, "0 < e ≤ 1, reachable by this damping form");
                f64::NAN
            })
        }
        DampingSource::Constant(a) => match (k_h, cal.constant) {
            (Some(k), Some(constant)) => (constant.scaled)(a, effective_mass, k, v),
            _ => f64::NAN,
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
    ContactLaw {
        effective_mass,
        elastic: ElasticLaw::Hertz(HertzLaw {
            stiffness: k_h,
            secant_stiffness: k_h * (imp.max_overlap * delta0).sqrt(),
        }),
        damping: damping
            .of_coefficient((cal.coefficient)(d, effective_mass, k_h, v), effective_mass),
        contact_time: t_c,
        restitution: e,
        calibration_speed: v,
        tangential: TangentialLaw::None(NoCoefficients),
        rolling: RollingLaw::None(NoCoefficients),
    }
}

fn nan_law(effective_mass: f64, damping: Damping, v: f64) -> ContactLaw {
    ContactLaw {
        effective_mass,
        elastic: ElasticLaw::Hertz(HertzLaw {
            stiffness: f64::NAN,
            secant_stiffness: f64::NAN,
        }),
        damping: damping.of_coefficient(f64::NAN, effective_mass),
        contact_time: f64::NAN,
        restitution: f64::NAN,
        calibration_speed: v,
        tangential: TangentialLaw::None(NoCoefficients),
        rolling: RollingLaw::None(NoCoefficients),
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
    let Some(cal) = damping.hertz() else {
        // Not reached: `normal_parts` offers Hertz only the dampings that name it.
        c.fail(
            "contact.damping_model",
            format!("\"{}\"", damping.name()),
            "has no calibration with contact.normal = \"hertz\"",
        );
        let wall = nan_law(mass, damping, f64::NAN);
        return HertzLaws {
            pair: nan_law(mass / 2.0, damping, f64::NAN),
            plates: wall,
            side_wall: circular.then_some(wall),
        };
    };
    let v = c.num(
        "contact.calibration_speed",
        ct.calibration_speed,
        D.calibration_speed,
        |x| (1e-6..=1e3).contains(&x),
        "1e-6 m/s ≤ v ≤ 1e3 m/s (an impact speed)",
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
        |x| x > 0.0 && !super::contact_time_out_of_range(x),
        super::CONTACT_TIME_ALLOWED,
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
    // The damping part's own material constant, when it has one and the scene gives it.
    let constant = cal.constant.map(|m| (m, (m.value)(ct)));
    if let Some((m, given)) = constant {
        c.exclusive(
            ("contact.restitution", ct.restitution.is_some()),
            (m.key, given.is_some()),
        );
    }
    let e_pair = c.opt(
        "contact.restitution",
        ct.restitution,
        |x| x > 0.0 && x <= 1.0,
        "0 < e ≤ 1",
    );
    let given = constant.and_then(|(m, given)| {
        c.opt(m.key, given, m.allowed.0, m.allowed.1)
            .map(|a| (m, a))
    });
    let source = match given {
        Some((m, a)) => {
            if k_pair.is_none() {
                c.fail(
                    m.key,
                    a,
                    format!(
                        "needs contact.young_modulus or contact.hertz_stiffness (with contact_time the stiffness would depend on {}: give restitution instead)",
                        m.symbol
                    ),
                );
            }
            DampingSource::Constant(a)
        }
        None => DampingSource::Restitution(e_pair.unwrap_or(D.hertz_restitution)),
    };
    let mut pair = law(
        c,
        "contact",
        (damping, cal),
        mass / 2.0,
        k_pair,
        t_pair,
        source,
        v,
    );
    // The stiffness keys' own range: that of the contact time they give.
    if super::contact_time_out_of_range(pair.contact_time) {
        let (key, value) = match (ct.young_modulus, ct.hertz_stiffness) {
            (Some(e), _) => ("contact.young_modulus", format!("{e:e} Pa")),
            (None, Some(k)) => ("contact.hertz_stiffness", format!("{k:e} N/m^{{3/2}}")),
            // From contact_time: in range by its own check.
            (None, None) => ("contact.contact_time", format!("{:e} s", pair.contact_time)),
        };
        c.fail(
            key,
            value,
            format!(
                "gives a pair contact lasting {:.4e} s at contact.calibration_speed = {v} m/s; {}",
                pair.contact_time,
                super::CONTACT_TIME_ALLOWED
            ),
        );
        pair = nan_law(mass / 2.0, damping, v);
    }
    // Walls: same E*, R_eff = R, so k_h = pair k_h √2; the same material damping.
    let k_wall = pair.elastic_stiffness() * std::f64::consts::SQRT_2;
    let wall_source = match source {
        DampingSource::Constant(a) => DampingSource::Constant(a),
        // Without a material constant the walls keep the pair's restitution (Tsuji:
        // the same α, e depends on nothing else); with one they share the pair's.
        DampingSource::Restitution(e) => match cal.constant {
            None => DampingSource::Restitution(e),
            Some(m) => DampingSource::Constant((m.of_coefficient)(
                pair.damping_coefficient(),
                pair.elastic_stiffness(),
            )),
        },
    };
    let wall = |c: &mut Check, prefix: &str, w: &RawWallContact| {
        let t = c.opt(
            &format!("{prefix}.contact_time"),
            w.contact_time,
            |x| x > 0.0 && !super::contact_time_out_of_range(x),
            super::CONTACT_TIME_ALLOWED,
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
            Some(t) => law(c, prefix, (damping, cal), mass, None, Some(t), source, v),
            None => law(
                c,
                prefix,
                (damping, cal),
                mass,
                Some(k_wall),
                None,
                source,
                v,
            ),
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
    let needed = part.key(ct);
    for other in Rolling::ALL.iter().filter(|r| **r != part) {
        if let Some((key, Some(v))) = other.key(ct) {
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
            law.rolling = part.calibrate(coefficient, law.effective_mass, r_eff);
        }
    }
}
