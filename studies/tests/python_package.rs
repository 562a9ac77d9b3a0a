//! The Python package (`python/`, `pip install ./python`) against archives this build
//! writes: `simulate` runs a fixed run, a ramp and the same ramp stopped twice and
//! resumed into a chain of three files; `analyze` writes the ramp's tables and its
//! particle export; what analyze's own reader yields for each case (frame times,
//! stages, windows, files, the first and last frame) goes to `expected.json`. Then
//! `python3 -m pytest python/tests` runs on that directory (with the package's source
//! first on PYTHONPATH), the format-v1 fixture included, and must pass with no test
//! skipped.
//!
//! Without python3 or the Python packages the test prints a note and passes, except when
//! the `CI` environment variable is set: there it fails, naming what to install.

use std::path::{Path, PathBuf};
use std::process::Command;

use analyze::report::{ExportOptions, ReportOptions, export_particles, write_report};
use analyze::table::TableFormat;
use analyze::{AnalysisOptions, RunFrames, analyze_run};
use schemas::{ArchiveReader, Message};
use serde_json::{Value, json};
use simulate::run::{RunEnd, RunOptions as SimOptions, resume, run};

/// A fixed run in a circular cell with f64 frames and the tangential spring, so that its
/// archive holds every message type (contact history included) the ramp's does not.
const FIXED_SCENE: &str = r#"
[particles]
count = 120
[container]
side = "circular"
packing_fraction = 0.8
[contact]
contact_time = 5.0e-4
damping = 200.0
tangential = "spring"
tangential_stiffness = 0.2857142857142857
friction = 0.5
tangential_damping = 100.0
[initial]
seed = 7
[protocol]
kind = "fixed"
gamma = 2.0
duration = 0.3
settle_min = 0.1
steady_window_periods = 5
[output]
precision = "f64"
checkpoint_every = 0.1
"#;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Whether `python3` can import what the package and its tests need; otherwise skip
/// (or fail under CI).
fn python_ready() -> bool {
    tests::python_ready(
        "mcap, numpy, pandas, pyarrow, freud, pytest",
        "the Python package tests",
        "install them with the README's test command (its pip line installs ./python, pandas, pyarrow, freud-analysis and pytest)",
    )
}

fn quiet(stop_after: Option<f64>) -> SimOptions {
    SimOptions {
        quiet: true,
        overwrite: true,
        stop_after,
        ..Default::default()
    }
}

/// What analyze's reader yields for the run in `paths`, and every file's events.
fn expected(paths: &[PathBuf]) -> Value {
    let mut reader = RunFrames::open(paths).expect("analyze opens the run");
    let (mut frames, mut first, mut last) = (Vec::new(), None, None);
    for stamped in reader.by_ref() {
        let s = stamped.expect("analyze reads the run");
        frames.push(json!({
            "time": s.frame.time, "step": s.frame.step, "stage": s.stage,
            "measuring": s.measuring, "file": s.file,
        }));
        let flat = |v: &[[f64; 3]]| v.iter().flatten().copied().collect::<Vec<f64>>();
        let frame = json!({
            "time": s.frame.time, "ids": s.frame.ids, "position": flat(&s.frame.positions),
            "velocity": flat(&s.frame.velocities),
        });
        first.get_or_insert_with(|| frame.clone());
        last = Some(frame);
    }
    let events: Vec<Value> = paths
        .iter()
        .map(|p| {
            let events = ArchiveReader::open(p).unwrap().events().unwrap();
            Value::Array(
                events
                    .filter_map(|m| match m.unwrap() {
                        Message::Event(e) => Some(json!({
                            "time": e.time, "step": e.step, "kind": e.kind, "stage": e.stage,
                            "gamma": e.gamma, "detail": e.detail,
                        })),
                        _ => None,
                    })
                    .collect(),
            )
        })
        .collect();
    json!({
        "frames": frames, "repeated_frames": reader.repeated_frames(),
        "first": first, "last": last, "events": events,
    })
}

/// Writes every archive and table the Python tests read into `dir`.
fn write_archives(dir: &Path) {
    let fixed_scene = dir.join("fixed/scene.toml");
    std::fs::create_dir_all(fixed_scene.parent().unwrap()).unwrap();
    std::fs::write(&fixed_scene, FIXED_SCENE).unwrap();
    let fixed = dir.join("fixed/run.mcap");
    assert_eq!(
        run(&fixed_scene, &fixed, &quiet(None)).unwrap().end,
        RunEnd::Finished
    );

    let ramp_scene = root().join("data/fixtures/v1/ramp-tiny.toml");
    let ramp = dir.join("ramp/run.mcap");
    assert_eq!(
        run(&ramp_scene, &ramp, &quiet(None)).unwrap().end,
        RunEnd::Finished
    );
    let ramp_files = std::slice::from_ref(&ramp);
    let options = AnalysisOptions::default();
    let analysis = analyze_run(ramp_files, &options, |_| {}).unwrap();
    let report = ReportOptions {
        formats: &[TableFormat::Parquet],
        plots: false,
        ..Default::default()
    };
    write_report(
        &analysis,
        ramp_files,
        &options,
        &report,
        &dir.join("ramp/analysis"),
    )
    .unwrap();
    let export = ExportOptions {
        format: None,
        selection: options.selection,
        every: 1,
        from: f64::NEG_INFINITY,
        to: f64::INFINITY,
        lengths: analyze::extxyz::LengthUnit::Metre,
        units: Default::default(),
    };
    let particles = dir.join("ramp/particles.parquet");
    export_particles(ramp_files, &options, &export, &particles).unwrap();

    let chain: Vec<PathBuf> = ["run.mcap", "run-1.mcap", "run-2.mcap"]
        .iter()
        .map(|name| dir.join("chain").join(name))
        .collect();
    assert_eq!(
        run(&ramp_scene, &chain[0], &quiet(Some(0.05))).unwrap().end,
        RunEnd::StopAfter
    );
    assert_eq!(
        resume(&chain[0], &chain[1], &quiet(Some(0.15)))
            .unwrap()
            .end,
        RunEnd::StopAfter
    );
    assert_eq!(
        resume(&chain[1], &chain[2], &quiet(None)).unwrap().end,
        RunEnd::Finished
    );

    let fixture = root().join("data/fixtures/v1/ramp-tiny.mcap");
    let expected = json!({
        "fixed": expected(&[fixed]),
        "ramp": expected(ramp_files),
        "chain": expected(&chain),
        "v1": expected(&[fixture]),
    });
    std::fs::write(dir.join("expected.json"), expected.to_string()).unwrap();
}

#[test]
fn the_python_package_reads_what_simulate_writes() {
    if !python_ready() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("vlayer-python-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    write_archives(&dir);

    let source = root().join("python/src");
    let path = match std::env::var_os("PYTHONPATH") {
        Some(p) if !p.is_empty() => {
            let mut joined = source.into_os_string();
            joined.push(":");
            joined.push(p);
            joined
        }
        _ => source.into_os_string(),
    };
    let output = Command::new("python3")
        .args(["-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider"])
        .arg(root().join("python/tests"))
        .env("VLAYER_TEST_ARCHIVES", &dir)
        .env("PYTHONPATH", path)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    // On failure the archives stay, for `VLAYER_TEST_ARCHIVES=DIR python3 -m pytest`.
    assert!(
        output.status.success(),
        "pytest failed ({}; the archives are kept in {}):\n{stdout}\n{}",
        output.status,
        dir.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    let summary = stdout.lines().last().unwrap_or_default();
    assert!(
        summary.contains(" passed") && !summary.contains("skipped"),
        "pytest ran no test or skipped some: {summary}\n{stdout}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
