//! Bad scene files are refused with messages that say what is wrong: every
//! `data/bad-scenes/NAME.toml` must fail validation with an error naming the file and
//! containing each line of `NAME.expected` (the key, the value, the allowed range).

use simulate::scene::{KEYS, Scene};
use std::path::{Path, PathBuf};
use std::process::Command;
use tests::workspace;

fn bad_scenes() -> PathBuf {
    workspace().join("data/bad-scenes")
}

/// Substrings the error of `toml` must contain, one per non-empty line of its
/// `.expected` file.
fn expected(toml: &Path) -> Vec<String> {
    let path = toml.with_extension("expected");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(str::to_string)
        .collect()
}

fn files(ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(bad_scenes())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

#[test]
fn every_bad_scene_is_refused_with_its_expected_message() {
    let scenes = files("toml");
    // One .expected per scene and no orphans, or a fixture would silently not be checked.
    let stems = |v: &[PathBuf]| {
        v.iter()
            .map(|p| p.file_stem().unwrap().to_owned())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        stems(&scenes),
        stems(&files("expected")),
        "every NAME.toml needs a NAME.expected"
    );
    assert!(scenes.len() >= 10, "only {} bad scenes", scenes.len());
    let mut failures = Vec::new();
    for path in &scenes {
        let name = path.display().to_string();
        let err = match Scene::from_file(path) {
            Ok(_) => {
                failures.push(format!("{name}: accepted"));
                continue;
            }
            Err(e) => e,
        };
        let message = err.to_string();
        println!("{message}\n");
        if !message.contains(&name) {
            failures.push(format!(
                "{name}: the error does not name the file: {message}"
            ));
        }
        for want in expected(path) {
            if !message.contains(&want) {
                failures.push(format!("{name}: error lacks «{want}»:\n{message}"));
            }
        }
        // Every problem names a documented key, or a table of them.
        for p in err.problems() {
            if !KEYS
                .iter()
                .any(|k| k.key == p.key || k.key.starts_with(&format!("{}.", p.key)))
            {
                failures.push(format!("{name}: problem names an unknown key {}", p.key));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// Pins a defect: without `particles.count` the check goes on with N = 1 and also
/// reports the box of N = 1 as too small, telling the user to "raise N" — two problems
/// that are not in the file.
#[test]
fn missing_count_is_reported_alone() {
    let path = bad_scenes().join("missing-count.toml");
    let err = Scene::from_file(&path).expect_err("missing count must be refused");
    let keys: Vec<_> = err.problems().iter().map(|p| p.key.as_str()).collect();
    assert_eq!(keys, ["particles.count"], "{err}");
}

/// The `simulate` binary of this workspace, if it has been built.
fn simulate_binary() -> Option<PathBuf> {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| workspace().join("target"), PathBuf::from);
    let target = if target.is_relative() {
        workspace().join(target)
    } else {
        target
    };
    let bin = target
        .join("debug")
        .join(format!("simulate{}", std::env::consts::EXE_SUFFIX));
    bin.is_file().then_some(bin)
}

#[test]
fn simulate_check_exits_nonzero_and_names_the_file() {
    let Some(bin) = simulate_binary() else {
        let note = "target/debug/simulate not built (cargo build -p simulate)";
        if std::env::var_os("CI").is_some() {
            panic!("{note}; required when CI is set");
        }
        println!("skipped: {note}");
        return;
    };
    let path = bad_scenes().join("overdamped.toml");
    let out = Command::new(&bin).arg("check").arg(&path).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!(
        "{} check {}: {}\n{stderr}",
        bin.display(),
        path.display(),
        out.status
    );
    assert!(!out.status.success(), "a bad scene passed `simulate check`");
    assert!(
        stderr.contains(&path.display().to_string()) && stderr.contains("overdamped"),
        "{stderr}"
    );
    // And a good scene passes, so the failure above is about the file.
    let good = workspace().join("data/scenes/quick.toml");
    let out = Command::new(&bin).arg("check").arg(&good).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
