//! Fuzzing the scene parser and validator: mutated scene text (characters changed,
//! lines dropped or repeated) and every documented key given an extreme or ill-typed
//! value must give a scene or an error, never a panic; an accepted scene's derived
//! counts (levels, steps per period, duration) must be usable. Short in CI; scale it
//! with `VLAYER_FUZZ_CASES` (see docs/hardening.md for the long run).

mod fuzz_common;

use fuzz_common::{check_scene, config, edits, mutate, value};
use proptest::prelude::*;
use simulate::scene::{KEYS, Scene};

const BASE: &str = include_str!("../../data/scenes/quick.toml");
const RAMP: &str = include_str!("../../data/scenes/ramp.toml");

/// An accepted scene keeps an accepted scene's promises ([`check_scene`]).
fn use_scene(text: &str) {
    if let Ok(scene) = Scene::from_toml(text, "fuzz.toml") {
        check_scene(&scene);
    }
}

/// A scene with one documented key set to `value` (its table made if missing).
fn with_key(base: &str, key: &str, value: &str) -> String {
    let (table, name) = match key.rsplit_once('.') {
        Some((t, n)) => (Some(t), n),
        None => (None, key),
    };
    let mut out = String::new();
    let mut placed = false;
    let mut current: Option<&str> = None;
    for line in base.lines() {
        let trimmed = line.trim();
        if let Some(t) = trimmed.strip_prefix('[').and_then(|t| t.strip_suffix(']')) {
            if !placed && current == table && table.is_some() {
                out.push_str(&format!("{name} = {value}\n"));
                placed = true;
            }
            current = Some(t);
        }
        let is_key = trimmed.split('=').next().map(str::trim) == Some(name);
        if is_key && current == table {
            if !placed {
                out.push_str(&format!("{name} = {value}\n"));
                placed = true;
            }
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    if !placed {
        match table {
            Some(t) if current == Some(t) => out.push_str(&format!("{name} = {value}\n")),
            Some(t) => out.push_str(&format!("[{t}]\n{name} = {value}\n")),
            None => out = format!("{name} = {value}\n{out}"),
        }
    }
    out
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn extreme_values_of_documented_keys_never_panic(
        edits in prop::collection::vec((any::<prop::sample::Index>(), value()), 1..4),
        ramp in any::<bool>(),
    ) {
        let mut text = if ramp { RAMP } else { BASE }.to_string();
        for (key, v) in &edits {
            text = with_key(&text, KEYS[key.index(KEYS.len())].key, v);
        }
        use_scene(&text);
    }

    #[test]
    fn mutated_scene_text_never_panics(
        edits in edits(8),
    ) {
        use_scene(&mutate(BASE, &edits));
    }

    #[test]
    fn random_text_never_panics(text in "\\PC{0,400}") {
        use_scene(&text);
    }
}

#[test]
fn the_key_editor_reaches_the_validator() {
    // The edits land where the parser reads them, so the fuzzing tests validation.
    let text = with_key(BASE, "particles.density", "0");
    let err = Scene::from_toml(&text, "x.toml").unwrap_err().to_string();
    assert!(err.contains("particles.density = 0"), "{err}");
    let text = with_key(BASE, "gravity", "-1");
    let err = Scene::from_toml(&text, "x.toml").unwrap_err().to_string();
    assert!(err.contains("gravity = -1"), "{err}");
}
