//! Hard scenes: each either runs without blowing up or is refused with a message that
//! names the key and the reason. A run that must survive is checked for finite values
//! and for every centre between the plates at the end, and for evidence that the hard
//! part was really exercised.

use simulate::engine::{Dynamics, Start, State, Unstable, build};
use simulate::init::initial_state;
use simulate::scene::{Boundary, RawScene, Scene};
use tests::{SIGMA, workspace};

/// The reference steel scene (data/scenes/steel.toml) as raw keys, to be edited.
fn reference() -> RawScene {
    let text = std::fs::read_to_string(workspace().join("data/scenes/steel.toml")).unwrap();
    toml::from_str(&text).unwrap()
}

fn resolve(raw: &RawScene, name: &str) -> Scene {
    Scene::from_raw(raw, name).unwrap_or_else(|e| panic!("{e}"))
}

fn kinetic(s: &State, mass: f64) -> f64 {
    (0..s.len())
        .map(|i| 0.5 * mass * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i]))
        .sum()
}

/// What a run did.
struct Ran {
    engine: Box<dyn Dynamics>,
    kinetic_start: f64,
    kinetic_max: f64,
    kinetic_end: f64,
    pair_contacts: u64,
    wall_contacts: u64,
    injected: f64,
    largest_overlap: f64,
    seconds: f64,
}

/// Runs `periods` drive periods from the scene's initial condition, sampling the
/// kinetic energy 20 times a period; panics with the engine's message if it blows up.
fn run(s: &Scene, periods: f64, name: &str) -> Ran {
    try_run(s, periods, name).unwrap_or_else(|(err, _)| panic!("{name} blew up: {err}"))
}

/// As [`run`], or the engine's error and the rms speed (m/s) at the last sample before it.
fn try_run(s: &Scene, periods: f64, name: &str) -> Result<Ran, (Unstable, f64)> {
    let start = initial_state(s).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut e = build(
        s,
        Start::Fresh {
            state: &start,
            step: 0,
        },
        s.protocol.initial_gamma(),
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    let kinetic_start = kinetic(&start, s.mass);
    let (mut kinetic_max, mut kinetic_last) = (kinetic_start, kinetic_start);
    let (mut pair_contacts, mut wall_contacts) = (0, 0);
    let steps = (periods * s.steps_per_period()).round() as u64;
    let every = (s.steps_per_period() / 20.0).round() as u64;
    let t0 = std::time::Instant::now();
    let mut done = 0;
    while done < steps {
        let k = every.min(steps - done);
        for _ in 0..k {
            if let Err(err) = e.advance(1) {
                return Err((err, (2.0 * kinetic_last / (s.mass * s.count as f64)).sqrt()));
            }
            let st = e.last_stats();
            pair_contacts += st.pair_contacts;
            wall_contacts += st.wall_contacts;
        }
        done += k;
        kinetic_last = kinetic(&e.state(), s.mass);
        kinetic_max = kinetic_max.max(kinetic_last);
    }
    let totals = e.take_totals();
    let r = Ran {
        kinetic_start,
        kinetic_max,
        kinetic_end: kinetic(&e.state(), s.mass),
        pair_contacts,
        wall_contacts,
        injected: totals.energy_injected,
        largest_overlap: totals.max_overlap,
        seconds: t0.elapsed().as_secs_f64(),
        engine: e,
    };
    println!(
        "{name}: N = {}, {steps} steps ({:.3} s simulated) in {:.1} s; kinetic energy start {:.3e} J, max {:.3e} J, end {:.3e} J; \
         {:.1} pair and {:.1} wall contacts per step; energy injected {:.3e} J; largest overlap {:.4} σ",
        s.count,
        steps as f64 * s.dt,
        r.seconds,
        r.kinetic_start,
        r.kinetic_max,
        r.kinetic_end,
        r.pair_contacts as f64 / steps as f64,
        r.wall_contacts as f64 / steps as f64,
        r.injected,
        r.largest_overlap / s.diameter
    );
    assert_sound(s, r.engine.as_ref(), name);
    Ok(r)
}

/// Every value finite and every centre strictly between the plates.
fn assert_sound(s: &Scene, e: &dyn Dynamics, name: &str) {
    let st = e.state();
    let (plate, _, _) = e.drive().at(e.time());
    let arrays = [
        &st.x, &st.y, &st.z, &st.vx, &st.vy, &st.vz, &st.wx, &st.wy, &st.wz,
    ];
    assert!(
        arrays.iter().all(|a| a.iter().all(|v| v.is_finite())),
        "{name}: non-finite state"
    );
    for (i, &z) in st.z.iter().enumerate() {
        assert!(
            z > plate && z < plate + s.gap,
            "{name}: particle {i} at z = {z:e} is outside the plates [{plate:e}, {:e}]",
            plate + s.gap
        );
    }
}

/// The message of a scene that must be refused.
fn refusal(raw: &RawScene, name: &str) -> String {
    match Scene::from_raw(raw, name) {
        Ok(_) => panic!("{name} was accepted"),
        Err(e) => {
            let message = e.to_string();
            println!("{name} refused:\n{message}");
            message
        }
    }
}

#[test]
fn gamma_10_drives_the_layer_hard_without_blowing_up() {
    let mut raw = reference();
    raw.particles.count = Some(200);
    raw.protocol.gamma = Some(10.0);
    let s = resolve(&raw, "Γ = 10");
    let r = run(&s, 3.0, "Γ = 10");
    // Really driven: the plates hit the layer and it heated far above its start.
    assert!(r.wall_contacts > 0 && r.injected > 0.0);
    assert!(
        r.kinetic_max > 10.0 * r.kinetic_start,
        "kinetic energy only reached {:.3e} J",
        r.kinetic_max
    );
}

#[test]
fn nearly_elastic_layer_survives_a_long_run() {
    // The reference scene with γ_n = 0.1 1/s (e = 0.99997); its friction (μ = 0.5,
    // γ_t = 100 1/s) still dissipates, and the layer settles at v_rms ≈ 0.13 m/s.
    let mut raw = reference();
    raw.particles.count = Some(100);
    raw.contact.damping = Some(0.1);
    let s = resolve(&raw, "γ_n = 0.1 1/s");
    assert!(s.pair.restitution > 0.9999, "e = {}", s.pair.restitution);
    let r = run(&s, 1.2 * s.frequency, "γ_n = 0.1 1/s");
    assert!(r.wall_contacts > 0 && r.pair_contacts > 0 && r.injected > 0.0);
}

#[test]
fn nearly_elastic_and_frictionless_layer_runs_or_stops_clearly() {
    // γ_n = 0.1 1/s and γ_t = γ_n/2: almost nothing dissipates, so the plates heat the
    // layer without a bound the 0.5 ms spring can hold (measured: v_rms 0.15 → 0.26 m/s in
    // 0.3 s, still rising with a 0.1 ms spring at 2 s). The run must then stop with a
    // message naming the limit and the remedy, not produce garbage.
    let mut raw = reference();
    raw.particles.count = Some(100);
    raw.contact.damping = Some(0.1);
    raw.contact.tangential_damping = None;
    let s = resolve(&raw, "γ_n = 0.1, γ_t = 0.05 1/s");
    match try_run(&s, 1.2 * s.frequency, "γ_n = 0.1, γ_t = 0.05 1/s") {
        Ok(r) => assert!(r.wall_contacts > 0 && r.pair_contacts > 0),
        Err((err, v_rms)) => {
            let message = err.to_string();
            println!(
                "γ_n = 0.1, γ_t = 0.05 1/s: stopped at t = {:.3} s with v_rms = {v_rms:.3} m/s: {message}",
                err.time
            );
            assert!(
                message.contains("max_overlap_diameters") && message.contains("contact_time"),
                "{message}"
            );
            // It stopped because the layer really heated (the start is 0.035 m/s rms).
            assert!(
                v_rms > 0.1,
                "stopped at v_rms = {v_rms:.3} m/s without heating"
            );
        }
    }
}

#[test]
fn overdamped_contact_is_refused() {
    let mut raw = reference();
    raw.contact.contact_time = None;
    raw.contact.stiffness = Some(327.0);
    raw.contact.damping = Some(1.0e5);
    let message = refusal(&raw, "overdamped");
    assert!(message.contains("overdamped"), "{message}");
    assert!(message.contains("contact.damping"), "{message}");
}

#[test]
fn densest_random_start_runs_a_period() {
    let mut raw = reference();
    raw.particles.count = Some(500);
    raw.container.packing_fraction = Some(0.95);
    let s = resolve(&raw, "ρ = 0.95");
    assert!((s.packing_fraction - 0.95).abs() < 1e-12 && (s.gap / s.diameter - 1.75).abs() < 1e-12);
    let r = run(&s, 1.0, "ρ = 0.95");
    assert!(r.pair_contacts > 0 && r.wall_contacts > 0);
}

#[test]
fn single_sphere_needs_an_explicit_box() {
    let mut raw = reference();
    raw.particles.count = Some(1);
    let message = refusal(&raw, "N = 1 with packing_fraction");
    assert!(
        message.contains("container.box_x") && message.contains("2(σ + skin)"),
        "{message}"
    );
    raw.container.packing_fraction = None;
    raw.container.box_x = Some(5.0 * SIGMA);
    raw.container.box_y = Some(5.0 * SIGMA);
    let s = resolve(&raw, "N = 1 in a 5 σ box");
    let r = run(&s, 2.0, "N = 1 in a 5 σ box");
    // At Γ = 1.85 the lone sphere bounces off the plates.
    assert!(r.wall_contacts > 0 && r.pair_contacts == 0);
}

#[test]
fn circular_cell_of_2000_keeps_every_sphere_inside() {
    let mut raw = reference();
    raw.container.side = Some("circular".into());
    let s = resolve(&raw, "circular N = 2000");
    let Boundary::Circular { diameter } = s.boundary else {
        panic!("not circular")
    };
    let r = run(&s, 2.0, "circular N = 2000");
    let st = r.engine.state();
    let radius = s.diameter / 2.0;
    let mut touching = 0;
    for i in 0..st.len() {
        let reach = (st.x[i] * st.x[i] + st.y[i] * st.y[i]).sqrt() + radius;
        // Inside, up to the overlap the run would have stopped at.
        assert!(
            reach < diameter / 2.0 + s.max_overlap,
            "particle {i} reaches r = {:.4} σ past the wall",
            reach / s.diameter
        );
        touching += usize::from(reach > diameter / 2.0);
    }
    println!(
        "circular N = 2000: {touching} spheres touch the side wall at the end (cell {:.2} σ)",
        diameter / s.diameter
    );
    // The rim is really in use.
    assert!(touching > 0, "no sphere touches the side wall");
}
