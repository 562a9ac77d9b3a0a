//! A resolved contact law between a particle and a partner (another particle or a wall):
//! the coefficients the force loop reads, and the impact they give.

use super::tangential::TangentialCoefficients;
use super::{Damping, Elastic, Rolling, RollingLaw, Tangential, TangentialLaw};
use serde::{Deserialize, Serialize};

/// Resolved contact law between a particle and a partner (another particle or a wall).
///
/// Archives store it in the flat layout of [`FlatLaw`] (what this struct was before
/// its parts owned their coefficients), and read that layout back: serde goes through
/// it, so every archive written before or since keeps resuming to the same bits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "FlatLaw", into = "FlatLaw")]
pub struct ContactLaw {
    /// Effective mass of the contact, kg (m/2 for a pair, m for a wall).
    pub effective_mass: f64,
    /// Normal spring k_n, N/m.
    pub stiffness: f64,
    /// Normal damping γ_n, 1/s.
    pub damping: f64,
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
    /// The tangential part and its coefficients.
    pub tangential: TangentialLaw,
    /// The rolling-resistance part and its coefficient.
    pub rolling: RollingLaw,
}

/// The archive layout of a [`ContactLaw`] (`scene_json`), field for field what the
/// struct was while it was flat: a field's meaning depends on the part.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FlatLaw {
    pub effective_mass: f64,
    pub stiffness: f64,
    pub damping: f64,
    /// Coulomb coefficient μ (0 when the tangential force is off).
    pub friction: f64,
    /// Tangential viscous coefficient γ_t, 1/s (0 when off).
    pub tangential_damping: f64,
    pub omega0: f64,
    pub contact_time: f64,
    pub restitution: f64,
    pub elastic: Elastic,
    pub damping_model: Damping,
    pub hertz_stiffness: f64,
    pub hertz_damping: f64,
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

impl From<FlatLaw> for ContactLaw {
    fn from(f: FlatLaw) -> Self {
        ContactLaw {
            effective_mass: f.effective_mass,
            stiffness: f.stiffness,
            damping: f.damping,
            omega0: f.omega0,
            contact_time: f.contact_time,
            restitution: f.restitution,
            elastic: f.elastic,
            damping_model: f.damping_model,
            hertz_stiffness: f.hertz_stiffness,
            hertz_damping: f.hertz_damping,
            calibration_speed: f.calibration_speed,
            tangential: TangentialLaw::of(TangentialCoefficients {
                friction: f.friction,
                damping: f.tangential_damping,
                stiffness_ratio: f.tangential_stiffness,
            }),
            rolling: f.rolling.of_coefficient(f.rolling_coefficient),
        }
    }
}

impl From<ContactLaw> for FlatLaw {
    fn from(l: ContactLaw) -> Self {
        let t = l.tangential.coefficients();
        FlatLaw {
            effective_mass: l.effective_mass,
            stiffness: l.stiffness,
            damping: l.damping,
            friction: t.friction,
            tangential_damping: t.damping,
            omega0: l.omega0,
            contact_time: l.contact_time,
            restitution: l.restitution,
            elastic: l.elastic,
            damping_model: l.damping_model,
            hertz_stiffness: l.hertz_stiffness,
            hertz_damping: l.hertz_damping,
            calibration_speed: l.calibration_speed,
            rolling: l.rolling.part(),
            rolling_coefficient: l.rolling.coefficient(),
            tangential_stiffness: t.stiffness_ratio,
        }
    }
}

impl TangentialLaw {
    /// The tangential law of resolved coefficients `c`. The flat layout names no
    /// tangential part, so the coefficients say which: a spring ratio makes the spring,
    /// any other non-zero coefficient the Coulomb-viscous force, none no tangential
    /// force. The scene resolves its laws through this too, so a law and its archived
    /// form are always the same (a Coulomb-viscous force with μ = γ_t = 0 is no force).
    pub fn of(c: TangentialCoefficients) -> Self {
        let part = if c.stiffness_ratio != 0.0 {
            Tangential::Spring
        } else if c.friction != 0.0 || c.damping != 0.0 {
            Tangential::CoulombViscous
        } else {
            Tangential::None
        };
        part.law(c)
    }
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

    /// Coulomb coefficient μ (0 without a tangential force).
    pub fn friction(&self) -> f64 {
        self.tangential.coefficients().friction
    }

    /// Tangential viscous coefficient γ_t, 1/s (0 without a tangential force).
    pub fn tangential_damping(&self) -> f64 {
        self.tangential.coefficients().damping
    }

    /// The tangential spring's k_t over dF_n/dδ (0 without a spring).
    pub fn tangential_stiffness(&self) -> f64 {
        self.tangential.coefficients().stiffness_ratio
    }

    /// Sets the tangential coefficients (see [`TangentialLaw::of`]).
    pub fn set_tangential(&mut self, c: TangentialCoefficients) {
        self.tangential = TangentialLaw::of(c);
    }

    /// Whether this contact exerts any tangential force: a Coulomb cap, and a viscous
    /// coefficient or a spring.
    pub fn has_tangential(&self) -> bool {
        self.tangential.acts()
    }

    /// This contact's tangential part in the force loop ([`Tangential::None`] when its
    /// part never acts).
    pub fn tangential_part(&self) -> Tangential {
        if self.has_tangential() {
            self.tangential.part()
        } else {
            Tangential::None
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::Scene;

    /// A law and its archived (flat) form are the same law, also for a Coulomb-viscous
    /// force whose coefficients are all zero, which the flat layout cannot tell from no
    /// tangential force: the scene resolves it to none, as the archive reads it back.
    #[test]
    fn a_law_reads_back_from_its_archive_layout_as_itself() {
        for contact in [
            "tangential = \"coulomb_viscous\"\nfriction = 0.0\ntangential_damping = 0.0\n",
            "tangential = \"coulomb_viscous\"\nfriction = 0.0\n",
            "tangential = \"spring\"\nfriction = 0.0\n",
            "tangential = \"none\"\n",
        ] {
            let s = Scene::from_toml(
                &format!("[particles]\ncount = 20\n[container]\npacking_fraction = 0.5\n[protocol]\ngamma = 2.0\nduration = 0.1\n[contact]\n{contact}"),
                "flat",
            )
            .unwrap();
            let json = serde_json::to_string(&s).unwrap();
            let back: Scene = serde_json::from_str(&json).unwrap();
            assert!(back == s, "{contact}");
            assert!(!s.pair.has_tangential(), "{contact}");
        }
    }
}
