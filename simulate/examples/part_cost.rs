//! Cost of the contact parts: ns per particle-step of the reference steel scene with the
//! monomorphized linear law, the same law through the run-time dispatched composite
//! kernel (bit-identical), the linear law with constant-torque rolling resistance, and
//! the soft Hertz law with Tsuji and with viscoelastic damping, and the linear law with
//! the tangential spring and its per-contact history (all composite). Variants alternate
//! in rounds, so a machine whose load
//! drifts loads them alike; the summary is the median over rounds. Release build, from
//! the workspace root: `cargo run --release -p simulate --example part_cost -- [ROUNDS]`.

use simulate::engine::{Start, build_with};
use simulate::init::initial_state;
use simulate::scene::{RawScene, Scene};
use std::time::Instant;

fn scene(path: &str, edit: impl Fn(&mut RawScene)) -> Scene {
    let text = std::fs::read_to_string(path).expect("run from the workspace root");
    let mut raw: RawScene = toml::from_str(&text).unwrap();
    edit(&mut raw);
    Scene::from_raw(&raw, path).unwrap()
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5);
    let variants = [
        (
            "linear, monomorphized",
            scene("data/scenes/steel.toml", |_| {}),
            false,
        ),
        (
            "linear, composite",
            scene("data/scenes/steel.toml", |_| {}),
            true,
        ),
        (
            "hertz + tsuji",
            scene("data/scenes/soft-hertz.toml", |_| {}),
            true,
        ),
        (
            "linear + constant-torque rolling",
            scene("data/scenes/steel.toml", |r| {
                r.contact.rolling = Some("constant_torque".into());
                r.contact.rolling_friction = Some(0.05);
            }),
            true,
        ),
        (
            "hertz + viscoelastic",
            scene("data/scenes/soft-hertz.toml", |r| {
                r.contact.damping_model = Some("viscoelastic".into())
            }),
            true,
        ),
        (
            "linear + tangential spring (history)",
            scene("data/scenes/tangential-spring.toml", |_| {}),
            true,
        ),
    ];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    pool.install(|| {
        let mut engines: Vec<_> = variants
            .iter()
            .map(|(_, s, composite)| {
                let state = initial_state(s).unwrap();
                let start = Start::Fresh {
                    state: &state,
                    step: 0,
                };
                let mut e = build_with(s, start, 1.85, *composite).unwrap();
                // Reach the driven state before timing.
                e.advance(5000).unwrap();
                e
            })
            .collect();
        let steps = 2000u64;
        let mut times = vec![Vec::new(); engines.len()];
        for _ in 0..rounds {
            for (k, e) in engines.iter_mut().enumerate() {
                let t0 = Instant::now();
                e.advance(steps).unwrap();
                let n = e.state().len() as f64;
                times[k].push(t0.elapsed().as_secs_f64() * 1e9 / (steps as f64 * n));
            }
        }
        println!(
            "variant\tns_per_particle_step(median of {rounds}, 1 thread)\tratio_to_first\tall"
        );
        let median = |v: &Vec<f64>| {
            let mut s = v.clone();
            s.sort_by(f64::total_cmp);
            s[s.len() / 2]
        };
        let base = median(&times[0]);
        for ((name, _, _), t) in variants.iter().zip(&times) {
            let m = median(t);
            println!(
                "{name}\t{m:.2}\t{:.3}\t{}",
                m / base,
                t.iter()
                    .map(|x| format!("{x:.2}"))
                    .collect::<Vec<_>>()
                    .join(",")
            );
        }
    });
}
