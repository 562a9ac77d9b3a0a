//! The archive layout of every contact part: `data/fixtures/flat-law/scenes/` holds
//! scenes that together use every part (linear and Hertz springs; viscous, Tsuji and
//! viscoelastic damping, the latter from a restitution and from its material constant;
//! the clamp; no tangential force, Coulomb-viscous friction and the spring; both rolling
//! resistances; walls with their own keys), each beside the `scene_json` that the build
//! of the flat `ContactLaw` (before the typed law per part) wrote for it. An archive
//! stores that JSON and resume reads it back, so this build must read each file back as
//! the scene its TOML resolves to, and write exactly the same JSON. `VLAYER_BLESS=1`
//! rewrites the JSON files (only for a deliberate change of the archive layout).

use simulate::scene::Scene;
use std::path::PathBuf;

fn dir() -> PathBuf {
    tests::workspace().join("data/fixtures/flat-law/scenes")
}

#[test]
fn every_part_keeps_its_archive_layout() {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 14, "{} scenes", scenes.len());
    let bless = std::env::var_os("VLAYER_BLESS").is_some();
    for toml in &scenes {
        let (resolved, _) = Scene::from_file(toml).unwrap();
        let written = serde_json::to_string_pretty(&resolved).unwrap();
        let json = toml.with_extension("json");
        if bless {
            std::fs::write(&json, &written).unwrap();
            continue;
        }
        let stored =
            std::fs::read_to_string(&json).unwrap_or_else(|e| panic!("{}: {e}", json.display()));
        assert!(
            written == stored,
            "{}: this build writes another scene_json",
            toml.display()
        );
        let back: Scene =
            serde_json::from_str(&stored).unwrap_or_else(|e| panic!("{}: {e}", json.display()));
        assert!(
            back == resolved,
            "{}: reads back as another scene",
            json.display()
        );
    }
}
