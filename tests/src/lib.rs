//! Shared helpers of the integration tests: building scenes from TOML snippets and
//! driving the engine step by step.

use simulate::engine::{Dynamics, Start, State, build};
use simulate::scene::Scene;
use std::path::PathBuf;

/// The workspace root (the tests crate lives one level below it).
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// A scene from TOML text; panics with the validation errors if it is invalid.
pub fn scene(toml: &str) -> Scene {
    Scene::from_toml(toml, "test scene").unwrap_or_else(|e| panic!("{e}"))
}

/// An engine for `scene` starting from `state` at step 0 with the protocol's first Γ.
pub fn engine(scene: &Scene, state: &State) -> Box<dyn Dynamics> {
    build(
        scene,
        Start::Fresh { state, step: 0 },
        scene.protocol.initial_gamma(),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// A state of `n` particles at rest at the origin, spins included when the scene has them.
pub fn blank_state(scene: &Scene) -> State {
    let n = scene.count;
    let zeros = vec![0.0; n];
    let spins = if scene.has_spins() {
        zeros.clone()
    } else {
        Vec::new()
    };
    State {
        x: zeros.clone(),
        y: zeros.clone(),
        z: zeros.clone(),
        vx: zeros.clone(),
        vy: zeros.clone(),
        vz: zeros,
        wx: spins.clone(),
        wy: spins.clone(),
        wz: spins,
    }
}
