//! Sliding into rolling (docs/physics.md §6): a sphere launched sliding without spin on a
//! fixed plate is slowed and spun up by friction until its contact point stops slipping,
//! and then rolls at 5/7 of its launch speed whatever the friction law — the angular
//! momentum about the contact point, m v R + I ω with I = m σ²/10, is not changed by a
//! force acting at that point.

use simulate::scene::Scene;
use tests::{SIGMA, blank_state, engine, small_box};

/// Launch speed along x, m/s.
const V0: f64 = 0.1;

fn plate_scene(friction: f64) -> Scene {
    small_box(
        1,
        5.0,
        None,
        0.0,
        &format!(
            "[contact]\ncontact_time = 5.0e-4\ndamping = 200.0\n\
             tangential = \"coulomb_viscous\"\nfriction = {friction:?}"
        ),
    )
}

struct Roll {
    /// Final v_x / v0.
    ratio: f64,
    /// Final slip of the contact point, (v_x − ω_y R) / v0.
    slip: f64,
    /// Final ω_y R / v0.
    spin: f64,
    /// Mean deceleration over the first millisecond, m/s².
    early_deceleration: f64,
}

/// Launches the sphere from rest on the plate (at the static overlap m g/k_n) with
/// speed V0 along x and no spin, and runs `duration` seconds.
fn roll(friction: f64, duration: f64) -> (Roll, Scene) {
    let s = plate_scene(friction);
    assert!(s.has_spins(), "the scene must integrate spins");
    let r = s.diameter / 2.0;
    let mut st = blank_state(&s);
    st.x = vec![2.5 * SIGMA];
    st.y = vec![2.5 * SIGMA];
    st.z = vec![r - s.mass * s.gravity / s.plates.secant_stiffness()];
    st.vx = vec![V0];
    let mut e = engine(&s, &st);
    let early = (1e-3 / s.dt).round() as u64;
    e.advance(early).unwrap();
    let early_deceleration = (V0 - e.state().vx[0]) / e.time();
    e.advance((duration / s.dt) as u64 - early).unwrap();
    let st = e.state();
    assert!(
        st.vy[0] == 0.0 && st.wx[0] == 0.0 && st.wz[0] == 0.0,
        "motion left the x–z plane"
    );
    let result = Roll {
        ratio: st.vx[0] / V0,
        slip: (st.vx[0] - st.wy[0] * r) / V0,
        spin: st.wy[0] * r / V0,
        early_deceleration,
    };
    println!(
        "μ = {friction}: after {duration} s v_x/v0 = {:.6} (5/7 = {:.6}, error {:+.3e}), ω_y R/v0 = {:.6}, slip (v_x − ω_y R)/v0 = {:+.3e}; deceleration over the first ms {:.4} m/s² (μ g = {:.4})",
        result.ratio,
        5.0 / 7.0,
        result.ratio * 7.0 / 5.0 - 1.0,
        result.spin,
        result.slip,
        early_deceleration,
        friction * s.gravity
    );
    (result, s)
}

fn check_rolling(r: &Roll) {
    // The tolerance; the model itself is exact (torque arm and slip both use R).
    let error = r.ratio * 7.0 / 5.0 - 1.0;
    assert!(
        error.abs() < 0.01,
        "rolls at {:.5} v0, not 5/7 (error {error:+.3e})",
        r.ratio
    );
    // Friction really acted: it spun the sphere up to rolling speed (no spin at launch).
    assert!(
        r.spin > 0.5,
        "spin ω_y R = {:.3e} v0: friction did not act",
        r.spin
    );
    // Rolling without slip: the viscous tail decays as exp(−(7/2) γ_t t), e^-30 by the
    // end; 1e-6 v0 leaves room for round-off only.
    assert!(
        r.slip.abs() < 1e-6,
        "contact point still slips at {:+.3e} v0",
        r.slip
    );
}

#[test]
fn coulomb_sliding_ends_rolling_at_five_sevenths() {
    // μ g = 4.9 m/s² < γ_t v0 = 10 m/s²: the Coulomb cap acts first, then the viscous law.
    let (r, s) = roll(0.5, 0.1);
    check_rolling(&r);
    // While capped the sphere slows at exactly μ g (F_n = m g): within 1 %, the size of
    // the normal spring's start-up wobble.
    let mu_g = 0.5 * s.gravity;
    assert!(
        (r.early_deceleration / mu_g - 1.0).abs() < 0.01,
        "deceleration {:.4} m/s² while sliding is not μ g = {mu_g:.4}",
        r.early_deceleration
    );
}

#[test]
fn viscous_sliding_ends_rolling_at_five_sevenths() {
    // μ = 5: γ_t v0 = 10 m/s² < μ g, so the friction is viscous from the start.
    let (r, s) = roll(5.0, 0.1);
    check_rolling(&r);
    // Viscous slip decays as exp(−(7/2) γ_t t) and v_x loses 2/7 of that slip, so the
    // mean deceleration over T = 1 ms is (2/7) v0 (1 − exp(−(7/2) γ_t T))/T. Within 1 %:
    // the force uses half-step velocities, a lag of order γ_t dt ≈ 0.4 %.
    let (gamma_t, t) = (s.plates.tangential_damping(), 1e-3);
    let expected = 2.0 / 7.0 * V0 * (1.0 - (-3.5 * gamma_t * t).exp()) / t;
    println!("viscous: mean deceleration over 1 ms expected {expected:.4} m/s²");
    assert!(
        (r.early_deceleration / expected - 1.0).abs() < 0.01,
        "deceleration {:.4} m/s² is not the viscous law's {expected:.4}",
        r.early_deceleration
    );
}
