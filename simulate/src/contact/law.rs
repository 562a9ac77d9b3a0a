//! A resolved contact law between a particle and a partner (another particle or a wall):
//! the coefficients the force loop reads, and the impact they give.

use super::{Damping, Elastic, Rolling, Tangential};
use serde::{Deserialize, Serialize};

/// Resolved contact law between a particle and a partner (another particle or a wall).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// Effective mass of the contact, kg (m/2 for a pair, m for a wall).
    pub effective_mass: f64,
    /// Normal spring k_n, N/m.
    pub stiffness: f64,
    /// Normal damping γ_n, 1/s.
    pub damping: f64,
    /// Coulomb coefficient μ (0 when the tangential force is off).
    pub friction: f64,
    /// Tangential viscous coefficient γ_t, 1/s (0 when off).
    pub tangential_damping: f64,
    /// Undamped angular frequency ω₀ = √(k_n/m_eff), rad/s.
    pub omega0: f64,
    /// Contact duration t_c = π/ω_d, s.
    pub contact_time: f64,
    /// Normal restitution e = exp(−γ_n t_c/2) of an unclamped linear contact.
    pub restitution: f64,
    /// Normal elastic part. With Hertz, `stiffness` is the secant stiffness F/δ at the
    /// deepest overlap, `damping` the linear γ_n = −2 ln e/t_c, and `contact_time`,
    /// `restitution` hold, all at the calibration speed.
    pub elastic: Elastic,
    pub damping_model: Damping,
    /// Hertz k_h = (4/3) E* √R_eff, N/m^{3/2} (0 for a linear law).
    pub hertz_stiffness: f64,
    /// Coefficient of a Tsuji (α √(m_eff k_h)) or viscoelastic ((3/2) A k_h) damping
    /// (0 for a viscous one).
    pub hertz_damping: f64,
    /// Impact speed at which `contact_time` and `restitution` hold, m/s (any for a
    /// linear law, whose impacts do not depend on speed).
    pub calibration_speed: f64,
    /// Rolling-resistance part and its coefficient: μ_r R_eff (m) for a constant
    /// torque, γ_r m_eff R_eff² (kg m²/s) for a viscous one, 0 for none.
    pub rolling: Rolling,
    pub rolling_coefficient: f64,
    /// Tangential spring: k_t over the normal part's tangent stiffness dF_n/dδ (0 without
    /// a spring; absent from archives written before the spring existed).
    #[serde(default)]
    pub tangential_stiffness: f64,
}

impl ContactLaw {
    /// The elastic part's stiffness: k_n (N/m) for linear, k_h (N/m^{3/2}) for Hertz.
    pub fn elastic_stiffness(&self) -> f64 {
        self.elastic.stiffness(self)
    }

    /// The damping part's coefficient: γ_n m_eff (kg/s) for viscous damping.
    pub fn damping_coefficient(&self) -> f64 {
        self.damping_model.coefficient(self)
    }

    /// Restitution and duration (s) of an isolated unclamped collision at relative
    /// normal speed `v` (m/s); `None` if it sticks.
    pub fn impact(&self, v: f64) -> Option<(f64, f64)> {
        self.elastic.impact(self, v)
    }

    /// Whether this contact exerts any tangential force: a Coulomb cap, and a viscous
    /// coefficient or a spring.
    pub fn has_tangential(&self) -> bool {
        self.friction > 0.0 && (self.tangential_damping > 0.0 || self.tangential_stiffness > 0.0)
    }

    /// This contact's tangential part.
    pub fn tangential_part(&self) -> Tangential {
        if !self.has_tangential() {
            Tangential::None
        } else if self.tangential_stiffness > 0.0 {
            Tangential::Spring
        } else {
            Tangential::CoulombViscous
        }
    }
}
