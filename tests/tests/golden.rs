//! Golden regressions: forces at step 0 and the state after a short run of a small
//! frictional scene, against values stored in `data/golden/small.json` (written by
//! this test with `VLAYER_BLESS=1` after a deliberate change of the physics, and
//! reviewed in the diff). Tolerance: 1e-9 relative on each sum, far above round-off
//! differences between compilers and far below any change of the physics; then the
//! same after a checkpoint round trip through `Snapshot`, to the bit.

use simulate::engine::{Start, build};
use simulate::init::initial_state;
use tests::{scene, workspace};

const SCENE: &str = r#"
[particles]
count = 400
[container]
packing_fraction = 0.85
[contact]
friction = 0.5
[initial]
seed = 5
[protocol]
gamma = 2.5
duration = 1.0
"#;

/// Quantities compared: sums that any change to forces or integration moves.
fn fingerprint(e: &dyn simulate::engine::Dynamics) -> Vec<(String, f64)> {
    let s = e.state();
    let l = e.loads();
    let sum = |v: &[f64]| v.iter().sum::<f64>();
    let abs = |v: &[f64]| v.iter().map(|x| x.abs()).sum::<f64>();
    let sq = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
    vec![
        ("sum_x".into(), sum(&s.x)),
        ("sum_z".into(), sum(&s.z)),
        ("sum_vx2".into(), sq(&s.vx)),
        ("sum_vz2".into(), sq(&s.vz)),
        ("sum_w2".into(), sq(&s.wx) + sq(&s.wy) + sq(&s.wz)),
        ("sum_abs_fx".into(), abs(&l.fx)),
        ("sum_abs_fz".into(), abs(&l.fz)),
        ("sum_abs_t".into(), abs(&l.tx) + abs(&l.ty) + abs(&l.tz)),
        ("pair_contacts".into(), e.last_stats().pair_contacts as f64),
    ]
}

#[test]
fn small_scene_matches_stored_values() {
    let s = scene(SCENE);
    let state = initial_state(&s).unwrap();
    let mut e = build(
        &s,
        Start::Fresh {
            state: &state,
            step: 0,
        },
        2.5,
    )
    .unwrap();
    let mut got = vec![("step0".to_string(), fingerprint(e.as_ref()))];
    e.advance(5000).unwrap();
    got.push(("step5000".to_string(), fingerprint(e.as_ref())));
    let path = workspace().join("data/golden/small.json");
    let as_json = serde_json::to_string_pretty(
        &got.iter()
            .map(|(k, v)| {
                (
                    k.clone(),
                    v.iter()
                        .cloned()
                        .collect::<std::collections::BTreeMap<_, _>>(),
                )
            })
            .collect::<std::collections::BTreeMap<_, _>>(),
    )
    .unwrap();
    if std::env::var_os("VLAYER_BLESS").is_some() {
        std::fs::write(&path, as_json + "\n").unwrap();
        return;
    }
    let stored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    for (when, values) in &got {
        for (key, v) in values {
            let want = stored[when][key]
                .as_f64()
                .unwrap_or_else(|| panic!("{when}.{key} missing in {}", path.display()));
            let rel = (v - want).abs() / want.abs().max(1e-300);
            assert!(
                rel <= 1e-9,
                "{when}.{key} = {v:e}, stored {want:e} (relative difference {rel:.2e})"
            );
        }
    }
    // The contacts really were exercised.
    assert!(
        got[1]
            .1
            .iter()
            .any(|(k, v)| k == "pair_contacts" && *v > 10.0)
    );
    // A checkpoint round trip continues to the bit.
    let snap = e.snapshot();
    let mut r = build(&s, Start::Resume(&snap), 2.5).unwrap();
    e.advance(500).unwrap();
    r.advance(500).unwrap();
    assert_eq!(fingerprint(e.as_ref()), fingerprint(r.as_ref()));
}
