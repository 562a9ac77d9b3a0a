//! The `[particles.sizes]` sub-table: a per-particle size distribution (uniform,
//! truncated Gaussian, bidisperse, or a list read from a file), drawn once when the scene
//! resolves. Absent, the layer is monodisperse and nothing here runs.
//!
//! The reference diameter σ is the number-mean diameter. For `uniform` and `gaussian`
//! it is `particles.diameter`, and the drawn diameters are shifted and scaled so that
//! their mean is σ and their relative standard deviation (over the N diameters, divided
//! by N) is `spread`, both up to rounding. For `bidisperse` and `list` it is the mean of
//! the diameters, and `particles.diameter` may not be given.
//!
//! The draws use a ChaCha8 stream of their own (stream 1 of `initial.seed`), so the
//! initial condition's generator (stream 0) is not consumed and a monodisperse scene's
//! start is unchanged. Only integer operations, IEEE basic arithmetic and square roots
//! enter a draw (the Gaussian's acceptance test uses [`exp_neg`], not the platform's
//! `exp`), so the same scene and seed give the same diameters on every machine.

use super::raw::RawSizes;
use super::{Check, D};
use crate::problems::shown;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Smallest and largest diameter a sphere may have, m (the `particles.diameter` bounds).
pub const DIAMETER_BOUNDS: (f64, f64) = (1e-9, 1.0);

/// Largest `spread` (relative standard deviation) of a uniform or Gaussian law.
pub const MAX_SPREAD: f64 = 0.2;

/// Range of a Gaussian law's `truncate`, in widths of the Gaussian.
pub const TRUNCATE_RANGE: (f64, f64) = (0.5, 4.0);

/// Smallest diameter a Gaussian law may reach, over σ: σ(1 − truncate·width) must exceed
/// this, so no sphere is tiny next to the others.
pub const MIN_GAUSSIAN_DIAMETER: f64 = 0.3;

/// Largest ratio d_large/d_small of a bidisperse law.
pub const MAX_BIDISPERSE_RATIO: f64 = 2.0;

/// The ChaCha8 stream of `initial.seed` the diameters are drawn from (the initial
/// condition uses stream 0).
pub const SIZES_STREAM: u64 = 1;

/// Most problems one list file reports line by line (the rest are counted).
const MAX_LINE_PROBLEMS: usize = 5;

/// The resolved size law (the `[particles.sizes]` table).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub enum Sizes {
    /// Every sphere has diameter σ (no `[particles.sizes]` table).
    #[default]
    Mono,
    /// Uniform on σ(1 ± √3 spread) before the mean and spread are made exact.
    Uniform { spread: f64 },
    /// A Gaussian truncated at `truncate` of its widths (draws outside are redrawn),
    /// its width chosen so the diameters' relative standard deviation is `spread`.
    Gaussian { spread: f64, truncate: f64 },
    /// round(fraction N) spheres of `diameters[0]`, the others of `diameters[1]`, m.
    Bidisperse { diameters: [f64; 2], fraction: f64 },
    /// One diameter per particle from a file (path as the scene gives it, relative to the
    /// scene file's directory).
    List { file: String },
}

impl Sizes {
    /// Whether this is the monodisperse law (it is then left out of the scene JSON).
    pub fn is_mono(&self) -> bool {
        matches!(self, Sizes::Mono)
    }

    /// The `particles.sizes.law` name.
    pub fn law(&self) -> &'static str {
        match self {
            Sizes::Mono => "mono",
            Sizes::Uniform { .. } => "uniform",
            Sizes::Gaussian { .. } => "gaussian",
            Sizes::Bidisperse { .. } => "bidisperse",
            Sizes::List { .. } => "list",
        }
    }

    /// One line for `simulate check`: the law and the range of `diameters` (σ = `sigma`,
    /// m, the number mean), e.g. "gaussian, spread 1 % (truncated at 2 widths): d = 1.52
    /// … 1.65 mm, mean σ = 1.5875 mm, measured spread 1 %".
    pub fn describe(&self, diameters: &[f64], sigma: f64) -> String {
        let d = |x: f64| length(x, sigma);
        let law = match self {
            Sizes::Mono => return format!("monodisperse: d = σ = {}", d(sigma)),
            Sizes::Uniform { spread } => format!("uniform, spread {} %", pct(*spread)),
            Sizes::Gaussian { spread, truncate } => format!(
                "gaussian, spread {} % (truncated at {truncate} widths)",
                pct(*spread)
            ),
            Sizes::Bidisperse {
                diameters: [small, large],
                fraction,
            } => {
                let n_small = diameters.iter().filter(|&&x| x == *small).count();
                return format!(
                    "bidisperse: {n_small} of d = {} and {} of d = {} (fraction {fraction} of the first, ratio {:.4}), mean σ = {}",
                    d(*small),
                    diameters.len() - n_small,
                    d(*large),
                    large / small,
                    d(sigma)
                );
            }
            Sizes::List { file } => format!("list from {file}, {} diameters", diameters.len()),
        };
        let Some((lo, hi, _, rel_std)) = stats(diameters) else {
            return format!("{law}: diameters not drawn, mean σ = {}", d(sigma));
        };
        format!(
            "{law}: d = {} … {}, mean σ = {}, measured spread {} %",
            d(lo),
            d(hi),
            d(sigma),
            pct(rel_std)
        )
    }
}

/// A fraction as a percentage, to 4 significant digits.
fn pct(x: f64) -> String {
    format!("{}", sig4(100.0 * x))
}

/// `x` rounded to 4 significant digits, shortest form.
fn sig4(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32;
    let scale = 10f64.powi(3 - e);
    (x * scale).round() / scale
}

/// A length of the order of `sigma` in mm, µm or nm (chosen from σ), 4 significant digits.
fn length(x: f64, sigma: f64) -> String {
    let (factor, unit) = if sigma >= 1e-3 {
        (1e3, "mm")
    } else if sigma >= 1e-6 {
        (1e6, "µm")
    } else {
        (1e9, "nm")
    };
    format!("{} {unit}", sig4(x * factor))
}

/// Smallest, largest, mean and relative standard deviation (over N) of `d`; None when
/// empty.
pub fn stats(d: &[f64]) -> Option<(f64, f64, f64, f64)> {
    if d.is_empty() {
        return None;
    }
    let (mean, std) = mean_std(d);
    let lo = d.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = d.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some((lo, hi, mean, std / mean))
}

/// Mean and standard deviation (over N, not N − 1) of `d`, summed in order.
fn mean_std(d: &[f64]) -> (f64, f64) {
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// e^(−y) for 0 ≤ y ≤ 8 from IEEE basic operations only (the same bits on every
/// machine): the Taylor series at y/2⁷ ≤ 1/16, squared seven times. Relative error
/// below 1e-13, far below what an acceptance test needs.
pub fn exp_neg(y: f64) -> f64 {
    debug_assert!((0.0..=8.0).contains(&y), "{y}");
    let z = y / 128.0;
    let mut term = 1.0;
    let mut sum = 1.0;
    for k in 1..=14 {
        term *= -z / k as f64;
        sum += term;
    }
    for _ in 0..7 {
        sum *= sum;
    }
    sum
}

/// Standard deviation, over its own width, of a unit Gaussian truncated at ±t:
/// √(1 − 2tφ(t)/(2Φ(t) − 1)). Used only to bound the smallest diameter (never in a
/// draw), from the series of erf, which converges for every t ≤ 4 used here.
pub fn truncated_std(t: f64) -> f64 {
    // erf(x) = 2/√π Σ (−1)ⁿ x^(2n+1)/(n!(2n+1)); 80 terms reach 1e-16 for x ≤ 2√2.
    let x = t / std::f64::consts::SQRT_2;
    let mut term = x;
    let mut sum = x;
    for n in 1..120 {
        term *= -x * x / n as f64;
        sum += term / (2 * n + 1) as f64;
    }
    let erf = 2.0 / std::f64::consts::PI.sqrt() * sum;
    let phi = exp_neg(t * t / 2.0) / (2.0 * std::f64::consts::PI).sqrt();
    (1.0 - 2.0 * t * phi / erf).sqrt()
}

/// The resolved sizes: the law, the per-particle diameters (empty when monodisperse, or
/// when a problem kept them from being drawn), and σ, m.
pub(super) struct Resolved {
    pub(super) sizes: Sizes,
    pub(super) diameters: Vec<f64>,
    pub(super) sigma: f64,
}

/// The key whose value sets the largest diameter of `sizes` (problems about the largest
/// sphere name it).
pub(super) fn key_of(sizes: &Sizes) -> &'static str {
    match sizes {
        Sizes::Mono => "particles.diameter",
        Sizes::Uniform { .. } | Sizes::Gaussian { .. } => "particles.sizes.spread",
        Sizes::Bidisperse { .. } => "particles.sizes.diameters",
        Sizes::List { .. } => "particles.sizes.file",
    }
}

/// Resolves `[particles.sizes]` and σ. `diameter` is `particles.diameter` as written;
/// N = `count` (valid when `count_known`); `seed` is `initial.seed` (its own problems are
/// reported by `[initial]`); `dir` is the scene file's directory (a list file is read
/// relative to it).
pub(super) fn resolve(
    c: &mut Check,
    s: &RawSizes,
    diameter: Option<f64>,
    count: usize,
    count_known: bool,
    seed: u64,
    dir: &Path,
) -> Resolved {
    let given_sigma = |c: &mut Check| {
        c.num(
            "particles.diameter",
            diameter,
            D.diameter,
            |x| (DIAMETER_BOUNDS.0..=DIAMETER_BOUNDS.1).contains(&x),
            "> 0 m, within 1e-9 … 1 m",
        )
    };
    let mono = |sigma| Resolved {
        sizes: Sizes::Mono,
        diameters: Vec::new(),
        sigma,
    };
    let any_key = s.spread.is_some()
        || s.truncate.is_some()
        || s.diameters.is_some()
        || s.fraction.is_some()
        || s.file.is_some();
    let laws = ["uniform", "gaussian", "bidisperse", "list"];
    let law = match &s.law {
        None => {
            if any_key {
                c.fail(
                    "particles.sizes.law",
                    "(missing)",
                    "required when [particles.sizes] has keys: one of \"uniform\", \"gaussian\", \"bidisperse\", \"list\" (leave the table out for equal spheres)",
                );
            }
            return mono(given_sigma(c));
        }
        Some(l) => match laws.iter().find(|a| **a == l.as_str()) {
            Some(a) => *a,
            None => {
                c.choice("particles.sizes.law", &s.law, "uniform", &laws);
                return mono(given_sigma(c));
            }
        },
    };
    // Keys of another law are refused, each saying which keys this law takes.
    let takes: &[&str] = match law {
        "uniform" => &["spread"],
        "gaussian" => &["spread", "truncate"],
        "bidisperse" => &["diameters", "fraction"],
        _ => &["file"],
    };
    let shown_list = |v: &[f64]| {
        format!(
            "[{}]",
            v.iter().map(|x| shown(*x)).collect::<Vec<_>>().join(", ")
        )
    };
    for (key, value) in [
        ("spread", s.spread.map(shown)),
        ("truncate", s.truncate.map(shown)),
        ("diameters", s.diameters.as_deref().map(shown_list)),
        ("fraction", s.fraction.map(shown)),
        ("file", s.file.as_ref().map(|f| format!("\"{f}\""))),
    ] {
        if let Some(v) = value
            && !takes.contains(&key)
        {
            c.fail(
                &format!("particles.sizes.{key}"),
                v,
                format!(
                    "not a key of law = \"{law}\", which takes {}",
                    takes
                        .iter()
                        .map(|k| format!("particles.sizes.{k}"))
                        .collect::<Vec<_>>()
                        .join(" and ")
                ),
            );
        }
    }
    // Polydisperse laws of a drawn sample need two spheres to differ.
    if law != "list" && count_known && count < 2 {
        c.fail(
            "particles.sizes.law",
            format!("\"{law}\""),
            format!("a size distribution needs at least 2 particles; particles.count = {count}"),
        );
        return mono(given_sigma(c));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(SIZES_STREAM);
    match law {
        "uniform" | "gaussian" => {
            let before = c.problems.len();
            let sigma = given_sigma(c);
            let spread = c.required(
                "particles.sizes.spread",
                s.spread,
                |x| x > 0.0 && x <= MAX_SPREAD,
                "0 < spread ≤ 0.2 (standard deviation of the diameters over their mean)",
            );
            let truncate = if law == "gaussian" {
                c.num(
                    "particles.sizes.truncate",
                    s.truncate,
                    D.size_truncate,
                    |x| (TRUNCATE_RANGE.0..=TRUNCATE_RANGE.1).contains(&x),
                    "0.5 ≤ truncate ≤ 4 (widths of the Gaussian)",
                )
            } else {
                f64::NAN
            };
            if c.problems.len() > before {
                return mono(sigma);
            }
            // The widest deviation from σ the law can give, over σ.
            let reach = if law == "uniform" {
                3f64.sqrt() * spread
            } else {
                let width = spread / truncated_std(truncate);
                let smallest = 1.0 - truncate * width;
                if smallest <= MIN_GAUSSIAN_DIAMETER {
                    c.fail(
                        "particles.sizes.spread",
                        shown(spread),
                        format!(
                            "with truncate = {truncate}, the Gaussian's width is {:.4} σ (spread {spread} over {:.4}, the truncated law's standard deviation in widths) and its smallest diameter 1 − truncate·width = {smallest:.4} σ; it must exceed {MIN_GAUSSIAN_DIAMETER} σ (lower spread or truncate)",
                            width,
                            truncated_std(truncate)
                        ),
                    );
                    return mono(sigma);
                }
                truncate * width
            };
            let (lo, hi) = (sigma * (1.0 - reach), sigma * (1.0 + reach));
            if lo < DIAMETER_BOUNDS.0 || hi > DIAMETER_BOUNDS.1 {
                c.fail(
                    "particles.sizes.spread",
                    shown(spread),
                    format!(
                        "with particles.diameter = {} m the diameters reach {lo:e} … {hi:e} m; each must be within 1e-9 … 1 m",
                        shown(sigma)
                    ),
                );
                return mono(sigma);
            }
            if !count_known {
                return mono(sigma);
            }
            let unit: Vec<f64> = if law == "uniform" {
                (0..count)
                    .map(|_| 2.0 * rng.random::<f64>() - 1.0)
                    .collect()
            } else {
                (0..count)
                    .map(|_| truncated_normal(&mut rng, truncate))
                    .collect()
            };
            let (mean, std) = mean_std(&unit);
            if std.is_nan() || std <= 0.0 {
                c.fail(
                    "particles.sizes.spread",
                    shown(spread),
                    "draws with a spread: these all came out equal (change initial.seed)",
                );
                return mono(sigma);
            }
            let diameters: Vec<f64> = unit
                .iter()
                .map(|u| sigma * (1.0 + spread * (u - mean) / std))
                .collect();
            let sizes = if law == "uniform" {
                Sizes::Uniform { spread }
            } else {
                Sizes::Gaussian { spread, truncate }
            };
            within_bounds(c, "particles.sizes.spread", &shown(spread), &diameters);
            Resolved {
                sizes,
                diameters,
                sigma,
            }
        }
        "bidisperse" => {
            derived_sigma_only(c, diameter, law);
            let pair = match s.diameters.as_deref() {
                None => {
                    c.fail(
                        "particles.sizes.diameters",
                        "(missing)",
                        "required: [d_small, d_large] in m",
                    );
                    None
                }
                Some(&[a, b]) => {
                    let bounded = |x: f64| (DIAMETER_BOUNDS.0..=DIAMETER_BOUNDS.1).contains(&x);
                    if !(bounded(a) && bounded(b)) {
                        c.fail(
                            "particles.sizes.diameters",
                            shown_list(&[a, b]),
                            "each within 1e-9 … 1 m",
                        );
                        None
                    } else if !(b / a > 1.0 && b / a <= MAX_BIDISPERSE_RATIO) {
                        c.fail(
                            "particles.sizes.diameters",
                            shown_list(&[a, b]),
                            format!(
                                "[d_small, d_large] with 1 < d_large/d_small ≤ 2; this ratio is {}",
                                shown(b / a)
                            ),
                        );
                        None
                    } else {
                        Some([a, b])
                    }
                }
                Some(other) => {
                    c.fail(
                        "particles.sizes.diameters",
                        shown_list(other),
                        format!("two diameters [d_small, d_large] in m, not {}", other.len()),
                    );
                    None
                }
            };
            let fraction = c.required(
                "particles.sizes.fraction",
                s.fraction,
                |x| x > 0.0 && x < 1.0,
                "0 < fraction < 1 (number fraction of the first diameter)",
            );
            let (Some([a, b]), false) = (pair, fraction.is_nan()) else {
                return mono(D.diameter);
            };
            if !count_known {
                return mono(fraction * a + (1.0 - fraction) * b);
            }
            let n_small = (fraction * count as f64).round() as usize;
            if n_small == 0 || n_small == count {
                c.fail(
                    "particles.sizes.fraction",
                    shown(fraction),
                    format!(
                        "gives round(fraction N) = {n_small} of N = {count} spheres of the first diameter; both diameters need at least one sphere"
                    ),
                );
                return mono(fraction * a + (1.0 - fraction) * b);
            }
            let mut diameters = vec![a; n_small];
            diameters.resize(count, b);
            diameters.shuffle(&mut rng);
            let sigma = mean(&diameters);
            Resolved {
                sizes: Sizes::Bidisperse {
                    diameters: [a, b],
                    fraction,
                },
                diameters,
                sigma,
            }
        }
        _ => {
            derived_sigma_only(c, diameter, law);
            let Some(file) = &s.file else {
                c.fail(
                    "particles.sizes.file",
                    "(missing)",
                    "required: a text file with one diameter in m per line, relative to the scene file's directory",
                );
                return mono(D.diameter);
            };
            let Some(diameters) = read_list(c, file, dir) else {
                return mono(D.diameter);
            };
            if count_known && diameters.len() != count {
                c.fail(
                    "particles.sizes.file",
                    format!("\"{file}\" ({} diameters)", diameters.len()),
                    format!("one diameter per particle: particles.count = {count}"),
                );
                return mono(mean(&diameters));
            }
            let sigma = mean(&diameters);
            Resolved {
                sizes: Sizes::List { file: file.clone() },
                diameters,
                sigma,
            }
        }
    }
}

/// Refuses `particles.diameter` beside a law whose σ is derived from its diameters.
fn derived_sigma_only(c: &mut Check, diameter: Option<f64>, law: &str) {
    if let Some(d) = diameter {
        c.fail(
            "particles.diameter",
            shown(d),
            format!(
                "not with particles.sizes.law = \"{law}\": σ is then the mean of its diameters (give either particles.diameter or the diameters, not both)"
            ),
        );
    }
}

fn mean(d: &[f64]) -> f64 {
    d.iter().sum::<f64>() / d.len() as f64
}

/// A unit Gaussian truncated at ±t by rejection: x uniform on [−t, t], kept with
/// probability e^(−x²/2) (from [`exp_neg`], so the draw is the same everywhere).
fn truncated_normal(rng: &mut ChaCha8Rng, t: f64) -> f64 {
    loop {
        let x = t * (2.0 * rng.random::<f64>() - 1.0);
        if rng.random::<f64>() < exp_neg(0.5 * x * x) {
            return x;
        }
    }
}

/// Refuses diameters outside [`DIAMETER_BOUNDS`] under `key` = `value`.
fn within_bounds(c: &mut Check, key: &str, value: &str, d: &[f64]) {
    if let Some((lo, hi, _, _)) = stats(d)
        && (lo < DIAMETER_BOUNDS.0 || hi > DIAMETER_BOUNDS.1)
    {
        c.fail(
            key,
            value,
            format!("gives diameters {lo:e} … {hi:e} m; each must be within 1e-9 … 1 m"),
        );
    }
}

/// The diameters of list file `file` (relative to `dir`), or None after reporting why
/// not: each problem names the file, the line, the value and what is allowed.
fn read_list(c: &mut Check, file: &str, dir: &Path) -> Option<Vec<f64>> {
    let path = dir.join(file);
    let text = match vlayer_cli::read_text(&path) {
        Ok(t) => t,
        Err(e) => {
            c.fail(
                "particles.sizes.file",
                format!("\"{file}\""),
                format!(
                    "a readable text file of diameters (read as {}): {e}",
                    path.display()
                ),
            );
            return None;
        }
    };
    let mut diameters = Vec::new();
    let mut bad = 0usize;
    for (i, line) in text.lines().enumerate() {
        let body = line.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        match body.parse::<f64>() {
            Ok(x) if (DIAMETER_BOUNDS.0..=DIAMETER_BOUNDS.1).contains(&x) => diameters.push(x),
            other => {
                bad += 1;
                if bad <= MAX_LINE_PROBLEMS {
                    let what = if other.is_ok() {
                        "a diameter in m within 1e-9 … 1"
                    } else {
                        "a number: one diameter in m per line (blank lines and # comments allowed)"
                    };
                    c.fail(
                        "particles.sizes.file",
                        format!("\"{file}\" line {}: \"{}\"", i + 1, cut(body)),
                        what,
                    );
                }
            }
        }
    }
    if bad > MAX_LINE_PROBLEMS {
        c.fail(
            "particles.sizes.file",
            format!("\"{file}\""),
            format!(
                "{} more bad lines (the first {MAX_LINE_PROBLEMS} are listed)",
                bad - MAX_LINE_PROBLEMS
            ),
        );
    }
    if bad > 0 {
        return None;
    }
    if diameters.is_empty() {
        c.fail(
            "particles.sizes.file",
            format!("\"{file}\" (no diameters)"),
            "one diameter in m per line, one line per particle",
        );
        return None;
    }
    Some(diameters)
}

/// A value quoted from a list file, cut to 40 characters.
fn cut(s: &str) -> String {
    if s.chars().count() > 40 {
        format!("{}…", s.chars().take(40).collect::<String>())
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Scene, SceneError};

    /// A scene of `n` spheres with `sizes` as its `[particles.sizes]` table (none when
    /// empty), `particles` extra `[particles]` lines, and seed `seed`.
    fn text(n: usize, particles: &str, sizes: &str, seed: u64) -> String {
        let table = if sizes.is_empty() {
            String::new()
        } else {
            format!("[particles.sizes]\n{sizes}\n")
        };
        format!(
            "[particles]\ncount = {n}\n{particles}\n{table}[container]\npacking_fraction = 0.5\n[initial]\nseed = {seed}\n[protocol]\ngamma = 1.0\nduration = 1.0\n"
        )
    }

    fn scene(n: usize, particles: &str, sizes: &str, seed: u64) -> Scene {
        Scene::from_toml(&text(n, particles, sizes, seed), "sizes test")
            .unwrap_or_else(|e| panic!("{e}"))
    }

    fn refusal(n: usize, particles: &str, sizes: &str) -> String {
        match Scene::from_toml(&text(n, particles, sizes, 1), "bad sizes") {
            Ok(_) => panic!("accepted: {sizes}"),
            Err(e @ SceneError::Invalid { .. }) => e.to_string(),
            Err(e) => panic!("not a validation error: {e}"),
        }
    }

    const SIGMA: f64 = 1.5875e-3;

    #[test]
    fn uniform_and_gaussian_have_mean_sigma_and_the_spread_exactly() {
        for (law, spread) in [
            ("law = \"uniform\"", 0.05),
            ("law = \"uniform\"", 0.2),
            ("law = \"gaussian\"", 0.02),
            ("law = \"gaussian\"\ntruncate = 0.5", 0.1),
            ("law = \"gaussian\"\ntruncate = 4", 0.15),
        ] {
            let s = scene(20_000, "", &format!("{law}\nspread = {spread}"), 3);
            let (lo, hi, mean, rel) = stats(&s.diameters).unwrap();
            assert_eq!(s.diameters.len(), 20_000);
            assert_eq!(s.diameter, SIGMA, "{law}: σ is particles.diameter");
            assert!(
                ((mean - SIGMA) / SIGMA).abs() < 1e-12,
                "{law}: mean {mean:e} vs σ {SIGMA:e}"
            );
            // The spread is made exact too; rounding over 20000 terms is far below 1e-9.
            assert!(
                (rel - spread).abs() < 1e-9 * spread,
                "{law}: relative std {rel} vs spread {spread}"
            );
            assert!(s.polydisperse() && s.min_diameter() == lo && s.max_diameter() == hi);
            println!(
                "{law} spread {spread}: {}",
                s.sizes.describe(&s.diameters, s.diameter)
            );
        }
    }

    #[test]
    fn uniform_fills_its_interval() {
        let s = 0.1;
        let d = scene(20_000, "", &format!("law = \"uniform\"\nspread = {s}"), 5).diameters;
        let edge = 3f64.sqrt() * s;
        let (lo, hi, _, _) = stats(&d).unwrap();
        // 20000 draws come within 1e-3 of each end (chance of a gap that wide ≈ e^-10);
        // the mean and spread correction moves the ends by O(s/√N).
        for (end, want) in [(lo / SIGMA - 1.0, -edge), (hi / SIGMA - 1.0, edge)] {
            assert!((end - want).abs() < 2e-3, "end {end} vs {want}");
        }
        // Flat: each fifth of the interval holds a fifth of the diameters (±1.5 %,
        // about 5 standard errors).
        for k in 0..5 {
            let a = -edge + 2.0 * edge * k as f64 / 5.0;
            let b = a + 2.0 * edge / 5.0;
            let share = d
                .iter()
                .filter(|x| (a..b).contains(&(*x / SIGMA - 1.0)))
                .count() as f64
                / d.len() as f64;
            assert!((share - 0.2).abs() < 0.015, "fifth {k}: {share}");
        }
    }

    #[test]
    fn gaussian_never_goes_beyond_its_truncation() {
        for t in [0.5, 1.0, 2.0, 4.0] {
            let spread = 0.05;
            let d = scene(
                20_000,
                "",
                &format!("law = \"gaussian\"\nspread = {spread}\ntruncate = {t}"),
                11,
            )
            .diameters;
            let width = spread / truncated_std(t);
            let worst = d
                .iter()
                .map(|x| (x / SIGMA - 1.0).abs())
                .fold(0.0, f64::max);
            // The cut is at t widths; the exact mean and spread rescale by O(1/√N) ≈ 1 %.
            assert!(
                worst <= t * width * 1.02,
                "t = {t}: {worst} > {}",
                t * width
            );
            assert!(
                worst >= t * width * 0.9,
                "t = {t}: {worst} never near the cut"
            );
            // Gaussian shape: the share within one width, over the share within t widths
            // (all of them), is P(|z| < min(1, t))/P(|z| < t) of a unit Gaussian.
            if t == 2.0 {
                let within = d
                    .iter()
                    .filter(|x| (*x / SIGMA - 1.0).abs() < width)
                    .count() as f64
                    / d.len() as f64;
                assert!((within - 0.7152).abs() < 0.015, "{within}");
            }
        }
    }

    #[test]
    fn truncated_std_and_exp_neg_are_accurate() {
        // Reference values from erf and exp in double precision (Python's math module).
        for (t, want) in [
            (0.5, 0.283_882_290_044_327_2),
            (1.0, 0.539_560_093_754_896_9),
            (2.0, 0.879_625_661_034_239_8),
            (3.0, 0.986_578_392_558_108_6),
            (4.0, 0.999_464_501_807_079_6),
        ] {
            let got = truncated_std(t);
            assert!((got - want).abs() < 1e-12, "c({t}) = {got}, want {want}");
        }
        for i in 0..=800 {
            let y = i as f64 / 100.0;
            let rel = (exp_neg(y) - (-y).exp()).abs() / (-y).exp();
            assert!(rel < 1e-13, "e^-{y}: relative error {rel:e}");
        }
    }

    #[test]
    fn bidisperse_counts_are_exact_and_shuffled() {
        let s = scene(
            1001,
            "",
            "law = \"bidisperse\"\ndiameters = [1.0e-3, 1.4e-3]\nfraction = 0.3",
            2,
        );
        let small = s.diameters.iter().filter(|&&d| d == 1.0e-3).count();
        let large = s.diameters.iter().filter(|&&d| d == 1.4e-3).count();
        assert_eq!((small, large), (300, 701), "round(0.3 · 1001) = 300");
        let mean = (300.0 * 1.0e-3 + 701.0 * 1.4e-3) / 1001.0;
        assert!(
            (s.diameter - mean).abs() < 1e-15,
            "σ = {} vs {mean}",
            s.diameter
        );
        assert!((s.mass - s.material_density * PI_6 * mean.powi(3)).abs() < 1e-18);
        // A shuffle, not the small ones first.
        assert!(s.diameters[..300].contains(&1.4e-3));
        assert_eq!(
            s.sizes,
            Sizes::Bidisperse {
                diameters: [1.0e-3, 1.4e-3],
                fraction: 0.3
            }
        );
        let line = s.sizes.describe(&s.diameters, s.diameter);
        assert!(
            line.contains("300 of d = 1 mm") && line.contains("701 of d = 1.4 mm"),
            "{line}"
        );
    }

    const PI_6: f64 = std::f64::consts::PI / 6.0;

    /// A scratch directory of this test process, removed when dropped.
    struct Scratch(std::path::PathBuf);

    impl Scratch {
        fn new(name: &str) -> Scratch {
            let dir =
                std::env::temp_dir().join(format!("vlayer-sizes-{name}-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn a_list_is_read_back_exactly_relative_to_the_scene_file() {
        let dir = Scratch::new("list");
        let list = [1.1e-3, 1.234_567_890_123_4e-3, 0.9e-3, 1.0e-3, 1.3e-3];
        let mut body = String::from("# diameters, m\n\n");
        for (i, d) in list.iter().enumerate() {
            body.push_str(&format!("  {d:e}   # sphere {i}\n"));
            if i == 2 {
                body.push_str("\n# a gap\n");
            }
        }
        std::fs::create_dir_all(dir.0.join("lists")).unwrap();
        std::fs::write(dir.0.join("lists/d.txt"), body).unwrap();
        let path = dir.0.join("scene.toml");
        std::fs::write(
            &path,
            text(5, "", "law = \"list\"\nfile = \"lists/d.txt\"", 1),
        )
        .unwrap();
        let (s, _) = Scene::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.diameters, list);
        assert_eq!(s.diameter, list.iter().sum::<f64>() / 5.0);
        assert_eq!(
            s.sizes,
            Sizes::List {
                file: "lists/d.txt".into()
            }
        );
        // from_toml takes its name for the scene's path.
        let name = path.display().to_string();
        let again = Scene::from_toml(&std::fs::read_to_string(&path).unwrap(), &name).unwrap();
        assert_eq!(again, s);
    }

    #[test]
    fn draws_are_deterministic_and_follow_the_seed() {
        for law in [
            "law = \"uniform\"\nspread = 0.1",
            "law = \"gaussian\"\nspread = 0.1",
            "law = \"bidisperse\"\ndiameters = [1.0e-3, 1.5e-3]\nfraction = 0.5",
        ] {
            let a = scene(500, "", law, 7).diameters;
            assert_eq!(a, scene(500, "", law, 7).diameters, "{law}");
            assert_ne!(a, scene(500, "", law, 8).diameters, "{law}");
        }
        // Pinned: these bits are the diameters on every machine (a change of the draw
        // changes every polydisperse run, and must be deliberate).
        let d = scene(200, "", "law = \"gaussian\"\nspread = 0.02", 7).diameters;
        let bits: Vec<u64> = d[..3].iter().map(|x| x.to_bits()).collect();
        assert_eq!(bits, PINNED_GAUSSIAN_BITS);
    }

    /// The first three diameters of 200 Gaussian ones (spread 0.02, seed 7).
    const PINNED_GAUSSIAN_BITS: [u64; 3] = [
        0x3f5b_164b_2b5a_2fa1,
        0x3f5a_7917_9056_f8f5,
        0x3f5a_0488_6b01_67f5,
    ];

    #[test]
    fn a_size_law_changes_only_the_sizes_of_a_scene_and_the_time_step() {
        let mono = scene(400, "", "", 4);
        assert!(mono.sizes.is_mono() && mono.diameters.is_empty() && !mono.polydisperse());
        assert_eq!((mono.min_diameter(), mono.max_diameter()), (SIGMA, SIGMA));
        // An empty table is no size law.
        assert_eq!(scene(400, "", "\n", 4), mono);
        for law in [
            "law = \"uniform\"\nspread = 0.1",
            "law = \"gaussian\"\nspread = 0.1\ntruncate = 3",
        ] {
            let mut poly = scene(400, "", law, 4);
            assert!(poly.polydisperse());
            // The time step is the one other change: it is sized by the smallest
            // spheres' contacts, shorter than the reference pair's.
            assert!(poly.dt < mono.dt, "{law}: dt {} vs {}", poly.dt, mono.dt);
            assert_eq!(poly.steps_per_contact, mono.steps_per_contact);
            poly.sizes = Sizes::Mono;
            poly.diameters.clear();
            poly.dt = mono.dt;
            assert_eq!(
                poly, mono,
                "{law}: σ and everything derived from it unchanged"
            );
        }
        let json = serde_json::to_string(&mono).unwrap();
        assert!(
            !json.contains("sizes") && !json.contains("diameters"),
            "{json}"
        );
    }

    #[test]
    fn a_resolved_polydisperse_scene_reads_back_without_its_diameters() {
        let s = scene(300, "", "law = \"gaussian\"\nspread = 0.05", 9);
        s.check_resolved().unwrap();
        let json = serde_json::to_string(&s).unwrap();
        assert!(json.contains("\"sizes\":{\"Gaussian\""), "{json}");
        let mut back: Scene = serde_json::from_str(&json).unwrap();
        assert!(back.diameters.is_empty() && back.sizes == s.sizes);
        back.check_resolved().unwrap();
        back.diameters = s.diameters.clone();
        assert_eq!(back, s);
        back.check_resolved().unwrap();
        back.diameters.pop();
        assert!(back.check_resolved().unwrap_err().contains("299 diameters"));
        back.diameters = vec![s.diameter * 1.5; 300];
        assert!(back.check_resolved().unwrap_err().contains("mean"));
        back.diameters = vec![s.gap; 300];
        back.diameter = s.gap;
        assert!(back.check_resolved().is_err());
    }

    #[test]
    fn bad_sizes_are_refused_naming_key_value_and_range() {
        let cases: &[(&str, &str, &[&str])] = &[
            (
                "",
                "law = \"lognormal\"",
                &["particles.sizes.law = \"lognormal\"", "one of \"uniform\""],
            ),
            (
                "",
                "spread = 0.1",
                &[
                    "particles.sizes.law = (missing)",
                    "required when [particles.sizes] has keys",
                ],
            ),
            (
                "",
                "law = \"uniform\"",
                &["particles.sizes.spread = (missing)", "0 < spread ≤ 0.2"],
            ),
            (
                "",
                "law = \"uniform\"\nspread = 0.25",
                &["particles.sizes.spread = 0.25", "0 < spread ≤ 0.2"],
            ),
            (
                "",
                "law = \"gaussian\"\nspread = 0",
                &["particles.sizes.spread = 0", "0 < spread ≤ 0.2"],
            ),
            (
                "",
                "law = \"gaussian\"\nspread = -0.1",
                &["particles.sizes.spread = -0.1"],
            ),
            (
                "",
                "law = \"gaussian\"\nspread = 0.1\ntruncate = 5",
                &["particles.sizes.truncate = 5", "0.5 ≤ truncate ≤ 4"],
            ),
            (
                "",
                "law = \"gaussian\"\nspread = 0.2\ntruncate = 4",
                &[
                    "particles.sizes.spread = 0.2",
                    "with truncate = 4",
                    "must exceed 0.3 σ",
                ],
            ),
            (
                "",
                "law = \"uniform\"\nspread = 0.1\ntruncate = 2",
                &[
                    "particles.sizes.truncate = 2",
                    "not a key of law = \"uniform\", which takes particles.sizes.spread",
                ],
            ),
            (
                "",
                "law = \"bidisperse\"\ndiameters = [1e-3, 1.2e-3]\nfraction = 0.5\nspread = 0.1",
                &[
                    "particles.sizes.spread = 0.1",
                    "not a key of law = \"bidisperse\"",
                ],
            ),
            (
                "",
                "law = \"list\"\nfile = \"x\"\nfraction = 0.5",
                &[
                    "particles.sizes.fraction = 0.5",
                    "not a key of law = \"list\"",
                ],
            ),
            (
                "diameter = 1e-3",
                "law = \"bidisperse\"\ndiameters = [1e-3, 1.2e-3]\nfraction = 0.5",
                &[
                    "particles.diameter = 0.001",
                    "not with particles.sizes.law = \"bidisperse\"",
                ],
            ),
            (
                "diameter = 1e-3",
                "law = \"list\"\nfile = \"x\"",
                &[
                    "particles.diameter = 0.001",
                    "not with particles.sizes.law = \"list\"",
                ],
            ),
            (
                "",
                "law = \"bidisperse\"\nfraction = 0.5",
                &["particles.sizes.diameters = (missing)"],
            ),
            (
                "",
                "law = \"bidisperse\"\ndiameters = [1e-3, 1.2e-3]",
                &["particles.sizes.fraction = (missing)"],
            ),
            (
                "",
                "law = \"bidisperse\"\ndiameters = [1.2e-3, 1e-3]\nfraction = 0.5",
                &[
                    "particles.sizes.diameters = [0.0012, 0.001]",
                    "1 < d_large/d_small ≤ 2",
                ],
            ),
            (
                "",
                "law = \"bidisperse\"\ndiameters = [1e-3, 2.5e-3]\nfraction = 0.5",
                &[
                    "particles.sizes.diameters = [0.001, 0.0025]",
                    "this ratio is 2.5",
                ],
            ),
            (
                "",
                "law = \"bidisperse\"\ndiameters = [1e-3, 1e-3]\nfraction = 0.5",
                &["particles.sizes.diameters = [0.001, 0.001]"],
            ),
            (
                "",
                "law = \"bidisperse\"\ndiameters = [1e-3]\nfraction = 0.5",
                &["particles.sizes.diameters = [0.001]", "not 1"],
            ),
            (
                "",
                "law = \"bidisperse\"\ndiameters = [1e-10, 1.5e-10]\nfraction = 0.5",
                &[
                    "particles.sizes.diameters = [1e-10, 1.5e-10]",
                    "each within 1e-9 … 1 m",
                ],
            ),
            (
                "",
                "law = \"bidisperse\"\ndiameters = [1e-3, 1.2e-3]\nfraction = 1",
                &["particles.sizes.fraction = 1", "0 < fraction < 1"],
            ),
            (
                "",
                "law = \"bidisperse\"\ndiameters = [1e-3, 1.2e-3]\nfraction = 0.001",
                &[
                    "particles.sizes.fraction = 0.001",
                    "round(fraction N) = 0 of N = 100",
                ],
            ),
            (
                "diameter = 0.9",
                "law = \"uniform\"\nspread = 0.1",
                &[
                    "particles.sizes.spread = 0.1",
                    "with particles.diameter = 0.9 m the diameters reach",
                    "within 1e-9 … 1 m",
                ],
            ),
            ("", "law = \"list\"", &["particles.sizes.file = (missing)"]),
            (
                "",
                "law = \"list\"\nfile = \"no-such-list.txt\"",
                &[
                    "particles.sizes.file = \"no-such-list.txt\"",
                    "a readable text file of diameters (read as no-such-list.txt)",
                ],
            ),
        ];
        for (particles, sizes, wants) in cases {
            let message = refusal(100, particles, sizes);
            for want in *wants {
                assert!(
                    message.contains(want),
                    "{sizes}: lacks «{want}»:\n{message}"
                );
            }
        }
        // Too few spheres for a distribution.
        let message = refusal(1, "", "law = \"uniform\"\nspread = 0.1");
        assert!(message.contains("at least 2 particles"), "{message}");
    }

    #[test]
    fn the_largest_sphere_must_fit_the_gap_and_the_box() {
        // gap 1.1 σ; a uniform spread of 0.1 reaches 1.17 σ.
        let t = text(100, "", "law = \"uniform\"\nspread = 0.1", 1)
            .replace("[container]\n", "[container]\ngap_diameters = 1.1\n");
        let message = Scene::from_toml(&t, "gap").unwrap_err().to_string();
        assert!(
            message.contains("particles.sizes.spread = largest diameter")
                && message.contains("< the plate gap h = 1.746250e-3 m"),
            "{message}"
        );
        let t = text(
            2,
            "",
            "law = \"bidisperse\"\ndiameters = [1e-3, 2e-3]\nfraction = 0.5",
            1,
        )
        .replace("packing_fraction = 0.5", "packing_fraction = 0.7")
        .replace("[container]\n", "[container]\ngap_diameters = 1.5\n");
        let message = Scene::from_toml(&t, "box").unwrap_err().to_string();
        assert!(
            message.contains("particles.sizes.diameters = largest diameter 0.002 m")
                && message.contains("a periodic box side of at least 2(largest diameter + skin)"),
            "{message}"
        );
    }

    #[test]
    fn list_file_errors_name_the_file_the_line_and_the_value() {
        let dir = Scratch::new("badlist");
        let scene_at = |list: &str, n: usize| {
            std::fs::write(dir.0.join("d.txt"), list).unwrap();
            let path = dir.0.join("s.toml");
            std::fs::write(&path, text(n, "", "law = \"list\"\nfile = \"d.txt\"", 1)).unwrap();
            Scene::from_file(&path).unwrap_err().to_string()
        };
        let m = scene_at("1e-3\n1.1e-3 # ok\n\nabc\n2.0\n1e-3\n", 5);
        assert!(
            m.contains("particles.sizes.file = \"d.txt\" line 4: \"abc\": a number"),
            "{m}"
        );
        assert!(
            m.contains(
                "particles.sizes.file = \"d.txt\" line 5: \"2.0\": a diameter in m within 1e-9 … 1"
            ),
            "{m}"
        );
        let m = scene_at("1e-3\n1.1e-3\n", 3);
        assert!(m.contains("particles.sizes.file = \"d.txt\" (2 diameters): one diameter per particle: particles.count = 3"), "{m}");
        let m = scene_at("# nothing\n\n", 3);
        assert!(m.contains("\"d.txt\" (no diameters)"), "{m}");
        let m = scene_at(&"x\n".repeat(9), 9);
        assert!(
            m.contains("line 5: \"x\"") && !m.contains("line 6:") && m.contains("4 more bad lines"),
            "{m}"
        );
        let m = scene_at("nan\ninf\n", 2);
        assert!(
            m.contains("line 1: \"nan\": a diameter") && m.contains("line 2: \"inf\": a diameter"),
            "{m}"
        );
    }

    #[test]
    fn describe_says_the_law_and_the_range() {
        let s = scene(1000, "", "law = \"gaussian\"\nspread = 0.01", 1);
        let line = s.sizes.describe(&s.diameters, s.diameter);
        assert!(
            line.starts_with("gaussian, spread 1 % (truncated at 2 widths): d = 1.5")
                && line.contains("mean σ = 1.588 mm")
                && line.contains("measured spread 1 %"),
            "{line}"
        );
        assert_eq!(
            Sizes::Mono.describe(&[], SIGMA),
            "monodisperse: d = σ = 1.588 mm"
        );
    }

    #[test]
    fn the_documented_truncate_default_is_the_resolvers() {
        let doc = crate::scene::KEYS
            .iter()
            .find(|k| k.key == "particles.sizes.truncate")
            .unwrap();
        assert_eq!(
            doc.default.to_string(),
            format!("{} (gaussian)", D.size_truncate)
        );
        let explicit = scene(
            50,
            "",
            "law = \"gaussian\"\nspread = 0.1\ntruncate = 2.0",
            1,
        );
        assert_eq!(
            explicit,
            scene(50, "", "law = \"gaussian\"\nspread = 0.1", 1)
        );
    }
}
