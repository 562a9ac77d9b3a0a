//! Old files keep analysing: `analyze info` and `analyze run` on the format-version-1
//! fixture `data/fixtures/v1/ramp-tiny.mcap` (written by the engine of 9a0a64b before the
//! format began to change). The geometry the analyzer takes from the file and the ramp
//! levels it finds are the ones the file was written with.

use std::path::PathBuf;
use std::process::Command;

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/fixtures/v1/ramp-tiny.mcap")
}

#[test]
fn the_v1_fixture_still_reads_and_analyses() {
    let bin = env!("CARGO_BIN_EXE_analyze");
    let info = Command::new(bin)
        .arg("info")
        .arg(fixture())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        info.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&info.stderr)
    );
    assert!(
        text.contains("N = 48")
            && text.contains("/particles")
            && text.contains("geometry from   scene_json fallback"),
        "{text}"
    );

    let out = std::env::temp_dir().join(format!("analyze-fixture-v1-{}", std::process::id()));
    let run = Command::new(bin)
        .args(["--threads", "1", "run"])
        .arg(fixture())
        .arg("-o")
        .arg(&out)
        .args(["--only", "frames,ramp", "--format", "csv"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let ramp = std::fs::read_to_string(out.join("ramp.csv")).unwrap();
    let header: Vec<&str> = ramp.lines().next().unwrap().split(',').collect();
    let gamma = header.iter().position(|&c| c == "gamma").unwrap();
    let frames = header.iter().position(|&c| c == "frames").unwrap();
    let rows: Vec<Vec<&str>> = ramp
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let levels: Vec<f64> = rows.iter().map(|r| r[gamma].parse().unwrap()).collect();
    assert_eq!(levels.len(), 3, "{ramp}");
    for (found, want) in levels.iter().zip([1.8, 1.85, 1.9]) {
        assert!((found - want).abs() < 1e-12, "level {found} against {want}");
    }
    for r in &rows {
        assert_eq!(r[frames], "3", "three measured frames per level: {ramp}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// `analyze info … | head`: the reader closing the pipe early ends the command quietly
/// (status 0, no panic), as `ls | head` does. The output (the fixture listed 400
/// times) is far larger than a pipe's buffer, so the writes after `head` left fail.
#[test]
fn info_into_a_closed_pipe_exits_quietly() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    let fixture = fixture();
    let mut child = Command::new(env!("CARGO_BIN_EXE_analyze"))
        .arg("info")
        .args(std::iter::repeat_n(&fixture, 400))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.contains("ramp-tiny.mcap"), "{first}");
    // The reader is dropped here: the pipe closes with most of the output unread.
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
}
