//! Golden per-particle forces from a dense state, as LAMMPS's force-style tests store
//! them: a hexagonal monolayer 1 % closer than touching (every particle in six pair
//! contacts and pressed into the bottom plate), with random velocities and spins, so the
//! normal spring, the damping, the friction and the torques all act at step 0. Forces
//! and torques of every particle at step 0 and after 1000 steps are compared with
//! `data/golden/dense-forces.json` (written by this test with `VLAYER_BLESS=1` after a
//! deliberate change of the physics, and reviewed in the diff), then again after a
//! checkpoint round trip, to the bit.
//!
//! Tolerance: each component within 1e-9 of the largest magnitude of its kind (force or
//! torque) at that step. Per-particle values cannot cancel as sums can, and 1e-9 is far
//! above round-off differences between compilers and far below any change of a law.

use simulate::engine::{Dynamics, Start, build};
use std::collections::BTreeMap;
use tests::{SIGMA, blank_state, scene, workspace};

const COLUMNS: usize = 8;
const ROWS: usize = 8;
/// Lattice spacing: 1 % overlap with each of the six neighbours.
const SPACING: f64 = 0.99 * SIGMA;

fn scene_text() -> String {
    format!(
        r#"
[particles]
count = {n}
[container]
box_x = {lx:e}
box_y = {ly:e}
[contact]
friction = 0.5
[initial]
seed = 1
[protocol]
gamma = 2.5
duration = 1.0
"#,
        n = COLUMNS * ROWS,
        lx = COLUMNS as f64 * SPACING,
        ly = ROWS as f64 * SPACING * 3f64.sqrt() / 2.0,
    )
}

/// A fixed pseudo-random sequence in [−1, 1) (64-bit LCG), so the test needs no crate.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn loads(e: &dyn Dynamics) -> BTreeMap<String, Vec<f64>> {
    let l = e.loads();
    [
        ("fx", l.fx),
        ("fy", l.fy),
        ("fz", l.fz),
        ("tx", l.tx),
        ("ty", l.ty),
        ("tz", l.tz),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// Compares `got` (loads by step and component) with the golden file `name` in
/// `data/golden/`: each component within 1e-9 of the largest magnitude of its kind at
/// that step. With `VLAYER_BLESS=1` it writes the file instead and returns false.
fn matches_golden(got: &BTreeMap<String, BTreeMap<String, Vec<f64>>>, name: &str) -> bool {
    let path = workspace().join("data/golden").join(name);
    if std::env::var_os("VLAYER_BLESS").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(got).unwrap() + "\n").unwrap();
        return false;
    }
    let stored: BTreeMap<String, BTreeMap<String, Vec<f64>>> =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    for (when, values) in got {
        for kind in ["f", "t"] {
            let keys: Vec<String> = ["x", "y", "z"]
                .iter()
                .map(|a| format!("{kind}{a}"))
                .collect();
            let scale = keys
                .iter()
                .flat_map(|k| stored[when][k].iter())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 0.0, "{when}: no {kind} at all");
            for k in &keys {
                let (now, want) = (&values[k], &stored[when][k]);
                assert_eq!(now.len(), want.len(), "{when}.{k}: particle count");
                for (i, (a, b)) in now.iter().zip(want).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-9 * scale,
                        "{when}.{k}[{i}] = {a:e}, stored {b:e} (scale {scale:e})"
                    );
                }
            }
        }
    }
    true
}

/// A checkpoint round trip of `e` (of scene `s`) continues to the bit over 200 steps.
fn round_trip_continues_to_the_bit(e: &mut Box<dyn Dynamics>, s: &simulate::scene::Scene) {
    let snap = e.snapshot();
    let mut r = build(s, Start::Resume(&snap), 2.5).unwrap();
    e.advance(200).unwrap();
    r.advance(200).unwrap();
    assert_eq!(loads(e.as_ref()), loads(r.as_ref()));
}

#[test]
fn dense_state_forces_match_stored_per_particle_values() {
    let s = scene(&scene_text());
    let mut state = blank_state(&s);
    let mut rng = Lcg(0x5EED);
    for row in 0..ROWS {
        for col in 0..COLUMNS {
            let i = row * COLUMNS + col;
            let shift = if row % 2 == 1 { 0.5 } else { 0.0 };
            state.x[i] = (col as f64 + shift) * SPACING;
            state.y[i] = row as f64 * SPACING * 3f64.sqrt() / 2.0;
            // Pressed 0.5 % of σ into the bottom plate (at its rest position z = 0).
            state.z[i] = SIGMA * (0.495 + 0.002 * rng.next());
            state.vx[i] = 0.05 * rng.next();
            state.vy[i] = 0.05 * rng.next();
            state.vz[i] = 0.05 * rng.next();
            state.wx[i] = 60.0 * rng.next();
            state.wy[i] = 60.0 * rng.next();
            state.wz[i] = 60.0 * rng.next();
        }
    }
    let mut e = build(
        &s,
        Start::Fresh {
            state: &state,
            step: 0,
        },
        2.5,
    )
    .unwrap();
    let contacts0 = e.last_stats().pair_contacts;
    assert!(
        contacts0 as usize >= 3 * COLUMNS * ROWS - 8,
        "the dense start has {contacts0} pair contacts"
    );
    let mut got = BTreeMap::new();
    got.insert("step0".to_string(), loads(e.as_ref()));
    e.advance(1000).unwrap();
    got.insert("step1000".to_string(), loads(e.as_ref()));
    let contacts = e.last_stats().pair_contacts;
    assert!(contacts > 20, "{contacts} pair contacts act at step 1000");

    if matches_golden(&got, "dense-forces.json") {
        // A checkpoint round trip continues to the bit.
        round_trip_continues_to_the_bit(&mut e, &s);
    }
}

/// The same dense state with unequal spheres: diameters σ (1 + 0.03 u), u uniform in
/// [−1, 1) from the fixed sequence, on the same lattice (overlaps from −2 % to 4 % of σ),
/// so every part's per-pair size scaling and the per-particle radii of the plate and
/// torque terms act at step 0. Stored in `data/golden/dense-forces-polydisperse.json`,
/// with the same tolerance, and the same checkpoint round trip.
#[test]
fn dense_polydisperse_state_forces_match_stored_per_particle_values() {
    let mut s = scene(&scene_text());
    let mut rng = Lcg(0xD1A);
    s.diameters = (0..s.count)
        .map(|_| SIGMA * (1.0 + 0.03 * rng.next()))
        .collect();
    let mut state = blank_state(&s);
    for row in 0..ROWS {
        for col in 0..COLUMNS {
            let i = row * COLUMNS + col;
            let shift = if row % 2 == 1 { 0.5 } else { 0.0 };
            state.x[i] = (col as f64 + shift) * SPACING;
            state.y[i] = row as f64 * SPACING * 3f64.sqrt() / 2.0;
            // Pressed 0.5 % of its own diameter into the bottom plate.
            state.z[i] = s.diameters[i] * (0.495 + 0.002 * rng.next());
            state.vx[i] = 0.05 * rng.next();
            state.vy[i] = 0.05 * rng.next();
            state.vz[i] = 0.05 * rng.next();
            state.wx[i] = 60.0 * rng.next();
            state.wy[i] = 60.0 * rng.next();
            state.wz[i] = 60.0 * rng.next();
        }
    }
    let start = Start::Fresh {
        state: &state,
        step: 0,
    };
    let mut e = build(&s, start, 2.5).unwrap();
    let contacts0 = e.last_stats().pair_contacts;
    assert!(
        contacts0 as usize >= 2 * COLUMNS * ROWS,
        "the dense start has {contacts0} pair contacts"
    );
    let mut got = BTreeMap::new();
    got.insert("step0".to_string(), loads(e.as_ref()));
    e.advance(1000).unwrap();
    got.insert("step1000".to_string(), loads(e.as_ref()));
    if matches_golden(&got, "dense-forces-polydisperse.json") {
        round_trip_continues_to_the_bit(&mut e, &s);
    }
}
