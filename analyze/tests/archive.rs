//! From run archives to tables and figures: fixtures written with the archive writer,
//! read back through the streaming reader, analysed, reported, exported, and the CLI.

mod common;

use std::path::{Path, PathBuf};

use analyze::report::{ExportOptions, ReportOptions, export_particles, write_report};
use analyze::table::TableFormat;
use analyze::{Error, FrameSelection, PhaseParams, RunOptions, analyze_frame, analyze_run};
use common::*;
use polars::prelude::*;
use schemas::{
    ArchiveWriter, EventKind, ParticleFrame32, ProtocolEvent, RunMetadata, WriterOptions,
};

/// σ of the reference spheres, m; the fixtures are written in SI units.
const SIGMA_M: f64 = 1.5875e-3;
const MASS: f64 = 1.65e-5;
const SIDE: f64 = 24.0;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("analyze-archive-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run_metadata(scene_json: String) -> RunMetadata {
    RunMetadata {
        format_version: schemas::FORMAT_VERSION,
        tool: "analyze-tests".into(),
        tool_version: "0".into(),
        seed: 1,
        start_time: "2024-01-01T00:00:00Z".into(),
        units: "SI".into(),
        scene_json,
        frame_precision: "f32".into(),
    }
}

fn scene_json() -> String {
    serde_json::json!({
        "count": 0,
        "diameter": SIGMA_M,
        "mass": MASS,
        "gap": GAP * SIGMA_M,
        "frequency": 60.0,
        "boundary": { "Periodic": { "lx": SIDE * SIGMA_M, "ly": SIDE * SIGMA_M } },
    })
    .to_string()
}

/// What a fixture frame is: its time, Γ, and whether to write events before it.
struct Step {
    time: f64,
    gamma: f64,
    events: Vec<(EventKind, u32)>,
}

/// A 12 × 12 square patch in a ρ = 0.8 liquid, jittered anew in every frame, in σ
/// units; converted to SI when written.
fn configuration(seed: u64) -> (Vec<[f64; 3]>, usize) {
    let a = 0.75;
    let n = 12;
    let origin = [0.5 * (SIDE - n as f64 * a); 2];
    let (lo, hi) = (origin[0], origin[0] + n as f64 * a);
    let region = analyze::PlaneBox::periodic(SIDE, SIDE).unwrap();
    let mut pos = square_patch(n, a, origin);
    let liquid = random_liquid(
        region,
        0.8,
        &pos,
        |x, y| !((lo..hi).contains(&x) && (lo..hi).contains(&y)),
        &mut rng(seed),
    );
    pos.extend(liquid);
    (pos, n * n)
}

fn write_fixture(path: &Path, steps: &[Step], with_events: bool, chunk_size: u64) {
    let (base, _) = configuration(9);
    let mut r = rng(10);
    let options = WriterOptions::new().chunk_size(chunk_size);
    let mut w = ArchiveWriter::create(
        path,
        &options,
        &run_metadata(scene_json()),
        "# fixture scene\n",
    )
    .unwrap();
    for (k, step) in steps.iter().enumerate() {
        if with_events {
            for &(kind, stage) in &step.events {
                w.write_event(&ProtocolEvent {
                    time: step.time,
                    step: k as u64,
                    kind: kind.code(),
                    stage,
                    gamma: step.gamma,
                    detail: String::new(),
                })
                .unwrap();
            }
        }
        let mut pos = base.clone();
        jitter_xy(&mut pos, 0.01, &mut r);
        let mut position = Vec::with_capacity(3 * pos.len());
        let mut velocity = Vec::with_capacity(3 * pos.len());
        for p in &pos {
            position.extend(p.iter().map(|&c| (c * SIGMA_M) as f32));
            velocity.extend(
                thermal_velocity(1e-4, 2e-4, &mut r)
                    .iter()
                    .map(|&c| c as f32),
            );
        }
        w.write_frame32(&ParticleFrame32 {
            time: step.time,
            step: 100 * k as u64,
            drive_phase: 0.0,
            gamma: step.gamma,
            plate_z: 0.0,
            ids: (0..pos.len() as u32).collect(),
            position,
            velocity,
            spin: Vec::new(),
        })
        .unwrap();
    }
    w.finish().unwrap();
}

/// Two Γ levels, each: unmeasured frames, then a measurement window of 4 frames.
fn ramp_steps() -> Vec<Step> {
    let mut steps = Vec::new();
    let mut t = 0.0;
    for (stage, gamma) in [(0u32, 2.0), (1, 2.025)] {
        for k in 0..7 {
            let mut events = Vec::new();
            if k == 0 {
                events.push((
                    if stage == 0 {
                        EventKind::RunStarted
                    } else {
                        EventKind::GammaChanged
                    },
                    stage,
                ));
            }
            if k == 2 {
                events.push((EventKind::MeasurementStarted, stage));
            }
            if k == 6 {
                events.push((EventKind::MeasurementEnded, stage));
            }
            steps.push(Step {
                time: t,
                gamma,
                events,
            });
            t += 1.0 / 60.0;
        }
    }
    steps
}

#[test]
fn measured_frames_are_grouped_into_levels() {
    let dir = scratch("levels");
    let file = dir.join("run.mcap");
    write_fixture(&file, &ramp_steps(), true, 1 << 20);
    let options = RunOptions::default();
    let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
    assert_eq!(result.frames_read, 14);
    assert_eq!(result.rows.len(), 8, "4 measured frames per level");
    assert!(result.rows.iter().all(|r| r.measuring));
    assert_eq!(result.levels.len(), 2);
    for (level, (stage, gamma)) in result.levels.iter().zip([(0, 2.0), (1, 2.025)]) {
        assert_eq!(
            (level.stage, level.gamma, level.frames),
            (Some(stage), gamma, 4)
        );
        assert!(level.square_area_fraction.mean > 0.1, "{level:?}");
        let l = level
            .lindemann
            .as_ref()
            .expect("the patch interior stays square");
        assert!(l.particles >= 100 && (l.lattice_spacing / (0.75 * SIGMA_M) - 1.0).abs() < 0.01);
        assert!(level.t_xy_all.is_some());
    }
    assert_eq!(result.profiles.len(), 2);
    // The rows agree with analysing the same frame directly.
    let direct = {
        let mut frames = analyze::RunFrames::open(std::slice::from_ref(&file)).unwrap();
        let f = frames.nth(2).unwrap().unwrap();
        assert!(f.measuring && f.stage == Some(0));
        assert!((f.frame.sigma - SIGMA_M).abs() < 1e-18 && f.frame.region.is_periodic());
        analyze_frame(f.frame, &PhaseParams::default())
            .unwrap()
            .structure
            .summary
    };
    assert_eq!(result.rows[0].summary, direct);
    let all = analyze_run(
        &[file],
        &RunOptions {
            selection: FrameSelection::All,
            ..options
        },
        |_| {},
    )
    .unwrap();
    assert_eq!(all.rows.len(), 14);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_run_without_measurement_events_asks_for_all_frames() {
    let dir = scratch("no-events");
    let file = dir.join("run.mcap");
    write_fixture(&file, &ramp_steps()[..3], false, 1 << 20);
    let err = analyze_run(std::slice::from_ref(&file), &RunOptions::default(), |_| {}).unwrap_err();
    assert!(
        matches!(
            err,
            Error::NoFrames {
                accumulator: "run",
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("analyse all frames"));
    let all = analyze_run(
        &[file],
        &RunOptions {
            selection: FrameSelection::All,
            ..RunOptions::default()
        },
        |_| {},
    )
    .unwrap();
    assert_eq!((all.rows.len(), all.levels.len()), (3, 1));
    assert_eq!(all.levels[0].stage, None);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_resumed_run_and_a_truncated_file_read_as_one_run() {
    let dir = scratch("resume");
    let steps = ramp_steps();
    let (first, second) = (dir.join("a.mcap"), dir.join("b.mcap"));
    // The continuation repeats frames 6..9 of the first file, as a resume from a
    // checkpoint would.
    write_fixture(&first, &steps[..9], true, 1 << 20);
    let rest: Vec<Step> = steps[6..]
        .iter()
        .map(|s| Step {
            time: s.time,
            gamma: s.gamma,
            events: s.events.clone(),
        })
        .collect();
    write_fixture(&second, &rest, true, 1 << 20);
    let all = RunOptions {
        selection: FrameSelection::All,
        ..RunOptions::default()
    };
    let r = analyze_run(&[first.clone(), second.clone()], &all, |_| {}).unwrap();
    assert_eq!((r.rows.len(), r.repeated_frames), (14, 3));
    assert!(r.rows.windows(2).all(|w| w[0].time < w[1].time));

    // A killed writer: small chunks, file cut in the middle.
    let cut = dir.join("cut.mcap");
    write_fixture(&cut, &steps, true, 16 << 10);
    let bytes = std::fs::read(&cut).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let r = analyze_run(std::slice::from_ref(&cut), &all, |_| {}).unwrap();
    assert!(
        !r.rows.is_empty() && r.rows.len() < 14,
        "{} frames",
        r.rows.len()
    );
    assert_eq!(r.warnings.len(), 1);
    assert!(r.warnings[0].contains("truncated"), "{}", r.warnings[0]);

    // Files of different runs are refused.
    let other = dir.join("other.mcap");
    let mut w = ArchiveWriter::create(
        &other,
        &WriterOptions::new(),
        &run_metadata(
            scene_json()
                .replace("\"Periodic\"", "\"Circular\"")
                .replace("\"lx\"", "\"diameter\""),
        ),
        "",
    )
    .unwrap();
    w.flush().unwrap();
    w.finish().unwrap();
    let err = analyze_run(&[first, other], &all, |_| {}).unwrap_err();
    assert!(matches!(err, Error::NotOneRun { .. }), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_scene_without_geometry_is_named() {
    let dir = scratch("bad-scene");
    let file = dir.join("run.mcap");
    let w = ArchiveWriter::create(
        &file,
        &WriterOptions::new(),
        &run_metadata("{\"diameter\": 1.0}".into()),
        "",
    )
    .unwrap();
    w.finish().unwrap();
    let err = analyze::read::inspect(&file).unwrap_err();
    assert!(matches!(err, Error::Scene { .. }), "{err}");
    assert!(err.to_string().contains("boundary"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

fn read_csv(path: &Path) -> DataFrame {
    CsvReadOptions::default()
        .try_into_reader_with_file_path(Some(path.to_owned()))
        .unwrap()
        .finish()
        .unwrap()
}

#[test]
fn reports_and_exports_round_trip_through_csv_and_parquet() {
    let dir = scratch("report");
    let file = dir.join("run.mcap");
    write_fixture(&file, &ramp_steps(), true, 1 << 20);
    let options = RunOptions::default();
    let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
    for format in [TableFormat::Csv, TableFormat::Parquet] {
        let out = dir.join(format.extension());
        let report = ReportOptions {
            format,
            plots: format == TableFormat::Csv,
            transition_threshold: 0.05,
        };
        let written = write_report(
            &result,
            std::slice::from_ref(&file),
            &options,
            &report,
            &out,
        )
        .unwrap();
        let frames_path = out.join(format!("frames.{}", format.extension()));
        assert!(written.contains(&frames_path));
        let frames = match format {
            TableFormat::Csv => read_csv(&frames_path),
            TableFormat::Parquet => ParquetReader::new(std::fs::File::open(&frames_path).unwrap())
                .finish()
                .unwrap(),
        };
        assert_eq!(frames.height(), 8);
        let area = frames
            .column("square_area_fraction")
            .unwrap()
            .f64()
            .unwrap()
            .get(0)
            .unwrap();
        assert!((area - result.rows[0].summary.square_area_fraction).abs() < 1e-12);
        let rule = frames
            .column("square_rule")
            .unwrap()
            .str()
            .unwrap()
            .get(0)
            .unwrap()
            .to_owned();
        assert_eq!(rule, "voronoi-weighted");
        let record: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap())
                .unwrap();
        assert_eq!(record["frames_analysed"], 8);
        assert_eq!(record["nucleation_gamma"], 2.0);
        assert_eq!(
            record["options"]["phase"]["psi4_min"],
            PhaseParams::default().psi4_min
        );
        if report.plots {
            for name in ["levels.png", "profile.png", "snapshot.png"] {
                let bytes = std::fs::read(out.join(name)).unwrap();
                assert!(
                    bytes.len() > 1000 && bytes.starts_with(b"\x89PNG"),
                    "{name}"
                );
            }
        }
    }
    // SVG figures carry their text (the bundled font is only needed for PNG).
    let svg = dir.join("levels.svg");
    analyze::plot::plot_levels(&result.levels, &svg).unwrap();
    assert!(std::fs::read_to_string(&svg).unwrap().contains("A_c / A_p"));
    assert!(matches!(
        analyze::plot::plot_levels(&result.levels, &dir.join("x.jpg")),
        Err(Error::OutputFormat { .. })
    ));

    let particles = dir.join("particles.parquet");
    let export = ExportOptions {
        selection: FrameSelection::Measured,
        every: 2,
        from: 0.0,
        to: f64::INFINITY,
    };
    assert_eq!(
        export_particles(std::slice::from_ref(&file), &options, &export, &particles).unwrap(),
        4
    );
    let table = ParquetReader::new(std::fs::File::open(&particles).unwrap())
        .finish()
        .unwrap();
    let n = result.rows[0].summary.particles;
    assert_eq!(table.height(), 4 * n);
    let phases = table.column("phase").unwrap().str().unwrap().clone();
    let square = (0..phases.len())
        .filter(|&k| phases.get(k) == Some("square"))
        .count();
    assert!(square > 4 * 100);
    if std::env::var_os("ANALYZE_KEEP_FIGURES").is_none() {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn the_command_line_runs_info_run_and_export() {
    let dir = scratch("cli");
    let file = dir.join("run.mcap");
    write_fixture(&file, &ramp_steps(), true, 1 << 20);
    let bin = env!("CARGO_BIN_EXE_analyze");
    let info = std::process::Command::new(bin)
        .arg("info")
        .arg(&file)
        .output()
        .unwrap();
    assert!(info.status.success());
    let text = String::from_utf8(info.stdout).unwrap();
    assert!(
        text.contains("finished cleanly")
            && text.contains("/particles")
            && text.contains("24.000 σ"),
        "{text}"
    );
    let out = dir.join("out");
    let run = std::process::Command::new(bin)
        .args([
            "--threads",
            "1",
            "run",
            "--format",
            "csv",
            "--no-plots",
            "--square-rule",
            "nearest:4",
            "-o",
        ])
        .arg(&out)
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let levels = read_csv(&out.join("levels.csv"));
    assert_eq!(levels.height(), 2);
    assert_eq!(
        levels.column("square_rule").unwrap().str().unwrap().get(0),
        Some("nearest:4")
    );
    let bad = std::process::Command::new(bin)
        .args(["run", "--square-rule", "delaunay", "-o"])
        .arg(&out)
        .arg(&file)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("not a neighbour rule"));
    let export = std::process::Command::new(bin)
        .args(["export", "--all-frames", "--from", "0.05", "-o"])
        .arg(dir.join("p.csv"))
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        export.status.success(),
        "{}",
        String::from_utf8_lossy(&export.stderr)
    );
    std::fs::remove_dir_all(dir).unwrap();
}
