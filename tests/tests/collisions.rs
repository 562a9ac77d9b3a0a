//! Isolated collisions against the analytic linear spring-dashpot (docs/physics.md §2, §6):
//! restitution and contact duration of a head-on pair collision and of a wall
//! collision, at 50 steps per contact and as dt shrinks.

use simulate::collision::{Partner, collide, sweep};
use tests::small_box;

/// The two-sphere scene without gravity at `steps_per_contact`.
fn pair_scene(steps_per_contact: f64) -> simulate::scene::Scene {
    small_box(
        2,
        20.0,
        Some(0.0),
        0.0,
        &format!(
            "[contact]\ncontact_time = 5.0e-4\ndamping = 200.0\ntangential = \"none\"\n\
             [integration]\nsteps_per_contact = {steps_per_contact:?}"
        ),
    )
}

/// Phases of the first touch within a step over which the worst error is taken (see
/// `simulate::collision`).
const OFFSETS: usize = 32;

struct Row {
    steps_per_contact: f64,
    worst_e: f64,
    worst_t: f64,
}

fn convergence(partner: Partner) -> Vec<Row> {
    let name = partner.name();
    let mut rows = Vec::new();
    for spc in [25.0, 50.0, 100.0, 200.0, 400.0] {
        let r = sweep(&pair_scene(spc), partner, OFFSETS).unwrap();
        let (worst_e, worst_t) = (r.worst_restitution_error, r.worst_contact_time_error);
        let mean_e = r.mean_restitution_error();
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
    check(&convergence(Partner::Pair));
}

#[test]
fn wall_collision_matches_spring_dashpot_with_full_mass() {
    let rows = convergence(Partner::Plate);
    check(&rows);
    // A wall contact is longer and more dissipative than a pair contact.
    let s = pair_scene(50.0);
    let wall = collide(&s, Partner::Plate, 0.5).unwrap();
    let pair = collide(&s, Partner::Pair, 0.5).unwrap();
    assert!(wall.contact_time > 1.3 * pair.contact_time && wall.restitution < pair.restitution);
}
