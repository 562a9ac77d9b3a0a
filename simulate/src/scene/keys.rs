//! The key table: every key a scene file may contain, with its unit, default, allowed
//! range and meaning, and the Markdown reference (`docs/scene.md`) generated from it.

use super::D;
use super::DocDefault;
use crate::defaults::{KeyDoc, key};
use DocDefault::{Choice, Integer, Number, Text};
use std::sync::LazyLock;

/// The keys before the `[contact]` table's.
const BEFORE_CONTACT: &[KeyDoc] = &[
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
        "1e-9 … 1; not with sizes law bidisperse or list",
        "sphere diameter σ; with a size law, the number-mean diameter"
    ),
    key!(
        "particles.density",
        "kg/m³",
        Number(D.density),
        "1e-3 … 1e5",
        "material density; m = ρ_s π σ³/6 (sphere i: ρ_s π d_i³/6)"
    ),
    key!(
        "particles.sizes.law",
        "",
        Text("— (equal spheres)"),
        "\"uniform\", \"gaussian\", \"bidisperse\", \"list\"",
        "size distribution (see Size distributions below); leave [particles.sizes] out for equal spheres"
    ),
    key!(
        "particles.sizes.spread",
        "",
        Text("required (uniform, gaussian)"),
        "0 < s ≤ 0.2",
        "relative standard deviation s = std/mean of the diameters"
    ),
    key!(
        "particles.sizes.truncate",
        "",
        Text("2 (gaussian)"),
        "0.5 … 4; 1 − truncate·width > 0.3",
        "a Gaussian law is cut at this many of its widths (draws outside are redrawn)"
    ),
    key!(
        "particles.sizes.diameters",
        "m",
        Text("required (bidisperse)"),
        "[d_small, d_large], each 1e-9 … 1, 1 < d_large/d_small ≤ 2",
        "the two diameters of a bidisperse layer"
    ),
    key!(
        "particles.sizes.fraction",
        "",
        Text("required (bidisperse)"),
        "0 < f < 1, at least one sphere of each diameter",
        "number fraction of d_small: round(f N) spheres, picked by a seeded shuffle"
    ),
    key!(
        "particles.sizes.file",
        "",
        Text("required (list)"),
        "one diameter per particle, each 1e-9 … 1 m",
        "text file of diameters in m, one a line (blank lines and # comments allowed), relative to the scene file's directory"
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
        "0 < ρ ≤ ρ_max(h); box side or cell ≤ 1e6 σ",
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
];

/// The keys after the `[contact]` table's.
const AFTER_CONTACT: &[KeyDoc] = &[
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
        "≥ one drive period",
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
        "≥ one drive period",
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
        "≥ one drive period",
        "measurement window at each ramp level once steady"
    ),
    key!(
        "protocol.measure_last",
        "s",
        Text("= measure"),
        "≥ one drive period",
        "measurement window of the ramp's last level (`simulate resume --remeasure` sets it)"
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

/// Every key a scene file may contain: the contact keys, which the contact parts
/// declare (`contact/keys.rs` assembles them), between the others. `docs/scene.md` is
/// generated from this table (`simulate scene-doc`) and a test keeps both in step with
/// the parser.
pub static KEYS: LazyLock<Vec<KeyDoc>> = LazyLock::new(|| {
    let mut keys = BEFORE_CONTACT.to_vec();
    keys.extend(crate::contact::keys::docs());
    keys.extend_from_slice(AFTER_CONTACT);
    keys
});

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
    for k in KEYS.iter() {
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            k.key,
            cell(k.unit.to_string()),
            cell(k.default.to_string()),
            cell(k.allowed.to_string()),
            cell(k.meaning.to_string())
        ));
    }
    s.push_str(SIZES_PROSE);
    s
}

/// The `docs/scene.md` section on size distributions, after the key table.
const SIZES_PROSE: &str = "
## Size distributions

Without a `[particles.sizes]` table every sphere has the diameter σ =
`particles.diameter`. With one, each sphere gets its own diameter d_i, drawn once when
the scene is resolved:

- `law = \"uniform\"`: d_i uniform on σ(1 ± √3 s), s = `spread`.
- `law = \"gaussian\"`: a Gaussian cut at `truncate` of its widths (a draw outside is
  redrawn). Its width w is chosen so that the diameters, after the cut, have the relative
  standard deviation s: w = s/c(t), where c(t) is the standard deviation of a unit
  Gaussian cut at ±t (c(2) ≈ 0.880). The smallest possible diameter, σ(1 − t w), must
  exceed 0.3 σ.
- `law = \"bidisperse\"`: round(f N) spheres of `diameters[0]` and the others of
  `diameters[1]`; which spheres get which is a shuffle seeded from `initial.seed`.
- `law = \"list\"`: the diameters read from `file`, one per particle, in particle order.

σ is always the number-mean diameter. For `uniform` and `gaussian` it is
`particles.diameter`, and the drawn diameters are shifted and scaled so that their mean is
σ and their standard deviation (over the N diameters) s σ, both exactly up to rounding.
For `bidisperse` and `list`, σ is the mean of the diameters, so `particles.diameter` may
not be given. Everything written in diameters (`container.gap_diameters`, the skin, the
overlap limit, the jitter), the packing fraction ρ = N/N_max with N_max = A_p/((√3/2)σ²),
the reduced units and the reference mass m = ρ_s π σ³/6 that calibrates the contact law
use this σ. Each sphere's mass follows its diameter at the fixed material density,
m_i = ρ_s π d_i³/6.

The draws use their own random stream of `initial.seed` (not the one that places the
spheres, so the start of an equal-sphere scene does not change), and only arithmetic
that gives the same bits on every machine: the same scene and seed give the same
diameters everywhere. The largest diameter must be smaller than the plate gap, and
every diameter within 1e-9 … 1 m.
";
