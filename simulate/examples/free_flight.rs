//! How much of the reference scene's work is free flight: the ceiling of skipping
//! particles that touch nothing (issue 18, direction 4). Runs the reference scene
//! (`data/scenes/steel.toml`, friction on) at Γ for WARM steps, then for STEPS steps one
//! at a time, and records for every particle and step whether it touched anything (a pair,
//! a plate): a particle touches nothing exactly when its force is gravity alone and its
//! torque zero. Prints the fraction of particle-steps in free flight and how those steps
//! are spread over free runs of each length, which bounds what any horizon rule could
//! skip: a rule that must prove k steps free ahead can use at most the steps of runs of at
//! least k steps (less the k it needs to see the run's end coming).
//!
//! `free_flight N GAMMA WARM_STEPS STEPS` (run from the workspace root; 1 thread).

use simulate::engine::build;
use simulate::init::initial_state;
use simulate::scene::{RawScene, Scene};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = a.first().and_then(|v| v.parse().ok()).unwrap_or(2000);
    let gamma: f64 = a.get(1).and_then(|v| v.parse().ok()).unwrap_or(1.85);
    let warm: u64 = a.get(2).and_then(|v| v.parse().ok()).unwrap_or(200_000);
    let steps: usize = a.get(3).and_then(|v| v.parse().ok()).unwrap_or(20_000);
    let text =
        std::fs::read_to_string("data/scenes/steel.toml").expect("run from the workspace root");
    let mut raw: RawScene = toml::from_str(&text).unwrap();
    raw.particles.count = Some(n as i64);
    let scene = Scene::from_raw(&raw, "steel.toml").unwrap();
    let state = initial_state(&scene).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    pool.install(|| run(&scene, &state, gamma, warm, steps));
}

fn run(scene: &Scene, state: &simulate::engine::State, gamma: f64, warm: u64, steps: usize) {
    let n = scene.count;
    let gravity = -scene.mass * scene.gravity;
    let start = simulate::engine::Start::Fresh { state, step: 0 };
    let mut e = build(scene, start, gamma).unwrap();
    e.advance(warm).unwrap();
    // Current free run of each particle, and the histogram of finished runs' lengths,
    // weighted by their steps.
    let mut run_len = vec![0usize; n];
    let mut free_steps_in_runs_of: Vec<u64> = Vec::new();
    let mut free = 0u64;
    let mut touching_pairs = 0u64;
    let mut plate = 0u64;
    let end_run = |len: usize, hist: &mut Vec<u64>| {
        if len > 0 {
            if hist.len() <= len {
                hist.resize(len + 1, 0);
            }
            hist[len] += len as u64;
        }
    };
    for _ in 0..steps {
        e.advance(1).unwrap();
        let l = e.loads();
        touching_pairs += e.last_stats().pair_contacts;
        plate += e.last_stats().wall_contacts;
        let spins = !l.tx.is_empty();
        for i in 0..n {
            let torque_free = !spins || (l.tx[i] == 0.0 && l.ty[i] == 0.0 && l.tz[i] == 0.0);
            if l.fx[i] == 0.0 && l.fy[i] == 0.0 && l.fz[i] == gravity && torque_free {
                free += 1;
                run_len[i] += 1;
            } else {
                end_run(run_len[i], &mut free_steps_in_runs_of);
                run_len[i] = 0;
            }
        }
    }
    // Runs still open at the end are cut by the window: counted at their length so far
    // (which biases the long tail down, so the figures below are a lower bound there).
    for &len in &run_len {
        end_run(len, &mut free_steps_in_runs_of);
    }
    let total = (n * steps) as f64;
    println!(
        "N {n}, Γ {gamma}, {steps} steps after {warm} ({:.2} s simulated after {:.2} s)",
        steps as f64 * scene.dt,
        warm as f64 * scene.dt
    );
    println!(
        "pair contacts per particle {:.3}, plate contacts per particle {:.3}",
        2.0 * touching_pairs as f64 / total,
        plate as f64 / total
    );
    println!(
        "free particle-steps: {:.1} % (touching nothing)",
        100.0 * free as f64 / total
    );
    println!(
        "k (steps)  free steps in runs of >= k steps  same, less the k steps each run needs to be seen"
    );
    for k in [1usize, 10, 25, 50, 100, 200, 400] {
        let (mut within, mut usable) = (0u64, 0u64);
        for (len, &w) in free_steps_in_runs_of.iter().enumerate() {
            if len >= k {
                within += w;
                usable += w - (w / len as u64) * k as u64;
            }
        }
        println!(
            "{k:>9}  {:>6.1} %  {:>6.1} %",
            100.0 * within as f64 / total,
            100.0 * usable as f64 / total
        );
    }
}
