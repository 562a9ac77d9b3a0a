//! The fingerprint of a run's resolved scene, and what a continuation may change of it.
//!
//! A file that continues another (a `simulate resume`, each later archive of a sweep
//! run's chain, the second and later files given to `analyze run`) carries the resolved
//! scene of the file it continues: the resume takes it from there. Only `simulate resume
//! --extend` changes it, replacing the protocol by a fixed Γ at the last level up to a
//! later end. Comparing fingerprints refuses a splice of two runs that share the seed and
//! the geometry but not, say, the damping, the friction or the protocol.
//!
//! The fingerprint is derived from the `scene_json` of the `run` metadata, which every
//! archive holds (format-v1 files too), so nothing is added to the format: it is the
//! scene flattened to its leaves, a dotted path to each JSON value (`pair.damping`,
//! `initial.velocity_rms`, `protocol.Ramp.gamma_step`, `steady.window_periods`). Fields
//! added to the scene since a file was written (the contact laws' `tangential_stiffness`)
//! are missing from it, and mean their serde default, zero: so outside the protocol a leaf
//! that one file lacks equals a 0, `false` or `null` in the other.

use std::collections::{BTreeMap, BTreeSet};

use serde_json::Value;

/// The scene key under which the protocol is written.
const PROTOCOL: &str = "protocol";

/// A scene_json that cannot be fingerprinted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("its scene_json metadata is not a JSON object ({reason})")]
pub struct FingerprintError {
    pub reason: String,
}

/// How a continuation's resolved scene differs from the one of the file it continues:
/// the first leaf (in dotted-path order) that differs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("its resolved scene is not the one of the file before it: `{key}` is {later} here and {earlier} there; a continuation carries the scene it continues (only `simulate resume --extend` changes it, to a fixed Γ at the last level{})", last_gamma.map_or(String::new(), |g| format!(", Γ = {g}")))]
pub struct SceneChange {
    /// Dotted path of the leaf in the resolved scene (`pair.damping`).
    pub key: String,
    /// Its value in the earlier file (JSON text, or `absent`).
    pub earlier: String,
    /// Its value in the later file.
    pub later: String,
    /// The earlier file's last Γ level, where an extension would continue.
    pub last_gamma: Option<f64>,
}

/// The resolved scene of one archive, flattened (module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFingerprint {
    leaves: BTreeMap<String, Value>,
    /// Γ of the protocol's last level: what an extension of the run continues at.
    last_gamma: Option<f64>,
}

impl SceneFingerprint {
    /// The fingerprint of a `scene_json`; `levels` are the run's Γ levels from its
    /// `/geometry` record when it has one (a ramp's last level is computed from its grid
    /// by the engine, and this is where the file states it; without the record it is
    /// taken as `gamma_end`).
    pub fn of_scene_json(json: &str, levels: Option<&[f64]>) -> Result<Self, FingerprintError> {
        let scene: Value = serde_json::from_str(json).map_err(|e| FingerprintError {
            reason: e.to_string(),
        })?;
        if !scene.is_object() {
            return Err(FingerprintError {
                reason: format!("it is {scene}"),
            });
        }
        let mut leaves = BTreeMap::new();
        flatten(&scene, String::new(), &mut leaves);
        let last_gamma = levels
            .and_then(|l| l.last().copied())
            .or_else(|| last_level(scene.get(PROTOCOL)?));
        Ok(Self { leaves, last_gamma })
    }

    /// Whether a file of this scene may continue a file of scene `earlier`: the same
    /// scene, except a protocol that `--extend` made (a fixed Γ at `earlier`'s last level).
    pub fn continues(&self, earlier: &Self) -> Result<(), SceneChange> {
        let change = |key: &str| SceneChange {
            key: key.to_owned(),
            earlier: shown(earlier.leaves.get(key)),
            later: shown(self.leaves.get(key)),
            last_gamma: earlier.last_gamma,
        };
        let keys: BTreeSet<&String> = self.leaves.keys().chain(earlier.leaves.keys()).collect();
        let (protocol, rest): (Vec<&String>, Vec<&String>) =
            keys.into_iter().partition(|k| in_protocol(k));
        if let Some(key) = rest
            .into_iter()
            .find(|k| !same_or_default(self.leaves.get(*k), earlier.leaves.get(*k)))
        {
            return Err(change(key));
        }
        let differs = |k: &&String| !matches!((self.leaves.get(*k), earlier.leaves.get(*k)), (Some(a), Some(b)) if same(a, b));
        match protocol.into_iter().find(differs) {
            None => Ok(()),
            Some(_) if self.is_extension_of(earlier) => Ok(()),
            Some(key) => Err(change(key)),
        }
    }

    /// Whether this scene's protocol is what `--extend` makes of `earlier`'s: a fixed Γ
    /// equal to its last level.
    fn is_extension_of(&self, earlier: &Self) -> bool {
        let protocol: Vec<(&String, &Value)> =
            self.leaves.iter().filter(|(k, _)| in_protocol(k)).collect();
        let gamma = self
            .leaves
            .get("protocol.Fixed.gamma")
            .and_then(Value::as_f64);
        protocol.len() == 2
            && self.leaves.contains_key("protocol.Fixed.duration")
            && gamma.is_some()
            && gamma == earlier.last_gamma
    }
}

fn in_protocol(key: &str) -> bool {
    key == PROTOCOL || key.starts_with("protocol.")
}

/// The leaves of `value` under `path`, dotted; an array is one leaf.
fn flatten(value: &Value, path: String, leaves: &mut BTreeMap<String, Value>) {
    match value {
        Value::Object(map) if !map.is_empty() => {
            for (k, v) in map {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                flatten(v, p, leaves);
            }
        }
        _ if path.is_empty() => {}
        _ => {
            leaves.insert(path, value.clone());
        }
    }
}

/// The Γ of a protocol's last level, from its JSON: a fixed Γ, a step's second Γ, a
/// ramp's `gamma_end`.
fn last_level(protocol: &Value) -> Option<f64> {
    let get = |kind: &str, key: &str| protocol.get(kind)?.get(key)?.as_f64();
    get("Fixed", "gamma")
        .or_else(|| get("Step", "gamma_after"))
        .or_else(|| get("Ramp", "gamma_end"))
}

/// Equal JSON values, numbers by value (`1` = `1.0`; whole numbers exactly, so seeds
/// above 2⁵³ compare right).
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => match (x.as_u64(), y.as_u64()) {
            (Some(x), Some(y)) => x == y,
            _ => x.as_f64() == y.as_f64(),
        },
        _ => a == b,
    }
}

/// What an older file means by leaving a field out: its serde default.
fn is_default(v: &Value) -> bool {
    match v {
        Value::Null | Value::Bool(false) => true,
        Value::Number(n) => n.as_f64() == Some(0.0),
        _ => false,
    }
}

fn same_or_default(a: Option<&Value>, b: Option<&Value>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => same(a, b),
        (Some(v), None) | (None, Some(v)) => is_default(v),
        (None, None) => true,
    }
}

fn shown(v: Option<&Value>) -> String {
    v.map_or("absent".into(), Value::to_string)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = r#"{"count": 200, "pair": {"damping": 200.0, "friction": 0.5},
        "side_wall": null, "initial": {"kind": "Random", "seed": 7},
        "protocol": {"Ramp": {"gamma_start": 1.0, "gamma_end": 2.0, "gamma_step": 0.5}},
        "steady": {"window_periods": 5}}"#;

    fn with(json: &str, from: &str, to: &str) -> SceneFingerprint {
        assert!(json.contains(from), "{from}");
        SceneFingerprint::of_scene_json(&json.replace(from, to), None).unwrap()
    }

    #[test]
    fn a_changed_leaf_is_named_with_both_values() {
        let base = SceneFingerprint::of_scene_json(SCENE, None).unwrap();
        assert_eq!(base.continues(&base), Ok(()));
        for (from, to, key) in [
            ("\"damping\": 200.0", "\"damping\": 300.0", "pair.damping"),
            ("\"seed\": 7", "\"seed\": 8", "initial.seed"),
            (
                "\"window_periods\": 5",
                "\"window_periods\": 6",
                "steady.window_periods",
            ),
            (
                "\"gamma_step\": 0.5",
                "\"gamma_step\": 0.25",
                "protocol.Ramp.gamma_step",
            ),
            ("\"Random\"", "\"Hexagonal\"", "initial.kind"),
        ] {
            let err = with(SCENE, from, to).continues(&base).unwrap_err();
            assert_eq!(err.key, key);
            let text = err.to_string();
            assert!(text.contains(&format!("`{key}`")), "{text}");
        }
        // 200 and 200.0 are one number.
        assert_eq!(with(SCENE, "200.0", "200").continues(&base), Ok(()));
    }

    #[test]
    fn a_field_an_older_file_lacks_means_its_zero_default() {
        let old = SceneFingerprint::of_scene_json(SCENE, None).unwrap();
        let zero = with(
            SCENE,
            "\"friction\": 0.5",
            "\"friction\": 0.5, \"tangential_stiffness\": 0.0",
        );
        assert_eq!(zero.continues(&old), Ok(()));
        assert_eq!(old.continues(&zero), Ok(()));
        let set = with(
            SCENE,
            "\"friction\": 0.5",
            "\"friction\": 0.5, \"tangential_stiffness\": 1.0",
        );
        assert_eq!(
            set.continues(&old).unwrap_err().key,
            "pair.tangential_stiffness"
        );
        // A side wall where there was none.
        let wall = with(
            SCENE,
            "\"side_wall\": null",
            "\"side_wall\": {\"damping\": 1.0}",
        );
        assert_eq!(wall.continues(&old).unwrap_err().key, "side_wall.damping");
    }

    #[test]
    fn only_an_extension_at_the_last_level_changes_the_protocol() {
        let ramp = SceneFingerprint::of_scene_json(SCENE, None).unwrap();
        let ramp_protocol =
            r#"{"Ramp": {"gamma_start": 1.0, "gamma_end": 2.0, "gamma_step": 0.5}}"#;
        let fixed = |gamma: &str| {
            with(
                SCENE,
                ramp_protocol,
                &format!(r#"{{"Fixed": {{"gamma": {gamma}, "duration": 9.0}}}}"#),
            )
        };
        assert_eq!(fixed("2.0").continues(&ramp), Ok(()));
        let err = fixed("1.5").continues(&ramp).unwrap_err();
        assert!(err.to_string().contains("Γ = 2"), "{err}");
        // The levels of the /geometry record say where the ramp ended.
        let ended = SceneFingerprint::of_scene_json(SCENE, Some(&[1.0, 1.5])).unwrap();
        assert_eq!(fixed("1.5").continues(&ended), Ok(()));
        // An extension of an extension; a fixed Γ changed is no extension.
        let first = fixed("2.0");
        assert_eq!(fixed("2.0").continues(&first), Ok(()));
        let err = fixed("2.5").continues(&first).unwrap_err();
        assert_eq!(err.key, "protocol.Fixed.gamma");
        // And nothing else changes with it.
        let damped = with(
            &SCENE.replace(
                ramp_protocol,
                r#"{"Fixed": {"gamma": 2.0, "duration": 9.0}}"#,
            ),
            "200.0",
            "250.0",
        );
        assert_eq!(damped.continues(&ramp).unwrap_err().key, "pair.damping");
    }

    #[test]
    fn what_is_not_a_json_object_is_refused() {
        for bad in ["", "not json", "[1, 2]", "3"] {
            assert!(SceneFingerprint::of_scene_json(bad, None).is_err(), "{bad}");
        }
        let empty = SceneFingerprint::of_scene_json("{}", None).unwrap();
        assert_eq!(empty.continues(&empty), Ok(()));
    }
}
