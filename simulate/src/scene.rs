//! Scene files: parse a TOML scene, validate every value, and resolve it once into a
//! [`Scene`] holding every derived constant the engine and the archive need.
//!
//! Units are SI unless a key's name says otherwise (`gap_diameters`,
//! `steps_per_contact`, `skin_diameters`, …). Unknown keys are errors (typos).
//! Every key is listed in [`KEYS`], from which `docs/scene.md` is generated.

use crate::contact::resolve as resolve_contact;
pub use crate::contact::{Damping, Elastic, Rolling};
pub use crate::defaults::{DEFAULTS, DocDefault};
use DocDefault::{Choice, Flag, ForHertz, Integer, Number, Text};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;
use std::path::Path;

/// √3/2: area factor of a hexagonally close-packed monolayer, N_max = A_p / (√3/2 σ²).
pub const HEX_AREA_FACTOR: f64 = 0.866_025_403_784_438_6;

/// Largest particle count N a scene may ask for.
pub const MAX_COUNT: i64 = 10_000_000;

/// Shorthand for the defaults in the key table and the resolver.
const D: crate::defaults::Defaults = DEFAULTS;

/// Fewest integration steps per contact a scene may ask for.
pub const MIN_STEPS_PER_CONTACT: f64 = 10.0;

/// Fewest integration steps per drive period (the plate's sine must be resolved, and
/// every plate sample needs a step of its own).
pub const MIN_STEPS_PER_PERIOD: f64 = 20.0;

/// Most integration steps per drive period (a drive so slow that its period is counted
/// in more steps than this is not a vibrated layer).
pub const MAX_STEPS_PER_PERIOD: f64 = 1e9;

/// Most integration steps a protocol may take (step counts stay far from u64's limit).
pub const MAX_RUN_STEPS: f64 = 1e13;

/// Longest line of a scene file quoted in a parse error, characters.
const QUOTED_LINE_CHARS: usize = 200;

/// `message` with every line longer than [`QUOTED_LINE_CHARS`] cut, saying how much was
/// left out (toml quotes the offending line whole, and one line can be megabytes).
fn truncate_long_lines(message: &str) -> String {
    message
        .lines()
        .map(|line| match line.char_indices().nth(QUOTED_LINE_CHARS) {
            Some((cut, _)) => format!(
                "{}… ({} more characters left out)",
                &line[..cut],
                line[cut..].chars().count()
            ),
            None => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

// ------------------------------------------------------------------ raw file layout

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawScene {
    pub gravity: Option<f64>,
    pub particles: RawParticles,
    pub container: RawContainer,
    pub drive: RawDrive,
    pub contact: RawContact,
    pub integration: RawIntegration,
    pub initial: RawInitial,
    pub protocol: RawProtocol,
    pub output: RawOutput,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawParticles {
    pub count: Option<i64>,
    pub diameter: Option<f64>,
    pub density: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawContainer {
    pub gap_diameters: Option<f64>,
    pub side: Option<String>,
    pub packing_fraction: Option<f64>,
    pub box_x: Option<f64>,
    pub box_y: Option<f64>,
    pub aspect: Option<f64>,
    pub cell_diameter: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawDrive {
    pub frequency: Option<f64>,
    pub phase: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawContact {
    pub stiffness: Option<f64>,
    pub contact_time: Option<f64>,
    pub damping: Option<f64>,
    pub restitution: Option<f64>,
    pub tangential: Option<String>,
    pub friction: Option<f64>,
    pub tangential_damping: Option<f64>,
    pub tangential_stiffness: Option<f64>,
    pub no_attraction: Option<bool>,
    pub normal: Option<String>,
    pub damping_model: Option<String>,
    pub young_modulus: Option<f64>,
    pub poisson_ratio: Option<f64>,
    pub hertz_stiffness: Option<f64>,
    pub viscoelastic_constant: Option<f64>,
    pub calibration_speed: Option<f64>,
    pub rolling: Option<String>,
    pub rolling_friction: Option<f64>,
    pub rolling_damping: Option<f64>,
    pub plates: RawWallContact,
    pub side_wall: RawWallContact,
}

/// Contact parameters of a wall; every key defaults to the pair value.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawWallContact {
    pub stiffness: Option<f64>,
    pub contact_time: Option<f64>,
    pub damping: Option<f64>,
    pub restitution: Option<f64>,
    pub friction: Option<f64>,
    pub tangential_damping: Option<f64>,
    pub tangential_stiffness: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawIntegration {
    pub dt: Option<f64>,
    pub steps_per_contact: Option<f64>,
    pub skin_diameters: Option<f64>,
    pub max_overlap_diameters: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawInitial {
    pub kind: Option<String>,
    pub seed: Option<i64>,
    pub velocity_rms: Option<f64>,
    pub jitter_diameters: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawProtocol {
    pub kind: Option<String>,
    pub gamma: Option<f64>,
    pub duration: Option<f64>,
    pub gamma_after: Option<f64>,
    pub duration_after: Option<f64>,
    pub gamma_end: Option<f64>,
    pub gamma_step: Option<f64>,
    pub settle_min: Option<f64>,
    pub settle_max: Option<f64>,
    pub measure: Option<f64>,
    pub steady_window_periods: Option<i64>,
    pub steady_tolerance: Option<f64>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RawOutput {
    pub precision: Option<String>,
    pub frame_every_periods: Option<i64>,
    pub frame_phase: Option<f64>,
    pub plate_samples_per_period: Option<i64>,
    pub checkpoint_every: Option<f64>,
}

// ------------------------------------------------------------------ key reference

/// One documented scene key.
#[derive(Debug, Clone, Copy)]
pub struct KeyDoc {
    /// Dotted path, e.g. `container.gap_diameters`.
    pub key: &'static str,
    pub unit: &'static str,
    pub default: DocDefault,
    pub allowed: &'static str,
    pub meaning: &'static str,
}

macro_rules! key {
    ($k:expr, $u:expr, $d:expr, $a:expr, $m:expr) => {
        KeyDoc {
            key: $k,
            unit: $u,
            default: $d,
            allowed: $a,
            meaning: $m,
        }
    };
}

/// Every key a scene file may contain. `docs/scene.md` is generated from this table
/// (`simulate scene-doc`) and a test keeps both in step with the parser.
pub const KEYS: &[KeyDoc] = &[
    key!(
        "gravity",
        "m/s²",
        Number(D.gravity),
        "≥ 0; > 0 when any Γ > 0",
        "gravitational acceleration, pointing down (−z)"
    ),
    key!(
        "particles.count",
        "",
        Text("required"),
        "1 … 10⁷",
        "number of spheres N"
    ),
    key!(
        "particles.diameter",
        "m",
        Number(D.diameter),
        "1e-9 … 1",
        "sphere diameter σ"
    ),
    key!(
        "particles.density",
        "kg/m³",
        Number(D.density),
        "1e-3 … 1e5",
        "material density; m = ρ_s π σ³/6"
    ),
    key!(
        "container.gap_diameters",
        "σ",
        Number(D.gap_diameters),
        "1 < h ≤ 10",
        "plate-to-plate gap h in diameters"
    ),
    key!(
        "container.side",
        "",
        Choice(D.side),
        "\"periodic\", \"circular\"",
        "side boundary"
    ),
    key!(
        "container.packing_fraction",
        "",
        Text("—"),
        "0 < ρ ≤ ρ_max(h)",
        "ρ = N/N_max, N_max = A_p/((√3/2)σ²); fixes the box (periodic) or the cell diameter (circular)"
    ),
    key!(
        "container.box_x",
        "m",
        Text("—"),
        "≥ 2(σ+skin)",
        "periodic box side in x (with box_y, instead of packing_fraction)"
    ),
    key!(
        "container.box_y",
        "m",
        Text("—"),
        "≥ 2(σ+skin)",
        "periodic box side in y"
    ),
    key!(
        "container.aspect",
        "",
        Number(D.aspect),
        "> 0",
        "L_y/L_x of a periodic box sized from packing_fraction"
    ),
    key!(
        "container.cell_diameter",
        "m",
        Text("—"),
        "> σ",
        "circular side wall diameter (instead of packing_fraction)"
    ),
    key!(
        "drive.frequency",
        "Hz",
        Number(D.frequency),
        "> 0; 20 (and ≥ output.plate_samples_per_period) to 1e9 steps per period",
        "drive frequency ν; plates move as A sin(2πνt + φ)"
    ),
    key!(
        "drive.phase",
        "rad",
        Number(D.phase),
        "any finite",
        "drive phase φ at t = 0"
    ),
    key!(
        "contact.stiffness",
        "N/m",
        Text("from contact_time"),
        "> 0",
        "normal spring k_n (give this or contact_time)"
    ),
    key!(
        "contact.contact_time",
        "s",
        Number(D.contact_time),
        "> 0",
        "duration t_c of a pair contact (damped); sets k_n (hertz: at calibration_speed; sets k_h)"
    ),
    key!(
        "contact.damping",
        "1/s",
        Number(D.damping),
        "≥ 0, not overdamped",
        "normal damping γ_n (F = k_n δ − γ_n m_eff v_n); give this or restitution"
    ),
    key!(
        "contact.restitution",
        "",
        ForHertz(D.hertz_restitution),
        "0 < e ≤ 1",
        "pair restitution e; sets γ_n (hertz: at calibration_speed; sets α or A)"
    ),
    key!(
        "contact.tangential",
        "",
        Choice(D.tangential),
        "\"none\", \"coulomb_viscous\", \"spring\"",
        "tangential force: none; F_t = −min(γ_t m_eff |v_t|, μ|F_n|) v̂_t; or the Cundall–Strack spring F_t = −k_t ξ − γ_t m_eff v_t with per-contact history ξ, capped at μ|F_n|"
    ),
    key!(
        "contact.friction",
        "",
        Number(D.friction),
        "≥ 0",
        "Coulomb coefficient μ"
    ),
    key!(
        "contact.tangential_damping",
        "1/s",
        Text("damping/2"),
        "≥ 0",
        "tangential viscous coefficient γ_t"
    ),
    key!(
        "contact.tangential_stiffness",
        "",
        Number(D.tangential_stiffness),
        "0 < ratio ≤ 1",
        "tangential = \"spring\": k_t over the normal tangent stiffness dF_n/dδ (k_n linear, (3/2) k_h √δ Hertz: k_t ∝ √δ)"
    ),
    key!(
        "contact.no_attraction",
        "",
        Flag(D.no_attraction),
        "true, false",
        "clamp the normal force at zero so a contact never pulls"
    ),
    key!(
        "contact.normal",
        "",
        Choice(D.normal),
        "\"linear\", \"hertz\"",
        "normal elastic force: linear F = k_n δ, or Hertz F = k_h δ^{3/2} with k_h = (4/3) E* √R_eff"
    ),
    key!(
        "contact.damping_model",
        "",
        Text("\"viscous\" (linear), \"tsuji\" (hertz)"),
        "\"viscous\" (linear); \"tsuji\", \"viscoelastic\" (hertz)",
        "normal damping: viscous −γ_n m_eff v_n; Tsuji −α√(m_eff k_h) δ^{1/4} v_n (e independent of speed); viscoelastic −(3/2) A k_h √δ v_n (e falls with speed)"
    ),
    key!(
        "contact.young_modulus",
        "Pa",
        Text("—"),
        "> 0",
        "hertz: Young's modulus E of the spheres and walls, with poisson_ratio; E* = E/(2(1−ν²)) (give this, hertz_stiffness or contact_time)"
    ),
    key!(
        "contact.poisson_ratio",
        "",
        Text("required with young_modulus"),
        "−1 < ν < 0.5",
        "hertz: Poisson ratio ν"
    ),
    key!(
        "contact.hertz_stiffness",
        "N/m^{3/2}",
        Text("—"),
        "> 0",
        "hertz: pair k_h directly; walls get k_h √2 (same E*, R_eff = R)"
    ),
    key!(
        "contact.viscoelastic_constant",
        "s",
        Text("—"),
        "≥ 0",
        "viscoelastic: the material time A directly (instead of restitution; needs young_modulus or hertz_stiffness)"
    ),
    key!(
        "contact.calibration_speed",
        "m/s",
        Number(D.calibration_speed),
        "> 0",
        "hertz: impact speed at which contact_time and restitution (pair and walls) are met"
    ),
    key!(
        "contact.rolling",
        "",
        Choice(D.rolling),
        "\"none\", \"constant_torque\", \"viscous\"",
        "rolling resistance against ω_roll = (ω_i − ω_j) − ((ω_i − ω_j)·n) n: constant torque −μ_r R_eff |F_n| ω̂_roll, or viscous −γ_r m_eff R_eff² ω_roll (walls: R_eff = R, m_eff = m); needs a tangential force"
    ),
    key!(
        "contact.rolling_friction",
        "",
        Text("required (constant_torque)"),
        "≥ 0",
        "rolling friction coefficient μ_r"
    ),
    key!(
        "contact.rolling_damping",
        "1/s",
        Text("required (viscous rolling)"),
        "≥ 0",
        "viscous rolling coefficient γ_r"
    ),
    key!(
        "contact.plates.stiffness",
        "N/m",
        Text("pair k_n"),
        "> 0",
        "plate contact spring"
    ),
    key!(
        "contact.plates.contact_time",
        "s",
        Text("—"),
        "> 0",
        "duration of a plate contact (m_eff = m); sets the plate k_n"
    ),
    key!(
        "contact.plates.damping",
        "1/s",
        Text("pair γ_n"),
        "≥ 0, not overdamped",
        "plate normal damping"
    ),
    key!(
        "contact.plates.restitution",
        "",
        Text("—"),
        "0 < e ≤ 1",
        "restitution of a plate collision (m_eff = m); sets the plate γ_n"
    ),
    key!(
        "contact.plates.friction",
        "",
        Text("pair μ"),
        "≥ 0",
        "plate Coulomb coefficient"
    ),
    key!(
        "contact.plates.tangential_damping",
        "1/s",
        Text("pair γ_t"),
        "≥ 0",
        "plate tangential viscous coefficient"
    ),
    key!(
        "contact.plates.tangential_stiffness",
        "",
        Text("pair ratio"),
        "0 < ratio ≤ 1",
        "plate tangential spring k_t over dF_n/dδ"
    ),
    key!(
        "contact.side_wall.stiffness",
        "N/m",
        Text("pair k_n"),
        "> 0",
        "side-wall contact spring (circular cell)"
    ),
    key!(
        "contact.side_wall.contact_time",
        "s",
        Text("—"),
        "> 0",
        "duration of a side-wall contact (m_eff = m)"
    ),
    key!(
        "contact.side_wall.damping",
        "1/s",
        Text("pair γ_n"),
        "≥ 0, not overdamped",
        "side-wall normal damping"
    ),
    key!(
        "contact.side_wall.restitution",
        "",
        Text("—"),
        "0 < e ≤ 1",
        "restitution of a side-wall collision"
    ),
    key!(
        "contact.side_wall.friction",
        "",
        Text("pair μ"),
        "≥ 0",
        "side-wall Coulomb coefficient"
    ),
    key!(
        "contact.side_wall.tangential_damping",
        "1/s",
        Text("pair γ_t"),
        "≥ 0",
        "side-wall tangential viscous coefficient"
    ),
    key!(
        "contact.side_wall.tangential_stiffness",
        "",
        Text("pair ratio"),
        "0 < ratio ≤ 1",
        "side-wall tangential spring k_t over dF_n/dδ"
    ),
    key!(
        "integration.dt",
        "s",
        Text("from steps_per_contact"),
        "> 0, ≥ 10 steps per contact",
        "time step (give this or steps_per_contact)"
    ),
    key!(
        "integration.steps_per_contact",
        "",
        Number(D.steps_per_contact),
        "≥ 10",
        "dt = (shortest contact time)/steps_per_contact"
    ),
    key!(
        "integration.skin_diameters",
        "σ",
        Number(D.skin_diameters),
        "0 < skin ≤ 2",
        "Verlet-list skin; the list is rebuilt when a particle has moved skin/2 in x–y"
    ),
    key!(
        "integration.max_overlap_diameters",
        "σ",
        Number(D.max_overlap_diameters),
        "0 < · ≤ 0.5",
        "a run stops with an error when any overlap exceeds this"
    ),
    key!(
        "initial.kind",
        "",
        Choice(D.initial_kind),
        "\"random\", \"square_bilayer\", \"hexagonal\"",
        "initial condition: random non-overlapping, or an ordered lattice with jitter"
    ),
    key!(
        "initial.seed",
        "",
        Integer(D.seed),
        "0 … 2⁶³−1",
        "random seed of the initial condition"
    ),
    key!(
        "initial.velocity_rms",
        "m/s",
        Number(D.velocity_rms),
        "≥ 0",
        "rms of each initial velocity component (Gaussian)"
    ),
    key!(
        "initial.jitter_diameters",
        "σ",
        Number(D.jitter_diameters),
        "0 ≤ · ≤ 0.2",
        "rms random displacement of an ordered start"
    ),
    key!(
        "protocol.kind",
        "",
        Choice(D.protocol_kind),
        "\"fixed\", \"step\", \"ramp\"",
        "run protocol"
    ),
    key!(
        "protocol.gamma",
        "",
        Text("required"),
        "0 ≤ Γ ≤ 50",
        "Γ of a fixed run, first Γ of a step, start Γ of a ramp"
    ),
    key!(
        "protocol.duration",
        "s",
        Text("required (fixed, step)"),
        "> 0",
        "run length (fixed) or time before the step (step)"
    ),
    key!(
        "protocol.gamma_after",
        "",
        Text("required (step)"),
        "0 ≤ Γ ≤ 50",
        "Γ after the step"
    ),
    key!(
        "protocol.duration_after",
        "s",
        Text("required (step)"),
        "> 0",
        "time after the step"
    ),
    key!(
        "protocol.gamma_end",
        "",
        Text("required (ramp)"),
        "0 ≤ Γ ≤ 50",
        "last Γ level of a ramp"
    ),
    key!(
        "protocol.gamma_step",
        "",
        Number(D.gamma_step),
        "> 0; at most 10000 levels",
        "ramp increment ΔΓ (sign taken from gamma_end − gamma); levels are exact decimals of the grid"
    ),
    key!(
        "protocol.settle_min",
        "s",
        Number(D.settle_min),
        "≥ 0",
        "shortest wait for a steady state at each Γ (every protocol kind)"
    ),
    key!(
        "protocol.settle_max",
        "s",
        Number(D.settle_max),
        "≥ settle_min",
        "longest wait; reached without steady state, the event log says so"
    ),
    key!(
        "protocol.measure",
        "s",
        Number(D.measure),
        "> 0",
        "measurement window at each ramp level once steady"
    ),
    key!(
        "protocol.steady_window_periods",
        "",
        Integer(D.steady_window_periods),
        "2 … 10⁶",
        "drive periods per averaging window of the steady-state test (every protocol kind)"
    ),
    key!(
        "protocol.steady_tolerance",
        "",
        Number(D.steady_tolerance),
        "> 0",
        "steady when two consecutive window means of T = T_xy + T_z differ by less than this many combined standard errors (every protocol kind)"
    ),
    key!(
        "output.precision",
        "",
        Choice(D.precision),
        "\"f32\", \"f64\"",
        "precision of particle frames"
    ),
    key!(
        "output.frame_every_periods",
        "",
        Integer(D.frame_every_periods),
        "1 … 10⁶",
        "one particle frame every this many drive periods"
    ),
    key!(
        "output.frame_phase",
        "rad",
        Text("drive.phase"),
        "0 ≤ · < 2π",
        "drive phase ωt+φ at which frames are taken"
    ),
    key!(
        "output.plate_samples_per_period",
        "",
        Integer(D.plate_samples_per_period),
        "4 … 10⁴",
        "plate-state samples per drive period"
    ),
    key!(
        "output.checkpoint_every",
        "s",
        Number(D.checkpoint_every),
        "> 0",
        "simulated time between checkpoints"
    ),
];

// ------------------------------------------------------------------ errors

/// One problem found in a scene file.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub key: String,
    pub value: String,
    pub allowed: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.key, self.value, self.allowed)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read scene file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("scene file {path} is not a valid scene: {message}")]
    Parse { path: String, message: String },
    #[error("scene file {path} has {} invalid value(s):\n{}", problems.len(), problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid {
        path: String,
        problems: Vec<Problem>,
    },
}

impl SceneError {
    /// The problems of an invalid scene (empty for I/O and parse errors).
    pub fn problems(&self) -> &[Problem] {
        match self {
            SceneError::Invalid { problems, .. } => problems,
            _ => &[],
        }
    }
}

// ------------------------------------------------------------------ resolved scene

/// Side boundary of the layer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Boundary {
    /// Periodic in x and y; box [0, lx) × [0, ly), m.
    Periodic { lx: f64, ly: f64 },
    /// Circular side wall of this diameter, centred on the origin, m.
    Circular { diameter: f64 },
}

/// Tangential force model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Tangential {
    None,
    CoulombViscous,
    /// The Cundall–Strack spring with per-contact history (`contact::spring`).
    Spring,
}

/// Resolved contact law between a particle and a partner (another particle or a wall).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// Effective mass of the contact, kg (m/2 for a pair, m for a wall).
    pub effective_mass: f64,
    /// Normal spring k_n, N/m.
    pub stiffness: f64,
    /// Normal damping γ_n, 1/s.
    pub damping: f64,
    /// Coulomb coefficient μ (0 when the tangential force is off).
    pub friction: f64,
    /// Tangential viscous coefficient γ_t, 1/s (0 when off).
    pub tangential_damping: f64,
    /// Undamped angular frequency ω₀ = √(k_n/m_eff), rad/s.
    pub omega0: f64,
    /// Contact duration t_c = π/ω_d, s.
    pub contact_time: f64,
    /// Normal restitution e = exp(−γ_n t_c/2) of an unclamped linear contact.
    pub restitution: f64,
    /// Normal elastic part. With Hertz, `stiffness` is the secant stiffness F/δ at the
    /// deepest overlap, `damping` the linear γ_n = −2 ln e/t_c, and `contact_time`,
    /// `restitution` hold, all at the calibration speed.
    pub elastic: Elastic,
    pub damping_model: Damping,
    /// Hertz k_h = (4/3) E* √R_eff, N/m^{3/2} (0 for a linear law).
    pub hertz_stiffness: f64,
    /// Coefficient of a Tsuji (α √(m_eff k_h)) or viscoelastic ((3/2) A k_h) damping
    /// (0 for a viscous one).
    pub hertz_damping: f64,
    /// Impact speed at which `contact_time` and `restitution` hold, m/s (any for a
    /// linear law, whose impacts do not depend on speed).
    pub calibration_speed: f64,
    /// Rolling-resistance part and its coefficient: μ_r R_eff (m) for a constant
    /// torque, γ_r m_eff R_eff² (kg m²/s) for a viscous one, 0 for none.
    pub rolling: Rolling,
    pub rolling_coefficient: f64,
    /// Tangential spring: k_t over the normal part's tangent stiffness dF_n/dδ (0 without
    /// a spring; absent from archives written before the spring existed).
    #[serde(default)]
    pub tangential_stiffness: f64,
}

impl ContactLaw {
    /// The elastic part's stiffness: k_n (N/m) or k_h (N/m^{3/2}).
    pub fn elastic_stiffness(&self) -> f64 {
        match self.elastic {
            Elastic::Linear => self.stiffness,
            Elastic::Hertz => self.hertz_stiffness,
        }
    }

    /// The damping part's coefficient: γ_n m_eff (kg/s) for viscous damping.
    pub fn damping_coefficient(&self) -> f64 {
        match self.damping_model {
            Damping::Viscous => self.damping * self.effective_mass,
            _ => self.hertz_damping,
        }
    }

    /// Restitution and duration (s) of an isolated unclamped collision at relative
    /// normal speed `v` (m/s); `None` if it sticks.
    pub fn impact(&self, v: f64) -> Option<(f64, f64)> {
        match self.elastic {
            Elastic::Linear => Some((self.restitution, self.contact_time)),
            Elastic::Hertz => crate::contact::hertz::restitution_and_time(
                self.damping_model,
                self.hertz_damping,
                self.effective_mass,
                self.hertz_stiffness,
                v,
            ),
        }
    }

    /// Whether this contact exerts any tangential force: a Coulomb cap, and a viscous
    /// coefficient or a spring.
    pub fn has_tangential(&self) -> bool {
        self.friction > 0.0 && (self.tangential_damping > 0.0 || self.tangential_stiffness > 0.0)
    }

    /// This contact's tangential part.
    pub fn tangential_part(&self) -> Tangential {
        if !self.has_tangential() {
            Tangential::None
        } else if self.tangential_stiffness > 0.0 {
            Tangential::Spring
        } else {
            Tangential::CoulombViscous
        }
    }
}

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

/// Kind of initial condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum InitialKind {
    Random,
    SquareBilayer,
    Hexagonal,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Initial {
    pub kind: InitialKind,
    pub seed: u64,
    /// Per-component rms of the initial velocities, m/s.
    pub velocity_rms: f64,
    /// Rms displacement of an ordered start, m.
    pub jitter: f64,
}

/// Run protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Protocol {
    Fixed {
        gamma: f64,
        duration: f64,
    },
    Step {
        gamma: f64,
        duration: f64,
        gamma_after: f64,
        duration_after: f64,
    },
    Ramp {
        gamma_start: f64,
        gamma_end: f64,
        gamma_step: f64,
        settle_max: f64,
        measure: f64,
    },
}

/// The steady-state rule's parameters (see `protocol`), shared by every protocol.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Steady {
    /// Shortest wait at a Γ before a steady state may be declared, s.
    pub settle_min: f64,
    /// Drive periods per averaging window.
    pub window_periods: u32,
    /// Allowed difference of two window means, in combined standard errors.
    pub tolerance: f64,
}

impl Protocol {
    /// The Γ at t = 0.
    pub fn initial_gamma(&self) -> f64 {
        match *self {
            Protocol::Fixed { gamma, .. } | Protocol::Step { gamma, .. } => gamma,
            Protocol::Ramp { gamma_start, .. } => gamma_start,
        }
    }

    /// The number of Γ levels, computed without building them (a ramp's count is
    /// bounded by [`MAX_RAMP_LEVELS`] when the scene is validated).
    pub fn level_count(&self) -> u64 {
        match *self {
            Protocol::Fixed { .. } => 1,
            Protocol::Step { .. } => 2,
            Protocol::Ramp {
                gamma_start,
                gamma_end,
                gamma_step,
                ..
            } => {
                let intervals = RampGrid::new(gamma_start, gamma_end, gamma_step).intervals;
                // Saturates for absurd steps (refused by validation).
                (intervals + 1.0).min(u64::MAX as f64) as u64
            }
        }
    }

    /// The Γ levels of a ramp (inclusive of both ends), or the levels of the other kinds.
    pub fn levels(&self) -> Vec<f64> {
        match *self {
            Protocol::Fixed { gamma, .. } => vec![gamma],
            Protocol::Step {
                gamma, gamma_after, ..
            } => vec![gamma, gamma_after],
            Protocol::Ramp {
                gamma_start,
                gamma_end,
                gamma_step,
                ..
            } => {
                let grid = RampGrid::new(gamma_start, gamma_end, gamma_step);
                let n = self.level_count().min(MAX_RAMP_LEVELS);
                (0..n).map(|i| grid.level(i)).collect()
            }
        }
    }

    /// Largest Γ the protocol commands.
    pub fn max_gamma(&self) -> f64 {
        self.levels().into_iter().fold(0.0, f64::max)
    }

    /// Simulated time the protocol takes, s, at most (ramps: every level waiting settle_max).
    pub fn max_duration(&self) -> f64 {
        match *self {
            Protocol::Fixed { duration, .. } => duration,
            Protocol::Step {
                duration,
                duration_after,
                ..
            } => duration + duration_after,
            Protocol::Ramp {
                settle_max,
                measure,
                ..
            } => self.level_count() as f64 * (settle_max + measure),
        }
    }
}

/// Most Γ levels a ramp may have (each level is at least settle_min + measure long).
pub const MAX_RAMP_LEVELS: u64 = 10_000;

/// The levels of a ramp as exact decimals of its grid: level i is
/// (start·K ± i·step·K)/K for the smallest decimal scale K = 10^d (d ≤ 9) at which start
/// and step are whole numbers, so that 1.8 + 4 × 0.025 is the Γ written 1.9, not
/// 1.9000000000000001. Ends or steps of more digits fall back to start ± i·step.
#[derive(Debug, Clone, Copy)]
struct RampGrid {
    start: f64,
    step: f64,
    sign: f64,
    /// Number of steps from start to end (not rounded to a whole number when huge).
    intervals: f64,
    /// (start·K, step·K, K) when both are decimals of at most 9 digits.
    decimal: Option<(f64, f64, f64)>,
}

impl RampGrid {
    fn new(start: f64, end: f64, step: f64) -> Self {
        let span = end - start;
        let sign = if span < 0.0 { -1.0 } else { 1.0 };
        let whole = |x: f64, k: f64| {
            let xk = (x * k).round();
            (xk.abs() < 2f64.powi(52) && xk / k == x).then_some(xk)
        };
        let decimal = (0..=9).find_map(|d| {
            let k = 10f64.powi(d);
            Some((whole(start, k)?, whole(step, k)?, k))
        });
        let intervals = match decimal.and_then(|(_, step_k, k)| Some((whole(end, k)?, step_k))) {
            // Exact on the grid: whole numbers of at most 2^52.
            Some((end_k, step_k)) if step_k > 0.0 => {
                let start_k = decimal.map_or(0.0, |(s, _, _)| s);
                ((end_k - start_k).abs() / step_k).floor()
            }
            _ => (span.abs() / step + 1e-9).floor(),
        };
        RampGrid {
            start,
            step,
            sign,
            intervals,
            decimal,
        }
    }

    /// Level i, from the integer index (never by summing steps).
    fn level(&self, i: u64) -> f64 {
        match self.decimal {
            Some((start_k, step_k, k)) => (start_k + self.sign * step_k * i as f64) / k,
            None => self.start + self.sign * self.step * i as f64,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Precision {
    F32,
    F64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Output {
    pub precision: Precision,
    pub frame_every_periods: u32,
    /// Drive phase at which frames are taken, rad.
    pub frame_phase: f64,
    pub plate_samples_per_period: u32,
    /// Simulated seconds between checkpoints.
    pub checkpoint_every: f64,
}

/// A validated scene with every derived constant. Serialized (JSON) into each run's
/// archive, so a file tells what was simulated without this code.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub count: usize,
    /// σ, m.
    pub diameter: f64,
    /// Material density, kg/m³.
    pub material_density: f64,
    /// m, kg.
    pub mass: f64,
    /// Moment of inertia of a solid sphere, m σ²/10, kg m².
    pub inertia: f64,
    /// Plate-to-plate gap h, m.
    pub gap: f64,
    pub boundary: Boundary,
    /// Plate area A_p, m².
    pub plate_area: f64,
    /// N_max = A_p/((√3/2)σ²).
    pub n_max: f64,
    /// ρ = N/N_max.
    pub packing_fraction: f64,
    /// g, m/s².
    pub gravity: f64,
    /// ν, Hz.
    pub frequency: f64,
    /// ω = 2πν, rad/s.
    pub omega: f64,
    /// φ, rad.
    pub phase: f64,
    pub pair: ContactLaw,
    pub plates: ContactLaw,
    /// Side-wall contact law (circular cells only).
    pub side_wall: Option<ContactLaw>,
    pub tangential: Tangential,
    pub no_attraction: bool,
    /// Integration step, s.
    pub dt: f64,
    /// Shortest contact time over dt.
    pub steps_per_contact: f64,
    /// Verlet skin, m.
    pub skin: f64,
    /// Overlap that stops the run, m.
    pub max_overlap: f64,
    pub initial: Initial,
    pub protocol: Protocol,
    pub steady: Steady,
    pub output: Output,
}

impl Scene {
    /// Drive amplitude A = Γ g/ω², m.
    pub fn amplitude(&self, gamma: f64) -> f64 {
        gamma * self.gravity / (self.omega * self.omega)
    }

    /// Drive period, s.
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }

    /// Integration steps per drive period.
    pub fn steps_per_period(&self) -> f64 {
        self.period() / self.dt
    }

    /// Checks a resolved scene read back from an archive's metadata (which no validator
    /// saw when it was written by hand or damaged): every derived constant finite, the
    /// counts within the validator's bounds, and the box consistent with N and ρ.
    pub fn check_resolved(&self) -> Result<(), String> {
        let (box_area, sides) = match self.boundary {
            Boundary::Periodic { lx, ly } => (lx * ly, vec![("lx", lx), ("ly", ly)]),
            Boundary::Circular { diameter } => {
                (PI / 4.0 * diameter * diameter, vec![("diameter", diameter)])
            }
        };
        let positive = [
            ("diameter", self.diameter),
            ("mass", self.mass),
            ("gap", self.gap),
            ("plate_area", self.plate_area),
            ("n_max", self.n_max),
            ("packing_fraction", self.packing_fraction),
            ("frequency", self.frequency),
            ("omega", self.omega),
            ("dt", self.dt),
        ];
        for (key, v) in positive.iter().chain(&sides) {
            if !(v.is_finite() && *v > 0.0) {
                return Err(format!("`{key}` = {v} is not a positive finite number"));
            }
        }
        if !(1..=10_000_000).contains(&self.count) {
            return Err(format!(
                "`count` = {} is not from 1 to 10000000",
                self.count
            ));
        }
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
        let hex = HEX_AREA_FACTOR * self.diameter * self.diameter;
        if !close(box_area, self.plate_area)
            || !close(self.n_max, self.plate_area / hex)
            || !close(self.packing_fraction, self.count as f64 / self.n_max)
        {
            return Err(format!(
                "its box ({}) does not hold N = {} spheres of σ = {:e} m at ρ = {}: plate_area = {:e} m², n_max = {:e}",
                sides
                    .iter()
                    .map(|(k, v)| format!("{k} = {v:e} m"))
                    .collect::<Vec<_>>()
                    .join(", "),
                self.count,
                self.diameter,
                self.packing_fraction,
                self.plate_area,
                self.n_max
            ));
        }
        let rho_max = max_packing_fraction(self.gap / self.diameter);
        if self.packing_fraction > rho_max {
            return Err(format!(
                "ρ = {} is above the densest packing, {rho_max}",
                self.packing_fraction
            ));
        }
        let spp = self.steps_per_period();
        if !(MIN_STEPS_PER_PERIOD..=MAX_STEPS_PER_PERIOD).contains(&spp) {
            return Err(format!(
                "{spp:e} steps per drive period is outside the allowed range"
            ));
        }
        if self.protocol.level_count() > MAX_RAMP_LEVELS {
            return Err(format!("its ramp has more than {MAX_RAMP_LEVELS} levels"));
        }
        Ok(())
    }

    /// Whether particles carry spins (some contact has a tangential force).
    pub fn has_spins(&self) -> bool {
        self.tangential != Tangential::None
    }

    /// Whether the contact law keeps per-contact history (the tangential spring).
    pub fn has_history(&self) -> bool {
        self.tangential == Tangential::Spring
    }

    /// Reads, validates and resolves a scene file.
    pub fn from_file(path: &Path) -> Result<(Scene, String), SceneError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: name.clone(),
            source,
        })?;
        let scene = Scene::from_toml(&text, &name)?;
        Ok((scene, text))
    }

    /// Validates and resolves a scene from TOML text; `name` labels errors.
    pub fn from_toml(text: &str, name: &str) -> Result<Scene, SceneError> {
        let raw: RawScene = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: name.to_string(),
            message: truncate_long_lines(&e.to_string()),
        })?;
        Scene::from_raw(&raw, name)
    }

    /// Validates and resolves an already-parsed scene; `name` labels errors.
    pub fn from_raw(raw: &RawScene, name: &str) -> Result<Scene, SceneError> {
        resolve(raw).map_err(|problems| SceneError::Invalid {
            path: name.to_string(),
            problems,
        })
    }
}

// ------------------------------------------------------------------ resolution

/// A number as a problem quotes it: exactly (shortest round trip), in exponent form when
/// the plain form would be long (1e300 is not 301 digits).
fn shown(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-5..1e15).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// Collects problems while resolving.
pub(crate) struct Check {
    pub(crate) problems: Vec<Problem>,
}

impl Check {
    pub(crate) fn fail(&mut self, key: &str, value: impl fmt::Display, allowed: impl Into<String>) {
        self.problems.push(Problem {
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.into(),
        });
    }

    /// A finite number within `ok`, or the default.
    pub(crate) fn num(
        &mut self,
        key: &str,
        v: Option<f64>,
        default: f64,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> f64 {
        match v {
            None => default,
            Some(x) if x.is_finite() && ok(x) => x,
            Some(x) => {
                self.fail(key, shown(x), allowed);
                default
            }
        }
    }

    pub(crate) fn opt(
        &mut self,
        key: &str,
        v: Option<f64>,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Option<f64> {
        match v {
            Some(x) if !(x.is_finite() && ok(x)) => {
                self.fail(key, shown(x), allowed);
                None
            }
            other => other,
        }
    }

    pub(crate) fn required(
        &mut self,
        key: &str,
        v: Option<f64>,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> f64 {
        match v {
            None => {
                self.fail(key, "(missing)", format!("required; {allowed}"));
                f64::NAN
            }
            Some(_) => self.opt(key, v, ok, allowed).unwrap_or(f64::NAN),
        }
    }

    pub(crate) fn int(&mut self, key: &str, v: Option<i64>, default: i64, lo: i64, hi: i64) -> i64 {
        match v {
            None => default,
            Some(x) if (lo..=hi).contains(&x) => x,
            Some(x) => {
                self.fail(key, x, format!("an integer from {lo} to {hi}"));
                default
            }
        }
    }

    pub(crate) fn choice<'a>(
        &mut self,
        key: &str,
        v: &Option<String>,
        default: &'a str,
        allowed: &[&'a str],
    ) -> &'a str {
        match v {
            None => default,
            Some(s) => match allowed.iter().find(|a| **a == s.as_str()) {
                Some(a) => a,
                None => {
                    let list = allowed
                        .iter()
                        .map(|a| format!("\"{a}\""))
                        .collect::<Vec<_>>();
                    self.fail(
                        key,
                        format!("\"{s}\""),
                        format!("one of {}", list.join(", ")),
                    );
                    default
                }
            },
        }
    }

    pub(crate) fn exclusive(&mut self, a: (&str, bool), b: (&str, bool)) {
        if a.1 && b.1 {
            self.fail(
                a.0,
                "(set)",
                format!("give either {} or {}, not both", a.0, b.0),
            );
        }
    }
}

/// Largest ρ a gap of `gap` diameters can hold: the hexagonal monolayer (ρ = 1) or the
/// square bilayer whose projected spacing a satisfies a² + (h−σ)² ≥ σ² and a√2 ≥ σ.
pub fn max_packing_fraction(gap_diameters: f64) -> f64 {
    let dz = gap_diameters - 1.0;
    if dz >= 1.0 {
        // Two full layers fit: twice the monolayer at least.
        return 2.0;
    }
    let a = (1.0 - dz * dz).sqrt().max(std::f64::consts::FRAC_1_SQRT_2);
    (HEX_AREA_FACTOR / (a * a)).max(1.0)
}

/// One contact law from its parameters; records problems under `prefix`.
#[allow(clippy::type_complexity)]
fn contact_law(
    c: &mut Check,
    prefix: &str,
    effective_mass: f64,
    stiffness: Option<f64>,
    contact_time: Option<f64>,
    damping: Option<f64>,
    restitution: Option<f64>,
    fallback: Option<&ContactLaw>,
    friction: f64,
    tangential_damping: f64,
) -> ContactLaw {
    let k_key = format!("{prefix}.stiffness");
    let t_key = format!("{prefix}.contact_time");
    let g_key = format!("{prefix}.damping");
    let e_key = format!("{prefix}.restitution");
    c.exclusive(
        (&k_key, stiffness.is_some()),
        (&t_key, contact_time.is_some()),
    );
    c.exclusive((&g_key, damping.is_some()), (&e_key, restitution.is_some()));
    let stiffness = c.opt(&k_key, stiffness, |x| x > 0.0, "> 0 N/m");
    let mut contact_time = c.opt(&t_key, contact_time, |x| x > 0.0, "> 0 s");
    if fallback.is_none() && stiffness.is_none() && contact_time.is_none() {
        // The steel calibration of docs/physics.md §2: a 0.5 ms pair contact.
        contact_time = Some(D.contact_time);
    }
    let damping = c.opt(&g_key, damping, |x| x >= 0.0, "≥ 0 1/s");
    let restitution = c.opt(&e_key, restitution, |x| x > 0.0 && x <= 1.0, "0 < e ≤ 1");

    // Default contact time and damping are the steel calibration (docs/physics.md §2).
    let (default_k, default_gamma) = match fallback {
        Some(f) => (f.stiffness, f.damping),
        None => (f64::NAN, D.damping),
    };
    let (k, gamma) = match (stiffness, contact_time, damping, restitution) {
        (Some(k), _, Some(g), _) => (k, g),
        (Some(k), _, None, Some(e)) => (k, damping_for_restitution(e, k, effective_mass)),
        (Some(k), _, None, None) => (k, default_gamma),
        (None, Some(t), Some(g), _) => (stiffness_for_contact_time(t, g, effective_mass), g),
        (None, Some(t), None, Some(e)) => {
            let g = -2.0 * e.ln() / t;
            (stiffness_for_contact_time(t, g, effective_mass), g)
        }
        (None, Some(t), None, None) => (
            stiffness_for_contact_time(t, default_gamma, effective_mass),
            default_gamma,
        ),
        (None, None, g, e) => {
            let k = default_k;
            let g = match (g, e) {
                (Some(g), _) => g,
                (None, Some(e)) => damping_for_restitution(e, k, effective_mass),
                (None, None) => default_gamma,
            };
            (k, g)
        }
    };
    let (t_c, e) = match spring_dashpot(k, gamma, effective_mass) {
        Some(v) => v,
        None => {
            let omega0 = (k / effective_mass).sqrt();
            c.fail(
                &g_key,
                format!("{gamma:.6} 1/s"),
                format!(
                    "overdamped: γ_n/2 = {:.6} ≥ ω₀ = √(k_n/m_eff) = {:.6} rad/s (k_n = {k:.6} N/m, m_eff = {effective_mass:.6e} kg), so this contact never bounces; lower the damping below {:.6} 1/s or stiffen the contact",
                    gamma / 2.0,
                    omega0,
                    2.0 * omega0
                ),
            );
            (f64::NAN, f64::NAN)
        }
    };
    ContactLaw {
        effective_mass,
        stiffness: k,
        damping: gamma,
        friction,
        tangential_damping,
        omega0: (k / effective_mass).sqrt(),
        contact_time: t_c,
        restitution: e,
        elastic: Elastic::Linear,
        damping_model: Damping::Viscous,
        hertz_stiffness: 0.0,
        hertz_damping: 0.0,
        tangential_stiffness: 0.0,
        calibration_speed: D.calibration_speed,
        rolling: Rolling::None,
        rolling_coefficient: 0.0,
    }
}

fn resolve(raw: &RawScene) -> Result<Scene, Vec<Problem>> {
    let mut c = Check {
        problems: Vec::new(),
    };
    let gravity = c.num("gravity", raw.gravity, D.gravity, |x| x >= 0.0, "≥ 0 m/s²");

    // Particles.
    let p = &raw.particles;
    // Checks that depend on N are skipped when N itself is missing or invalid, so the
    // report names only what is wrong in the file.
    let count_known = p.count.is_some_and(|n| (1..=MAX_COUNT).contains(&n));
    let count = match p.count {
        None => {
            c.fail(
                "particles.count",
                "(missing)",
                format!("required; an integer from 1 to {MAX_COUNT}"),
            );
            1
        }
        Some(_) => c.int("particles.count", p.count, 1, 1, MAX_COUNT),
    } as usize;
    // Bounded so that the mass, the stiffness and ω₀ derived from them stay finite (an
    // overflow there was once blamed on contact.damping).
    let diameter = c.num(
        "particles.diameter",
        p.diameter,
        D.diameter,
        |x| (1e-9..=1.0).contains(&x),
        "> 0 m, within 1e-9 … 1 m",
    );
    let material_density = c.num(
        "particles.density",
        p.density,
        D.density,
        |x| (1e-3..=1e5).contains(&x),
        "> 0 kg/m³, within 1e-3 … 1e5 kg/m³",
    );
    let mass = material_density * PI / 6.0 * diameter.powi(3);
    let inertia = mass * diameter * diameter / 10.0;

    // Integration knobs needed by the geometry checks.
    let i = &raw.integration;
    let skin_d = c.num(
        "integration.skin_diameters",
        i.skin_diameters,
        D.skin_diameters,
        |x| x > 0.0 && x <= 2.0,
        "0 < skin ≤ 2 diameters",
    );
    let skin = skin_d * diameter;
    let max_overlap = diameter
        * c.num(
            "integration.max_overlap_diameters",
            i.max_overlap_diameters,
            D.max_overlap_diameters,
            |x| x > 0.0 && x <= 0.5,
            "0 < max overlap ≤ 0.5 diameters",
        );

    // Container.
    let k = &raw.container;
    let gap_d = c.num(
        "container.gap_diameters",
        k.gap_diameters,
        D.gap_diameters,
        |x| x > 1.0 && x <= 10.0,
        "1 < h/σ ≤ 10 (the gap must hold a sphere)",
    );
    let gap = gap_d * diameter;
    let side = c.choice("container.side", &k.side, D.side, &["periodic", "circular"]);
    let rho_max = max_packing_fraction(gap_d);
    // The bound exactly as compared (a rounded one can print as the rejected value).
    let rho_allowed = format!("0 < ρ ≤ {rho_max} (densest packing a {gap_d} σ gap holds)");
    let rho = c.opt(
        "container.packing_fraction",
        k.packing_fraction,
        |x| x > 0.0 && x <= rho_max,
        &rho_allowed,
    );
    let hex = HEX_AREA_FACTOR * diameter * diameter;
    let (boundary, plate_area) = match side {
        "periodic" => {
            if let Some(d) = k.cell_diameter {
                c.fail("container.cell_diameter", d, "only for side = \"circular\"");
            }
            let min_side = 2.0 * (diameter + skin);
            let box_allowed =
                format!("≥ 2(σ + skin) = {min_side:.6e} m, so minimum-image distances are unique");
            let aspect = c.num("container.aspect", k.aspect, D.aspect, |x| x > 0.0, "> 0");
            let (lx, ly) = match (rho, k.box_x, k.box_y, k.packing_fraction.is_some()) {
                (_, Some(_), Some(_), true) => {
                    c.fail(
                        "container.packing_fraction",
                        k.packing_fraction.unwrap_or(0.0),
                        "give packing_fraction or box_x and box_y, not both",
                    );
                    (f64::NAN, f64::NAN)
                }
                (Some(r), None, None, _) => {
                    let area = count as f64 * hex / r;
                    let lx = (area / aspect).sqrt();
                    (lx, lx * aspect)
                }
                (None, Some(x), Some(y), false) => (x, y),
                (None, None, None, false) => {
                    c.fail(
                        "container.packing_fraction",
                        "(missing)",
                        "give packing_fraction, or box_x and box_y",
                    );
                    (f64::NAN, f64::NAN)
                }
                (_, x, y, _) if x.is_some() != y.is_some() => {
                    c.fail(
                        if x.is_some() {
                            "container.box_y"
                        } else {
                            "container.box_x"
                        },
                        "(missing)",
                        "box_x and box_y go together",
                    );
                    (f64::NAN, f64::NAN)
                }
                _ => (f64::NAN, f64::NAN),
            };
            for (key, v) in [("container.box_x", lx), ("container.box_y", ly)] {
                if v.is_finite() && v < min_side && (count_known || rho.is_none()) {
                    c.fail(
                        key,
                        format!("{v:.6e} m ({:.3} σ)", v / diameter),
                        format!("{box_allowed}; raise N or lower packing_fraction"),
                    );
                }
                if !v.is_finite() && rho.is_none() && k.box_x.is_some() && k.box_y.is_some() {
                    c.fail(key, v, "finite > 0 m");
                }
            }
            (Boundary::Periodic { lx, ly }, lx * ly)
        }
        _ => {
            for (key, v) in [
                ("container.box_x", k.box_x),
                ("container.box_y", k.box_y),
                ("container.aspect", k.aspect),
            ] {
                if let Some(v) = v {
                    c.fail(key, v, "only for side = \"periodic\"");
                }
            }
            let d = match (rho, k.cell_diameter) {
                (Some(_), Some(_)) => {
                    c.fail(
                        "container.cell_diameter",
                        k.cell_diameter.unwrap_or(0.0),
                        "give packing_fraction or cell_diameter, not both",
                    );
                    f64::NAN
                }
                (Some(r), None) => (4.0 * count as f64 * hex / (r * PI)).sqrt(),
                (None, Some(d)) if d.is_finite() && d > diameter => d,
                (None, Some(d)) => {
                    c.fail(
                        "container.cell_diameter",
                        d,
                        format!("> σ = {diameter:e} m (the cell must hold one sphere)"),
                    );
                    f64::NAN
                }
                (None, None) => {
                    if k.packing_fraction.is_none() {
                        c.fail(
                            "container.cell_diameter",
                            "(missing)",
                            "give cell_diameter or packing_fraction",
                        );
                    }
                    f64::NAN
                }
            };
            (Boundary::Circular { diameter: d }, PI * d * d / 4.0)
        }
    };
    let n_max = plate_area / hex;
    let packing_fraction = count as f64 / n_max;
    if count_known && packing_fraction.is_finite() && packing_fraction > rho_max && rho.is_none() {
        c.fail(
            "container",
            format!("ρ = N/N_max = {packing_fraction:.4}"),
            format!("{rho_allowed}; enlarge the box or cell"),
        );
    }

    // Drive.
    let frequency = c.num(
        "drive.frequency",
        raw.drive.frequency,
        D.frequency,
        |x| x > 0.0,
        "> 0 Hz",
    );
    let phase = c.num(
        "drive.phase",
        raw.drive.phase,
        D.phase,
        |_| true,
        "any finite angle in rad",
    );
    let omega = 2.0 * PI * frequency;

    // Contacts.
    let ct = &raw.contact;
    let tangential = c.choice(
        "contact.tangential",
        &ct.tangential,
        D.tangential,
        &["none", "coulomb_viscous", crate::contact::spring::NAME],
    );
    let spring = tangential == crate::contact::spring::NAME;
    let ratio_allowed = "0 < ratio ≤ 1";
    let ratio_ok = |x: f64| x > 0.0 && x <= 1.0;
    let mut tangential_stiffness = 0.0;
    if spring {
        tangential_stiffness = c.num(
            "contact.tangential_stiffness",
            ct.tangential_stiffness,
            D.tangential_stiffness,
            ratio_ok,
            ratio_allowed,
        );
    } else if let Some(v) = ct.tangential_stiffness {
        c.fail(
            "contact.tangential_stiffness",
            v,
            "only with tangential = \"spring\"",
        );
    }
    let mut friction = c.num(
        "contact.friction",
        ct.friction,
        D.friction,
        |x| x >= 0.0,
        "≥ 0",
    );
    let no_attraction = ct.no_attraction.unwrap_or(D.no_attraction);
    let pair_gamma_guess = ct.damping.filter(|x| x.is_finite()).unwrap_or(D.damping);
    let mut tangential_damping = c.num(
        "contact.tangential_damping",
        ct.tangential_damping,
        pair_gamma_guess / 2.0,
        |x| x >= 0.0,
        "≥ 0 1/s",
    );
    if tangential == "none" {
        for (key, v) in [
            ("contact.friction", ct.friction),
            ("contact.tangential_damping", ct.tangential_damping),
        ] {
            if let Some(v) = v {
                c.fail(
                    key,
                    v,
                    "only with tangential = \"coulomb_viscous\" or \"spring\"",
                );
            }
        }
        friction = 0.0;
        tangential_damping = 0.0;
    }
    let (elastic, damping_model) = resolve_contact::normal_parts(&mut c, ct);
    let hertz = (elastic == Elastic::Hertz).then(|| {
        let circular = matches!(boundary, Boundary::Circular { .. });
        resolve_contact::hertz_laws(&mut c, ct, damping_model, mass, diameter / 2.0, circular)
    });
    let mut pair = match &hertz {
        Some(h) => ContactLaw {
            friction,
            tangential_damping,
            tangential_stiffness,
            ..h.pair
        },
        None => contact_law(
            &mut c,
            "contact",
            mass / 2.0,
            ct.stiffness,
            ct.contact_time,
            ct.damping,
            ct.restitution,
            None,
            friction,
            tangential_damping,
        ),
    };
    if ct.tangential_damping.is_none() && tangential != "none" {
        pair.tangential_damping = pair.damping / 2.0;
    }
    pair.tangential_stiffness = tangential_stiffness;
    let wall = |c: &mut Check, prefix: &str, w: &RawWallContact, h: Option<ContactLaw>| {
        let mut law = match h {
            Some(h) => h,
            None => contact_law(
                c,
                prefix,
                mass,
                w.stiffness,
                w.contact_time,
                w.damping,
                w.restitution,
                Some(&pair),
                0.0,
                0.0,
            ),
        };
        if tangential == "none" {
            for (key, v) in [
                ("friction", w.friction),
                ("tangential_damping", w.tangential_damping),
            ] {
                if let Some(v) = v {
                    c.fail(
                        &format!("{prefix}.{key}"),
                        v,
                        "only with contact.tangential = \"coulomb_viscous\" or \"spring\"",
                    );
                }
            }
        } else {
            let key = format!("{prefix}.tangential_stiffness");
            if spring {
                law.tangential_stiffness = c.num(
                    &key,
                    w.tangential_stiffness,
                    pair.tangential_stiffness,
                    ratio_ok,
                    ratio_allowed,
                );
            } else if let Some(v) = w.tangential_stiffness {
                c.fail(&key, v, "only with contact.tangential = \"spring\"");
            }
            law.friction = c.num(
                &format!("{prefix}.friction"),
                w.friction,
                pair.friction,
                |x| x >= 0.0,
                "≥ 0",
            );
            law.tangential_damping = c.num(
                &format!("{prefix}.tangential_damping"),
                w.tangential_damping,
                pair.tangential_damping,
                |x| x >= 0.0,
                "≥ 0 1/s",
            );
        }
        law
    };
    let plates = wall(
        &mut c,
        "contact.plates",
        &ct.plates,
        hertz.map(|h| h.plates),
    );
    let side_wall = match boundary {
        Boundary::Circular { .. } => Some(wall(
            &mut c,
            "contact.side_wall",
            &ct.side_wall,
            hertz.and_then(|h| h.side_wall),
        )),
        Boundary::Periodic { .. } => {
            let w = &ct.side_wall;
            let any = [
                w.stiffness,
                w.contact_time,
                w.damping,
                w.restitution,
                w.friction,
                w.tangential_damping,
                w.tangential_stiffness,
            ]
            .iter()
            .any(Option::is_some);
            if any {
                c.fail(
                    "contact.side_wall",
                    "(set)",
                    "only for container.side = \"circular\"",
                );
            }
            None
        }
    };
    let mut plates = plates;
    let mut side_wall = side_wall;
    resolve_contact::rolling(
        &mut c,
        ct,
        tangential == "none",
        [
            (Some(&mut pair), diameter / 4.0),
            (Some(&mut plates), diameter / 2.0),
            (side_wall.as_mut(), diameter / 2.0),
        ],
    );
    // A model part that does nothing is left out: no spins without a tangential force.
    let any_tangential = pair.has_tangential()
        || plates.has_tangential()
        || side_wall.as_ref().is_some_and(ContactLaw::has_tangential);
    if !any_tangential && tangential != "none" && pair.rolling != Rolling::None {
        c.fail(
            "contact.rolling",
            format!("\"{}\"", pair.rolling.name()),
            "rolling resistance needs spins, which need a tangential force: friction > 0 and tangential_damping > 0",
        );
    }
    let tangential = match (any_tangential, spring) {
        (false, _) => Tangential::None,
        (true, false) => Tangential::CoulombViscous,
        (true, true) => Tangential::Spring,
    };

    // Time step.
    let shortest = [
        Some(pair.contact_time),
        Some(plates.contact_time),
        side_wall.map(|w| w.contact_time),
    ]
    .into_iter()
    .flatten()
    .fold(f64::INFINITY, f64::min);
    c.exclusive(
        ("integration.dt", i.dt.is_some()),
        (
            "integration.steps_per_contact",
            i.steps_per_contact.is_some(),
        ),
    );
    let spc_allowed = format!("≥ {MIN_STEPS_PER_CONTACT} steps per contact");
    let dt = match (i.dt, i.steps_per_contact) {
        (Some(dt), _) => {
            let dt = c.num("integration.dt", Some(dt), f64::NAN, |x| x > 0.0, "> 0 s");
            if shortest.is_finite() && dt.is_finite() && shortest / dt < MIN_STEPS_PER_CONTACT {
                c.fail(
                    "integration.dt",
                    format!("{dt:e} s"),
                    format!(
                        "too coarse: the shortest contact lasts {shortest:.4e} s, so this gives {:.2} steps per contact; {spc_allowed}, i.e. dt ≤ {:.4e} s",
                        shortest / dt,
                        shortest / MIN_STEPS_PER_CONTACT
                    ),
                );
            }
            dt
        }
        (None, spc) => {
            let n = c.num(
                "integration.steps_per_contact",
                spc,
                D.steps_per_contact,
                |x| x >= MIN_STEPS_PER_CONTACT,
                &spc_allowed,
            );
            shortest / n
        }
    };
    let steps_per_contact = shortest / dt;

    // Initial condition.
    let ini = &raw.initial;
    let kind = match c.choice(
        "initial.kind",
        &ini.kind,
        D.initial_kind,
        &["random", "square_bilayer", "hexagonal"],
    ) {
        "square_bilayer" => InitialKind::SquareBilayer,
        "hexagonal" => InitialKind::Hexagonal,
        _ => InitialKind::Random,
    };
    let initial = Initial {
        kind,
        seed: c.int("initial.seed", ini.seed, D.seed, 0, i64::MAX) as u64,
        velocity_rms: c.num(
            "initial.velocity_rms",
            ini.velocity_rms,
            D.velocity_rms,
            |x| x >= 0.0,
            "≥ 0 m/s",
        ),
        jitter: diameter
            * c.num(
                "initial.jitter_diameters",
                ini.jitter_diameters,
                D.jitter_diameters,
                |x| (0.0..=0.2).contains(&x),
                "0 ≤ jitter ≤ 0.2 diameters",
            ),
    };
    if kind == InitialKind::Hexagonal && packing_fraction > 1.0 {
        c.fail(
            "initial.kind",
            "\"hexagonal\"",
            format!("a hexagonal monolayer holds ρ ≤ 1, this scene has ρ = {packing_fraction:.4}"),
        );
    }

    // Protocol.
    let pr = &raw.protocol;
    let gamma_ok = |x: f64| (0.0..=50.0).contains(&x);
    let gamma_allowed = "0 ≤ Γ ≤ 50";
    let pkind = c.choice(
        "protocol.kind",
        &pr.kind,
        D.protocol_kind,
        &["fixed", "step", "ramp"],
    );
    let not_for = |c: &mut Check, keys: &[(&str, Option<f64>)]| {
        for (key, v) in keys {
            if let Some(v) = v {
                c.fail(
                    &format!("protocol.{key}"),
                    v,
                    format!("not used by protocol.kind = \"{pkind}\""),
                );
            }
        }
    };
    let ramp_keys = [
        ("gamma_end", pr.gamma_end),
        ("gamma_step", pr.gamma_step),
        ("settle_max", pr.settle_max),
        ("measure", pr.measure),
    ];
    let steady = Steady {
        settle_min: c.num(
            "protocol.settle_min",
            pr.settle_min,
            D.settle_min,
            |x| x >= 0.0,
            "≥ 0 s",
        ),
        window_periods: c.int(
            "protocol.steady_window_periods",
            pr.steady_window_periods,
            D.steady_window_periods,
            2,
            1_000_000,
        ) as u32,
        tolerance: c.num(
            "protocol.steady_tolerance",
            pr.steady_tolerance,
            D.steady_tolerance,
            |x| x > 0.0,
            "> 0 standard errors",
        ),
    };
    let step_keys = [
        ("gamma_after", pr.gamma_after),
        ("duration_after", pr.duration_after),
    ];
    let gamma = c.required("protocol.gamma", pr.gamma, gamma_ok, gamma_allowed);
    let protocol = match pkind {
        "fixed" | "step" => {
            not_for(&mut c, &ramp_keys);
            let duration = c.required("protocol.duration", pr.duration, |x| x > 0.0, "> 0 s");
            if pkind == "fixed" {
                not_for(&mut c, &step_keys);
                Protocol::Fixed { gamma, duration }
            } else {
                Protocol::Step {
                    gamma,
                    duration,
                    gamma_after: c.required(
                        "protocol.gamma_after",
                        pr.gamma_after,
                        gamma_ok,
                        gamma_allowed,
                    ),
                    duration_after: c.required(
                        "protocol.duration_after",
                        pr.duration_after,
                        |x| x > 0.0,
                        "> 0 s",
                    ),
                }
            }
        }
        _ => {
            not_for(&mut c, &[("duration", pr.duration)]);
            not_for(&mut c, &step_keys);
            let settle_min = steady.settle_min;
            let settle_max = c.num(
                "protocol.settle_max",
                pr.settle_max,
                D.settle_max.max(settle_min),
                |x| x >= settle_min,
                "≥ settle_min s",
            );
            Protocol::Ramp {
                gamma_start: gamma,
                gamma_end: c.required("protocol.gamma_end", pr.gamma_end, gamma_ok, gamma_allowed),
                gamma_step: c.num(
                    "protocol.gamma_step",
                    pr.gamma_step,
                    D.gamma_step,
                    |x| x > 0.0,
                    "> 0",
                ),
                settle_max,
                measure: c.num(
                    "protocol.measure",
                    pr.measure,
                    D.measure,
                    |x| x > 0.0,
                    "> 0 s",
                ),
            }
        }
    };
    if let Protocol::Ramp {
        gamma_start,
        gamma_end,
        gamma_step,
        ..
    } = protocol
        && gamma_start.is_finite()
        && gamma_end.is_finite()
    {
        let levels = RampGrid::new(gamma_start, gamma_end, gamma_step).intervals + 1.0;
        if levels > MAX_RAMP_LEVELS as f64 {
            let smallest = (gamma_end - gamma_start).abs() / (MAX_RAMP_LEVELS - 1) as f64;
            let levels = if levels < 1e12 {
                format!("{levels:.0}")
            } else {
                format!("{levels:.3e}")
            };
            c.fail(
                "protocol.gamma_step",
                shown(gamma_step),
                format!(
                    "makes {levels} levels from gamma = {gamma_start} to gamma_end = {gamma_end}, more than the {MAX_RAMP_LEVELS} allowed; use a gamma_step of at least {smallest}"
                ),
            );
        }
    }

    // Output.
    let o = &raw.output;
    let output = Output {
        precision: match c.choice(
            "output.precision",
            &o.precision,
            D.precision,
            &["f32", "f64"],
        ) {
            "f64" => Precision::F64,
            _ => Precision::F32,
        },
        frame_every_periods: c.int(
            "output.frame_every_periods",
            o.frame_every_periods,
            D.frame_every_periods,
            1,
            1_000_000,
        ) as u32,
        frame_phase: c.num(
            "output.frame_phase",
            o.frame_phase,
            phase.rem_euclid(2.0 * PI),
            |x| (0.0..2.0 * PI).contains(&x),
            "0 ≤ phase < 2π rad",
        ),
        plate_samples_per_period: c.int(
            "output.plate_samples_per_period",
            o.plate_samples_per_period,
            D.plate_samples_per_period,
            4,
            10_000,
        ) as u32,
        checkpoint_every: c.num(
            "output.checkpoint_every",
            o.checkpoint_every,
            D.checkpoint_every,
            |x| x > 0.0,
            "> 0 s",
        ),
    };

    if gravity == 0.0 && protocol.max_gamma() > 0.0 {
        c.fail(
            "gravity",
            0,
            "> 0 m/s² when the protocol commands Γ > 0: the drive amplitude A = Γg/ω² would be 0 (give gravity, or Γ = 0 for an undriven layer)",
        );
    }
    // Counts derived from the drive and the protocol, bounded before anything is sized
    // from them.
    let steps_per_period = 1.0 / (frequency * dt);
    let fewest = MIN_STEPS_PER_PERIOD.max(output.plate_samples_per_period as f64);
    if dt.is_finite() && steps_per_period < fewest {
        c.fail(
            "drive.frequency",
            format!("{frequency} Hz"),
            format!(
                "gives {steps_per_period:.3e} integration steps per drive period at dt = {dt:.4e} s; at least {fewest} are needed (to resolve the sine and give each of output.plate_samples_per_period = {} plate samples its own step), i.e. frequency ≤ {:.4e} Hz",
                output.plate_samples_per_period,
                1.0 / (fewest * dt)
            ),
        );
    } else if dt.is_finite() && steps_per_period > MAX_STEPS_PER_PERIOD {
        c.fail(
            "drive.frequency",
            format!("{frequency:e} Hz"),
            format!(
                "gives {steps_per_period:.3e} integration steps per drive period at dt = {dt:.4e} s; at most {MAX_STEPS_PER_PERIOD:e}, i.e. frequency ≥ {:.4e} Hz",
                1.0 / (MAX_STEPS_PER_PERIOD * dt)
            ),
        );
    }
    let run_steps = protocol.max_duration() / dt;
    if dt.is_finite() && protocol.level_count() <= MAX_RAMP_LEVELS && run_steps > MAX_RUN_STEPS {
        c.fail(
            "protocol",
            format!("{:e} s at most", protocol.max_duration()),
            format!(
                "gives {run_steps:.3e} integration steps at dt = {dt:.4e} s; at most {MAX_RUN_STEPS:e}"
            ),
        );
    }

    if !c.problems.is_empty() {
        return Err(c.problems);
    }
    Ok(Scene {
        count,
        diameter,
        material_density,
        mass,
        inertia,
        gap,
        boundary,
        plate_area,
        n_max,
        packing_fraction,
        gravity,
        frequency,
        omega,
        phase,
        pair,
        plates,
        side_wall,
        tangential,
        no_attraction,
        dt,
        steps_per_contact,
        skin,
        max_overlap,
        initial,
        protocol,
        steady,
        output,
    })
}

/// The scene-file reference, as Markdown (`docs/scene.md`).
pub fn reference_markdown() -> String {
    let mut s = String::from(
        "# Scene file reference\n\n\
         Generated by `simulate scene-doc` from the table in `simulate/src/scene.rs`; a test\n\
         fails when this file and the code disagree. Units are SI unless the key says\n\
         otherwise. Unknown keys are errors. Keys marked \"give this or …\" are alternatives:\n\
         setting both is an error.\n\n\
         | key | unit | default | allowed | meaning |\n|---|---|---|---|---|\n",
    );
    // A `|` inside a cell (|F_n|) would end the cell: escape it.
    let cell = |t: String| t.replace('|', "\\|");
    for k in KEYS {
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            k.key,
            cell(k.unit.to_string()),
            cell(k.default.to_string()),
            cell(k.allowed.to_string()),
            cell(k.meaning.to_string())
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(start: f64, end: f64, step: f64) -> Protocol {
        Protocol::Ramp {
            gamma_start: start,
            gamma_end: end,
            gamma_step: step,
            settle_max: 1.0,
            measure: 1.0,
        }
    }

    #[test]
    fn ramp_levels_are_the_decimals_of_the_grid() {
        let levels = ramp(1.8, 1.9, 0.025).levels();
        assert_eq!(levels, [1.8, 1.825, 1.85, 1.875, 1.9]);
        // Summed or multiplied in binary, the last would be 1.9000000000000001.
        assert_ne!(1.8 + 4.0 * 0.025, 1.9);
        assert_eq!(ramp(2.0, 1.7, 0.1).levels(), [2.0, 1.9, 1.8, 1.7]);
        assert_eq!(ramp(0.3, 0.6, 0.1).levels(), [0.3, 0.4, 0.5, 0.6]);
        // A step of more digits than the grid allows still gives the float levels.
        let odd = ramp(1.0, 1.0 + 3.0 * std::f64::consts::PI, std::f64::consts::PI);
        assert_eq!(odd.level_count(), 4);
    }

    #[test]
    fn a_huge_bad_line_is_not_echoed_whole() {
        let text = format!(
            "[particles]\ncount = 10\nname = \"{}\n",
            "x".repeat(10 << 20)
        );
        let message = Scene::from_toml(&text, "huge.toml")
            .unwrap_err()
            .to_string();
        assert!(message.len() < 2000, "{} bytes", message.len());
        assert!(
            message.contains("huge.toml") && message.contains("left out"),
            "{message}"
        );
    }

    #[test]
    fn absurd_ramp_steps_are_counted_without_building_the_levels() {
        let tiny = ramp(1.8, 1.9, 1e-300);
        assert_eq!(tiny.level_count(), u64::MAX);
        // Never more than the bound is built, should one reach here unvalidated.
        assert_eq!(tiny.levels().len() as u64, MAX_RAMP_LEVELS);
        assert_eq!(ramp(1.8, 1.9, 1e-9).level_count(), 100_000_001);
    }
}
