//! The Cundall–Strack tangential spring (`contact.tangential = "spring"`): oblique
//! impacts on a flat wall against the rigid-body limits, in the manner of Chung & Ooi
//! (2011, Granular Matter 13, 643, tests 6 and 7), the same limits for two spheres
//! ([`pair_impact`]), energy conservation of a long
//! elastic contact, and bit-identical resume with springs in flight.
//!
//! Oblique impact of a solid sphere (I = (2/5) m R², so 1 + m R²/I = 7/2)
//! on the static bottom plate, no gravity, no spin before, normal speed v_n, tangential
//! speed v_t, slip of the contact point before s = v_t, after s' = v_t' − R ω':
//! - normal impulse P_n = m (1 + e_n) v_n, and a tangential impulse J gives
//!   v_t' = v_t − J/m, R ω' = (5/2) J/m, s' = v_t − (7/2) J/m;
//! - gross sliding (large angles): J = μ P_n, so v_t' = v_t − μ (1 + e_n) v_n and
//!   R ω' = (5/2) μ (1 + e_n) v_n; it holds while s' ≥ 0, i.e. tan θ ≥ (7/2) μ (1 + e_n);
//! - sticking (small angles): an undamped linear normal spring and a tangential spring of
//!   k_t = (2/7) k_n oscillate at the same frequency (ω_t² = (7/2) k_t/m = k_n/m), so
//!   F_t/F_n = (2/7) tan θ all through the contact, which sticks for tan θ ≤ (7/2) μ;
//!   the tangential oscillation then lasts exactly half a period and reverses the slip:
//!   tangential restitution e_t = −s'/s = −cos(ω_t t_c) = 1, so J/m = 2 v_t/(7/2),
//!   v_t' = (3/7) v_t, R ω' = (10/7) v_t, rebound angle tan θ' = (3/7) tan θ for e_n = 1;
//! - in between, |J| ≤ μ P_n (Coulomb) at every angle.
//!
//! Without history (coulomb_viscous) the slip can never reverse (e_t ≤ 0): e_t = 1 is
//! what only a spring gives.

use schemas::{ArchiveReader, Message};
use simulate::run::{RunOptions, run};
use simulate::scene::{Scene, Tangential};
use std::path::PathBuf;
use tests::{SIGMA, archive_messages as messages, blank_state, engine, small_box};

const MU: f64 = 0.3;
/// Normal approach speed, m/s.
const V_N: f64 = 0.1;
/// The pair impacts' normal approach speed, m/s (see [`pair_impact`]).
const PAIR_V_N: f64 = 0.01;

/// A spring contact without damping: `contact_time` (s) and friction `mu`.
fn spring_contact(contact_time: f64, mu: f64) -> String {
    format!(
        "[contact]\ncontact_time = {contact_time:?}\ndamping = 0.0\ntangential = \"spring\"\n\
         tangential_damping = 0.0\nfriction = {mu:?}"
    )
}

fn plate_scene(gravity: f64, mu: f64) -> Scene {
    let s = small_box(1, 5.0, Some(gravity), 0.0, &spring_contact(5.0e-4, mu));
    assert_eq!(s.tangential, Tangential::Spring);
    s
}

/// What an oblique impact did.
struct Impact {
    /// Normal restitution −v_n'/v_n.
    e_n: f64,
    /// Tangential restitution of the contact point's slip, −s'/s.
    e_t: f64,
    /// v_t'/v_t.
    v_t_ratio: f64,
    /// R ω'/v_t.
    spin_ratio: f64,
    /// |J| / (μ P_n).
    coulomb_fraction: f64,
}

impl Impact {
    /// The sticking limit, to 1 %: e_n = 1, the slip reversed (e_t = 1),
    /// v_t' = (3/7) v_t, R ω' = `spin` v_t, and |J| below the Coulomb limit.
    fn assert_sticks(&self, what: &str, spin: f64) {
        println!(
            "{what}: e_n = {:.5}, e_t = {:.5} (1), v_t'/v_t = {:.5} (3/7 = {:.5}), Rω'/v_t = {:.5} ({spin:.5}), |J|/μP_n = {:.3}",
            self.e_n,
            self.e_t,
            self.v_t_ratio,
            3.0 / 7.0,
            self.spin_ratio,
            self.coulomb_fraction
        );
        assert!((self.e_n - 1.0).abs() < 1e-3, "e_n = {}", self.e_n);
        assert!((self.e_t - 1.0).abs() < 0.01, "e_t = {}", self.e_t);
        assert!((self.v_t_ratio - 3.0 / 7.0).abs() < 0.01);
        assert!((self.spin_ratio - spin).abs() < 0.01);
        assert!(self.coulomb_fraction < 1.0);
    }

    /// The gross-sliding limit, to 0.5 % of v_t, at tan θ = v_t/v_n: the tangential
    /// impulse over m_eff v_t is J = μ (1 + e_n)/tan θ, so v_t' = (1 − J) v_t and
    /// R ω' = `spin_per_impulse` J v_t, with |J| at the Coulomb limit.
    fn assert_slides(&self, what: &str, tan_theta: f64, spin_per_impulse: f64) {
        let impulse = MU * (1.0 + self.e_n) / tan_theta;
        println!(
            "{what}: e_n = {:.5}, v_t'/v_t = {:.5} (1 − μ(1+e_n)v_n/v_t = {:.5}), Rω'/v_t = {:.5} ({:.5}), e_t = {:.5}, |J|/μP_n = {:.5}",
            self.e_n,
            self.v_t_ratio,
            1.0 - impulse,
            self.spin_ratio,
            spin_per_impulse * impulse,
            self.e_t,
            self.coulomb_fraction
        );
        assert!((self.v_t_ratio - (1.0 - impulse)).abs() < 5e-3);
        assert!((self.spin_ratio - spin_per_impulse * impulse).abs() < 5e-3);
        assert!((self.coulomb_fraction - 1.0).abs() < 5e-3);
        assert!(self.e_t < 0.0, "sliding throughout leaves the slip forward");
    }
}

/// A sphere hitting the static bottom plate at tan θ = v_t/v_n.
fn impact(tan_theta: f64) -> Impact {
    let s = plate_scene(0.0, MU);
    let r = s.diameter / 2.0;
    let v_t = tan_theta * V_N;
    let mut st = blank_state(&s);
    st.x = vec![2.5 * SIGMA];
    st.y = vec![2.5 * SIGMA];
    st.z = vec![r + 0.02 * SIGMA];
    st.vx = vec![v_t];
    st.vz = vec![-V_N];
    let mut e = engine(&s, &st);
    let mut touched = false;
    // Until the sphere has touched and left the plate.
    for _ in 0..100_000 {
        e.advance(1).unwrap();
        let z = e.state().z[0];
        if z < r {
            touched = true;
        } else if touched {
            break;
        }
    }
    assert!(touched);
    e.advance(5).unwrap();
    let st = e.state();
    assert!(st.z[0] > r && st.vz[0] > 0.0, "the sphere did not rebound");
    assert!(st.vy[0] == 0.0 && st.wx[0] == 0.0 && st.wz[0] == 0.0);
    let spin = st.wy[0] * r;
    let slip_after = st.vx[0] - spin;
    let p_n = V_N + st.vz[0];
    let j = v_t - st.vx[0];
    Impact {
        e_n: st.vz[0] / V_N,
        e_t: -slip_after / v_t,
        v_t_ratio: st.vx[0] / v_t,
        spin_ratio: spin / v_t,
        coulomb_fraction: j.abs() / (MU * p_n),
    }
}

/// Sticking at a small angle: the slip is reversed (e_t = 1), v_t' = (3/7) v_t and
/// R ω' = (10/7) v_t, to 1 % (the discrete contact, 50 steps per pair contact, ≈ 70
/// per plate contact, misses the half period by O((ω dt)²) ≈ 0.2 %, and the first
/// step's partial overlap by a little more).
#[test]
fn oblique_impact_sticks_at_small_angles_and_reverses_the_slip() {
    let tan_theta = 0.4; // below (7/2) μ = 1.05
    impact(tan_theta).assert_sticks(&format!("tan θ = {tan_theta}"), 10.0 / 7.0);
}

/// Gross sliding at a large angle: v_t' = v_t − μ (1 + e_n) v_n and R ω' = (5/2) μ
/// (1 + e_n) v_n with the measured e_n, to 0.5 % of v_t.
#[test]
fn oblique_impact_slides_at_large_angles_as_the_rigid_body_limit() {
    let tan_theta = 4.0; // above (7/2) μ (1 + e_n) = 2.1
    impact(tan_theta).assert_slides(&format!("tan θ = {tan_theta}"), tan_theta, 2.5);
}

/// Tangential restitution and rebound angle against the incidence angle, from sticking
/// to gross sliding: e_t falls with the angle from 1 towards the sliding value
/// −1 + (7/2) μ (1 + e_n)/tan θ, which bounds it from above (the Coulomb bound on the
/// tangential impulse, |J| ≤ μ P_n, which holds at every angle); the rebound angle
/// follows (3/7) tan θ while sticking and (tan θ − μ (1 + e_n))/e_n when sliding. The
/// two ends of the sweep meet their limits to 1 %.
#[test]
fn oblique_impacts_go_from_sticking_to_gross_sliding_with_the_angle() {
    let angles = [0.2, 0.6, 1.0, 1.4, 1.8, 2.2, 3.0, 5.0];
    let mut last = f64::INFINITY;
    for tan_theta in angles {
        let i = impact(tan_theta);
        let rebound = i.v_t_ratio * tan_theta / i.e_n;
        let sliding = -1.0 + 3.5 * MU * (1.0 + i.e_n) / tan_theta;
        let bound = sliding.min(1.0);
        println!(
            "tan θ = {tan_theta:.1}: e_t = {:+.4}, tan θ' = {rebound:.4} (stick {:.4}, slide {:.4}), |J|/μP_n = {:.4}",
            i.e_t,
            3.0 / 7.0 * tan_theta,
            (tan_theta - MU * (1.0 + i.e_n)) / i.e_n,
            i.coulomb_fraction
        );
        assert!(i.coulomb_fraction <= 1.0 + 1e-3, "Coulomb bound broken");
        assert!(i.e_t <= bound + 0.01, "e_t = {} above {bound}", i.e_t);
        if tan_theta == angles[0] || tan_theta == angles[angles.len() - 1] {
            assert!((i.e_t - bound).abs() < 0.01, "e_t = {} vs {bound}", i.e_t);
        }
        assert!(i.e_t <= last + 1e-3, "e_t must not rise with the angle");
        last = i.e_t;
    }
}

/// Two equal spheres meeting along x at relative normal speed v_n and relative
/// tangential speed tan θ · v_n along y, half each, no spin, no gravity, midway between
/// the plates, placed so that the line of centres is along x at the first touch. The relative motion is the plate impact's with m replaced by
/// m_eff = m/2: a tangential impulse J on the first sphere changes the relative slip
/// s = v_1y − v_2y + R (ω_1z + ω_2z) by −2J/m − 2 (5/2) J/m = −(7/2) J/m_eff, and the
/// pair's k_t = (2/7) k_n still oscillates at the normal frequency. So the same limits
/// hold, in relative velocities: sticking reverses the slip (e_t = 1) and leaves
/// v_t' = (3/7) v_t, each sphere spinning at R ω' = (5/7) v_t; gross sliding leaves
/// v_t' = v_t − μ (1 + e_n) v_n.
///
/// Unlike the plate's, a pair's normal turns while the spheres slide past each other, by
/// about v_t t_c/σ over the contact. The limits assume a fixed normal, so this impact is
/// slow (v_n = 0.01 m/s) and short (t_c = 50 µs): at tan θ = 4 the normal turns by
/// 1.3·10⁻³ rad, where the reference scene's 0.5 ms at 0.1 m/s would turn it by 0.13 rad.
fn pair_impact(tan_theta: f64) -> Impact {
    let l = 8.0 * SIGMA;
    let s = small_box(2, 8.0, Some(0.0), 0.0, &spring_contact(5.0e-5, MU));
    let r = s.diameter / 2.0;
    let v_n = PAIR_V_N;
    let v_t = tan_theta * v_n;
    let mut st = blank_state(&s);
    let mid = s.gap / 2.0;
    // Each sphere 10⁻³ σ from the touch; the y offset closes as the gap does.
    let gap = 1e-3 * SIGMA;
    let dy = v_t * (2.0 * gap / v_n) / 2.0;
    st.x = vec![0.5 * l - r - gap, 0.5 * l + r + gap];
    st.y = vec![0.5 * l - dy, 0.5 * l + dy];
    st.z = vec![mid, mid];
    st.vx = vec![0.5 * v_n, -0.5 * v_n];
    st.vy = vec![0.5 * v_t, -0.5 * v_t];
    let mut e = engine(&s, &st);
    let mut touched = false;
    for _ in 0..100_000 {
        e.advance(1).unwrap();
        let st = e.state();
        let d2 = (st.x[1] - st.x[0]).powi(2) + (st.y[1] - st.y[0]).powi(2);
        if d2 < s.diameter * s.diameter {
            touched = true;
        } else if touched {
            break;
        }
    }
    assert!(touched);
    e.advance(5).unwrap();
    let st = e.state();
    // Relative velocity along the line of centres as they part (n, from the first
    // sphere to the second) and across it (t, the in-plane perpendicular).
    let (dx, dy) = (st.x[1] - st.x[0], st.y[1] - st.y[0]);
    let (nx, ny) = (dx / dx.hypot(dy), dy / dx.hypot(dy));
    let (ux, uy) = (st.vx[0] - st.vx[1], st.vy[0] - st.vy[1]);
    let v_n_after = ux * nx + uy * ny;
    let v_t_after = uy * nx - ux * ny;
    assert!(v_n_after < 0.0, "the spheres did not rebound");
    assert!(st.vz == [0.0, 0.0] && st.wx == [0.0, 0.0] && st.wy == [0.0, 0.0]);
    // Momentum is conserved and the spins are equal (the pair's symmetry).
    assert!((st.vy[0] + st.vy[1]).abs() < 1e-12 * v_t);
    assert!((st.wz[0] - st.wz[1]).abs() <= 1e-9 * st.wz[0].abs());
    let slip_after = v_t_after + r * (st.wz[0] + st.wz[1]);
    // Normal impulse on the first sphere over m_eff, and tangential impulse over m_eff.
    let p_n = v_n - v_n_after;
    let j = v_t - v_t_after;
    Impact {
        e_n: -v_n_after / v_n,
        e_t: -slip_after / v_t,
        v_t_ratio: v_t_after / v_t,
        spin_ratio: -r * st.wz[0] / v_t,
        coulomb_fraction: j.abs() / (MU * p_n),
    }
}

/// The pair's sticking and sliding ends against the rigid-body limits (see
/// [`pair_impact`]), to the same tolerances as the plate's: e_t = 1, v_t' = (3/7) v_t and
/// R ω' = (5/7) v_t to 1 % at tan θ = 0.4; v_t' = v_t − μ (1 + e_n) v_n to 0.5 % of v_t
/// and |J| = μ P_n at tan θ = 4.
#[test]
fn oblique_pair_impacts_stick_and_slide_as_the_rigid_body_limits() {
    pair_impact(0.4).assert_sticks("pair, tan θ = 0.4", 5.0 / 7.0);
    pair_impact(4.0).assert_slides("pair, tan θ = 4", 4.0, 1.25);
}

/// A sphere resting on the plate under gravity, pushed sideways too gently to slide
/// (k_t ξ_max = (2/7) k_n v/ω < μ m g): it rocks on its tangential spring for 1 s, about
/// 700 periods. With no damping anywhere the total energy (translation, rotation,
/// gravity, normal and tangential springs) stays within 1e-3 of the kinetic energy put
/// in (velocity Verlet's bounded error, O((ω dt)²/8) ≈ 5e-4 of the oscillating
/// energy), and does not drift: the means of the first and last tenth agree to 1e-5.
#[test]
fn an_elastic_spring_conserves_energy_over_a_long_contact() {
    let s = plate_scene(9.81, 10.0);
    let (m, r, g) = (s.mass, s.diameter / 2.0, s.gravity);
    let v0 = 0.02;
    let mut st = blank_state(&s);
    st.x = vec![2.5 * SIGMA];
    st.y = vec![2.5 * SIGMA];
    st.z = vec![r - m * g / s.plates.secant_stiffness()];
    st.vx = vec![v0];
    let mut e = engine(&s, &st);
    let energy = |e: &dyn simulate::engine::Dynamics| {
        let st = e.state();
        let (v2, w2) = (
            st.vx[0].powi(2) + st.vy[0].powi(2) + st.vz[0].powi(2),
            st.wx[0].powi(2) + st.wy[0].powi(2) + st.wz[0].powi(2),
        );
        0.5 * m * v2 + 0.5 * s.inertia * w2 + m * g * st.z[0] + e.last_stats().elastic_energy
    };
    let e0 = energy(e.as_ref());
    let scale = 0.5 * m * v0 * v0;
    let steps = (1.0 / s.dt) as u64;
    let mut series = Vec::with_capacity(steps as usize / 10);
    let mut worst = 0.0f64;
    for _ in 0..steps / 10 {
        e.advance(10).unwrap();
        let d = (energy(e.as_ref()) - e0) / scale;
        worst = worst.max(d.abs());
        series.push(d);
    }
    let tenth = series.len() / 10;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let drift = mean(&series[series.len() - tenth..]) - mean(&series[..tenth]);
    let st = e.state();
    println!(
        "{steps} steps: worst |ΔE|/E_kin0 = {worst:.3e}, drift of the mean {drift:+.3e}; final v_x = {:+.4e}, R ω_y = {:+.4e}",
        st.vx[0],
        st.wy[0] * r
    );
    // The contact really held: the sphere rolls at (5/7) v0 on average while its slip
    // oscillates on the spring with amplitude v0, so the slip stays within ±v0 and the
    // sphere spins.
    assert!(e.last_stats().wall_contacts == 1);
    assert!((st.vx[0] - st.wy[0] * r).abs() <= v0 * 1.001);
    assert!(st.wy[0] > 0.0 && st.vx[0] > 0.4 * v0);
    assert!(worst < 1e-3, "energy band {worst:e}");
    assert!(drift.abs() < 1e-5, "energy drift {drift:e}");
}

fn scratch(name: &str) -> PathBuf {
    tests::scratch_path("spring", name)
}

/// The resume tests' layer with springs.
fn layer() -> String {
    tests::RESUME_LAYER.replace(
        "friction = 0.5\n",
        "friction = 0.5\ntangential = \"spring\"\n",
    )
}

/// A dense driven layer with springs, stopped at 0.15 s while dozens of springs are
/// loaded and resumed, writes exactly the messages of the uninterrupted run from there
/// on: frames, diagnostics, checkpoints and their contact histories.
#[test]
fn resume_with_springs_in_flight_is_bit_identical() {
    let trip = tests::stop_and_resume("spring-round-trip", &layer(), 0.15);
    // The checkpoint the continuation starts from carries live springs.
    let in_flight = trip
        .head
        .iter()
        .rev()
        .find_map(|m| match m {
            Message::ContactHistory(h) => Some(h),
            _ => None,
        })
        .expect("a contact history with the last checkpoint");
    let (pairs, walls) = (in_flight.pair_ids.len() / 2, in_flight.wall_ids.len());
    let t_stop = trip.stopped.time;
    println!("stopped at t = {t_stop}: {pairs} pair springs and {walls} wall springs in flight");
    assert!(pairs > 20 && walls > 20, "{pairs} pairs, {walls} walls");
    let after: Vec<&Message> = trip.all.iter().filter(|m| m.time() > t_stop).collect();
    // The continuation's first two messages are its geometry and its `resumed` event.
    assert!(matches!(trip.resumed[0], Message::Geometry(_)));
    let continued: Vec<&Message> = trip.resumed[2..].iter().collect();
    assert_eq!(after.len(), continued.len());
    let histories = after
        .iter()
        .filter(|m| matches!(m, Message::ContactHistory(_)))
        .count();
    assert!(
        histories >= 3,
        "only {histories} contact histories compared"
    );
    for (k, (x, y)) in after.iter().zip(&continued).enumerate() {
        assert!(
            x == y,
            "message {k} after the stop differs ({:?})",
            x.kind()
        );
    }
}

/// A history-less law writes no contact-history channel at all (older readers have
/// nothing to skip).
#[test]
fn laws_without_history_write_no_contact_history_channel() {
    let scene_path = scratch("plain.toml");
    std::fs::write(&scene_path, tests::RESUME_LAYER).unwrap();
    let out = scratch("plain.mcap");
    let options = RunOptions {
        quiet: true,
        overwrite: true,
        stop_after: Some(0.06),
        ..Default::default()
    };
    run(&scene_path, &out, &options).unwrap();
    let reader = ArchiveReader::open(&out).unwrap();
    let summary = reader.summary().unwrap();
    assert!(
        !summary
            .channels
            .contains_key(schemas::CHANNEL_CONTACT_HISTORY),
        "{:?}",
        summary.channels
    );
    assert!(
        messages(&out)
            .iter()
            .any(|m| matches!(m, Message::Checkpoint(_)))
    );
}
