//! The `[particles]` table: N, σ and the material density, the size distribution
//! (`[particles.sizes]`, see `sizes.rs`), and the reference mass and moment of inertia
//! they give.

use super::raw::RawParticles;
use super::sizes::{self, Sizes};
use super::{Check, D, MAX_COUNT};
use std::f64::consts::PI;
use std::path::Path;

/// The resolved `[particles]` table.
pub(super) struct Particles {
    /// Whether N was given and valid (checks that depend on N are skipped otherwise).
    pub(super) count_known: bool,
    pub(super) count: usize,
    /// σ, m: the number-mean diameter.
    pub(super) diameter: f64,
    /// The size law.
    pub(super) sizes: Sizes,
    /// Per-particle diameters, m; empty when monodisperse.
    pub(super) diameters: Vec<f64>,
    /// kg/m³.
    pub(super) material_density: f64,
    /// m = ρ_s π σ³/6 (the reference mass), kg.
    pub(super) mass: f64,
    /// m σ²/10, kg m².
    pub(super) inertia: f64,
}

/// `seed` is `initial.seed` (the diameters' draws are seeded from it); `dir` is the scene
/// file's directory (a list of diameters is read relative to it).
pub(super) fn resolve(c: &mut Check, p: &RawParticles, seed: u64, dir: &Path) -> Particles {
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
    // σ is bounded (in `sizes::resolve`, which reads particles.diameter or derives σ from
    // the diameters) so that the mass, the stiffness and ω₀ derived from them stay finite
    // (an overflow there was once blamed on contact.damping).
    let sizes::Resolved {
        sizes,
        diameters,
        sigma: diameter,
    } = sizes::resolve(c, &p.sizes, p.diameter, count, count_known, seed, dir);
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
        sizes,
        diameters,
        material_density,
        mass,
        inertia,
    }
}
