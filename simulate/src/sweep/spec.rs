//! A sweep file: a base scene and the axes to vary, expanded into one resolved scene per
//! run.
//!
//! ```toml
//! scene = "../scenes/steel.toml"   # relative to the sweep file
//! seeds = [1, 2]                   # an axis of initial.seed, varied fastest
//!
//! [set]                            # overrides for every run
//! "protocol.duration" = 2.0
//!
//! [axes]                           # each key: a list of values; combined as a product
//! "contact.damping" = [150.0, 200.0, 262.5]
//!
//! [[zip]]                          # keys of one group vary together (equal lengths)
//! "particles.count" = [2000, 6000]
//! "container.aspect" = [1.0, 2.0]
//!
//! [slurm]                          # defaults of the Slurm backend (see slurm.rs)
//! time = "02:00:00"
//! ```
//!
//! Keys are scene keys, written quoted (`"contact.damping"`) or as TOML dotted keys
//! (`contact.damping`, i.e. nested tables); both mean the same key. The runs are the
//! product of the `[axes]` entries, then the `[[zip]]` groups, then `seeds`, in that
//! order, the last varying fastest; run `i` has id `i` zero-padded to four digits (the
//! Slurm array index is `i`).

use crate::overrides::{self, Override, OverrideError};
use crate::scene::Scene;
use std::path::{Path, PathBuf};

/// Name of the seeds axis's key.
pub const SEED_KEY: &str = "initial.seed";

/// Most runs a sweep may expand to unless `--max-runs` raises it: 10⁵ runs take seconds
/// and hundreds of MB just to check.
pub const MAX_RUNS: usize = 100_000;

#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("cannot read sweep file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("sweep file {path} is not valid TOML: {message}")]
    Parse { path: String, message: String },
    #[error("sweep file {path}: `{}`: {message}", vlayer_cli::quote(key))]
    Invalid {
        path: String,
        key: String,
        message: String,
    },
    #[error("sweep file {path}: `{}`: {source}", vlayer_cli::quote(key))]
    Override {
        path: String,
        key: String,
        source: Box<OverrideError>,
    },
    #[error("sweep file {path}: {} of {runs} run(s) have an invalid scene:\n{}", failures.len(), failures.join("\n"))]
    Scenes {
        path: String,
        runs: usize,
        failures: Vec<String>,
    },
    #[error(
        "sweep file {path}: {runs} runs ({product}), more than the {max} allowed; \
         a sweep that large is more likely a mistake than a plan (raise the limit with --max-runs)"
    )]
    TooManyRuns {
        path: String,
        product: String,
        runs: String,
        max: usize,
    },
    #[error("{path}: {message}")]
    Directory { path: String, message: String },
    #[error(transparent)]
    Layout(#[from] schemas::sweep_dir::SweepDirError),
}

/// One factor of the product: a single axis, or a zip group of axes of equal length.
#[derive(Debug, Clone)]
pub struct Factor {
    pub keys: Vec<String>,
    /// `levels[j][k]`: the value of `keys[k]` at level j.
    pub levels: Vec<Vec<toml_edit::Value>>,
}

/// A parsed sweep file.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file.
    pub path: PathBuf,
    /// The sweep file's text.
    pub text: String,
    /// The base scene, resolved against the sweep file's directory.
    pub scene_path: PathBuf,
    pub scene_text: String,
    /// Overrides of every run (`[set]`, then the command line's `--set`).
    pub fixed: Vec<Override>,
    pub factors: Vec<Factor>,
    /// The `[slurm]` table, if any.
    pub slurm: Option<toml_edit::Table>,
}

/// One expanded run.
#[derive(Debug, Clone)]
pub struct RunSpec {
    pub index: usize,
    pub id: String,
    /// The swept values, `(key, value)` in factor order.
    pub values: Vec<(String, toml_edit::Value)>,
    pub scene: Scene,
    /// The resolved scene text (`scene.toml` of the run).
    pub text: String,
}

/// Run id of index `i`.
pub fn run_id(i: usize) -> String {
    format!("{i:04}")
}

impl Sweep {
    /// Reads a sweep file; `extra` are command-line overrides applied to every run.
    pub fn from_file(path: &Path, extra: &[Override]) -> Result<Self, SweepError> {
        let name = path.display().to_string();
        let text = vlayer_cli::read_text(path).map_err(|source| SweepError::Io {
            path: name.clone(),
            source,
        })?;
        let doc: toml_edit::DocumentMut =
            text.parse()
                .map_err(|e: toml_edit::TomlError| SweepError::Parse {
                    path: name.clone(),
                    // The parser quotes the offending line whole.
                    message: vlayer_cli::cut_long_lines(&e.to_string(), 200),
                })?;
        let invalid = |key: &str, message: String| SweepError::Invalid {
            path: name.clone(),
            key: key.into(),
            message,
        };
        let over = |key: &str, value: &toml_edit::Value| {
            Override::new(key, value.clone()).map_err(|source| SweepError::Override {
                path: name.clone(),
                key: key.into(),
                source: Box::new(source),
            })
        };
        let mut scene_rel = None;
        let mut fixed = Vec::new();
        let mut factors = Vec::new();
        let mut seeds = None;
        let mut slurm = None;
        for (key, item) in doc.iter() {
            match key {
                "scene" => {
                    scene_rel = Some(
                        item.as_str()
                            .ok_or_else(|| invalid(key, "must be a path (a string)".into()))?
                            .to_string(),
                    )
                }
                "seeds" => {
                    let list = list_of(item)
                        .ok_or_else(|| invalid(key, "must be a non-empty list of seeds".into()))?;
                    seeds = Some(single(over, SEED_KEY, &list)?);
                }
                "set" => {
                    let t = item
                        .as_table_like()
                        .ok_or_else(|| invalid(key, "must be a table of scene keys".into()))?;
                    for (k, v) in leaves(t, "") {
                        let v = v.as_value().ok_or_else(|| {
                            invalid(&format!("set.{k}"), "must be a value".into())
                        })?;
                        fixed.push(over(&k, v)?);
                    }
                }
                "axes" => {
                    let t = item.as_table_like().ok_or_else(|| {
                        invalid(key, "must be a table of scene keys = lists".into())
                    })?;
                    for (k, v) in leaves(t, "") {
                        let list = list_of(v).ok_or_else(|| {
                            invalid(&format!("axes.{k}"), "must be a non-empty list".into())
                        })?;
                        factors.push(single(over, &k, &list)?);
                    }
                }
                "zip" => {
                    let groups = item.as_array_of_tables().ok_or_else(|| {
                        invalid(key, "must be an array of tables ([[zip]])".into())
                    })?;
                    for (g, t) in groups.iter().enumerate() {
                        factors.push(zip(over, &invalid, g, t)?);
                    }
                }
                "slurm" => {
                    slurm = Some(
                        item.as_table()
                            .ok_or_else(|| invalid(key, "must be a table".into()))?
                            .clone(),
                    );
                }
                _ => {
                    return Err(invalid(
                        key,
                        "unknown key; a sweep file has scene, seeds, [set], [axes], [[zip]] and [slurm]"
                            .into(),
                    ));
                }
            }
        }
        factors.extend(seeds);
        for f in &factors {
            if let Some(message) = repeated_level(f) {
                return Err(invalid(&f.keys.join(", "), message));
            }
        }
        let mut seen = std::collections::HashSet::new();
        for k in factors.iter().flat_map(|f| &f.keys) {
            if !seen.insert(k.clone()) {
                return Err(invalid(k, "is swept twice".into()));
            }
        }
        // A swept key takes its values from its axis: an override of it would lose to
        // the axis value and never be checked, while the run's scene listed it as applied.
        if let Some(o) = fixed.iter().find(|o| seen.contains(&o.key)) {
            return Err(invalid(
                &format!("set.{}", o.key),
                "is also swept: a swept key takes its values from its axis; drop one of the two"
                    .into(),
            ));
        }
        if let Some(o) = extra.iter().find(|o| seen.contains(&o.key)) {
            return Err(SweepError::Invalid {
                path: name.clone(),
                key: o.key.clone(),
                message: format!(
                    "is swept, so --set {} would be overridden by the axis's values; drop the --set, or the key from the axes",
                    vlayer_cli::quote(&o.to_string())
                ),
            });
        }
        fixed.extend(extra.iter().cloned());
        let scene_rel = scene_rel.ok_or_else(|| {
            invalid(
                "scene",
                "missing: the base scene file, relative to this file".into(),
            )
        })?;
        let scene_path = path.parent().unwrap_or(Path::new(".")).join(&scene_rel);
        let scene_text = vlayer_cli::read_text(&scene_path).map_err(|source| SweepError::Io {
            path: scene_path.display().to_string(),
            source,
        })?;
        Ok(Sweep {
            path: path.to_owned(),
            text,
            scene_path,
            scene_text,
            fixed,
            factors,
            slurm,
        })
    }

    /// Number of runs, the product of the factors' lengths (`None` if it overflows).
    pub fn runs(&self) -> Option<usize> {
        self.factors
            .iter()
            .try_fold(1usize, |n, f| n.checked_mul(f.levels.len()))
    }

    /// The number of runs, refused when above `max_runs` (or beyond `usize`), before
    /// anything is built.
    pub fn checked_runs(&self, max_runs: usize) -> Result<usize, SweepError> {
        match self.runs() {
            Some(n) if n <= max_runs => Ok(n),
            n => Err(SweepError::TooManyRuns {
                path: self.path.display().to_string(),
                product: self
                    .factors
                    .iter()
                    .map(|f| f.levels.len().to_string())
                    .collect::<Vec<_>>()
                    .join(" × "),
                runs: n.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string()),
                max: max_runs,
            }),
        }
    }

    /// The swept keys, in manifest order.
    pub fn keys(&self) -> Vec<String> {
        self.factors.iter().flat_map(|f| f.keys.clone()).collect()
    }

    /// Every run, resolved and validated; fails naming every run whose scene is invalid,
    /// or at once when there are more than `max_runs` ([`Sweep::checked_runs`]).
    pub fn expand(&self, max_runs: usize) -> Result<Vec<RunSpec>, SweepError> {
        let n = self.checked_runs(max_runs)?;
        let name = self.scene_path.display().to_string();
        let mut runs = Vec::with_capacity(n);
        let mut failures = Vec::new();
        for index in 0..n {
            let mut rest = index;
            let mut picks = vec![0; self.factors.len()];
            for (f, factor) in self.factors.iter().enumerate().rev() {
                picks[f] = rest % factor.levels.len();
                rest /= factor.levels.len();
            }
            let values: Vec<(String, toml_edit::Value)> = self
                .factors
                .iter()
                .zip(&picks)
                .flat_map(|(f, &j)| f.keys.iter().cloned().zip(f.levels[j].iter().cloned()))
                .collect();
            let mut all = self.fixed.clone();
            for (k, v) in &values {
                // Values were type-checked when the sweep file was read.
                if let Ok(o) = Override::new(k, v.clone()) {
                    all.push(o);
                }
            }
            let id = run_id(index);
            match overrides::scene_from_text(&self.scene_text, &name, &all) {
                Ok((scene, text)) => runs.push(RunSpec {
                    index,
                    id,
                    values,
                    scene,
                    text,
                }),
                Err(e) => failures.push(format!("run {id} ({}): {}", describe(&values), e)),
            }
        }
        if failures.is_empty() {
            Ok(runs)
        } else {
            Err(SweepError::Scenes {
                path: self.path.display().to_string(),
                runs: n,
                failures,
            })
        }
    }
}

/// `key=value, …` of a run's swept values.
pub fn describe(values: &[(String, toml_edit::Value)]) -> String {
    values
        .iter()
        .map(|(k, v)| format!("{k}={}", v.to_string().trim()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Leaves of a table as dotted keys (`contact.damping` written as a dotted key is a
/// nested table in TOML).
fn leaves<'a>(t: &'a dyn toml_edit::TableLike, prefix: &str) -> Vec<(String, &'a toml_edit::Item)> {
    let mut out = Vec::new();
    for (k, item) in t.iter() {
        let key = if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        };
        match item.as_table_like() {
            Some(inner) => out.extend(leaves(inner, &key)),
            None => out.push((key, item)),
        }
    }
    out
}

fn list_of(item: &toml_edit::Item) -> Option<Vec<toml_edit::Value>> {
    let a = item.as_array()?;
    (!a.is_empty()).then(|| a.iter().cloned().collect())
}

fn single(
    over: impl Fn(&str, &toml_edit::Value) -> Result<Override, SweepError>,
    key: &str,
    list: &[toml_edit::Value],
) -> Result<Factor, SweepError> {
    let levels: Vec<Vec<toml_edit::Value>> = list
        .iter()
        .map(|v| over(key, v).map(|o| vec![o.value]))
        .collect::<Result<_, _>>()?;
    Ok(Factor {
        keys: vec![key.to_string()],
        levels,
    })
}

fn zip(
    over: impl Fn(&str, &toml_edit::Value) -> Result<Override, SweepError>,
    invalid: &impl Fn(&str, String) -> SweepError,
    group: usize,
    t: &toml_edit::Table,
) -> Result<Factor, SweepError> {
    let mut keys = Vec::new();
    let mut columns = Vec::new();
    for (k, v) in leaves(t, "") {
        let list = list_of(v).ok_or_else(|| {
            invalid(
                &format!("zip[{group}].{k}"),
                "must be a non-empty list".into(),
            )
        })?;
        if let Some(first) = columns.first().map(|c: &Vec<toml_edit::Value>| c.len())
            && first != list.len()
        {
            return Err(invalid(
                &format!("zip[{group}].{k}"),
                format!(
                    "has {} values but `{}` of the same group has {first}; keys of a [[zip]] group vary together",
                    list.len(),
                    keys[0]
                ),
            ));
        }
        let checked = list
            .iter()
            .map(|v| over(&k, v).map(|o| o.value))
            .collect::<Result<Vec<_>, _>>()?;
        keys.push(k);
        columns.push(checked);
    }
    if keys.is_empty() {
        return Err(invalid(&format!("zip[{group}]"), "is empty".into()));
    }
    let levels: Vec<Vec<toml_edit::Value>> = (0..columns[0].len())
        .map(|j| columns.iter().map(|c| c[j].clone()).collect())
        .collect();
    Ok(Factor { keys, levels })
}

/// A value as compared for repeats: numbers by value (`150.0`, `1.5e2` and, for a real
/// key, `150` are one value), anything else as written.
fn canonical(v: &toml_edit::Value) -> String {
    match v {
        toml_edit::Value::Float(f) => format!("{}", f.value()),
        toml_edit::Value::Integer(i) => i.value().to_string(),
        other => other.to_string().trim().to_string(),
    }
}

/// What is wrong with a factor that has two equal levels (they would make identical
/// runs), if it has.
fn repeated_level(factor: &Factor) -> Option<String> {
    let mut seen = std::collections::HashMap::new();
    for (j, level) in factor.levels.iter().enumerate() {
        let canon: Vec<String> = level.iter().map(canonical).collect();
        if let Some(first) = seen.insert(canon, j) {
            let shown: Vec<String> = level
                .iter()
                .map(|v| v.to_string().trim().to_string())
                .collect();
            return Some(format!(
                "value {} is given twice (positions {} and {}): the two would be identical runs",
                vlayer_cli::quote(&shown.join(", ")),
                first + 1,
                j + 1
            ));
        }
    }
    None
}
