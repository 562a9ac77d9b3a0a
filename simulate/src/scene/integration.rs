//! The `[integration]` table: the Verlet skin and overlap limit (needed by the geometry
//! checks, so resolved first), and the time step (from the shortest contact, so resolved
//! after the contact laws).

use super::raw::RawIntegration;
use super::{Check, D, MIN_STEPS_PER_CONTACT};
use crate::contact::ContactLaw;
use crate::contact::PairSize;

/// (skin, max overlap), m, for particles of σ = `diameter` m.
pub(super) fn lengths(c: &mut Check, i: &RawIntegration, diameter: f64) -> (f64, f64) {
    let skin_d = c.num(
        "integration.skin_diameters",
        i.skin_diameters,
        D.skin_diameters,
        // The second test refuses a skin so small that it rounds to 0 m (5e-324 σ).
        |x| x > 0.0 && x <= 2.0 && !(x * diameter == 0.0 && diameter > 0.0),
        "0 < skin ≤ 2 diameters, and skin × σ not rounding to 0 m",
    );
    let skin = skin_d * diameter;
    let max_overlap = diameter
        * c.num(
            "integration.max_overlap_diameters",
            i.max_overlap_diameters,
            D.max_overlap_diameters,
            |x| x > 0.0 && x <= 0.5 && !(x * diameter == 0.0 && diameter > 0.0),
            "0 < max overlap ≤ 0.5 diameters, and max overlap × σ not rounding to 0 m",
        );
    (skin, max_overlap)
}

/// (dt s, shortest contact time over dt) for these contact laws, among spheres of
/// `diameters` (a polydisperse layer's, m; empty when every sphere is σ): there the
/// shortest contacts are the smallest spheres' (with each other and with a wall), as
/// the elastic part scales a law's contact time with the pair's effective mass and
/// radius.
pub(super) fn time_step(
    c: &mut Check,
    i: &RawIntegration,
    pair: &ContactLaw,
    plates: &ContactLaw,
    side_wall: Option<&ContactLaw>,
    diameters: &[f64],
    sigma: f64,
) -> (f64, f64) {
    // The smallest spheres' contacts (a polydisperse layer's shortest: a contact's
    // time falls with its effective mass, for both elastic parts).
    let smallest = diameters
        .iter()
        .copied()
        .reduce(f64::min)
        .map(|d| d / sigma);
    let time = |l: &ContactLaw, wall: bool| match smallest {
        None => l.contact_time,
        Some(a) => {
            let m = a * a * a;
            let size = if wall {
                PairSize::wall(a, m)
            } else {
                PairSize::pair(a, m, a, m)
            };
            l.sized_contact_time(size)
        }
    };
    let shortest = [
        Some(time(pair, false)),
        Some(time(plates, true)),
        side_wall.map(|w| time(w, true)),
    ]
    .into_iter()
    .flatten()
    .fold(f64::INFINITY, f64::min);
    c.exclusive(
        ("integration.dt", i.dt.is_some()),
        (
            "integration.steps_per_contact",
            i.steps_per_contact.is_some(),
        ),
    );
    let spc_allowed = format!("≥ {MIN_STEPS_PER_CONTACT} steps per contact");
    let dt = match (i.dt, i.steps_per_contact) {
        (Some(dt), _) => {
            let dt = c.num("integration.dt", Some(dt), f64::NAN, |x| x > 0.0, "> 0 s");
            if shortest.is_finite() && dt.is_finite() && shortest / dt < MIN_STEPS_PER_CONTACT {
                c.fail(
                    "integration.dt",
                    format!("{dt:e} s"),
                    format!(
                        "too coarse: the shortest contact lasts {shortest:.4e} s, so this gives {:.2} steps per contact; {spc_allowed}, i.e. dt ≤ {:.4e} s",
                        shortest / dt,
                        shortest / MIN_STEPS_PER_CONTACT
                    ),
                );
            }
            dt
        }
        (None, spc) => {
            let n = c.num(
                "integration.steps_per_contact",
                spc,
                D.steps_per_contact,
                |x| x >= MIN_STEPS_PER_CONTACT,
                &spc_allowed,
            );
            shortest / n
        }
    };
    let steps_per_contact = shortest / dt;
    (dt, steps_per_contact)
}
