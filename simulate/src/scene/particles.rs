//! The `[particles]` table: N, σ and the material density, and the mass and moment of
//! inertia they give.

use super::raw::RawParticles;
use super::{Check, D, MAX_COUNT};
use std::f64::consts::PI;

/// The resolved `[particles]` table.
pub(super) struct Particles {
    /// Whether N was given and valid (checks that depend on N are skipped otherwise).
    pub(super) count_known: bool,
    pub(super) count: usize,
    /// σ, m.
    pub(super) diameter: f64,
    /// kg/m³.
    pub(super) material_density: f64,
    /// m, kg.
    pub(super) mass: f64,
    /// m σ²/10, kg m².
    pub(super) inertia: f64,
}

pub(super) fn resolve(c: &mut Check, p: &RawParticles) -> Particles {
    // Checks that depend on N are skipped when N itself is missing or invalid, so the
    // report names only what is wrong in the file.
    let count_known = p.count.is_some_and(|n| (1..=MAX_COUNT).contains(&n));
    let count = match p.count {
        None => {
            c.fail(
                "particles.count",
                "(missing)",
                format!("required; an integer from 1 to {MAX_COUNT}"),
            );
            1
        }
        Some(_) => c.int("particles.count", p.count, 1, 1, MAX_COUNT),
    } as usize;
    // Bounded so that the mass, the stiffness and ω₀ derived from them stay finite (an
    // overflow there was once blamed on contact.damping).
    let diameter = c.num(
        "particles.diameter",
        p.diameter,
        D.diameter,
        |x| (1e-9..=1.0).contains(&x),
        "> 0 m, within 1e-9 … 1 m",
    );
    let material_density = c.num(
        "particles.density",
        p.density,
        D.density,
        |x| (1e-3..=1e5).contains(&x),
        "> 0 kg/m³, within 1e-3 … 1e5 kg/m³",
    );
    let mass = material_density * PI / 6.0 * diameter.powi(3);
    let inertia = mass * diameter * diameter / 10.0;
    Particles {
        count_known,
        count,
        diameter,
        material_density,
        mass,
        inertia,
    }
}
