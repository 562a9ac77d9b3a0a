//! Running a scene into an archive: the loop that advances the engine between the
//! instants the recorder needs (plate samples, frames, period ends), logs protocol
//! events, writes diagnostics and checkpoints, and survives interruption.
//!
//! Every instant is computed from an integer index (sample k at t = kT/S, period end p
//! at the p-th drive-phase zero), never by summing times, and the messages of one step
//! are always written in the same order, so a run and its resumed continuation write
//! the same messages.

use crate::engine::{Dynamics, Loads, Snapshot, Start, State, Unstable, build};
use crate::history::History;
use crate::init::{InitError, initial_state};
use crate::lock::{LockError, OutputLock};
use crate::protocol::{Phase, ProtocolState};
use crate::scene::{Boundary, Precision, Protocol, Scene, SceneError};
use schemas::{
    ArchiveReader, ArchiveWriter, Checkpoint, Diagnostics, EventKind, Geometry, GeometryValues,
    Message, ParticleFrame, PlateSample, ProtocolEvent, ReadError, RunMetadata, RunState,
    WriteError, WriterOptions, geometry,
};
use std::f64::consts::TAU;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error("scene {path}: {source}")]
    Init { path: String, source: InitError },
    #[error("{source}\n(the archive {} holds everything up to the last drive period before the failure and ends with a run_failed event)", path.display())]
    Unstable { path: PathBuf, source: Unstable },
    #[error("internal error: {message}\n(the archive {} holds everything up to the last drive period before it and ends with a run_failed event)", path.display())]
    Panicked { path: PathBuf, message: String },
    #[error("output {}: {source}", path.display())]
    Write { path: PathBuf, source: WriteError },
    /// Writing failed mid-run (a full disk, say): what the archive kept.
    #[error("output {}: {source}: {cause}\n({kept})", path.display())]
    WriteKept {
        path: PathBuf,
        source: Box<WriteError>,
        /// The innermost cause ("No space left on device").
        cause: String,
        kept: String,
    },
    #[error("output {} already exists; choose another name or pass --overwrite", path.display())]
    Exists { path: PathBuf },
    #[error("output {}: {source}", path.display())]
    Directory {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error("cannot resume from {}: {reason}", path.display())]
    Resume { path: PathBuf, reason: String },
    #[error(transparent)]
    Lock(#[from] LockError),
    #[error(transparent)]
    Output(#[from] vlayer_cli::output::OutputError),
    #[error("cannot resume {}: it is being written now ({}); resume it after that run has ended", path.display(), pid.map_or("its lock is held by a process whose PID is not known".to_string(), |p| format!("by PID {p}")))]
    Live { path: PathBuf, pid: Option<u32> },
}

/// Knobs of a run that are not part of the scene.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// No progress display.
    pub quiet: bool,
    /// Replace an existing output file.
    pub overwrite: bool,
    /// Stop (as if interrupted) at the first drive-period end at or after this simulated
    /// time, s.
    pub stop_after: Option<f64>,
    /// `simulate resume --extend`: continue a finished run this many simulated seconds
    /// more at its last Γ.
    pub extend: Option<f64>,
    /// `simulate resume --remeasure`: run a ramp again from its last checkpoint before
    /// one of its levels was measured, end the ramp at that level and measure it longer.
    pub remeasure: Option<Remeasure>,
    /// Set by the signal handlers to the number of the signal received (0: none); the
    /// run then stops at the next period end.
    pub interrupt: Option<Arc<AtomicUsize>>,
    /// Scene overrides (`--set`) applied to a fresh run's scene file before validation;
    /// the archive embeds the overridden text and its run_started event names them.
    pub overrides: Vec<crate::overrides::Override>,
}

/// A ramp level to measure again: the level at Γ = `gamma`, for `seconds`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Remeasure {
    pub gamma: f64,
    pub seconds: f64,
}

/// Why a run that did not fail ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// The protocol completed.
    Finished,
    /// Stopped by this signal (SIGINT 2, SIGTERM 15) at a period end.
    Signal(i32),
    /// Stopped by `--stop-after`.
    StopAfter,
}

impl RunEnd {
    /// The exit status `simulate` reports: 0 finished, 128 + the signal's number (130 for
    /// SIGINT, 143 for SIGTERM), 3 for `--stop-after`.
    pub fn exit_code(self) -> u8 {
        match self {
            RunEnd::Finished => 0,
            RunEnd::Signal(n) => 128u8.saturating_add(n.clamp(0, 127) as u8),
            RunEnd::StopAfter => 3,
        }
    }

    pub fn is_interrupted(self) -> bool {
        self != RunEnd::Finished
    }
}

/// The usual name of signal `n`.
fn signal_name(n: i32) -> String {
    match n {
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

/// What a finished (or interrupted) run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub steps: u64,
    pub time: f64,
    pub end: RunEnd,
    pub frames: u64,
    pub wall_seconds: f64,
}

/// The instants the recorder needs, as step numbers computed from integer indices.
#[derive(Debug, Clone, Copy)]
struct Clock {
    dt: f64,
    omega: f64,
    /// φ reduced to [0, 2π).
    phase0: f64,
    period: f64,
    frame_phase: f64,
    frame_every: u64,
    plate_per_period: u64,
}

impl Clock {
    fn new(scene: &Scene) -> Self {
        Clock {
            dt: scene.dt,
            omega: scene.omega,
            phase0: scene.phase.rem_euclid(TAU),
            period: scene.period(),
            frame_phase: scene.output.frame_phase,
            frame_every: scene.output.frame_every_periods as u64,
            plate_per_period: scene.output.plate_samples_per_period as u64,
        }
    }
    fn step_at(&self, t: f64) -> u64 {
        (t / self.dt).round().max(0.0) as u64
    }
    /// End of drive period p ≥ 1: the p-th time the drive phase reaches a multiple of 2π.
    fn period_end(&self, p: u64) -> u64 {
        self.step_at((TAU * p as f64 - self.phase0) / self.omega)
    }
    /// Frame k ≥ 0: drive phase `frame_phase`, every `frame_every` periods.
    fn frame(&self, k: u64) -> u64 {
        let first = if self.frame_phase >= self.phase0 {
            0.0
        } else {
            1.0
        };
        let q = first + (k * self.frame_every) as f64;
        self.step_at((TAU * q + self.frame_phase - self.phase0) / self.omega)
    }
    fn plate(&self, k: u64) -> u64 {
        self.step_at(k as f64 * self.period / self.plate_per_period as f64)
    }
    /// First index ≥ `lo` whose step is ≥ `from`.
    fn first_from(
        &self,
        f: impl Fn(&Self, u64) -> u64,
        lo: u64,
        from: u64,
        steps_per_index: f64,
    ) -> u64 {
        let mut i = ((from as f64 / steps_per_index).floor() as u64)
            .saturating_sub(2)
            .max(lo);
        while f(self, i) < from {
            i += 1;
        }
        i
    }
}

/// Interleaves three coordinate arrays into x0 y0 z0 x1 …, converting precision.
fn interleave<T: Copy>(a: &[f64], b: &[f64], c: &[f64], conv: impl Fn(f64) -> T) -> Vec<T> {
    let mut out = Vec::with_capacity(3 * a.len());
    for i in 0..a.len() {
        out.push(conv(a[i]));
        out.push(conv(b[i]));
        out.push(conv(c[i]));
    }
    out
}

fn split3(v: &[f64]) -> [Vec<f64>; 3] {
    std::array::from_fn(|d| v.iter().skip(d).step_by(3).copied().collect())
}

/// A particle frame of the engine's current state, in id order, at precision `T`.
fn particle_frame<T: Copy>(
    e: &dyn Dynamics,
    gamma: f64,
    st: &State,
    conv: impl Fn(f64) -> T + Copy,
) -> ParticleFrame<T> {
    let drive = e.drive();
    let t = e.time();
    ParticleFrame {
        time: t,
        step: e.step(),
        drive_phase: drive.phase_at(t),
        gamma,
        plate_z: drive.at(t).0,
        ids: (0..st.len() as u32).collect(),
        position: interleave(&st.x, &st.y, &st.z, conv),
        velocity: interleave(&st.vx, &st.vy, &st.vz, conv),
        spin: interleave(&st.wx, &st.wy, &st.wz, conv),
    }
}

/// The recorder's side of a run.
struct Recorder<'a> {
    scene: &'a Scene,
    writer: ArchiveWriter<BufWriter<File>>,
    path: PathBuf,
    frames: u64,
    /// Time and step of the last period end whose chunk was flushed, and the step of the
    /// last checkpoint in it: what a failed write leaves readable.
    flushed: Option<(f64, u64, u64)>,
    /// Held for the run's lifetime; released (and its file removed) when dropped.
    _lock: OutputLock,
}

impl Recorder<'_> {
    fn err(&self) -> impl FnOnce(WriteError) -> RunError + '_ {
        |source| RunError::Write {
            path: self.path.clone(),
            source,
        }
    }

    /// An event at the protocol's stage and Γ.
    fn event(
        &mut self,
        e: &dyn Dynamics,
        protocol: &ProtocolState,
        kind: EventKind,
        detail: String,
    ) -> Result<(), RunError> {
        self.event_at(e, protocol.stage, protocol.gamma, kind, detail)
    }

    fn event_at(
        &mut self,
        e: &dyn Dynamics,
        stage: u32,
        gamma: f64,
        kind: EventKind,
        detail: String,
    ) -> Result<(), RunError> {
        let ev = ProtocolEvent {
            time: e.time(),
            step: e.step(),
            kind: kind.code(),
            stage,
            gamma,
            detail,
        };
        let r = self.writer.write_event(&ev);
        r.map_err(self.err())
    }

    /// Writes the run's geometry at the engine's first step: the file's first message.
    fn geometry(&mut self, e: &dyn Dynamics) -> Result<(), RunError> {
        let g = geometry_of(self.scene, e.time(), e.step());
        let r = self.writer.write_geometry(&g);
        r.map_err(self.err())
    }

    fn plate(&mut self, e: &dyn Dynamics, gamma: f64) -> Result<(), RunError> {
        let (z, v, a) = e.drive().at(e.time());
        let s = PlateSample {
            time: e.time(),
            step: e.step(),
            position: z,
            velocity: v,
            acceleration: a,
            gamma,
        };
        let r = self.writer.write_plate(&s);
        r.map_err(self.err())
    }

    fn frame(&mut self, e: &dyn Dynamics, gamma: f64) -> Result<(), RunError> {
        let st = e.state();
        let r = match self.scene.output.precision {
            Precision::F32 => self
                .writer
                .write_frame32(&particle_frame(e, gamma, &st, |x| x as f32)),
            Precision::F64 => self
                .writer
                .write_frame64(&particle_frame(e, gamma, &st, |x| x)),
        };
        self.frames += 1;
        r.map_err(self.err())
    }

    fn checkpoint(&mut self, e: &dyn Dynamics, protocol: &ProtocolState) -> Result<(), RunError> {
        let s = e.snapshot();
        // The history first: a file cut between the two then still pairs its last
        // checkpoint with that checkpoint's history.
        if let Some(h) = &s.history {
            let r = self
                .writer
                .write_contact_history(&h.to_message(e.time(), s.step));
            r.map_err(self.err())?;
        }
        let c = Checkpoint {
            time: e.time(),
            step: s.step,
            ids: s.ids,
            position: interleave(&s.state.x, &s.state.y, &s.state.z, |x| x),
            velocity: interleave(&s.state.vx, &s.state.vy, &s.state.vz, |x| x),
            spin: interleave(&s.state.wx, &s.state.wy, &s.state.wz, |x| x),
            force: interleave(&s.loads.fx, &s.loads.fy, &s.loads.fz, |x| x),
            torque: interleave(&s.loads.tx, &s.loads.ty, &s.loads.tz, |x| x),
            protocol_state: serde_json::to_string(protocol).expect("protocol state serializes"),
        };
        let r = self.writer.write_checkpoint(&c);
        r.map_err(self.err())
    }
}

/// The energies and temperatures of [`diagnostics`].
struct EnergySums {
    kinetic_xy: f64,
    kinetic_z: f64,
    kinetic_rot: f64,
    potential_gravity: f64,
    temperature_xy: f64,
    temperature_z: f64,
}

/// Whole-layer diagnostics at the current step.
pub fn diagnostics(
    scene: &Scene,
    e: &mut dyn Dynamics,
    gamma: f64,
    wall_seconds: f64,
) -> Diagnostics {
    let st = e.state();
    let totals = e.take_totals();
    let stats = e.last_stats();
    let n = st.len().max(1) as f64;
    let m = scene.mass;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n;
    let (mx, my, mz) = (mean(&st.vx), mean(&st.vy), mean(&st.vz));
    // A polydisperse layer weighs each sphere by its own mass (m_i = m (d_i/σ)³, I_i =
    // m_i d_i²/10), velocities measured from the number-mean velocity as in a
    // monodisperse one, whose sums keep their own arithmetic.
    let sums = if scene.diameters.is_empty() {
        let sq = |v: &[f64], c: f64| v.iter().map(|x| (x - c) * (x - c)).sum::<f64>();
        let ke = |v: &[f64]| 0.5 * m * v.iter().map(|x| x * x).sum::<f64>();
        let spins = st.wx.iter().chain(&st.wy).chain(&st.wz);
        EnergySums {
            kinetic_xy: ke(&st.vx) + ke(&st.vy),
            kinetic_z: ke(&st.vz),
            kinetic_rot: 0.5 * scene.inertia * spins.map(|w| w * w).sum::<f64>(),
            potential_gravity: m * scene.gravity * st.z.iter().sum::<f64>(),
            temperature_xy: m * (sq(&st.vx, mx) + sq(&st.vy, my)) / (2.0 * n),
            temperature_z: m * sq(&st.vz, mz) / n,
        }
    } else {
        let masses: Vec<f64> = (scene.diameters.iter())
            .map(|d| m * (d / scene.diameter).powi(3))
            .collect();
        let sq = |v: &[f64], c: f64| {
            (v.iter().zip(&masses))
                .map(|(x, mi)| mi * (x - c) * (x - c))
                .sum::<f64>()
        };
        let spin2 = |i: usize| st.wx[i] * st.wx[i] + st.wy[i] * st.wy[i] + st.wz[i] * st.wz[i];
        let rot = (0..st.wx.len())
            .map(|i| masses[i] * scene.diameters[i] * scene.diameters[i] / 10.0 * spin2(i))
            .sum::<f64>();
        let weight_z = st.z.iter().zip(&masses).map(|(z, mi)| mi * z).sum::<f64>();
        EnergySums {
            kinetic_xy: 0.5 * (sq(&st.vx, 0.0) + sq(&st.vy, 0.0)),
            kinetic_z: 0.5 * sq(&st.vz, 0.0),
            kinetic_rot: 0.5 * rot,
            potential_gravity: scene.gravity * weight_z,
            temperature_xy: (sq(&st.vx, mx) + sq(&st.vy, my)) / (2.0 * n),
            temperature_z: sq(&st.vz, mz) / n,
        }
    };
    Diagnostics {
        time: e.time(),
        step: e.step(),
        gamma,
        kinetic_xy: sums.kinetic_xy,
        kinetic_z: sums.kinetic_z,
        kinetic_rot: sums.kinetic_rot,
        potential_gravity: sums.potential_gravity,
        potential_elastic: stats.elastic_energy,
        temperature_xy: sums.temperature_xy,
        temperature_z: sums.temperature_z,
        contacts_per_particle: stats.pair_contacts as f64 / n,
        wall_contacts_per_particle: stats.wall_contacts as f64 / n,
        max_overlap: totals.max_overlap / scene.diameter,
        energy_injected: totals.energy_injected,
        energy_dissipated: totals.energy_dissipated,
        wall_seconds,
        particle_steps_per_second: if wall_seconds > 0.0 {
            totals.steps as f64 * n / wall_seconds
        } else {
            0.0
        },
    }
}

/// The unit system of every message, as the `run` metadata and `/geometry` state it.
const UNITS: &str =
    "SI: m, s, kg, rad, N, J; Γ dimensionless; overlaps in σ where the field says so";

/// The run's geometry and constants, as written on `/geometry` at the file's first
/// step (`time`, `step`).
pub fn geometry_of(scene: &Scene, time: f64, step: u64) -> Geometry {
    let boundary = scene.boundary;
    let protocol = match scene.protocol {
        Protocol::Fixed { gamma, duration } => geometry::ProtocolSummary::Fixed { gamma, duration },
        Protocol::Step {
            gamma,
            duration,
            gamma_after,
            duration_after,
        } => geometry::ProtocolSummary::Step {
            gamma,
            duration,
            gamma_after,
            duration_after,
        },
        Protocol::Ramp { .. } => geometry::ProtocolSummary::Ramp,
    };
    let values = GeometryValues {
        time,
        step,
        count: scene.count as u64,
        diameter: scene.diameter,
        mass: scene.mass,
        gap: scene.gap,
        packing_fraction: scene.packing_fraction,
        gravity: scene.gravity,
        frequency: scene.frequency,
        drive_phase: scene.phase,
        frame_phase: scene.output.frame_phase,
        frame_every_periods: scene.output.frame_every_periods,
        units: UNITS.into(),
    };
    let g = Geometry::new(values, boundary, protocol, scene.protocol.levels());
    if scene.diameters.is_empty() {
        g
    } else {
        g.with_diameters(scene.diameters.clone())
    }
}

fn metadata(scene: &Scene) -> RunMetadata {
    RunMetadata {
        format_version: schemas::FORMAT_VERSION,
        tool: "simulate".into(),
        tool_version: env!("CARGO_PKG_VERSION").into(),
        seed: scene.initial.seed,
        start_time: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
        units: UNITS.into(),
        scene_json: serde_json::to_string_pretty(scene).expect("scene serializes"),
        frame_precision: match scene.output.precision {
            Precision::F32 => "f32".into(),
            Precision::F64 => "f64".into(),
        },
    }
}

/// The input a run reads (the scene file of `run`, the archive of `resume`).
struct Input<'a> {
    path: &'a Path,
    what: &'static str,
}

/// Opens the output for writing, after refusing an output that is the input or a lock
/// file, taking the output lock (before anything is truncated), refusing to replace a
/// file without `--overwrite`, and locking the output's inode.
fn open_output<'s>(
    path: &Path,
    input: Input<'_>,
    options: &RunOptions,
    meta: &RunMetadata,
    scene: &'s Scene,
    scene_text: &str,
) -> Result<Recorder<'s>, RunError> {
    crate::cli::output::check_output(path, [input.path], input.what)?;
    crate::cli::make_parent_dir(path).map_err(|source| RunError::Directory {
        path: path.to_owned(),
        source,
    })?;
    let mut lock = crate::lock::acquire(path)?;
    if path.exists() && !options.overwrite {
        return Err(RunError::Exists {
            path: path.to_owned(),
        });
    }
    lock.lock_output()?;
    let writer =
        ArchiveWriter::create(path, &WriterOptions::new(), meta, scene_text).map_err(|source| {
            RunError::Write {
                path: path.to_owned(),
                source,
            }
        })?;
    Ok(Recorder {
        scene,
        writer,
        path: path.to_owned(),
        frames: 0,
        flushed: None,
        _lock: lock,
    })
}

/// Runs the scene file `scene_path` into the archive `out`.
pub fn run(scene_path: &Path, out: &Path, options: &RunOptions) -> Result<RunSummary, RunError> {
    let (scene, text) = crate::overrides::scene_from_file(scene_path, &options.overrides)?;
    let name = scene_path.display().to_string();
    let state = initial_state(&scene).map_err(|source| RunError::Init {
        path: name.clone(),
        source,
    })?;
    let meta = metadata(&scene);
    let input = Input {
        path: scene_path,
        what: "scene file",
    };
    let mut rec = open_output(out, input, options, &meta, &scene, &text)?;
    let engine = build(
        &scene,
        Start::Fresh {
            state: &state,
            step: 0,
        },
        scene.protocol.initial_gamma(),
    );
    let mut engine = match engine {
        Ok(e) => e,
        Err(source) => {
            return Err(RunError::Unstable {
                path: out.to_owned(),
                source,
            });
        }
    };
    let protocol = ProtocolState::new(&scene);
    rec.geometry(engine.as_ref())?;
    rec.event(
        engine.as_ref(),
        &protocol,
        EventKind::RunStarted,
        format!(
            "scene {name}: N = {}, ρ = {:.4}, seed {}{}",
            scene.count,
            scene.packing_fraction,
            scene.initial.seed,
            if options.overrides.is_empty() {
                String::new()
            } else {
                format!("; --set {}", crate::overrides::describe(&options.overrides))
            }
        ),
    )?;
    drive(&scene, rec, engine.as_mut(), protocol, 0, options)
}

/// The last checkpoint of an archive, with the scene it belongs to.
pub struct ResumePoint {
    pub scene: Scene,
    pub scene_text: String,
    /// The last complete checkpoint; `None` for a run killed before its first one.
    pub checkpoint: Option<Checkpoint>,
    /// The contact history written with that checkpoint (runs whose contact law keeps
    /// one).
    pub contact_history: Option<schemas::ContactHistory>,
    /// The file was cut short (its writer was killed); the checkpoint is the last one in
    /// its complete chunks.
    pub truncated: bool,
    /// How the run written to the file ended.
    pub state: RunState,
}

/// Finds the last checkpoint in an archive (streaming, constant memory), after checking
/// the scene its metadata holds.
pub fn resume_point(path: &Path) -> Result<ResumePoint, RunError> {
    resume_point_before(path, None).map(|(point, _)| point)
}

/// [`resume_point`], or for `remeasure` the last checkpoint taken before the ramp level
/// it names began its measurement (at an earlier level, or at that level while it was
/// still settling), with that level's index and the continuation's protocol.
fn resume_point_before(
    path: &Path,
    remeasure: Option<Remeasure>,
) -> Result<(ResumePoint, Option<(u32, Protocol)>), RunError> {
    let reader = ArchiveReader::open(path)?;
    let bad = |reason: String| RunError::Resume {
        path: path.to_owned(),
        reason,
    };
    let meta = reader.run_metadata()?;
    let mut scene: Scene = serde_json::from_str(&meta.scene_json).map_err(|e| {
        bad(format!(
            "its scene_json metadata does not describe a scene of this version: {e}"
        ))
    })?;
    scene.check_resolved().map_err(|why| {
        bad(format!(
            "its scene_json metadata is not a usable scene: {why}"
        ))
    })?;
    let remeasured = remeasure
        .map(|r| remeasured_level(&scene, r))
        .transpose()
        .map_err(bad)?;
    let before_level = remeasured.as_ref().map(|(k, _)| *k);
    let scene_text = reader.scene()?.unwrap_or_default();
    let mut last = None;
    let mut last_history = None;
    let mut history_of_last = None;
    let mut last_event = None;
    let mut truncated = false;
    // The per-particle diameters of a polydisperse run, from its geometry record (the
    // first: a continuation's file repeats it).
    let mut diameters: Option<Option<Vec<f64>>> = None;
    for m in reader.messages()? {
        match m {
            Ok(Message::Geometry(g)) if diameters.is_none() => {
                diameters = Some(g.diameters().map(<[f64]>::to_vec));
            }
            Ok(Message::ContactHistory(h)) => last_history = Some(h),
            Ok(Message::Checkpoint(c)) => {
                let history = last_history.take().filter(|h| h.step == c.step);
                if let Some(k) = before_level {
                    let state: ProtocolState =
                        serde_json::from_str(&c.protocol_state).map_err(|e| {
                            bad(format!(
                                "its checkpoint at step {} has an unreadable protocol state: {e}",
                                c.step
                            ))
                        })?;
                    let before =
                        state.stage < k || (state.stage == k && state.phase == Phase::Settling);
                    if !before {
                        continue;
                    }
                }
                history_of_last = history;
                last = Some(c);
            }
            Ok(Message::Event(e)) => last_event = Some(e),
            Ok(_) => {}
            Err(ReadError::Truncated { .. }) => {
                truncated = true;
                break;
            }
            // Only the index after the messages is bad.
            Err(ReadError::SummaryDamaged { .. }) => break,
            Err(e) => return Err(e.into()),
        }
    }
    match (diameters.flatten(), scene.sizes.is_mono()) {
        (None, true) => {}
        (Some(d), false) => {
            scene.diameters = d;
            scene.check_resolved().map_err(|why| {
                bad(format!(
                    "its geometry record's diameters do not fit its scene: {why}"
                ))
            })?;
        }
        (Some(d), true) => {
            return Err(bad(format!(
                "its geometry record carries {} per-particle diameters, but its scene is monodisperse",
                d.len()
            )));
        }
        (None, false) => {
            return Err(bad(format!(
                "its scene is polydisperse ({:?}), but the file has no {} geometry record with the particles' diameters, so the run cannot be rebuilt",
                scene.sizes,
                schemas::geometry::SCHEMA_GEOMETRY_V2
            )));
        }
    }
    let point = ResumePoint {
        scene,
        scene_text,
        checkpoint: last,
        contact_history: history_of_last,
        truncated,
        state: RunState::from_events(last_event.as_ref(), truncated),
    };
    Ok((point, remeasured))
}

/// Refuses a checkpoint that cannot be the state of this scene: arrays of the wrong
/// length, ids that are not a permutation of 0..N (a duplicated id would mislabel
/// particles), or a value that is not finite.
fn check_checkpoint(c: &Checkpoint, scene: &Scene) -> Result<(), String> {
    let n = c.ids.len();
    let spins_ok = |v: &[f64]| v.len() == 3 * n || v.is_empty();
    if c.position.len() != 3 * n
        || c.velocity.len() != 3 * n
        || c.force.len() != 3 * n
        || !spins_ok(&c.spin)
        || !spins_ok(&c.torque)
        || n != scene.count
    {
        return Err(format!(
            "its checkpoint holds {n} ids but arrays of {} / {} / {} / {} / {} values (position / velocity / force / spin / torque) for a scene of {} particles",
            c.position.len(),
            c.velocity.len(),
            c.force.len(),
            c.spin.len(),
            c.torque.len(),
            scene.count
        ));
    }
    let mut slot_of = vec![None; n];
    for (slot, &id) in c.ids.iter().enumerate() {
        match slot_of.get_mut(id as usize) {
            None => {
                return Err(format!(
                    "its checkpoint (step {}) has particle id {id} in slot {slot}, but ids run from 0 to {}",
                    c.step,
                    n - 1
                ));
            }
            Some(Some(first)) => {
                return Err(format!(
                    "its checkpoint (step {}) has particle id {id} twice (slots {first} and {slot}); ids must each appear once",
                    c.step
                ));
            }
            Some(seen) => *seen = Some(slot),
        }
    }
    let arrays = [
        ("position", &c.position),
        ("velocity", &c.velocity),
        ("spin", &c.spin),
        ("force", &c.force),
        ("torque", &c.torque),
    ];
    for (name, values) in arrays {
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "its checkpoint (step {}) has a {name} of particle id {} that is {} (component {}); a checkpoint holds finite values only",
                c.step,
                c.ids[k / 3],
                values[k],
                ["x", "y", "z"][k % 3]
            ));
        }
    }
    if !(c.time.is_finite() && c.time >= 0.0) {
        return Err(format!("its checkpoint's time is {}", c.time));
    }
    Ok(())
}

/// Refuses a checkpoint (of the right shape, [`check_checkpoint`]) whose state cannot be
/// one of this scene's geometry at Γ = `gamma`: a particle outside the container or not
/// between the plates, or a drive level that is not a finite Γ ≥ 0. The engine would
/// find such a particle at its first step and blame the time step.
///
/// The bounds are the engine's own: a centre strictly between the bottom plate, at
/// plate_z = A sin(ωt + φ) at the checkpoint's time (A = Γ g/ω²), and the top plate, at
/// plate_z + h; inside a circular cell (r ≤ D/2); and in a periodic box within half a
/// side of [0, L): positions are wrapped into the box only every
/// [`crate::engine::REORDER_EVERY`] steps, and a particle that far out still gets the
/// nearest image from the engine's one-shift minimum image (one further out would
/// not).
fn check_state(c: &Checkpoint, scene: &Scene, gamma: f64) -> Result<(), String> {
    if !(gamma.is_finite() && gamma >= 0.0) {
        return Err(format!(
            "its checkpoint (step {}) has a protocol state of gamma = {gamma}; Γ must be finite and ≥ 0",
            c.step
        ));
    }
    let sigma = scene.diameter;
    let plate_z = scene.amplitude(gamma) * (scene.omega * c.time + scene.phase).sin();
    let (bottom, top) = (plate_z, plate_z + scene.gap);
    let at = |k: usize| {
        format!(
            "its checkpoint (step {}, t = {} s) has particle id {} at",
            c.step, c.time, c.ids[k]
        )
    };
    for (k, p) in c.position.chunks_exact(3).enumerate() {
        let (x, y, z) = (p[0], p[1], p[2]);
        if !(z > bottom && z < top) {
            return Err(format!(
                "{} z = {z:e} m ({:.4} σ above the bottom plate): a centre must lie between the plates, {bottom:e} < z < {top:e} m at that time (bottom plate at A sin(ωt + φ) = {plate_z:e} m for Γ = {gamma}, gap h = {:e} m)",
                at(k),
                (z - bottom) / sigma,
                scene.gap
            ));
        }
        match scene.boundary {
            Boundary::Periodic { lx, ly } => {
                for (axis, v, l) in [("x", x, lx), ("y", y, ly)] {
                    let (lo, hi) = (-0.5 * l, 1.5 * l);
                    if !(v >= lo && v < hi) {
                        return Err(format!(
                            "{} {axis} = {v:e} m, outside the periodic box [0, {l:e}) m by more than the half side a position may lie beyond it between wraps: must be in [{lo:e}, {hi:e}) m",
                            at(k)
                        ));
                    }
                }
            }
            Boundary::Circular { diameter } => {
                let (r, radius) = ((x * x + y * y).sqrt(), diameter / 2.0);
                if x * x + y * y > radius * radius {
                    return Err(format!(
                        "{} r = {r:e} m from the cell's axis (x = {x:e} m, y = {y:e} m), outside the circular cell: must be at most its radius, {radius:e} m",
                        at(k)
                    ));
                }
            }
        }
    }
    check_overlaps(c, scene, bottom, top)
}

/// Refuses a checkpoint (its centres inside the container, [`check_state`]) in which two
/// particles, or a particle and a plate or the side wall, overlap by more than
/// `integration.max_overlap_diameters`. The engine checks that bound at every step, the
/// checkpoint's among them, so no checkpoint of a run it wrote breaks it; without this
/// check the continuation's first step would find the overlap and blame the time step.
///
/// Pairs are found on a grid of x–y cells at least the largest diameter wide (an overlapping pair is less
/// than σ apart), with the periodic box's minimum image.
fn check_overlaps(c: &Checkpoint, scene: &Scene, bottom: f64, top: f64) -> Result<(), String> {
    let (sigma, most) = (scene.diameter, scene.max_overlap);
    // Radius of the checkpoint's k-th particle (by its id in a polydisperse layer).
    let radius =
        |k: usize| (scene.diameters.get(c.ids[k] as usize)).map_or(sigma / 2.0, |d| d / 2.0);
    // Cells at least as wide as the largest contact distance.
    let reach = scene.max_diameter();
    let p: Vec<[f64; 3]> = c
        .position
        .chunks_exact(3)
        .map(|q| [q[0], q[1], q[2]])
        .collect();
    let refuse = |what: String, overlap: f64| {
        format!(
            "its checkpoint (step {}, t = {} s) has {what} overlapping by {:.4} σ, more than integration.max_overlap_diameters = {:.4}: the run checks that bound at every step, so this cannot be a state it wrote",
            c.step,
            c.time,
            overlap / sigma,
            most / sigma
        )
    };
    for (k, q) in p.iter().enumerate() {
        let r = radius(k);
        let side = match scene.boundary {
            Boundary::Circular { diameter } => r + q[0].hypot(q[1]) - diameter / 2.0,
            Boundary::Periodic { .. } => f64::NEG_INFINITY,
        };
        for (wall, overlap) in [
            ("the bottom plate", r - (q[2] - bottom)),
            ("the top plate", r - (top - q[2])),
            ("the side wall", side),
        ] {
            if overlap > most {
                return Err(refuse(
                    format!("particle id {} and {wall}", c.ids[k]),
                    overlap,
                ));
            }
        }
    }
    // The grid: origin, extent and period (periodic axes wrap; a circular cell's grid
    // covers its bounding square).
    let (origin, extent, periodic) = match scene.boundary {
        Boundary::Periodic { lx, ly } => ([0.0, 0.0], [lx, ly], true),
        Boundary::Circular { diameter } => {
            let h = diameter / 2.0;
            ([-h, -h], [diameter, diameter], false)
        }
    };
    // At most 2048 cells a side (wider cells are still wide enough).
    let cells = extent.map(|e| ((e / reach).floor() as usize).clamp(1, 2048));
    let cell_of = |q: &[f64; 3], axis: usize| -> usize {
        let mut u = q[axis] - origin[axis];
        if periodic {
            u = u.rem_euclid(extent[axis]);
        }
        ((u / extent[axis] * cells[axis] as f64).floor().max(0.0) as usize).min(cells[axis] - 1)
    };
    let mut grid = vec![Vec::new(); cells[0] * cells[1]];
    for (k, q) in p.iter().enumerate() {
        grid[cell_of(q, 0) * cells[1] + cell_of(q, 1)].push(k);
    }
    let neighbours = |c0: usize, axis: usize| -> Vec<usize> {
        let n = cells[axis] as i64;
        let mut v: Vec<usize> = (-1i64..=1)
            .map(|d| c0 as i64 + d)
            .filter_map(|i| match periodic {
                true => Some(i.rem_euclid(n) as usize),
                false => (0..n).contains(&i).then_some(i as usize),
            })
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let image = |d: f64, axis: usize| {
        if periodic {
            d - extent[axis] * (d / extent[axis]).round()
        } else {
            d
        }
    };
    for cx in 0..cells[0] {
        for cy in 0..cells[1] {
            for &i in &grid[cx * cells[1] + cy] {
                for nx in neighbours(cx, 0) {
                    for ny in neighbours(cy, 1) {
                        for &j in &grid[nx * cells[1] + ny] {
                            if j <= i {
                                continue;
                            }
                            let (a, b) = (&p[i], &p[j]);
                            let d = [image(a[0] - b[0], 0), image(a[1] - b[1], 1), a[2] - b[2]];
                            let contact = radius(i) + radius(j);
                            let overlap =
                                contact - (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                            if overlap > most {
                                let (lo, hi) = (c.ids[i].min(c.ids[j]), c.ids[i].max(c.ids[j]));
                                return Err(refuse(
                                    format!("particles id {lo} and id {hi}"),
                                    overlap,
                                ));
                            }
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// The engine's starting point for a continuation.
fn snapshot_of(c: &Checkpoint) -> Snapshot {
    let [x, y, z] = split3(&c.position);
    let [vx, vy, vz] = split3(&c.velocity);
    let [wx, wy, wz] = split3(&c.spin);
    let [fx, fy, fz] = split3(&c.force);
    let [tx, ty, tz] = split3(&c.torque);
    Snapshot {
        step: c.step,
        ids: c.ids.clone(),
        state: State {
            x,
            y,
            z,
            vx,
            vy,
            vz,
            wx,
            wy,
            wz,
        },
        loads: Loads {
            fx,
            fy,
            fz,
            tx,
            ty,
            tz,
        },
        history: None,
    }
}

/// Continues the run of archive `from` from its last checkpoint into archive `out`: an
/// interrupted or killed run from where it stopped (from its initial condition, which
/// the embedded scene and seed reproduce, if it was killed before its first
/// checkpoint); a finished run only with `options.extend`, for that many more seconds
/// at its last Γ.
pub fn resume(from: &Path, out: &Path, options: &RunOptions) -> Result<RunSummary, RunError> {
    // A live run's file is not done: a continuation of it would fork the run.
    if let crate::lock::LockState::HeldBy(pid) = crate::lock::probe(from) {
        return Err(RunError::Live {
            path: from.to_owned(),
            pid,
        });
    }
    let bad = |reason: String| RunError::Resume {
        path: from.to_owned(),
        reason,
    };
    if options.remeasure.is_some() && options.extend.is_some() {
        return Err(bad("--remeasure and --extend cannot be combined".into()));
    }
    let (point, remeasured) = resume_point_before(from, options.remeasure)?;
    let mut scene = point.scene;
    let mut remeasure_detail = String::new();
    let remeasure = options.remeasure.zip(remeasured);
    if let Some((r, (k, protocol))) = remeasure.clone() {
        remeasure_detail = format!(
            ", re-measuring ramp level {} of {} (Γ = {}) for {} s and ending there",
            k + 1,
            scene.protocol.level_count(),
            r.gamma,
            r.seconds
        );
        scene.protocol = protocol;
        let steps = scene.protocol.max_duration() / scene.dt;
        if steps > crate::scene::MAX_RUN_STEPS {
            return Err(bad(format!(
                "--measure {:e} s makes up to {steps:.3e} integration steps in all at dt = {:.4e} s; at most {:e}",
                r.seconds,
                scene.dt,
                crate::scene::MAX_RUN_STEPS
            )));
        }
    }
    let (start, protocol, from_step, mut detail) = match (&point.checkpoint, options.extend) {
        (Some(c), None) if point.state == RunState::Finished && remeasure.is_none() => {
            return Err(bad(format!(
                "nothing to resume: the run finished (its last event is run_finished, at t = {} s); pass --extend SECONDS to run it longer at its last Γ",
                c.time
            )));
        }
        (_, Some(_)) if point.state != RunState::Finished => {
            return Err(bad(format!(
                "--extend continues a finished run, and this one is {}; resume it without --extend",
                point.state
            )));
        }
        (Some(c), extend) => {
            check_checkpoint(c, &scene).map_err(bad)?;
            let mut protocol: ProtocolState =
                serde_json::from_str(&c.protocol_state).map_err(|e| {
                    bad(format!(
                        "its checkpoint's protocol state is unreadable: {e}"
                    ))
                })?;
            check_state(c, &scene, protocol.gamma).map_err(bad)?;
            protocol.check(&scene, c.step).map_err(bad)?;
            let history = match (&point.contact_history, scene.has_history()) {
                (Some(h), true) => Some(Box::new(
                    History::from_message(h, scene.count).map_err(bad)?,
                )),
                (None, true) => {
                    return Err(bad(format!(
                        "its contact law keeps per-contact history (contact.tangential = \"spring\"), but its checkpoint at step {} has no /contact_history message of that step",
                        c.step
                    )));
                }
                (_, false) => None,
            };
            let mut detail = format!("from {} at step {}", from.display(), c.step);
            if let Some(seconds) = extend {
                // At least one drive period (an extension of 0 or 1e-300 s would end at
                // once, having written nothing), and no more steps in all than a scene
                // may take.
                let period = 1.0 / scene.frequency;
                if seconds < period {
                    return Err(bad(format!(
                        "--extend {seconds} s is less than one drive period ({period:.4e} s at drive.frequency = {} Hz): it would add no frame",
                        scene.frequency
                    )));
                }
                let steps = (c.time + seconds) / scene.dt;
                if steps > crate::scene::MAX_RUN_STEPS {
                    return Err(bad(format!(
                        "--extend {seconds:e} s makes {steps:.3e} integration steps in all at dt = {:.4e} s; at most {:e}",
                        scene.dt,
                        crate::scene::MAX_RUN_STEPS
                    )));
                }
                // The continuation is a fixed-Γ run at the last level up to the new end;
                // its metadata says so.
                scene.protocol = Protocol::Fixed {
                    gamma: protocol.gamma,
                    duration: c.time + seconds,
                };
                protocol = ProtocolState {
                    phase: Phase::Running,
                    phase_start: c.step,
                    history: Vec::new(),
                    last_checkpoint: c.step,
                    measuring: false,
                    ..protocol
                };
                detail.push_str(&format!(
                    ", extended by {seconds} s at Γ = {}",
                    protocol.gamma
                ));
            }
            (
                Begin::Checkpoint(Snapshot {
                    history,
                    ..snapshot_of(c)
                }),
                protocol,
                c.step + 1,
                detail,
            )
        }
        (None, Some(_)) => {
            return Err(bad("--extend needs a checkpoint, and it holds none".into()));
        }
        (None, None) => {
            if !options.quiet && remeasure.is_none() {
                eprintln!(
                    "warning: {} holds no complete checkpoint (its writer was killed before the first); starting again from the initial condition, which its scene and seed reproduce",
                    from.display()
                );
            }
            let state = initial_state(&scene).map_err(|source| RunError::Init {
                path: from.display().to_string(),
                source,
            })?;
            let protocol = ProtocolState::new(&scene);
            let detail = if remeasure.is_some() {
                format!(
                    "from {} at step 0 (it holds no checkpoint before that level was measured: started again from its scene and seed)",
                    from.display()
                )
            } else {
                format!(
                    "from {} at step 0 (it holds no checkpoint: started again from its scene and seed)",
                    from.display()
                )
            };
            (Begin::Fresh(state), protocol, 0, detail)
        }
    };
    detail.push_str(&remeasure_detail);
    if point.truncated && from_step > 0 && !options.quiet {
        eprintln!(
            "warning: {} is truncated (its writer was killed); resuming from its last complete checkpoint, step {}",
            from.display(),
            from_step - 1
        );
    }
    let meta = metadata(&scene);
    let input = Input {
        path: from,
        what: "archive to resume",
    };
    let mut rec = open_output(out, input, options, &meta, &scene, &point.scene_text)?;
    let engine = match &start {
        Begin::Checkpoint(snapshot) => build(&scene, Start::Resume(snapshot), protocol.gamma),
        Begin::Fresh(state) => build(&scene, Start::Fresh { state, step: 0 }, protocol.gamma),
    };
    let mut engine = engine.map_err(|source| RunError::Unstable {
        path: out.to_owned(),
        source,
    })?;
    rec.geometry(engine.as_ref())?;
    rec.event(engine.as_ref(), &protocol, EventKind::Resumed, detail)?;
    drive(&scene, rec, engine.as_mut(), protocol, from_step, options)
}

/// The level of `scene`'s ramp that `r` re-measures (its index) and the protocol of the
/// continuation: the same ramp ended at that level, whose window is `r.seconds` long.
fn remeasured_level(scene: &Scene, r: Remeasure) -> Result<(u32, Protocol), String> {
    let Protocol::Ramp {
        gamma_start,
        gamma_step,
        settle_max,
        measure,
        ..
    } = scene.protocol
    else {
        return Err(
            "--remeasure re-measures a level of a ramp, and this run's protocol is not a ramp"
                .into(),
        );
    };
    let period = 1.0 / scene.frequency;
    if !(r.seconds.is_finite() && r.seconds >= period) {
        return Err(format!(
            "--measure {} s: at least one drive period ({period:.4e} s at drive.frequency = {} Hz) is needed",
            r.seconds, scene.frequency
        ));
    }
    let levels = scene.protocol.levels();
    let tolerance = 1e-9 * gamma_step.abs().max(f64::MIN_POSITIVE);
    let Some(k) = levels
        .iter()
        .position(|&g| (g - r.gamma).abs() <= tolerance)
    else {
        let nearest = levels
            .iter()
            .copied()
            .min_by(|a, b| (a - r.gamma).abs().total_cmp(&(b - r.gamma).abs()));
        return Err(format!(
            "--remeasure {}: not a level of its ramp (Γ = {gamma_start} → {} in steps of {gamma_step}){}",
            r.gamma,
            levels.last().copied().unwrap_or(gamma_start),
            nearest.map_or(String::new(), |g| format!("; the nearest level is Γ = {g}"))
        ));
    };
    let protocol = Protocol::Ramp {
        gamma_start,
        gamma_end: levels[k],
        gamma_step,
        settle_max,
        measure,
        measure_last: Some(r.seconds),
    };
    debug_assert_eq!(protocol.levels(), levels[..=k]);
    Ok((k as u32, protocol))
}

/// Where a continuation's engine starts.
enum Begin {
    Checkpoint(Snapshot),
    Fresh(State),
}

/// Runs the loop from step `from` (inclusive) on and finishes the archive. A failure of
/// the integration, or a panic, ends the archive with a run_failed event.
fn drive(
    scene: &Scene,
    mut rec: Recorder<'_>,
    e: &mut dyn Dynamics,
    mut protocol: ProtocolState,
    from: u64,
    options: &RunOptions,
) -> Result<RunSummary, RunError> {
    let started = Instant::now();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        drive_loop(scene, &mut rec, e, &mut protocol, from, options)
    }));
    match outcome {
        Ok(Ok(end)) => {
            let summary = RunSummary {
                steps: e.step(),
                time: e.time(),
                end,
                frames: rec.frames,
                wall_seconds: started.elapsed().as_secs_f64(),
            };
            finish(rec)?;
            Ok(summary)
        }
        Ok(Err(err @ RunError::Unstable { .. })) => {
            finish(rec)?;
            Err(err)
        }
        // A write failed: the file holds every chunk flushed before.
        Ok(Err(RunError::Write { path, source })) => {
            let kept = match rec.flushed {
                Some((t, step, checkpoint)) => format!(
                    "the archive keeps every message up to t = {t:.6} s (step {step}) in its complete chunks; `simulate resume` continues it once there is room, {}",
                    if checkpoint > 0 {
                        format!("from its last checkpoint, step {checkpoint}")
                    } else {
                        "from the start (it holds no checkpoint yet)".to_string()
                    }
                ),
                None => "nothing of the run was flushed to the archive before the failure".into(),
            };
            let mut cause: &dyn std::error::Error = &source;
            while let Some(inner) = cause.source() {
                cause = inner;
            }
            let cause = cause.to_string();
            Err(RunError::WriteKept {
                path,
                source: Box::new(source),
                cause,
                kept,
            })
        }
        Ok(Err(err)) => Err(err),
        Err(panic) => {
            let message = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            let detail = format!("run failed: internal error: {message}");
            let _ = rec.event(e, &protocol, EventKind::RunFailed, detail);
            let path = rec.path.clone();
            finish(rec)?;
            Err(RunError::Panicked { path, message })
        }
    }
}

/// The run loop, from step `from` (inclusive) on, until the protocol completes or the
/// run is stopped.
fn drive_loop(
    scene: &Scene,
    rec: &mut Recorder<'_>,
    e: &mut dyn Dynamics,
    protocol: &mut ProtocolState,
    from: u64,
    options: &RunOptions,
) -> Result<RunEnd, RunError> {
    let clock = Clock::new(scene);
    let spp = scene.steps_per_period();
    let mut next_plate =
        clock.first_from(Clock::plate, 0, from, spp / clock.plate_per_period as f64);
    let mut next_frame = clock.first_from(Clock::frame, 0, from, spp * clock.frame_every as f64);
    let mut next_period = clock.first_from(Clock::period_end, 1, from, spp);
    let mut period_started = Instant::now();
    let mut progress = crate::progress::Progress::new(scene, options.quiet);
    let stop_step = options.stop_after.map(|t| clock.step_at(t));
    let mut interrupted = None;
    loop {
        let step = e.step();
        // Everything due at this step, in a fixed order.
        if step >= from {
            if clock.plate(next_plate) == step {
                rec.plate(e, protocol.gamma)?;
                next_plate += 1;
            }
            if clock.frame(next_frame) == step {
                rec.frame(e, protocol.gamma)?;
                next_frame += 1;
            }
        }
        let end = protocol.end_step(scene);
        let at_end = end == Some(step);
        if clock.period_end(next_period) == step || at_end {
            if clock.period_end(next_period) == step {
                next_period += 1;
            }
            let wall = period_started.elapsed().as_secs_f64();
            period_started = Instant::now();
            let d = diagnostics(scene, e, protocol.gamma, wall);
            rec.writer.write_diagnostics(&d).map_err(rec.err())?;
            // Events are stamped with the Γ the engine runs at when each is written: those
            // that close a level, with its Γ; the change, and what follows it, with the
            // new one (the protocol has moved on before it reports either).
            let mut in_effect = protocol.gamma;
            let events = protocol.period_end(scene, step, d.temperature_xy + d.temperature_z);
            for ev in events {
                if ev.kind == EventKind::GammaChanged {
                    in_effect = protocol.gamma;
                    e.set_gamma(in_effect);
                }
                rec.event_at(e, protocol.stage, in_effect, ev.kind, ev.detail)?;
            }
            let finished = protocol.is_done() || protocol.end_step(scene) == Some(step);
            if interrupted.is_none() {
                let signal = options
                    .interrupt
                    .as_ref()
                    .map_or(0, |f| f.load(Ordering::Relaxed));
                if signal != 0 {
                    interrupted = Some(RunEnd::Signal(signal as i32));
                } else if stop_step.is_some_and(|s| step >= s) && !finished {
                    interrupted = Some(RunEnd::StopAfter);
                }
            }
            let due = (step - protocol.last_checkpoint) as f64 * scene.dt
                >= scene.output.checkpoint_every - 0.5 * scene.dt;
            if due || finished || interrupted.is_some() {
                protocol.last_checkpoint = step;
                rec.checkpoint(e, protocol)?;
            }
            rec.writer.flush().map_err(rec.err())?;
            rec.flushed = Some((e.time(), step, protocol.last_checkpoint));
            progress.update(
                e.time(),
                protocol.gamma,
                protocol,
                d.particle_steps_per_second,
            );
            if finished || interrupted.is_some() {
                if let Some(ev) = protocol.close_window().filter(|_| finished) {
                    rec.event(e, protocol, ev.kind, ev.detail)?;
                }
                let (kind, detail) = match interrupted {
                    Some(RunEnd::Signal(n)) => (
                        EventKind::RunInterrupted,
                        format!("interrupted by {}", signal_name(n)),
                    ),
                    Some(_) => (EventKind::RunInterrupted, "stopped by --stop-after".into()),
                    None => {
                        protocol.phase = Phase::Done;
                        (EventKind::RunFinished, format!("{} steps", e.step()))
                    }
                };
                rec.event(e, protocol, kind, detail)?;
                break;
            }
        }
        // Advance to the next instant that needs the recorder.
        let mut target = clock
            .plate(next_plate)
            .min(clock.frame(next_frame))
            .min(clock.period_end(next_period));
        if let Some(end) = protocol.end_step(scene) {
            target = target.min(end.max(step + 1));
        }
        let target = target.max(step + 1);
        if let Err(source) = e.advance(target - step) {
            let detail = format!("run failed: {source}");
            let _ = rec.event(e, protocol, EventKind::RunFailed, detail);
            let path = rec.path.clone();
            return Err(RunError::Unstable { path, source });
        }
    }
    progress.finish();
    Ok(interrupted.unwrap_or(RunEnd::Finished))
}

/// Writes the summary and footer; the file is complete only after this.
fn finish(rec: Recorder<'_>) -> Result<(), RunError> {
    let path = rec.path;
    rec.writer
        .finish()
        .map(|_| ())
        .map_err(|source| RunError::Write { path, source })
}
