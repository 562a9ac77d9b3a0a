//! Isolated collisions against the analytic linear spring-dashpot (PHYSICS.md §2, §6):
//! restitution and contact duration of a head-on pair collision and of a wall
//! collision, at 50 steps per contact and as dt shrinks.

use tests::{blank_state, crossing, engine, scene};

const SIGMA: f64 = 1.5875e-3;
/// Time of first touch, s: two pair contact times.
const TOUCH: f64 = 1.0e-3;

fn scene_text(count: usize, steps_per_contact: f64) -> String {
    format!(
        r#"
gravity = 0.0
[particles]
count = {count}
[container]
box_x = {l}
box_y = {l}
[contact]
contact_time = 5.0e-4
damping = 200.0
tangential = "none"
[integration]
steps_per_contact = {steps_per_contact}
[protocol]
gamma = 0.0
duration = 1.0
"#,
        l = 20.0 * SIGMA
    )
}

/// Measured (restitution, contact time) and analytic (restitution, contact time).
fn pair_collision(steps_per_contact: f64, offset: f64) -> ((f64, f64), (f64, f64)) {
    let s = scene(&scene_text(2, steps_per_contact));
    let mut st = blank_state(&s);
    let (mid, z, u) = (10.0 * SIGMA, 0.875 * SIGMA, 0.05);
    // The spheres touch at t = TOUCH + offset·dt.
    let gap = 2.0 * u * (TOUCH + offset * s.dt);
    st.x = vec![mid - (SIGMA + gap) / 2.0, mid + (SIGMA + gap) / 2.0];
    st.y = vec![mid, mid];
    st.z = vec![z, z];
    st.vx = vec![u, -u];
    let mut e = engine(&s, &st);
    let (mut t, mut d) = (vec![0.0], vec![SIGMA + gap]);
    let steps = (0.01 / s.dt) as u64;
    for _ in 0..steps {
        e.advance(1).unwrap();
        let st = e.state();
        t.push(e.time());
        d.push(st.x[1] - st.x[0]);
    }
    let (t_in, k) = crossing(&t, &d, SIGMA, 1).expect("spheres met");
    let (t_out, _) = crossing(&t, &d, SIGMA, k + 1).expect("spheres separated");
    let st = e.state();
    let restitution = (st.vx[1] - st.vx[0]) / (2.0 * u);
    (
        (restitution, t_out - t_in),
        (s.pair.restitution, s.pair.contact_time),
    )
}

fn wall_collision(steps_per_contact: f64, offset: f64) -> ((f64, f64), (f64, f64)) {
    let s = scene(&scene_text(1, steps_per_contact));
    let mut st = blank_state(&s);
    let u = 0.05;
    st.x = vec![10.0 * SIGMA];
    st.y = vec![10.0 * SIGMA];
    let z0 = SIGMA / 2.0 + u * (TOUCH + offset * s.dt);
    st.z = vec![z0];
    st.vz = vec![-u];
    let mut e = engine(&s, &st);
    let (mut t, mut z) = (vec![0.0], vec![z0]);
    for _ in 0..(0.01 / s.dt) as u64 {
        e.advance(1).unwrap();
        t.push(e.time());
        z.push(e.state().z[0]);
    }
    let r = SIGMA / 2.0;
    let (t_in, k) = crossing(&t, &z, r, 1).expect("sphere reached the plate");
    let (t_out, _) = crossing(&t, &z, r, k + 1).expect("sphere left the plate");
    let restitution = e.state().vz[0] / u;
    (
        (restitution, t_out - t_in),
        (s.plates.restitution, s.plates.contact_time),
    )
}

type Collision = fn(f64, f64) -> ((f64, f64), (f64, f64));

/// Where a contact starts and ends within a time step moves the discrete result: the
/// dashpot force jumps from −γ_n m_eff v_n to zero when the overlap closes, so the last
/// step of a contact changes the rebound speed by up to about γ_n dt depending on that
/// phase. The errors are therefore measured over OFFSETS evenly spread sub-step phases
/// of the first touch (cell centres, so that no contact ends exactly on a step, where
/// round-off alone decides on which side of the jump the last step falls), and the
/// worst case over the phases is what must converge.
const OFFSETS: usize = 32;

struct Row {
    steps_per_contact: f64,
    worst_e: f64,
    worst_t: f64,
}

fn convergence(name: &str, collide: Collision) -> Vec<Row> {
    let mut rows = Vec::new();
    for spc in [25.0, 50.0, 100.0, 200.0, 400.0] {
        let (mut worst_e, mut worst_t, mut mean_e) = (0.0f64, 0.0f64, 0.0);
        for k in 0..OFFSETS {
            let ((e, tc), (e0, tc0)) = collide(spc, (k as f64 + 0.5) / OFFSETS as f64);
            worst_e = worst_e.max(((e - e0) / e0).abs());
            worst_t = worst_t.max(((tc - tc0) / tc0).abs());
            mean_e += (e - e0) / e0 / OFFSETS as f64;
        }
        println!(
            "{name}: {spc:>5} steps/contact  restitution error: worst {worst_e:.2e}, mean over phases {mean_e:+.2e}   contact-time error: worst {worst_t:.2e}"
        );
        rows.push(Row {
            steps_per_contact: spc,
            worst_e,
            worst_t,
        });
    }
    for w in rows.windows(2) {
        println!(
            "{name}: {} → {} steps/contact: observed order of the worst error in e {:.2}, in t_c {:.2}",
            w[0].steps_per_contact,
            w[1].steps_per_contact,
            (w[0].worst_e / w[1].worst_e).log2(),
            (w[0].worst_t / w[1].worst_t).log2()
        );
    }
    rows
}

fn check(rows: &[Row]) {
    // Tolerance of the issue: 0.5 % at 50 steps per contact, for every phase.
    let at50 = rows.iter().find(|r| r.steps_per_contact == 50.0).unwrap();
    assert!(
        at50.worst_e < 5e-3,
        "restitution error {:.3e} ≥ 0.5 % at 50 steps/contact",
        at50.worst_e
    );
    assert!(
        at50.worst_t < 5e-3,
        "contact-time error {:.3e} ≥ 0.5 % at 50 steps/contact",
        at50.worst_t
    );
    // First order: each halving of dt shrinks the worst errors at least 1.5×, and the
    // four halvings from 25 to 400 steps per contact at least 10×.
    for w in rows.windows(2) {
        assert!(
            w[1].worst_e < w[0].worst_e / 1.5,
            "restitution error did not converge at {} steps/contact",
            w[1].steps_per_contact
        );
        assert!(
            w[1].worst_t < w[0].worst_t / 1.5,
            "contact-time error did not converge at {} steps/contact",
            w[1].steps_per_contact
        );
    }
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    assert!(last.worst_e < first.worst_e / 10.0 && last.worst_t < first.worst_t / 10.0);
}

#[test]
fn pair_collision_matches_spring_dashpot_and_converges() {
    check(&convergence("pair", pair_collision));
}

#[test]
fn wall_collision_matches_spring_dashpot_with_full_mass() {
    let rows = convergence("wall", wall_collision);
    check(&rows);
    // A wall contact is longer and more dissipative than a pair contact.
    let ((e_wall, tc_wall), _) = wall_collision(50.0, 0.0);
    let ((e_pair, tc_pair), _) = pair_collision(50.0, 0.0);
    assert!(tc_wall > 1.3 * tc_pair && e_wall < e_pair);
}
