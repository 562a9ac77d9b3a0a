//! Bit-level fingerprints of short runs of several scene variants (periodic box and
//! circular wall; friction, damping and the no-attraction clamp on and off) on 1 and 2
//! threads, for checking that a change to the engine leaves every trajectory
//! bit-identical: run it before and after the change and compare the output.
//! `fingerprint [STEPS]` (default 6000: STEPS/100 calls of uneven length, ≈ 0.9 STEPS steps).

use simulate::engine::{Dynamics, Start, build};
use simulate::init::initial_state;
use simulate::scene::Scene;

const VARIANTS: [(&str, &str); 6] = [
    ("periodic friction", "[contact]\nfriction = 0.5\n"),
    (
        "periodic frictionless",
        "[contact]\ntangential = \"none\"\ndamping = 200.0\n",
    ),
    (
        "circular friction",
        "[container]\nside = \"circular\"\npacking_fraction = 0.8\n[contact]\nfriction = 0.5\n",
    ),
    (
        "circular frictionless undamped",
        "[container]\nside = \"circular\"\npacking_fraction = 0.8\n[contact]\ntangential = \"none\"\ndamping = 0.0\n",
    ),
    (
        "periodic friction clamped",
        "[contact]\nfriction = 0.5\nno_attraction = true\n",
    ),
    (
        "periodic frictionless clamped",
        "[contact]\ntangential = \"none\"\nno_attraction = true\n",
    ),
];

fn scene(extra: &str) -> Scene {
    let base = "[particles]\ncount = 600\n[container]\npacking_fraction = 0.85\n\
                [initial]\nseed = 3\n[protocol]\ngamma = 2.5\nduration = 1.0\n";
    // Later tables of the same name are merged key by key.
    let mut doc: toml::Table = toml::from_str(base).unwrap();
    let more: toml::Table = toml::from_str(extra).unwrap();
    for (k, v) in more {
        match (doc.get_mut(&k), v) {
            (Some(toml::Value::Table(t)), toml::Value::Table(m)) => t.extend(m),
            (_, v) => {
                doc.insert(k, v);
            }
        }
    }
    Scene::from_toml(&toml::to_string(&doc).unwrap(), "fingerprint").unwrap()
}

fn hash(h: &mut u64, v: &[f64]) {
    for x in v {
        *h = (*h ^ x.to_bits()).wrapping_mul(0x100000001b3);
    }
}

fn fingerprint(e: &dyn Dynamics) -> u64 {
    let mut h = 0xcbf29ce484222325u64;
    let s = e.state();
    let l = e.loads();
    for v in [&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz] {
        hash(&mut h, v);
    }
    for v in [&l.fx, &l.fy, &l.fz, &l.tx, &l.ty, &l.tz] {
        hash(&mut h, v);
    }
    let st = e.last_stats();
    hash(
        &mut h,
        &[
            st.pair_contacts as f64,
            st.wall_contacts as f64,
            st.max_overlap,
            st.power_in,
            st.dissipation,
            st.elastic_energy,
        ],
    );
    h
}

fn main() {
    let steps: u64 = std::env::args()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(6000);
    for (name, extra) in VARIANTS {
        let s = scene(extra);
        let state = initial_state(&s).unwrap();
        let mut line = format!("{name:32}");
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (a, b, totals) = pool.install(|| {
                let start = Start::Fresh {
                    state: &state,
                    step: 0,
                };
                let mut e = build(&s, start, 2.5).unwrap();
                let a = fingerprint(e.as_ref());
                // Uneven calls, so observed and unobserved passes interleave.
                for k in 0..steps / 100 {
                    e.advance(1 + k % 7 * 31).unwrap();
                }
                let t = e.take_totals();
                let b = fingerprint(e.as_ref());
                (a, b, t)
            });
            line += &format!(
                " {threads}t {a:016x} {b:016x} {:016x}",
                totals.energy_injected.to_bits()
                    ^ totals.energy_dissipated.to_bits().rotate_left(1)
            );
        }
        println!("{line}");
    }
}
