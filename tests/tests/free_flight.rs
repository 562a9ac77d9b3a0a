//! Free-flight skipping changes the cost of a step, never its result: for every kind of
//! contact part (history, spins, rolling, Hertz, none) the engine with skipping and the
//! engine without it give the same bits after thousands of steps of a driven layer with
//! list rebuilds, a memory re-sort, a change of Γ and a checkpoint round trip, while a
//! large share of the particle-steps is really skipped. Circular cells never skip (the
//! side wall is not in the proof).

use simulate::engine::{Dynamics, Start, build};
use simulate::init::initial_state;
use tests::scene;

/// A dense driven layer of 400 spheres with `contact` as its contact table.
fn layer(contact: &str, side: &str) -> String {
    format!(
        "[particles]\ncount = 400\n[container]\n{side}\n[initial]\nseed = 7\n\
         [protocol]\ngamma = 2.5\nduration = 1.0\n[contact]\n{contact}"
    )
}

const PERIODIC: &str = "packing_fraction = 0.85";

/// The engine's whole visible state, bit for bit.
fn bits(e: &dyn Dynamics) -> Vec<u64> {
    let s = e.state();
    let l = e.loads();
    let st = e.last_stats();
    [
        &s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz, &l.fx, &l.fy, &l.fz, &l.tx,
        &l.ty, &l.tz,
    ]
    .iter()
    .flat_map(|v| v.iter().map(|x| x.to_bits()))
    .chain([
        st.pair_contacts,
        st.wall_contacts,
        st.max_overlap.to_bits(),
        st.power_in.to_bits(),
        st.dissipation.to_bits(),
        st.elastic_energy.to_bits(),
    ])
    .collect()
}

/// Runs `text` with and without skipping through 2400 steps (a Γ change after 1200, a
/// checkpoint round trip of the skipping engine after 1800); returns the share of
/// particle-steps skipped.
fn compare(text: &str) -> f64 {
    let s = scene(text);
    let state = initial_state(&s).unwrap();
    let start = || Start::Fresh {
        state: &state,
        step: 0,
    };
    let mut fast = build(&s, start(), 2.5).unwrap();
    let mut plain = build(&s, start(), 2.5).unwrap();
    plain.set_free_flight(false);
    let mut slept = 0;
    for round in 0..8 {
        if round == 4 {
            fast.set_gamma(3.0);
            plain.set_gamma(3.0);
        }
        if round == 6 {
            slept += fast.slept();
            fast = build(&s, Start::Resume(&fast.snapshot()), 3.0).unwrap();
        }
        fast.advance(300).unwrap();
        plain.advance(300).unwrap();
        assert_eq!(
            bits(fast.as_ref()),
            bits(plain.as_ref()),
            "{text}\ndiffers after {} steps",
            300 * (round + 1)
        );
    }
    assert_eq!(plain.slept(), 0);
    slept += fast.slept();
    slept as f64 / (400.0 * 2400.0)
}

#[test]
fn skipping_gives_the_same_bits_for_every_contact_part() {
    for contact in [
        "friction = 0.5\n",
        "tangential = \"none\"\n",
        "friction = 0.5\ntangential = \"spring\"\n",
        "friction = 0.5\nrolling = \"constant_torque\"\nrolling_friction = 0.02\n",
        "normal = \"hertz\"\nyoung_modulus = 2.0e8\npoisson_ratio = 0.3\nfriction = 0.5\n",
    ] {
        let share = compare(&layer(contact, PERIODIC));
        eprintln!("{contact:?}: {share:.3} of particle-steps skipped");
        // About half of the particle-steps of this layer are skipped; a fifth is far
        // below what the proof allows and far above zero.
        assert!(
            share > 0.2,
            "{contact}: only {share:.3} of particle-steps skipped"
        );
    }
}

#[test]
fn circular_cells_never_skip() {
    let side = "side = \"circular\"\ncell_diameter = 0.04";
    let share = compare(&layer("friction = 0.5\n", side));
    assert_eq!(share, 0.0);
}
