//! Fuzzing `--set KEY=VALUE`: keys that are scene keys, scene keys with typos, dotted
//! forms, tables, non-ASCII and huge text; values of every TOML type and text that is
//! none. Parsing an override and applying the accepted ones to `data/scenes/quick.toml`
//! must return, never panic; an error quotes the input cut short; an accepted scene has
//! bounded, finite derived counts. Short in CI; scale it with `VLAYER_FUZZ_CASES` (see
//! docs/hardening.md for the long run).

mod fuzz_common;

use fuzz_common::{any_value, check_scene, config, edits, mutate, plausible_override, real_key};
use proptest::prelude::*;
use simulate::overrides::{Override, OverrideError, scene_from_text};
use simulate::scene::KEYS;

const BASE: &str = include_str!("../../data/scenes/quick.toml");

/// Keys: real ones, misspelt ones, dotted forms the parser does not know, tables,
/// non-ASCII text and huge ones.
fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => real_key(),
        4 => (
            real_key(),
            edits(4)
        )
            .prop_map(|(k, e)| mutate(&k, &e)),
        1 => real_key().prop_map(|k| format!("\"{k}\"")),
        1 => real_key().prop_map(|k| format!(".{k}")),
        1 => real_key().prop_map(|k| format!("{k}.")),
        1 => real_key().prop_map(|k| k.replace('.', "..")),
        1 => real_key().prop_map(|k| k.replace('.', " . ")),
        1 => real_key().prop_map(|k| k.to_uppercase()),
        1 => real_key().prop_map(|k| k.rsplit_once('.').map_or(k.clone(), |(t, _)| t.to_string())),
        1 => "\\PC{1,40}",
        1 => (real_key(), 1usize..3000).prop_map(|(k, n)| k.repeat(n)),
        1 => (1usize..200_000).prop_map(|n| "é".repeat(n)),
    ]
}

/// The text of one `--set`: mostly `KEY=VALUE`, sometimes without `=`, with several,
/// with spaces around, or any text.
fn set_text() -> impl Strategy<Value = String> {
    prop_oneof![
        8 => plausible_override().prop_map(|(k, v)| format!("{k}={v}")),
        8 => (key(), any_value()).prop_map(|(k, v)| format!("{k}={v}")),
        1 => (key(), any_value()).prop_map(|(k, v)| format!("  {k} =  {v}  ")),
        1 => key(),
        1 => (key(), any_value(), any_value()).prop_map(|(k, v, w)| format!("{k}={v}={w}")),
        1 => any_value().prop_map(|v| format!("={v}")),
        1 => "\\PC{0,80}",
    ]
}

/// An error that quotes the user's input must be short, however long that input was.
fn check_error(e: &OverrideError) {
    let text = e.to_string();
    assert!(!text.is_empty());
    assert!(
        text.chars().count() <= 1000,
        "an --set error of {} characters: {}…",
        text.chars().count(),
        text.chars().take(300).collect::<String>()
    );
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_overrides_of_the_quick_scene_never_panic(
        texts in prop::collection::vec(set_text(), 1..5),
    ) {
        let mut overrides = Vec::new();
        for text in &texts {
            match Override::parse(text) {
                Ok(o) => {
                    prop_assert!(KEYS.iter().any(|k| k.key == o.key), "{}", o.key);
                    overrides.push(o);
                }
                Err(e) => check_error(&e),
            }
        }
        match scene_from_text(BASE, "quick.toml", &overrides) {
            Ok((scene, _)) => check_scene(&scene),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}

/// The property tests both paths: of a few hundred generated `--set` lists, some give
/// a scene and some are refused by the scene's validator (not only by the key check).
#[test]
fn the_generated_overrides_are_both_accepted_and_refused_by_the_validator() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut accepted, mut invalid, mut parsed) = (0, 0, 0);
    for _ in 0..400 {
        let texts = prop::collection::vec(set_text(), 1..3)
            .new_tree(&mut runner)
            .unwrap()
            .current();
        let overrides: Vec<Override> = texts
            .iter()
            .filter_map(|t| Override::parse(t).ok())
            .collect();
        parsed += overrides.len();
        if overrides.is_empty() {
            continue;
        }
        match scene_from_text(BASE, "quick.toml", &overrides) {
            Ok(_) => accepted += 1,
            Err(e) if !e.problems().is_empty() => invalid += 1,
            Err(_) => {}
        }
    }
    assert!(
        accepted > 10 && invalid > 10 && parsed > 100,
        "accepted {accepted}, refused by the validator {invalid}, overrides parsed {parsed}"
    );
}

/// Every scene key, one at a time, at each extreme that has broken a validator before
/// (`integration.skin_diameters = 5e-324` was accepted and rounded the skin to 0 m): the
/// value is refused with a message, or the scene keeps an accepted scene's promises.
/// Exhaustive rather than sampled, so no extreme of any key is left to chance.
#[test]
fn every_key_at_every_extreme_is_refused_or_gives_a_sound_scene() {
    let extremes = [
        "0", "-0.0", "1e308", "-1e308", "1e-300", "5e-324", "-5e-324", "1", "2", "0.5",
    ];
    let (mut accepted, mut refused) = (0, 0);
    for key in KEYS.iter() {
        for v in extremes {
            // An integer key refuses a float when parsed, before any scene is made.
            let o = match Override::parse(&format!("{}={v}", key.key)) {
                Ok(o) => o,
                Err(e) => {
                    check_error(&e);
                    refused += 1;
                    continue;
                }
            };
            match scene_from_text(BASE, "quick.toml", &[o]) {
                Ok((scene, _)) => {
                    check_scene(&scene);
                    accepted += 1;
                }
                Err(e) => {
                    assert!(!e.to_string().is_empty());
                    refused += 1;
                }
            }
        }
    }
    assert!(
        accepted > 0 && refused > 0,
        "{accepted} accepted, {refused} refused"
    );
}
