//! The normal elastic part of a contact law: what a part declares (its force, its own
//! coefficients in a resolved law, its impacts, its archive fields, its keys and its
//! lines in `simulate check`). The parts are `linear.rs` and `hertz.rs`, registered in
//! `registry.rs`, which makes [`ElasticLaw`](super::ElasticLaw), one variant per part
//! holding its `Law`.

use super::raw::RawContact;
use super::{ContactGeometry, ContactLaw, FlatLaw};
use crate::defaults::KeyDoc;

/// A normal elastic part: the force along n at overlap δ, the energy stored, and the
/// tangent stiffness.
pub trait ElasticPart {
    /// Spelling in `contact.normal`.
    const NAME: &'static str;
    /// Its coefficients in a resolved law.
    type Law: Copy + std::fmt::Debug + PartialEq;
    /// Elastic force (N), stored energy (J) and tangent stiffness dF/dδ (N/m, what the
    /// tangential spring's stiffness ratio multiplies) for stiffness `k` (in the part's
    /// unit).
    fn force(k: f64, g: &ContactGeometry) -> (f64, f64, f64);
    /// The stiffness [`ElasticPart::force`] takes.
    fn stiffness(l: &Self::Law) -> f64;
    /// The factor on that stiffness for a pair of unequal spheres whose effective radius
    /// R_eff is `s_r` times the law's (the same material): how the part scales with size.
    fn size_scale(s_r: f64) -> f64;
    /// The factor on the undamped contact time for a contact whose effective mass and
    /// stiffness are `s_m` and `s_k` times the law's (the damped contact follows it to
    /// within the damping's own change, exactly for a damping whose restitution does not
    /// depend on size): what sizes the time step of a polydisperse layer.
    fn contact_time_scale(s_m: f64, s_k: f64) -> f64;
    /// The secant stiffness F/δ at the deepest overlap of the law's calibrated impact,
    /// N/m: the stiffness of the linear spring with the same impact.
    fn secant_stiffness(l: &Self::Law) -> f64;
    /// Restitution and duration (s) of an isolated unclamped collision at relative
    /// normal speed `v` (m/s) of the law `contact` (whose damping part it may ask);
    /// `None` if it sticks.
    fn impact(l: &Self::Law, contact: &ContactLaw, v: f64) -> Option<(f64, f64)>;
    /// The law's line in `simulate check` after its name (m_eff, stiffness, damping,
    /// contact time, restitution; the tangential part adds its own); `dt` is the time
    /// step, s.
    fn describe(l: &Self::Law, contact: &ContactLaw, dt: f64) -> String;
    /// The tangential spring's stiffness k_t of a law with one, as `simulate check`
    /// states it (k_t is the spring's `ratio` times this part's tangent stiffness).
    fn tangent_stiffness(l: &Self::Law, ratio: f64) -> String;
    /// Its law read from an archive's flat layout ([`FlatLaw`]), whose `stiffness` is the
    /// secant stiffness.
    fn of_flat(f: &FlatLaw) -> Self::Law;
    /// `f` with this part's own fields of the flat layout written (besides the secant
    /// stiffness, which [`FlatLaw`]'s conversion writes for every part).
    fn flat(l: &Self::Law, f: FlatLaw) -> FlatLaw;
    /// The keys only this part uses, with their values in `ct`: another part refuses
    /// them.
    fn keys(ct: &RawContact) -> Vec<(&'static str, Option<f64>)>;
    /// Appended to the refusal of another part's key when this part is chosen.
    fn hint() -> &'static str;
    /// Its rows of the key table (`docs/scene.md`).
    fn docs() -> &'static [KeyDoc];
}
