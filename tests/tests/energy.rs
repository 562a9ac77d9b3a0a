//! The elastic limit (docs/physics.md §6): with no damping, no friction, no gravity and
//! static plates, velocity Verlet keeps the total energy of a dense periodic gas in a
//! bounded band with no drift, and conserves the horizontal momentum to round-off
//! (pair forces are exactly antisymmetric and the plates push only along z).

use simulate::engine::Dynamics;
use simulate::init::initial_state;
use tests::{engine, scene};

/// 300 spheres at ρ = 0.6 in the reference 1.75 σ gap, undamped and frictionless.
fn scene_text(steps_per_contact: f64) -> String {
    format!(
        r#"
gravity = 0.0
[particles]
count = 300
[container]
packing_fraction = 0.6
[contact]
contact_time = 5.0e-4
damping = 0.0
tangential = "none"
[integration]
steps_per_contact = {steps_per_contact}
[initial]
seed = 11
velocity_rms = 0.05
[protocol]
gamma = 0.0
duration = 1000.0
"#
    )
}

/// Kinetic plus elastic energy (J), horizontal momentum (kg m/s) and the scale of the
/// momentum sums, Σ m |v| per axis, at the current step.
fn energy_and_momentum(e: &dyn Dynamics, mass: f64) -> (f64, [f64; 2], f64) {
    let s = e.state();
    let kinetic: f64 = (0..s.len())
        .map(|i| 0.5 * mass * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i]))
        .sum();
    let px: f64 = s.vx.iter().map(|v| mass * v).sum();
    let py: f64 = s.vy.iter().map(|v| mass * v).sum();
    let scale =
        s.vx.iter()
            .chain(&s.vy)
            .map(|v| mass * v.abs())
            .sum::<f64>()
            / 2.0;
    (kinetic + e.last_stats().elastic_energy, [px, py], scale)
}

struct Run {
    /// (max − min) of the sampled total energy over E₀.
    band: f64,
    /// (mean of the last tenth − mean of the first tenth) over E₀.
    drift: f64,
    /// Worst |ΔP_x|, |ΔP_y| over Σ m |v|.
    momentum: f64,
    /// Mean number of pair contacts at a sampled step.
    contacts: f64,
    /// (ω₀ dt)², the scale of Verlet's energy error in one contact.
    verlet_scale: f64,
}

/// Runs `steps` steps, sampling every `every` steps.
fn run(steps_per_contact: f64, steps: u64, every: u64) -> Run {
    let s = scene(&scene_text(steps_per_contact));
    assert_eq!(s.pair.equivalent_damping(), 0.0);
    let mut e = engine(&s, &initial_state(&s).unwrap());
    let (e0, p0, scale) = energy_and_momentum(e.as_ref(), s.mass);
    let samples = (steps / every) as usize;
    let mut energies = Vec::with_capacity(samples);
    let (mut worst_p, mut contacts) = (0.0f64, 0);
    let t0 = std::time::Instant::now();
    for _ in 0..samples {
        e.advance(every).unwrap();
        let (energy, p, _) = energy_and_momentum(e.as_ref(), s.mass);
        energies.push(energy);
        worst_p = worst_p.max((p[0] - p0[0]).abs()).max((p[1] - p0[1]).abs());
        contacts += e.last_stats().pair_contacts;
    }
    let tenth = samples / 10;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let blocks: Vec<String> = energies
        .chunks(tenth)
        .map(|c| format!("{:+.2e}", (mean(c) - e0) / e0))
        .collect();
    let first = mean(&energies[..tenth]);
    let last = mean(&energies[samples - tenth..]);
    let (lo, hi) = energies
        .iter()
        .fold((e0, e0), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    let omega0_dt = s.pair.omega0() * s.dt;
    let r = Run {
        band: (hi - lo) / e0,
        drift: (last - first) / e0,
        momentum: worst_p / scale,
        contacts: contacts as f64 / samples as f64,
        verlet_scale: omega0_dt * omega0_dt,
    };
    println!(
        "{steps} steps at {steps_per_contact} steps/contact ({:.0} s simulated, {:.1} s wall): E0 = {e0:.6e} J, \
         band (max−min)/E0 = {:.3e}, drift (last tenth − first tenth)/E0 = {:+.3e}, (ω0 dt)² = {:.3e}, \
         worst |ΔP|/Σm|v| = {:.3e}, mean pair contacts {:.1}",
        steps as f64 * s.dt,
        t0.elapsed().as_secs_f64(),
        r.band,
        r.drift,
        r.verlet_scale,
        r.momentum,
        r.contacts
    );
    println!(
        "  energy of each tenth, (mean − E0)/E0: {}",
        blocks.join(" ")
    );
    r
}

/// `steps`: the run's length, which sets how far the collision errors may have wandered.
fn check(r: &Run, steps: u64) {
    // The gas really collides: ~15 contacts at any time, ~3·10⁵ collisions per 10⁶ steps.
    assert!(
        r.contacts > 5.0,
        "only {:.1} contacts: the test exercises nothing",
        r.contacts
    );
    // Each collision changes the energy by a little, with either sign (seeds 11–13 at 50,
    // 100 and 200 steps/contact drift both ways), so the total wanders like a random walk.
    // Bound: half of Verlet's error scale (ω0 dt)² (2.0e-3 at 50 steps/contact) per 10⁶
    // steps, growing as √steps. A force one step late would gain ~ω0 dt ≈ 0.06 of each
    // collision's energy and heat the gas far past this.
    let bound = 0.5 * r.verlet_scale * (steps as f64 / 1e6).sqrt();
    assert!(r.band < bound, "energy band {:.3e} ≥ {bound:.3e}", r.band);
    assert!(
        r.drift.abs() < bound,
        "energy drift {:+.3e}, |·| ≥ {bound:.3e}",
        r.drift
    );
    // Round-off: every step rounds each velocity update by ~1e-16 relative, and these
    // random-walk to ~1e-14 over 10⁶ steps; one unbalanced contact would show at ~1e-2.
    assert!(
        r.momentum < 1e-12,
        "horizontal momentum changed by {:.3e} of Σ m|v|",
        r.momentum
    );
}

#[test]
fn elastic_gas_keeps_energy_in_a_band_and_momentum_exactly() {
    check(&run(50.0, 1_000_000, 10), 1_000_000);
}

/// Ten times longer (100 s simulated, about 3 minutes): the energy may wander only as
/// far as a random walk of the collision errors goes, not drift.
#[test]
#[ignore]
fn elastic_gas_energy_long_run() {
    check(&run(50.0, 10_000_000, 100), 10_000_000);
}
