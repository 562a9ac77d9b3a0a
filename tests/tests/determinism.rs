//! Determinism: the engine sums every particle's contacts in a fixed order and sorts
//! memory on a fixed schedule, so a trajectory is a function of the scene alone —
//! bit-identical on 1 and 2 threads, and between two runs with the same seed.

use simulate::engine::{Start, State, build};
use simulate::init::initial_state;
use simulate::scene::Scene;
use tests::workspace;

/// Steps of each run: several memory re-sorts (every 1024 steps) and list rebuilds.
const STEPS: u64 = 10_000;

fn reference_scene() -> Scene {
    let path = workspace().join("data/scenes/steel.toml");
    Scene::from_file(&path).unwrap_or_else(|e| panic!("{e}")).0
}

/// Final state, mean pair contacts per step and neighbor-list builds of a run of
/// STEPS steps from a fresh initial condition, on a pool of `threads` threads.
fn run(scene: &Scene, threads: usize) -> (State, u64, u64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let start = initial_state(scene).unwrap();
        let mut e = build(scene, Start::Fresh { state: &start, step: 0 }, scene.protocol.initial_gamma())
            .unwrap_or_else(|e| panic!("{e}"));
        let t0 = std::time::Instant::now();
        let mut contacts = 0;
        for _ in 0..STEPS {
            e.advance(1).unwrap_or_else(|e| panic!("{e}"));
            contacts += e.last_stats().pair_contacts;
        }
        let contacts = contacts / STEPS;
        println!(
            "{threads} thread(s): {STEPS} steps of N = {} in {:.2} s, {contacts} pair contacts per step on average, {} list builds",
            scene.count,
            t0.elapsed().as_secs_f64(),
            e.neighbor_builds()
        );
        (e.state(), contacts, e.neighbor_builds())
    })
}

/// Every array of the state, bit for bit; names the first array and index that differ.
fn assert_bit_identical(a: &State, b: &State, what: &str) {
    let arrays = |s: &State| {
        [
            ("x", s.x.clone()),
            ("y", s.y.clone()),
            ("z", s.z.clone()),
            ("vx", s.vx.clone()),
            ("vy", s.vy.clone()),
            ("vz", s.vz.clone()),
            ("wx", s.wx.clone()),
            ("wy", s.wy.clone()),
            ("wz", s.wz.clone()),
        ]
    };
    for ((name, u), (_, v)) in arrays(a).into_iter().zip(arrays(b)) {
        assert_eq!(u.len(), v.len(), "{what}: {name} lengths differ");
        if let Some(i) = (0..u.len()).find(|&i| u[i].to_bits() != v[i].to_bits()) {
            panic!("{what}: {name}[{i}] differs: {:e} vs {:e}", u[i], v[i]);
        }
    }
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    let s = reference_scene();
    assert!(
        s.has_spins() && s.count == 2000,
        "the reference scene is frictional with N = 2000"
    );
    let (one, contacts, builds) = run(&s, 1);
    let (two, _, _) = run(&s, 2);
    // The comparison means something only if the layer was dense, moving and spinning.
    // (Measured: ~300 of the 2000 spheres' pairs touch at any step, 135 list builds.)
    assert!(contacts > 100, "only {contacts} pair contacts per step");
    assert!(builds > 1, "the neighbor list was never rebuilt");
    assert!(
        one.wx.iter().chain(&one.wy).any(|&w| w != 0.0),
        "nothing spins: friction never acted"
    );
    assert_bit_identical(&one, &two, "1 thread vs 2 threads");
}

#[test]
fn the_same_seed_gives_the_same_bits() {
    let s = reference_scene();
    let (a, _, _) = run(&s, 2);
    let (b, _, _) = run(&s, 2);
    assert_bit_identical(&a, &b, "two runs with seed 1");
    // And the seed matters: another seed is another trajectory.
    let mut other = s.clone();
    other.initial.seed += 1;
    let start = initial_state(&other).unwrap();
    assert!(
        start
            .x
            .iter()
            .zip(&initial_state(&s).unwrap().x)
            .any(|(p, q)| p != q),
        "the seed changed nothing"
    );
}
