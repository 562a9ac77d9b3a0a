//! The Cundall–Strack tangential spring: a tangential force with per-contact history.
//!
//! Each contact carries an elastic tangential displacement ξ (m), zero when the contact
//! forms. Every step, as LAMMPS's `linear_history` and `mindlin` tangential sub-models
//! do (`src/GRANULAR/gran_sub_mod_tangential.cpp`, `GranSubModTangentialLinearHistory::
//! calculate_forces`, without the synchronized-Verlet second projection, which our
//! integrator does not need):
//!
//! 1. ξ is rotated onto the current tangent plane, keeping its length: ξ ← (ξ − (ξ·n) n)
//!    |ξ| / |ξ − (ξ·n) n| (Luding 2008, eq. 17), only when |ξ·n| k_t exceeds 10⁻¹⁰ of
//!    the Coulomb cap (LAMMPS's `frame_update` test, which skips a rotation that would
//!    only add rounding);
//! 2. ξ ← ξ + v_t dt with the slip velocity at the half step (the same velocities the
//!    positions advance with, so ξ is the integrated tangential displacement);
//! 3. F_t = −k_t ξ − c_t v_t, with c_t = γ_t m_eff;
//! 4. if |F_t| > μ |F_n| (gross sliding), F_t is scaled onto the cap and ξ is reset to
//!    the elastic part of the capped force, ξ = −(F_t − F_damp)/k_t, so the spring
//!    holds exactly the force the cap allows (a zero ξ gives F_t = 0, as in LAMMPS; a
//!    zero k_t, a Hertz contact at zero overlap, gives ξ = 0).
//!
//! The cap test is on squares (no root on the sticking path); LAMMPS compares |F_t| with
//! μ|F_n|: the two differ only at equality, where both forces are the same.
//!
//! The stiffness k_t is the scene's ratio times the normal part's tangent stiffness
//! dF_n/dδ: k_n for a linear spring, (3/2) k_h √δ for Hertz (the Mindlin scaling
//! k_t ∝ √δ, without LAMMPS's optional `mindlin_rescale` of ξ on unloading).
//!
//! Every operation is odd in (ξ, n, v_t) and even in the scalars (k_t, c_t, the cap): seen
//! from the other end of a pair contact all three are exactly negated (IEEE rounding is
//! symmetric), so the two ends, each updating its own copy of ξ, keep copies that are
//! exact negations and exert exactly opposite forces.

use super::tangential::{Coulomb, TangentialCoefficients, TangentialPart, TangentialStep};
use super::{ContactGeometry, ContactLaw, PartsLaw, dot};
use crate::defaults::{DEFAULTS as D, DocDefault::*, KeyDoc, key};

/// The spring's key.
pub const KEYS: &[KeyDoc] = &[key!(
    "contact.tangential_stiffness",
    "",
    Number(D.tangential_stiffness),
    "0 < ratio ≤ 1",
    "tangential = \"spring\": k_t over the normal tangent stiffness dF_n/dδ (k_n linear, (3/2) k_h √δ Hertz: k_t ∝ √δ)"
)];

/// The spring as a registered tangential part: k_t is the law's ratio times the normal
/// tangent stiffness, the cap μ|F_n|.
pub struct Spring;

/// The spring's coefficients: its Coulomb cap and damping, and k_t over the normal part's
/// tangent stiffness dF_n/dδ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringLaw {
    pub coulomb: Coulomb,
    pub stiffness_ratio: f64,
}

impl TangentialPart for Spring {
    const NAME: &'static str = "spring";
    type Law = SpringLaw;
    fn law(c: TangentialCoefficients) -> SpringLaw {
        SpringLaw {
            coulomb: Coulomb {
                friction: c.friction,
                damping: c.damping,
            },
            stiffness_ratio: c.stiffness_ratio,
        }
    }
    fn coefficients(l: &SpringLaw) -> TangentialCoefficients {
        TangentialCoefficients {
            friction: l.coulomb.friction,
            damping: l.coulomb.damping,
            stiffness_ratio: l.stiffness_ratio,
        }
    }
    fn acts(l: &SpringLaw) -> bool {
        l.coulomb.acts(l.stiffness_ratio)
    }
    /// μ and γ_t, then k_t as the elastic part states it.
    fn describe(l: &SpringLaw, contact: &ContactLaw) -> String {
        l.coulomb.describe() + &contact.elastic.tangent_stiffness(l.stiffness_ratio)
    }
    fn spins() -> bool {
        true
    }
    fn history() -> bool {
        true
    }
    #[inline(always)]
    fn step(
        law: &PartsLaw,
        f_n: f64,
        stiffness: f64,
        g: &ContactGeometry,
        v_t: [f64; 3],
        history: &mut [f64; 3],
    ) -> TangentialStep {
        let k_t = law.stiffness_ratio * stiffness;
        let cap = law.mu * f_n.abs();
        let s = step(k_t, law.c_t, cap, g.normal, v_t, law.dt, history);
        TangentialStep {
            force: s.force,
            dissipation: s.dissipation,
            energy: s.energy,
        }
    }
    fn docs() -> &'static [KeyDoc] {
        KEYS
    }
}

/// Below this fraction of the Coulomb cap the normal component of ξ is not rotated out
/// (LAMMPS's `EPSILON`).
const ROTATION_THRESHOLD: f64 = 1e-10;

/// What the spring did in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringStep {
    /// Tangential force on the particle, N.
    pub force: [f64; 3],
    /// Power dissipated over the step, W: by the damping, c_t |v_t|², and by the
    /// sliding, the spring energy the cap removed over dt (the spring's own energy is
    /// stored, not dissipated: ξ is the integrated displacement).
    pub dissipation: f64,
    /// Energy k_t |ξ|²/2 stored in the spring after the step, J.
    pub energy: f64,
}

/// One step of the spring of stiffness `k_t` (N/m), damping `c_t` (kg/s) and Coulomb cap
/// `cap` = μ|F_n| (N), for unit normal `n` (partner to particle), slip velocity `v_t`
/// (m/s) and step `dt` (s); `xi` holds the displacement, m, and is updated.
#[inline(always)]
pub fn step(
    k_t: f64,
    c_t: f64,
    cap: f64,
    n: [f64; 3],
    v_t: [f64; 3],
    dt: f64,
    xi: &mut [f64; 3],
) -> SpringStep {
    let mut x = *xi;
    let length2 = dot(x, x);
    let along = dot(x, n);
    if along.abs() * k_t > ROTATION_THRESHOLD * cap {
        for d in 0..3 {
            x[d] -= along * n[d];
        }
        let projected = dot(x, x).sqrt();
        let scale = if projected > 0.0 {
            length2.sqrt() / projected
        } else {
            0.0
        };
        for v in &mut x {
            *v *= scale;
        }
    }
    for d in 0..3 {
        x[d] += v_t[d] * dt;
    }
    let damping = [-c_t * v_t[0], -c_t * v_t[1], -c_t * v_t[2]];
    let mut force = [
        -k_t * x[0] + damping[0],
        -k_t * x[1] + damping[1],
        -k_t * x[2] + damping[2],
    ];
    let force2 = dot(force, force);
    let mut slid = 0.0;
    if force2 > cap * cap {
        let trial2 = dot(x, x);
        if trial2 != 0.0 {
            let scale = cap / force2.sqrt();
            for d in 0..3 {
                force[d] *= scale;
            }
            // A Hertz contact at zero overlap has k_t = 0: no spring holds any force
            // (dividing by k_t would put NaN into ξ and the whole run).
            if k_t > 0.0 {
                for d in 0..3 {
                    x[d] = (damping[d] - force[d]) / k_t;
                }
            } else {
                x = [0.0; 3];
            }
            slid = 0.5 * k_t * (trial2 - dot(x, x));
        } else {
            force = [0.0; 3];
        }
    }
    *xi = x;
    let energy = 0.5 * k_t * dot(x, x);
    SpringStep {
        force,
        dissipation: -dot(damping, v_t) + slid / dt,
        energy,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn neg(a: [f64; 3]) -> [f64; 3] {
        [-a[0], -a[1], -a[2]]
    }

    proptest! {
        /// Seen from the other end (ξ, n, v_t negated), the step gives exactly the negated
        /// force and displacement and the same energy and dissipation, in both regimes.
        #[test]
        fn the_two_ends_stay_exact_negations(
            xi in prop::array::uniform3(-1e-4f64..1e-4),
            n in prop::array::uniform3(-1.0f64..1.0),
            v in prop::array::uniform3(-0.5f64..0.5),
            k_t in 1.0f64..1e5,
            c_t in 0.0f64..1e-2,
            cap in 0.0f64..5.0,
        ) {
            let len = dot(n, n).sqrt();
            prop_assume!(len > 1e-3);
            let n = [n[0] / len, n[1] / len, n[2] / len];
            let dt = 1e-5;
            let (mut a, mut b) = (xi, neg(xi));
            let fa = step(k_t, c_t, cap, n, v, dt, &mut a);
            let fb = step(k_t, c_t, cap, neg(n), neg(v), dt, &mut b);
            prop_assert_eq!(fb.force, neg(fa.force));
            prop_assert_eq!(b, neg(a));
            prop_assert_eq!(fb.energy.to_bits(), fa.energy.to_bits());
            prop_assert_eq!(fb.dissipation.to_bits(), fa.dissipation.to_bits());
            // Never above the cap.
            prop_assert!(dot(fa.force, fa.force).sqrt() <= cap * (1.0 + 1e-12) + 1e-300);
        }
    }

    /// Pins a defect: a Hertz contact at exactly zero overlap (a sphere whose distance to
    /// the circular wall rounds to its reach) has k_t = 0 and no cap, and the damping
    /// slid it: ξ = (F_damp − F_t)/k_t was 0/0, and the NaN stopped the run at step 1.
    #[test]
    fn a_spring_without_stiffness_holds_nothing_and_stays_finite() {
        let mut xi = [1e-6, 0.0, 0.0];
        let s = step(
            0.0,
            1e-3,
            0.0,
            [0.0, 0.0, 1.0],
            [0.1, 0.0, 0.0],
            1e-5,
            &mut xi,
        );
        assert_eq!(xi, [0.0; 3]);
        assert_eq!(s.force, [0.0; 3]);
        assert!(s.energy == 0.0 && s.dissipation.is_finite(), "{s:?}");
    }

    #[test]
    fn sticks_below_the_cap_and_slides_at_it() {
        let n = [0.0, 0.0, 1.0];
        let (k_t, dt) = (1000.0, 1e-4);
        // Sticking: ξ = v dt, F = −k_t ξ exactly (no damping).
        let mut xi = [0.0; 3];
        let s = step(k_t, 0.0, 10.0, n, [0.1, 0.0, 0.0], dt, &mut xi);
        assert_eq!(xi, [0.1 * dt, 0.0, 0.0]);
        assert_eq!(s.force, [-k_t * 0.1 * dt, 0.0, 0.0]);
        assert!(s.dissipation.abs() < 1e-12, "{}", s.dissipation);
        // Sliding: the force sits on the cap and ξ holds exactly that force.
        let mut xi = [0.0; 3];
        let s = step(k_t, 0.0, 1e-3, n, [0.1, 0.0, 0.0], dt, &mut xi);
        assert!((s.force[0] + 1e-3).abs() < 1e-15);
        assert!((-k_t * xi[0] - s.force[0]).abs() < 1e-15);
        assert!(s.dissipation > 0.0);
        // A displacement out of the tangent plane is rotated into it, keeping its length.
        let mut xi = [3e-6, 0.0, 4e-6];
        step(k_t, 0.0, 10.0, n, [0.0; 3], dt, &mut xi);
        assert!(
            xi[2].abs() < 1e-20 && (xi[0] - 5e-6).abs() < 1e-18,
            "{xi:?}"
        );
    }
}
