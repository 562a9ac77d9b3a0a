//! The normal damping part of a contact law: what a part declares (its force, its own
//! coefficient in a resolved law, the elastic parts it pairs with, its calibration, its
//! archive fields, its keys and its lines in `simulate check`). The parts are
//! `viscous.rs`, `tsuji.rs` and `viscoelastic.rs`, registered in `registry.rs`, which
//! makes [`DampingLaw`](super::DampingLaw), one variant per part holding its `Law`.

use super::raw::RawContact;
use super::{ContactGeometry, ContactLaw, Elastic, FlatLaw};
use crate::defaults::KeyDoc;

/// A normal damping part: the non-conservative force along n.
pub trait DampingPart {
    /// Spelling in `contact.damping_model`.
    const NAME: &'static str;
    /// Its coefficients in a resolved law.
    type Law: Copy + std::fmt::Debug + PartialEq;
    /// Damping force along n for coefficient `c` (in the part's unit) and normal
    /// velocity `v_n` (m/s, > 0 when separating).
    fn force(c: f64, g: &ContactGeometry, v_n: f64) -> f64;
    /// The elastic parts this damping may go with (`contact.damping_model` offers it
    /// only with these; an elastic part's default damping is the first registered one
    /// that names it).
    fn partners() -> &'static [Elastic];
    /// The normal law it makes with its partner, as `simulate check` titles it.
    fn title() -> &'static str;
    /// The coefficient [`DampingPart::force`] takes, for a contact of effective mass
    /// `m_eff` (kg).
    fn coefficient(l: &Self::Law, m_eff: f64) -> f64;
    /// The factor on that coefficient for a pair of unequal spheres whose effective mass
    /// is `s_m` times the law's and whose elastic stiffness is `s_k` times the law's
    /// (the elastic part's [`size_scale`](super::elastic::ElasticPart::size_scale)):
    /// how the part scales with size at fixed material constants.
    fn size_scale(s_m: f64, s_k: f64) -> f64;
    /// Its law of force coefficient `c` for effective mass `m_eff` (what its Hertz
    /// calibration, [`HertzDamping::coefficient`], gives).
    fn of_coefficient(c: f64, m_eff: f64) -> Self::Law;
    /// The damping γ_n (1/s) of the linear spring-dashpot with the same calibrated
    /// impact, −2 ln e/t_c for restitution `e` and contact time `t_c` (s).
    fn equivalent_damping(_: &Self::Law, t_c: f64, e: f64) -> f64 {
        -2.0 * e.ln() / t_c
    }
    /// Its calibration with a Hertz spring (`None` for a part that only goes with the
    /// linear spring, whose calibration is in `linear.rs`).
    fn hertz() -> Option<HertzDamping>;
    /// The symbol and value of its material constant in the law `contact`, as
    /// `simulate check` states it.
    fn describe(l: &Self::Law, contact: &ContactLaw) -> (&'static str, f64);
    /// Its law read from an archive's flat layout ([`FlatLaw`]), whose `damping` is the
    /// equivalent damping.
    fn of_flat(f: &FlatLaw) -> Self::Law;
    /// `f` with this part's own fields of the flat layout written (besides the
    /// equivalent damping, which [`FlatLaw`]'s conversion writes for every part).
    fn flat(l: &Self::Law, f: FlatLaw) -> FlatLaw;
    /// The keys only this part uses, with their values in `ct`: another part refuses
    /// them.
    fn keys(ct: &RawContact) -> Vec<(&'static str, Option<f64>)>;
    /// Its rows of the key table (`docs/scene.md`).
    fn docs() -> &'static [KeyDoc];
    /// Its entry in the meaning of `contact.damping_model`.
    fn summary() -> &'static str;
}

/// The law of a damping part whose force coefficient is its only coefficient (the
/// Hertz dampings): c in the part's force, in the part's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampingCoefficient {
    pub c: f64,
}

impl DampingCoefficient {
    /// Read from the flat layout, which keeps c in `hertz_damping`.
    pub fn of_flat(f: &FlatLaw) -> Self {
        DampingCoefficient { c: f.hertz_damping }
    }

    /// Written into the flat layout's `hertz_damping`.
    pub fn flat(&self, f: FlatLaw) -> FlatLaw {
        FlatLaw {
            hertz_damping: self.c,
            ..f
        }
    }
}

/// How a damping part is calibrated with a Hertz spring. An impact of speed v scales
/// (`hertz.rs`) to x'' = −x^{3/2} − d x^p x': the part gives p and the relation between
/// its coefficient c and the scaled damping d.
#[derive(Clone, Copy)]
pub struct HertzDamping {
    /// The exponent p.
    pub exponent: f64,
    /// The scaled damping d of coefficient `c` for effective mass `m` (kg), Hertz
    /// stiffness `k_h` (N/m^{3/2}) and impact speed `v` (m/s).
    pub scaled: fn(c: f64, m: f64, k_h: f64, v: f64) -> f64,
    /// The coefficient c of scaled damping `d` (the inverse of `scaled`).
    pub coefficient: fn(d: f64, m: f64, k_h: f64, v: f64) -> f64,
    /// A material constant the scene may give instead of a restitution, and which the
    /// walls then share with the pair. Without one, the walls keep the pair's
    /// restitution at the calibration speed.
    pub constant: Option<MaterialConstant>,
}

/// A damping part's material constant (see [`HertzDamping::constant`]).
#[derive(Clone, Copy)]
pub struct MaterialConstant {
    /// Its key, e.g. `contact.viscoelastic_constant`.
    pub key: &'static str,
    /// Its symbol in messages.
    pub symbol: &'static str,
    /// Its value in the scene.
    pub value: fn(&RawContact) -> Option<f64>,
    /// Its allowed range, and the range's description.
    pub allowed: (fn(f64) -> bool, &'static str),
    /// The scaled damping d of constant `a` for `m`, `k_h` and `v` as in
    /// [`HertzDamping::scaled`].
    pub scaled: fn(a: f64, m: f64, k_h: f64, v: f64) -> f64,
    /// The constant of coefficient `c` with Hertz stiffness `k_h`.
    pub of_coefficient: fn(c: f64, k_h: f64) -> f64,
}

/// Adding a damping part, as a test: this part is one file (`example_damping.rs`,
/// compiled for tests only) and one row of `registry.rs`; the test shows the scene
/// offers it, resolves and calibrates it, runs it and describes it.
#[cfg(test)]
#[path = "example_damping.rs"]
pub(crate) mod example;
