//! The normal elastic part of a contact law: what a part declares (its force, the
//! coefficient it takes from a law, its impacts, its keys and its lines in
//! `simulate check`). The parts are `linear.rs` and `hertz.rs`, registered in
//! `registry.rs`.

use super::raw::RawContact;
use super::{ContactGeometry, ContactLaw};
use crate::defaults::KeyDoc;

/// A normal elastic part: the force along n at overlap δ, the energy stored, and the
/// tangent stiffness.
pub trait ElasticPart {
    /// Spelling in `contact.normal`.
    const NAME: &'static str;
    /// Elastic force (N), stored energy (J) and tangent stiffness dF/dδ (N/m, what the
    /// tangential spring's stiffness ratio multiplies) for stiffness `k` (in the part's
    /// unit).
    fn force(k: f64, g: &ContactGeometry) -> (f64, f64, f64);
    /// The stiffness [`ElasticPart::force`] takes, from a law resolved for this part.
    fn stiffness(l: &ContactLaw) -> f64;
    /// Restitution and duration (s) of an isolated unclamped collision at relative
    /// normal speed `v` (m/s); `None` if it sticks.
    fn impact(l: &ContactLaw, v: f64) -> Option<(f64, f64)>;
    /// The law's line in `simulate check` after its name (m_eff, stiffness, damping,
    /// contact time, restitution; the tangential part adds its own); `dt` is the time
    /// step, s.
    fn describe(l: &ContactLaw, dt: f64) -> String;
    /// The tangential spring's stiffness k_t of a law with one, as `simulate check`
    /// states it (k_t is the spring's `ratio` times this part's tangent stiffness).
    fn tangent_stiffness(l: &ContactLaw, ratio: f64) -> String;
    /// The keys only this part uses, with their values in `ct`: another part refuses
    /// them.
    fn keys(ct: &RawContact) -> Vec<(&'static str, Option<f64>)>;
    /// Appended to the refusal of another part's key when this part is chosen.
    fn hint() -> &'static str;
    /// Its rows of the key table (`docs/scene.md`).
    fn docs() -> &'static [KeyDoc];
}
