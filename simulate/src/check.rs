//! `simulate check`: the resolved scene as a physicist reads it before spending hours on
//! a run — masses, contact laws with their durations and restitutions, drive, time
//! step, box, and an estimate of the run's cost.

use crate::collision::{self, Partner};
use crate::engine;
use crate::scene::{Boundary, ContactLaw, Protocol, Scene};
use std::fmt::Write;

/// Single-thread cost of the engine, ns per particle-step: the median measured on the
/// reference scene (N = 2000, friction on) in BENCHMARKS.md (`bench/engine_vs_lammps.sh`,
/// 2026-12-13). Used only for the cost estimate.
pub const NS_PER_PARTICLE_STEP: f64 = 48.0;

fn law(out: &mut String, name: &str, l: &ContactLaw, dt: f64) {
    let _ = writeln!(
        out,
        "  {name:<10} m_eff = {:.4e} kg   k_n = {:.4} N/m   γ_n = {:.4} 1/s   t_c = {:.4e} s ({:.1} steps)   e = {:.4}   μ = {:.4}   γ_t = {:.4} 1/s",
        l.effective_mass,
        l.stiffness,
        l.damping,
        l.contact_time,
        l.contact_time / dt,
        l.restitution,
        l.friction,
        l.tangential_damping
    );
}

/// The report printed by `simulate check`.
pub fn report(scene: &Scene, path: &str) -> String {
    let s = scene;
    let sigma = s.diameter;
    let mut out = String::new();
    let _ = writeln!(out, "scene {path}: valid");
    let _ = writeln!(out, "particles");
    let _ = writeln!(
        out,
        "  N = {}   σ = {:.6e} m   material density = {} kg/m³   m = {:.6e} kg   I = mσ²/10 = {:.6e} kg m²",
        s.count, sigma, s.material_density, s.mass, s.inertia
    );
    let _ = writeln!(out, "container");
    let _ = writeln!(out, "  gap h = {:.4} σ = {:.6e} m", s.gap / sigma, s.gap);
    match s.boundary {
        Boundary::Periodic { lx, ly } => {
            let _ = writeln!(
                out,
                "  periodic box L_x × L_y = {:.6e} × {:.6e} m = {:.3} σ × {:.3} σ",
                lx,
                ly,
                lx / sigma,
                ly / sigma
            );
        }
        Boundary::Circular { diameter } => {
            let _ = writeln!(
                out,
                "  circular cell, diameter {:.6e} m = {:.3} σ",
                diameter,
                diameter / sigma
            );
        }
    }
    let _ = writeln!(
        out,
        "  plate area A_p = {:.6e} m²   N_max = {:.1}   ρ = N/N_max = {:.4}",
        s.plate_area, s.n_max, s.packing_fraction
    );
    let _ = writeln!(out, "drive");
    let _ = writeln!(
        out,
        "  ν = {} Hz   ω = {:.4} rad/s   period = {:.4e} s   φ = {} rad   g = {} m/s²",
        s.frequency,
        s.omega,
        s.period(),
        s.phase,
        s.gravity
    );
    let levels = s.protocol.levels();
    for gamma in [levels[0], s.protocol.max_gamma()] {
        let a = s.amplitude(gamma);
        let _ = writeln!(
            out,
            "  Γ = {gamma:.4}: A = {:.4e} m = {:.5} σ   peak plate speed = {:.4e} m/s",
            a,
            a / sigma,
            a * s.omega
        );
        if levels.len() == 1 {
            break;
        }
    }
    let _ = writeln!(
        out,
        "contact laws (linear spring-dashpot, F_n = k_n δ − γ_n m_eff v_n)"
    );
    law(&mut out, "pair", &s.pair, s.dt);
    law(&mut out, "plates", &s.plates, s.dt);
    if let Some(w) = &s.side_wall {
        law(&mut out, "side wall", w, s.dt);
    }
    let parts = engine::parts(s)
        .iter()
        .map(|(k, v)| format!("{k}: {v}"))
        .collect::<Vec<_>>()
        .join("   ");
    let _ = writeln!(
        out,
        "  model parts   {parts}   spins: {}",
        if s.has_spins() { "integrated" } else { "none" }
    );
    let _ = writeln!(out, "integration (velocity Verlet)");
    let _ = writeln!(
        out,
        "  dt = {:.4e} s   steps per shortest contact = {:.2}   steps per drive period = {:.1}",
        s.dt,
        s.steps_per_contact,
        s.steps_per_period()
    );
    let _ = writeln!(
        out,
        "  Verlet skin = {:.3} σ   run stops at overlap > {:.3} σ",
        s.skin / sigma,
        s.max_overlap / sigma
    );
    collisions(&mut out, s);
    let _ = writeln!(out, "protocol");
    let desc = match &s.protocol {
        Protocol::Fixed { gamma, duration } => format!("fixed Γ = {gamma} for {duration} s"),
        Protocol::Step {
            gamma,
            duration,
            gamma_after,
            duration_after,
        } => {
            format!(
                "step: Γ = {gamma} for {duration} s, then Γ = {gamma_after} for {duration_after} s"
            )
        }
        Protocol::Ramp {
            gamma_start,
            gamma_end,
            gamma_step,
            settle_max,
            measure,
        } => format!(
            "ramp Γ = {gamma_start} → {gamma_end} in steps of {gamma_step} ({} levels); per level settle {}–{settle_max} s, measure {measure} s",
            levels.len(),
            s.steady.settle_min
        ),
    };
    let _ = writeln!(out, "  {desc}");
    let _ = writeln!(
        out,
        "  steady state: T_xy + T_z of two consecutive {}-period windows within {} standard errors, after at least {} s",
        s.steady.window_periods, s.steady.tolerance, s.steady.settle_min
    );
    let duration = s.protocol.max_duration();
    let steps = (duration / s.dt).ceil();
    let particle_steps = steps * s.count as f64;
    let seconds = particle_steps * NS_PER_PARTICLE_STEP * 1e-9;
    let _ = writeln!(out, "cost");
    let _ = writeln!(
        out,
        "  {} simulated s{} = {:.3e} steps = {:.3e} particle-steps ≈ {} on one core at {} ns/particle-step",
        duration,
        if matches!(s.protocol, Protocol::Ramp { .. }) {
            " at most"
        } else {
            ""
        },
        steps,
        particle_steps,
        human_time(seconds),
        NS_PER_PARTICLE_STEP
    );
    out
}

/// Touch phases per isolated collision measured by `check`.
pub const CHECK_PHASES: usize = 16;

/// The restitution this scene's dt gives in isolated collisions, against the analytic.
fn collisions(out: &mut String, s: &Scene) {
    let _ = writeln!(
        out,
        "  restitution at this dt (isolated collisions over {CHECK_PHASES} phases of the first touch within a step):"
    );
    for partner in [Partner::Pair, Partner::Plate] {
        match collision::sweep(s, partner, CHECK_PHASES) {
            Ok(r) => {
                let _ = writeln!(
                    out,
                    "    {:<5} measured e = {:.5} … {:.5} (analytic {:.5}): mean error {:+.3} %, worst {:.3} %",
                    partner.name(),
                    r.min_restitution,
                    r.max_restitution,
                    r.analytic_restitution,
                    100.0 * r.mean_restitution_error(),
                    100.0 * r.worst_restitution_error
                );
            }
            Err(e) => {
                let _ = writeln!(out, "    {:<5} collision failed: {e}", partner.name());
            }
        }
    }
}

fn human_time(seconds: f64) -> String {
    if seconds < 120.0 {
        format!("{seconds:.1} s")
    } else if seconds < 7200.0 {
        format!("{:.1} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}
