//! The tangential part of a contact law: what a part declares (whether it needs spins
//! and per-contact history, and its force in the composite kernel), and the two
//! history-free parts. The Cundall–Strack spring is `spring.rs`. All are registered in
//! `registry.rs`; the monomorphized kernels take the history-free ones through
//! [`TangentialForce`].

use super::{ContactGeometry, ContactLaw, NoCoefficients, PartsLaw, dot};
use crate::defaults::{DEFAULTS as D, DocDefault::*, KeyDoc, key};

/// The keys of a tangential force with a Coulomb cap (the spring takes them too).
pub const COULOMB_KEYS: &[KeyDoc] = &[
    key!(
        "contact.friction",
        "",
        Number(D.friction),
        "≥ 0",
        "Coulomb coefficient μ"
    ),
    key!(
        "contact.tangential_damping",
        "1/s",
        Text("damping/2"),
        "≥ 0",
        "tangential viscous coefficient γ_t"
    ),
];

/// A tangential law's coefficients as the scene resolves them and an archive stores
/// them (each part keeps those it uses; the others are 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentialCoefficients {
    /// Coulomb coefficient μ.
    pub friction: f64,
    /// Viscous coefficient γ_t, 1/s.
    pub damping: f64,
    /// The spring's k_t over the normal part's tangent stiffness dF_n/dδ.
    pub stiffness_ratio: f64,
}

impl TangentialCoefficients {
    /// No tangential force.
    pub const ZERO: Self = TangentialCoefficients {
        friction: 0.0,
        damping: 0.0,
        stiffness_ratio: 0.0,
    };
}

/// A Coulomb-capped tangential force's coefficients (the Coulomb-viscous part's law).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coulomb {
    /// μ.
    pub friction: f64,
    /// γ_t, 1/s.
    pub damping: f64,
}

impl Coulomb {
    /// Whether a force with these coefficients and spring ratio `ratio` ever acts: a
    /// Coulomb cap, and a viscous coefficient or a spring.
    pub fn acts(&self, ratio: f64) -> bool {
        self.friction > 0.0 && (self.damping > 0.0 || ratio > 0.0)
    }

    /// μ and γ_t as `simulate check` states them at the end of a law's line.
    pub fn describe(&self) -> String {
        format!(
            "   μ = {:.4}   γ_t = {:.4} 1/s",
            self.friction, self.damping
        )
    }
}

/// A tangential part as the composite kernel runs it.
pub trait TangentialPart {
    /// Spelling in `contact.tangential`.
    const NAME: &'static str;
    /// Its coefficients in a resolved law.
    type Law: Copy + std::fmt::Debug + PartialEq;
    /// Its law of the resolved coefficients `c` (it keeps those it uses).
    fn law(c: TangentialCoefficients) -> Self::Law;
    /// Its coefficients as an archive stores them (0 for those it does not use).
    fn coefficients(l: &Self::Law) -> TangentialCoefficients;
    /// Whether a contact with this law exerts a tangential force at all.
    fn acts(l: &Self::Law) -> bool;
    /// The end of the law's line in `simulate check` (`contact` is the whole law, whose
    /// elastic part states a spring's k_t).
    fn describe(l: &Self::Law, contact: &ContactLaw) -> String;
    /// Whether it exerts a force at all (and so needs spins).
    fn spins() -> bool;
    /// Whether it keeps per-contact history (the engine then stores a vector per
    /// contact).
    fn history() -> bool;
    /// Its force on the particle for normal force `f_n` (N), normal tangent stiffness
    /// `stiffness` (dF_n/dδ, N/m) and slip velocity `v_t` (m/s); `history` is the
    /// contact's stored vector, updated by a part with history.
    fn step(
        law: &PartsLaw,
        f_n: f64,
        stiffness: f64,
        g: &ContactGeometry,
        v_t: [f64; 3],
        history: &mut [f64; 3],
    ) -> TangentialStep;
    /// Its rows of the key table (`docs/scene.md`).
    fn docs() -> &'static [KeyDoc];
}

/// What a tangential part did in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentialStep {
    /// Tangential force on the particle, N.
    pub force: [f64; 3],
    /// Power it dissipated, W.
    pub dissipation: f64,
    /// Elastic energy it stores, J.
    pub energy: f64,
}

/// A history-free tangential part, as the monomorphized kernels take it. `SPINS` says
/// whether the part needs particle spins at all.
pub trait TangentialForce: Send + Sync + 'static {
    const SPINS: bool;
    /// Tangential force for contact-point slip velocity `v_t`, normal force magnitude
    /// `f_n`, viscous coefficient `c_t = γ_t m_eff` and Coulomb coefficient `mu`.
    fn force(c_t: f64, mu: f64, f_n: f64, v_t: [f64; 3]) -> [f64; 3];
}

/// No tangential force: no spins, no torques.
pub struct NoTangential;
impl TangentialForce for NoTangential {
    const SPINS: bool = false;
    #[inline(always)]
    fn force(_: f64, _: f64, _: f64, _: [f64; 3]) -> [f64; 3] {
        [0.0; 3]
    }
}
impl TangentialPart for NoTangential {
    const NAME: &'static str = "none";
    type Law = NoCoefficients;
    fn law(_: TangentialCoefficients) -> NoCoefficients {
        NoCoefficients
    }
    fn coefficients(_: &NoCoefficients) -> TangentialCoefficients {
        TangentialCoefficients::ZERO
    }
    fn acts(_: &NoCoefficients) -> bool {
        false
    }
    fn describe(_: &NoCoefficients, _: &ContactLaw) -> String {
        Coulomb {
            friction: 0.0,
            damping: 0.0,
        }
        .describe()
    }
    fn spins() -> bool {
        false
    }
    fn history() -> bool {
        false
    }
    #[inline(always)]
    fn step(
        _: &PartsLaw,
        _: f64,
        _: f64,
        _: &ContactGeometry,
        _: [f64; 3],
        _: &mut [f64; 3],
    ) -> TangentialStep {
        TangentialStep {
            force: [0.0; 3],
            dissipation: 0.0,
            energy: 0.0,
        }
    }
    fn docs() -> &'static [KeyDoc] {
        &[]
    }
}

/// History-free Coulomb-capped viscous friction:
/// F_t = −min(γ_t m_eff |v_t|, μ |F_n|) v_t/|v_t|.
pub struct CoulombViscous;
impl TangentialForce for CoulombViscous {
    const SPINS: bool = true;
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
impl TangentialPart for CoulombViscous {
    const NAME: &'static str = "coulomb_viscous";
    type Law = Coulomb;
    fn law(c: TangentialCoefficients) -> Coulomb {
        Coulomb {
            friction: c.friction,
            damping: c.damping,
        }
    }
    fn coefficients(l: &Coulomb) -> TangentialCoefficients {
        TangentialCoefficients {
            friction: l.friction,
            damping: l.damping,
            stiffness_ratio: 0.0,
        }
    }
    fn acts(l: &Coulomb) -> bool {
        l.acts(0.0)
    }
    fn describe(l: &Coulomb, _: &ContactLaw) -> String {
        l.describe()
    }
    fn spins() -> bool {
        true
    }
    fn history() -> bool {
        false
    }
    #[inline(always)]
    fn step(
        law: &PartsLaw,
        f_n: f64,
        _: f64,
        _: &ContactGeometry,
        v_t: [f64; 3],
        _: &mut [f64; 3],
    ) -> TangentialStep {
        let force = <Self as TangentialForce>::force(law.c_t, law.mu, f_n, v_t);
        TangentialStep {
            force,
            // −F_t·v_t, added to the normal part's power (a − b is a + (−b) exactly).
            dissipation: -dot(force, v_t),
            energy: 0.0,
        }
    }
    fn docs() -> &'static [KeyDoc] {
        COULOMB_KEYS
    }
}
