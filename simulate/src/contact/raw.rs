//! The `[contact]` table of a scene file as it is written: every key optional, unknown
//! keys refused. `resolve.rs` and the scene's `[contact]` resolution turn it into
//! [`ContactLaw`](super::ContactLaw)s.

use serde::{Deserialize, Serialize};

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawContact {
    pub stiffness: Option<f64>,
    pub contact_time: Option<f64>,
    pub damping: Option<f64>,
    pub restitution: Option<f64>,
    pub tangential: Option<String>,
    pub friction: Option<f64>,
    pub tangential_damping: Option<f64>,
    pub tangential_stiffness: Option<f64>,
    pub no_attraction: Option<bool>,
    pub normal: Option<String>,
    pub damping_model: Option<String>,
    pub young_modulus: Option<f64>,
    pub poisson_ratio: Option<f64>,
    pub hertz_stiffness: Option<f64>,
    pub viscoelastic_constant: Option<f64>,
    pub calibration_speed: Option<f64>,
    pub rolling: Option<String>,
    pub rolling_friction: Option<f64>,
    pub rolling_damping: Option<f64>,
    pub plates: RawWallContact,
    pub side_wall: RawWallContact,
}

/// Contact parameters of a wall; every key defaults to the pair value.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawWallContact {
    pub stiffness: Option<f64>,
    pub contact_time: Option<f64>,
    pub damping: Option<f64>,
    pub restitution: Option<f64>,
    pub friction: Option<f64>,
    pub tangential_damping: Option<f64>,
    pub tangential_stiffness: Option<f64>,
}
