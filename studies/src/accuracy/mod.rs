//! `studies accuracy`: speed against error. For a scene (default the reference scene)
//! and a dilute gas scene, sweep the steps per contact at fixed stiffness and the
//! contact time (stiffness) at fixed restitution and steps per contact, and measure for
//! every setting its cost and the error, against the stiffest and finest setting, of
//! the pair and wall restitution, the steady-state granular temperatures, the
//! square-phase area fraction and the energy budget. Also: the integrator's convergence
//! order for a contact, f32 against f64 frames, and cost against N.
//!
//! It lives in `studies` because it needs both crates: `simulate` for the engine (as a
//! library; runs are driven in memory, no archive is written) and `analyze` for the
//! structure of the frames. Neither of those depends on the other.

pub mod alloc;
pub mod cost;
pub mod measure;
pub mod output;
pub mod variant;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use simulate::collision::{self, Partner};
use simulate::scene::Scene;

use cost::CostRow;
use measure::{Schedule, SettingMeasurement};
use variant::Change;

/// Which knob a sweep turns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Knob {
    StepsPerContact,
    ContactTime,
}

impl Knob {
    pub fn name(self) -> &'static str {
        match self {
            Knob::StepsPerContact => "steps_per_contact",
            Knob::ContactTime => "contact_time",
        }
    }
}

/// The sizes of a report: `full` for docs/accuracy.md, `quick` to check the machinery.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub steps_per_contact: Vec<f64>,
    /// Pair contact times, s.
    pub contact_times: Vec<f64>,
    /// Drive periods the common starting state is prepared for (at the scene's own
    /// setting, from its initial condition).
    pub prepare_periods: u64,
    pub schedule: Schedule,
    /// Particle count for the scene (None: the scene's own) and for the gas scene.
    pub count: Option<usize>,
    pub gas_count: Option<usize>,
    /// Steps per contact of the convergence-order figure.
    pub convergence: Vec<f64>,
    /// N of the cost table, with the steps timed at each.
    pub cost_counts: Vec<usize>,
    pub cost_particle_steps: f64,
}

impl Plan {
    pub fn full() -> Self {
        Self {
            steps_per_contact: vec![10.0, 20.0, 50.0, 100.0, 200.0],
            contact_times: vec![5e-5, 1e-4, 2e-4, 5e-4, 1e-3],
            prepare_periods: 300,
            schedule: Schedule {
                settle_periods: 90,
                measure_periods: 180,
                windows: 6,
                structure: true,
                precision: true,
            },
            count: None,
            gas_count: None,
            convergence: vec![
                10.0, 14.0, 20.0, 28.0, 50.0, 70.0, 100.0, 140.0, 200.0, 400.0,
            ],
            cost_counts: vec![500, 1000, 2000, 5000, 10000, 20000, 50000],
            cost_particle_steps: 4e7,
        }
    }

    pub fn quick() -> Self {
        Self {
            steps_per_contact: vec![10.0, 20.0, 40.0],
            contact_times: vec![2.5e-4, 5e-4, 1e-3],
            prepare_periods: 12,
            schedule: Schedule {
                settle_periods: 3,
                measure_periods: 12,
                windows: 4,
                structure: true,
                precision: true,
            },
            count: Some(300),
            gas_count: Some(100),
            convergence: vec![10.0, 20.0, 40.0, 80.0],
            cost_counts: vec![300, 1000, 3000],
            cost_particle_steps: 1e6,
        }
    }
}

/// One setting of a sweep and what it measured.
#[derive(Debug, Clone, PartialEq)]
pub struct SettingResult {
    pub knob: Knob,
    pub steps_per_contact: f64,
    /// Pair contact time, s.
    pub contact_time: f64,
    pub measurement: SettingMeasurement,
}

/// Both sweeps of one scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneReport {
    pub name: String,
    pub path: PathBuf,
    pub count: usize,
    pub gamma: f64,
    pub packing_fraction: f64,
    /// The scene's own steps per contact and pair contact time.
    pub steps_per_contact: f64,
    pub contact_time: f64,
    pub settings: Vec<SettingResult>,
    /// Settings the engine refused to continue (a run that went bad), with the reason.
    pub failed: Vec<FailedSetting>,
}

/// A setting whose run stopped with an error.
#[derive(Debug, Clone, PartialEq)]
pub struct FailedSetting {
    pub knob: Knob,
    pub steps_per_contact: f64,
    pub contact_time: f64,
    pub reason: String,
}

impl SceneReport {
    /// The settings of one sweep, in sweep order.
    pub fn sweep(&self, knob: Knob) -> Vec<&SettingResult> {
        self.settings.iter().filter(|s| s.knob == knob).collect()
    }

    /// The reference of a sweep: the finest (most steps per contact) or the stiffest
    /// (shortest contact) setting.
    pub fn reference(&self, knob: Knob) -> &SettingResult {
        let sweep = self.sweep(knob);
        let key = |s: &&SettingResult| match knob {
            Knob::StepsPerContact => s.steps_per_contact,
            Knob::ContactTime => -s.contact_time,
        };
        sweep
            .into_iter()
            .max_by(|a, b| key(a).total_cmp(&key(b)))
            .expect("a sweep has settings")
    }
}

/// One row of the convergence-order table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvergenceRow {
    pub steps_per_contact: f64,
    pub dt: f64,
    pub pair: collision::Sweep,
    pub wall: collision::Sweep,
}

/// Everything `studies accuracy` measured.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyReport {
    pub quick: bool,
    pub plan: Plan,
    pub threads: usize,
    pub scenes: Vec<SceneReport>,
    pub convergence: Vec<ConvergenceRow>,
    pub cost: Vec<CostRow>,
    /// Wall time of the whole report, s.
    pub wall_seconds: f64,
}

fn load(path: &Path) -> Result<(Scene, String)> {
    Scene::from_file(path).map_err(|e| anyhow::anyhow!("{e}"))
}

fn sweep_scene(
    path: &Path,
    name: &str,
    count: Option<usize>,
    plan: &Plan,
    schedule: Schedule,
    log: &mut impl FnMut(&str),
) -> Result<SceneReport> {
    let (file_scene, file_text) = load(path)?;
    let label = path.display().to_string();
    let (text, base) = variant::apply(
        &file_text,
        &file_scene,
        &Change {
            steps_per_contact: None,
            contact_time: None,
            count,
        },
        &label,
    )?;
    log(&format!(
        "{name}: N = {}, preparing {} periods at the scene's setting",
        base.count, plan.prepare_periods
    ));
    let start = measure::prepare(&base, plan.prepare_periods)
        .with_context(|| format!("{label}: preparing the common starting state"))?;
    let mut settings: Vec<SettingResult> = Vec::new();
    let mut failed = Vec::new();
    let own = (base.steps_per_contact, base.pair.contact_time);
    let mut wanted: Vec<(Knob, f64, f64)> = Vec::new();
    for &spc in &plan.steps_per_contact {
        wanted.push((Knob::StepsPerContact, spc, own.1));
    }
    for &tc in &plan.contact_times {
        wanted.push((Knob::ContactTime, own.0, tc));
    }
    for (knob, spc, tc) in wanted {
        // The scene's own setting belongs to both sweeps: run it once.
        let same = |s: &SettingResult| {
            (s.steps_per_contact - spc).abs() < 1e-9 * spc
                && (s.contact_time - tc).abs() < 1e-9 * tc
        };
        if let Some(done) = settings.iter().find(|s| same(s)).cloned() {
            settings.push(SettingResult { knob, ..done });
            continue;
        }
        let change = Change {
            steps_per_contact: Some(spc),
            contact_time: Some(tc),
            count: None,
        };
        let vlabel = format!("{label} ({} steps/contact, t_c = {tc:.3e} s)", spc);
        let (_, scene) = variant::apply(&text, &base, &change, &vlabel)?;
        let is_own = (spc - own.0).abs() < 1e-9 * spc && (tc - own.1).abs() < 1e-9 * tc;
        let schedule = Schedule {
            precision: schedule.precision && is_own,
            ..schedule
        };
        log(&format!(
            "{name}: {spc} steps/contact, t_c = {:.3} ms: dt = {:.3e} s",
            tc * 1e3,
            scene.dt
        ));
        let measurement = match measure::measure(&scene, &start, &schedule) {
            Ok(m) => m,
            Err(e) => {
                let reason = format!("{e:#}");
                log(&format!("{name}: setting failed: {reason}"));
                failed.push(FailedSetting {
                    knob,
                    steps_per_contact: spc,
                    contact_time: tc,
                    reason,
                });
                continue;
            }
        };
        settings.push(SettingResult {
            knob,
            steps_per_contact: spc,
            contact_time: tc,
            measurement,
        });
    }
    for knob in [Knob::StepsPerContact, Knob::ContactTime] {
        if !settings.iter().any(|s| s.knob == knob) {
            anyhow::bail!("{label}: every setting of the {} sweep failed", knob.name());
        }
    }
    Ok(SceneReport {
        name: name.into(),
        path: path.to_owned(),
        count: base.count,
        gamma: base.protocol.initial_gamma(),
        packing_fraction: base.packing_fraction,
        steps_per_contact: own.0,
        contact_time: own.1,
        settings,
        failed,
    })
}

/// Runs the whole report.
pub fn run(
    scene: &Path,
    gas: &Path,
    plan: &Plan,
    mut log: impl FnMut(&str),
) -> Result<AccuracyReport> {
    let t0 = std::time::Instant::now();
    let (base, _) = load(scene)?;
    let mut convergence = Vec::new();
    for &spc in &plan.convergence {
        let (_, s) = variant::apply(
            &std::fs::read_to_string(scene)?,
            &base,
            &Change {
                steps_per_contact: Some(spc),
                contact_time: None,
                count: None,
            },
            &scene.display().to_string(),
        )?;
        convergence.push(ConvergenceRow {
            steps_per_contact: spc,
            dt: s.dt,
            pair: collision::sweep(&s, Partner::Pair, measure::COLLISION_PHASES)?,
            wall: collision::sweep(&s, Partner::Plate, measure::COLLISION_PHASES)?,
        });
    }
    log("convergence of isolated collisions: done");
    let mut scenes = vec![sweep_scene(
        scene,
        "reference",
        plan.count,
        plan,
        plan.schedule,
        &mut log,
    )?];
    let gas_schedule = Schedule {
        structure: false,
        precision: false,
        ..plan.schedule
    };
    scenes.push(sweep_scene(
        gas,
        "gas",
        plan.gas_count,
        plan,
        gas_schedule,
        &mut log,
    )?);
    let mut costs = Vec::new();
    let text = std::fs::read_to_string(scene)?;
    for &n in &plan.cost_counts {
        let (_, s) = variant::apply(
            &text,
            &base,
            &Change {
                steps_per_contact: None,
                contact_time: None,
                count: Some(n),
            },
            &format!("{} (N = {n})", scene.display()),
        )?;
        let steps = (plan.cost_particle_steps / n as f64).ceil().max(50.0) as u64;
        let row = cost::measure(&s, 100, steps)?;
        log(&format!(
            "cost: N = {n}: {:.1} ns/particle-step, {:.0} bytes/particle",
            row.ns_per_particle_step, row.bytes_per_particle
        ));
        costs.push(row);
    }
    Ok(AccuracyReport {
        quick: false,
        plan: plan.clone(),
        threads: rayon::current_num_threads(),
        scenes,
        convergence,
        cost: costs,
        wall_seconds: t0.elapsed().as_secs_f64(),
    })
}
