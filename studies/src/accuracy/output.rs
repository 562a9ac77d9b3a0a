//! The accuracy report as files: a tidy CSV (one row per scene, setting and
//! observable), the convergence, precision and cost tables as CSV, a Markdown report,
//! and log–log figures of error against cost, of the contact error against dt and of
//! cost against N.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};

use super::measure::Estimate;
use super::{AccuracyReport, Knob, SceneReport, SettingResult};
use analyze::plot::{LegendCorner, LogSeries, plot_loglog};

/// How many combined standard errors a difference must exceed to count as real.
pub const SIGNIFICANCE: f64 = 2.0;

/// A relative error against the reference with its uncertainty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeError {
    pub error: f64,
    pub uncertainty: f64,
}

impl RelativeError {
    fn of(value: Estimate, reference: Estimate) -> Self {
        let r = reference.mean;
        let se = |e: Estimate| if e.se.is_finite() { e.se } else { 0.0 };
        Self {
            error: (value.mean - r) / r,
            uncertainty: (se(value).powi(2) + se(reference).powi(2)).sqrt() / r.abs(),
        }
    }

    /// Whether the error is larger than the noise.
    pub fn significant(&self) -> bool {
        self.error.abs() > SIGNIFICANCE * self.uncertainty
    }

    fn cell(&self, is_reference: bool) -> String {
        if is_reference {
            return "reference".into();
        }
        let text = format!(
            "{:+.2} % ± {:.2} %",
            100.0 * self.error,
            100.0 * self.uncertainty
        );
        if self.significant() {
            text
        } else {
            format!("{text} (noise)")
        }
    }
}

/// The steady-state observables of a setting, (name, value).
fn observables(s: &SettingResult) -> Vec<(&'static str, Estimate)> {
    let m = &s.measurement;
    let mut v = vec![("t_xy", m.t_xy), ("t_z", m.t_z)];
    if let Some(a) = m.area_fraction {
        v.push(("area_fraction", a));
    }
    if let Some(p) = m.psi4 {
        v.push(("mean_psi4", p));
    }
    v.push(("energy_residual", m.energy_residual));
    v
}

fn restitution_estimate(r: &simulate::collision::Sweep) -> Estimate {
    Estimate {
        mean: r.mean_restitution,
        se: 0.0,
        windows: r.phases,
        tau: f64::NAN,
    }
}

/// The tidy CSV of every scene, setting and observable.
pub fn tidy_csv(report: &AccuracyReport) -> String {
    let mut out = String::from(
        "scene,sweep,steps_per_contact,contact_time_s,dt_s,wall_s_per_simulated_s,observable,value,se,windows,autocorrelation_periods,reference_value,reference_se,relative_error,relative_uncertainty,significant,analytic,worst_relative_error_vs_analytic\n",
    );
    for scene in &report.scenes {
        for knob in [Knob::StepsPerContact, Knob::ContactTime] {
            let reference = scene.reference(knob);
            for s in scene.sweep(knob) {
                let m = &s.measurement;
                let mut rows: Vec<(&str, Estimate, Estimate, String, String)> = Vec::new();
                for ((name, r), (_, rr)) in
                    [("restitution_pair", &m.pair), ("restitution_wall", &m.wall)]
                        .into_iter()
                        .zip([
                            ("", &reference.measurement.pair),
                            ("", &reference.measurement.wall),
                        ])
                {
                    rows.push((
                        name,
                        restitution_estimate(r),
                        restitution_estimate(rr),
                        format!("{}", r.analytic_restitution),
                        format!("{}", r.worst_restitution_error),
                    ));
                }
                for ((name, v), (_, rv)) in observables(s).into_iter().zip(observables(reference)) {
                    rows.push((name, v, rv, String::new(), String::new()));
                }
                for (name, v, rv, analytic, worst) in rows {
                    let rel = RelativeError::of(v, rv);
                    let _ = writeln!(
                        out,
                        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                        scene.name,
                        knob.name(),
                        s.steps_per_contact,
                        s.contact_time,
                        m.dt,
                        m.wall_per_simulated_second,
                        name,
                        v.mean,
                        v.se,
                        v.windows,
                        v.tau,
                        rv.mean,
                        rv.se,
                        rel.error,
                        rel.uncertainty,
                        rel.significant(),
                        analytic,
                        worst
                    );
                }
            }
        }
    }
    out
}

fn convergence_csv(report: &AccuracyReport) -> String {
    let mut out = String::from(
        "steps_per_contact,dt_s,partner,analytic_restitution,mean_restitution,mean_relative_error,worst_relative_error,worst_contact_time_error,phases\n",
    );
    for r in &report.convergence {
        for c in [&r.pair, &r.wall] {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{}",
                r.steps_per_contact,
                r.dt,
                c.partner.name(),
                c.analytic_restitution,
                c.mean_restitution,
                c.mean_restitution_error(),
                c.worst_restitution_error,
                c.worst_contact_time_error,
                c.phases
            );
        }
    }
    out
}

fn cost_csv(report: &AccuracyReport) -> String {
    let mut out = String::from(
        "count,steps,ns_per_particle_step,wall_s_per_simulated_s,bytes_per_particle,threads\n",
    );
    for c in &report.cost {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{}",
            c.count,
            c.steps,
            c.ns_per_particle_step,
            c.wall_per_simulated_second,
            c.bytes_per_particle,
            report.threads
        );
    }
    out
}

/// Least-squares slope of log y against log x.
pub fn log_slope(points: &[(f64, f64)]) -> f64 {
    let p: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = p.len() as f64;
    let (mx, my) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// Observed convergence orders of the worst restitution error (pair, wall).
pub fn convergence_orders(report: &AccuracyReport) -> (f64, f64) {
    let pts = |f: &dyn Fn(&super::ConvergenceRow) -> f64| -> Vec<(f64, f64)> {
        report.convergence.iter().map(|r| (r.dt, f(r))).collect()
    };
    (
        log_slope(&pts(&|r| r.pair.worst_restitution_error)),
        log_slope(&pts(&|r| r.wall.worst_restitution_error)),
    )
}

fn sweep_table(out: &mut String, scene: &SceneReport, knob: Knob) {
    let reference = scene.reference(knob);
    let has_area = reference.measurement.area_fraction.is_some();
    let _ = writeln!(
        out,
        "| steps/contact | t_c (ms) | dt (µs) | cost (s per simulated s) | e pair: worst vs analytic | e wall: worst vs analytic | T_xy | T_z |{} energy residual |",
        if has_area { " A_c/A_p |" } else { "" }
    );
    let _ = writeln!(
        out,
        "|---:|---:|---:|---:|---:|---:|---:|---:|{}---:|",
        if has_area { "---:|" } else { "" }
    );
    for s in scene.sweep(knob) {
        let m = &s.measurement;
        let is_ref = std::ptr::eq(s, reference);
        let rel = |v: Estimate, r: Estimate| RelativeError::of(v, r).cell(is_ref);
        let rm = &reference.measurement;
        let area = match (m.area_fraction, rm.area_fraction) {
            (Some(a), Some(r)) => format!(" {} |", rel(a, r)),
            _ => String::new(),
        };
        let _ = writeln!(
            out,
            "| {} | {:.3} | {:.3} | {:.1} | {:.3} % | {:.3} % | {} | {} |{area} {:.2e} ± {:.1e} |",
            s.steps_per_contact,
            s.contact_time * 1e3,
            m.dt * 1e6,
            m.wall_per_simulated_second,
            100.0 * m.pair.worst_restitution_error,
            100.0 * m.wall.worst_restitution_error,
            rel(m.t_xy, rm.t_xy),
            rel(m.t_z, rm.t_z),
            m.energy_residual.mean,
            m.energy_residual.se
        );
    }
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cpu}, {cores} cores")
}

fn commit() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_else(|| "unknown".into())
}

/// The Markdown report.
pub fn markdown(report: &AccuracyReport, command: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Accuracy report{}\n",
        if report.quick { " (quick)" } else { "" }
    );
    let _ = writeln!(
        out,
        "Made by `{command}` at commit `{}` on {} ({} threads), {}; the whole report took {:.0} s.\n",
        commit(),
        machine(),
        report.threads,
        humantime::format_rfc3339_seconds(std::time::SystemTime::now()),
        report.wall_seconds
    );
    let s0 = &report.scenes[0];
    let sch = &s0.settings[0].measurement;
    let plan = &report.plan;
    let _ = writeln!(
        out,
        "Every setting of a scene starts from one state, prepared for {} drive periods at the scene's own \
         setting from its initial condition; it then runs {} periods at its own setting, and the next {} \
         periods are measured (one value per period, at the period's end), split into {} windows of equal \
         length. The standard error of a mean is the larger of the spread of the window means over √{} and \
         σ √(2τ/n) from the integrated autocorrelation time τ of the per-period series (listed below the \
         tables). Errors are relative to the reference setting of the sweep (the finest, or the stiffest), \
         ± the combined standard error; \"(noise)\" marks a difference within {SIGNIFICANCE} combined standard \
         errors. Restitution errors are against the analytic spring-dashpot value, worst over {} phases of \
         the first touch within a step (no statistical error: a collision is deterministic). Energy \
         residual: Σ|injected − dissipated − ΔE| / Σ injected over the periods of a window (E kinetic + \
         rotational + gravitational + elastic), ± its window spread. Cost: engine wall time per simulated \
         second (stepping only, not the analysis), on a shared machine: read ratios, not absolute figures.\n",
        plan.prepare_periods,
        plan.schedule.settle_periods,
        plan.schedule.measure_periods,
        sch.t_xy.windows,
        sch.t_xy.windows,
        sch.pair.phases
    );
    for scene in &report.scenes {
        let _ = writeln!(
            out,
            "## {} scene: `{}` (N = {}, ρ = {:.3}, Γ = {}; own setting {} steps/contact, t_c = {} ms)\n",
            scene.name,
            scene.path.display(),
            scene.count,
            scene.packing_fraction,
            scene.gamma,
            scene.steps_per_contact,
            scene.contact_time * 1e3
        );
        for (knob, title) in [
            (
                Knob::StepsPerContact,
                "Steps per contact at fixed stiffness",
            ),
            (
                Knob::ContactTime,
                "Contact time at fixed restitution and steps per contact",
            ),
        ] {
            let _ = writeln!(out, "### {title}\n");
            sweep_table(&mut out, scene, knob);
            for f in scene.failed.iter().filter(|f| f.knob == knob) {
                let _ = writeln!(
                    out,
                    "\n{} steps/contact, t_c = {} ms: **the run stopped**: {}",
                    f.steps_per_contact,
                    f.contact_time * 1e3,
                    f.reason
                );
            }
            let taus: Vec<String> = observables(scene.reference(knob))
                .into_iter()
                .filter(|(_, e)| e.tau.is_finite())
                .map(|(name, e)| format!("{name} {:.1}", e.tau))
                .collect();
            let _ = writeln!(
                out,
                "\nAutocorrelation times at the reference setting, periods: {}.",
                taus.join(", ")
            );
            let _ = writeln!(
                out,
                "\n![error against cost](error_vs_cost_{}_{}.png)\n",
                scene.name,
                knob.name()
            );
        }
    }
    let (op, ow) = convergence_orders(report);
    let _ = writeln!(out, "## Convergence of an isolated contact\n");
    let _ = writeln!(
        out,
        "Least-squares order of the worst restitution error against dt: pair {op:.2}, wall {ow:.2}.\n"
    );
    let _ = writeln!(
        out,
        "| steps/contact | pair: worst error | pair: mean error | wall: worst error | wall: mean error |"
    );
    let _ = writeln!(out, "|---:|---:|---:|---:|---:|");
    for r in &report.convergence {
        let _ = writeln!(
            out,
            "| {} | {:.2e} | {:+.2e} | {:.2e} | {:+.2e} |",
            r.steps_per_contact,
            r.pair.worst_restitution_error,
            r.pair.mean_restitution_error(),
            r.wall.worst_restitution_error,
            r.wall.mean_restitution_error()
        );
    }
    let _ = writeln!(out, "\n![convergence](convergence.png)\n");
    if let Some(p) = report
        .scenes
        .iter()
        .flat_map(|s| &s.settings)
        .find_map(|s| s.measurement.precision.as_ref())
    {
        let _ = writeln!(out, "## f32 frames against f64 frames\n");
        let _ = writeln!(
            out,
            "The reference scene at its own setting; each measured frame analysed as computed (f64) and rounded to f32 as an f32 archive stores it. Over {} frames: largest |Δ mean ψ₄| = {:.2e} (mean ψ₄ {:.4}), largest |Δ A_c/A_p| = {:.2e} (mean {:.4}), largest difference in the number of square particles = {}.\n",
            p.frames,
            p.max_psi4_difference,
            p.mean_psi4,
            p.max_area_difference,
            p.mean_area,
            p.max_square_count_difference
        );
        if !p.lindemann.is_empty() {
            let _ = writeln!(
                out,
                "| window | particles (f64 / f32) | classic ratio f64 | f32 | relative ratio f64 | f32 |"
            );
            let _ = writeln!(out, "|---:|---:|---:|---:|---:|---:|");
            for (k, (a, b)) in p.lindemann.iter().enumerate() {
                let _ = writeln!(
                    out,
                    "| {k} | {} / {} | {:.6} | {:.6} | {:.6} | {:.6} |",
                    a.particles, b.particles, a.classic, b.classic, a.relative, b.relative
                );
            }
            let _ = writeln!(out);
        }
    }
    let _ = writeln!(out, "## Cost against N\n");
    let _ = writeln!(
        out,
        "The reference scene's density and time step, N varied (box scaled); {} threads, from the initial condition after 100 warm-up steps. Memory: the heap the engine holds after the warm-up (state, neighbor list, cells), counted by the allocator.\n",
        report.threads
    );
    let _ = writeln!(
        out,
        "| N | steps timed | ns per particle-step | s per simulated s | s per simulated s per 1000 particles | engine heap bytes per particle |"
    );
    let _ = writeln!(out, "|---:|---:|---:|---:|---:|---:|");
    for c in &report.cost {
        let _ = writeln!(
            out,
            "| {} | {} | {:.1} | {:.2} | {:.3} | {:.0} |",
            c.count,
            c.steps,
            c.ns_per_particle_step,
            c.wall_per_simulated_second,
            c.wall_per_simulated_second * 1000.0 / c.count as f64,
            c.bytes_per_particle
        );
    }
    let _ = writeln!(out, "\n![cost against N](cost_vs_n.png)");
    out
}

fn error_figure(scene: &SceneReport, knob: Knob, path: &Path) -> Result<()> {
    let reference = scene.reference(knob);
    let sweep = scene.sweep(knob);
    let cost = |s: &SettingResult| s.measurement.wall_per_simulated_second;
    let mut series = Vec::new();
    let mut rel_series = |label: &str, get: &dyn Fn(&SettingResult) -> Option<Estimate>| {
        let Some(r) = get(reference) else { return };
        let (mut points, mut bars) = (Vec::new(), Vec::new());
        for s in sweep.iter().filter(|s| !std::ptr::eq(**s, reference)) {
            if let Some(v) = get(s) {
                let e = RelativeError::of(v, r);
                points.push((cost(s), e.error.abs()));
                bars.push(e.uncertainty);
            }
        }
        series.push(LogSeries {
            label: label.into(),
            points,
            bars,
            dashed: false,
        });
    };
    rel_series("T_xy: |relative error| vs reference", &|s| {
        Some(s.measurement.t_xy)
    });
    rel_series("T_z", &|s| Some(s.measurement.t_z));
    rel_series("A_c/A_p", &|s| s.measurement.area_fraction);
    let abs_series = |label: &str, get: &dyn Fn(&SettingResult) -> (f64, f64)| LogSeries {
        label: label.into(),
        points: sweep.iter().map(|s| (cost(s), get(s).0)).collect(),
        bars: sweep.iter().map(|s| get(s).1).collect(),
        dashed: true,
    };
    series.push(abs_series("e pair: worst error vs analytic", &|s| {
        (s.measurement.pair.worst_restitution_error, 0.0)
    }));
    series.push(abs_series("e wall: worst error vs analytic", &|s| {
        (s.measurement.wall.worst_restitution_error, 0.0)
    }));
    series.push(abs_series("energy residual", &|s| {
        (
            s.measurement.energy_residual.mean,
            s.measurement.energy_residual.se,
        )
    }));
    plot_loglog(
        LegendCorner::UpperRight,
        &format!("{} scene, sweep of {}", scene.name, knob.name()),
        "wall-clock s per simulated s",
        "relative error",
        &series,
        path,
    )
    .map_err(|e| anyhow::anyhow!("{e}"))
}

fn convergence_figure(report: &AccuracyReport, path: &Path) -> Result<()> {
    let line = |label: String, f: &dyn Fn(&super::ConvergenceRow) -> f64| LogSeries {
        label,
        points: report
            .convergence
            .iter()
            .map(|r| (1.0 / r.steps_per_contact, f(r)))
            .collect(),
        bars: Vec::new(),
        dashed: false,
    };
    let (op, ow) = convergence_orders(report);
    let mut series = vec![
        line(format!("pair, worst over phases (order {op:.2})"), &|r| {
            r.pair.worst_restitution_error
        }),
        line(format!("wall, worst over phases (order {ow:.2})"), &|r| {
            r.wall.worst_restitution_error
        }),
        line("pair, |mean over phases|".into(), &|r| {
            r.pair.mean_restitution_error().abs()
        }),
        line("wall, |mean over phases|".into(), &|r| {
            r.wall.mean_restitution_error().abs()
        }),
    ];
    if let Some(first) = report.convergence.first() {
        let (x0, y0) = (
            1.0 / first.steps_per_contact,
            first.pair.worst_restitution_error,
        );
        series.push(LogSeries {
            label: "slope 1".into(),
            points: report
                .convergence
                .iter()
                .map(|r| {
                    let x = 1.0 / r.steps_per_contact;
                    (x, y0 * x / x0)
                })
                .collect(),
            bars: Vec::new(),
            dashed: true,
        });
    }
    plot_loglog(
        LegendCorner::UpperLeft,
        "Restitution error of an isolated contact",
        "dt / t_c (1 / steps per contact)",
        "|relative error in e|",
        &series,
        path,
    )
    .map_err(|e| anyhow::anyhow!("{e}"))
}

fn cost_figure(report: &AccuracyReport, path: &Path) -> Result<()> {
    let points: Vec<(f64, f64)> = report
        .cost
        .iter()
        .map(|c| (c.count as f64, c.wall_per_simulated_second))
        .collect();
    let mut series = vec![LogSeries {
        label: format!("measured, {} threads", report.threads),
        points: points.clone(),
        bars: Vec::new(),
        dashed: false,
    }];
    if let Some(&(x0, y0)) = points.first() {
        series.push(LogSeries {
            label: "linear in N".into(),
            points: points.iter().map(|&(x, _)| (x, y0 * x / x0)).collect(),
            bars: Vec::new(),
            dashed: true,
        });
    }
    plot_loglog(
        LegendCorner::UpperLeft,
        "Engine cost against N (reference density and dt)",
        "N",
        "wall-clock s per simulated s",
        &series,
        path,
    )
    .map_err(|e| anyhow::anyhow!("{e}"))
}

/// Writes every file of the report into `dir`.
pub fn write(report: &AccuracyReport, dir: &Path, command: &str) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let put = |name: &str, text: String| -> Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))
    };
    put("accuracy.csv", tidy_csv(report))?;
    put("convergence.csv", convergence_csv(report))?;
    put("cost.csv", cost_csv(report))?;
    put("report.md", markdown(report, command))?;
    for scene in &report.scenes {
        for knob in [Knob::StepsPerContact, Knob::ContactTime] {
            let name = format!("error_vs_cost_{}_{}.png", scene.name, knob.name());
            error_figure(scene, knob, &dir.join(name))?;
        }
    }
    convergence_figure(report, &dir.join("convergence.png"))?;
    cost_figure(report, &dir.join("cost_vs_n.png"))?;
    Ok(())
}
