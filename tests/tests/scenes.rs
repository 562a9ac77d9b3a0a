//! Scene files and their reference stay in step: every shipped scene validates,
//! docs/scene.md is what `simulate scene-doc` prints, the documented keys are exactly the
//! parser's keys, and an unknown key is refused.

use serde_json::Value;
use simulate::scene::{KEYS, RawScene, Scene, SceneError, reference_markdown};
use std::collections::BTreeSet;
use tests::workspace;

#[test]
fn every_shipped_scene_is_valid() {
    let dir = workspace().join("data/scenes");
    let mut checked = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let (scene, _) = Scene::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
            println!(
                "{}: N = {}, ρ = {:.4}, dt = {:.3e} s",
                path.display(),
                scene.count,
                scene.packing_fraction,
                scene.dt
            );
            checked.push(path);
        }
    }
    // The walk found the scenes (steel, brass, circular, quick at least).
    assert!(
        checked.len() >= 4,
        "found only {checked:?} in {}",
        dir.display()
    );
}

#[test]
fn scene_reference_is_generated_from_the_key_table() {
    let path = workspace().join("docs/scene.md");
    let on_disk =
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        on_disk == reference_markdown(),
        "docs/scene.md is out of date: regenerate it with `cargo run -p simulate -- scene-doc > docs/scene.md`"
    );
}

/// Dotted paths of the leaves (null values) of a serialized default raw scene.
fn leaves(prefix: &str, v: &Value, out: &mut BTreeSet<String>) {
    match v {
        Value::Object(map) => {
            for (k, child) in map {
                let path = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(&path, child, out);
            }
        }
        Value::Null => {
            out.insert(prefix.to_string());
        }
        other => panic!("{prefix} defaults to {other}, not to an absent value"),
    }
}

#[test]
fn documented_keys_are_exactly_the_parsers_keys() {
    let mut parsed = BTreeSet::new();
    leaves(
        "",
        &serde_json::to_value(RawScene::default()).unwrap(),
        &mut parsed,
    );
    let documented: BTreeSet<String> = KEYS.iter().map(|k| k.key.to_string()).collect();
    assert_eq!(documented.len(), KEYS.len(), "a key is documented twice");
    let undocumented: Vec<_> = parsed.difference(&documented).collect();
    let unknown: Vec<_> = documented.difference(&parsed).collect();
    println!(
        "{} keys parsed, {} documented",
        parsed.len(),
        documented.len()
    );
    assert!(
        undocumented.is_empty(),
        "keys the parser reads but KEYS does not document: {undocumented:?}"
    );
    assert!(
        unknown.is_empty(),
        "keys KEYS documents but the parser does not read: {unknown:?}"
    );
    // Every documented key is accepted by the parser (rules out a serde rename).
    for k in KEYS.iter() {
        let (table, leaf) = k.key.rsplit_once('.').map_or(("", k.key), |(t, l)| (t, l));
        let text = if table.is_empty() {
            format!("{leaf} = 1\n")
        } else {
            format!("[{table}]\n{leaf} = 1\n")
        };
        if let Err(SceneError::Parse { message, .. }) = Scene::from_toml(&text, k.key) {
            assert!(
                !message.contains("unknown field"),
                "{} is documented but unknown: {message}",
                k.key
            );
        }
    }
}

#[test]
fn unknown_keys_are_refused() {
    let base = "[particles]\ncount = 10\n[container]\npacking_fraction = 0.5\n[protocol]\ngamma = 1.0\nduration = 1.0\n";
    assert!(
        Scene::from_toml(base, "base").is_ok(),
        "the base scene must be valid"
    );
    for (typo, name) in [
        ("[particles]\ncount = 10\ndensty = 7900.0\n", "densty"),
        ("gravty = 9.81\n[particles]\ncount = 10\n", "gravty"),
        (
            "[particles]\ncount = 10\n[contacts]\ndamping = 1.0\n",
            "contacts",
        ),
        (
            "[particles]\ncount = 10\n[contact.plate]\ndamping = 1.0\n",
            "plate",
        ),
    ] {
        match Scene::from_toml(typo, "typo") {
            Err(SceneError::Parse { message, .. }) => {
                assert!(
                    message.contains(name) && message.contains("is not a scene key"),
                    "{message}"
                )
            }
            other => panic!("`{name}` was not refused as unknown: {other:?}"),
        }
    }
}

/// `base` with `key = value` set (later keys of a table replace earlier ones).
fn with_key(base: &str, key: &str, value: &str) -> String {
    let mut doc: toml::Table = toml::from_str(base).unwrap();
    let mut table = &mut doc;
    let parts: Vec<&str> = key.split('.').collect();
    for part in &parts[..parts.len() - 1] {
        table = table
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .unwrap();
    }
    let value: toml::Value =
        toml::from_str::<toml::Table>(&format!("v = {value}")).unwrap()["v"].clone();
    table.insert(parts[parts.len() - 1].to_string(), value);
    toml::to_string(&doc).unwrap()
}

/// The documented defaults are the ones the resolver uses: writing any key with a fixed
/// default explicitly, at its documented value, resolves to the same scene as leaving
/// it out. Each key is tried in a fixed-Γ, a ramp, a Hertz and a tangential-spring
/// scene (ramp, Hertz and spring keys are refused by the scenes without them), skipping
/// a scene that sets the key itself, and must be checked in one.
#[test]
fn documented_defaults_are_the_resolvers_defaults() {
    let bases = [
        "[particles]\ncount = 100\n[container]\npacking_fraction = 0.5\n[protocol]\ngamma = 1.0\nduration = 1.0\n",
        "[particles]\ncount = 100\n[container]\npacking_fraction = 0.5\n[protocol]\nkind = \"ramp\"\ngamma = 1.0\ngamma_end = 1.1\n",
        "[particles]\ncount = 100\n[container]\npacking_fraction = 0.5\n[contact]\nnormal = \"hertz\"\n[protocol]\ngamma = 1.0\nduration = 1.0\n",
        "[particles]\ncount = 100\n[container]\npacking_fraction = 0.5\n[contact]\ntangential = \"spring\"\n[protocol]\ngamma = 1.0\nduration = 1.0\n",
    ];
    let resolved: Vec<Scene> = bases
        .iter()
        .map(|b| Scene::from_toml(b, "base").unwrap())
        .collect();
    let mut checked = 0;
    for k in KEYS.iter() {
        let Some(value) = k.default.toml_value() else {
            continue;
        };
        let mut ok = false;
        for (base, want) in bases.iter().zip(&resolved) {
            let sets_it = {
                let doc: toml::Table = toml::from_str(base).unwrap();
                let (table, leaf) = k.key.rsplit_once('.').unwrap_or(("", k.key));
                let t = table
                    .split('.')
                    .filter(|p| !p.is_empty())
                    .try_fold(&doc, |t, p| t.get(p).and_then(toml::Value::as_table));
                t.is_some_and(|t| t.contains_key(leaf))
            };
            if sets_it {
                continue;
            }
            if let Ok(got) = Scene::from_toml(&with_key(base, k.key, &value), k.key) {
                assert_eq!(
                    &got, want,
                    "{} = {value} (its documented default) changes the resolved scene",
                    k.key
                );
                ok = true;
            }
        }
        assert!(ok, "{} = {value} was refused by every base scene", k.key);
        checked += 1;
    }
    println!("{checked} documented defaults checked against the resolver");
    assert!(checked >= 30, "only {checked} keys have a fixed default");
}
