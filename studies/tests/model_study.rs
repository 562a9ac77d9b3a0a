//! `studies model` end to end on a tiny plan: every row and seed is run and measured,
//! the table and the per-run CSV are written, rows run in separate calls build up one
//! table in the plan's order, a second invocation runs nothing again, and a plan with a
//! bad key is refused before anything runs.

use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vlayer-model-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn plan(dir: &std::path::Path, extra: &str) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let base = root.join("data/scenes/quick.toml");
    let text = format!(
        r#"
base = "{}"
seeds = [1, 2]
[common]
"protocol.kind" = "step"
"protocol.gamma" = 2.0
"protocol.duration" = 0.4
"protocol.gamma_after" = 3.0
"protocol.duration_after" = 0.3
"protocol.settle_min" = 0.05
[[row]]
name = "reference"
what = "the quick scene"
[[row]]
name = "frictionless"
what = "μ = 0"
set = {{ "contact.friction" = 0.0 }}
{extra}
"#,
        base.display()
    );
    let path = dir.join("plan.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_tiny_plan_runs_measures_and_resumes() {
    let dir = scratch("tiny");
    let plan = plan(&dir, "");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let log = std::sync::Mutex::new(Vec::new());
    let progress = |m: &str| log.lock().unwrap().push(m.to_owned());
    // The second row first, then the first, each in a call of its own.
    studies::model::study(&plan, &["frictionless".into()], &out, &progress).unwrap();
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert_eq!(
        table.lines().count(),
        3,
        "header, rule and one row:\n{table}"
    );
    studies::model::study(&plan, &["reference".into()], &out, &progress).unwrap();
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert_eq!(
        table.lines().count(),
        4,
        "header, rule and two rows:\n{table}"
    );
    let lines: Vec<&str> = table.lines().collect();
    assert!(
        lines[2].starts_with("| reference | the quick scene | 1, 2 |")
            && lines[3].starts_with("| frictionless | μ = 0 |"),
        "both rows, in the plan's order:\n{table}"
    );
    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    assert!(
        csv.lines().nth(1).unwrap().starts_with("reference,1,"),
        "{csv}"
    );
    for line in csv.lines().skip(1) {
        let before: f64 = line.split(',').nth(2).unwrap().parse().unwrap();
        assert!((0.0..=1.0).contains(&before), "{line}");
    }
    assert_eq!(
        log.lock()
            .unwrap()
            .iter()
            .filter(|m| m.contains("running seed"))
            .count(),
        4
    );
    log.lock().unwrap().clear();
    studies::model::study(&plan, &[], &out, &progress).unwrap();
    assert!(
        log.lock()
            .unwrap()
            .iter()
            .all(|m| !m.contains("running seed")),
        "a second invocation runs nothing: {:?}",
        log.lock().unwrap()
    );
    assert_eq!(std::fs::read_to_string(out.join("runs.csv")).unwrap(), csv);
    assert_eq!(
        std::fs::read_to_string(out.join("table.md")).unwrap(),
        table
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs the study of the tiny plan plus `extra` rows, only `only`, which must fail before
/// anything runs; returns the error's text.
fn refused(name: &str, extra: &str, only: &[&str]) -> String {
    let dir = scratch(name);
    let plan = plan(&dir, extra);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let only: Vec<String> = only.iter().map(|o| o.to_string()).collect();
    let err = studies::model::study(&plan, &only, &out, &|_| {}).unwrap_err();
    assert!(!out.join("reference").exists(), "nothing ran");
    let _ = std::fs::remove_dir_all(&dir);
    format!("{err:#}")
}

#[test]
fn a_bad_row_is_refused_before_anything_runs() {
    let text = refused(
        "bad",
        "[[row]]\nname = \"typo\"\nwhat = \"a misspelt key\"\nset = { \"contact.fricton\" = 0.1 }\n",
        &[],
    );
    assert!(text.contains("fricton") && text.contains("typo"), "{text}");
}

#[test]
fn an_unknown_row_name_is_refused() {
    let text = refused("unknown", "", &["reference", "referense"]);
    assert!(
        text.contains("no row `referense`") && text.contains("rows: reference"),
        "{text}"
    );
}

/// Rows whose directories collide ("A b" and "a-b" both map to `OUT/a-b`), a row given
/// twice, a seed given twice and a seed beyond `initial.seed`'s range (2⁶⁴ − 1 was run
/// as seed −1) are refused before anything runs, whichever rows are selected.
#[test]
fn colliding_rows_and_repeated_or_overlarge_seeds_are_refused() {
    let row =
        |name: &str, extra: &str| format!("[[row]]\nname = \"{name}\"\nwhat = \"x\"\n{extra}");
    let text = refused(
        "collide",
        &format!("{}{}", row("A b", ""), row("a-b", "")),
        &["reference"],
    );
    assert!(
        text.contains("`A b` and `a-b`") && text.contains("directory `a-b`"),
        "{text}"
    );
    // A name or text that would split or misplace its line of table.md or runs.csv
    // (found by fuzz_plan.rs: a `\` typed into a name made it two lines).
    for (name, what, wanted) in [
        (
            "plate\\nrow",
            "x",
            "row name \"plate\\nrow\" must be non-empty, without control characters",
        ),
        ("a,b", "x", "row name \"a,b\" must be non-empty"),
        ("a|b", "x", "row name \"a|b\" must be non-empty"),
        ("", "x", "row name \"\" must be non-empty"),
        ("ok", "two\\nlines", "row `ok`: `what` must be one line"),
    ] {
        let text = refused(
            "names",
            &format!("[[row]]\nname = \"{name}\"\nwhat = \"{what}\"\n"),
            &[],
        );
        assert!(text.contains(wanted), "{text}");
    }
    let text = refused("twice", &row("reference", ""), &[]);
    assert!(text.contains("`reference` is given twice"), "{text}");
    let text = refused("seed-twice", &row("more", "seeds = [3, 4, 3]\n"), &[]);
    assert!(text.contains("row `more`: seed 3 is given twice"), "{text}");
    let text = refused(
        "seed-max",
        &row("huge", "seeds = [18446744073709551615]\n"),
        &[],
    );
    assert!(
        text.contains("seed 18446744073709551615 is larger than 9223372036854775807"),
        "{text}"
    );
}

/// A study plan or base scene that is not a regular file (`/dev/zero` was read until
/// memory ran out) is refused naming it.
#[test]
fn a_plan_or_base_scene_that_is_not_a_file_is_refused() {
    let err = studies::model::plan(std::path::Path::new("/dev/zero"), &[]).unwrap_err();
    let text = format!("{err:#}");
    assert!(
        text.contains("/dev/zero") && text.contains("not a regular file (a character device)"),
        "{text}"
    );
    let dir = scratch("zero-base");
    let plan = dir.join("plan.toml");
    std::fs::write(&plan, "base = \"/dev/zero\"\nseeds = [1]\nrow = []\n").unwrap();
    let text = format!("{:#}", studies::model::plan(&plan, &[]).unwrap_err());
    assert!(
        text.contains("base scene /dev/zero") && text.contains("not a regular file"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A plan's keys mean what a sweep file's do: a TOML dotted key in `[common]` or a
/// row's `set` (`protocol.gamma_after = 3.5`, read as a nested table) sets that one key;
/// it used to replace the scene's whole `[protocol]` table (the base's and `[common]`'s
/// keys of it lost). `initial.seed` in a row's `set` (overwritten by the seeds) and an
/// empty table are refused.
#[test]
fn dotted_keys_in_a_plan_set_one_key_and_the_seed_is_not_set_twice() {
    let dir = scratch("dotted");
    let plan = plan(
        &dir,
        "[[row]]\nname = \"dotted\"\nwhat = \"x\"\nset = { protocol.gamma_after = 3.5, contact.damping = 150.0 }\n\
         [[row]]\nname = \"quoted\"\nwhat = \"x\"\nset = { \"protocol.gamma_after\" = 3.5, \"contact.damping\" = 150.0 }\n",
    );
    let rows = studies::model::plan(&plan, &["dotted".into(), "quoted".into()]).unwrap();
    let scene = |i: usize| simulate::scene::Scene::from_toml(&rows[i].scenes[0].1, "x").unwrap();
    let (dotted, quoted) = (scene(0), scene(1));
    assert_eq!(dotted, quoted);
    assert_eq!(dotted.pair.equivalent_damping(), 150.0);
    assert_eq!(dotted.protocol.levels(), vec![2.0, 3.5]);
    assert_eq!(
        dotted.steady.window_periods, 5,
        "quick.toml's [protocol] key kept"
    );
    let deep = format!("set = {{ \"{}\" = 1 }}", "a.".repeat(30_000));
    for (extra, wanted) in [
        (
            "set = { \"initial.seed\" = 5 }",
            "`initial.seed` is set by the plan's",
        ),
        ("set = { contact = {} }", "`contact` is an empty table"),
        (
            "set = { \"contact.dampin\" = 1.0 }",
            "`contact.dampin` is not a scene key (`simulate scene-doc` lists them); did you mean `contact.damping`?",
        ),
        // A quoted key of 30000 dots overflowed the stack (found by fuzz_plan.rs).
        (deep.as_str(), "is not a scene key"),
    ] {
        let text = refused(
            "seed-set",
            &format!("[[row]]\nname = \"bad\"\nwhat = \"x\"\n{extra}\n"),
            &[],
        );
        assert!(
            text.contains(wanted) && text.contains("row `bad`"),
            "{text}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A plan counts its runs (rows × seeds) before it resolves any scene: 150000 seeds
/// (a 1 MB file) used to resolve and keep 150000 scenes.
#[test]
fn a_plan_of_too_many_runs_is_refused_before_any_scene_is_resolved() {
    let seeds: Vec<String> = (0..150_000).map(|s| s.to_string()).collect();
    let start = std::time::Instant::now();
    let text = refused(
        "too-many",
        &format!(
            "[[row]]\nname = \"many\"\nwhat = \"x\"\nseeds = [{}]\n",
            seeds.join(",")
        ),
        &[],
    );
    assert!(
        text.contains("150004 runs (rows × seeds), more than the 100000 allowed"),
        "{text}"
    );
    assert!(start.elapsed() < std::time::Duration::from_secs(20));
}

/// `studies measure --step-time` is a finite time > 0: NaN and ∞ made every window the
/// run's last half second, a negative time none.
#[test]
fn a_step_time_that_selects_the_wrong_frames_is_refused() {
    for bad in ["nan", "inf", "-1", "0"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_studies"))
            .args(["measure", &format!("--step-time={bad}"), "run.mcap"])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {text}");
        assert!(
            text.contains("--step-time") && text.contains("not a time of the step"),
            "{bad}: {text}"
        );
    }
}
