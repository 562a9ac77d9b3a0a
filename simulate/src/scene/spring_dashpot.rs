//! The linear spring-dashpot's formulas: contact time and restitution from k_n and γ_n,
//! and back (docs/physics.md §2).

use std::f64::consts::PI;

/// Contact duration and restitution of a linear spring-dashpot, or `None` when
/// overdamped (ω₀ ≤ γ_n/2).
pub fn spring_dashpot(stiffness: f64, damping: f64, effective_mass: f64) -> Option<(f64, f64)> {
    let omega0_sq = stiffness / effective_mass;
    let omega_d_sq = omega0_sq - damping * damping / 4.0;
    if omega_d_sq.is_nan() || omega_d_sq <= 0.0 {
        return None;
    }
    let t_c = PI / omega_d_sq.sqrt();
    Some((t_c, (-damping * t_c / 2.0).exp()))
}

/// Stiffness giving contact time `t_c` with damping `damping`.
pub fn stiffness_for_contact_time(t_c: f64, damping: f64, effective_mass: f64) -> f64 {
    let omega_d = PI / t_c;
    effective_mass * (omega_d * omega_d + damping * damping / 4.0)
}

/// Damping γ_n giving restitution `e` with spring `stiffness`: 2ω₀|ln e|/√(π² + ln² e).
pub fn damping_for_restitution(e: f64, stiffness: f64, effective_mass: f64) -> f64 {
    let omega0 = (stiffness / effective_mass).sqrt();
    let l = e.ln();
    2.0 * omega0 * l.abs() / (PI * PI + l * l).sqrt()
}
