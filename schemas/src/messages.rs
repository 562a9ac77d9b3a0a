//! Message types of a run's archive, with their channel names and schema texts.
//!
//! Every struct here is plain (no serde attributes), so the bincode layout is exactly
//! the field order: fixed-width little-endian scalars, and for every `Vec` or `String`
//! a `u64` element count followed by the raw elements.

use serde::{Deserialize, Serialize};

/// Channel of per-frame particle states.
pub const CHANNEL_PARTICLES: &str = "/particles";
/// Channel of plate motion samples.
pub const CHANNEL_PLATE: &str = "/plate";
/// Channel of protocol events.
pub const CHANNEL_EVENTS: &str = "/events";
/// Channel of once-per-period run diagnostics.
pub const CHANNEL_DIAGNOSTICS: &str = "/diagnostics";
/// Channel of full-precision checkpoints for resuming.
pub const CHANNEL_CHECKPOINT: &str = "/checkpoint";
/// Channel of the per-contact history that goes with each checkpoint (only for contact
/// laws that keep one).
pub const CHANNEL_CONTACT_HISTORY: &str = "/contact_history";

/// Metadata record holding the run description (see [`RunMetadata`]).
pub const METADATA_RUN: &str = "run";
/// Attachment name of the original scene file.
pub const ATTACHMENT_SCENE: &str = "scene.toml";

/// Schema names, each carrying the format version after the slash.
pub const SCHEMA_PARTICLES_F32: &str = "vlayer.ParticleFrame32/v1";
pub const SCHEMA_PARTICLES_F64: &str = "vlayer.ParticleFrame64/v1";
pub const SCHEMA_PLATE: &str = "vlayer.PlateSample/v1";
pub const SCHEMA_EVENT: &str = "vlayer.ProtocolEvent/v1";
pub const SCHEMA_DIAGNOSTICS: &str = "vlayer.Diagnostics/v1";
pub const SCHEMA_CHECKPOINT: &str = "vlayer.Checkpoint/v1";
pub const SCHEMA_CONTACT_HISTORY: &str = "vlayer.ContactHistory/v1";

/// Particle states of one frame. `T` is `f32` (default) or `f64`.
///
/// Positions in metres in the lab frame (z from the plates' rest position of the bottom
/// plate), velocities in m/s, spins (angular velocities) in rad/s; each array is
/// interleaved `x0 y0 z0 x1 y1 z1 …` in the order of `ids`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParticleFrame<T> {
    /// Simulated time, s (step · dt).
    pub time: f64,
    /// Integration step.
    pub step: u64,
    /// Drive phase ωt + φ reduced to [0, 2π).
    pub drive_phase: f64,
    /// Commanded Γ at this frame.
    pub gamma: f64,
    /// Bottom-plate position, m.
    pub plate_z: f64,
    /// Stable particle ids (0..N).
    pub ids: Vec<u32>,
    /// Positions, 3N values.
    pub position: Vec<T>,
    /// Velocities, 3N values.
    pub velocity: Vec<T>,
    /// Angular velocities, 3N values, or empty when the scene has no spins.
    pub spin: Vec<T>,
}

pub type ParticleFrame32 = ParticleFrame<f32>;
pub type ParticleFrame64 = ParticleFrame<f64>;

/// Plate state at one instant. Both plates move together; the top plate sits at
/// `position + gap`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlateSample {
    pub time: f64,
    pub step: u64,
    /// Bottom-plate displacement A sin(ωt + φ), m.
    pub position: f64,
    /// m/s.
    pub velocity: f64,
    /// m/s².
    pub acceleration: f64,
    /// Commanded Γ.
    pub gamma: f64,
}

/// What a protocol event records; stored as its `u8` code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum EventKind {
    RunStarted = 0,
    GammaChanged = 1,
    SteadyStateReached = 2,
    SteadyStateNotReached = 3,
    MeasurementStarted = 4,
    MeasurementEnded = 5,
    RunFinished = 6,
    RunInterrupted = 7,
    Resumed = 8,
    RunFailed = 9,
}

impl EventKind {
    pub const ALL: [EventKind; 10] = [
        EventKind::RunStarted,
        EventKind::GammaChanged,
        EventKind::SteadyStateReached,
        EventKind::SteadyStateNotReached,
        EventKind::MeasurementStarted,
        EventKind::MeasurementEnded,
        EventKind::RunFinished,
        EventKind::RunInterrupted,
        EventKind::Resumed,
        EventKind::RunFailed,
    ];

    pub fn code(self) -> u8 {
        self as u8
    }

    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.get(code as usize).copied()
    }

    pub fn name(self) -> &'static str {
        match self {
            EventKind::RunStarted => "run_started",
            EventKind::GammaChanged => "gamma_changed",
            EventKind::SteadyStateReached => "steady_state_reached",
            EventKind::SteadyStateNotReached => "steady_state_not_reached",
            EventKind::MeasurementStarted => "measurement_started",
            EventKind::MeasurementEnded => "measurement_ended",
            EventKind::RunFinished => "run_finished",
            EventKind::RunInterrupted => "run_interrupted",
            EventKind::Resumed => "resumed",
            EventKind::RunFailed => "run_failed",
        }
    }
}

/// A protocol event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProtocolEvent {
    pub time: f64,
    pub step: u64,
    /// [`EventKind`] code.
    pub kind: u8,
    /// Index of the protocol stage (Γ level) the event belongs to.
    pub stage: u32,
    /// Commanded Γ after the event.
    pub gamma: f64,
    /// Human-readable detail (UTF-8).
    pub detail: String,
}

/// Run diagnostics over one drive period (energies in J, temperatures in J).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    /// End of the period, s.
    pub time: f64,
    pub step: u64,
    pub gamma: f64,
    /// Σ m (v_x² + v_y²)/2 at the end of the period.
    pub kinetic_xy: f64,
    /// Σ m v_z²/2 at the end of the period.
    pub kinetic_z: f64,
    /// Σ I |ω|²/2 at the end of the period.
    pub kinetic_rot: f64,
    /// Σ m g z (z from the bottom plate's rest position) at the end of the period.
    pub potential_gravity: f64,
    /// Σ k δ²/2 over pair and wall contacts at the end of the period.
    pub potential_elastic: f64,
    /// T_xy = m⟨|v_xy − v̄_xy|²⟩/2 at the end of the period.
    pub temperature_xy: f64,
    /// T_z = m⟨(v_z − v̄_z)²⟩ at the end of the period, v̄_z the layer's centre-of-mass
    /// vertical velocity.
    pub temperature_z: f64,
    /// Particle–particle contacts per particle (each contact counted once), end of period.
    pub contacts_per_particle: f64,
    /// Particle–wall contacts per particle, end of period.
    pub wall_contacts_per_particle: f64,
    /// Largest overlap seen during the period, in units of σ.
    pub max_overlap: f64,
    /// Work done by the plates (and side wall) on the particles during the period, J.
    pub energy_injected: f64,
    /// Energy dissipated by contact damping and friction during the period, J.
    pub energy_dissipated: f64,
    /// Wall-clock seconds spent on the period (not reproducible).
    pub wall_seconds: f64,
    /// Particle-steps per wall-clock second over the period (not reproducible).
    pub particle_steps_per_second: f64,
}

/// Everything needed to resume a run bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub time: f64,
    /// Step at which the state below holds.
    pub step: u64,
    /// Particle id of each slot, in the engine's memory order.
    pub ids: Vec<u32>,
    /// Positions as integrated (periodic ones wrapped every 1024 steps), 3N, m.
    pub position: Vec<f64>,
    /// Velocities at `step`, 3N, m/s.
    pub velocity: Vec<f64>,
    /// Angular velocities at `step`, 3N or empty, rad/s.
    pub spin: Vec<f64>,
    /// Forces at `step`, 3N, N.
    pub force: Vec<f64>,
    /// Torques at `step`, 3N or empty, N·m.
    pub torque: Vec<f64>,
    /// The protocol's position and the recorder's counters, as JSON.
    pub protocol_state: String,
}

/// The per-contact history of the engine at a checkpoint's step: the tangential springs'
/// displacements, keyed by particle ids. Written just before the checkpoint of the same
/// step, and only by runs whose contact law keeps history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    pub time: f64,
    /// Step of the checkpoint this history belongs to.
    pub step: u64,
    /// The P pairs with a history, 2P ids: each pair's lower id first.
    pub pair_ids: Vec<u32>,
    /// Their displacements ξ as the lower id's end holds it (the other end holds −ξ), 3P, m.
    pub pair_history: Vec<f64>,
    /// The W particle–wall contacts with a history: the particle ids.
    pub wall_ids: Vec<u32>,
    /// Their walls, W codes: 0 bottom plate, 1 top plate, 2 side wall.
    pub walls: Vec<u8>,
    /// Their displacements ξ, 3W, m.
    pub wall_history: Vec<f64>,
}

/// The run description stored in the `run` metadata record (string key–value pairs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMetadata {
    pub format_version: u32,
    pub tool: String,
    pub tool_version: String,
    pub seed: u64,
    /// RFC 3339 start time (wall clock, not reproducible).
    pub start_time: String,
    /// Unit system of every message.
    pub units: String,
    /// The resolved scene with every derived constant, JSON.
    pub scene_json: String,
    /// The precision of particle frames: "f32" or "f64".
    pub frame_precision: String,
}
