//! What the fuzz targets of this crate share: the case count, the values that have
//! broken validators before, and what an accepted scene promises.

#![allow(dead_code)]

use proptest::prelude::*;
use simulate::scene::{DocDefault, KEYS, MAX_RAMP_LEVELS, Scene};

#[path = "../../../schemas/tests/fuzz_config/mod.rs"]
mod fuzz_config;
pub use fuzz_config::config;

/// What an accepted scene promises: bounded, finite derived quantities.
pub fn check_scene(scene: &Scene) {
    assert!(scene.protocol.level_count() <= MAX_RAMP_LEVELS);
    let levels = scene.protocol.levels();
    assert!(levels.iter().all(|g| g.is_finite()), "{levels:?}");
    assert!(scene.dt.is_finite() && scene.dt > 0.0);
    assert!(scene.steps_per_period().is_finite() && scene.steps_per_period() >= 1.0);
    assert!(scene.mass.is_finite() && scene.mass > 0.0);
    assert!(scene.protocol.max_duration().is_finite());
    // The checks an archive's scene gets when read back hold for a fresh one.
    if let Err(e) = scene.check_resolved() {
        panic!("an accepted scene fails check_resolved: {e}");
    }
}

/// Values that have broken validators before: extremes, non-finite spellings, wrong
/// types, huge integers.
pub fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("1e-300".to_string()),
        Just("5e-324".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("9223372036854775807".to_string()),
        Just("-9223372036854775808".to_string()),
        Just("true".to_string()),
        Just("\"\"".to_string()),
        Just("[]".to_string()),
        Just("{}".to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        any::<i64>().prop_map(|x| x.to_string()),
        "[a-z_\"]{0,12}".prop_map(|s| format!("\"{s}\"")),
    ]
}

/// [`value`] and the other TOML forms a value may take, written as TOML: integers in
/// other bases and with separators, dates, inline tables, nested arrays (deep ones
/// too), long and non-ASCII strings, and text that is no TOML value at all.
pub fn any_value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => value(),
        1 => Just("0x7fffffffffffffff".to_string()),
        1 => Just("-0o777".to_string()),
        1 => Just("1_000_000".to_string()),
        1 => Just("+inf".to_string()),
        1 => Just("-nan".to_string()),
        1 => Just("1e400".to_string()),
        1 => Just("18446744073709551615".to_string()),
        1 => Just("1979-05-27T07:32:00Z".to_string()),
        1 => Just("07:32:00".to_string()),
        1 => Just("{ a = 1, b = [2] }".to_string()),
        1 => Just("[1, \"two\", 3.0]".to_string()),
        1 => Just("[[1.0], [2.0]]".to_string()),
        1 => (1usize..300).prop_map(|n| format!("{}1{}", "[".repeat(n), "]".repeat(n))),
        1 => (1usize..300).prop_map(|n| format!("{}1{}", "{a=".repeat(n), "}".repeat(n))),
        1 => (1usize..300).prop_map(|n| "[".repeat(n)),
        1 => (0usize..20_000).prop_map(|n| format!("\"{}\"", "x".repeat(n))),
        1 => (0usize..20_000).prop_map(|n| format!("\"{}", "x".repeat(n))),
        1 => "\\PC{0,30}".prop_map(|s| format!("{s:?}")),
        1 => "\\PC{0,30}",
        1 => "[a-z_]{1,12}",
    ]
}

/// A scene key with a value of its own type near its default (a number scaled by ½ to 2,
/// one of its choices, a flag), or any value for a key without a fixed default: most of
/// these pass the key's type check, so the scene validator sees them.
pub fn plausible_override() -> impl Strategy<Value = (String, String)> {
    (
        any::<prop::sample::Index>(),
        0.5f64..2.0,
        any::<bool>(),
        any_value(),
    )
        .prop_map(|(i, f, b, other)| {
            let k = &KEYS[i.index(KEYS.len())];
            let v = match k.default {
                DocDefault::Number(x) | DocDefault::ForHertz(x) => format!("{:e}", x * f),
                DocDefault::Integer(n) => ((n as f64 * f).round() as i64).to_string(),
                DocDefault::Choice(c) => format!("\"{c}\""),
                DocDefault::Flag(_) => b.to_string(),
                DocDefault::Text(_) => other,
            };
            (k.key.to_string(), v)
        })
}

/// One edit of a text: where, which character, and 0 replace, 1 insert, 2 delete.
pub type Edit = (prop::sample::Index, char, u8);

/// From 1 to `most − 1` edits.
pub fn edits(most: usize) -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(
        (any::<prop::sample::Index>(), any::<char>(), 0u8..3),
        1..most,
    )
}

/// `text` with `edits` applied in turn (characters changed, inserted or removed).
pub fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for (at, c, op) in edits {
        let at = at.index(chars.len().max(1)).min(chars.len());
        match op {
            0 if at < chars.len() => chars[at] = *c,
            1 => chars.insert(at, *c),
            _ if at < chars.len() => {
                chars.remove(at);
            }
            _ => {}
        }
    }
    chars.into_iter().collect()
}

/// A real scene key, any of [`KEYS`].
pub fn real_key() -> impl Strategy<Value = String> {
    any::<prop::sample::Index>().prop_map(|i| KEYS[i.index(KEYS.len())].key.to_string())
}

/// A fresh scratch directory `vlayer-<name>-<pid>` in the temporary directory, holding
/// `scenes/` (a copy of `data/scenes/`) beside an empty `<sub>/`, where each case's file
/// is written so that its `"../scenes/…"` paths resolve.
pub fn scratch_with_scenes(name: &str, sub: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("vlayer-{name}-{}", std::process::id()));
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    std::fs::create_dir_all(dir.join(sub)).unwrap();
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/scenes");
    for entry in std::fs::read_dir(data).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), scenes.join(entry.file_name())).unwrap();
    }
    dir
}
