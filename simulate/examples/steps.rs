//! Runs one configuration of the reference scene for a fixed number of steps, for
//! instruction counting (`valgrind --tool=callgrind`) and profiling:
//! `steps N FRICTION WARM_STEPS STEPS`, FRICTION 0 (frictionless), 1 (the reference
//! scene's Coulomb-viscous friction) or 2 (the Cundall–Strack tangential spring).
//! `SPREAD=s` makes the layer polydisperse (Gaussian diameters of relative spread s),
//! `SKIN=x` sets the Verlet skin in diameters, `THREADS` the pool.

use simulate::engine::build;
use simulate::init::initial_state;
use simulate::scene::Scene;

mod reference;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: usize| a.get(i).and_then(|v| v.parse().ok()).unwrap_or(d);
    let (n, friction, warm, steps) = (arg(0, 2000), arg(1, 1), arg(2, 5000), arg(3, 2000));
    if friction > 2 {
        eprintln!(
            "steps: FRICTION is {friction}; allowed: 0 (none), 1 (Coulomb-viscous), 2 (spring)"
        );
        std::process::exit(2);
    }
    let scene = reference::scene(n, |raw| {
        if let Some(skin) = std::env::var("SKIN").ok().and_then(|v| v.parse().ok()) {
            raw.integration.skin_diameters = Some(skin);
        }
        if let Some(spread) = std::env::var("SPREAD").ok().and_then(|v| v.parse().ok()) {
            raw.particles.sizes.law = Some("gaussian".into());
            raw.particles.sizes.spread = Some(spread);
        }
        if friction == 2 {
            raw.contact.tangential = Some("spring".into());
        }
        if friction == 0 {
            raw.contact.tangential = Some("none".into());
            raw.contact.friction = None;
            raw.contact.tangential_damping = None;
        }
    });
    let state = initial_state(&scene).unwrap();
    let threads: usize = std::env::var("THREADS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| run(&scene, &state, n, warm, steps));
}

fn run(scene: &Scene, state: &simulate::engine::State, n: usize, warm: usize, steps: usize) {
    let (scene, state) = (scene, state);
    let mut e = build(
        scene,
        simulate::engine::Start::Fresh { state, step: 0 },
        1.85,
    )
    .unwrap();
    e.advance(warm as u64).unwrap();
    let t0 = std::time::Instant::now();
    e.advance(steps as u64).unwrap();
    let ns = t0.elapsed().as_secs_f64() * 1e9 / (steps as f64 * n as f64);
    println!(
        "N {n} steps {steps}: {ns:.2} ns/particle-step, {} neighbor builds, {} pair contacts",
        e.neighbor_builds(),
        e.last_stats().pair_contacts
    );
}
