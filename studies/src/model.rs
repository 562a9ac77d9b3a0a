//! `studies model`: the model-ingredient study of docs/model-study.md. Each row changes
//! one ingredient of the reference scene (or a pair of them); every row runs the same
//! step protocol for several seeds, and the row reports the square fraction and A_c/A_p
//! at the end of the first stage and 3 s and 8 s after the step, the liquid and crystal
//! temperatures, and the verdicts of the study's definitions:
//!
//! - **coexistence**: a crystallite of at least [`COEXISTENCE_MIN_CLUSTER`] particles in
//!   every frame of the last 3 s of the first stage;
//! - **shrinks**: the square fraction 3 s after the step is at most half its value before;
//! - **melts**: the square fraction 8 s after the step is below 0.02, or below 10 % of
//!   its value before.
//!
//! "Before the step" is the mean over the frames of the last second of the first stage;
//! "3 s after" the mean over the frames from 2.5 to 3.5 s after it, "8 s after" from 7.5
//! to 8.5 s after it (clipped to the run's end). Every frame of the run is analysed,
//! measurement windows or not.
//!
//! The plan is a TOML file (see `data/studies/model-study.toml`): a base scene, the seeds,
//! the keys every row shares (`[common]`) and the rows (`[[row]]`, each with `set`, a
//! table of dotted scene keys and values). Each run lives in
//! `OUT/<row>/seed-<seed>/` with its resolved `scene.toml` and `run.mcap`; a run whose
//! archive is already complete is not run again, so an interrupted study resumes by
//! re-running the same command.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use analyze::{AnalysisOptions, FrameSelection, analyze_run};
use anyhow::{Context, Result, bail};
use serde::Deserialize;
use simulate::scene::{Protocol, Scene};

/// Smallest crystallite that counts for the coexistence verdict.
pub const COEXISTENCE_MIN_CLUSTER: usize = 100;

/// Most runs (rows × seeds, of the rows selected) a plan may hold: each run's scene is
/// resolved and kept before anything runs, so the count is bounded as a sweep's is.
pub const MAX_RUNS: usize = simulate::sweep::spec::MAX_RUNS;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanFile {
    base: PathBuf,
    seeds: Vec<u64>,
    #[serde(default)]
    common: toml::Table,
    row: Vec<RowFile>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RowFile {
    name: String,
    what: String,
    #[serde(default)]
    set: toml::Table,
    /// Dotted keys of the base scene to remove (an alternative key the row sets instead,
    /// such as `contact.contact_time` for a row that gives `contact.stiffness`).
    #[serde(default)]
    unset: Vec<String>,
    /// Seeds of this row instead of the plan's (a row counted over more seeds).
    #[serde(default)]
    seeds: Option<Vec<u64>>,
}

/// One row: its name, what it changes, and the scene text of each seed.
#[derive(Debug, Clone)]
pub struct Row {
    pub name: String,
    pub what: String,
    /// (seed, resolved scene text).
    pub scenes: Vec<(u64, String)>,
    /// Time of the step, s.
    pub step_time: f64,
    /// Particle-steps of one seed's run.
    pub particle_steps: f64,
}

/// A misspelt row name is an error, not a row silently left out.
fn known_rows(path: &Path, names: &[impl AsRef<str>], only: &[String]) -> Result<()> {
    let names: Vec<&str> = names.iter().map(AsRef::as_ref).collect();
    if let Some(unknown) = only.iter().find(|o| !names.contains(&o.as_str())) {
        bail!(
            "study plan {}: no row `{unknown}` (rows: {})",
            path.display(),
            names.join(", ")
        );
    }
    Ok(())
}

/// Every row of a plan has its own name and its own directory (rows "A b" and "a-b"
/// would share `OUT/a-b`, the second overwriting the first's archives), and its seeds
/// are distinct (a seed given twice would be counted twice) and fit `initial.seed`
/// (at most 2⁶³ − 1). Checked over all rows, selected or not: their directories meet.
fn distinct_rows(path: &Path, file: &PlanFile) -> Result<()> {
    let plan = path.display();
    let mut dirs: BTreeMap<String, &str> = BTreeMap::new();
    for row in &file.row {
        // A row's name and text are lines of table.md and runs.csv, whose rows are told
        // apart by their first `|` or `,` cell: a line break or a separator in a name
        // split its row or gave it to another when the files were merged.
        let name = simulate::cli::quote(&row.name);
        if row.name.is_empty()
            || row
                .name
                .chars()
                .any(|c| c.is_control() || c == '|' || c == ',')
        {
            bail!(
                "study plan {plan}: row name {name:?} must be non-empty, without control characters (line breaks, tabs), `|` or `,`"
            );
        }
        if row.what.chars().any(char::is_control) {
            bail!(
                "study plan {plan}: row `{name}`: `what` must be one line, without control characters"
            );
        }
        let dir = slug(&row.name);
        if let Some(first) = dirs.insert(dir.clone(), &row.name) {
            if first == row.name {
                bail!(
                    "study plan {plan}: row `{first}` is given twice; every row needs a name of its own"
                );
            }
            bail!(
                "study plan {plan}: rows `{first}` and `{}` would both write to the directory `{dir}` (a row's directory is its name in lower case, other characters than a-z and 0-9 made `-`); rename one",
                row.name
            );
        }
        let seeds = row.seeds.as_ref().unwrap_or(&file.seeds);
        let whose = || match &row.seeds {
            Some(_) => format!("row `{}`", row.name),
            None => "`seeds`".to_string(),
        };
        let mut seen = std::collections::BTreeSet::new();
        for &seed in seeds {
            if i64::try_from(seed).is_err() {
                bail!(
                    "study plan {plan}: {}: seed {seed} is larger than {}, the largest initial.seed",
                    whose(),
                    i64::MAX
                );
            }
            if !seen.insert(seed) {
                bail!(
                    "study plan {plan}: {}: seed {seed} is given twice (it would be run once and counted twice)",
                    whose()
                );
            }
        }
    }
    Ok(())
}

/// Reads a plan and resolves every row's scenes; every scene is validated before
/// anything runs, so a typo in row 9 does not surface after an hour.
pub fn plan(path: &Path, only: &[String]) -> Result<Vec<Row>> {
    let text = simulate::cli::read_text(path)
        .with_context(|| format!("cannot read the study plan {}", path.display()))?;
    let file: PlanFile =
        toml::from_str(&text).with_context(|| format!("study plan {}", path.display()))?;
    let base_path = path.parent().unwrap_or(Path::new(".")).join(&file.base);
    let base_text = simulate::cli::read_text(&base_path)
        .with_context(|| format!("cannot read the base scene {}", base_path.display()))?;
    let base: toml::Table = toml::from_str(&base_text)
        .with_context(|| format!("base scene {}", base_path.display()))?;
    if file.seeds.is_empty() {
        bail!("study plan {}: `seeds` is empty", path.display());
    }
    let names: Vec<&str> = file.row.iter().map(|r| r.name.as_str()).collect();
    known_rows(path, &names, only)?;
    distinct_rows(path, &file)?;
    let selected = |row: &&RowFile| only.is_empty() || only.contains(&row.name);
    let runs: usize = file
        .row
        .iter()
        .filter(selected)
        .map(|row| row.seeds.as_ref().unwrap_or(&file.seeds).len())
        .sum();
    if runs > MAX_RUNS {
        bail!(
            "study plan {}: {runs} runs (rows × seeds), more than the {MAX_RUNS} allowed; every run's scene is resolved before anything runs",
            path.display()
        );
    }
    let common = scene_keys(&file.common)
        .with_context(|| format!("study plan {}: [common]", path.display()))?;
    let mut rows = Vec::new();
    for row in file.row.iter().filter(selected) {
        let set = scene_keys(&row.set)
            .with_context(|| format!("study plan {}: row `{}`: set", path.display(), row.name))?;
        let mut scenes = Vec::new();
        let mut step_time = None;
        let seeds = row.seeds.as_ref().unwrap_or(&file.seeds);
        if seeds.is_empty() {
            bail!(
                "study plan {}: row `{}` has no seeds",
                path.display(),
                row.name
            );
        }
        for &seed in seeds {
            let mut scene = base.clone();
            for key in &row.unset {
                unset_dotted(&mut scene, key).with_context(|| format!("row `{}`", row.name))?;
            }
            for (key, value) in common.iter().chain(set.iter()) {
                set_dotted(&mut scene, key, value.clone())
                    .with_context(|| format!("row `{}`", row.name))?;
            }
            set_dotted(
                &mut scene,
                "initial.seed",
                toml::Value::Integer(i64::try_from(seed).expect("checked by distinct_rows")),
            )?;
            let text = toml::to_string(&scene)?;
            let name = format!("{} (row `{}`, seed {seed})", path.display(), row.name);
            let resolved = Scene::from_toml(&text, &name).map_err(|e| anyhow::anyhow!("{e}"))?;
            let Protocol::Step {
                duration,
                duration_after,
                ..
            } = resolved.protocol
            else {
                bail!("{name}: the study needs a step protocol (protocol.kind = \"step\")");
            };
            step_time = Some((
                duration,
                (duration + duration_after) / resolved.dt * resolved.count as f64,
            ));
            scenes.push((seed, text));
        }
        let (step_time, particle_steps) = step_time.expect("at least one seed");
        rows.push(Row {
            name: row.name.clone(),
            what: row.what.clone(),
            scenes,
            step_time,
            particle_steps,
        });
    }
    if rows.is_empty() {
        bail!("study plan {}: no row selected", path.display());
    }
    Ok(rows)
}

/// The keys of a `[common]` or `set` table as dotted scene keys with their values: a
/// TOML dotted key (`contact.damping = 1`, read as a nested table) means the same as the
/// quoted `"contact.damping" = 1`, and sets that one key instead of replacing the base
/// scene's whole `[contact]` table. Every key must be a scene key; `initial.seed` is
/// refused: the seeds come from `seeds`, and a seed set here would be overwritten by
/// them.
fn scene_keys(table: &toml::Table) -> Result<Vec<(String, toml::Value)>> {
    fn walk(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) -> Result<()> {
        for (k, v) in table {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(t) if t.is_empty() => bail!(
                    "`{}` is an empty table, not a value of a scene key",
                    simulate::cli::quote(&key)
                ),
                toml::Value::Table(t) => walk(t, &key, out)?,
                _ if key == "initial.seed" => bail!(
                    "`initial.seed` is set by the plan's (or the row's) `seeds`, and would be overwritten by them; give the seeds there"
                ),
                // Checked here, before the key's parts are made tables: a quoted key of
                // 30000 dots made a table nested that deep, whose printing overflowed
                // the stack.
                _ if !simulate::scene::KEYS.iter().any(|d| d.key == key) => bail!(
                    "`{}` is not a scene key (`simulate scene-doc` lists them){}",
                    simulate::cli::quote(&key),
                    simulate::overrides::nearest_key(&key)
                        .map(|s| format!("; did you mean `{s}`?"))
                        .unwrap_or_default()
                ),
                _ => out.push((key, v.clone())),
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(table, "", &mut out)?;
    Ok(out)
}

/// Sets `a.b.c = value` in a scene document, making the tables on the way.
fn set_dotted(doc: &mut toml::Table, key: &str, value: toml::Value) -> Result<()> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().expect("split yields one part at least");
    let mut table = doc;
    for part in parts {
        table = table
            .entry(part)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .with_context(|| format!("`{key}`: `{part}` is not a table"))?;
    }
    table.insert(last.to_owned(), value);
    Ok(())
}

/// Removes `a.b.c` from a scene document; the key must be there.
fn unset_dotted(doc: &mut toml::Table, key: &str) -> Result<()> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().expect("split yields one part at least");
    let mut table = doc;
    for part in parts {
        table = table
            .get_mut(part)
            .and_then(toml::Value::as_table_mut)
            .with_context(|| {
                format!("cannot unset `{key}`: the base scene has no table `{part}`")
            })?;
    }
    table
        .remove(last)
        .map(|_| ())
        .with_context(|| format!("cannot unset `{key}`: the base scene does not set it"))
}

/// What one run measured (see the module documentation for the windows).
#[derive(Debug, Clone, Copy, Default)]
pub struct RunMeasure {
    pub before_square: f64,
    pub before_area: f64,
    pub after3_square: f64,
    pub after3_area: f64,
    pub after8_square: f64,
    pub after8_area: f64,
    /// Over the last second of the run.
    pub end_square: f64,
    /// Liquid and crystal T_xy + T_z at the end of the first stage, J (NaN if none).
    pub t_liquid: f64,
    pub t_crystal: f64,
    pub coexistence: bool,
    pub shrinks: bool,
    pub melts: bool,
}

impl RunMeasure {
    /// The measures as CSV fields, in the order of [`csv`]'s header after `row,seed`.
    fn csv_fields(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            self.before_square,
            self.before_area,
            self.after3_square,
            self.after3_area,
            self.after8_square,
            self.after8_area,
            self.end_square,
            self.t_liquid,
            self.t_crystal,
            self.coexistence,
            self.shrinks,
            self.melts
        )
    }
}

/// Runs (or finds) every seed of a row and measures each run.
pub fn run_row(row: &Row, out: &Path, progress: &dyn Fn(&str)) -> Result<Vec<RunMeasure>> {
    let mut measures = Vec::new();
    for (seed, text) in &row.scenes {
        let dir = out.join(slug(&row.name)).join(format!("seed-{seed}"));
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        let scene_path = dir.join("scene.toml");
        let archive = dir.join("run.mcap");
        let done =
            std::fs::read_to_string(&scene_path).is_ok_and(|t| t == *text) && complete(&archive);
        if done {
            progress(&format!("{}: seed {seed} already run", row.name));
        } else {
            std::fs::write(&scene_path, text)?;
            progress(&format!("{}: running seed {seed}", row.name));
            let options = simulate::run::RunOptions {
                quiet: true,
                overwrite: true,
                ..Default::default()
            };
            simulate::run::run(&scene_path, &archive, &options)
                .with_context(|| format!("row `{}`, seed {seed}", row.name))?;
        }
        measures.push(measure(&archive, row.step_time)?);
    }
    Ok(measures)
}

/// Whether an archive holds a run that finished (its last event says so).
fn complete(archive: &Path) -> bool {
    schemas::ArchiveReader::open(archive)
        .and_then(|r| r.final_state())
        .is_ok_and(|s| s == schemas::RunState::Finished)
}

/// Measures one archive (module documentation).
pub fn measure(archive: &Path, step_time: f64) -> Result<RunMeasure> {
    let analysis = analyze_run(
        &[archive.to_path_buf()],
        &AnalysisOptions {
            selection: FrameSelection::All,
            analyses: analyze::Analyses::NONE
                .with("frames", true)
                .expect("a known analysis"),
            ..Default::default()
        },
        |_| {},
    )
    .with_context(|| format!("analysing {}", archive.display()))?;
    let rows = &analysis.rows;
    let end = rows.last().map_or(0.0, |r| r.time);
    let window = |from: f64, to: f64| {
        let to = to.min(end);
        let from = from.min(to - 0.5);
        rows.iter()
            .filter(move |r| r.time >= from - 1e-9 && r.time <= to + 1e-9)
            .map(|r| &r.summary)
    };
    let mean = |from: f64, to: f64, f: &dyn Fn(&analyze::FrameSummary) -> f64| {
        let values: Vec<f64> = window(from, to).map(f).filter(|v| v.is_finite()).collect();
        if values.is_empty() {
            f64::NAN
        } else {
            values.iter().sum::<f64>() / values.len() as f64
        }
    };
    let square = |s: &analyze::FrameSummary| s.square_fraction;
    let area = |s: &analyze::FrameSummary| s.square_area_fraction;
    let temperature =
        |t: &Option<analyze::GroupTemperature>| t.map_or(f64::NAN, |t| t.t_xy + t.t_z);
    let before_square = mean(step_time - 1.0, step_time, &square);
    let after3_square = mean(step_time + 2.5, step_time + 3.5, &square);
    let after8_square = mean(step_time + 7.5, step_time + 8.5, &square);
    let coexistence = {
        let mut last3 = window(step_time - 3.0, step_time).peekable();
        last3.peek().is_some() && last3.all(|s| s.largest_cluster_size >= COEXISTENCE_MIN_CLUSTER)
    };
    Ok(RunMeasure {
        before_square,
        before_area: mean(step_time - 1.0, step_time, &area),
        after3_square,
        after3_area: mean(step_time + 2.5, step_time + 3.5, &area),
        after8_square,
        after8_area: mean(step_time + 7.5, step_time + 8.5, &area),
        end_square: mean(end - 1.0, end, &square),
        t_liquid: mean(step_time - 1.0, step_time, &|s| {
            temperature(&s.temperature_liquid)
        }),
        t_crystal: mean(step_time - 1.0, step_time, &|s| {
            temperature(&s.temperature_square)
        }),
        coexistence,
        shrinks: after3_square <= 0.5 * before_square,
        melts: after8_square < 0.02 || after8_square < 0.1 * before_square,
    })
}

/// A directory name for a row.
fn slug(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect()
}

/// Mean and sample standard deviation.
fn mean_sd(values: &[f64]) -> (f64, f64) {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        f64::NAN
    };
    (m, sd)
}

fn cell(values: &[f64], scale: f64, digits: usize) -> String {
    let (m, sd) = mean_sd(values);
    if m.is_nan() {
        "–".into()
    } else if sd.is_nan() {
        format!("{:.digits$}", m * scale)
    } else {
        format!("{:.digits$} ± {:.digits$}", m * scale, sd * scale)
    }
}

fn count(flags: impl Iterator<Item = bool>) -> String {
    let all: Vec<bool> = flags.collect();
    format!("{}/{}", all.iter().filter(|&&b| b).count(), all.len())
}

/// The 95 % Wilson score interval of a proportion of `k` successes in `n` trials
/// (Wilson 1927): the interval of the proportions that a two-sided test at the 5 % level
/// would not reject. Unlike the normal approximation it stays inside [0, 1] and is not
/// empty at k = 0 or k = n, which is where a melt count of a few seeds usually sits.
pub fn wilson_interval(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    const Z: f64 = 1.959_963_984_540_054;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z * Z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// A count with its 95 % Wilson interval: `3/10 [0.11, 0.60]`.
fn count_with_interval(flags: impl Iterator<Item = bool>) -> String {
    let all: Vec<bool> = flags.collect();
    let k = all.iter().filter(|&&b| b).count();
    let (lo, hi) = wilson_interval(k, all.len());
    format!("{k}/{} [{lo:.2}, {hi:.2}]", all.len())
}

/// The study's table in Markdown: one line per row, mean ± sd over seeds, and for each
/// verdict the number of seeds for which it holds (for melting, with its 95 % Wilson
/// interval). Temperatures in µJ.
pub fn table(results: &[(Row, Vec<RunMeasure>)]) -> String {
    let mut md = String::from(
        "| row | what changes | seeds | square before | A_c/A_p before | square 3 s after | square 8 s after | A_c/A_p 8 s after | square at the end | T liquid (µJ) | T crystal (µJ) | coexistence | shrinks | melts |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (row, runs) in results {
        let col = |f: &dyn Fn(&RunMeasure) -> f64| runs.iter().map(f).collect::<Vec<_>>();
        let seeds: Vec<String> = row.scenes.iter().map(|(s, _)| s.to_string()).collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            row.name,
            row.what,
            seeds.join(", "),
            cell(&col(&|m| m.before_square), 1.0, 3),
            cell(&col(&|m| m.before_area), 1.0, 3),
            cell(&col(&|m| m.after3_square), 1.0, 3),
            cell(&col(&|m| m.after8_square), 1.0, 3),
            cell(&col(&|m| m.after8_area), 1.0, 3),
            cell(&col(&|m| m.end_square), 1.0, 3),
            cell(&col(&|m| m.t_liquid), 1e6, 3),
            cell(&col(&|m| m.t_crystal), 1e6, 3),
            count(runs.iter().map(|m| m.coexistence)),
            count(runs.iter().map(|m| m.shrinks)),
            count_with_interval(runs.iter().map(|m| m.melts)),
        );
    }
    md
}

/// The per-run values as CSV, one line per row × seed.
pub fn csv(results: &[(Row, Vec<RunMeasure>)]) -> String {
    let mut out = String::from(
        "row,seed,before_square,before_area,after3_square,after3_area,after8_square,after8_area,end_square,t_liquid,t_crystal,coexistence,shrinks,melts\n",
    );
    for (row, runs) in results {
        for ((seed, _), m) in row.scenes.iter().zip(runs) {
            let _ = writeln!(out, "{},{seed},{}", row.name, m.csv_fields());
        }
    }
    out
}

/// The step verdicts of archives of one step protocol (step at `step_time` s): the
/// per-run CSV of [`csv`] (row = the archive's path), then a line of counts with the
/// melt fraction's 95 % Wilson interval.
pub fn measure_archives(archives: &[PathBuf], step_time: f64) -> Result<String> {
    let mut out = String::from(
        "archive,before_square,before_area,after3_square,after3_area,after8_square,after8_area,end_square,t_liquid,t_crystal,coexistence,shrinks,melts\n",
    );
    let mut all = Vec::new();
    for archive in archives {
        let m = measure(archive, step_time)?;
        let _ = writeln!(out, "{},{}", archive.display(), m.csv_fields());
        all.push(m);
    }
    let _ = writeln!(
        out,
        "# {} runs: coexistence {}, shrinks {}, melts {}",
        all.len(),
        count(all.iter().map(|m| m.coexistence)),
        count(all.iter().map(|m| m.shrinks)),
        count_with_interval(all.iter().map(|m| m.melts)),
    );
    Ok(out)
}

/// What a plan would run: one line per row with its seeds and particle-steps.
pub fn check(plan_path: &Path, only: &[String]) -> Result<String> {
    let rows = plan(plan_path, only)?;
    let mut text = String::new();
    let mut total = 0.0;
    for row in &rows {
        let steps = row.particle_steps * row.scenes.len() as f64;
        total += steps;
        let _ = writeln!(
            text,
            "{:<28} {} seeds × {:.2e} particle-steps = {:.2e}",
            row.name,
            row.scenes.len(),
            row.particle_steps,
            steps
        );
    }
    let _ = writeln!(
        text,
        "{} rows, {total:.2e} particle-steps in all (`simulate check` on the base scene times this machine's cost per particle-step)",
        rows.len(),
    );
    Ok(text)
}

/// Runs a whole plan (or the rows of `only`) into `out`, writing `table.md` and `runs.csv`
/// there after every row. Lines of rows this call does not run are kept from the files
/// already in `out`, so rows run one call at a time (or in separate calls, one after the
/// other) build up one table; every line is in the plan's order.
pub fn study(plan_path: &Path, only: &[String], out: &Path, progress: &dyn Fn(&str)) -> Result<()> {
    let all = plan(plan_path, &[])?;
    let order: Vec<String> = all.iter().map(|r| r.name.clone()).collect();
    known_rows(plan_path, &order, only)?;
    let rows: Vec<Row> = all
        .into_iter()
        .filter(|r| only.is_empty() || only.contains(&r.name))
        .collect();
    let table_path = out.join("table.md");
    let csv_path = out.join("runs.csv");
    let old_table = std::fs::read_to_string(&table_path).unwrap_or_default();
    let old_csv = std::fs::read_to_string(&csv_path).unwrap_or_default();
    let mut results = Vec::new();
    for row in rows {
        let measures = run_row(&row, out, progress)?;
        results.push((row, measures));
        // Written after every row, so a long study shows its rows as they come.
        let ran: Vec<&str> = results.iter().map(|(r, _)| r.name.as_str()).collect();
        std::fs::write(
            &table_path,
            merge_lines(&old_table, &table(&results), 2, &order, &ran, '|'),
        )?;
        std::fs::write(
            &csv_path,
            merge_lines(&old_csv, &csv(&results), 1, &order, &ran, ','),
        )?;
    }
    let by_name: BTreeMap<_, _> = results
        .iter()
        .map(|(r, m)| (r.name.clone(), m.len()))
        .collect();
    progress(&format!("{} rows done: {by_name:?}", results.len()));
    Ok(())
}

/// The row a line of the table (`| name | …`) or of the CSV (`name,seed,…`) belongs to.
fn line_row(line: &str, sep: char) -> &str {
    let line = if sep == '|' {
        line.trim_start_matches('|')
    } else {
        line
    };
    line.split(sep).next().unwrap_or("").trim()
}

/// `new` (its first `header` lines, then its rows) with the rows of `old` that this call
/// did not run (`ran`) put back; every row's lines in the plan's `order`, and lines of
/// rows no longer in the plan kept at the end.
fn merge_lines(
    old: &str,
    new: &str,
    header: usize,
    order: &[String],
    ran: &[&str],
    sep: char,
) -> String {
    let mut by_row: BTreeMap<String, Vec<&str>> = BTreeMap::new();
    let old_rows = old.lines().skip(header).filter(|l| !l.trim().is_empty());
    let kept = old_rows.filter(|l| !ran.contains(&line_row(l, sep)));
    for line in kept.chain(new.lines().skip(header)) {
        by_row
            .entry(line_row(line, sep).to_owned())
            .or_default()
            .push(line);
    }
    let mut text: String = new.lines().take(header).map(|l| format!("{l}\n")).collect();
    for name in order {
        for line in by_row.remove(name).unwrap_or_default() {
            text.push_str(line);
            text.push('\n');
        }
    }
    for line in by_row.into_values().flatten() {
        text.push_str(line);
        text.push('\n');
    }
    text
}

#[cfg(test)]
mod tests {
    use super::wilson_interval;

    /// Reference values from the closed form, as tabulated by Newcombe (1998), table I
    /// (method 3): 0/10 → [0, 0.2775], 1/10 → [0.0179, 0.4042], 3/10 → [0.1078, 0.6032];
    /// and the symmetric 3/3 ↔ 0/3.
    #[test]
    fn the_wilson_interval_matches_tabulated_values() {
        let close = |(lo, hi): (f64, f64), (elo, ehi): (f64, f64)| {
            assert!(
                (lo - elo).abs() < 5e-4 && (hi - ehi).abs() < 5e-4,
                "[{lo}, {hi}] against [{elo}, {ehi}]"
            );
        };
        close(wilson_interval(0, 10), (0.0, 0.2775));
        close(wilson_interval(1, 10), (0.0179, 0.4042));
        close(wilson_interval(3, 10), (0.1078, 0.6032));
        let (lo, hi) = wilson_interval(3, 3);
        let (lo0, hi0) = wilson_interval(0, 3);
        assert!((lo - (1.0 - hi0)).abs() < 1e-12 && (hi - (1.0 - lo0)).abs() < 1e-12);
        assert_eq!(wilson_interval(0, 0), (0.0, 1.0));
    }
}
