//! The engine alone: a snapshot taken at any step and resumed continues bit for bit.

use simulate::engine::{Start, build};
use simulate::init::initial_state;
use tests::scene;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn snapshot_resume_is_bit_identical() {
    let s = scene(
        r#"
[particles]
count = 300
[container]
packing_fraction = 0.85
[contact]
friction = 0.5
[protocol]
gamma = 2.2
duration = 1.0
"#,
    );
    let state = initial_state(&s).unwrap();
    let mut a = build(
        &s,
        Start::Fresh {
            state: &state,
            step: 0,
        },
        2.2,
    )
    .unwrap();
    // Stop at steps that are and are not on the memory re-sorting schedule.
    for stop in [3000u64, 1024, 2500] {
        a.advance(stop).unwrap();
        let snap = a.snapshot();
        let mut b = build(&s, Start::Resume(&snap), 2.2).unwrap();
        a.advance(2000).unwrap();
        b.advance(2000).unwrap();
        let (x, y) = (a.state(), b.state());
        for (name, p, q) in [
            ("x", &x.x, &y.x),
            ("vx", &x.vx, &y.vx),
            ("z", &x.z, &y.z),
            ("wy", &x.wy, &y.wy),
        ] {
            assert!(
                bits(p) == bits(q),
                "{name} differs 2000 steps after resuming at step {}",
                snap.step
            );
        }
    }
}

/// The archive stores the resolved scene as JSON and `resume` rebuilds it from there:
/// every constant must come back to the last bit (serde_json's `float_roundtrip`). The
/// per-particle diameters of a polydisperse scene are not in the JSON (the archive's
/// geometry record carries them), so they come back empty and its size law whole.
#[test]
fn scene_json_round_trip_is_exact() {
    let mut polydisperse = 0;
    for entry in std::fs::read_dir(tests::workspace().join("data/scenes")).unwrap() {
        let path = entry.unwrap().path();
        let (mut s, _) = simulate::scene::Scene::from_file(&path).unwrap();
        let back: simulate::scene::Scene =
            serde_json::from_str(&serde_json::to_string_pretty(&s).unwrap()).unwrap();
        if s.polydisperse() {
            polydisperse += 1;
            assert!(back.diameters.is_empty() && !back.sizes.is_mono());
            s.diameters.clear();
        }
        assert!(
            back == s,
            "{} does not round-trip through JSON",
            path.display()
        );
    }
    assert!(
        polydisperse >= 1,
        "no polydisperse example scene was read back"
    );
}
