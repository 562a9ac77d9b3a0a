//! Bit-level fingerprints of short runs of scene variants that together use every contact
//! part (linear and Hertz springs; viscous, Tsuji and viscoelastic damping; the clamp;
//! Coulomb-viscous friction and the tangential spring; both rolling resistances), both
//! side boundaries and both kernels (monomorphized and dispatched per contact), each on
//! 1 and 2 threads. A change to the engine or the contact laws that should not move any
//! trajectory must leave every line unchanged. Shared by the `fingerprint` example of
//! `simulate` (which prints them) and the `fingerprints` test (which compares them with
//! `data/golden/fingerprints.txt`).

use simulate::engine::{Dynamics, Start, build, build_with};
use simulate::init::initial_state;
use simulate::scene::Scene;

/// One variant: its name, the tables it adds to the base scene, and whether it runs the
/// dispatched (composite) kernel even when its law has a monomorphized one.
pub struct Variant {
    pub name: &'static str,
    pub tables: &'static str,
    pub composite: bool,
}

const fn variant(name: &'static str, tables: &'static str) -> Variant {
    Variant {
        name,
        tables,
        composite: false,
    }
}

pub const VARIANTS: [Variant; 13] = [
    variant("periodic friction", "[contact]\nfriction = 0.5\n"),
    variant(
        "periodic frictionless",
        "[contact]\ntangential = \"none\"\ndamping = 200.0\n",
    ),
    variant(
        "circular friction",
        "[container]\nside = \"circular\"\npacking_fraction = 0.8\n[contact]\nfriction = 0.5\n",
    ),
    variant(
        "circular frictionless undamped",
        "[container]\nside = \"circular\"\npacking_fraction = 0.8\n[contact]\ntangential = \"none\"\ndamping = 0.0\n",
    ),
    variant(
        "periodic friction clamped",
        "[contact]\nfriction = 0.5\nno_attraction = true\n",
    ),
    variant(
        "periodic frictionless clamped",
        "[contact]\ntangential = \"none\"\nno_attraction = true\n",
    ),
    Variant {
        name: "periodic friction composite",
        tables: "[contact]\nfriction = 0.5\n",
        composite: true,
    },
    variant(
        "periodic hertz tsuji",
        "[contact]\nnormal = \"hertz\"\ndamping_model = \"tsuji\"\nrestitution = 0.9\n",
    ),
    variant(
        "periodic hertz viscoelastic none",
        "[contact]\nnormal = \"hertz\"\ndamping_model = \"viscoelastic\"\nrestitution = 0.9\ntangential = \"none\"\nno_attraction = true\n",
    ),
    variant(
        "periodic rolling viscous",
        "[contact]\nrolling = \"viscous\"\nrolling_damping = 50.0\n",
    ),
    variant(
        "periodic rolling constant",
        "[contact]\nrolling = \"constant_torque\"\nrolling_friction = 0.02\n",
    ),
    variant("periodic spring", "[contact]\ntangential = \"spring\"\n"),
    variant(
        "circular hertz spring rolling",
        "[container]\nside = \"circular\"\npacking_fraction = 0.8\n[contact]\nnormal = \"hertz\"\ntangential = \"spring\"\nrolling = \"constant_torque\"\nrolling_friction = 0.02\n[contact.side_wall]\nrestitution = 0.8\n",
    ),
];

/// The base scene (600 spheres, a dense driven layer) with `tables` merged in.
pub fn scene(tables: &str) -> Scene {
    let base = "[particles]\ncount = 600\n[container]\npacking_fraction = 0.85\n\
                [initial]\nseed = 3\n[protocol]\ngamma = 2.5\nduration = 1.0\n";
    // Later tables of the same name are merged key by key.
    let mut doc: toml::Table = toml::from_str(base).unwrap();
    let more: toml::Table = toml::from_str(tables).unwrap();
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

/// FNV-1a over every bit of the state, loads and last step's statistics.
pub fn fingerprint(e: &dyn Dynamics) -> u64 {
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

/// One line per variant: for 1 and 2 threads, the fingerprint at step 0, after about
/// 0.9 `steps` steps (`steps`/100 calls of uneven length, so observed and unobserved
/// passes interleave), and of the energy totals over them.
pub fn lines(steps: u64) -> Vec<String> {
    VARIANTS
        .iter()
        .map(|v| {
            let s = scene(v.tables);
            let state = initial_state(&s).unwrap();
            let mut line = format!("{:32}", v.name);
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
                    let mut e = if v.composite {
                        build_with(&s, start, 2.5, true)
                    } else {
                        build(&s, start, 2.5)
                    }
                    .unwrap();
                    let a = fingerprint(e.as_ref());
                    for k in 0..steps / 100 {
                        e.advance(1 + k % 7 * 31).unwrap();
                    }
                    let t = e.take_totals();
                    (a, fingerprint(e.as_ref()), t)
                });
                line += &format!(
                    " {threads}t {a:016x} {b:016x} {:016x}",
                    totals.energy_injected.to_bits()
                        ^ totals.energy_dissipated.to_bits().rotate_left(1)
                );
            }
            line
        })
        .collect()
}
