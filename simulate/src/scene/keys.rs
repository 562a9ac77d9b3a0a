//! The key table: every key a scene file may contain, with its unit, default, allowed
//! range and meaning, and the Markdown reference (`docs/scene.md`) generated from it.

use super::D;
use super::DocDefault;
use DocDefault::{Choice, Flag, ForHertz, Integer, Number, Text};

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

/// The scene-file reference, as Markdown (`docs/scene.md`).
pub fn reference_markdown() -> String {
    let mut s = String::from(
        "# Scene file reference\n\n\
         Generated by `simulate scene-doc` from the table in `simulate/src/scene/keys.rs`;\n\
         a test fails when this file and the code disagree. Units are SI unless the key\n\
         says otherwise. Unknown keys are errors. Keys marked \"give this or …\" are\n\
         alternatives: setting both is an error.\n\n\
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
