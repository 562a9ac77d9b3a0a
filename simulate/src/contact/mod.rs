//! Contact forces, composed from parts: a normal elastic force, a normal damping, a
//! no-attraction clamp, a tangential force and a rolling resistance, each with a real
//! "none" variant where that makes sense.
//!
//! The host (the engine's force loop) computes the shared geometry once (overlap,
//! normal, relative velocity, spins) and asks a [`ContactModel`] for the force. Pair
//! and wall contacts call the same kernel: a wall is a partner of infinite mass
//! (m_eff = m) and infinite radius (R_eff = R). Each part sees the geometry and the
//! law's coefficients, which carry the effective mass and radius.
//!
//! # Compiled variants
//!
//! The common laws (linear spring with viscous damping, clamped or not, with or without
//! Coulomb-viscous friction) are monomorphized: [`Linear`] compiles to a kernel with
//! exactly the parts the scene uses and no dispatch. Every other combination runs
//! through [`Composite`], which picks its parts per contact at run time from small
//! enums ([`Elastic`], [`Damping`], [`Tangential`], [`Rolling`]), each call an
//! exhaustive `match` that the compiler inlines (no dynamic dispatch). The engine is
//! therefore compiled for 4 linear models and 3 composite ones (without spins, with
//! spins, with spins and per-contact history), on each of the 2 side boundaries: 14
//! variants, however many parts exist. Adding a part adds a match arm, not a type
//! parameter; only a part that needs a new capability of the host (history was one)
//! adds a composite variant.
//!
//! # Adding a part
//!
//! Each part kind has a trait saying what a part declares: [`elastic::ElasticPart`],
//! [`damping::DampingPart`], [`tangential::TangentialPart`], [`rolling::RollingPart`].
//! A damping part, for instance, gives its scene-file `NAME`, its coefficients in a
//! resolved law (`type Law`, held by its variant of [`DampingLaw`]), its force, the
//! elastic parts it pairs with (`partners`: `contact.damping_model` offers it only
//! with them), its calibration with a Hertz spring (`hertz`: the exponent and scaled
//! damping of `hertz.rs`'s impact, and an optional material constant the walls share;
//! `of_coefficient` makes its law of the calibrated coefficient), which fields of the
//! archive layout [`FlatLaw`] hold its coefficients (`of_flat`, `flat`), the keys only
//! it uses (refused with the other parts), and its title and constant in `simulate
//! check`, and its rows of the key table.
//!
//! 1. Write the part in its own file under `contact/` (see `tsuji.rs`): a unit struct
//!    implementing its kind's trait. Declare the file with `mod` below.
//! 2. Add one row to its kind's list in `registry.rs`. The row creates the enum
//!    variant, its scene-file name (the allowed values of `contact.normal`,
//!    `contact.damping_model`, `contact.tangential` and `contact.rolling` come from
//!    [`Elastic::NAMES`], [`Damping::NAMES`], [`Tangential::NAMES`],
//!    [`Rolling::NAMES`]), the variant of the kind's law ([`ElasticLaw`],
//!    [`DampingLaw`], [`TangentialLaw`], [`RollingLaw`]) holding the part's own `Law`
//!    (its coefficients, which [`ContactLaw`] carries), and an arm in every dispatch
//!    method of the kind and of its law: the composite kernel's force, the scene's
//!    resolution and checks, the archive layout, `simulate check`'s lines. These
//!    matches are the only ones on a part, and they are generated.
//! 3. A part with a key of its own also needs the key in [`raw::RawContact`] (the
//!    table as written, unknown keys refused); its rows of the key table are its own
//!    (`docs()`, assembled by `keys.rs`), and the scene-doc test fails until
//!    `docs/scene.md` is regenerated.
//!
//! `example_damping.rs` is such a part, compiled for tests only: its test
//! shows that the scene offers it, calibrates it, the engine runs it and
//! `simulate check` describes it, with no other edit than its file and its row.
//!
//! Both ends of a pair contact evaluate it (each particle sums its own row of a full
//! neighbor list), so a part must be a pure function of the geometry: the geometry
//! seen from the other end is the exact negation, and the force comes out negated.
//!
//! # Per-contact history
//!
//! A part with history (the tangential spring, `spring.rs`) gets a mutable 3-vector per
//! contact besides the geometry. The engine stores it ([`ContactModel::HISTORY`]): one
//! copy at each end of a pair, in the slot of the pair's neighbor-list entry, and one per
//! particle and wall (bottom plate, top plate, side wall). The part's update must be odd
//! in the vectors (ξ, n, v_t), so that the two copies of a pair stay exact negations and
//! the two ends feel exactly opposite forces without either reading the other's copy
//! (which keeps the pass free of shared writes, and its result free of the thread
//! count). The engine zeroes a contact's history when its partners separate, carries it
//! over, keyed by the two particle ids, when the neighbor list is rebuilt or the
//! particles are re-sorted, and puts it in the checkpoint.

pub use law::{ContactLaw, FlatLaw};
pub use registry::{
    Damping, DampingLaw, Elastic, ElasticLaw, Rolling, RollingLaw, Tangential, TangentialLaw,
};
pub use tangential::{CoulombViscous, NoTangential, TangentialCoefficients, TangentialForce};

/// Shortest and longest contact a law may give, s: every key that sets a contact's
/// stiffness (stiffness, hertz_stiffness, young_modulus, contact_time, and for Hertz
/// laws calibration_speed) is refused under its own name when its contact falls
/// outside, before the time step and the drive are sized from it (a stiffness of
/// 1e-300 N/m used to be reported as a bad drive.frequency at a dt of 1.8e146 s).
pub const CONTACT_TIME_RANGE: (f64, f64) = (1e-9, 1.0);

/// The allowed range of a contact time, as messages say it.
pub(crate) const CONTACT_TIME_ALLOWED: &str = "1e-9 s ≤ contact time ≤ 1 s";

/// Whether contact time `t` is out of [`CONTACT_TIME_RANGE`] (NaN, a problem already
/// reported, is not).
pub(crate) fn contact_time_out_of_range(t: f64) -> bool {
    !t.is_nan() && !(CONTACT_TIME_RANGE.0..=CONTACT_TIME_RANGE.1).contains(&t)
}

pub mod damping;
pub mod elastic;
pub mod hertz;
pub mod keys;
mod law;
pub mod linear;
pub mod raw;
mod registry;
pub(crate) mod resolve;
pub mod rolling;
pub mod spring;
pub mod tangential;
pub mod tsuji;
pub mod viscoelastic;
pub mod viscous;

/// The law of a part without coefficients (no tangential force, no rolling resistance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoCoefficients;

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
        let t = l.tangential.coefficients();
        Coefficients {
            k: l.elastic_stiffness(),
            c_n: l.damping_coefficient(),
            c_t: t.damping * l.effective_mass,
            mu: t.friction,
        }
    }
}

/// The shared geometry of one contact, from the particle's side.
#[derive(Debug, Clone, Copy)]
pub struct ContactGeometry {
    /// Overlap δ > 0, m.
    pub overlap: f64,
    /// Unit normal from the partner to the particle.
    pub normal: [f64; 3],
    /// Velocity of the particle's centre minus the partner's (at the contact), m/s.
    pub relative_velocity: [f64; 3],
    /// R_i ω_i + R_j ω_j (the partner's term is zero for a wall), m/s; unused without spins.
    pub spin_sum: [f64; 3],
    /// ω_i − ω_j (ω_i for a wall), rad/s; only filled for models with rolling
    /// resistance ([`ContactModel::ROLLING`]).
    pub spin_difference: [f64; 3],
}

/// What a contact does to the particle.
#[derive(Debug, Clone, Copy, Default)]
pub struct ContactForce {
    /// Force on the particle, N.
    pub force: [f64; 3],
    /// Tangential force on the particle (for the torque −R n × F_t), N.
    pub tangential: [f64; 3],
    /// Rolling-resistance torque on the particle, N m (zero without rolling resistance).
    pub rolling: [f64; 3],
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

/// Slip velocity at the contact point, v − v_n n − (R_i ω_i + R_j ω_j) × n, for normal
/// velocity `v_n` = v·n.
#[inline(always)]
pub fn slip(g: &ContactGeometry, v_n: f64) -> [f64; 3] {
    let (n, v) = (g.normal, g.relative_velocity);
    let w = cross(g.spin_sum, n);
    [
        v[0] - v_n * n[0] - w[0],
        v[1] - v_n * n[1] - w[1],
        v[2] - v_n * n[2] - w[2],
    ]
}

/// The linear spring-dashpot kernel, generic over its clamp and tangential part. An
/// undamped law runs it with c_n = 0: the damping term is then ±0, and k δ ± 0 = k δ
/// exactly, so it gives the same bits as a kernel without damping.
#[inline(always)]
pub fn contact<C: NormalClamp, T: TangentialForce>(
    law: &Coefficients,
    g: &ContactGeometry,
) -> ContactForce {
    let n = g.normal;
    let v = g.relative_velocity;
    let v_n = dot(v, n);
    let elastic = law.k * g.overlap;
    let mut f_n = elastic + -law.c_n * v_n;
    if C::ON && f_n < 0.0 {
        f_n = 0.0;
    }
    // Power of the non-conservative normal part: −(F_n − kδ) v_n ≥ 0 unless clamped.
    let mut dissipation = -(f_n - elastic) * v_n;
    let mut force = [f_n * n[0], f_n * n[1], f_n * n[2]];
    let mut tangential = [0.0; 3];
    if T::SPINS {
        let v_t = slip(g, v_n);
        tangential = T::force(law.c_t, law.mu, f_n, v_t);
        dissipation -= dot(tangential, v_t);
        force[0] += tangential[0];
        force[1] += tangential[1];
        force[2] += tangential[2];
    }
    ContactForce {
        force,
        tangential,
        rolling: [0.0; 3],
        dissipation,
        elastic_energy: 0.5 * elastic * g.overlap,
    }
}

/// How one contact of unequal spheres differs from the one its law was resolved for
/// (two spheres of the reference diameter σ for a pair, one for a wall): its effective
/// mass and radius over the law's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairSize {
    /// m_eff over the law's m_eff.
    pub mass: f64,
    /// R_eff over the law's R_eff.
    pub radius: f64,
}

impl PairSize {
    /// The pair of spheres with diameters `a` and `b` times σ and masses `ma` and `mb`
    /// times the reference mass: m_eff = m₁m₂/(m₁+m₂) against m/2, R_eff = R₁R₂/(R₁+R₂)
    /// against σ/4.
    #[inline(always)]
    pub fn pair(a: f64, ma: f64, b: f64, mb: f64) -> PairSize {
        PairSize {
            mass: 2.0 * ma * mb / (ma + mb),
            radius: 2.0 * a * b / (a + b),
        }
    }

    /// A sphere of diameter `a` times σ and mass `ma` times the reference against a wall
    /// (m_eff = m₁, R_eff = R₁).
    #[inline(always)]
    pub fn wall(a: f64, ma: f64) -> PairSize {
        PairSize {
            mass: ma,
            radius: a,
        }
    }
}

/// A contact law as the engine's force loop sees it: its coefficients, precomputed once
/// per law, and the force of one contact.
pub trait ContactModel: Send + Sync + 'static {
    /// Whether particles carry spins (some part exerts a tangential force).
    const SPINS: bool;
    /// Whether some part keeps per-contact history (the engine then stores a 3-vector
    /// per contact and passes it to [`ContactModel::force`]; otherwise the vector is a
    /// scratch value the model never reads).
    const HISTORY: bool;
    /// Whether the model may exert a rolling-resistance torque (the host then fills
    /// [`ContactGeometry::spin_difference`] and adds [`ContactForce::rolling`]).
    const ROLLING: bool;
    /// The law's coefficients in the form [`ContactModel::force`] uses.
    type Law: Copy + Send + Sync;
    /// The coefficients of `l`; `clamp` is the scene's no-attraction clamp, `dt` the
    /// integration step (s).
    fn law(l: &ContactLaw, clamp: bool, dt: f64) -> Self::Law;
    /// What the contact described by `g` does to the particle; `history` is the
    /// contact's stored vector (see the module doc), updated by parts with history.
    fn force(law: &Self::Law, g: &ContactGeometry, history: &mut [f64; 3]) -> ContactForce;
    /// The coefficients of `law` for a contact of unequal spheres `s` (a polydisperse
    /// layer): each part's coefficient times its size scaling.
    fn sized(law: &Self::Law, s: PairSize) -> Self::Law;
}

/// The common laws, monomorphized: a linear spring with viscous damping, clamp `C`,
/// tangential part `T`.
pub struct Linear<C, T>(std::marker::PhantomData<fn() -> (C, T)>);

impl<C: NormalClamp, T: TangentialForce> ContactModel for Linear<C, T> {
    const SPINS: bool = T::SPINS;
    const HISTORY: bool = false;
    const ROLLING: bool = false;
    type Law = Coefficients;
    fn law(l: &ContactLaw, _: bool, _: f64) -> Coefficients {
        Coefficients::from(l)
    }
    #[inline(always)]
    fn force(law: &Coefficients, g: &ContactGeometry, _: &mut [f64; 3]) -> ContactForce {
        contact::<C, T>(law, g)
    }
    /// k_n and γ_n the same for every pair (LAMMPS `gran/hooke`): c_n = γ_n m_eff and
    /// c_t = γ_t m_eff follow the effective mass.
    #[inline(always)]
    fn sized(law: &Coefficients, s: PairSize) -> Coefficients {
        Coefficients {
            k: law.k,
            c_n: law.c_n * s.mass,
            c_t: law.c_t * s.mass,
            mu: law.mu,
        }
    }
}

/// A law's coefficients for [`Composite`]: which parts, and their coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartsLaw {
    pub elastic: Elastic,
    /// The elastic part's stiffness: k_n (N/m) for linear, k_h (N/m^{3/2}) for Hertz.
    pub k: f64,
    pub damping: Damping,
    /// The damping part's coefficient (see each part).
    pub c_n: f64,
    pub clamp: bool,
    /// This contact's tangential part ([`Tangential::None`] when it has no tangential
    /// force).
    pub tangential: Tangential,
    /// γ_t m_eff, kg/s.
    pub c_t: f64,
    pub mu: f64,
    /// The tangential spring's k_t over the normal tangent stiffness (0 without one).
    pub stiffness_ratio: f64,
    /// Integration step, s (the spring integrates ξ with it).
    pub dt: f64,
    pub rolling: Rolling,
    /// The rolling part's coefficient (see each part).
    pub c_r: f64,
}

impl PartsLaw {
    pub fn new(l: &ContactLaw, clamp: bool, dt: f64) -> Self {
        let c = Coefficients::from(l);
        PartsLaw {
            elastic: l.elastic.part(),
            k: l.elastic_stiffness(),
            damping: l.damping.part(),
            c_n: l.damping_coefficient(),
            clamp,
            tangential: l.tangential_part(),
            c_t: c.c_t,
            mu: c.mu,
            stiffness_ratio: l.tangential_stiffness(),
            dt,
            rolling: l.rolling.part(),
            c_r: l.rolling.coefficient(),
        }
    }
}

/// Whether a [`Composite`] law carries spins, and whether it keeps per-contact history
/// (only a law with spins can: history belongs to a tangential part).
pub trait SpinFlag: Send + Sync + 'static {
    const ON: bool;
    const HISTORY: bool;
}
pub struct WithSpins;
impl SpinFlag for WithSpins {
    const ON: bool = true;
    const HISTORY: bool = false;
}
pub struct NoSpins;
impl SpinFlag for NoSpins {
    const ON: bool = false;
    const HISTORY: bool = false;
}
/// Spins and per-contact history (the tangential spring).
pub struct WithHistory;
impl SpinFlag for WithHistory {
    const ON: bool = true;
    const HISTORY: bool = true;
}

/// Any combination of registered parts, chosen per contact at run time.
pub struct Composite<S>(std::marker::PhantomData<fn() -> S>);

impl<S: SpinFlag> ContactModel for Composite<S> {
    const SPINS: bool = S::ON;
    const HISTORY: bool = S::HISTORY;
    const ROLLING: bool = S::ON;
    type Law = PartsLaw;
    fn law(l: &ContactLaw, clamp: bool, dt: f64) -> PartsLaw {
        PartsLaw::new(l, clamp, dt)
    }
    #[inline(always)]
    fn sized(law: &PartsLaw, s: PairSize) -> PartsLaw {
        let s_k = law.elastic.size_scale(s.radius);
        PartsLaw {
            k: law.k * s_k,
            c_n: law.c_n * law.damping.size_scale(s.mass, s_k),
            c_t: law.c_t * s.mass,
            c_r: law.c_r * law.rolling.size_scale(s.mass, s.radius),
            ..*law
        }
    }
    #[inline(always)]
    fn force(law: &PartsLaw, g: &ContactGeometry, history: &mut [f64; 3]) -> ContactForce {
        let n = g.normal;
        let v = g.relative_velocity;
        let v_n = dot(v, n);
        let (elastic, mut energy, stiffness) = law.elastic.force(law.k, g);
        let mut f_n = elastic + law.damping.force(law.c_n, g, v_n);
        if law.clamp && f_n < 0.0 {
            f_n = 0.0;
        }
        let mut dissipation = -(f_n - elastic) * v_n;
        let mut force = [f_n * n[0], f_n * n[1], f_n * n[2]];
        let mut tangential = [0.0; 3];
        // Without spins (`NoSpins`) no law has a tangential part; without history
        // (`WithSpins`) none has one with history (`engine::build` picks the variant).
        if S::ON && law.tangential.spins() {
            debug_assert!(S::HISTORY || !law.tangential.history());
            let v_t = slip(g, v_n);
            let step = law.tangential.step(law, f_n, stiffness, g, v_t, history);
            tangential = step.force;
            dissipation += step.dissipation;
            energy += step.energy;
            for d in 0..3 {
                force[d] += tangential[d];
            }
        }
        let mut rolling = [0.0; 3];
        if S::ON && law.rolling != Rolling::None {
            let w = g.spin_difference;
            let w_n = dot(w, n);
            let w_roll = [w[0] - w_n * n[0], w[1] - w_n * n[1], w[2] - w_n * n[2]];
            rolling = law.rolling.torque(law.c_r, f_n, w_roll);
            // Power of the torque on the particle against the relative rolling; the
            // partner's end adds its equal share.
            dissipation -= dot(rolling, w_roll);
        }
        ContactForce {
            force,
            tangential,
            rolling,
            dissipation,
            elastic_energy: energy,
        }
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
