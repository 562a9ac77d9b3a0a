//! Scene defaults, in one place: the key table that generates `docs/scene.md` and the
//! resolver both read [`DEFAULTS`], so a default is written once. A test sets every key
//! to its documented default and checks that the resolved scene does not change.

use std::fmt;

/// The value a scene key takes when the file leaves it out.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Defaults {
    /// g, m/s².
    pub gravity: f64,
    /// σ, m.
    pub diameter: f64,
    /// ρ_s, kg/m³.
    pub density: f64,
    /// Truncation of a Gaussian size law, in widths of the Gaussian.
    pub size_truncate: f64,
    pub gap_diameters: f64,
    pub side: &'static str,
    pub aspect: f64,
    /// ν, Hz.
    pub frequency: f64,
    /// φ, rad.
    pub phase: f64,
    /// Pair contact time t_c, s (the steel calibration: a 0.5 ms pair contact).
    pub contact_time: f64,
    /// γ_n, 1/s (the steel calibration).
    pub damping: f64,
    pub tangential: &'static str,
    pub friction: f64,
    /// The tangential spring's k_t over the normal tangent stiffness dF_n/dδ: 2/7, which
    /// gives a linear contact between solid spheres equal normal and tangential
    /// frequencies (k_t (1 + m R²/I)/m_eff = k_n/m_eff).
    pub tangential_stiffness: f64,
    pub no_attraction: bool,
    pub normal: &'static str,
    pub rolling: &'static str,
    /// Impact speed of a Hertz law's calibration, m/s (≈ the plate's peak speed Aω at
    /// Γ = 1.85, 60 Hz).
    pub calibration_speed: f64,
    /// Restitution of a Hertz law at the calibration speed (with the 0.5 ms contact
    /// time: the "soft Hertz" calibration).
    pub hertz_restitution: f64,
    pub steps_per_contact: f64,
    pub skin_diameters: f64,
    pub max_overlap_diameters: f64,
    pub initial_kind: &'static str,
    pub seed: i64,
    /// m/s.
    pub velocity_rms: f64,
    pub jitter_diameters: f64,
    pub protocol_kind: &'static str,
    pub gamma_step: f64,
    /// s.
    pub settle_min: f64,
    /// s.
    pub settle_max: f64,
    /// s.
    pub measure: f64,
    pub steady_window_periods: i64,
    pub steady_tolerance: f64,
    pub precision: &'static str,
    pub frame_every_periods: i64,
    pub plate_samples_per_period: i64,
    /// s.
    pub checkpoint_every: f64,
}

/// The defaults of every scene key that has a fixed one.
pub const DEFAULTS: Defaults = Defaults {
    gravity: 9.81,
    diameter: 1.5875e-3,
    density: 7900.0,
    size_truncate: 2.0,
    gap_diameters: 1.75,
    side: "periodic",
    aspect: 1.0,
    frequency: 60.0,
    phase: 0.0,
    contact_time: 5e-4,
    damping: 200.0,
    tangential: "coulomb_viscous",
    friction: 0.5,
    tangential_stiffness: 2.0 / 7.0,
    no_attraction: false,
    normal: "linear",
    rolling: "none",
    calibration_speed: 0.05,
    hertz_restitution: 0.95,
    steps_per_contact: 50.0,
    skin_diameters: 0.2,
    max_overlap_diameters: 0.1,
    initial_kind: "random",
    seed: 1,
    velocity_rms: 0.02,
    jitter_diameters: 0.02,
    protocol_kind: "fixed",
    gamma_step: 0.025,
    settle_min: 1.0,
    settle_max: 10.0,
    measure: 2.0,
    steady_window_periods: 25,
    steady_tolerance: 2.0,
    precision: "f32",
    frame_every_periods: 1,
    plate_samples_per_period: 20,
    checkpoint_every: 5.0,
};

/// One documented scene key (a row of `docs/scene.md`). The contact parts declare
/// their own rows (`contact/keys.rs` assembles them), `scene/keys.rs` the others.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyDoc {
    /// Dotted path, e.g. `container.gap_diameters`.
    pub key: &'static str,
    pub unit: &'static str,
    pub default: DocDefault,
    pub allowed: std::borrow::Cow<'static, str>,
    pub meaning: std::borrow::Cow<'static, str>,
}

/// A [`KeyDoc`] from its five cells (literals).
macro_rules! key {
    ($k:expr, $u:expr, $d:expr, $a:expr, $m:expr) => {
        $crate::defaults::KeyDoc {
            key: $k,
            unit: $u,
            default: $d,
            allowed: std::borrow::Cow::Borrowed($a),
            meaning: std::borrow::Cow::Borrowed($m),
        }
    };
}
pub(crate) use key;

/// A key's default as the reference documents it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DocDefault {
    Number(f64),
    Integer(i64),
    /// One of the key's string choices.
    Choice(&'static str),
    Flag(bool),
    /// No fixed value: "required", "pair k_n", "from contact_time", …
    Text(&'static str),
    /// None for a linear law, this value for a Hertz law.
    ForHertz(f64),
}

impl DocDefault {
    /// The default as a TOML value, for keys that have a fixed one.
    pub fn toml_value(&self) -> Option<String> {
        match *self {
            DocDefault::Number(x) => Some(format!("{x:?}")),
            DocDefault::Integer(x) => Some(x.to_string()),
            DocDefault::Choice(s) => Some(format!("\"{s}\"")),
            DocDefault::Flag(b) => Some(b.to_string()),
            DocDefault::Text(_) | DocDefault::ForHertz(_) => None,
        }
    }
}

impl fmt::Display for DocDefault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            // Small values in scientific notation (5e-4 rather than 0.0005).
            DocDefault::Number(x) if x != 0.0 && x.abs() < 1e-2 => write!(f, "{x:e}"),
            DocDefault::Number(x) => write!(f, "{x}"),
            DocDefault::Integer(x) => write!(f, "{x}"),
            DocDefault::Choice(s) => write!(f, "\"{s}\""),
            DocDefault::Flag(b) => write!(f, "{b}"),
            DocDefault::Text(s) => f.write_str(s),
            DocDefault::ForHertz(x) => write!(f, "— (hertz: {x})"),
        }
    }
}
