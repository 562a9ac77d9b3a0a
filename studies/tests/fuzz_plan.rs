//! Fuzzing the study plan of `studies model` (`studies::model::plan`, which
//! `studies model --check` prints and `studies model` runs): plans whose base scene,
//! seeds, `[common]` keys and rows (names, `set`, `unset`, their own seeds) hold extreme
//! or ill-typed values, the real plan `data/studies/model-study.toml` with random
//! characters changed, inserted or removed, and random text. Reading must give the rows
//! or an error, never a panic; an accepted plan has at most `MAX_RUNS` runs, rows of
//! distinct names and seeds, and every run's scene resolves with bounded counts.
//! Nothing but the plan file itself is written. Short in CI; scale it with
//! `VLAYER_FUZZ_CASES` (see docs/hardening.md for the long run).

#[path = "../../simulate/tests/fuzz_common/mod.rs"]
mod fuzz_common;

use fuzz_common::{
    any_value, check_scene, config, edits, mutate, plausible_override, real_key,
    scratch_with_scenes, value,
};
use proptest::prelude::*;
use simulate::scene::{Protocol, Scene};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

const PLAN: &str = include_str!("../../data/studies/model-study.toml");

/// The real plan's head: its comments, base, seeds, `[common]` and first three rows (9
/// runs; the whole plan resolves about 90 scenes, too slow a case for CI).
fn plan_head() -> &'static str {
    let fourth = PLAN.match_indices("[[row]]").nth(3).unwrap().0;
    &PLAN[..fourth]
}

/// This test run's scratch directory: `scenes/` (a copy of `data/scenes/`) beside
/// `studies/`, where each case's plan is written, so that `base = "../scenes/…"`
/// resolves.
fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| scratch_with_scenes("fuzz-plan", "studies"))
}

/// Reads `text` as a study plan (rows `only`, all if empty) and checks what an accepted
/// plan promises; returns whether it was accepted.
fn check_plan(text: &str, only: &[String]) -> bool {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    let path = scratch().join("studies").join(format!("case-{k}.toml"));
    std::fs::write(&path, text).unwrap();
    let rows = match studies::model::plan(&path, only) {
        Ok(rows) => rows,
        Err(e) => {
            let _ = std::fs::remove_file(&path);
            assert!(!format!("{e:#}").is_empty());
            return false;
        }
    };
    // What `studies model --check` prints, from the same plan.
    let check = studies::model::check(&path, only);
    let _ = std::fs::remove_file(&path);
    assert!(!rows.is_empty());
    let runs: usize = rows.iter().map(|r| r.scenes.len()).sum();
    assert!(runs <= studies::model::MAX_RUNS, "{runs} runs");
    let mut names: Vec<&str> = rows.iter().map(|r| r.name.as_str()).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), rows.len(), "a row name twice");
    for row in &rows {
        assert!(!row.scenes.is_empty());
        if !only.is_empty() {
            assert!(only.contains(&row.name));
        }
        let mut seeds: Vec<u64> = row.scenes.iter().map(|(s, _)| *s).collect();
        seeds.sort();
        seeds.dedup();
        assert_eq!(
            seeds.len(),
            row.scenes.len(),
            "a seed twice in {}",
            row.name
        );
        assert!(row.step_time.is_finite() && row.step_time > 0.0);
        assert!(row.particle_steps.is_finite() && row.particle_steps > 0.0);
        for (seed, text) in &row.scenes {
            let scene = Scene::from_toml(text, "run scene").unwrap();
            check_scene(&scene);
            assert_eq!(scene.initial.seed, *seed);
            assert!(matches!(scene.protocol, Protocol::Step { .. }));
        }
    }
    let report = check.unwrap();
    assert_eq!(report.lines().count(), rows.len() + 1, "{report}");
    true
}

/// Keys of `[common]` and of a row's `set`: scene keys quoted or as TOML dotted keys,
/// misspelt keys, keys with empty parts, and any text.
fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => real_key().prop_map(|k| format!("\"{k}\"")),
        2 => real_key(),
        1 => Just("\"initial.seed\"".to_string()),
        1 => real_key().prop_map(|k| format!("\"{k}x\"")),
        1 => real_key().prop_map(|k| format!("\"{}\"", k.replace('.', ".."))),
        1 => real_key().prop_map(|k| format!("\"{k}.\"")),
        1 => "\\PC{0,20}".prop_map(|k| format!("{k:?}")),
        1 => (1usize..3000).prop_map(|n| format!("\"{}\"", "a.".repeat(n))),
    ]
}

/// A list of seeds (or not a list).
fn seeds() -> impl Strategy<Value = String> {
    prop_oneof![
        20 => Just("[1]".to_string()),
        2 => Just("[1, 2]".to_string()),
        1 => Just("[]".to_string()),
        1 => Just("[3, 3]".to_string()),
        1 => Just("[-1]".to_string()),
        1 => Just("[9223372036854775807, 0]".to_string()),
        1 => Just("[18446744073709551615]".to_string()),
        1 => Just("[1.5]".to_string()),
        1 => (0usize..3).prop_map(|n| format!("[{}]", (0..studies::model::MAX_RUNS + 1 + n).map(|i| i.to_string()).collect::<Vec<_>>().join(","))),
        2 => prop::collection::vec(any_value(), 0..3).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => any_value(),
    ]
}

/// A row name: distinct, colliding once made a directory, or not a string at all.
fn name() -> impl Strategy<Value = String> {
    prop_oneof![
        16 => "[a-z0-9]{1,8}".prop_map(|s| format!("\"{s}\"")),
        1 => Just("\"reference\"".to_string()),
        1 => Just("\"A b\"".to_string()),
        1 => Just("\"a-b\"".to_string()),
        1 => Just("\"\"".to_string()),
        1 => "\\PC{0,20}".prop_map(|s| format!("{s:?}")),
        1 => (0usize..20_000).prop_map(|n| format!("\"{}\"", "n".repeat(n))),
        1 => value(),
    ]
}

#[derive(Debug, Clone)]
struct RowSpec {
    name: Option<String>,
    what: Option<String>,
    set: Vec<(String, String)>,
    unset: Option<String>,
    seeds: Option<String>,
    junk: Option<(String, String)>,
}

fn row() -> impl Strategy<Value = RowSpec> {
    let unset = prop_oneof![
        Just("[\"contact.damping\"]".to_string()),
        Just("[\"contact.contact_time\"]".to_string()),
        Just("[\"contact\"]".to_string()),
        Just("[\"nothing.here\"]".to_string()),
        Just("[\"\"]".to_string()),
        Just("[\"protocol.kind\"]".to_string()),
        real_key().prop_map(|k| format!("[\"{k}\"]")),
        any_value(),
    ];
    (
        prop::option::weighted(0.95, name()),
        prop::option::weighted(
            0.95,
            prop_oneof![8 => Just("\"x\"".to_string()), 1 => value()],
        ),
        prop::collection::vec(
            prop_oneof![
                1 => (key(), any_value()),
                4 => plausible_override().prop_map(|(k, v)| (format!("\"{k}\""), v)),
            ],
            0..2,
        ),
        prop::option::weighted(0.1, unset),
        prop::option::weighted(0.1, seeds()),
        prop::option::weighted(0.05, ("[a-z]{1,8}", any_value())),
    )
        .prop_map(|(name, what, set, unset, seeds, junk)| RowSpec {
            name,
            what,
            set,
            unset,
            seeds,
            junk,
        })
}

#[derive(Debug, Clone)]
struct PlanSpec {
    base: Option<String>,
    seeds: Option<String>,
    common: Vec<(String, String)>,
    /// Whether `[common]` holds the step protocol (a plan without one is refused).
    step: bool,
    rows: Vec<RowSpec>,
    only: Vec<String>,
}

fn plan_spec() -> impl Strategy<Value = PlanSpec> {
    let base = prop_oneof![
        24 => Just("\"../scenes/quick.toml\"".to_string()),
        2 => Just("\"../scenes/steel.toml\"".to_string()),
        1 => Just("\"/dev/zero\"".to_string()),
        1 => Just("\"../scenes\"".to_string()),
        1 => Just("\"../scenes/none.toml\"".to_string()),
        1 => Just("\"\"".to_string()),
        1 => value(),
    ];
    let only = prop_oneof![
        12 => Just(Vec::new()),
        1 => prop::collection::vec("[a-z0-9]{1,3}", 1..3),
        1 => Just(vec!["reference".to_string()]),
    ];
    (
        prop::option::weighted(0.95, base),
        prop::option::weighted(0.95, seeds()),
        prop::collection::vec(prop_oneof![1 => (key(), any_value()), 4 => plausible_override().prop_map(|(k, v)| (format!("\"{k}\""), v))], 0..2),
        prop::bool::weighted(0.95),
        prop_oneof![1 => Just(Vec::new()), 6 => prop::collection::vec(row(), 1..3)],
        only,
    )
        .prop_map(|(base, seeds, common, step, rows, only)| PlanSpec {
            base,
            seeds,
            common,
            step,
            rows,
            only,
        })
}

fn render(p: &PlanSpec) -> String {
    let mut t = String::new();
    if let Some(v) = &p.base {
        t += &format!("base = {v}\n");
    }
    if let Some(v) = &p.seeds {
        t += &format!("seeds = {v}\n");
    }
    t += "[common]\n";
    if p.step {
        t += "\"protocol.kind\" = \"step\"\n\"protocol.gamma\" = 2.0\n\"protocol.duration\" = 0.4\n\
              \"protocol.gamma_after\" = 3.0\n\"protocol.duration_after\" = 0.3\n\
              \"protocol.settle_min\" = 0.05\n";
    }
    for (k, v) in &p.common {
        t += &format!("{k} = {v}\n");
    }
    for r in &p.rows {
        t += "[[row]]\n";
        if let Some(v) = &r.name {
            t += &format!("name = {v}\n");
        }
        if let Some(v) = &r.what {
            t += &format!("what = {v}\n");
        }
        if let Some(v) = &r.unset {
            t += &format!("unset = {v}\n");
        }
        if let Some(v) = &r.seeds {
            t += &format!("seeds = {v}\n");
        }
        if let Some((k, v)) = &r.junk {
            t += &format!("{k} = {v}\n");
        }
        if !r.set.is_empty() {
            let pairs: Vec<String> = r.set.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            t += &format!("set = {{ {} }}\n", pairs.join(", "));
        }
    }
    t
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn extreme_values_in_a_study_plan_never_panic(p in plan_spec()) {
        check_plan(&render(&p), &p.only);
    }

    #[test]
    fn a_mutated_study_plan_never_panics(
        edits in edits(8),
    ) {
        check_plan(&mutate(plan_head(), &edits), &[]);
    }

    #[test]
    fn random_text_as_a_study_plan_never_panics(text in "\\PC{0,400}") {
        check_plan(&text, &[]);
    }
}

/// The generated plans are both accepted and refused, so the property checks accepted
/// plans too; the real plan is accepted as it is.
#[test]
fn the_generated_plans_are_both_accepted_and_refused() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut accepted, mut refused) = (0, 0);
    for _ in 0..120 {
        let p = plan_spec().new_tree(&mut runner).unwrap().current();
        if check_plan(&render(&p), &p.only) {
            accepted += 1;
        } else {
            refused += 1;
        }
    }
    eprintln!("accepted {accepted}, refused {refused}");
    assert!(
        accepted >= 5 && refused >= 20,
        "accepted {accepted}, refused {refused}"
    );
    assert!(check_plan(PLAN, &[]) && check_plan(plan_head(), &[]));
}
