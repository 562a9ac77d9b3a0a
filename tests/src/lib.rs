//! Shared helpers of the integration tests: building scenes from TOML snippets and
//! driving the engine step by step.

pub mod fingerprint;

use simulate::engine::{Dynamics, Start, State, build};
use simulate::scene::Scene;
use std::path::PathBuf;

/// Whether `python3` can import `modules` (as written in an `import` line: `mcap, numpy`).
/// If not, the caller skips its test: a note naming `what` is skipped and `advice` (what
/// to install) goes to the real stderr, since the harness swallows `eprintln!` of a
/// passing test; when the `CI` environment variable is set, it panics instead.
pub fn python_ready(modules: &str, what: &str, advice: &str) -> bool {
    use std::io::Write;
    let probe = std::process::Command::new("python3")
        .args(["-c", &format!("import {modules}")])
        .output();
    let problem = match probe {
        Ok(output) if output.status.success() => return true,
        Ok(output) => format!(
            "python3 cannot import {modules}: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        ),
        Err(err) => format!("python3 cannot be run: {err}"),
    };
    if std::env::var_os("CI").is_some() {
        panic!("{problem}; {advice} (required when CI is set)");
    }
    let note = format!("note: skipping {what}: {problem}; {advice}\n");
    let _ = std::io::stderr().write_all(note.as_bytes());
    false
}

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

/// The default sphere diameter, m (the scenes of [`small_box`] use it).
pub const SIGMA: f64 = simulate::scene::DEFAULTS.diameter;

/// A scene of `count` spheres in a periodic box `box_diameters` [`SIGMA`] on each side,
/// with gravity `gravity` (m/s², the default when `None`), the further tables `tables`
/// (`[contact]`, `[drive]`, `[integration]`…), and a fixed Γ = `gamma` for 1 s.
pub fn small_box(
    count: usize,
    box_diameters: f64,
    gravity: Option<f64>,
    gamma: f64,
    tables: &str,
) -> Scene {
    let gravity = gravity
        .map(|g| format!("gravity = {g:?}\n"))
        .unwrap_or_default();
    let l = box_diameters * SIGMA;
    scene(&format!(
        "{gravity}[particles]\ncount = {count}\n[container]\nbox_x = {l:?}\nbox_y = {l:?}\n\
         {tables}\n[protocol]\ngamma = {gamma:?}\nduration = 1.0\n"
    ))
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

/// Every message of an archive in file order, with the wall-clock fields of the
/// diagnostics zeroed (the only fields two runs of the same scene may differ in).
pub fn archive_messages(path: &std::path::Path) -> Vec<schemas::Message> {
    use schemas::{ArchiveReader, Diagnostics, Message};
    let reader = ArchiveReader::open(path).unwrap();
    reader
        .messages()
        .unwrap()
        .map(|m| match m.unwrap() {
            Message::Diagnostics(d) => Message::Diagnostics(Diagnostics {
                wall_seconds: 0.0,
                particle_steps_per_second: 0.0,
                ..d
            }),
            other => other,
        })
        .collect()
}

/// A path in this test process's scratch directory `vlayer-{group}-{pid}` (created).
pub fn scratch_path(group: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vlayer-{group}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The three archives of a stop-and-resume round trip, read back.
pub struct StopResume {
    /// The uninterrupted run's summary and messages.
    pub full: simulate::run::RunSummary,
    pub all: Vec<schemas::Message>,
    /// The run stopped at `stop_after`, its summary and messages.
    pub stopped: simulate::run::RunSummary,
    pub head: Vec<schemas::Message>,
    /// The continuation's messages (its `resumed` event first).
    pub resumed: Vec<schemas::Message>,
}

/// Runs `scene` (TOML text) once uninterrupted and once stopped after `stop_after`
/// simulated seconds and resumed, in scratch files of `group`.
pub fn stop_and_resume(group: &str, scene: &str, stop_after: f64) -> StopResume {
    use simulate::run::{RunEnd, RunOptions, resume, run};
    let path = scratch_path(group, "scene.toml");
    std::fs::write(&path, scene).unwrap();
    let quiet = RunOptions {
        quiet: true,
        overwrite: true,
        ..Default::default()
    };
    let [full, first, second] =
        ["full.mcap", "first.mcap", "second.mcap"].map(|n| scratch_path(group, n));
    let a = run(&path, &full, &quiet).unwrap();
    assert!(a.end == RunEnd::Finished);
    let stop = RunOptions {
        stop_after: Some(stop_after),
        ..quiet.clone()
    };
    let b = run(&path, &first, &stop).unwrap();
    assert!(b.end == RunEnd::StopAfter && b.time < a.time);
    resume(&first, &second, &quiet).unwrap();
    StopResume {
        full: a,
        all: archive_messages(&full),
        stopped: b,
        head: archive_messages(&first),
        resumed: archive_messages(&second),
    }
}

/// A dense driven layer (300 spheres, a Γ step, f64 frames, a checkpoint every 0.05 s)
/// for stop-and-resume round trips.
pub const RESUME_LAYER: &str = r#"
[particles]
count = 300
[container]
packing_fraction = 0.85
[contact]
contact_time = 5.0e-4
damping = 200.0
friction = 0.5
[initial]
seed = 11
[protocol]
kind = "step"
gamma = 2.2
duration = 0.2
gamma_after = 2.5
duration_after = 0.2
settle_min = 0.05
steady_window_periods = 3
[output]
precision = "f64"
checkpoint_every = 0.05
"#;
