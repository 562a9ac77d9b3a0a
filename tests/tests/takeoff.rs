//! Take-off from a vibrating plate (docs/physics.md §6): a sphere resting on the bottom
//! plate leaves it when the plate's acceleration first drops below −g, at drive phase
//! sin(ωt + φ) = 1/Γ; with Γ < 1 it never leaves.
//!
//! The drive starts at phase φ = −π/2: the plate is at its lowest point with zero
//! velocity and zero jerk, and pushes up with Γ g. The sphere starts at the static
//! overlap of that effective gravity, g(1 + Γ), so it starts in equilibrium with the
//! plate instead of bouncing on it.

use simulate::scene::Scene;
use std::f64::consts::FRAC_PI_2;
use tests::{SIGMA, blank_state, engine, small_box};

fn one_sphere(gamma: f64) -> Scene {
    small_box(
        1,
        5.0,
        None,
        gamma,
        &format!(
            "[drive]\nphase = {:?}\n\
             [contact]\ncontact_time = 5.0e-4\ndamping = 200.0\ntangential = \"none\"",
            -FRAC_PI_2
        ),
    )
}

/// Overlap with the bottom plate (m) at every step for `periods` drive periods, with
/// the times (s), and the scene.
fn ride(gamma: f64, periods: f64) -> (Vec<f64>, Vec<f64>, Scene) {
    let s = one_sphere(gamma);
    let r = s.diameter / 2.0;
    let mut st = blank_state(&s);
    let plate = s.amplitude(gamma) * s.phase.sin();
    let rest = s.mass * s.gravity * (1.0 + gamma) / s.plates.secant_stiffness();
    st.x = vec![2.5 * SIGMA];
    st.y = vec![2.5 * SIGMA];
    st.z = vec![plate + r - rest];
    let mut e = engine(&s, &st);
    let overlap = |e: &dyn simulate::engine::Dynamics| {
        let (plate, _, _) = e.drive().at(e.time());
        r - (e.state().z[0] - plate)
    };
    let (mut t, mut d) = (vec![0.0], vec![overlap(e.as_ref())]);
    for _ in 0..(periods * s.steps_per_period()) as u64 {
        e.advance(1).unwrap();
        t.push(e.time());
        d.push(overlap(e.as_ref()));
    }
    (t, d, s)
}

/// Drive phase ωt + φ (rad) at which the sphere first leaves the bottom plate, by linear
/// interpolation of the overlap between the last step in contact and the first out.
fn takeoff_phase(gamma: f64) -> f64 {
    let (t, d, s) = ride(gamma, 1.0);
    assert!(d[0] > 0.0, "the sphere must start pressed into the plate");
    let k = d
        .iter()
        .position(|&x| x <= 0.0)
        .expect("the sphere left the plate within a period");
    let f = d[k - 1] / (d[k - 1] - d[k]);
    let time = t[k - 1] + f * (t[k] - t[k - 1]);
    s.omega * time + s.phase
}

fn check_takeoff(gamma: f64) {
    let measured = takeoff_phase(gamma);
    let expected = (1.0 / gamma).asin();
    let error = (measured - expected).to_degrees();
    println!(
        "Γ = {gamma}: take-off at drive phase {:.3}° (sin = {:.5}), analytic arcsin(1/Γ) = {:.3}°, error {error:+.3}°",
        measured.to_degrees(),
        measured.sin(),
        expected.to_degrees()
    );
    // The soft plate spring lags the rigid-plate answer by about (ω/ω₀)² ≈ 0.7 % of the
    // overlap and the dashpot by γ_n ω/ω₀² ≈ 0.2°, and a step is 0.22°: 1° bounds them.
    assert!(
        error.abs() < 1.0,
        "take-off at Γ = {gamma} is {error:+.3}° off arcsin(1/Γ)"
    );
}

#[test]
fn leaves_the_plate_at_sin_phase_one_half_for_gamma_2() {
    check_takeoff(2.0);
}

#[test]
fn leaves_the_plate_at_sin_phase_one_third_for_gamma_3() {
    check_takeoff(3.0);
}

#[test]
fn stays_on_the_plate_for_gamma_0_8() {
    let gamma = 0.8;
    let periods = 5.0;
    let (_, d, s) = ride(gamma, periods);
    let least = d.iter().copied().fold(f64::INFINITY, f64::min);
    // The overlap is smallest at the plate's top, where effective gravity is g(1 − Γ).
    let quasi_static = s.mass * s.gravity * (1.0 - gamma) / s.plates.secant_stiffness();
    println!(
        "Γ = {gamma}: smallest overlap over {periods} periods {least:.4e} m, quasi-static m g (1 − Γ)/k_n = {quasi_static:.4e} m"
    );
    assert!(least > 0.0, "the sphere left the plate at Γ = {gamma}");
    // It really rode the plate: at the top the overlap shrinks to the quasi-static value
    // within 10 % (the spring amplifies the Γ term by 1/(1 − (ω/ω₀)²), −3 % here, and
    // the small start transient adds ±3 %).
    assert!(
        (least / quasi_static - 1.0).abs() < 0.1,
        "smallest overlap {least:.4e} m is not the quasi-static {quasi_static:.4e} m"
    );
    let steps_per_period = s.steps_per_period() as usize;
    assert!(
        d.len() > 4 * steps_per_period,
        "ran {} steps, fewer than 4 periods",
        d.len()
    );
}
