//! Engine throughput on the reference scene: ns per particle-step for several N,
//! thread counts and with or without friction. Release build:
//! `cargo run --release -p simulate --example throughput -- [N…]`.

use simulate::engine::{Dynamics, build};
use simulate::init::initial_state;
use simulate::scene::{RawScene, Scene};
use std::time::Instant;

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if args.is_empty() {
        vec![2000, 6000, 20000]
    } else {
        args
    };
    let text =
        std::fs::read_to_string("data/scenes/steel.toml").expect("run from the workspace root");
    let repeats = 3;
    println!("N\tfriction\tthreads\tns_per_particle_step(median of {repeats})\tall");
    for &n in &sizes {
        for friction in [false, true] {
            let mut raw: RawScene = toml::from_str(&text).unwrap();
            raw.particles.count = Some(n as i64);
            if !friction {
                raw.contact.tangential = Some("none".into());
                raw.contact.friction = None;
                raw.contact.tangential_damping = None;
            }
            let scene = Scene::from_raw(&raw, "steel.toml").unwrap();
            let state = initial_state(&scene).unwrap();
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut times = Vec::new();
                pool.install(|| {
                    let mut e: Box<dyn Dynamics> = build(&scene, simulate::engine::Start::Fresh { state: &state, step: 0 }, 1.85).unwrap();
                    // Reach the driven state before timing.
                    e.advance(20_000).unwrap();
                    let steps = (40_000_000 / n).max(200) as u64;
                    for _ in 0..repeats {
                        let t0 = Instant::now();
                        e.advance(steps).unwrap();
                        times.push(t0.elapsed().as_secs_f64() * 1e9 / (steps as f64 * n as f64));
                    }
                    if std::env::var("PROBE").is_ok() {
                        let st = e.last_stats();
                        eprintln!("neighbors/particle {:.2} builds {} steps {} pair contacts {} wall contacts {}", e.neighbor_entries() as f64 / n as f64, e.neighbor_builds(), e.step(), st.pair_contacts, st.wall_contacts);
                    }
                });
                let mut sorted = times.clone();
                sorted.sort_by(f64::total_cmp);
                println!(
                    "{n}\t{friction}\t{threads}\t{:.2}\t{}",
                    sorted[repeats / 2],
                    times
                        .iter()
                        .map(|t| format!("{t:.2}"))
                        .collect::<Vec<_>>()
                        .join(",")
                );
            }
        }
    }
}
