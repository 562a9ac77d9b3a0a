//! Unequal spheres (a polydisperse layer's per-particle diameters) against the analytic
//! linear spring-dashpot with the pair's own effective mass (docs/physics.md §2): k_n and
//! γ_n are the same for every pair, as in LAMMPS `gran/hooke`, so an unequal pair's
//! contact time and restitution follow m_eff = m₁m₂/(m₁+m₂), and a sphere on a plate
//! follows its own mass. Also: a monodisperse engine is not changed by the sized
//! stages (a layer whose diameters are all σ gives the monodisperse bits).

use simulate::contact::linear::spring_dashpot;
use simulate::engine::{Dynamics, State};
use simulate::scene::Scene;
use tests::{SIGMA, blank_state, engine, small_box};

/// Head-on approach speed, m/s.
const U: f64 = 0.1;

/// Two spheres (or one above the plate) without gravity, at `steps_per_contact` of the
/// reference pair.
fn isolated(count: usize, steps_per_contact: f64, diameters: Vec<f64>) -> Scene {
    let mut s = small_box(
        count,
        20.0,
        Some(0.0),
        0.0,
        &format!(
            "[contact]\ncontact_time = 5.0e-4\ndamping = 200.0\ntangential = \"none\"\n\
             [integration]\nsteps_per_contact = {steps_per_contact:?}"
        ),
    );
    s.diameters = diameters;
    s
}

/// Time at which `values` crosses `level` (linear interpolation), from index `from`.
fn crossing(t: &[f64], v: &[f64], level: f64, from: usize) -> (f64, usize) {
    (from.max(1)..v.len())
        .find_map(|k| {
            let (a, b) = (v[k - 1] - level, v[k] - level);
            (a.signum() != b.signum()).then(|| (t[k - 1] + a / (a - b) * (t[k] - t[k - 1]), k))
        })
        .expect("the contact opens and closes")
}

struct Measured {
    restitution: f64,
    contact_time: f64,
    /// Total x momentum before and after (pair), kg m/s.
    momentum: (f64, f64),
}

/// A head-on collision of spheres of diameters `d` at relative speed [`U`]; the first
/// touch falls `offset` of a step after a step.
fn pair(d: [f64; 2], offset: f64, steps_per_contact: f64) -> Measured {
    let s = isolated(2, steps_per_contact, d.to_vec());
    let contact = 0.5 * (d[0] + d[1]);
    let t_touch = 2.0 * s.pair.contact_time + offset * s.dt;
    let mid = 10.0 * SIGMA;
    let mut st: State = blank_state(&s);
    let gap0 = U * t_touch;
    let masses = d.map(|di| s.mass * (di / s.diameter).powi(3));
    // Centre-of-mass frame: v₁ m₁ + v₂ m₂ = 0 with v₁ − v₂ = U.
    let total = masses[0] + masses[1];
    st.x = vec![mid - (contact + gap0) / 2.0, mid + (contact + gap0) / 2.0];
    st.y = vec![mid, mid];
    st.z = vec![0.5 * s.gap; 2];
    st.vx = vec![U * masses[1] / total, -U * masses[0] / total];
    let p0 = masses[0] * st.vx[0] + masses[1] * st.vx[1];
    let mut e = engine(&s, &st);
    let steps = (6.0 * s.pair.contact_time / s.dt).ceil() as usize + 2;
    let (mut t, mut sep) = (vec![0.0], vec![st.x[1] - st.x[0]]);
    for _ in 0..steps {
        e.advance(1).unwrap();
        t.push(e.time());
        let now = e.state();
        sep.push(now.x[1] - now.x[0]);
    }
    let (t_in, k) = crossing(&t, &sep, contact, 1);
    let (t_out, _) = crossing(&t, &sep, contact, k + 1);
    let end = e.state();
    Measured {
        restitution: (end.vx[1] - end.vx[0]) / U,
        contact_time: t_out - t_in,
        momentum: (p0, masses[0] * end.vx[0] + masses[1] * end.vx[1]),
    }
}

/// A sphere of diameter `d` falling on the static bottom plate at [`U`].
fn plate(d: f64, offset: f64, steps_per_contact: f64) -> Measured {
    let s = isolated(1, steps_per_contact, vec![d]);
    let t_touch = 2.0 * s.plates.contact_time + offset * s.dt;
    let mut st = blank_state(&s);
    st.x = vec![10.0 * SIGMA];
    st.y = vec![10.0 * SIGMA];
    st.z = vec![d / 2.0 + U * t_touch];
    st.vz = vec![-U];
    let mut e: Box<dyn Dynamics> = engine(&s, &st);
    let steps = (6.0 * s.plates.contact_time / s.dt).ceil() as usize + 2;
    let (mut t, mut z) = (vec![0.0], vec![st.z[0]]);
    for _ in 0..steps {
        e.advance(1).unwrap();
        t.push(e.time());
        z.push(e.state().z[0]);
    }
    let (t_in, k) = crossing(&t, &z, d / 2.0, 1);
    let (t_out, _) = crossing(&t, &z, d / 2.0, k + 1);
    Measured {
        restitution: e.state().vz[0] / U,
        contact_time: t_out - t_in,
        momentum: (0.0, 0.0),
    }
}

/// Worst relative errors in e and t_c over 16 phases of the first touch.
fn worst(measure: impl Fn(f64) -> Measured, e0: f64, t0: f64) -> (f64, f64) {
    let phases = 16;
    (0..phases).fold((0.0f64, 0.0f64), |(we, wt), k| {
        let m = measure((k as f64 + 0.5) / phases as f64);
        (
            we.max(((m.restitution - e0) / e0).abs()),
            wt.max(((m.contact_time - t0) / t0).abs()),
        )
    })
}

/// An unequal pair (0.8 σ and 1.25 σ: masses 0.512 m and 1.95 m) and an equal pair of
/// small spheres (0.8 σ) against the spring-dashpot with their own m_eff, at 100 steps
/// per contact of the reference pair: e and t_c within 0.3 % at every phase (the
/// monodisperse collisions are within 0.5 % at 50 steps and first order in dt, so 0.3 %
/// leaves room for the unequal pairs' shorter contacts), and the momentum conserved to
/// 1e-12 relative.
#[test]
fn unequal_pairs_collide_with_their_own_effective_mass() {
    let spc = 100.0;
    let s = isolated(2, spc, vec![SIGMA; 2]);
    let (k, gamma) = (s.pair.elastic_stiffness(), s.pair.equivalent_damping());
    for d in [[0.8, 1.25], [0.8, 0.8], [1.25, 1.25]] {
        let d = d.map(|x| x * SIGMA);
        let m = d.map(|di| s.mass * (di / SIGMA).powi(3));
        let m_eff = m[0] * m[1] / (m[0] + m[1]);
        let (t0, e0) = spring_dashpot(k, gamma, m_eff).unwrap();
        let (we, wt) = worst(|o| pair(d, o, spc), e0, t0);
        println!(
            "pair {:.2} σ + {:.2} σ: m_eff = {:.4} m, analytic e = {e0:.5}, t_c = {t0:.4e} s; worst errors e {we:.2e}, t_c {wt:.2e}",
            d[0] / SIGMA,
            d[1] / SIGMA,
            m_eff / s.mass
        );
        assert!(
            we < 3e-3 && wt < 3e-3,
            "pair {d:?}: e error {we:.3e}, t_c error {wt:.3e}"
        );
        let p = pair(d, 0.25, spc).momentum;
        assert!((p.1 - p.0).abs() <= 1e-12 * (m[0] * U), "momentum {p:?}");
    }
    // The unequal pair's contact really differs from the reference pair's (the test
    // would not pass a law that ignored the sizes).
    let (t_ref, _) = spring_dashpot(k, gamma, s.mass / 2.0).unwrap();
    let d = [0.8 * SIGMA, 1.25 * SIGMA];
    let m_eff = {
        let m = d.map(|di| s.mass * (di / SIGMA).powi(3));
        m[0] * m[1] / (m[0] + m[1])
    };
    let (t_unequal, _) = spring_dashpot(k, gamma, m_eff).unwrap();
    assert!((t_unequal - t_ref).abs() > 10.0 * 3e-3 * t_ref);
}

/// A small and a large sphere on the plate: e and t_c of the plate law with m_eff = m_i.
#[test]
fn unequal_spheres_bounce_on_the_plate_with_their_own_mass() {
    let spc = 100.0;
    let s = isolated(1, spc, vec![SIGMA]);
    let (k, gamma) = (s.plates.elastic_stiffness(), s.plates.equivalent_damping());
    for rel in [0.8, 1.25] {
        let d = rel * SIGMA;
        let m = s.mass * rel * rel * rel;
        let (t0, e0) = spring_dashpot(k, gamma, m).unwrap();
        let (we, wt) = worst(|o| plate(d, o, spc), e0, t0);
        println!(
            "plate, {rel} σ: analytic e = {e0:.5}, t_c = {t0:.4e} s; worst errors e {we:.2e}, t_c {wt:.2e}"
        );
        assert!(
            we < 3e-3 && wt < 3e-3,
            "{rel} σ: e error {we:.3e}, t_c error {wt:.3e}"
        );
    }
}

/// A dense driven layer whose diameters are all exactly σ runs the sized stages.
/// Without spins they give the monodisperse stages' bits over 3000 steps (every size
/// factor is exactly 1 and every R_i + R_j is σ). With friction the sized spin sum
/// R_i ω_i + R_j ω_j rounds differently from the monodisperse R (ω_i + ω_j), so after
/// 50 steps the two agree to 1e-9 of each quantity's scale instead.
#[test]
fn equal_diameters_through_the_sized_stages_match_the_monodisperse_stages() {
    for (tangential, steps) in [("none", 3000), ("coulomb_viscous", 50)] {
        let mono = tests::scene(&format!(
            "[particles]\ncount = 300\n[container]\npacking_fraction = 0.8\n[initial]\nseed = 3\n\
             [protocol]\ngamma = 3.0\nduration = 1.0\n[contact]\ntangential = \"{tangential}\"\n"
        ));
        let mut sized = mono.clone();
        sized.diameters = vec![mono.diameter; mono.count];
        let st = simulate::init::initial_state(&mono).unwrap();
        let (mut a, mut b) = (engine(&mono, &st), engine(&sized, &st));
        a.advance(steps).unwrap();
        b.advance(steps).unwrap();
        let (sa, sb, la, lb) = (a.state(), b.state(), a.loads(), b.loads());
        let pairs = [
            ("x", &sa.x, &sb.x),
            ("z", &sa.z, &sb.z),
            ("vx", &sa.vx, &sb.vx),
            ("vz", &sa.vz, &sb.vz),
            ("wx", &sa.wx, &sb.wx),
            ("fx", &la.fx, &lb.fx),
            ("fz", &la.fz, &lb.fz),
            ("tx", &la.tx, &lb.tx),
        ];
        for (what, u, v) in pairs {
            let scale = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let worst = u
                .iter()
                .zip(v.iter())
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            if tangential == "none" {
                assert!(u == v, "{tangential}: {what} differs by up to {worst:e}");
            } else {
                assert!(
                    worst <= 1e-9 * scale,
                    "{tangential}: {what} differs by {worst:e} of {scale:e}"
                );
            }
        }
        let contacts = a.last_stats().pair_contacts;
        assert!(contacts > 20, "{tangential}: only {contacts} contacts");
    }
}

/// A polydisperse layer with friction (spins, so torques use each sphere's radius and
/// inertia): Gaussian diameters of 3 % spread, dense, driven.
const POLY_SCENE: &str = "[particles]\ncount = 400\n[particles.sizes]\nlaw = \"gaussian\"\nspread = 0.03\n\
    [container]\npacking_fraction = 0.8\n[contact]\ncontact_time = 5.0e-4\ndamping = 200.0\n\
    [initial]\nseed = 11\n[protocol]\nkind = \"fixed\"\ngamma = 2.5\nduration = 0.3\n\
    settle_min = 0.05\nsteady_window_periods = 3\n";

/// Stopped and resumed, a polydisperse run writes exactly what the uninterrupted run
/// wrote after the stop (the continuation rebuilds the diameters from the archive's
/// geometry record, not from the scene), and its geometry records are v2 with the
/// scene's diameters.
#[test]
fn a_polydisperse_run_resumes_to_the_same_messages() {
    use schemas::Message;
    let trip = tests::stop_and_resume("poly-resume", POLY_SCENE, 0.12);
    let scene = tests::scene(POLY_SCENE);
    let (Message::Geometry(g0), Message::Geometry(g1)) = (&trip.all[0], &trip.resumed[0]) else {
        panic!("a run's first message is its geometry");
    };
    assert_eq!(g0.diameters(), Some(scene.diameters.as_slice()));
    assert_eq!(g1.diameters(), g0.diameters());
    let spread = {
        let d = g0.diameters().unwrap();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        (d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / d.len() as f64).sqrt() / mean
    };
    assert!((spread - 0.03).abs() < 0.006, "spread {spread}");
    let t_stop = trip.stopped.time;
    let after: Vec<&Message> = trip.all.iter().filter(|m| m.time() > t_stop).collect();
    let continued: Vec<&Message> = trip.resumed[2..].iter().collect();
    assert_eq!(after.len(), continued.len());
    let frames = after
        .iter()
        .filter(|m| matches!(m, Message::Frame64(_) | Message::Frame32(_)))
        .count();
    assert!(frames >= 5, "only {frames} frames compared");
    for (k, (x, y)) in after.iter().zip(&continued).enumerate() {
        assert!(x == y, "message {k} after the stop differs");
    }
}

/// A polydisperse layer gives the same bits on 1 and 2 threads.
#[test]
fn a_polydisperse_layer_does_not_depend_on_the_thread_count() {
    let scene = tests::scene(POLY_SCENE);
    assert!(scene.polydisperse());
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let st = simulate::init::initial_state(&scene).unwrap();
            let mut e = engine(&scene, &st);
            e.advance(2000).unwrap();
            (e.state(), e.loads(), e.last_stats().pair_contacts)
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.2 > 30, "only {} contacts", a.2);
    assert!(a.0 == b.0 && a.1 == b.1, "1 and 2 threads differ");
}

/// Hertz with Tsuji damping between unequal spheres: k_h ∝ √R_eff and c ∝ √(m_eff k_h)
/// leave the scaled impact unchanged, so the restitution is the law's at every size and
/// the contact time is the law's times (s_m/s_k)^{2/5} exactly (the scene's calibration
/// speed, `data/scenes/soft-hertz.toml`): both within 0.5 % over 16 touch phases, for
/// an unequal pair and for the small sphere on the plate, at a dt giving the smallest
/// pair 100 steps. The unequal contact time differs from the law's by far more than
/// that, so a law that ignored the sizes would fail.
#[test]
fn unequal_hertz_tsuji_contacts_follow_the_hertz_size_scaling() {
    use simulate::collision::{Partner, collide_unequal};
    use simulate::contact::PairSize;
    let path = tests::workspace().join("data/scenes/soft-hertz.toml");
    let mut s = Scene::from_file(&path).unwrap().0;
    s.dt = s.pair.contact_time / 200.0;
    let sigma = s.diameter;
    let (a, b) = (0.8, 1.25);
    let cases = [
        (
            Partner::Pair,
            [a, b],
            PairSize::pair(a, a * a * a, b, b * b * b),
            s.pair,
        ),
        (
            Partner::Plate,
            [a, a],
            PairSize::wall(a, a * a * a),
            s.plates,
        ),
    ];
    for (partner, d, size, law) in cases {
        let t0 = law.sized_contact_time(size);
        let e0 = law.restitution;
        assert!(
            (t0 / law.contact_time - 1.0).abs() > 0.05,
            "the sizes change t_c"
        );
        let (mut we, mut wt) = (0.0f64, 0.0f64);
        for k in 0..16 {
            let c = collide_unequal(
                &s,
                partner,
                (k as f64 + 0.5) / 16.0,
                law.calibration_speed,
                Some(d.map(|x| x * sigma)),
            )
            .unwrap();
            we = we.max((c.restitution / e0 - 1.0).abs());
            wt = wt.max((c.contact_time / t0 - 1.0).abs());
        }
        println!(
            "{partner:?} {d:?} σ: e₀ = {e0:.5}, t₀ = {t0:.4e} s; worst errors e {we:.2e}, t_c {wt:.2e}"
        );
        assert!(
            we < 5e-3 && wt < 5e-3,
            "{partner:?}: e error {we:.3e}, t_c error {wt:.3e}"
        );
    }
}

/// Constant-torque rolling resistance on unequal spheres: a sphere of diameter d_i
/// resting on the plate (at its static overlap) and spinning about a horizontal axis is
/// braked by M = μ_r R_eff |F_n| with R_eff = R_i and F_n = m_i g, so
/// dω/dt = −μ_r R_i m_i g / I_i = −5 μ_r g / d_i. Friction is 1e-12 (spins integrated,
/// the tangential force negligible). Over 0.1 s the measured deceleration is within 0.1 % of
/// that, for 0.8 σ and 1.25 σ; a law that ignored the sizes (R_eff = σ/2) would be 25 %
/// and 20 % off.
#[test]
fn unequal_spheres_feel_rolling_resistance_with_their_own_radius() {
    let (mu_r, omega0, duration) = (0.01, 100.0, 0.1);
    for rel in [0.8, 1.25] {
        let mut s = small_box(
            1,
            5.0,
            None,
            0.0,
            &format!(
                "[contact]\ncontact_time = 5.0e-4\ndamping = 200.0\n\
                 tangential = \"coulomb_viscous\"\nfriction = 1e-12\n\
                 rolling = \"constant_torque\"\nrolling_friction = {mu_r:?}"
            ),
        );
        assert!(s.has_spins());
        let d = rel * SIGMA;
        s.diameters = vec![d];
        let m = s.mass * rel * rel * rel;
        let mut st = blank_state(&s);
        st.x = vec![2.5 * SIGMA];
        st.y = vec![2.5 * SIGMA];
        st.z = vec![d / 2.0 - m * s.gravity / s.plates.secant_stiffness()];
        st.wy = vec![omega0];
        let mut e = engine(&s, &st);
        e.advance((duration / s.dt).round() as u64).unwrap();
        let measured = (omega0 - e.state().wy[0]) / e.time();
        let want = 5.0 * mu_r * s.gravity / d;
        println!("{rel} σ: dω/dt = {measured:.4} rad/s², analytic {want:.4}");
        assert!(
            (measured / want - 1.0).abs() < 1e-3,
            "{rel} σ: {measured} against {want}"
        );
    }
}
