//! One setting of an accuracy sweep: the engine driven from a prepared state, period by
//! period, with the steady-state observables measured in independent windows.

use std::time::Instant;

use anyhow::{Context, Result};
use simulate::collision::{self, Partner};
use simulate::engine::{Dynamics, Start, State, build};
use simulate::run::diagnostics;
use simulate::scene::{Boundary, Scene};

use analyze::box2d::PlaneBox;
use analyze::frame::Frame;
use analyze::lindemann::{Lindemann, LindemannParams, LindemannResult};
use analyze::phase::{PhaseParams, analyze_frame};

/// Phases of the first touch over which isolated collisions are measured.
pub const COLLISION_PHASES: usize = 32;

/// A steady-state mean and its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub mean: f64,
    /// The larger of the two estimates below: the standard deviation of the window
    /// means over √windows, and σ √(2τ/n) from the integrated autocorrelation time τ of
    /// the per-period series (NaN with one window).
    pub se: f64,
    pub windows: usize,
    /// Integrated autocorrelation time of the per-period series, periods (NaN when the
    /// estimate is made of window values only).
    pub tau: f64,
}

/// Integrated autocorrelation time τ = ½ + Σ ρ(t), summed up to the first lag M with
/// M ≥ 5 τ(M) (Sokal's automatic window), in samples.
pub fn autocorrelation_time(x: &[f64]) -> f64 {
    let n = x.len();
    let m = mean(x);
    let c0 = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n as f64;
    if n < 4 || c0 <= 0.0 {
        return 0.5;
    }
    let mut tau = 0.5;
    for lag in 1..n / 2 {
        let c = (0..n - lag)
            .map(|i| (x[i] - m) * (x[i + lag] - m))
            .sum::<f64>()
            / n as f64;
        tau += c / c0;
        if lag as f64 >= 5.0 * tau {
            break;
        }
    }
    tau.max(0.5)
}

impl Estimate {
    /// Mean of `values` (one per period, in time order), with its error from `windows`
    /// contiguous windows of equal length (the first `len % windows` values dropped) and
    /// from the autocorrelation time, whichever is larger.
    pub fn of_series(values: &[f64], windows: usize) -> Option<Self> {
        let w = values.len() / windows.max(1);
        if w == 0 {
            return None;
        }
        let kept = &values[values.len() - w * windows..];
        let means: Vec<f64> = kept.chunks_exact(w).map(mean).collect();
        let by_windows = Self::of_samples(&means);
        let n = kept.len() as f64;
        let m = mean(kept);
        let var = kept.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
        let tau = autocorrelation_time(kept);
        let by_tau = (2.0 * tau * var / n).sqrt();
        Some(Self {
            se: by_windows.se.max(by_tau),
            tau,
            ..by_windows
        })
    }

    /// Mean and standard error of independent samples.
    pub fn of_samples(samples: &[f64]) -> Self {
        let n = samples.len() as f64;
        let mean = samples.iter().sum::<f64>() / n;
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        Self {
            mean,
            se: (var / n).sqrt(),
            windows: samples.len(),
            tau: f64::NAN,
        }
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// How long a setting runs and how its measurement is split.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    /// Periods run after switching to the setting before measuring.
    pub settle_periods: u64,
    /// Periods measured.
    pub measure_periods: u64,
    /// Independent windows the measurement is split into.
    pub windows: usize,
    /// Whether to analyse the particle structure (A_c/A_p, ψ₄) of every measured period.
    pub structure: bool,
    /// Whether to compare f64 frames with their f32 rounding (needs `structure`).
    pub precision: bool,
}

/// f32 frames against f64 frames of the same trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct PrecisionComparison {
    pub frames: usize,
    /// Largest |Δ| over the frames of the mean |ψ₄| and of A_c/A_p, and of the number
    /// of particles classified square.
    pub max_psi4_difference: f64,
    pub max_area_difference: f64,
    pub max_square_count_difference: usize,
    /// Mean of the f64 values, for scale.
    pub mean_psi4: f64,
    pub mean_area: f64,
    /// Lindemann ratios per window: (f64, f32).
    pub lindemann: Vec<(LindemannResult, LindemannResult)>,
}

/// What one setting measured.
#[derive(Debug, Clone, PartialEq)]
pub struct SettingMeasurement {
    pub dt: f64,
    /// Engine wall time per simulated second (stepping only, not the analysis), s.
    pub wall_per_simulated_second: f64,
    pub pair: collision::Sweep,
    pub wall: collision::Sweep,
    pub t_xy: Estimate,
    pub t_z: Estimate,
    /// Σ|injected − dissipated − ΔE| / Σ injected per window, E the total mechanical
    /// energy (kinetic, rotational, gravitational, elastic) at the period ends.
    pub energy_residual: Estimate,
    pub area_fraction: Option<Estimate>,
    pub psi4: Option<Estimate>,
    /// Largest overlap over the measured periods, σ.
    pub max_overlap: f64,
    pub precision: Option<PrecisionComparison>,
}

/// The engine's state after `periods` drive periods of `scene` from its own initial
/// condition.
pub fn prepare(scene: &Scene, periods: u64) -> Result<State> {
    let mut e = from_initial_condition(scene)?;
    advance_periods(scene, e.as_mut(), periods, |_, _| Ok(()))?;
    Ok(e.state())
}

/// An engine at step 0 from the scene's own initial condition, at its first Γ.
pub fn from_initial_condition(scene: &Scene) -> Result<Box<dyn Dynamics>> {
    let st = simulate::init::initial_state(scene).context("initial condition")?;
    let start = Start::Fresh {
        state: &st,
        step: 0,
    };
    Ok(build(scene, start, scene.protocol.initial_gamma())?)
}

/// The step at which period `p` (counted from step 0) ends.
fn period_end(scene: &Scene, p: u64) -> u64 {
    (p as f64 * scene.period() / scene.dt).round() as u64
}

/// Advances `periods` periods from the current step (a period end), calling `each`
/// after every one; returns the wall time spent stepping.
fn advance_periods(
    scene: &Scene,
    e: &mut dyn Dynamics,
    periods: u64,
    mut each: impl FnMut(&mut dyn Dynamics, f64) -> Result<()>,
) -> Result<f64> {
    let first = (e.step() as f64 * scene.dt / scene.period()).round() as u64;
    let mut total = 0.0;
    for p in first + 1..=first + periods {
        let steps = period_end(scene, p) - e.step();
        let t0 = Instant::now();
        e.advance(steps)
            .with_context(|| format!("period {p} (t = {:.4} s)", e.time()))?;
        let wall = t0.elapsed().as_secs_f64();
        total += wall;
        each(e, wall)?;
    }
    Ok(total)
}

/// The analysis frame of the engine's state.
fn frame_of(scene: &Scene, e: &dyn Dynamics, st: &State) -> Result<Frame> {
    let region = match scene.boundary {
        Boundary::Periodic { lx, ly } => PlaneBox::periodic(lx, ly)?,
        Boundary::Circular { diameter } => PlaneBox::disk(diameter)?,
    };
    let drive = e.drive();
    Ok(Frame {
        time: e.time(),
        step: e.step(),
        gamma: scene.protocol.initial_gamma(),
        drive_phase: drive.phase_at(e.time()),
        region,
        plate_z: drive.at(e.time()).0,
        gap: scene.gap,
        sigma: scene.diameter,
        mass: scene.mass,
        ids: (0..st.len() as u32).collect(),
        positions: (0..st.len()).map(|i| [st.x[i], st.y[i], st.z[i]]).collect(),
        velocities: (0..st.len())
            .map(|i| [st.vx[i], st.vy[i], st.vz[i]])
            .collect(),
    })
}

/// The frame as an f32 archive stores it (each coordinate rounded to f32).
fn rounded(frame: &Frame) -> Frame {
    let r = |v: &[f64; 3]| v.map(|x| x as f32 as f64);
    Frame {
        positions: frame.positions.iter().map(r).collect(),
        velocities: frame.velocities.iter().map(r).collect(),
        ..frame.clone()
    }
}

/// Runs `scene` from `start` for the schedule and measures it.
pub fn measure(scene: &Scene, start: &State, schedule: &Schedule) -> Result<SettingMeasurement> {
    let pair = collision::sweep(scene, Partner::Pair, COLLISION_PHASES)?;
    let wall = collision::sweep(scene, Partner::Plate, COLLISION_PHASES)?;
    let mut e = build(
        scene,
        Start::Fresh {
            state: start,
            step: 0,
        },
        scene.protocol.initial_gamma(),
    )?;
    advance_periods(scene, e.as_mut(), schedule.settle_periods, |e, _| {
        e.take_totals();
        Ok(())
    })?;
    let energy = |d: &schemas::Diagnostics| {
        d.kinetic_xy + d.kinetic_z + d.kinetic_rot + d.potential_gravity + d.potential_elastic
    };
    let mut previous = energy(&diagnostics(
        scene,
        e.as_mut(),
        scene.protocol.initial_gamma(),
        0.0,
    ));
    let (mut t_xy, mut t_z, mut residual, mut injected) = (vec![], vec![], vec![], vec![]);
    let (mut area, mut psi4) = (vec![], vec![]);
    let mut max_overlap = 0.0f64;
    let phase = PhaseParams::default();
    let per_window = (schedule.measure_periods as usize / schedule.windows.max(1)).max(1);
    let mut precision = schedule.precision.then(|| PrecisionComparison {
        frames: 0,
        max_psi4_difference: 0.0,
        max_area_difference: 0.0,
        max_square_count_difference: 0,
        mean_psi4: 0.0,
        mean_area: 0.0,
        lindemann: Vec::new(),
    });
    let new_pair = || -> Result<(Lindemann, Lindemann)> {
        let p = LindemannParams::default();
        Ok((Lindemann::new(p)?, Lindemann::new(p)?))
    };
    let mut windows = new_pair()?;
    let mut in_window = 0usize;
    let stepping = advance_periods(scene, e.as_mut(), schedule.measure_periods, |e, wall| {
        let d = diagnostics(scene, e, scene.protocol.initial_gamma(), wall);
        let now = energy(&d);
        residual.push((d.energy_injected - d.energy_dissipated - (now - previous)).abs());
        injected.push(d.energy_injected);
        previous = now;
        t_xy.push(d.temperature_xy);
        t_z.push(d.temperature_z);
        max_overlap = max_overlap.max(d.max_overlap);
        if schedule.structure {
            let st = e.state();
            let frame = frame_of(scene, e, &st)?;
            let f32_frame = precision.as_ref().map(|_| rounded(&frame));
            let exact = analyze_frame(frame, &phase)?;
            let s = exact.structure.summary;
            area.push(s.square_area_fraction);
            psi4.push(s.mean_psi4);
            if let (Some(p), Some(f)) = (precision.as_mut(), f32_frame) {
                let low = analyze_frame(f, &phase)?;
                let l = low.structure.summary;
                p.frames += 1;
                p.max_psi4_difference =
                    p.max_psi4_difference.max((l.mean_psi4 - s.mean_psi4).abs());
                p.max_area_difference = p
                    .max_area_difference
                    .max((l.square_area_fraction - s.square_area_fraction).abs());
                p.max_square_count_difference = p
                    .max_square_count_difference
                    .max(l.square_count.abs_diff(s.square_count));
                windows.0.accumulate(&exact)?;
                windows.1.accumulate(&low)?;
                in_window += 1;
                if in_window == per_window {
                    let (a, b) = std::mem::replace(&mut windows, new_pair()?);
                    if let (Ok(a), Ok(b)) = (a.finish(), b.finish()) {
                        p.lindemann.push((a, b));
                    }
                    in_window = 0;
                }
            }
        }
        Ok(())
    })?;
    if let Some(p) = precision.as_mut() {
        p.mean_psi4 = mean(&psi4);
        p.mean_area = mean(&area);
    }
    let k = schedule.windows;
    let est = |v: &[f64]| Estimate::of_series(v, k);
    let no_windows = || anyhow::anyhow!("fewer measured periods than windows ({k})");
    // The residual of a window is Σ|r|/Σ injected over its periods, not the mean of the
    // per-period ratios.
    let w = residual.len() / k.max(1);
    if w == 0 {
        return Err(no_windows());
    }
    let skip = residual.len() - w * k;
    let sum = |v: &[f64]| v.iter().sum::<f64>();
    let values: Vec<f64> = residual[skip..]
        .chunks_exact(w)
        .zip(injected[skip..].chunks_exact(w))
        .map(|(r, i)| sum(r) / sum(i))
        .collect();
    let energy_residual = Estimate::of_samples(&values);
    Ok(SettingMeasurement {
        dt: scene.dt,
        wall_per_simulated_second: stepping / (schedule.measure_periods as f64 * scene.period()),
        pair,
        wall,
        t_xy: est(&t_xy).ok_or_else(no_windows)?,
        t_z: est(&t_z).ok_or_else(no_windows)?,
        energy_residual,
        area_fraction: if schedule.structure { est(&area) } else { None },
        psi4: if schedule.structure { est(&psi4) } else { None },
        max_overlap,
        precision,
    })
}
