//! The raw layout of a scene file: one struct per TOML table, every key optional, unknown
//! keys refused (typos). Validation and defaults are the resolvers' job.

use crate::contact::raw::RawContact;
use serde::{Deserialize, Serialize};

/// Longest line of a scene file quoted in a parse error, characters.
const QUOTED_LINE_CHARS: usize = 200;

/// `message` with every line longer than [`QUOTED_LINE_CHARS`] cut, saying how much was
/// left out (toml quotes the offending line whole, and one line can be megabytes).
pub(super) fn truncate_long_lines(message: &str) -> String {
    vlayer_cli::cut_long_lines(message, QUOTED_LINE_CHARS)
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawScene {
    pub gravity: Option<f64>,
    pub particles: RawParticles,
    pub container: RawContainer,
    pub drive: RawDrive,
    pub contact: RawContact,
    pub integration: RawIntegration,
    pub initial: RawInitial,
    pub protocol: RawProtocol,
    pub output: RawOutput,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawParticles {
    pub count: Option<i64>,
    pub diameter: Option<f64>,
    pub density: Option<f64>,
    pub sizes: RawSizes,
}

/// The `[particles.sizes]` sub-table; every key absent means equal spheres.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawSizes {
    pub law: Option<String>,
    pub spread: Option<f64>,
    pub truncate: Option<f64>,
    pub diameters: Option<Vec<f64>>,
    pub fraction: Option<f64>,
    pub file: Option<String>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawContainer {
    pub gap_diameters: Option<f64>,
    pub side: Option<String>,
    pub packing_fraction: Option<f64>,
    pub box_x: Option<f64>,
    pub box_y: Option<f64>,
    pub aspect: Option<f64>,
    pub cell_diameter: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawDrive {
    pub frequency: Option<f64>,
    pub phase: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawIntegration {
    pub dt: Option<f64>,
    pub steps_per_contact: Option<f64>,
    pub skin_diameters: Option<f64>,
    pub max_overlap_diameters: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawInitial {
    pub kind: Option<String>,
    pub seed: Option<i64>,
    pub velocity_rms: Option<f64>,
    pub jitter_diameters: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawProtocol {
    pub kind: Option<String>,
    pub gamma: Option<f64>,
    pub duration: Option<f64>,
    pub gamma_after: Option<f64>,
    pub duration_after: Option<f64>,
    pub gamma_end: Option<f64>,
    pub gamma_step: Option<f64>,
    pub settle_min: Option<f64>,
    pub settle_max: Option<f64>,
    pub measure: Option<f64>,
    pub measure_last: Option<f64>,
    pub steady_window_periods: Option<i64>,
    pub steady_tolerance: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawOutput {
    pub precision: Option<String>,
    pub frame_every_periods: Option<i64>,
    pub frame_phase: Option<f64>,
    pub plate_samples_per_period: Option<i64>,
    pub checkpoint_every: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::super::Scene;

    #[test]
    fn a_huge_bad_line_is_not_echoed_whole() {
        let text = format!(
            "[particles]\ncount = 10\nname = \"{}\n",
            "x".repeat(10 << 20)
        );
        let message = Scene::from_toml(&text, "huge.toml")
            .unwrap_err()
            .to_string();
        assert!(message.len() < 2000, "{} bytes", message.len());
        assert!(
            message.contains("huge.toml") && message.contains("left out"),
            "{message}"
        );
    }
}
