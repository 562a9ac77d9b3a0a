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
//! Then plays two horizon rules against the same steps: a particle found free at a step
//! sleeps for as many steps as the rule allows (no plate within reach of its vertical
//! speed plus the plate's, under gravity and the plate's largest acceleration; no
//! neighbour within reach of its speed plus a bound on the neighbour's: the largest speed
//! in the layer, or the largest among its own neighbours), capped at 50 steps, and is
//! looked at again when it wakes. Neither bound is a proof (a contact can speed a
//! neighbour up past it), so the steps are checked afterwards: a sleep that overlaps a
//! contact of the sleeper is a violation. Prints the share of particle-steps each rule
//! lets sleep and its violations.
//!
//! `free_flight N GAMMA WARM_STEPS STEPS` (run from the workspace root; 1 thread).

use simulate::boundary::{PeriodicBox, Side};
use simulate::engine::build;
use simulate::init::initial_state;
use simulate::neighbors::{INDEX_MASK, NeighborList};
use simulate::scene::Scene;

mod reference;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = a.first().and_then(|v| v.parse().ok()).unwrap_or(2000);
    let gamma: f64 = a.get(1).and_then(|v| v.parse().ok()).unwrap_or(1.85);
    let warm: u64 = a.get(2).and_then(|v| v.parse().ok()).unwrap_or(200_000);
    let steps: usize = a.get(3).and_then(|v| v.parse().ok()).unwrap_or(20_000);
    let scene = reference::scene(n, |_| {});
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
    let mut free_at = vec![false; n * steps];
    let mut rules = [
        Rule::new("largest speed in the layer", n),
        Rule::new("largest speed among the neighbours", n),
    ];
    let mut near: Vec<Vec<u32>> = vec![Vec::new(); n];
    let (sigma, r) = (scene.diameter, 0.5 * scene.diameter);
    let side = match scene.boundary {
        simulate::scene::Boundary::Periodic { lx, ly } => PeriodicBox::new(lx, ly),
        _ => panic!("the reference scene is periodic"),
    };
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
    let drive = e.drive();
    let (amp, omega) = (scene.amplitude(gamma), scene.omega);
    let (plate_speed, plate_acc) = (amp * omega, amp * omega * omega);
    for step in 0..steps {
        e.advance(1).unwrap();
        let l = e.loads();
        let st = e.state();
        // Neighbours within 1.5 σ, every 25 steps (a pair closes by at most ≈ 0.4 σ in the
        // 75 steps a list and a sleep can span at the layer's speeds).
        if step % 25 == 0 {
            near = neighbours(&st, &side, 1.5 * sigma);
        }
        let speed: Vec<f64> = (0..n)
            .map(|i| (st.vx[i].powi(2) + st.vy[i].powi(2) + st.vz[i].powi(2)).sqrt())
            .collect();
        let v_max = speed.iter().copied().fold(0.0, f64::max);
        let (plate_z, _, _) = drive.at(e.time());
        touching_pairs += e.last_stats().pair_contacts;
        plate += e.last_stats().wall_contacts;
        let spins = !l.tx.is_empty();
        for i in 0..n {
            let torque_free = !spins || (l.tx[i] == 0.0 && l.ty[i] == 0.0 && l.tz[i] == 0.0);
            if l.fx[i] == 0.0 && l.fy[i] == 0.0 && l.fz[i] == gravity && torque_free {
                free_at[step * n + i] = true;
                free += 1;
                run_len[i] += 1;
            } else {
                end_run(run_len[i], &mut free_steps_in_runs_of);
                run_len[i] = 0;
            }
        }
        for (k, rule) in rules.iter_mut().enumerate() {
            for i in 0..n {
                if rule.wake[i] > step || !free_at[step * n + i] {
                    continue;
                }
                // Plates: the gap to the nearer one closes at most at |v_z| + A ω, with
                // gravity and the plate's acceleration A ω² on top.
                let d = (st.z[i] - plate_z - r).min(plate_z + scene.gap - st.z[i] - r);
                let mut tau = reach(d, st.vz[i].abs() + plate_speed, scene.gravity + plate_acc);
                // The neighbours' speed bound: the layer's largest, or their own largest.
                let bound = if k == 0 {
                    v_max
                } else {
                    near[i]
                        .iter()
                        .map(|&m| speed[m as usize])
                        .fold(0.0, f64::max)
                };
                for &j in &near[i] {
                    let gap = distance(&st, &side, i, j as usize) - sigma;
                    tau = tau.min(gap / (speed[i] + bound));
                }
                let sleep = ((tau / scene.dt).floor() as usize).min(50);
                if sleep > 0 {
                    rule.slept += sleep.min(steps - 1 - step) as u64;
                    rule.sleeps.push((i as u32, step as u32, sleep as u32));
                    rule.wake[i] = step + sleep + 1;
                }
            }
        }
    }
    // Runs still open at the end are cut by the window: counted at their length so far
    // (which biases the long tail down, so the figures below are a lower bound there).
    for &len in &run_len {
        end_run(len, &mut free_steps_in_runs_of);
    }
    let total = (n * steps) as f64;
    for rule in &mut rules {
        for &(i, s0, len) in &rule.sleeps {
            let (i, s0, len) = (i as usize, s0 as usize, len as usize);
            if (s0 + 1..=(s0 + len).min(steps - 1)).any(|s| !free_at[s * n + i]) {
                rule.violations += 1;
            }
        }
    }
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
    for rule in &rules {
        println!(
            "rule \"{}\": {:.1} % of particle-steps asleep, {} sleeps, {} of them overlapping a contact ({:.2} %)",
            rule.name,
            100.0 * rule.slept as f64 / total,
            rule.sleeps.len(),
            rule.violations,
            100.0 * rule.violations as f64 / rule.sleeps.len().max(1) as f64
        );
    }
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

/// A horizon rule's bookkeeping.
struct Rule {
    name: &'static str,
    /// First step at which each particle is looked at again.
    wake: Vec<usize>,
    /// (particle, step, length) of every sleep.
    sleeps: Vec<(u32, u32, u32)>,
    slept: u64,
    violations: u64,
}

impl Rule {
    fn new(name: &'static str, n: usize) -> Self {
        Rule {
            name,
            wake: vec![0; n],
            sleeps: Vec::new(),
            slept: 0,
            violations: 0,
        }
    }
}

/// Time for a gap d to close at speed w with acceleration a: d = w τ + a τ²/2.
fn reach(d: f64, w: f64, a: f64) -> f64 {
    if d <= 0.0 {
        return 0.0;
    }
    2.0 * d / (w + (w * w + 2.0 * a * d).sqrt())
}

/// Every particle's neighbours within `cut` in 3D: the engine's neighbour list (in-plane
/// distance below `cut`), narrowed to the 3D distance.
fn neighbours(st: &simulate::engine::State, side: &PeriodicBox, cut: f64) -> Vec<Vec<u32>> {
    let mut list = NeighborList::default();
    list.build(side, &st.x, &st.y, cut);
    (0..st.len())
        .map(|i| {
            list.of(i)
                .iter()
                .map(|&e| e & INDEX_MASK)
                .filter(|&j| distance(st, side, i, j as usize) < cut)
                .collect()
        })
        .collect()
}

/// Distance between the centres of i and j (minimum image in the plane).
fn distance(st: &simulate::engine::State, side: &PeriodicBox, i: usize, j: usize) -> f64 {
    let (dx, dy) = side.separation(st.x[i] - st.x[j], st.y[i] - st.y[j]);
    let dz = st.z[i] - st.z[j];
    (dx * dx + dy * dy + dz * dz).sqrt()
}
