//! Scene files: parse a TOML scene, validate every value, and resolve it once into a
//! [`Scene`] holding every derived constant the engine and the archive need.
//!
//! Units are SI unless a key's name says otherwise (`gap_diameters`,
//! `steps_per_contact`, `skin_diameters`, …). Unknown keys are errors (typos).
//! Every key is listed in [`KEYS`], from which `docs/scene.md` is generated.
//!
//! One file per table resolves it (`particles` with its `sizes` sub-table, `container`,
//! `drive`, `contact`, `walls`, `integration`, `initial`, `protocol`, `output`), in the
//! order of
//! `resolve`, which is the order problems are reported in; `raw` is the file layout,
//! `keys` the key table, `problems` the error values, `law` and `spring_dashpot` the
//! resolved contact law and its formulas.

mod contact;
mod container;
mod drive;
mod initial;
mod integration;
mod keys;
mod output;
mod particles;
mod protocol;
mod raw;
mod sizes;
mod walls;

pub use crate::contact::linear::{
    damping_for_restitution, spring_dashpot, stiffness_for_contact_time,
};
pub use crate::contact::raw::{RawContact, RawWallContact};
pub use crate::contact::{ContactLaw, Damping, Elastic, Rolling, Tangential};
pub use crate::defaults::{DEFAULTS, DocDefault, KeyDoc};
pub(crate) use crate::problems::Check;
use crate::problems::shown;
pub use crate::problems::{Problem, SceneError};
pub use container::{Boundary, max_packing_fraction};
pub use drive::amplitude as drive_amplitude;
pub use initial::{Initial, InitialKind};
pub use keys::{KEYS, reference_markdown};
pub use output::{Output, Precision};
pub use protocol::{MAX_RAMP_LEVELS, Protocol, Steady};
pub use raw::{
    RawContainer, RawDrive, RawInitial, RawIntegration, RawOutput, RawParticles, RawProtocol,
    RawScene, RawSizes,
};
use serde::{Deserialize, Serialize};
pub use sizes::{SIZES_STREAM, Sizes};
use std::f64::consts::PI;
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

/// A validated scene with every derived constant. Serialized (JSON) into each run's
/// archive, so a file tells what was simulated without this code.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub count: usize,
    /// σ, m: the number-mean diameter (every sphere's when monodisperse).
    pub diameter: f64,
    /// The resolved size law (serialized with the scene; `Sizes::Mono` when the table is
    /// absent, and then left out of the JSON, so a monodisperse scene's JSON is what it
    /// was before size laws existed).
    #[serde(default, skip_serializing_if = "Sizes::is_mono")]
    pub sizes: Sizes,
    /// Per-particle diameters d_i by particle id, m; empty for a monodisperse scene.
    /// Not serialized: the archive's geometry record carries them, and resume refills this.
    #[serde(skip)]
    pub diameters: Vec<f64>,
    /// Material density, kg/m³.
    pub material_density: f64,
    /// m = ρ_s π σ³/6, kg (the reference mass; sphere i has ρ_s π d_i³/6).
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
        drive::amplitude(gamma, self.gravity, self.omega)
    }

    /// Drive period, s.
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }

    /// Integration steps per drive period.
    pub fn steps_per_period(&self) -> f64 {
        self.period() / self.dt
    }

    /// The largest diameter (σ when monodisperse), m.
    pub fn max_diameter(&self) -> f64 {
        self.diameters
            .iter()
            .copied()
            .reduce(f64::max)
            .unwrap_or(self.diameter)
    }

    /// The smallest diameter (σ when monodisperse), m.
    pub fn min_diameter(&self) -> f64 {
        self.diameters
            .iter()
            .copied()
            .reduce(f64::min)
            .unwrap_or(self.diameter)
    }

    /// Whether the scene is polydisperse (diameters non-empty).
    pub fn polydisperse(&self) -> bool {
        !self.diameters.is_empty()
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
        self.check_resolved_geometry()?;
        self.check_resolved_sizes()?;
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

    /// The geometry of a resolved scene within the bounds a scene file's validation
    /// puts on it (`particles`, `container`, `integration`), each as the resolved
    /// value in metres: a box 1e300 m wide, or one narrower than the neighbour search
    /// needs, would otherwise be found out only when the engine fails on it, and be
    /// blamed on the time step.
    fn check_resolved_geometry(&self) -> Result<(), String> {
        let sigma = self.diameter;
        let within = |key: &str, v: f64, ok: bool, allowed: String| {
            if ok {
                Ok(())
            } else {
                Err(format!("{key} = {v:e} is out of range: must be {allowed}"))
            }
        };
        within(
            "diameter",
            sigma,
            (1e-9..=1.0).contains(&sigma),
            "within 1e-9 … 1 m (particles.diameter)".into(),
        )?;
        within(
            "material_density",
            self.material_density,
            (1e-3..=1e5).contains(&self.material_density),
            "within 1e-3 … 1e5 kg/m³ (particles.density)".into(),
        )?;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
        let mass = self.material_density * PI / 6.0 * sigma.powi(3);
        within(
            "mass",
            self.mass,
            close(self.mass, mass),
            format!("ρ_s π σ³/6 = {mass:e} kg, from diameter and material_density"),
        )?;
        let inertia = mass * sigma * sigma / 10.0;
        within(
            "inertia",
            self.inertia,
            close(self.inertia, inertia),
            format!("m σ²/10 = {inertia:e} kg m², from the mass and diameter"),
        )?;
        // Each bound computed as the validation computes it (10 σ, not h/σ ≤ 10), so a
        // scene on a bound stays on it.
        within(
            "gap",
            self.gap,
            self.gap > sigma && self.gap <= 10.0 * sigma,
            format!(
                "1 < h/σ ≤ 10 (container.gap_diameters), i.e. {sigma:e} < h ≤ {:e} m",
                10.0 * sigma
            ),
        )?;
        within(
            "skin",
            self.skin,
            self.skin > 0.0 && self.skin <= 2.0 * sigma,
            format!(
                "0 < skin ≤ 2 σ = {:e} m (integration.skin_diameters)",
                2.0 * sigma
            ),
        )?;
        within(
            "max_overlap",
            self.max_overlap,
            self.max_overlap > 0.0 && self.max_overlap <= 0.5 * sigma,
            format!(
                "0 < max_overlap ≤ σ/2 = {:e} m (integration.max_overlap_diameters)",
                0.5 * sigma
            ),
        )?;
        let most = container::MAX_BOX_DIAMETERS;
        let widest = most * sigma;
        match self.boundary {
            Boundary::Periodic { lx, ly } => {
                let narrowest = 2.0 * (sigma + self.skin);
                for (key, v) in [("boundary.Periodic.lx", lx), ("boundary.Periodic.ly", ly)] {
                    within(
                        key,
                        v,
                        v >= narrowest && v / sigma <= most,
                        format!(
                            "from 2(σ + skin) = {narrowest:e} m, so minimum-image distances are unique, to {most:e} σ = {widest:e} m"
                        ),
                    )?;
                }
            }
            Boundary::Circular { diameter } => within(
                "boundary.Circular.diameter",
                diameter,
                diameter / sigma <= most,
                format!("at most {most:e} σ = {widest:e} m"),
            )?,
        }
        Ok(())
    }

    /// The size law of a resolved scene within a scene file's bounds, and the diameters,
    /// when present (resume refills them from the archive), consistent with it: one per
    /// particle, each within the diameter bounds and below the gap, their mean σ.
    fn check_resolved_sizes(&self) -> Result<(), String> {
        let bad = |what: String| Err(format!("its size law {:?} {what}", self.sizes));
        match self.sizes {
            Sizes::Mono => {
                if !self.diameters.is_empty() {
                    return Err(format!(
                        "it is monodisperse but carries {} diameters",
                        self.diameters.len()
                    ));
                }
                return Ok(());
            }
            Sizes::Uniform { spread } | Sizes::Gaussian { spread, .. }
                if !(spread > 0.0 && spread <= sizes::MAX_SPREAD) =>
            {
                return bad(format!(
                    "has spread = {spread}, not within 0 < spread ≤ 0.2"
                ));
            }
            Sizes::Gaussian { truncate, .. }
                if !(sizes::TRUNCATE_RANGE.0..=sizes::TRUNCATE_RANGE.1).contains(&truncate) =>
            {
                return bad(format!("has truncate = {truncate}, not within 0.5 … 4"));
            }
            Sizes::Bidisperse {
                diameters: [a, b],
                fraction,
            } if !((sizes::DIAMETER_BOUNDS.0..=sizes::DIAMETER_BOUNDS.1).contains(&a)
                && (sizes::DIAMETER_BOUNDS.0..=sizes::DIAMETER_BOUNDS.1).contains(&b)
                && b / a > 1.0
                && b / a <= sizes::MAX_BIDISPERSE_RATIO
                && fraction > 0.0
                && fraction < 1.0) =>
            {
                return bad("is outside a scene file's bounds (diameters within 1e-9 … 1 m, 1 < ratio ≤ 2, 0 < fraction < 1)".into());
            }
            _ => {}
        }
        if self.diameters.is_empty() {
            return Ok(());
        }
        if self.diameters.len() != self.count {
            return Err(format!(
                "it carries {} diameters for N = {} particles",
                self.diameters.len(),
                self.count
            ));
        }
        let (lo, hi, mean, _) = sizes::stats(&self.diameters).expect("non-empty");
        if !(lo >= sizes::DIAMETER_BOUNDS.0 && hi <= sizes::DIAMETER_BOUNDS.1) {
            return Err(format!(
                "its diameters span {lo:e} … {hi:e} m, not within 1e-9 … 1 m"
            ));
        }
        if hi >= self.gap {
            return Err(format!(
                "its largest diameter {hi:e} m does not fit the gap h = {:e} m",
                self.gap
            ));
        }
        if (mean - self.diameter).abs() > 1e-9 * self.diameter {
            return Err(format!(
                "its diameters' mean {mean:e} m is not σ = {:e} m",
                self.diameter
            ));
        }
        if let Sizes::Bidisperse {
            diameters: [a, b], ..
        } = self.sizes
            && self.diameters.iter().any(|&d| d != a && d != b)
        {
            return Err(format!(
                "is bidisperse [{a:e}, {b:e}] m but carries other diameters"
            ));
        }
        Ok(())
    }

    /// Whether particles carry spins (some contact has a tangential force).
    pub fn has_spins(&self) -> bool {
        self.tangential.spins()
    }

    /// Whether the contact law keeps per-contact history (the tangential spring).
    pub fn has_history(&self) -> bool {
        self.tangential.history()
    }

    /// Reads, validates and resolves a scene file.
    pub fn from_file(path: &Path) -> Result<(Scene, String), SceneError> {
        let name = path.display().to_string();
        let text = vlayer_cli::read_text(path).map_err(|source| SceneError::Io {
            path: name.clone(),
            source,
        })?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let scene = Scene::from_toml_in(&text, &name, dir)?;
        Ok((scene, text))
    }

    /// Validates and resolves a scene from TOML text; `name` labels errors and is taken
    /// for the scene file's path: a list of diameters (`particles.sizes.file`) is read
    /// relative to its directory (the working directory when `name` has none).
    pub fn from_toml(text: &str, name: &str) -> Result<Scene, SceneError> {
        Scene::from_toml_in(
            text,
            name,
            Path::new(name).parent().unwrap_or(Path::new("")),
        )
    }

    /// [`Scene::from_toml`] with the directory files named by the scene are read from.
    pub fn from_toml_in(text: &str, name: &str, dir: &Path) -> Result<Scene, SceneError> {
        let raw: RawScene = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: name.to_string(),
            message: raw::truncate_long_lines(&parse_message(text, &e)),
        })?;
        Scene::from_raw_in(&raw, name, dir)
    }

    /// Validates and resolves an already-parsed scene; `name` labels errors and is taken
    /// for the scene file's path, as in [`Scene::from_toml`].
    pub fn from_raw(raw: &RawScene, name: &str) -> Result<Scene, SceneError> {
        Scene::from_raw_in(raw, name, Path::new(name).parent().unwrap_or(Path::new("")))
    }

    /// [`Scene::from_raw`] with the directory files named by the scene are read from.
    pub fn from_raw_in(raw: &RawScene, name: &str, dir: &Path) -> Result<Scene, SceneError> {
        resolve(raw, dir).map_err(|problems| SceneError::Invalid {
            path: name.to_string(),
            problems,
        })
    }
}

/// Resolves every table, in the order problems are reported, then checks the counts that
/// depend on several tables. `dir` is the scene file's directory.
fn resolve(raw: &RawScene, dir: &Path) -> Result<Scene, Vec<Problem>> {
    let mut c = Check {
        problems: Vec::new(),
    };
    let gravity = c.num("gravity", raw.gravity, D.gravity, |x| x >= 0.0, "≥ 0 m/s²");
    // The diameters are drawn from initial.seed; a bad seed is reported by [initial], and
    // the draws then use the default one.
    let seed = raw.initial.seed.filter(|s| *s >= 0).unwrap_or(D.seed) as u64;
    let particles = particles::resolve(&mut c, &raw.particles, seed, dir);
    let diameter = particles.diameter;
    let (skin, max_overlap) = integration::lengths(&mut c, &raw.integration, diameter);
    let container = container::resolve(&mut c, &raw.container, &particles, skin);
    largest_sphere_fits(&mut c, &particles, &container, skin);
    let (frequency, phase, omega) = drive::resolve(&mut c, &raw.drive);
    let contacts = contact::resolve(
        &mut c,
        &raw.contact,
        particles.mass,
        diameter,
        container.boundary,
    );
    let (dt, steps_per_contact) = integration::time_step(
        &mut c,
        &raw.integration,
        &contacts.pair,
        &contacts.plates,
        contacts.side_wall.as_ref(),
        &particles.diameters,
        diameter,
    );
    let initial = initial::resolve(&mut c, &raw.initial, diameter, container.packing_fraction);
    let (protocol, steady) = protocol::resolve(&mut c, &raw.protocol);
    let output = output::resolve(&mut c, &raw.output, phase);

    if gravity == 0.0 && protocol.max_gamma() > 0.0 {
        c.fail(
            "gravity",
            0,
            "> 0 m/s² when the protocol commands Γ > 0: the drive amplitude A = Γg/ω² would be 0 (give gravity, or Γ = 0 for an undriven layer)",
        );
    }
    // Every stage lasts at least one drive period: a shorter one (protocol.duration =
    // 5e-324) ends before its first step or frame, and the run would say "finished".
    if frequency.is_finite() && frequency > 0.0 {
        let period = 1.0 / frequency;
        let stages: Vec<(&str, f64)> = match protocol {
            Protocol::Fixed { duration, .. } => vec![("protocol.duration", duration)],
            Protocol::Step {
                duration,
                duration_after,
                ..
            } => vec![
                ("protocol.duration", duration),
                ("protocol.duration_after", duration_after),
            ],
            Protocol::Ramp {
                measure,
                measure_last,
                ..
            } => {
                let mut stages = vec![("protocol.measure", measure)];
                stages.extend(measure_last.map(|last| ("protocol.measure_last", last)));
                stages
            }
        };
        for (key, seconds) in stages {
            if seconds.is_finite() && seconds > 0.0 && seconds < period {
                c.fail(
                    key,
                    format!("{seconds:e} s"),
                    format!(
                        "at least one drive period, {period:.4e} s at drive.frequency = {frequency} Hz: a shorter stage ends before its first frame"
                    ),
                );
            }
        }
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
        count: particles.count,
        diameter,
        sizes: particles.sizes,
        diameters: particles.diameters,
        material_density: particles.material_density,
        mass: particles.mass,
        inertia: particles.inertia,
        gap: container.gap,
        boundary: container.boundary,
        plate_area: container.plate_area,
        n_max: container.n_max,
        packing_fraction: container.packing_fraction,
        gravity,
        frequency,
        omega,
        phase,
        pair: contacts.pair,
        plates: contacts.plates,
        side_wall: contacts.side_wall,
        tangential: contacts.tangential,
        no_attraction: contacts.no_attraction,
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

/// The largest sphere of a polydisperse layer fits between the plates, and a periodic
/// box (or circular cell) holds it with the Verlet skin, as σ must for equal spheres:
/// each problem names the sizes key that set the largest diameter, and both values.
fn largest_sphere_fits(
    c: &mut Check,
    particles: &particles::Particles,
    container: &container::Container,
    skin: f64,
) {
    let Some(largest) = particles.diameters.iter().copied().reduce(f64::max) else {
        return;
    };
    let key = sizes::key_of(&particles.sizes);
    let value = format!("largest diameter {} m", shown(largest));
    if container.gap.is_finite() && largest >= container.gap {
        c.fail(
            key,
            &value,
            format!(
                "< the plate gap h = {:.6e} m (container.gap_diameters × σ, σ = {:.6e} m the mean diameter)",
                container.gap, particles.diameter
            ),
        );
    }
    match container.boundary {
        Boundary::Periodic { lx, ly } => {
            let narrowest = 2.0 * (largest + skin);
            let side = lx.min(ly);
            if side.is_finite() && side < narrowest {
                c.fail(
                    key,
                    &value,
                    format!(
                        "a periodic box side of at least 2(largest diameter + skin) = {narrowest:.6e} m, so minimum-image distances are unique; the box's shorter side is {side:.6e} m (raise N or lower packing_fraction)"
                    ),
                );
            }
        }
        Boundary::Circular { diameter } => {
            if diameter.is_finite() && diameter <= largest {
                c.fail(
                    key,
                    &value,
                    format!("< the circular cell diameter {diameter:.6e} m"),
                );
            }
        }
    }
}

/// toml's message for a scene that does not parse, with its "unknown field `x`, expected
/// one of …" (a list of dozens, cut by the line limit before the likely answer) replaced
/// by the dotted key and the nearest scene key, as `--set` says it.
fn parse_message(text: &str, e: &toml::de::Error) -> String {
    let full = e.to_string();
    if !e.message().starts_with("unknown field") {
        return full;
    }
    let Some(key) = text
        .parse::<toml::Table>()
        .ok()
        .and_then(|t| unknown_key(&t, ""))
    else {
        return full;
    };
    let hint = crate::overrides::nearest_key(&key)
        .map(|s| format!("; did you mean `{s}`?"))
        .unwrap_or_default();
    let mine = format!("`{key}` is not a scene key (`simulate scene-doc` lists them){hint}");
    full.replace(e.message(), &mine)
}

/// The first key of `table` (whose own dotted path is `prefix`) that is neither a scene
/// key nor a table of them, as a dotted path.
fn unknown_key(table: &toml::Table, prefix: &str) -> Option<String> {
    table.iter().find_map(|(k, v)| {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        if KEYS.iter().any(|d| d.key == path) {
            return None;
        }
        let holds_keys = KEYS.iter().any(|d| {
            d.key
                .strip_prefix(path.as_str())
                .is_some_and(|r| r.starts_with('.'))
        });
        match v {
            toml::Value::Table(t) if holds_keys => unknown_key(t, &path),
            _ if holds_keys => None,
            _ => Some(path),
        }
    })
}
