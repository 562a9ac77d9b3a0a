//! The `[contact]` table: the pair contact law (linear spring-dashpot or, through
//! `crate::contact::resolve`, Hertz), the tangential force and rolling resistance, and
//! which parts the scene ends up using.

use super::container::Boundary;
use super::{Check, D, Elastic, Rolling, walls};
use crate::contact::linear::{SPRING_RATIO, contact_law};
use crate::contact::raw::RawContact;
use crate::contact::resolve as resolve_contact;
use crate::contact::{ContactLaw, Tangential, TangentialCoefficients};

/// The resolved contact laws.
pub(super) struct Contacts {
    pub(super) pair: ContactLaw,
    pub(super) plates: ContactLaw,
    pub(super) side_wall: Option<ContactLaw>,
    pub(super) tangential: Tangential,
    pub(super) no_attraction: bool,
}

/// `mass` and `diameter` are the particles', kg and m.
pub(super) fn resolve(
    c: &mut Check,
    ct: &RawContact,
    mass: f64,
    diameter: f64,
    boundary: Boundary,
) -> Contacts {
    let name = c.choice(
        "contact.tangential",
        &ct.tangential,
        D.tangential,
        Tangential::NAMES,
    );
    let tangential = Tangential::from_name(name).unwrap_or(Tangential::None);
    let spring = tangential.history();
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
    if !tangential.spins() {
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
        Some(h) => h.pair,
        None => contact_law(
            c,
            "contact",
            mass / 2.0,
            ct.stiffness,
            ct.contact_time,
            ct.damping,
            ct.restitution,
            None,
        ),
    };
    if ct.tangential_damping.is_none() && tangential.spins() {
        tangential_damping = pair.equivalent_damping() / 2.0;
    }
    pair.set_tangential(TangentialCoefficients {
        friction,
        damping: tangential_damping,
        stiffness_ratio: tangential_stiffness,
    });
    let (mut plates, mut side_wall) =
        walls::resolve(c, ct, boundary, mass, &pair, tangential, hertz);
    resolve_contact::rolling(
        c,
        ct,
        !tangential.spins(),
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
    if !any_tangential && tangential.spins() && pair.rolling.part() != Rolling::None {
        c.fail(
            "contact.rolling",
            format!("\"{}\"", pair.rolling.part().name()),
            "rolling resistance needs spins, which need a tangential force: friction > 0 and tangential_damping > 0",
        );
    }
    // A tangential part that no contact uses is left out.
    let tangential = if any_tangential {
        tangential
    } else {
        Tangential::None
    };
    Contacts {
        pair,
        plates,
        side_wall,
        tangential,
        no_attraction,
    }
}
