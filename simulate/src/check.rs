//! `simulate check`: the resolved scene as a physicist reads it before spending hours on
//! a run — masses, contact laws with their durations and restitutions, drive, time
//! step, box, and an estimate of the run's cost, timed on this machine.

use crate::collision::{self, Partner};
use crate::engine::{self, Start};
use crate::init::initial_state;
use crate::scene::{Boundary, ContactLaw, Protocol, Scene};
use std::fmt::Write;

/// Wall time `check` spends timing the scene's engine for its cost estimate, s.
pub const TIMING_SECONDS: f64 = 0.5;

/// Most particles `check` builds and times: a larger scene is timed on a sample of this
/// many at the same packing fraction and box shape (the cost per particle-step does not
/// depend on N once the cell list is much larger than the caches), so that `check`
/// answers in seconds at any allowed N.
pub const TIMING_SAMPLE_MAX: usize = 20_000;

/// The scene shrunk to `n` particles at the same density, box shape and everything
/// else (lengths in the plane scaled by √(n/N); a polydisperse layer keeps its first n
/// diameters).
pub fn sample_of(scene: &Scene, n: usize) -> Scene {
    let f = (n as f64 / scene.count as f64).sqrt();
    let mut s = scene.clone();
    s.count = n;
    s.boundary = match scene.boundary {
        Boundary::Periodic { lx, ly } => Boundary::Periodic {
            lx: lx * f,
            ly: ly * f,
        },
        Boundary::Circular { diameter } => Boundary::Circular {
            diameter: diameter * f,
        },
    };
    s.plate_area = scene.plate_area * f * f;
    s.n_max = scene.n_max * f * f;
    // A polydisperse layer's sample keeps the first n diameters (a sample of the same
    // distribution: the laws draw them independently or shuffled).
    s.diameters.truncate(n);
    s
}

/// The engine's cost on this machine: ns per particle-step over the first steps of the
/// scene from its initial condition, in a pool of the size the run will use (the default,
/// all cores, is what `run` uses without `--threads`), after untimed steps for a fifth of
/// the budget.
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    pub ns_per_particle_step: f64,
    pub steps: u64,
    pub seconds: f64,
    pub threads: usize,
    /// Particles timed: N, or [`TIMING_SAMPLE_MAX`] for a larger scene.
    pub particles: usize,
}

/// Times the scene's engine for about `budget` seconds of wall time (at least 50 steps)
/// after warming it up for a fifth of that, inside a pool of `threads` workers (`None`:
/// the default size, all cores) as `run` does (stepping from outside a pool hands every
/// step to a worker and back).
pub fn time_engine(scene: &Scene, budget: f64, threads: Option<usize>) -> Result<Timing, String> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        pool = pool.num_threads(t);
    }
    pool.build()
        .map_err(|e| format!("no thread pool: {e}"))?
        .install(|| time_in_pool(scene, budget))
}

fn time_in_pool(scene: &Scene, budget: f64) -> Result<Timing, String> {
    let sample;
    let scene = if scene.count > TIMING_SAMPLE_MAX {
        sample = sample_of(scene, TIMING_SAMPLE_MAX);
        &sample
    } else {
        scene
    };
    let state = initial_state(scene).map_err(|e| {
        let of = if scene.count == TIMING_SAMPLE_MAX {
            format!(" (made for a timing sample of {TIMING_SAMPLE_MAX} particles)")
        } else {
            String::new()
        };
        format!("the initial condition failed{of}: {e}")
    })?;
    let start = Start::Fresh {
        state: &state,
        step: 0,
    };
    let mut e =
        engine::build(scene, start, scene.protocol.initial_gamma()).map_err(|e| e.to_string())?;
    let batch = (200_000 / scene.count.max(1)).clamp(1, 1000) as u64;
    // Steps in batches until both `min_steps` and `seconds` are reached.
    let mut run_for = |min_steps: u64, seconds: f64| -> Result<(u64, f64), String> {
        let (mut steps, t0) = (0u64, std::time::Instant::now());
        while steps < min_steps || t0.elapsed().as_secs_f64() < seconds {
            e.advance(batch).map_err(|e| e.to_string())?;
            steps += batch;
        }
        Ok((steps, t0.elapsed().as_secs_f64()))
    };
    // Untimed first: the thread pool and the caches warm up.
    run_for(20, 0.2 * budget)?;
    let (steps, seconds) = run_for(50, budget)?;
    Ok(Timing {
        ns_per_particle_step: seconds * 1e9 / (steps as f64 * scene.count as f64),
        steps,
        seconds,
        threads: rayon::current_num_threads(),
        particles: scene.count,
    })
}

/// Impact speeds at which `check` states each law's restitution and contact time, m/s
/// (besides the plates' peak speed Aω).
pub const CHECK_SPEEDS: [f64; 2] = [0.01, 0.3];

/// A law's restitution and duration at 0.01 m/s, the plates' peak speed Aω and 0.3 m/s.
fn impacts(out: &mut String, l: &ContactLaw, plate_speed: f64) {
    let mut line = String::from("             impacts (unclamped):");
    for (label, v) in [
        ("", CHECK_SPEEDS[0]),
        (" = Aω", plate_speed),
        ("", CHECK_SPEEDS[1]),
    ] {
        line += &match l.impact(v) {
            Some((e, t_c)) => format!("   v = {v:.4} m/s{label}: e = {e:.4}, t_c = {t_c:.4e} s"),
            None => format!("   v = {v:.4} m/s{label}: sticks"),
        };
    }
    let _ = writeln!(out, "{line}");
}

/// A law's line: its parts describe it (the elastic part its coefficients, the damping
/// part its constant, the tangential part its own, with a spring's k_t as the elastic
/// part states it).
fn law(out: &mut String, name: &str, l: &ContactLaw, dt: f64) {
    let _ = writeln!(
        out,
        "  {name:<10} {}{}",
        l.elastic.describe(l, dt),
        l.tangential.describe(l)
    );
}

/// The report printed by `simulate check`, or why the scene cannot run (its initial
/// condition cannot be made, or the engine stops within the timed steps); the cost is
/// timed on `threads` workers (`None`: all cores, as `run` without `--threads`).
pub fn report(scene: &Scene, path: &str, threads: Option<usize>) -> Result<String, String> {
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
    if s.polydisperse() {
        let _ = writeln!(
            out,
            "  sizes: {} (σ is the number-mean diameter; m and I are a σ sphere's, sphere i has m (d_i/σ)³)",
            s.sizes.describe(&s.diameters, sigma)
        );
    }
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
    let title = s.pair.damping.part().title();
    let _ = writeln!(out, "contact laws ({title})");
    let plate_speed = s.protocol.max_gamma() * s.gravity / s.omega;
    for (name, l) in [
        ("pair", Some(&s.pair)),
        ("plates", Some(&s.plates)),
        ("side wall", s.side_wall.as_ref()),
    ] {
        if let Some(l) = l {
            law(&mut out, name, l, s.dt);
            impacts(&mut out, l, plate_speed);
        }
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
    if !s.diameters.is_empty() {
        unequal_contacts(&mut out, s);
    }
    measured_accuracy(&mut out, s);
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
            measure_last,
        } => format!(
            "ramp Γ = {gamma_start} → {gamma_end} in steps of {gamma_step} ({} levels); per level settle {}–{settle_max} s, measure {measure} s{}",
            levels.len(),
            s.steady.settle_min,
            measure_last.map_or(String::new(), |last| format!(" ({last} s at the last)"))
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
    let timing =
        time_engine(s, TIMING_SECONDS, threads).map_err(|e| format!("scene {path}: {e}"))?;
    let seconds = particle_steps * timing.ns_per_particle_step * 1e-9;
    let _ = writeln!(out, "cost");
    let _ = writeln!(
        out,
        "  {} simulated s{} = {:.3e} steps = {:.3e} particle-steps ≈ {} here at {:.1} ns/particle-step",
        duration,
        if matches!(s.protocol, Protocol::Ramp { .. }) {
            " at most"
        } else {
            ""
        },
        steps,
        particle_steps,
        human_time(seconds),
        timing.ns_per_particle_step,
    );
    let _ = writeln!(
        out,
        "  timed on this machine: {} steps of this scene{} from its initial condition in {:.2} s on {} thread{} \
         (the first steps: the cost drifts as the layer settles, and with the machine's load)",
        timing.steps,
        if timing.particles < s.count {
            format!(
                " (a sample of {} particles at the same density and box shape)",
                timing.particles
            )
        } else {
            String::new()
        },
        timing.seconds,
        timing.threads,
        if timing.threads == 1 { "" } else { "s" }
    );
    Ok(out)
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

/// The contacts of the extreme sizes of a polydisperse layer: the laws' k_n and γ_n are
/// the same for every pair (LAMMPS `gran/hooke`), so contact time and restitution vary
/// with the pair's effective mass. Each is measured in isolated collisions at this dt
/// (the mean over the touch phases), with the time-step estimate beside it.
fn unequal_contacts(out: &mut String, s: &Scene) {
    let (lo, hi) =
        (s.diameters.iter()).fold((f64::INFINITY, 0.0f64), |(a, b), &d| (a.min(d), b.max(d)));
    let sigma = s.diameter;
    let _ = writeln!(
        out,
        "  unequal contacts (diameters {:.4} … {:.4} σ; measured at this dt, mean over {CHECK_PHASES} phases; estimate from the size scaling in brackets):",
        lo / sigma,
        hi / sigma
    );
    let rows = [
        ("pair", Partner::Pair, [lo, lo]),
        ("pair", Partner::Pair, [lo, hi]),
        ("pair", Partner::Pair, [hi, hi]),
        ("plate", Partner::Plate, [lo, lo]),
        ("plate", Partner::Plate, [hi, hi]),
    ];
    for (what, partner, d) in rows {
        let law = match partner {
            Partner::Pair => &s.pair,
            Partner::Plate => &s.plates,
        };
        let (a, b) = (d[0] / sigma, d[1] / sigma);
        let size = match partner {
            Partner::Pair => crate::contact::PairSize::pair(a, a * a * a, b, b * b * b),
            Partner::Plate => crate::contact::PairSize::wall(a, a * a * a),
        };
        let label = match partner {
            Partner::Pair => format!("{what} {a:.4} σ + {b:.4} σ"),
            Partner::Plate => format!("{what}, {a:.4} σ"),
        };
        let mut sum = (0.0, 0.0);
        let mut failed = None;
        for k in 0..CHECK_PHASES {
            let offset = (k as f64 + 0.5) / CHECK_PHASES as f64;
            let speed = law.calibration_speed;
            match collision::collide_unequal(s, partner, offset, speed, Some(d)) {
                Ok(c) => {
                    sum.0 += c.restitution / CHECK_PHASES as f64;
                    sum.1 += c.contact_time / CHECK_PHASES as f64;
                }
                Err(e) => failed = Some(e),
            }
        }
        let estimate = law.sized_contact_time(size);
        let _ = match failed {
            Some(e) => writeln!(out, "    {label}: collision failed: {e}"),
            None => writeln!(
                out,
                "    {label}: m_eff = {:.4} × the law's   t_c = {:.4e} s ({:.1} steps) [{:.4e} s]   e = {:.5}",
                size.mass,
                sum.1,
                sum.1 / s.dt,
                estimate,
                sum.0
            ),
        };
    }
}

/// The speed-against-error table of `studies accuracy` (docs/accuracy.md), as committed.
const ACCURACY_CSV: &str = include_str!("../../docs/accuracy/accuracy.csv");

/// A row of [`ACCURACY_CSV`]: (scene, sweep, steps per contact, contact time, cost,
/// observable, relative error, its uncertainty, significant).
struct AccuracyRow<'a> {
    scene: &'a str,
    sweep: &'a str,
    steps_per_contact: f64,
    contact_time: f64,
    cost: f64,
    observable: &'a str,
    value: f64,
    relative_error: f64,
    relative_uncertainty: f64,
    significant: bool,
}

fn accuracy_rows() -> Vec<AccuracyRow<'static>> {
    let mut lines = ACCURACY_CSV.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let cols = [
        "scene",
        "sweep",
        "steps_per_contact",
        "contact_time_s",
        "wall_s_per_simulated_s",
        "observable",
        "value",
        "relative_error",
        "relative_uncertainty",
        "significant",
    ]
    .map(col);
    let Some(c) = cols.into_iter().collect::<Option<Vec<usize>>>() else {
        return Vec::new();
    };
    lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |k: usize| f.get(c[k])?.parse::<f64>().ok();
            Some(AccuracyRow {
                scene: f.get(c[0])?,
                sweep: f.get(c[1])?,
                steps_per_contact: num(2)?,
                contact_time: num(3)?,
                cost: num(4)?,
                observable: f.get(c[5])?,
                value: num(6)?,
                relative_error: num(7)?,
                relative_uncertainty: num(8)?,
                significant: *f.get(c[9])? == "true",
            })
        })
        .collect()
}

/// Where the scene's steps per contact and contact time sit on the measured table of the
/// reference scene: the nearest measured setting of each sweep and its errors.
fn measured_accuracy(out: &mut String, s: &Scene) {
    let rows = accuracy_rows();
    let reference: Vec<&AccuracyRow> = rows.iter().filter(|r| r.scene == "reference").collect();
    if reference.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "  measured on the reference scene (docs/accuracy.md, errors against its finest / stiffest setting; cost at N = 2000, 2 threads):"
    );
    for (sweep, key, here, unit) in [
        (
            "steps_per_contact",
            (|r: &AccuracyRow| r.steps_per_contact) as fn(&AccuracyRow) -> f64,
            s.steps_per_contact,
            "steps/contact",
        ),
        (
            "contact_time",
            |r| r.contact_time * 1e3,
            s.pair.contact_time * 1e3,
            "ms contact",
        ),
    ] {
        let of_sweep: Vec<&&AccuracyRow> = reference.iter().filter(|r| r.sweep == sweep).collect();
        let Some(nearest) = of_sweep
            .iter()
            .map(|r| key(r))
            .min_by(|a, b| (a / here).ln().abs().total_cmp(&(b / here).ln().abs()))
        else {
            continue;
        };
        let at: Vec<&&&AccuracyRow> = of_sweep.iter().filter(|r| key(r) == nearest).collect();
        let cells: Vec<String> = ["t_xy", "t_z", "area_fraction"]
            .iter()
            .filter_map(|name| {
                let r = at.iter().find(|r| r.observable == *name)?;
                if r.relative_error == 0.0 {
                    return Some(format!("{name}: the sweep's reference"));
                }
                Some(format!(
                    "{name} {:+.1} % ± {:.1} %{}",
                    100.0 * r.relative_error,
                    100.0 * r.relative_uncertainty,
                    if r.significant { "" } else { " (noise)" }
                ))
            })
            .collect();
        let energy = at
            .iter()
            .find(|r| r.observable == "energy_residual")
            .map_or(String::new(), |r| {
                format!("   energy residual {:.1e}", r.value)
            });
        let cost = at.first().map_or(f64::NAN, |r| r.cost);
        let _ = writeln!(
            out,
            "    nearest measured {nearest} {unit} (this scene: {here:.3}): {}{energy}   cost {cost:.0} s per simulated s",
            cells.join("   ")
        );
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
