//! `analyze sweep DIR -o OUT`: every finished run of a sweep directory (its layout is
//! `schemas::sweep_dir`'s) analysed with the same pipeline as `analyze run` (its ramp levels
//! and Lindemann ratios), merged into one tidy table with the swept values of the
//! manifest, a per-run summary with the nucleation and melting Γ, and a phase-diagram
//! figure.
//!
//! Runs are analysed in parallel (rayon, one run per task; each run's result does not
//! depend on the thread count) and incrementally: a run's results are cached in
//! `OUT/runs/<id>.parquet` (its level rows) and `OUT/runs/<id>.json` (its summary and
//! the key it was made from: the name, size and modification time of every archive of
//! its chain, and the analysis options). A run whose key is unchanged is not read again.
//!
//! Outputs: `OUT/levels.{parquet,csv}` (one row per run × Γ level), `OUT/runs.{parquet,
//! csv}` (one row per run of the manifest, with its state), `OUT/phase_diagram.{png,svg}`.
//!
//! Every archive of every run is checked for damage first
//! (`schemas::sweep_dir::check_chain`). A run with a damaged or unreadable archive, or
//! whose analysis fails, is left out and listed in [`SweepReport::bad`] (and in the
//! `state` and `problem` columns of the runs table); the other runs are merged all the
//! same. A cache file that does not read (cut short, overwritten) is rebuilt from the
//! run's archives, with a note in [`SweepReport::notes`].

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

use polars::prelude::*;
use rayon::prelude::*;
use schemas::sweep_dir::{ChainCheck, SweepDir, brief_reason, check_chain};
use schemas::{ArchiveReader, EventKind, Message, ReadError, RunState};
use serde::{Deserialize, Serialize};

use crate::analyses::AnalysisOptions;
use crate::analyses::lindemann::table::lindemann_table;
use crate::analyses::ramp::table::ramp_table;
use crate::error::{Error, Result};
use crate::pipeline::analyze_run;
use crate::plot::{PhaseSeries, plot_phase_diagram};
use crate::ramp::{check_transition_threshold, transition_gammas};
use crate::table::write_table;

/// The tables whose columns a sweep's level rows hold (the meanings its files state).
const LEVEL_TABLES: &[&str] = &["ramp", "lindemann"];

/// Options of a sweep analysis.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The analysis of each run (as `analyze run`).
    pub run: AnalysisOptions,
    /// Mean A_c/A_p above which a level counts as crystalline (nucleation/melting Γ).
    pub transition_threshold: f64,
    /// The swept key on the phase diagram's x axis (default: the first numeric swept key
    /// other than particles.count and initial.seed).
    pub x_key: Option<String>,
    pub plots: bool,
}

/// The cached summary of one analysed run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// What the cache was made from.
    pub key: String,
    pub particles: u64,
    pub levels: usize,
    pub nucleation_gamma: Option<f64>,
    pub melting_gamma: Option<f64>,
    pub frames_read: u64,
    pub warnings: Vec<String>,
}

/// What a sweep analysis did.
#[derive(Debug, Clone, Default)]
pub struct SweepReport {
    /// Runs analysed now.
    pub analysed: Vec<String>,
    /// Runs whose cached results were still valid.
    pub cached: Vec<String>,
    /// Runs not analysed, with their state (pending, interrupted, …).
    pub skipped: Vec<(String, String)>,
    /// Runs that could not be used: a damaged or unreadable archive, or an analysis
    /// that failed. They are left out of the tables; the other runs are merged.
    pub bad: Vec<BadRun>,
    /// What the user should know although nothing failed (a cache file rebuilt).
    pub notes: Vec<String>,
    pub written: Vec<PathBuf>,
}

/// A run left out of a sweep analysis because it could not be used.
#[derive(Debug, Clone, PartialEq)]
pub struct BadRun {
    pub id: String,
    /// The file at fault (the damaged archive; the run's last archive when its
    /// analysis failed).
    pub file: PathBuf,
    /// Its state in the runs table: `damaged`, `unreadable` or `analysis failed`.
    pub state: String,
    pub reason: String,
}

impl std::fmt::Display for BadRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "run {} ({}): {}: {}",
            self.id,
            self.state,
            self.file.display(),
            self.reason
        )
    }
}

/// One run's level table, read back from its cache file.
fn read_levels(path: &Path) -> Result<DataFrame> {
    let file = std::fs::File::open(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })?;
    ParquetReader::new(file)
        .finish()
        .map_err(|source| Error::Table {
            table: path.display().to_string(),
            source,
        })
}

fn sweep_err(path: &Path, reason: impl ToString) -> Error {
    Error::Sweep {
        path: path.to_owned(),
        reason: reason.to_string(),
    }
}

/// The analyzer build that computes the results: the running executable's size and
/// modification time (an analyzer rebuilt with other code is another build, and the
/// crate's version does not change with every commit). Empty if the executable cannot be
/// found, in which case no cached result is reused.
fn build_identity() -> Option<String> {
    let exe = std::env::current_exe().ok()?;
    let m = std::fs::metadata(&exe).ok()?;
    let mtime = m
        .modified()
        .ok()?
        .duration_since(std::time::UNIX_EPOCH)
        .ok()?
        .as_nanos();
    Some(format!(
        "analyze {} built {}:{mtime};",
        env!("CARGO_PKG_VERSION"),
        m.len()
    ))
}

/// The cache key of a run: the analyzer build ([`build_identity`]), its archives'
/// names, sizes and modification times, and the options (their `Debug` text: every
/// field, numbers in shortest round-trip form) with the threshold. A cached result made
/// by another build of the analyzer, which may compute differently, is not reused.
fn cache_key(chain: &[PathBuf], options: &SweepOptions) -> Result<String> {
    let mut key = match build_identity() {
        Some(id) => id,
        // No identity: a key no earlier cache holds (the run is analysed again).
        None => format!("unknown build {:?};", std::time::SystemTime::now()),
    };
    for p in chain {
        let m = std::fs::metadata(p).map_err(|source| Error::Io {
            path: p.clone(),
            source,
        })?;
        let mtime = m
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_nanos());
        let name = p.file_name().unwrap_or_default().to_string_lossy();
        key.push_str(&format!("{name}:{}:{mtime};", m.len()));
    }
    key.push_str(&format!(
        "{:?};threshold={}",
        options.run, options.transition_threshold
    ));
    Ok(key)
}

/// The protocol stages whose steady state was reached (a `steady_state_reached` event).
fn steady_stages(chain: &[PathBuf]) -> Result<HashSet<u32>> {
    let mut stages = HashSet::new();
    for p in chain {
        for m in ArchiveReader::open(p)?.messages()? {
            match m {
                Ok(Message::Event(e)) if e.kind == EventKind::SteadyStateReached.code() => {
                    stages.insert(e.stage);
                }
                Ok(_) => {}
                Err(ReadError::Truncated { .. }) => break,
                Err(e) => return Err(e.into()),
            }
        }
    }
    Ok(stages)
}

/// Analyses one run and writes its cache files.
fn analyse_one(
    chain: &[PathBuf],
    key: String,
    options: &SweepOptions,
    table_path: &Path,
    json_path: &Path,
) -> Result<RunResult> {
    let analysis = analyze_run(chain, &options.run, |_| {})?;
    let steady = steady_stages(chain)?;
    let levels = &analysis.levels;
    let mut df = ramp_table(levels, &options.run.phase)?;
    // Without the `lindemann` analysis, its columns are nulls.
    let not_run = vec![Err(String::new()); levels.len()];
    let ratios = (analysis.results.lindemann.as_ref()).map_or(&not_run, |r| &r.levels);
    let lindemann = lindemann_table(levels, ratios)?;
    let table = |source| Error::Table {
        table: table_path.display().to_string(),
        source,
    };
    for name in [
        "lindemann_classic",
        "lindemann_relative",
        "lindemann_classic_all",
        "lindemann_relative_all",
        "lindemann_classic_layer",
        "lindemann_classic_all_layer",
        "population_share",
    ] {
        let c = lindemann.column(name).map_err(table)?.clone();
        df.with_column(c).map_err(table)?;
    }
    let flags: Vec<bool> = levels
        .iter()
        .map(|l| l.stage.is_some_and(|s| steady.contains(&s)))
        .collect();
    df.with_column(Column::new("steady".into(), flags))
        .map_err(table)?;
    write_table(&mut df, table_path, LEVEL_TABLES)?;
    let (nucleation, melting) = transition_gammas(levels, options.transition_threshold);
    let result = RunResult {
        key,
        particles: analysis.geometry.count.ok_or_else(|| Error::Scene {
            path: chain[0].clone(),
            reason: "has no `count`".into(),
        })?,
        levels: levels.len(),
        nucleation_gamma: nucleation,
        melting_gamma: melting,
        frames_read: analysis.frames_read,
        warnings: analysis.warnings.clone(),
    };
    let text = serde_json::to_string_pretty(&result).expect("a plain struct serializes");
    crate::partial::write_whole(
        json_path,
        (text + "\n").as_bytes(),
        crate::partial::create_partial,
    )?;
    Ok(result)
}

/// A manifest column as a table column: integers if every value is one, else real
/// numbers if every value is one, else text.
fn manifest_column(name: &str, values: &[&str]) -> Column {
    let integers: Option<Vec<i64>> = values.iter().map(|v| v.parse().ok()).collect();
    let reals: Option<Vec<f64>> = values.iter().map(|v| v.parse().ok()).collect();
    match (integers, reals) {
        (Some(n), _) => Column::new(name.into(), n),
        (None, Some(x)) => Column::new(name.into(), x),
        _ => Column::new(
            name.into(),
            values.iter().map(|v| v.to_string()).collect::<Vec<_>>(),
        ),
    }
}

/// Analyses the sweep in `dir` into `out`.
pub fn analyze_sweep(dir: &Path, out: &Path, options: &SweepOptions) -> Result<SweepReport> {
    options.run.validate()?;
    check_transition_threshold(options.transition_threshold)?;
    let sd = SweepDir::new(dir);
    let (header, rows) = sd
        .read_manifest()
        .map_err(|e| sweep_err(&sd.manifest(), e))?;
    let cache = out.join("runs");
    vlayer_cli::make_dir(&cache).map_err(|source| Error::Io {
        path: cache.clone(),
        source,
    })?;
    let mut report = SweepReport::default();
    // Every chain checked for damage, in parallel (the result is in manifest order).
    let checks: Vec<(Vec<PathBuf>, std::result::Result<ChainCheck, ReadError>)> = rows
        .par_iter()
        .map(|row| {
            let chain = sd.chain(&row[0]);
            let check = check_chain(&chain);
            (chain, check)
        })
        .collect();
    // (id, chain, key) of the finished runs, in manifest order.
    let mut finished = Vec::new();
    let mut states = BTreeMap::new();
    for (row, (chain, check)) in rows.iter().zip(checks) {
        let id = row[0].clone();
        let bad = |file: &Path, state: &str, reason: String| BadRun {
            id: id.clone(),
            file: file.to_owned(),
            state: state.into(),
            reason,
        };
        let state = match check {
            Ok(ChainCheck::Empty) => "pending".to_string(),
            Ok(ChainCheck::Intact(s)) => s.name().to_string(),
            Ok(ChainCheck::Damaged { archive, error, .. }) => {
                let reason = brief_reason(&error, &archive, usize::MAX);
                report.bad.push(bad(&archive, "damaged", reason));
                "damaged".to_string()
            }
            Err(e) => {
                let file = chain.last().cloned().unwrap_or_else(|| sd.run_dir(&id));
                let reason = brief_reason(&e, &file, usize::MAX);
                report.bad.push(bad(&file, "unreadable", reason));
                "unreadable".to_string()
            }
        };
        if state == RunState::Finished.name() {
            let key = cache_key(&chain, options)?;
            finished.push((id.clone(), chain, key));
        } else if !matches!(state.as_str(), "damaged" | "unreadable") {
            report.skipped.push((id.clone(), state.clone()));
        }
        states.insert(id, state);
    }
    let paths = |id: &str| {
        (
            cache.join(format!("{id}.parquet")),
            cache.join(format!("{id}.json")),
        )
    };
    type Analysed = (RunResult, DataFrame);
    let results: Vec<(String, bool, Vec<String>, Result<Analysed>)> = finished
        .par_iter()
        .map(|(id, chain, key)| {
            let (table, json) = paths(id);
            let mut notes = Vec::new();
            let cached = match std::fs::read_to_string(&json) {
                Err(_) => None,
                Ok(text) => match serde_json::from_str::<RunResult>(&text) {
                    Ok(r) => Some(r),
                    Err(e) => {
                        notes.push(format!(
                            "run {id}: the cache file {} does not read ({e}); the run is analysed again",
                            json.display()
                        ));
                        None
                    }
                },
            }
            .filter(|r| &r.key == key && table.is_file());
            let cached = cached.and_then(|r| match read_levels(&table) {
                Ok(df) => Some((r, df)),
                Err(e) => {
                    notes.push(format!(
                        "run {id}: the cache file {} does not read ({}); it is rebuilt from the run's archives",
                        table.display(),
                        vlayer_cli::error_message(&anyhow::Error::new(e))
                    ));
                    None
                }
            });
            match cached {
                Some(r) => (id.clone(), true, notes, Ok(r)),
                None => {
                    let r = analyse_one(chain, key.clone(), options, &table, &json)
                        .and_then(|r| Ok((r, read_levels(&table)?)));
                    (id.clone(), false, notes, r)
                }
            }
        })
        .collect();
    let mut by_id = BTreeMap::new();
    let mut tables = BTreeMap::new();
    for ((id, cached, notes, r), (_, chain, _)) in results.into_iter().zip(&finished) {
        report.notes.extend(notes);
        match r {
            Ok((r, df)) => {
                if cached {
                    report.cached.push(id.clone());
                } else {
                    report.analysed.push(id.clone());
                }
                by_id.insert(id.clone(), r);
                tables.insert(id, df);
            }
            Err(e) => {
                report.bad.push(BadRun {
                    id: id.clone(),
                    file: chain.last().cloned().unwrap_or_else(|| sd.run_dir(&id)),
                    state: "analysis failed".into(),
                    reason: vlayer_cli::error_message(&anyhow::Error::new(e)),
                });
                states.insert(id, "analysis failed".into());
            }
        }
    }
    report
        .bad
        .sort_by_key(|b| rows.iter().position(|r| r[0] == b.id));

    let swept = &header[1..];
    let index_of: BTreeMap<&str, usize> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| (r[0].as_str(), i))
        .collect();
    // The tidy table: one row per run × level.
    let mut levels: Option<DataFrame> = None;
    for (id, _, _) in &finished {
        let Some(df) = tables.remove(id) else {
            continue;
        };
        let (path, _) = paths(id);
        let table = |source| Error::Table {
            table: path.display().to_string(),
            source,
        };
        let row = &rows[index_of[id.as_str()]];
        let n = df.height();
        let mut columns = vec![Column::new("id".into(), vec![id.clone(); n])];
        for (k, name) in swept.iter().enumerate() {
            let v = row.get(k + 1).map_or("", String::as_str);
            columns.push(manifest_column(name, &vec![v; n]));
        }
        let df = DataFrame::new_infer_height(columns)
            .and_then(|ids| ids.hstack(df.columns()))
            .map_err(table)?;
        match levels.as_mut() {
            None => levels = Some(df),
            Some(all) => {
                all.vstack_mut_owned(df).map_err(table)?;
            }
        }
    }
    let write_both =
        |df: &mut DataFrame, name: &str, tables: &[&str], written: &mut Vec<PathBuf>| {
            for ext in ["parquet", "csv"] {
                let path = out.join(format!("{name}.{ext}"));
                write_table(df, &path, tables)?;
                if ext == "csv" {
                    written.push(crate::table::units_sidecar(&path));
                }
                written.push(path);
            }
            Ok::<(), Error>(())
        };
    if let Some(mut df) = levels {
        df.rechunk_mut();
        write_both(&mut df, "levels", LEVEL_TABLES, &mut report.written)?;
    }

    // The per-run summary: every run of the manifest.
    let mut columns = vec![Column::new(
        "id".into(),
        rows.iter().map(|r| r[0].clone()).collect::<Vec<_>>(),
    )];
    for (k, name) in swept.iter().enumerate() {
        let values: Vec<&str> = rows
            .iter()
            .map(|r| r.get(k + 1).map_or("", String::as_str))
            .collect();
        columns.push(manifest_column(name, &values));
    }
    let get = |f: &dyn Fn(&RunResult) -> Option<f64>| -> Vec<Option<f64>> {
        rows.iter().map(|r| by_id.get(&r[0]).and_then(f)).collect()
    };
    let count = |f: &dyn Fn(&RunResult) -> u64| -> Vec<Option<u64>> {
        rows.iter().map(|r| by_id.get(&r[0]).map(f)).collect()
    };
    columns.extend([
        Column::new(
            "state".into(),
            rows.iter()
                .map(|r| states[&r[0]].clone())
                .collect::<Vec<_>>(),
        ),
        Column::new("particles".into(), count(&|r| r.particles)),
        Column::new("levels".into(), count(&|r| r.levels as u64)),
        Column::new("nucleation_gamma".into(), get(&|r| r.nucleation_gamma)),
        Column::new("melting_gamma".into(), get(&|r| r.melting_gamma)),
        Column::new("frames_read".into(), count(&|r| r.frames_read)),
        Column::new(
            "problem".into(),
            rows.iter()
                .map(|r| {
                    report
                        .bad
                        .iter()
                        .find(|b| b.id == r[0])
                        .map_or(String::new(), |b| {
                            format!("{}: {}", b.file.display(), b.reason)
                        })
                })
                .collect::<Vec<_>>(),
        ),
    ]);
    let summary_err = |source| Error::Table {
        table: "runs".into(),
        source,
    };
    let mut summary = DataFrame::new_infer_height(columns).map_err(summary_err)?;
    write_both(&mut summary, "runs", &[], &mut report.written)?;

    if options.plots && !by_id.is_empty() {
        let x_key = match &options.x_key {
            Some(k) if swept.contains(k) => Some(k.clone()),
            Some(k) => {
                return Err(sweep_err(
                    &sd.manifest(),
                    format!(
                        "--x {k}: not a swept key; the swept keys are {}",
                        swept.join(", ")
                    ),
                ));
            }
            None => swept
                .iter()
                .enumerate()
                .find(|(k, name)| {
                    !matches!(name.as_str(), "particles.count" | "initial.seed")
                        && rows.iter().all(|r| r[k + 1].parse::<f64>().is_ok())
                })
                .map(|(_, n)| n.clone()),
        };
        if let Some(x_key) = x_key {
            let col = 1 + swept.iter().position(|k| *k == x_key).expect("found above");
            let mut series: BTreeMap<u64, PhaseSeries> = BTreeMap::new();
            for row in &rows {
                let (Some(r), Ok(x)) = (by_id.get(&row[0]), row[col].parse::<f64>()) else {
                    continue;
                };
                let s = series.entry(r.particles).or_insert_with(|| PhaseSeries {
                    label: format!("N = {}", r.particles),
                    nucleation: Vec::new(),
                    melting: Vec::new(),
                });
                if let Some(g) = r.nucleation_gamma {
                    s.nucleation.push((x, g));
                }
                if let Some(g) = r.melting_gamma {
                    s.melting.push((x, g));
                }
            }
            let series: Vec<PhaseSeries> = series.into_values().collect();
            for ext in ["png", "svg"] {
                let path = out.join(format!("phase_diagram.{ext}"));
                plot_phase_diagram(&series, &x_key, &path)?;
                report.written.push(path);
            }
        }
    }
    Ok(report)
}
