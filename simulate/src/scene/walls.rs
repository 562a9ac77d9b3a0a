//! The `[contact.plates]` and `[contact.side_wall]` tables: a wall's contact law, each
//! key defaulting to the pair's (a wall is a partner of infinite mass, m_eff = m).

use super::Check;
use super::container::Boundary;
use crate::contact::linear::{SPRING_RATIO, contact_law};
use crate::contact::raw::{RawContact, RawWallContact};
use crate::contact::resolve::HertzLaws;
use crate::contact::{ContactLaw, Tangential, TangentialCoefficients};

/// The plates' law and the side wall's (circular cells only). `tangential` is the
/// `contact.tangential` choice, `hertz` the Hertz laws when the normal part is Hertz.
pub(super) fn resolve(
    c: &mut Check,
    ct: &RawContact,
    boundary: Boundary,
    mass: f64,
    pair: &ContactLaw,
    tangential: Tangential,
    hertz: Option<HertzLaws>,
) -> (ContactLaw, Option<ContactLaw>) {
    let wall = |c: &mut Check, prefix: &str, w: &RawWallContact, h: Option<ContactLaw>| {
        let mut law = match h {
            Some(h) => h,
            None => contact_law(
                c,
                prefix,
                mass,
                w.stiffness,
                w.contact_time,
                w.damping,
                w.restitution,
                Some(pair),
            ),
        };
        if !tangential.spins() {
            for (key, v) in [
                ("friction", w.friction),
                ("tangential_damping", w.tangential_damping),
            ] {
                if let Some(v) = v {
                    c.fail(
                        &format!("{prefix}.{key}"),
                        v,
                        "only with contact.tangential = \"coulomb_viscous\" or \"spring\"",
                    );
                }
            }
        } else {
            let key = format!("{prefix}.tangential_stiffness");
            let mut stiffness_ratio = 0.0;
            if tangential.history() {
                stiffness_ratio = c.num(
                    &key,
                    w.tangential_stiffness,
                    pair.tangential_stiffness(),
                    SPRING_RATIO.0,
                    SPRING_RATIO.1,
                );
            } else if let Some(v) = w.tangential_stiffness {
                c.fail(&key, v, "only with contact.tangential = \"spring\"");
            }
            let friction = c.num(
                &format!("{prefix}.friction"),
                w.friction,
                pair.friction(),
                |x| x >= 0.0,
                "≥ 0",
            );
            let damping = c.num(
                &format!("{prefix}.tangential_damping"),
                w.tangential_damping,
                pair.tangential_damping(),
                |x| x >= 0.0,
                "≥ 0 1/s",
            );
            law.set_tangential(TangentialCoefficients {
                friction,
                damping,
                stiffness_ratio,
            });
        }
        law
    };
    let plates = wall(c, "contact.plates", &ct.plates, hertz.map(|h| h.plates));
    let side_wall = match boundary {
        Boundary::Circular { .. } => Some(wall(
            c,
            "contact.side_wall",
            &ct.side_wall,
            hertz.and_then(|h| h.side_wall),
        )),
        Boundary::Periodic { .. } => {
            let w = &ct.side_wall;
            let any = [
                w.stiffness,
                w.contact_time,
                w.damping,
                w.restitution,
                w.friction,
                w.tangential_damping,
                w.tangential_stiffness,
            ]
            .iter()
            .any(Option::is_some);
            if any {
                c.fail(
                    "contact.side_wall",
                    "(set)",
                    "only for container.side = \"circular\"",
                );
            }
            None
        }
    };
    (plates, side_wall)
}
