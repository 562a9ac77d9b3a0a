//! Contact forces, composed from parts: normal elastic (always), normal damping, a
//! no-attraction clamp and a tangential force, each with a real "none" variant.
//!
//! The host computes the shared geometry once (overlap, normal, relative velocity) and
//! calls [`contact`], which is generic over the parts, so a frictionless, undamped scene
//! compiles to a kernel with no damping or friction code in it. Pair and wall contacts
//! call the same kernel: a wall is a partner of infinite mass (m_eff = m).

use crate::scene::ContactLaw;

/// Normal damping part.
pub trait NormalDamping: Send + Sync + 'static {
    const NAME: &'static str;
    /// Damping force along n for normal velocity `v_n` (m/s) and coefficient
    /// `c_n = γ_n m_eff` (kg/s).
    fn force(c_n: f64, v_n: f64) -> f64;
}

/// No normal damping (γ_n = 0 everywhere).
pub struct NoDamping;
impl NormalDamping for NoDamping {
    const NAME: &'static str = "none";
    #[inline(always)]
    fn force(_: f64, _: f64) -> f64 {
        0.0
    }
}

/// Viscous normal damping, −γ_n m_eff v_n.
pub struct ViscousDamping;
impl NormalDamping for ViscousDamping {
    const NAME: &'static str = "viscous";
    #[inline(always)]
    fn force(c_n: f64, v_n: f64) -> f64 {
        -c_n * v_n
    }
}

/// Whether the normal force is clamped at zero (never pulls).
pub trait NormalClamp: Send + Sync + 'static {
    const ON: bool;
}
pub struct Unclamped;
impl NormalClamp for Unclamped {
    const ON: bool = false;
}
pub struct Clamped;
impl NormalClamp for Clamped {
    const ON: bool = true;
}

/// Tangential part. `SPINS` says whether the part needs particle spins at all.
pub trait TangentialForce: Send + Sync + 'static {
    const SPINS: bool;
    const NAME: &'static str;
    /// Tangential force for contact-point slip velocity `v_t`, normal force magnitude
    /// `f_n`, viscous coefficient `c_t = γ_t m_eff` and Coulomb coefficient `mu`.
    fn force(c_t: f64, mu: f64, f_n: f64, v_t: [f64; 3]) -> [f64; 3];
}

/// No tangential force: no spins, no torques.
pub struct NoTangential;
impl TangentialForce for NoTangential {
    const SPINS: bool = false;
    const NAME: &'static str = "none";
    #[inline(always)]
    fn force(_: f64, _: f64, _: f64, _: [f64; 3]) -> [f64; 3] {
        [0.0; 3]
    }
}

/// History-free Coulomb-capped viscous friction:
/// F_t = −min(γ_t m_eff |v_t|, μ |F_n|) v_t/|v_t|.
pub struct CoulombViscous;
impl TangentialForce for CoulombViscous {
    const SPINS: bool = true;
    const NAME: &'static str = "coulomb_viscous";
    #[inline(always)]
    fn force(c_t: f64, mu: f64, f_n: f64, v_t: [f64; 3]) -> [f64; 3] {
        let speed2 = dot(v_t, v_t);
        let cap = mu * f_n.abs();
        // Viscous while γ_t m_eff |v_t| ≤ μ |F_n| (compared squared: no root or
        // division on this, the common, path).
        if c_t * c_t * speed2 <= cap * cap {
            return [-c_t * v_t[0], -c_t * v_t[1], -c_t * v_t[2]];
        }
        let s = -cap / speed2.sqrt();
        [s * v_t[0], s * v_t[1], s * v_t[2]]
    }
}

/// A contact law's coefficients in the form the kernel uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// k_n, N/m.
    pub k: f64,
    /// γ_n m_eff, kg/s.
    pub c_n: f64,
    /// γ_t m_eff, kg/s.
    pub c_t: f64,
    /// μ.
    pub mu: f64,
}

impl From<&ContactLaw> for Coefficients {
    fn from(l: &ContactLaw) -> Self {
        Coefficients {
            k: l.stiffness,
            c_n: l.damping * l.effective_mass,
            c_t: l.tangential_damping * l.effective_mass,
            mu: l.friction,
        }
    }
}

/// The shared geometry of one contact, from the particle's side.
#[derive(Debug, Clone, Copy)]
pub struct Geometry {
    /// Overlap δ > 0, m.
    pub overlap: f64,
    /// Unit normal from the partner to the particle.
    pub normal: [f64; 3],
    /// Velocity of the particle's centre minus the partner's (at the contact), m/s.
    pub relative_velocity: [f64; 3],
    /// R_i ω_i + R_j ω_j (the partner's term is zero for a wall), m/s; unused without spins.
    pub spin_sum: [f64; 3],
}

/// What a contact does to the particle.
#[derive(Debug, Clone, Copy, Default)]
pub struct ContactForce {
    /// Force on the particle, N.
    pub force: [f64; 3],
    /// Tangential force on the particle (for the torque −R n × F_t), N.
    pub tangential: [f64; 3],
    /// Power dissipated by damping and friction in this contact, W.
    pub dissipation: f64,
    /// Elastic energy k δ²/2 stored in the contact, J.
    pub elastic_energy: f64,
}

#[inline(always)]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The contact kernel, generic over its parts.
#[inline(always)]
pub fn contact<D: NormalDamping, C: NormalClamp, T: TangentialForce>(
    law: &Coefficients,
    g: &Geometry,
) -> ContactForce {
    let n = g.normal;
    let v = g.relative_velocity;
    let v_n = dot(v, n);
    let elastic = law.k * g.overlap;
    let mut f_n = elastic + D::force(law.c_n, v_n);
    if C::ON && f_n < 0.0 {
        f_n = 0.0;
    }
    // Power of the non-conservative normal part: −(F_n − kδ) v_n ≥ 0 unless clamped.
    let mut dissipation = -(f_n - elastic) * v_n;
    let mut force = [f_n * n[0], f_n * n[1], f_n * n[2]];
    let mut tangential = [0.0; 3];
    if T::SPINS {
        let w = cross(g.spin_sum, n);
        let v_t = [
            v[0] - v_n * n[0] - w[0],
            v[1] - v_n * n[1] - w[1],
            v[2] - v_n * n[2] - w[2],
        ];
        tangential = T::force(law.c_t, law.mu, f_n, v_t);
        dissipation -= dot(tangential, v_t);
        force[0] += tangential[0];
        force[1] += tangential[1];
        force[2] += tangential[2];
    }
    ContactForce {
        force,
        tangential,
        dissipation,
        elastic_energy: 0.5 * elastic * g.overlap,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The kernel (viscous branch decided on squares, without a root) against the
        /// textbook form F_t = −min(c_t |v_t|, μ |F_n|) v_t/|v_t|: equal to 1e-14
        /// relative in both regimes (a few roundings apart; the regimes meet
        /// continuously, so the branch choice at equality does not matter), and never
        /// above the Coulomb cap.
        #[test]
        fn coulomb_viscous_matches_the_textbook_form(
            v in prop::array::uniform3(-2.0f64..2.0),
            c_t in 0.0f64..1e-2,
            mu in 0.0f64..1.0,
            f_n in -10.0f64..10.0,
        ) {
            let got = CoulombViscous::force(c_t, mu, f_n, v);
            let speed = dot(v, v).sqrt();
            let want = if speed == 0.0 {
                [0.0; 3]
            } else {
                let s = -(c_t * speed).min(mu * f_n.abs()) / speed;
                [s * v[0], s * v[1], s * v[2]]
            };
            let norm = |a: [f64; 3]| dot(a, a).sqrt();
            let diff = norm([got[0] - want[0], got[1] - want[1], got[2] - want[2]]);
            prop_assert!(diff <= 1e-14 * norm(want) + 1e-300, "{got:?} vs {want:?}");
            prop_assert!(norm(got) <= mu * f_n.abs() * (1.0 + 1e-14) + 1e-300);
            // Opposes the slip.
            prop_assert!(dot(got, v) <= 0.0);
        }
    }
}
