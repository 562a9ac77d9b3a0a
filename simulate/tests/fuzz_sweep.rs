//! Fuzzing the sweep-file reader and its expansion (what `simulate sweep --check` does
//! before it times the engine): sweep files whose base scene, seeds, `[set]` keys, axes,
//! `[[zip]]` groups and `[slurm]` table hold extreme or ill-typed values (among them
//! products of runs beyond the cap), the real sweep files of `data/sweeps/` with random
//! characters changed, inserted or removed, and random text. Reading must give a sweep
//! or an error, never a panic; an accepted sweep counts at most `MAX_RUNS` runs (a
//! larger one is refused before anything is built), and its runs expand to valid scenes
//! with bounded counts, or to an error naming the runs. Nothing but the sweep file
//! itself is written (no sweep directory). Short in CI; scale it with
//! `VLAYER_FUZZ_CASES` (see docs/hardening.md for the long run).

mod fuzz_common;

use fuzz_common::{
    any_value, check_scene, config, edits, mutate, plausible_override, real_key,
    scratch_with_scenes, value,
};
use proptest::prelude::*;
use simulate::overrides::Override;
use simulate::scene::{DocDefault, KEYS};
use simulate::sweep::slurm::{self, SlurmOptions};
use simulate::sweep::spec::{MAX_RUNS, SEED_KEY};
use simulate::sweep::{Sweep, SweepDir, SweepError, cost, manifest_csv};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// The real sweep files, each as `data/sweeps/` has it.
const SWEEPS: &[&str] = &[
    include_str!("../../data/sweeps/tiny.toml"),
    include_str!("../../data/sweeps/timestep.toml"),
    include_str!("../../data/sweeps/plates-check.toml"),
    include_str!("../../data/sweeps/melting-line.toml"),
    include_str!("../../data/sweeps/melting-line-6000.toml"),
    include_str!("../../data/sweeps/paper.toml"),
    include_str!("../../data/sweeps/reference.toml"),
    include_str!("../../data/sweeps/standard-model.toml"),
];

/// Most runs a case expands (each resolves a scene); a larger accepted sweep is only
/// counted, which keeps a case short.
const EXPANDED: usize = 64;

/// This test run's scratch directory: `scenes/` (a copy of `data/scenes/`) beside
/// `sweeps/`, where each case's sweep file is written, so that the real files'
/// `scene = "../scenes/…"` resolve.
fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| scratch_with_scenes("fuzz-sweep", "sweeps"))
}

/// Reads `text` as a sweep file with the command-line overrides `extra`, as
/// `simulate sweep --check` does (without timing the engine): every accepted sweep is
/// counted, expanded if small, and its `[slurm]` table read and turned into a script.
fn check_sweep(text: &str, extra: &[Override]) {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    let path = scratch().join("sweeps").join(format!("case-{k}.toml"));
    std::fs::write(&path, text).unwrap();
    let read = Sweep::from_file(&path, extra);
    let _ = std::fs::remove_file(&path);
    let sweep = match read {
        Ok(sweep) => sweep,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            return;
        }
    };
    let keys = sweep.keys();
    let mut unique = keys.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), keys.len(), "a key swept twice: {keys:?}");
    assert!(
        sweep.fixed.iter().all(|o| !keys.contains(&o.key)),
        "a swept key is also set"
    );
    match sweep.runs() {
        Some(n) if n <= MAX_RUNS => {
            assert_eq!(sweep.checked_runs(MAX_RUNS).unwrap(), n);
            if n > EXPANDED {
                return;
            }
            match sweep.expand(MAX_RUNS) {
                Ok(runs) => {
                    assert_eq!(runs.len(), n);
                    for r in &runs {
                        check_scene(&r.scene);
                        let steps = cost::particle_steps(r);
                        assert!(steps.is_finite() && steps > 0.0, "{steps}");
                        assert_eq!(r.values.len(), keys.len());
                    }
                    let manifest = manifest_csv(&sweep, &runs);
                    assert_eq!(manifest.lines().count(), n + 1);
                }
                Err(SweepError::Scenes { runs, failures, .. }) => {
                    assert_eq!(runs, n);
                    assert!(!failures.is_empty() && failures.len() <= n);
                }
                Err(e) => panic!("a counted sweep of {n} runs failed to expand: {e}"),
            }
        }
        n => {
            // Refused before anything is built, naming the count.
            let e = sweep.expand(MAX_RUNS).unwrap_err();
            assert!(
                matches!(e, SweepError::TooManyRuns { .. }),
                "{n:?} runs: {e}"
            );
            assert!(sweep.checked_runs(MAX_RUNS).is_err());
        }
    }
    if let Some(t) = &sweep.slurm
        && let Ok(options) = SlurmOptions::from_table(t, &path)
    {
        // The script is a string; nothing is written or submitted.
        let dir = SweepDir::new(scratch().join("out"));
        let _ = slurm::script(
            &dir,
            Path::new("/opt/vlayer/simulate"),
            &[0, 1, 2, 5],
            &options,
        );
    }
}

/// Keys of `[set]`, `[axes]` and `[[zip]]`: scene keys (quoted, or as TOML dotted keys),
/// the seeds' key, the key tiny.toml sweeps, misspelt keys and any text.
fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => real_key().prop_map(|k| format!("\"{k}\"")),
        2 => real_key(),
        1 => Just(format!("\"{SEED_KEY}\"")),
        1 => Just("\"contact.damping\"".to_string()),
        1 => real_key().prop_map(|k| format!("\"{k}x\"")),
        1 => "\\PC{1,20}".prop_map(|k| format!("{k:?}")),
        1 => (1usize..5000).prop_map(|n| format!("\"{}\"", "a.".repeat(n))),
    ]
}

/// A list of values, or (sometimes) something that is not a list.
fn list() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => prop::collection::vec(any_value(), 1..3).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => Just("[]".to_string()),
        1 => Just("[1, 1.0]".to_string()),
        1 => Just("[150.0, 1.5e2]".to_string()),
        1 => any_value(),
    ]
}

/// Lines of a `[slurm]` table.
fn slurm_line() -> impl Strategy<Value = String> {
    let k = prop_oneof![
        Just("partition"),
        Just("time"),
        Just("mem"),
        Just("account"),
        Just("cpus_per_task"),
        Just("throttle"),
        Just("signal_seconds"),
        Just("setup"),
        Just("extra"),
        Just("nodes"),
    ];
    let v = prop_oneof![
        3 => any_value(),
        1 => prop::collection::vec("\\PC{0,20}", 0..3)
            .prop_map(|v| format!("[{}]", v.iter().map(|s| format!("{s:?}")).collect::<Vec<_>>().join(", "))),
        1 => Just("\"1-00:00:00\"".to_string()),
        1 => Just("\"2G\"".to_string()),
        1 => Just("4294967301".to_string()),
        1 => Just("[\"--exclusive\", \"--gres=gpu:1\"]".to_string()),
    ];
    (k, v).prop_map(|(k, v)| format!("{k} = {v}"))
}

/// `n` axes of 11 distinct values each, on keys tiny.toml neither sets nor sweeps: a
/// product beyond the cap (2 seeds × 2 dampings × 11⁵ > 10⁵).
fn wide_axes(n: usize) -> String {
    let taken = [
        "contact.damping",
        "particles.count",
        "integration.steps_per_contact",
    ];
    KEYS.iter()
        .filter(|k| matches!(k.default, DocDefault::Number(_)))
        .filter(|k| !taken.contains(&k.key) && !k.key.starts_with("protocol."))
        .take(n)
        .map(|k| {
            let values: Vec<String> = (1..=11).map(|i| format!("{}.5", i)).collect();
            format!("\"{}\" = [{}]\n", k.key, values.join(", "))
        })
        .collect()
}

/// A sweep file built from tiny.toml's parts, each of them possibly replaced or extended
/// by generated ones.
#[derive(Debug, Clone)]
struct Spec {
    scene: Option<String>,
    seeds: Option<String>,
    top: Vec<(String, String)>,
    set: Vec<(String, String)>,
    axes: Vec<(String, String)>,
    wide: usize,
    zips: Vec<Vec<(String, String)>>,
    slurm: Option<Vec<String>>,
    extra: Vec<String>,
}

fn spec() -> impl Strategy<Value = Spec> {
    let scene = prop::option::weighted(
        0.95,
        prop_oneof![
            24 => Just("\"../scenes/ramp.toml\"".to_string()),
            2 => Just("\"../scenes/quick.toml\"".to_string()),
            1 => Just("\"../scenes/paper.toml\"".to_string()),
            1 => Just("\"/dev/zero\"".to_string()),
            1 => Just("\"../scenes\"".to_string()),
            1 => Just("\"../scenes/none.toml\"".to_string()),
            1 => Just("\"../sweeps\"".to_string()),
            1 => Just("\"\"".to_string()),
            1 => value(),
        ],
    );
    let seeds = prop::option::weighted(
        0.9,
        prop_oneof![
            16 => Just("[1, 2]".to_string()),
            1 => Just("[1, 1]".to_string()),
            1 => Just("[0, 9223372036854775807, -9223372036854775808]".to_string()),
            2 => list(),
        ],
    );
    let top_key = prop_oneof![
        Just("scene".to_string()),
        Just("seeds".to_string()),
        Just("set".to_string()),
        Just("axes".to_string()),
        Just("zip".to_string()),
        Just("slurm".to_string()),
        "[a-z]{1,8}",
    ];
    (
        (
            scene,
            seeds,
            prop_oneof![
                9 => Just(Vec::new()),
                1 => prop::collection::vec((top_key, any_value()), 1..3),
            ],
        ),
        prop::collection::vec(
            prop_oneof![
                1 => (key(), any_value()),
                3 => plausible_override().prop_map(|(k, v)| (format!("\"{k}\""), v)),
            ],
            0..3,
        ),
        prop::collection::vec(
            prop_oneof![
                1 => (key(), list()),
                3 => plausible_override().prop_map(|(k, v)| (format!("\"{k}\""), format!("[{v}]"))),
            ],
            0..3,
        ),
        prop_oneof![9 => Just(0usize), 1 => 5usize..8],
        prop_oneof![4 => Just(Vec::new()), 1 => prop::collection::vec(prop::collection::vec((key(), list()), 0..3), 1..3)],
        prop::option::weighted(0.8, prop::collection::vec(slurm_line(), 0..3)),
        prop::collection::vec(
            (real_key(), any_value()).prop_map(|(k, v)| format!("{k}={v}")),
            0..2,
        ),
    )
        .prop_map(|((scene, seeds, top), set, axes, wide, zips, slurm, extra)| Spec {
            scene,
            seeds,
            top,
            set,
            axes,
            wide,
            zips,
            slurm,
            extra,
        })
}

fn render(s: &Spec) -> String {
    let mut t = String::new();
    if let Some(v) = &s.scene {
        t += &format!("scene = {v}\n");
    }
    if let Some(v) = &s.seeds {
        t += &format!("seeds = {v}\n");
    }
    for (k, v) in &s.top {
        t += &format!("{k} = {v}\n");
    }
    t += "[set]\n\"particles.count\" = 500\n\"integration.steps_per_contact\" = 20\n\
          \"protocol.gamma\" = 1.8\n\"protocol.gamma_end\" = 2.6\n\"protocol.gamma_step\" = 0.4\n\
          \"protocol.settle_min\" = 0.5\n\"protocol.settle_max\" = 1.0\n\"protocol.measure\" = 1.0\n";
    for (k, v) in &s.set {
        t += &format!("{k} = {v}\n");
    }
    t += "[axes]\n\"contact.damping\" = [150.0, 250.0]\n";
    for (k, v) in &s.axes {
        t += &format!("{k} = {v}\n");
    }
    t += &wide_axes(s.wide);
    for group in &s.zips {
        t += "[[zip]]\n";
        for (k, v) in group {
            t += &format!("{k} = {v}\n");
        }
    }
    if let Some(lines) = &s.slurm {
        t += "[slurm]\n";
        for l in lines {
            t += &format!("{l}\n");
        }
    }
    t
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn extreme_values_in_a_sweep_file_never_panic(s in spec()) {
        let extra: Vec<Override> = s.extra.iter().filter_map(|t| Override::parse(t).ok()).collect();
        check_sweep(&render(&s), &extra);
    }

    #[test]
    fn mutated_sweep_files_never_panic(
        which in any::<prop::sample::Index>(),
        edits in edits(8),
    ) {
        check_sweep(&mutate(SWEEPS[which.index(SWEEPS.len())], &edits), &[]);
    }

    #[test]
    fn random_text_as_a_sweep_file_never_panics(text in "\\PC{0,400}") {
        check_sweep(&text, &[]);
    }
}

/// The generated sweep files reach every outcome the property checks: sweeps that
/// expand to valid runs, sweeps whose runs the scene validator refuses, sweeps refused
/// for too many runs before anything is built, and files the reader refuses.
#[test]
fn the_generated_sweeps_reach_every_outcome() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut expanded, mut invalid, mut too_many, mut refused) = (0, 0, 0, 0);
    for k in 0..300 {
        let s = spec().new_tree(&mut runner).unwrap().current();
        let path = scratch().join("sweeps").join(format!("outcomes-{k}.toml"));
        std::fs::write(&path, render(&s)).unwrap();
        match Sweep::from_file(&path, &[]) {
            Ok(sweep) => match sweep.expand(MAX_RUNS) {
                Ok(_) => expanded += 1,
                Err(SweepError::Scenes { .. }) => invalid += 1,
                Err(SweepError::TooManyRuns { .. }) => too_many += 1,
                Err(e) => panic!("{e}"),
            },
            Err(_) => refused += 1,
        }
        let _ = std::fs::remove_file(&path);
    }
    assert!(
        expanded > 5 && invalid > 5 && too_many > 0 && refused > 50,
        "expanded {expanded}, invalid runs {invalid}, too many runs {too_many}, refused {refused}"
    );
    // The real sweep files read and expand as they are.
    for (i, text) in SWEEPS.iter().enumerate() {
        let path = scratch().join("sweeps").join(format!("real-{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let sweep = Sweep::from_file(&path, &[]).unwrap();
        assert!(sweep.expand(MAX_RUNS).is_ok(), "{text}");
        let _ = std::fs::remove_file(&path);
    }
}
