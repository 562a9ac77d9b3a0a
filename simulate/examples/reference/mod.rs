//! The reference scene of the measuring examples (which run from the workspace root).

use simulate::scene::{RawScene, Scene};

/// `data/scenes/steel.toml` with `n` particles, after `edit` of its raw form.
pub fn scene(n: usize, edit: impl FnOnce(&mut RawScene)) -> Scene {
    let text =
        std::fs::read_to_string("data/scenes/steel.toml").expect("run from the workspace root");
    let mut raw: RawScene = toml::from_str(&text).unwrap();
    raw.particles.count = Some(n as i64);
    edit(&mut raw);
    Scene::from_raw(&raw, "steel.toml").unwrap()
}
