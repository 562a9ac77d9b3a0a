//! From run archives to tables and figures: fixtures written with the archive writer,
//! read back through the streaming reader, analysed, reported, exported, and the CLI.

mod common;

use std::path::{Path, PathBuf};

use analyze::report::{ExportFormat, ExportOptions, ReportOptions, export_particles, write_report};
use analyze::table::TableFormat;
use analyze::{AnalysisOptions, Error, FrameSelection, PhaseParams, analyze_frame, analyze_run};
use common::*;
use polars::prelude::*;
use schemas::geometry::{Boundary, ProtocolSummary};
use schemas::{
    ArchiveWriter, Checkpoint, EventKind, Geometry, GeometryValues, ParticleFrame32, ProtocolEvent,
    RunMetadata, WriterOptions,
};

/// σ of the reference spheres, m; the fixtures are written in SI units.
const SIGMA_M: f64 = 1.5875e-3;
const MASS: f64 = 1.65e-5;
const SIDE: f64 = 24.0;
const GRAVITY: f64 = 9.81;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("analyze-archive-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A scratch directory `name` holding `run.mcap`, the standard ramp fixture (with its
/// events, 1 MiB chunks): the directory and the file.
fn ramp_fixture(name: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let file = dir.join("run.mcap");
    write_fixture(&file, &ramp_steps(), true, 1 << 20);
    (dir, file)
}

fn run_metadata_with(scene_json: String) -> RunMetadata {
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

/// The metadata of a fixture: its geometry is on `/geometry`, so `scene_json` holds none.
fn run_metadata() -> RunMetadata {
    run_metadata_with("{}".into())
}

/// The fixtures' geometry record, with this boundary and protocol.
fn geometry_of(boundary: Boundary, protocol: ProtocolSummary, levels: Vec<f64>) -> Geometry {
    let values = GeometryValues {
        time: 0.0,
        step: 0,
        count: configuration(9).0.len() as u64,
        diameter: SIGMA_M,
        mass: MASS,
        gap: GAP * SIGMA_M,
        packing_fraction: 0.8,
        gravity: GRAVITY,
        frequency: 60.0,
        drive_phase: 0.0,
        frame_phase: 0.0,
        frame_every_periods: 1,
        units: "SI".into(),
    };
    Geometry::new(values, boundary, protocol, levels)
}

/// A periodic SIDE × SIDE box and a two-level ramp.
fn geometry() -> Geometry {
    let side = SIDE * SIGMA_M;
    let boundary = Boundary::Periodic { lx: side, ly: side };
    geometry_of(boundary, ProtocolSummary::Ramp, vec![2.0, 2.025])
}

/// What a fixture frame is: its time, Γ, and whether to write events before it.
#[derive(Clone)]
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
    write_chained_fixture(path, steps, with_events, chunk_size, false, None);
}

fn write_fixture_of(
    path: &Path,
    steps: &[Step],
    with_events: bool,
    chunk_size: u64,
    geometry: Geometry,
) {
    write_fixture_full(
        path,
        steps,
        with_events,
        chunk_size,
        (geometry, run_metadata()),
        false,
        None,
    );
}

/// As [`write_fixture`], with a checkpoint after every frame (`checkpoints`) and, for a
/// continuation, a first `resumed` event at step `resumed_from`.
fn write_chained_fixture(
    path: &Path,
    steps: &[Step],
    with_events: bool,
    chunk_size: u64,
    checkpoints: bool,
    resumed_from: Option<u64>,
) {
    write_fixture_full(
        path,
        steps,
        with_events,
        chunk_size,
        (geometry(), run_metadata()),
        checkpoints,
        resumed_from,
    );
}

/// The fixture writer behind the three above, with its geometry record and metadata.
fn write_fixture_full(
    path: &Path,
    steps: &[Step],
    with_events: bool,
    chunk_size: u64,
    (geometry, metadata): (Geometry, RunMetadata),
    checkpoints: bool,
    resumed_from: Option<u64>,
) {
    let (base, _) = configuration(9);
    let mut r = rng(10);
    let options = WriterOptions::new().chunk_size(chunk_size);
    let mut w = ArchiveWriter::create(path, &options, &metadata, "# fixture scene\n").unwrap();
    w.write_geometry(&Geometry {
        time: steps[0].time,
        step: resumed_from.unwrap_or(0),
        ..geometry
    })
    .unwrap();
    if let Some(from) = resumed_from {
        w.write_event(&ProtocolEvent {
            time: steps[0].time,
            step: from,
            kind: EventKind::Resumed.code(),
            stage: 0,
            gamma: steps[0].gamma,
            detail: String::new(),
        })
        .unwrap();
    }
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
            // Frames at changing phases, so the tables' drive phase is seen to be the frames'.
            drive_phase: (0.7 * k as f64).rem_euclid(std::f64::consts::TAU),
            gamma: step.gamma,
            plate_z: 0.0,
            ids: (0..pos.len() as u32).collect(),
            position,
            velocity,
            spin: Vec::new(),
        })
        .unwrap();
        if checkpoints {
            w.write_checkpoint(&Checkpoint {
                time: step.time,
                step: 100 * k as u64,
                ids: (0..pos.len() as u32).collect(),
                position: pos.iter().flatten().map(|&c| c * SIGMA_M).collect(),
                velocity: vec![0.0; 3 * pos.len()],
                spin: Vec::new(),
                force: vec![0.0; 3 * pos.len()],
                torque: Vec::new(),
                protocol_state: "{}".into(),
            })
            .unwrap();
        }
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
    let (dir, file) = ramp_fixture("levels");
    let options = AnalysisOptions::default();
    let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
    assert_eq!(result.frames_read, 14);
    assert_eq!(result.rows.len(), 8, "4 measured frames per level");
    assert!(result.rows.iter().all(|r| r.measuring));
    assert_eq!(result.levels.len(), 2);
    let rated = result.levels.iter().zip(ratios(&result));
    for ((level, ratio), (stage, gamma)) in rated.zip([(0, 2.0), (1, 2.025)]) {
        assert_eq!(
            (level.stage, level.gamma, level.frames),
            (Some(stage), gamma, 4)
        );
        assert!(level.square_area_fraction.mean > 0.1, "{level:?}");
        let l = ratio.as_ref().expect("the patch interior stays square");
        assert!(l.particles >= 100 && (l.lattice_spacing / (0.75 * SIGMA_M) - 1.0).abs() < 0.01);
        assert!(level.t_xy_all.is_some());
    }
    assert_eq!(result.results.profile.as_ref().unwrap().levels.len(), 2);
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
        &AnalysisOptions {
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
    let err = analyze_run(
        std::slice::from_ref(&file),
        &AnalysisOptions::default(),
        |_| {},
    )
    .unwrap_err();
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
        &AnalysisOptions {
            selection: FrameSelection::All,
            ..AnalysisOptions::default()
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
    write_chained_fixture(&first, &steps[..9], true, 1 << 20, true, None);
    let rest: Vec<Step> = steps[6..]
        .iter()
        .map(|s| Step {
            time: s.time,
            gamma: s.gamma,
            events: s.events.clone(),
        })
        .collect();
    // It resumes from the checkpoint of frame 6 (step 600).
    write_chained_fixture(&second, &rest, true, 1 << 20, false, Some(600));
    let all = AnalysisOptions {
        selection: FrameSelection::All,
        ..AnalysisOptions::default()
    };
    let r = analyze_run(&[first.clone(), second.clone()], &all, |_| {}).unwrap();
    assert_eq!((r.rows.len(), r.repeated_frames), (14, 3));
    assert!(r.rows.windows(2).all(|w| w[0].time < w[1].time));

    // Given out of order, the files are refused, not read with frames dropped as repeats.
    let err = analyze_run(&[second.clone(), first.clone()], &all, |_| {}).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, Error::NotOneRun { .. }), "{text}");
    assert!(text.contains("in the order they were written"), "{text}");
    // A continuation from a step at which the first file has no checkpoint continues
    // another file.
    let stray = dir.join("stray.mcap");
    write_chained_fixture(&stray, &rest, true, 1 << 20, false, Some(650));
    let err = analyze_run(&[first.clone(), stray], &all, |_| {}).unwrap_err();
    assert!(err.to_string().contains("step 650"), "{err}");
    // Another run (another seed) of the same geometry is refused before any frame.
    let reseeded = dir.join("reseeded.mcap");
    let mut meta = run_metadata();
    meta.seed += 1;
    let mut w = ArchiveWriter::create(&reseeded, &WriterOptions::new(), &meta, "").unwrap();
    w.write_geometry(&geometry()).unwrap();
    w.finish().unwrap();
    let err = analyze_run(&[first.clone(), reseeded], &all, |_| {}).unwrap_err();
    assert!(err.to_string().contains("seed"), "{err}");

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
    assert_eq!(r.warnings.len(), 2, "{:?}", r.warnings);
    assert!(r.warnings[0].contains("truncated"), "{}", r.warnings[0]);
    // A run that did not finish says that its last level is incomplete.
    assert!(
        r.warnings[1].contains("is incomplete") && r.warnings[1].contains("last level"),
        "{}",
        r.warnings[1]
    );

    // Files of different runs are refused.
    let other = dir.join("other.mcap");
    let mut w = ArchiveWriter::create(&other, &WriterOptions::new(), &run_metadata(), "").unwrap();
    let disk = Boundary::Circular {
        diameter: SIDE * SIGMA_M,
    };
    w.write_geometry(&geometry_of(disk, ProtocolSummary::Ramp, vec![2.0, 2.025]))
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
        &run_metadata_with("{\"diameter\": 1.0}".into()),
        "",
    )
    .unwrap();
    w.finish().unwrap();
    let err = analyze::read::inspect(&file).unwrap_err();
    assert!(matches!(err, Error::Scene { .. }), "{err}");
    assert!(err.to_string().contains("boundary"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_bad_geometry_record_is_named_and_the_scene_json_is_not_consulted() {
    let dir = scratch("bad-geometry");
    let file = dir.join("run.mcap");
    // scene_json would describe a usable run: the record, present, is what counts.
    let full_scene = serde_json::json!({
        "diameter": SIGMA_M, "mass": MASS, "gap": GAP * SIGMA_M,
        "boundary": { "Periodic": { "lx": 0.04, "ly": 0.04 } },
    });
    let meta = run_metadata_with(full_scene.to_string());
    let mut w = ArchiveWriter::create(&file, &WriterOptions::new(), &meta, "").unwrap();
    let mut g = geometry();
    g.boundary = 7;
    w.write_geometry(&g).unwrap();
    w.finish().unwrap();
    let err = analyze::read::inspect(&file).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, Error::Geometry { .. }), "{text}");
    assert!(
        text.contains("run.mcap") && text.contains("`boundary` = 7") && text.contains("0 periodic"),
        "{text}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// The resolved scene of the fixtures, as `scene_json` would hold it, with `diameter`.
fn fixture_scene(diameter: f64) -> String {
    let side = SIDE * SIGMA_M;
    serde_json::json!({
        "diameter": diameter, "mass": MASS, "gap": GAP * SIGMA_M,
        "boundary": { "Periodic": { "lx": side, "ly": side } },
        "count": configuration(9).0.len(), "packing_fraction": 0.8,
        "gravity": GRAVITY, "frequency": 60.0,
    })
    .to_string()
}

/// Issue 26, part 3: `analyze info` and analysis.json name where the geometry came
/// from; a record and a scene that disagree warn (the record is used); a file without
/// the record falls back to the scene and says so; a record whose count is not the
/// frames' is refused.
#[test]
fn the_geometry_source_is_named_a_disagreement_warns_and_a_wrong_count_is_refused() {
    let dir = scratch("geometry-source");
    let steps = ramp_steps();
    let all = AnalysisOptions::default();
    let write = |name: &str, geometry: Geometry, scene: String| {
        let file = dir.join(name);
        let meta = run_metadata_with(scene);
        write_fixture_full(&file, &steps, true, 1 << 20, (geometry, meta), false, None);
        file
    };
    let agreeing = write("agreeing.mcap", geometry(), fixture_scene(SIGMA_M));
    let info = analyze::read::inspect(&agreeing).unwrap();
    let text = info.to_string();
    assert!(text.contains("geometry from   geometry record"), "{text}");
    assert_eq!(info.geometry_warning, None);
    let r = analyze_run(std::slice::from_ref(&agreeing), &all, |_| {}).unwrap();
    assert_eq!(r.geometry_source, "geometry record");
    assert!(
        !r.warnings.iter().any(|w| w.contains("disagree")),
        "{:?}",
        r.warnings
    );

    let disagreeing = write("disagreeing.mcap", geometry(), fixture_scene(1.1 * SIGMA_M));
    let text = analyze::read::inspect(&disagreeing).unwrap().to_string();
    assert!(
        text.contains("warning")
            && text.contains("disagree on diameter (record 0.0015875, scene 0.00174625"),
        "{text}"
    );
    let r = analyze_run(std::slice::from_ref(&disagreeing), &all, |_| {}).unwrap();
    assert_eq!(r.geometry.sigma, SIGMA_M, "the record wins");
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("disagreeing.mcap") && w.contains("the geometry record is used")),
        "{:?}",
        r.warnings
    );
    // analysis.json names the source and carries the warning.
    let out = dir.join("report");
    write_report(
        &r,
        std::slice::from_ref(&disagreeing),
        &all,
        &ReportOptions::default(),
        &out,
    )
    .unwrap();
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(record["geometry_source"], "geometry record");
    assert!(
        record["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("disagree")),
        "{record}"
    );

    // No record: the scene is used, and said to be.
    let fallback = dir.join("fallback.mcap");
    let w = ArchiveWriter::create(
        &fallback,
        &WriterOptions::new(),
        &run_metadata_with(fixture_scene(SIGMA_M)),
        "",
    )
    .unwrap();
    w.finish().unwrap();
    let text = analyze::read::inspect(&fallback).unwrap().to_string();
    assert!(
        text.contains("geometry from   scene_json fallback"),
        "{text}"
    );

    // A record that counts other particles than the frames hold is refused by every
    // reading: the run, each export, and info (which read the frames up to the first).
    let frames_hold = geometry().count;
    for count in [5, frames_hold + 5, 1 << 40] {
        let mut wrong = geometry();
        wrong.count = count;
        let miscounted = write("miscounted.mcap", wrong, fixture_scene(SIGMA_M));
        let names_both = |text: &str| {
            text.contains("miscounted.mcap")
                && text.contains("channel `/geometry`")
                && text.contains(&format!("count = {count}"))
                && text.contains(&format!("holds {frames_hold} particles"))
        };
        let err = analyze_run(std::slice::from_ref(&miscounted), &all, |_| {}).unwrap_err();
        let text = err.to_string();
        assert!(
            matches!(
                err,
                Error::Archive(schemas::ReadError::CountMismatch { .. })
            ),
            "{text}"
        );
        assert!(names_both(&text), "{text}");
        let err = analyze::read::inspect(&miscounted).unwrap_err().to_string();
        assert!(names_both(&err), "{err}");
        for name in ["p.parquet", "p.csv", "p.xyz", "p.view.mcap"] {
            let out = dir.join(name);
            let export = ExportOptions {
                format: None,
                selection: FrameSelection::All,
                every: 1,
                from: f64::NEG_INFINITY,
                to: f64::INFINITY,
                lengths: analyze::extxyz::LengthUnit::Metre,
                units: analyze::columns::Units::Si,
            };
            let err = export_particles(std::slice::from_ref(&miscounted), &all, &export, &out)
                .unwrap_err()
                .to_string();
            assert!(names_both(&err), "{name}: {err}");
            assert!(!out.exists(), "{name}");
        }
        let info = std::process::Command::new(env!("CARGO_BIN_EXE_analyze"))
            .arg("info")
            .arg(&miscounted)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&info.stderr);
        assert!(!info.status.success() && names_both(&err), "{err}");
        assert!(
            !String::from_utf8_lossy(&info.stdout).contains("N = "),
            "{}",
            String::from_utf8_lossy(&info.stdout)
        );
    }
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
    let (dir, file) = ramp_fixture("report");
    let options = AnalysisOptions::default();
    let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
    for format in [TableFormat::Csv, TableFormat::Parquet] {
        let out = dir.join(format.extension());
        let formats: &'static [TableFormat] = match format {
            TableFormat::Csv => &[TableFormat::Csv],
            TableFormat::Parquet => &[TableFormat::Parquet],
        };
        let report = ReportOptions {
            formats,
            plots: format == TableFormat::Csv,
            transition_threshold: 0.05,
            units: analyze::columns::Units::Si,
        };
        let written = report_of_one_file(&result, &file, &options, &report, &out);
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
        let ramp = &record["ramp_reading"];
        assert_eq!(
            (&ramp["levels"], &ramp["levels_reaching_steady_state"]),
            (&serde_json::json!(2), &serde_json::json!(2))
        );
        assert!(
            ramp["disappearance"].is_null(),
            "the fixture's crystal stays"
        );
        assert_eq!(
            record["options"]["phase"]["psi4_min"],
            PhaseParams::default().psi4_min
        );
        if report.plots {
            for name in ["area_vs_time", "area_vs_gamma", "profile", "snapshot"] {
                let bytes = std::fs::read(out.join(format!("{name}.png"))).unwrap();
                assert!(
                    bytes.len() > 1000 && bytes.starts_with(b"\x89PNG"),
                    "{name}"
                );
                let svg = std::fs::read_to_string(out.join(format!("{name}.svg"))).unwrap();
                assert!(svg.contains("<svg"), "{name}");
            }
            assert!(
                std::fs::read_to_string(out.join("area_vs_time.svg"))
                    .unwrap()
                    .contains("A_c / A_p")
            );
        }
    }
    // SVG figures carry their text (the bundled font is only needed for PNG).
    let svg = dir.join("levels.svg");
    analyze::analyses::ramp::figure::plot_levels(&result.levels, &svg).unwrap();
    assert!(std::fs::read_to_string(&svg).unwrap().contains("A_c / A_p"));
    assert!(matches!(
        analyze::analyses::ramp::figure::plot_levels(&result.levels, &dir.join("x.jpg")),
        Err(Error::OutputFormat { .. })
    ));

    let particles = dir.join("particles.parquet");
    let export = ExportOptions {
        format: None,
        selection: FrameSelection::Measured,
        every: 2,
        from: 0.0,
        to: f64::INFINITY,
        lengths: analyze::extxyz::LengthUnit::Metre,
        units: analyze::columns::Units::Si,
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
    // The streamed export's Parquet file states its units too.
    assert_documented(
        "particles",
        &column_names(&table),
        &parquet_units(&particles),
    );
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
    let (dir, file) = ramp_fixture("cli");
    let bin = env!("CARGO_BIN_EXE_analyze");
    let info = succeeds(std::process::Command::new(bin).arg("info").arg(&file));
    let text = String::from_utf8(info.stdout).unwrap();
    assert!(
        text.contains("file            complete")
            && text.contains("state           incomplete (no final event")
            && text.contains("/particles")
            && text.contains("24.000 σ"),
        "{text}"
    );
    let out = dir.join("out");
    succeeds(
        std::process::Command::new(bin)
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
            .arg(&file),
    );
    let levels = read_csv(&out.join("ramp.csv"));
    assert_eq!(levels.height(), 2);
    assert!(
        !out.join("ramp.parquet").exists(),
        "--format csv writes CSV only"
    );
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
    // An output directory that cannot be made because a file has its name.
    let plain = dir.join("plain-file");
    std::fs::write(&plain, "not a directory").unwrap();
    let bad = std::process::Command::new(bin)
        .args(["run", "--no-plots", "-o"])
        .arg(&plain)
        .arg(&file)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("a file of that name is in the way"), "{err}");
    // Into a directory that does not exist yet: it is made.
    let table = dir.join("not-yet").join("p.csv");
    let _ = std::fs::remove_dir_all(dir.join("not-yet"));
    succeeds(
        std::process::Command::new(bin)
            .args(["export", "--all-frames", "--from", "0.05", "-o"])
            .arg(&table)
            .arg(&file),
    );
    assert!(read_csv(&table).height() > 0);
    // As in the README: `analyze export RUN.mcap --format extxyz -o RUN.xyz`.
    let xyz = dir.join("p.frames");
    succeeds(
        std::process::Command::new(bin)
            .arg("export")
            .arg(&file)
            .args(["--format", "extxyz", "--every", "4", "-o"])
            .arg(&xyz),
    );
    let text = std::fs::read_to_string(&xyz).unwrap();
    let mut lines = text.lines();
    let n: usize = lines.next().unwrap().parse().unwrap();
    assert!(lines.next().unwrap().contains("pbc=\"T T F\""));
    assert_eq!(
        text.lines().count(),
        2 * (n + 2),
        "8 measured frames, every 4th"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// `analyze export` in every format refuses an output that is one of its input archives,
/// under its own name, through a symlink or a hard link, and one named like a run's lock
/// file; the archive is left byte for byte as it was.
#[test]
fn an_export_never_writes_its_own_input_nor_a_lock_file() {
    let (dir, file) = ramp_fixture("export-self");
    let bin = env!("CARGO_BIN_EXE_analyze");
    let before = std::fs::read(&file).unwrap();
    std::os::unix::fs::symlink(&file, dir.join("run.xyz")).unwrap();
    std::os::unix::fs::symlink(&file, dir.join("run.view.mcap")).unwrap();
    std::fs::hard_link(&file, dir.join("hard.csv")).unwrap();
    let cases = [
        ("parquet", file.clone(), "is the archive"),
        ("csv", file.clone(), "is the archive"),
        ("extxyz", file.clone(), "is the archive"),
        ("foxglove", file.clone(), "is the archive"),
        ("extxyz", dir.join("run.xyz"), "is the archive"),
        ("foxglove", dir.join("run.view.mcap"), "is the archive"),
        ("csv", dir.join("hard.csv"), "is the archive"),
        (
            "parquet",
            dir.join("run.mcap.lock"),
            "lock file of a run writing",
        ),
    ];
    for (format, out, expect) in cases {
        let run = std::process::Command::new(bin)
            .args(["export", "--all-frames", "--format", format, "-o"])
            .arg(&out)
            .arg(&file)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(
            run.status.code(),
            Some(1),
            "{format} {}: {err}",
            out.display()
        );
        assert!(err.contains(expect), "{format} {}: {err}", out.display());
        assert_eq!(
            std::fs::read(&file).unwrap(),
            before,
            "{format} {}",
            out.display()
        );
    }
    assert!(!dir.join("run.mcap.lock").exists());
    std::fs::remove_dir_all(dir).unwrap();
}

/// `analyze sweep` takes a manifest's ids as names: one that is a path
/// (`../../escape-run`) is refused before anything is read or written through it, though
/// a finished run's archive waits where it leads.
#[test]
fn a_sweep_id_that_is_a_path_is_refused() {
    let dir = scratch("sweep-traversal");
    let sweep = dir.join("sw");
    std::fs::create_dir_all(sweep.join("runs")).unwrap();
    std::fs::write(sweep.join("manifest.csv"), "id,x\n../../escape-run,1\n").unwrap();
    // sw/runs/../../escape-run is dir/escape-run.
    std::fs::create_dir_all(dir.join("escape-run")).unwrap();
    write_fixture(
        &dir.join("escape-run").join("run.mcap"),
        &ramp_steps(),
        true,
        1 << 20,
    );
    let out = dir.join("sa").join("trav").join("out");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_analyze"))
        .arg("sweep")
        .arg(&sweep)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(
        err.contains("escape-run") && err.contains("is not a name"),
        "{err}"
    );
    assert!(
        !dir.join("sa")
            .join("trav")
            .join("escape-run.parquet")
            .exists()
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(dir).unwrap();
}

/// The resolved scene `simulate run data/scenes/quick.toml` writes into its `run`
/// metadata (a fixed Γ = 2 for 0.5 s), copied from such an archive.
const QUICK_SCENE_JSON: &str = r#"{"count": 200, "diameter": 0.0015875, "material_density": 7900.0, "mass": 1.6548815552686183e-05, "inertia": 4.170560094519929e-12, "gap": 0.0027781249999999998, "boundary": {"Periodic": {"lx": 0.02335872071628777, "ly": 0.02335872071628777}}, "plate_area": 0.0005456298335015315, "n_max": 249.99999999999994, "packing_fraction": 0.8000000000000002, "gravity": 9.81, "frequency": 60.0, "omega": 376.99111843077515, "phase": 0.0, "pair": {"effective_mass": 8.274407776343092e-06, "stiffness": 326.74326970097854, "damping": 200.0, "friction": 0.5, "tangential_damping": 100.0, "omega0": 6283.981031508404, "contact_time": 0.0005, "restitution": 0.951229424500714, "elastic": "Linear", "damping_model": "Viscous", "hertz_stiffness": 0.0, "hertz_damping": 0.0, "calibration_speed": 0.05, "rolling": "None", "rolling_coefficient": 0.0, "tangential_stiffness": 0.0}, "plates": {"effective_mass": 1.6548815552686183e-05, "stiffness": 326.74326970097854, "damping": 200.0, "friction": 0.5, "tangential_damping": 100.0, "omega0": 4443.445600227228, "contact_time": 0.0007071963543238015, "restitution": 0.931723077650105, "elastic": "Linear", "damping_model": "Viscous", "hertz_stiffness": 0.0, "hertz_damping": 0.0, "calibration_speed": 0.05, "rolling": "None", "rolling_coefficient": 0.0, "tangential_stiffness": 0.0}, "side_wall": null, "tangential": "CoulombViscous", "no_attraction": false, "dt": 1e-05, "steps_per_contact": 50.0, "skin": 0.0003175, "max_overlap": 0.00015875, "initial": {"kind": "Random", "seed": 7, "velocity_rms": 0.02, "jitter": 3.175e-05}, "protocol": {"Fixed": {"gamma": 2.0, "duration": 0.5}}, "steady": {"settle_min": 0.1, "window_periods": 5, "tolerance": 2.0}, "output": {"precision": "F32", "frame_every_periods": 1, "frame_phase": 0.0, "plate_samples_per_period": 20, "checkpoint_every": 5.0}}"#;

/// An archive of scene `scene_json` (fixed Γ = 2, one level) holding its geometry and,
/// for a continuation, a first `resumed` event at step `resumed_from`.
fn scene_archive(path: &Path, scene_json: &str, resumed_from: Option<u64>) {
    let side = SIDE * SIGMA_M;
    let boundary = Boundary::Periodic { lx: side, ly: side };
    let meta = run_metadata_with(scene_json.into());
    let mut w = ArchiveWriter::create(path, &WriterOptions::new(), &meta, "").unwrap();
    w.write_geometry(&geometry_of(
        boundary,
        ProtocolSummary::Fixed {
            gamma: 2.0,
            duration: 0.5,
        },
        vec![2.0],
    ))
    .unwrap();
    if let Some(step) = resumed_from {
        w.write_event(&ProtocolEvent {
            time: 0.0,
            step,
            kind: EventKind::Resumed.code(),
            stage: 0,
            gamma: 2.0,
            detail: String::new(),
        })
        .unwrap();
    }
    w.finish().unwrap();
}

/// Two files of the same seed and geometry whose resolved scenes differ in one setting
/// are not one run: each splice is refused naming the setting and both values; so is a
/// step-0 restart of another scene. The same scene, and the fixed Γ at the last level
/// that `simulate resume --extend` writes, pass the check.
#[test]
fn files_of_different_scenes_are_not_spliced() {
    let dir = scratch("splice");
    let first = dir.join("first.mcap");
    scene_archive(&first, QUICK_SCENE_JSON, None);
    let all = AnalysisOptions {
        selection: FrameSelection::All,
        ..AnalysisOptions::default()
    };
    for (from, to, key, resumed_from) in [
        (
            "\"damping\": 200.0, \"friction\": 0.5, \"tangential_damping\": 100.0, \"omega0\": 6283",
            "\"damping\": 250.0, \"friction\": 0.5, \"tangential_damping\": 100.0, \"omega0\": 6283",
            "pair.damping",
            Some(500),
        ),
        (
            "\"friction\": 0.5, \"tangential_damping\": 100.0, \"omega0\": 6283",
            "\"friction\": 0.3, \"tangential_damping\": 100.0, \"omega0\": 6283",
            "pair.friction",
            Some(500),
        ),
        (
            "\"velocity_rms\": 0.02",
            "\"velocity_rms\": 0.05",
            "initial.velocity_rms",
            Some(500),
        ),
        (
            "\"restitution\": 0.931723077650105",
            "\"restitution\": 0.9",
            "plates.restitution",
            Some(500),
        ),
        (
            "\"gamma\": 2.0, \"duration\": 0.5",
            "\"gamma\": 2.5, \"duration\": 0.5",
            "protocol.Fixed.gamma",
            Some(500),
        ),
        (
            "\"window_periods\": 5",
            "\"window_periods\": 8",
            "steady.window_periods",
            Some(500),
        ),
        // A restart from step 0 (no checkpoint) of another scene.
        (
            "\"damping\": 200.0, \"friction\": 0.5, \"tangential_damping\": 100.0, \"omega0\": 6283",
            "\"damping\": 150.0, \"friction\": 0.5, \"tangential_damping\": 100.0, \"omega0\": 6283",
            "pair.damping",
            Some(0),
        ),
    ] {
        assert!(QUICK_SCENE_JSON.contains(from), "{from}");
        let second = dir.join("second.mcap");
        scene_archive(
            &second,
            &QUICK_SCENE_JSON.replacen(from, to, 1),
            resumed_from,
        );
        let err = analyze_run(&[first.clone(), second.clone()], &all, |_| {}).unwrap_err();
        let text = err.to_string();
        assert!(matches!(err, Error::NotOneRun { .. }), "{key}: {text}");
        assert!(text.contains(&format!("`{key}`")), "{key}: {text}");
        // And on the command line: exit 1, nothing written.
        let out = dir.join("report");
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_analyze"))
            .arg("run")
            .arg(&first)
            .arg(&second)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(1), "{key}");
        assert!(
            String::from_utf8_lossy(&run.stderr).contains("does not continue"),
            "{key}"
        );
    }
    // The same scene, and an extension, are one run as far as the scene goes (these
    // files hold no frames, so what is refused then is the lack of frames).
    let extended = QUICK_SCENE_JSON.replace(
        "\"gamma\": 2.0, \"duration\": 0.5",
        "\"gamma\": 2.0, \"duration\": 0.9",
    );
    for (name, json) in [("same", QUICK_SCENE_JSON), ("extended", extended.as_str())] {
        let second = dir.join(format!("{name}.mcap"));
        scene_archive(&second, json, Some(0));
        let err = analyze_run(&[first.clone(), second], &all, |_| {}).unwrap_err();
        assert!(!matches!(err, Error::NotOneRun { .. }), "{name}: {err}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// The Lindemann ratios of each level of `run` (the `lindemann` analysis ran).
fn ratios(run: &analyze::RunAnalysis) -> &[analyze::analyses::lindemann::LevelRatio] {
    &run.results
        .lindemann
        .as_ref()
        .expect("lindemann ran")
        .levels
}

fn read_parquet(path: &Path) -> DataFrame {
    ParquetReader::new(std::fs::File::open(path).unwrap())
        .finish()
        .unwrap()
}

/// The `unit.<column>` entries of a Parquet file's key-value metadata.
fn parquet_units(path: &Path) -> std::collections::BTreeMap<String, String> {
    let mut reader = ParquetReader::new(std::fs::File::open(path).unwrap());
    let meta = reader.get_metadata().unwrap();
    meta.key_value_metadata()
        .as_ref()
        .unwrap()
        .iter()
        .filter_map(|kv| {
            kv.key
                .strip_prefix("unit.")
                .map(|c| (c.to_owned(), kv.value.clone().unwrap()))
        })
        .collect()
}

/// The table's columns are those `analyze::columns` lists, in order, and its Parquet
/// file states each one's documented unit.
fn assert_documented(
    table: &str,
    columns: &[String],
    units: &std::collections::BTreeMap<String, String>,
) {
    let doc = analyze::columns::TABLES
        .iter()
        .find(|t| t.0 == table)
        .unwrap_or_else(|| panic!("table {table} is not documented"));
    let listed: Vec<&str> = doc.2.iter().map(|c| c.0).collect();
    assert_eq!(
        columns, listed,
        "columns of {table} against analyze::columns"
    );
    for &(c, unit, _) in &doc.2 {
        assert_eq!(units.get(c).map(String::as_str), Some(unit), "{table}.{c}");
    }
    assert_eq!(units.len(), columns.len(), "{table}");
}

/// `docs/tables.md` is what `analyze::columns` renders, and every column name has one
/// unit wherever it appears.
#[test]
fn docs_tables_md_lists_every_column_with_its_unit() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/tables.md");
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    if text != analyze::columns::tables_markdown() {
        if std::env::var_os("VLAYER_BLESS").is_some() {
            std::fs::write(&path, analyze::columns::tables_markdown()).unwrap();
        } else {
            panic!(
                "docs/tables.md is out of step with analyze/src/columns.rs; rerun with VLAYER_BLESS=1 to regenerate it"
            );
        }
    }
    let mut seen = std::collections::HashMap::new();
    for (table, _, columns) in analyze::columns::TABLES.iter() {
        for &(c, unit, meaning) in columns {
            assert!(!meaning.is_empty(), "{table}.{c}");
            if let Some(other) = seen.insert(c, unit) {
                assert_eq!(other, unit, "{c} has two units");
            }
        }
    }
}

/// Every table of a report reads back with its units and meanings as users read them
/// (`tests/python/read_units.py`): from the Arrow field metadata of its Parquet file in
/// pyarrow, from `DataFrame.attrs` in pandas, and from the CSV's units sidecar in
/// pandas, the CSV itself reading in pandas and polars without options; in SI and in
/// reduced units. Each column's unit and meaning are those `analyze::columns` lists.
#[test]
fn units_read_back_in_pyarrow_pandas_and_polars_from_parquet_and_the_csv_sidecar() {
    let (dir, file) = ramp_fixture("units-python");
    let options = AnalysisOptions::default();
    let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
    let mut outs = Vec::new();
    for (name, units) in [
        ("si", analyze::columns::Units::Si),
        (
            "reduced",
            analyze::columns::Units::of_archive(analyze::columns::UnitSystem::Reduced, &file)
                .unwrap(),
        ),
    ] {
        let out = dir.join(name);
        let report = ReportOptions {
            plots: false,
            units,
            ..ReportOptions::default()
        };
        let written = write_report(
            &result,
            std::slice::from_ref(&file),
            &options,
            &report,
            &out,
        )
        .unwrap();
        for table in RUN_TABLES {
            let sidecar = out.join(format!("{table}.units.csv"));
            assert!(written.contains(&sidecar), "{table}: {written:?}");
            // The CSV itself starts with its header: no comment line.
            let csv = std::fs::read_to_string(out.join(format!("{table}.csv"))).unwrap();
            let doc = analyze::columns::TABLES.iter().find(|t| t.0 == table);
            let header: Vec<&str> = doc.unwrap().2.iter().map(|c| c.0).collect();
            assert_eq!(
                csv.lines().next(),
                Some(header.join(",").as_str()),
                "{table}"
            );
        }
        outs.push((units, out));
    }
    if !tests::python_ready(
        "pyarrow, pandas, polars",
        "the units read-back in Python",
        "pip install pyarrow pandas polars",
    ) {
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/python/read_units.py");
    for (units, out) in outs {
        let read = succeeds(
            std::process::Command::new("python3")
                .arg(&script)
                .arg(&out)
                .args(RUN_TABLES),
        );
        let read: serde_json::Value = serde_json::from_slice(&read.stdout).unwrap();
        for table in RUN_TABLES {
            let doc = analyze::columns::TABLES
                .iter()
                .find(|t| t.0 == table)
                .unwrap();
            let fields = read[table]["fields"].as_object().unwrap();
            assert_eq!(fields.len(), doc.2.len(), "{table}");
            for &(c, unit, meaning) in &doc.2 {
                assert_eq!(
                    fields[c],
                    serde_json::json!([units.unit(unit), meaning]),
                    "{table}.{c}"
                );
            }
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

fn column_names(df: &DataFrame) -> Vec<String> {
    df.get_column_names()
        .iter()
        .map(|n| n.to_string())
        .collect()
}

#[test]
fn a_report_writes_the_issue_tables_in_both_formats_with_the_same_columns() {
    let (dir, file) = ramp_fixture("both");
    let options = AnalysisOptions::default();
    let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
    let report = ReportOptions {
        plots: false,
        ..ReportOptions::default()
    };
    let out = dir.join("out");
    let written = write_report(
        &result,
        std::slice::from_ref(&file),
        &options,
        &report,
        &out,
    )
    .unwrap();
    for name in RUN_TABLES {
        let (csv, parquet) = (
            out.join(format!("{name}.csv")),
            out.join(format!("{name}.parquet")),
        );
        assert!(
            written.contains(&csv) && written.contains(&parquet),
            "{name}"
        );
        let units = parquet_units(&parquet);
        let (csv, parquet) = (read_csv(&csv), read_parquet(&parquet));
        assert_eq!(column_names(&csv), column_names(&parquet), "{name}");
        assert_documented(name, &column_names(&parquet), &units);
        assert_eq!(csv.height(), parquet.height(), "{name}");
        assert!(csv.height() > 0, "{name}");
    }
    for old in ["levels.csv", "levels.parquet", "profiles.csv"] {
        assert!(!out.join(old).exists(), "{old}");
    }
    // Every frame row states its drive phase, read from the archive.
    let frames = read_parquet(&out.join("frames.parquet"));
    let phase = frames.column("drive_phase").unwrap().f64().unwrap().clone();
    for (k, r) in result.rows.iter().enumerate() {
        assert_eq!(phase.get(k), Some(r.drive_phase));
    }
    assert!(result.rows[1].drive_phase > 0.0);
    let ramp = read_parquet(&out.join("ramp.parquet"));
    let spread = ramp.column("drive_phase_spread").unwrap().f64().unwrap();
    assert!(
        spread.get(0).unwrap() > 0.5,
        "the fixture's phases differ within a level"
    );
    // The Lindemann table: one row per measurement window, both ratios, a and |S|.
    let lindemann = read_parquet(&out.join("lindemann.parquet"));
    assert_eq!(lindemann.height(), 2);
    for (k, ratio) in ratios(&result).iter().enumerate() {
        let l = ratio.as_ref().unwrap();
        let get = |c: &str| lindemann.column(c).unwrap().f64().unwrap().get(k).unwrap();
        assert_eq!(get("lindemann_classic"), l.classic);
        assert_eq!(get("lindemann_relative"), l.relative);
        assert_eq!(get("lattice_spacing"), l.lattice_spacing);
        // The in-layer spacing is √2 a, and the `_layer` ratio the classic one over it.
        let root2 = std::f64::consts::SQRT_2;
        assert_eq!(get("layer_spacing"), l.lattice_spacing * root2);
        assert_eq!(get("lindemann_classic_layer"), l.classic / root2);
        let particles = lindemann
            .column("crystalline_particles")
            .unwrap()
            .u64()
            .unwrap()
            .get(k)
            .unwrap();
        assert_eq!(particles as usize, l.particles);
        assert!(particles >= 100);
    }
    // Per particle: one row per (level, measured particle), with the window's values.
    let per = read_parquet(&out.join("lindemann_particles.parquet"));
    let total: usize = ratios(&result)
        .iter()
        .map(|l| l.as_ref().unwrap().particles)
        .sum();
    assert_eq!(per.height(), total);
    let first = &ratios(&result)[0].as_ref().unwrap().per_particle[0];
    let id = per.column("id").unwrap().u64().unwrap().get(0).unwrap();
    let classic = per.column("lindemann_classic").unwrap().f64().unwrap();
    assert_eq!(
        (id as u32, classic.get(0).unwrap()),
        (first.id, first.classic)
    );
    // Convergence: the fixture's 4-frame windows cannot be halved (min_frames 4).
    let conv = read_parquet(&out.join("lindemann_convergence.parquet"));
    assert_eq!(conv.height(), 2);
    let conv_classic = conv.column("lindemann_classic").unwrap().f64().unwrap();
    for (k, ratio) in ratios(&result).iter().enumerate() {
        assert_eq!(conv_classic.get(k), Some(ratio.as_ref().unwrap().classic));
    }
    // The ramp table: means and standard errors per level, no Lindemann columns.
    let ramp = read_parquet(&out.join("ramp.parquet"));
    let names = column_names(&ramp);
    for c in [
        "gamma",
        "square_area_fraction",
        "square_area_fraction_se",
        "t_xy_all",
        "t_z_liquid_se",
        "square_fraction",
        "liquid_fraction_se",
    ] {
        assert!(names.iter().any(|n| n == c), "{c} in {names:?}");
    }
    assert!(!names.iter().any(|n| n.starts_with("lindemann")));
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(
        record["table_formats"],
        serde_json::json!(["parquet", "csv"])
    );
    assert_eq!(record["geometry_source"], "geometry record");
    assert_eq!(
        record["options"]["analyses"],
        serde_json::json!(["frames", "profile", "lindemann", "ramp"])
    );
    assert_eq!(
        record["options"]["window"],
        serde_json::json!({"from": null, "to": null})
    );
    assert!(
        record["transition_criterion"]
            .as_str()
            .unwrap()
            .contains("A_c/A_p ≥ 0.05")
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_time_window_selects_frames_before_the_measurement_and_stride_selections() {
    let dir = scratch("window");
    let file = dir.join("run.mcap");
    let steps = ramp_steps();
    write_fixture(&file, &steps, true, 1 << 20);
    let all = AnalysisOptions {
        selection: FrameSelection::All,
        ..AnalysisOptions::default()
    };
    // Frames 3..=9 (inclusive at both ends, times k/60).
    let (from, to) = (steps[3].time, steps[9].time);
    let windowed = AnalysisOptions { from, to, ..all };
    let r = analyze_run(std::slice::from_ref(&file), &windowed, |_| {}).unwrap();
    let times: Vec<f64> = r.rows.iter().map(|r| r.time).collect();
    let expected: Vec<f64> = steps[3..=9].iter().map(|s| s.time).collect();
    assert_eq!(times, expected);
    assert_eq!(
        r.frames_read, 14,
        "every frame is read, the window drops them"
    );
    // Stride counts from the first frame in the window.
    let strided = analyze_run(
        std::slice::from_ref(&file),
        &AnalysisOptions {
            every: 3,
            ..windowed
        },
        |_| {},
    )
    .unwrap();
    let times: Vec<f64> = strided.rows.iter().map(|r| r.time).collect();
    assert_eq!(times, vec![steps[3].time, steps[6].time, steps[9].time]);
    // With measurement windows: measured frames are 2..=5 and 9..=12.
    let measured = analyze_run(
        std::slice::from_ref(&file),
        &AnalysisOptions {
            selection: FrameSelection::Measured,
            ..windowed
        },
        |_| {},
    )
    .unwrap();
    let times: Vec<f64> = measured.rows.iter().map(|r| r.time).collect();
    assert_eq!(
        times,
        vec![steps[3].time, steps[4].time, steps[5].time, steps[9].time]
    );
    // An empty window is named; a reversed one refused.
    let empty = AnalysisOptions {
        from: 100.0,
        to: 200.0,
        ..all
    };
    let err = analyze_run(std::slice::from_ref(&file), &empty, |_| {}).unwrap_err();
    let (a, b) = (steps[0].time, steps[13].time);
    let holds = format!("the run holds 14 frames at t = {a:.4} … {b:.4} s");
    let e = err.to_string();
    assert!(
        e.contains("--from 100 s --to 200 s holds none") && e.contains(&holds),
        "{e}"
    );
    // So it is under the default selection of measured frames, which the run has...
    let past_the_end = AnalysisOptions {
        from: 2.0,
        ..AnalysisOptions::default()
    };
    let e = analyze_run(std::slice::from_ref(&file), &past_the_end, |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--from 2 s holds none") && e.contains(&holds),
        "{e}"
    );
    assert!(!e.contains("MeasurementStarted"), "{e}");
    // ...and a window between the measurement windows says where they are.
    let between = AnalysisOptions {
        from: steps[6].time,
        to: steps[8].time,
        ..AnalysisOptions::default()
    };
    let e = analyze_run(std::slice::from_ref(&file), &between, |_| {})
        .unwrap_err()
        .to_string();
    let m = format!(
        "measurement windows hold 8 frames at t = {:.4} … {:.4} s",
        steps[2].time, steps[12].time
    );
    assert!(
        e.contains("holds 3 frames, none in a measurement window") && e.contains(&m),
        "{e}"
    );
    let reversed = AnalysisOptions {
        from: 1.0,
        to: 0.0,
        ..all
    };
    assert!(analyze_run(std::slice::from_ref(&file), &reversed, |_| {}).is_err());
    // The CLI takes --from/--to and records the window.
    let out = dir.join("out");
    succeeds(
        std::process::Command::new(env!("CARGO_BIN_EXE_analyze"))
            .args(["run", "--all-frames", "--no-plots", "--format", "csv"])
            .arg("--from")
            .arg(from.to_string())
            .arg("--to")
            .arg(to.to_string())
            .arg("-o")
            .arg(&out)
            .arg(&file),
    );
    assert_eq!(read_csv(&out.join("frames.csv")).height(), 7);
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(record["options"]["window"]["from"], from);
    assert_eq!(record["options"]["window"]["to"], to);
    assert_eq!(record["frames_analysed"], 7);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn chosen_analyses_skip_their_work_tables_and_figures() {
    let (dir, file) = ramp_fixture("choice");
    let options = AnalysisOptions {
        analyses: analyze::Analyses::NONE.with("ramp", true).unwrap(),
        ..AnalysisOptions::default()
    };
    let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
    // Skipped accumulators did no work.
    let r = &result.results;
    assert!(r.profile.is_none() && r.lindemann.is_none() && r.frames.is_none());
    assert_eq!(result.levels.len(), 2);
    let out = dir.join("out");
    write_report(
        &result,
        std::slice::from_ref(&file),
        &options,
        &ReportOptions::default(),
        &out,
    )
    .unwrap();
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "analysis.json",
            "area_vs_gamma.png",
            "area_vs_gamma.svg",
            "ramp.csv",
            "ramp.parquet",
            "ramp.units.csv",
        ]
    );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(record["options"]["analyses"], serde_json::json!(["ramp"]));
    assert_eq!(record["nucleation_gamma"], 2.0);

    // The CLI: --skip and --only, which exclude each other.
    let bin = env!("CARGO_BIN_EXE_analyze");
    let skip_out = dir.join("skip");
    succeeds(
        std::process::Command::new(bin)
            .args(["run", "--no-plots", "--skip", "lindemann,profile", "-o"])
            .arg(&skip_out)
            .arg(&file),
    );
    for (name, present) in [
        ("frames", true),
        ("ramp", true),
        ("lindemann", false),
        ("profile", false),
    ] {
        for ext in ["csv", "parquet"] {
            assert_eq!(
                skip_out.join(format!("{name}.{ext}")).exists(),
                present,
                "{name}.{ext}"
            );
        }
    }
    let only_out = dir.join("only");
    succeeds(
        std::process::Command::new(bin)
            .args(["run", "--no-plots", "--only", "lindemann", "-o"])
            .arg(&only_out)
            .arg(&file),
    );
    assert!(only_out.join("lindemann.csv").exists() && !only_out.join("frames.csv").exists());
    let both = std::process::Command::new(bin)
        .args(["run", "--only", "ramp", "--skip", "frames", "-o"])
        .arg(&only_out)
        .arg(&file)
        .output()
        .unwrap();
    assert!(!both.status.success());
    std::fs::remove_dir_all(dir).unwrap();
}

/// The `key=value` pairs of an extended-XYZ comment line (values may be double-quoted).
fn extxyz_header(line: &str) -> std::collections::HashMap<String, String> {
    let mut pairs = std::collections::HashMap::new();
    let mut rest = line.trim();
    while !rest.is_empty() {
        let eq = rest.find('=').expect("key=value");
        let key = rest[..eq].to_owned();
        rest = &rest[eq + 1..];
        let value = if let Some(quoted) = rest.strip_prefix('"') {
            let end = quoted.find('"').expect("closing quote");
            rest = &quoted[end + 1..];
            quoted[..end].to_owned()
        } else {
            let end = rest.find(' ').unwrap_or(rest.len());
            let v = rest[..end].to_owned();
            rest = &rest[end..];
            v
        };
        assert!(pairs.insert(key, value).is_none(), "repeated key");
        rest = rest.trim_start();
    }
    pairs
}

#[test]
fn extxyz_export_reads_back_with_the_parquet_values() {
    let (dir, file) = ramp_fixture("extxyz");
    let options = AnalysisOptions::default();
    let export_in = |format: Option<ExportFormat>, out: &Path, lengths| {
        let export = ExportOptions {
            format,
            selection: FrameSelection::Measured,
            every: 3,
            from: 0.0,
            to: f64::INFINITY,
            lengths,
            units: analyze::columns::Units::Si,
        };
        export_particles(std::slice::from_ref(&file), &options, &export, out).unwrap()
    };
    use analyze::extxyz::LengthUnit;
    let export = |format, out: &Path| export_in(format, out, LengthUnit::Metre);
    let xyz = dir.join("p.xyz");
    let parquet = dir.join("p.parquet");
    let csv = dir.join("p.out");
    assert_eq!(export(None, &xyz), 3);
    assert_eq!(export(None, &parquet), 3);
    assert_eq!(
        export(Some(ExportFormat::Table(TableFormat::Csv)), &csv),
        3,
        "--format overrides the extension"
    );
    let table = read_parquet(&parquet);
    assert_eq!(read_csv(&csv).height(), table.height());
    let f = |name: &str| table.column(name).unwrap().f64().unwrap().clone();
    let u = |name: &str| table.column(name).unwrap().u64().unwrap().clone();
    let (time, gamma, step, id) = (f("time"), f("gamma"), u("step"), u("id"));
    // The extxyz columns in order: (name, index of its first value on a line).
    let reals = [
        ("x", 1),
        ("y", 2),
        ("z", 3),
        ("vx", 4),
        ("vy", 5),
        ("vz", 6),
        ("psi4_abs", 10),
        ("psi4_arg", 11),
        ("psi6_abs", 12),
        ("psi6_arg", 13),
        ("psi4_coherence", 14),
        ("psi6_coherence", 15),
        ("other_layer_fraction", 17),
        ("same_layer_fraction", 18),
        ("cell_area", 19),
    ]
    .map(|(name, k)| (f(name), k));
    let edge = f("edge_distance_sigma");
    let layer = table.column("layer").unwrap().i32().unwrap().clone();
    let phase = table.column("phase").unwrap().str().unwrap().clone();
    let cluster = table.column("cluster").unwrap().u32().unwrap().clone();

    let text = std::fs::read_to_string(&xyz).unwrap();
    let mut lines = text.lines();
    let (mut row, mut frames) = (0usize, 0usize);
    while let Some(count) = lines.next() {
        let n: usize = count.trim().parse().unwrap();
        let header = extxyz_header(lines.next().unwrap());
        assert_eq!(
            header["Properties"],
            "id:I:1:pos:R:3:velo:R:3:Radius:R:1:type:I:1:phase:S:1:psi4_abs:R:1:psi4_arg:R:1:psi6_abs:R:1:psi6_arg:R:1:psi4_coherence:R:1:psi6_coherence:R:1:layer:I:1:other_layer_fraction:R:1:same_layer_fraction:R:1:cell_area:R:1:cluster:I:1:edge_distance_sigma:R:1"
        );
        assert_eq!(header["pbc"], "T T F");
        assert_eq!(header["units"], "m");
        let lattice: Vec<f64> = header["Lattice"]
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect();
        let side = SIDE * SIGMA_M;
        assert_eq!(lattice.len(), 9);
        assert!((lattice[0] - side).abs() < 1e-12 && (lattice[4] - side).abs() < 1e-12);
        assert!((lattice[8] - GAP * SIGMA_M).abs() < 1e-12);
        assert_eq!(lattice.iter().filter(|&&v| v == 0.0).count(), 6);
        let origin: Vec<f64> = header["Origin"]
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(origin, [0.0, 0.0, 0.0]);
        assert_eq!(
            header["Time"].parse::<f64>().unwrap(),
            time.get(row).unwrap()
        );
        assert_eq!(
            header["Gamma"].parse::<f64>().unwrap(),
            gamma.get(row).unwrap()
        );
        assert_eq!(
            header["Step"].parse::<u64>().unwrap(),
            step.get(row).unwrap()
        );
        for _ in 0..n {
            let cols: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
            assert_eq!(cols.len(), analyze::extxyz::COLUMNS);
            assert_eq!(cols[0].parse::<u64>().unwrap(), id.get(row).unwrap());
            for (r, k) in &reals {
                assert_eq!(cols[*k].parse::<f64>().unwrap(), r.get(row).unwrap());
            }
            assert_eq!(cols[7].parse::<f64>().unwrap(), 0.5 * SIGMA_M);
            let ty = match phase.get(row).unwrap() {
                "square" => "1",
                "hexagonal" => "2",
                _ => "3",
            };
            assert_eq!(cols[8], ty);
            assert_eq!(Some(cols[9]), phase.get(row));
            assert_eq!(cols[16].parse::<i32>().unwrap(), layer.get(row).unwrap());
            assert_eq!(
                cols[20].parse::<i64>().unwrap(),
                cluster.get(row).map_or(-1, i64::from)
            );
            let e = cols[21].parse::<f64>().unwrap();
            assert!(edge.get(row).map_or(e.is_nan(), |d| d == e));
            row += 1;
        }
        frames += 1;
    }
    assert_eq!((frames, row), (3, table.height()));
    assert!(
        cluster.null_count() < table.height(),
        "the fixture has a square cluster"
    );
    // Lengths in σ: positions, the radius, the box and cell areas scaled, the rest not.
    let sigma_xyz = dir.join("sigma.xyz");
    assert_eq!(export_in(None, &sigma_xyz, LengthUnit::Sigma), 3);
    let text = std::fs::read_to_string(&sigma_xyz).unwrap();
    let mut lines = text.lines().skip(1);
    let header = extxyz_header(lines.next().unwrap());
    assert_eq!(header["units"], "sigma");
    let lattice: Vec<f64> = header["Lattice"]
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((lattice[0] - SIDE).abs() < 1e-9 && (lattice[8] - GAP).abs() < 1e-9);
    let cols: Vec<f64> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|c| c.parse().unwrap_or(f64::NAN))
        .collect();
    let x = reals[0].0.get(0).unwrap();
    assert!((cols[1] - x / SIGMA_M).abs() < 1e-9 * SIDE);
    assert_eq!(cols[7], 0.5);
    assert_eq!(cols[10], reals[6].0.get(0).unwrap(), "|ψ₄| unscaled");
    let area = reals[14].0.get(0).unwrap();
    assert!((cols[19] / (area / (SIGMA_M * SIGMA_M)) - 1.0).abs() < 1e-12);
    // σ is for extxyz only.
    let refused = ExportOptions {
        format: None,
        selection: FrameSelection::Measured,
        every: 1,
        from: 0.0,
        to: f64::INFINITY,
        lengths: LengthUnit::Sigma,
        units: analyze::columns::Units::Si,
    };
    assert!(matches!(
        export_particles(std::slice::from_ref(&file), &options, &refused, &parquet),
        Err(Error::OutputFormat { .. })
    ));
    assert!(matches!(
        ExportFormat::of_path(&dir.join("p.txt")),
        Err(Error::OutputFormat { .. })
    ));
    assert_eq!(
        ExportFormat::of_path(&dir.join("p.extxyz")).unwrap(),
        ExportFormat::Extxyz
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn extxyz_of_a_circular_plate_has_a_bounding_lattice_and_no_periodicity() {
    let dir = scratch("extxyz-disk");
    let path = dir.join("disk.xyz");
    let mut f = frame(
        analyze::PlaneBox::disk(20.0).unwrap(),
        square_patch(8, 0.75, [-3.0, -3.0]),
    );
    f.plate_z = 0.25;
    for p in &mut f.positions {
        p[2] += 0.25;
    }
    let n = f.len();
    let analyzed = analyze_frame(f, &PhaseParams::default()).unwrap();
    let mut w = analyze::extxyz::ExtxyzWriter::new(
        &path,
        analyze::extxyz::LengthUnit::Metre,
        analyze::columns::Units::Si,
    );
    w.write(&analyzed).unwrap();
    w.write(&analyzed).unwrap();
    assert_eq!(w.finish().unwrap(), 2);
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), 2 * (n + 2));
    let header = extxyz_header(text.lines().nth(1).unwrap());
    assert_eq!(header["pbc"], "F F F");
    assert_eq!(header["Lattice"], "20.0 0.0 0.0 0.0 20.0 0.0 0.0 0.0 1.75");
    assert_eq!(header["Origin"], "-10.0 -10.0 0.25");
    assert_eq!(header["Step"], "0");
    assert!(
        text.lines()
            .skip(2)
            .take(n)
            .all(|l| l.split_whitespace().count() == analyze::extxyz::COLUMNS)
    );
    // A writer that saw no frame leaves no file.
    let empty = dir.join("empty.xyz");
    assert_eq!(
        analyze::extxyz::ExtxyzWriter::new(
            &empty,
            analyze::extxyz::LengthUnit::Metre,
            analyze::columns::Units::Si,
        )
        .finish()
        .unwrap(),
        0
    );
    assert!(!empty.exists());
    std::fs::remove_dir_all(dir).unwrap();
}

/// Runs `command`, which must succeed (else its standard error is shown).
fn succeeds(command: &mut std::process::Command) -> std::process::Output {
    let out = command.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Whether `python3` can import what `tests/python/read_view.py` needs; otherwise the
/// test prints a note and passes, except under CI (the `CI` variable set), where it
/// fails naming the packages.
fn python_ready_for_view() -> bool {
    tests::python_ready(
        "mcap, google.protobuf, foxglove_schemas_protobuf",
        "the viewer-file Python test",
        "pip install mcap foxglove-schemas-protobuf protobuf",
    )
}

/// The Foxglove viewer export decodes with the Foxglove protobuf schemas in Python
/// (`tests/python/read_view.py`): one scene per exported frame, one sphere per particle
/// in the entity of its phase, at the CSV export's position in σ, in the phase's colour,
/// the plates and walls present, the readings agreeing with the counts.
#[test]
fn foxglove_export_decodes_in_python_with_the_phase_counts_and_colours() {
    let (dir, file) = ramp_fixture("foxglove");
    let bin = env!("CARGO_BIN_EXE_analyze");
    let (view, csv) = (dir.join("run.view.mcap"), dir.join("particles.csv"));
    for (out, format) in [(&view, "foxglove"), (&csv, "csv")] {
        succeeds(
            std::process::Command::new(bin)
                .args(["export", "--all-frames", "--format", format, "-o"])
                .arg(out)
                .arg(&file),
        );
    }
    // Written twice: the second export truncates the first.
    let size = std::fs::metadata(&view).unwrap().len();
    succeeds(
        std::process::Command::new(bin)
            .args(["export", "--all-frames", "-o"])
            .arg(&view)
            .arg(&file),
    );
    assert_eq!(std::fs::metadata(&view).unwrap().len(), size);
    // The run's own archive is never the output.
    let clobber = std::process::Command::new(bin)
        .args(["export", "-o"])
        .arg(&file)
        .arg(&file)
        .output()
        .unwrap();
    assert!(!clobber.status.success());
    assert!(String::from_utf8_lossy(&clobber.stderr).contains("is the archive"));
    if !python_ready_for_view() {
        return;
    }
    let colours: serde_json::Map<String, serde_json::Value> = analyze::view::PHASE_COLOURS
        .iter()
        .map(|(p, c)| (p.name().to_owned(), serde_json::json!(c)))
        .collect();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/python/read_view.py");
    let colours = serde_json::Value::Object(colours).to_string();
    let check = |view: &Path, csv: &Path, extra: &[String]| {
        let out = succeeds(
            std::process::Command::new("python3")
                .arg(&script)
                .arg(view)
                .arg(csv)
                .args(extra),
        );
        let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        println!("{summary}");
        assert_eq!(summary["frames"], 14);
        // The fixture is a square patch in a liquid: both phases really drawn.
        assert!(summary["spheres"]["square"].as_u64().unwrap() > 14 * 100);
        assert!(summary["spheres"]["liquid"].as_u64().unwrap() > 14 * 100);
        summary
    };
    check(&view, &csv, &[SIGMA_M.to_string(), colours.clone()]);
    // In reduced units the readings' times are in drive periods, as the CSV export's
    // (lengths in σ there), and the log times stay in s.
    let (view, csv) = (dir.join("reduced.view.mcap"), dir.join("reduced.csv"));
    for out in [&view, &csv] {
        succeeds(
            std::process::Command::new(bin)
                .args(["export", "--all-frames", "--units", "reduced", "-o"])
                .arg(out)
                .arg(&file),
        );
    }
    check(
        &view,
        &csv,
        &["1".to_owned(), colours.clone(), (1.0 / 60.0).to_string()],
    );
    // A polydisperse run: every sphere at its own diameter, in units of the mean σ.
    let (poly_dir, poly, diameters) = polydisperse_fixture("foxglove-polydisperse");
    let (view, csv) = (
        poly_dir.join("run.view.mcap"),
        poly_dir.join("particles.csv"),
    );
    for out in [&view, &csv] {
        succeeds(
            std::process::Command::new(bin)
                .args(["export", "--all-frames", "-o"])
                .arg(out)
                .arg(&poly),
        );
    }
    let sigma = diameters.iter().sum::<f64>() / diameters.len() as f64;
    let sizes: Vec<f64> = diameters.iter().map(|d| d / sigma).collect();
    let summary = check(
        &view,
        &csv,
        &[
            SIGMA_M.to_string(),
            colours,
            "1".to_owned(),
            serde_json::json!(sizes).to_string(),
        ],
    );
    for phase in ["square", "liquid"] {
        let seen: Vec<f64> = summary["sizes"][phase]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(seen.len(), 2, "{phase}: {seen:?}");
        assert!(
            (seen[0] - 0.9).abs() < 1e-6 && (seen[1] - 1.1).abs() < 1e-6,
            "{seen:?}"
        );
    }
    std::fs::remove_dir_all(poly_dir).unwrap();
}

/// A step protocol (Γ 2 → 3 at the second level's first frame): no nucleation or
/// melting Γ, no A_c/A_p-against-Γ figure (and the reason said), and the step response
/// in `analysis.json`: the fixture's crystal does not melt, so neither time is reached,
/// and the analysis says so; the region is a JSON object.
#[test]
fn a_step_run_gets_its_step_reading_and_no_ramp_readings() {
    let dir = scratch("step");
    let file = dir.join("run.mcap");
    let mut steps = ramp_steps();
    for s in &mut steps[7..] {
        s.gamma = 3.0;
    }
    let step_time = steps[7].time;
    let step = ProtocolSummary::Step {
        gamma: 2.0,
        duration: step_time,
        gamma_after: 3.0,
        duration_after: 1.0,
    };
    let geometry = geometry_of(geometry().boundary().unwrap(), step, vec![2.0, 3.0]);
    write_fixture_of(&file, &steps, true, 1 << 20, geometry);
    let options = AnalysisOptions {
        selection: FrameSelection::All,
        ..AnalysisOptions::default()
    };
    let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
    assert_eq!(
        result.geometry.protocol,
        analyze::ProtocolKind::Step {
            gamma: 2.0,
            gamma_after: 3.0,
            step_time
        }
    );
    let report = ReportOptions::default();
    let out = dir.join("out");
    let written = write_report(
        &result,
        std::slice::from_ref(&file),
        &options,
        &report,
        &out,
    )
    .unwrap();
    assert!(
        !written
            .iter()
            .any(|p| p.to_string_lossy().contains("area_vs_gamma"))
    );
    assert!(written.contains(&out.join("area_vs_time.png")));
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(record["protocol"], "step");
    assert!(record["nucleation_gamma"].is_null() && record["melting_gamma"].is_null());
    assert_eq!(record["figures_not_drawn"][0]["figure"], "area_vs_gamma");
    assert!(
        record["figures_not_drawn"][0]["reason"]
            .as_str()
            .unwrap()
            .contains("not a ramp")
    );
    assert_eq!(record["geometry"]["region"]["kind"], "periodic");
    assert!((record["geometry"]["region"]["lx"].as_f64().unwrap() - SIDE * SIGMA_M).abs() < 1e-15);
    let step = &record["step_response"];
    assert_eq!(step["gamma_after"], 3.0);
    let after = step["area_fraction_after"].as_array().unwrap();
    assert_eq!(
        after.len(),
        7,
        "every frame at the new Γ, transients included"
    );
    assert_eq!(after[0]["t_after_step"], 0.0);
    let reference = step["reference_area_fraction"].as_f64().unwrap();
    assert!(reference > 0.1);
    assert!(step["time_to_half"].is_null() && step["time_to_zero"].is_null());
    assert!(
        step["time_to_half_note"]
            .as_str()
            .unwrap()
            .contains("not reached")
    );
    // The CLI prints the reason.
    let run = succeeds(
        std::process::Command::new(env!("CARGO_BIN_EXE_analyze"))
            .args(["run", "--all-frames", "--no-plots", "-o"])
            .arg(dir.join("cli"))
            .arg(&file),
    );
    assert!(
        !String::from_utf8_lossy(&run.stderr).contains("area_vs_gamma not drawn"),
        "no plots, no note"
    );
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_analyze"))
        .args(["run", "--all-frames", "-o"])
        .arg(dir.join("cli2"))
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&run.stderr)
            .contains("figure area_vs_gamma not drawn: the run's protocol is step")
    );
}

#[test]
fn an_export_that_cannot_be_written_names_the_cause_and_leaves_no_file() {
    // The file-size limit makes the writes fail as a full disk would (EFBIG; SIGXFSZ is
    // ignored so that the write returns the error).
    let (dir, file) = ramp_fixture("export-limit");
    let bin = env!("CARGO_BIN_EXE_analyze");
    // Every format (issue 37: extended XYZ left an empty file, the viewer file one too,
    // with the MCAP writer's "attempted another write after a write method failed").
    for name in ["p.parquet", "p.csv", "p.xyz", "p.view.mcap"] {
        let out = dir.join(name);
        let run = std::process::Command::new("bash")
            .arg("-c")
            .arg(format!(
                "trap '' XFSZ; ulimit -f 8; exec {bin} --threads 1 export --all-frames --square-rule nearest:4 -o {} {}",
                out.display(),
                file.display()
            ))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "{err}");
        assert!(
            err.contains("File too large") && err.contains(name),
            "{err}"
        );
        assert!(!out.exists(), "a partial {name} under its final name");
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["run.mcap"], "{left:?}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// The tables of `analyze run`, in order.
const RUN_TABLES: [&str; 6] = [
    "frames",
    "profile",
    "lindemann",
    "lindemann_convergence",
    "lindemann_particles",
    "ramp",
];

/// [`write_report`] of a run of one file, which must succeed.
fn report_of_one_file(
    result: &analyze::RunAnalysis,
    file: &Path,
    options: &AnalysisOptions,
    report: &ReportOptions,
    out: &Path,
) -> Vec<PathBuf> {
    write_report(result, &[file.to_owned()], options, report, out).unwrap()
}

/// A Parquet file's key-value metadata entry `key`.
fn parquet_key(path: &Path, key: &str) -> Option<String> {
    let mut reader = ParquetReader::new(std::fs::File::open(path).unwrap());
    let meta = reader.get_metadata().unwrap();
    meta.key_value_metadata()
        .as_ref()?
        .iter()
        .find(|kv| kv.key == key)
        .and_then(|kv| kv.value.clone())
}

/// Checks that the table `reduced` is `si` with every real column divided by the
/// scale of its documented SI unit, and that its Parquet metadata states the reduced
/// units: the scales are written out here, apart from the code's own.
fn assert_reduced(name: &str, si_path: &Path, reduced_path: &Path, gravity: f64) {
    let scale = |u: &str| match u {
        "m" => SIGMA_M,
        "m²" => SIGMA_M * SIGMA_M,
        "s" => 1.0 / 60.0,
        "m/s" => SIGMA_M * 60.0,
        "J" => MASS * gravity * SIGMA_M,
        _ => 1.0,
    };
    let reduced_unit = |u: &'static str| match u {
        "m" => "σ",
        "m²" => "σ²",
        "s" => "period",
        "m/s" => "σ/period",
        "J" => "m g σ",
        u => u,
    };
    let (si, red) = (read_parquet(si_path), read_parquet(reduced_path));
    assert_eq!(column_names(&si), column_names(&red), "{name}");
    assert_eq!(si.height(), red.height(), "{name}");
    assert!(si.height() > 0, "{name}");
    let units = parquet_units(reduced_path);
    assert_eq!(
        parquet_key(reduced_path, "unit_system").as_deref(),
        Some("reduced")
    );
    assert_eq!(parquet_key(si_path, "unit_system").as_deref(), Some("si"));
    let doc = analyze::columns::TABLES
        .iter()
        .find(|t| t.0 == name)
        .unwrap();
    for &(c, unit, _) in &doc.2 {
        assert_eq!(
            units.get(c).map(String::as_str),
            Some(reduced_unit(unit)),
            "{name}.{c}"
        );
        let (a, b) = (si.column(c).unwrap(), red.column(c).unwrap());
        match (a.f64(), b.f64()) {
            (Ok(a), Ok(b)) => {
                for (x, y) in a.iter().zip(b.iter()) {
                    match (x, y) {
                        (Some(x), Some(y)) => {
                            let want = x / scale(unit);
                            assert!(
                                (y - want).abs() <= 1e-12 * want.abs()
                                    || (x.is_nan() && y.is_nan()),
                                "{name}.{c}: {y} against {x} / {}",
                                scale(unit)
                            );
                        }
                        (x, y) => assert_eq!(x, y, "{name}.{c}: nulls in the same rows"),
                    }
                }
            }
            _ => assert!(a.equals_missing(b), "{name}.{c} is the same in both"),
        }
    }
}

/// `--units reduced`: every table of `analyze run` and the particles export equal the
/// SI ones divided, column by column, by σ, σ², the drive period, σ per period or
/// m g σ, with the units in the Parquet metadata and the choice in `analysis.json`;
/// extended XYZ takes σ, σ per period and periods; a run without gravity is refused.
#[test]
fn reduced_units_are_the_si_values_over_the_run_scales() {
    use analyze::columns::{UnitSystem, Units};
    let dir = scratch("reduced");
    let file = dir.join("run.mcap");
    let gravity = GRAVITY;
    write_fixture(&file, &ramp_steps(), true, 1 << 20);
    let units = Units::of_archive(UnitSystem::Reduced, &file).unwrap();
    let Units::Reduced(s) = units else {
        panic!("reduced units")
    };
    assert_eq!((s.sigma, s.mass, s.gravity), (SIGMA_M, MASS, gravity));
    assert!((s.period - 1.0 / 60.0).abs() < 1e-15);
    let options = AnalysisOptions::default();
    let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
    let mut outs = Vec::new();
    for (sub, units) in [("si", Units::Si), ("reduced", units)] {
        let report = ReportOptions {
            plots: false,
            units,
            ..ReportOptions::default()
        };
        let out = dir.join(sub);
        report_of_one_file(&result, &file, &options, &report, &out);
        outs.push(out);
    }
    for name in RUN_TABLES {
        let path = |k: usize| outs[k].join(format!("{name}.parquet"));
        assert_reduced(name, &path(0), &path(1), gravity);
        // The CSV holds the same reduced values.
        let csv = read_csv(&outs[1].join(format!("{name}.csv")));
        assert_eq!(column_names(&csv), column_names(&read_parquet(&path(1))));
    }
    // Times in periods: the fixture's frames are 1/60 s apart, one period.
    let frames = read_parquet(&outs[1].join("frames.parquet"));
    let time = frames.column("time").unwrap().f64().unwrap();
    assert!((time.get(1).unwrap() - time.get(0).unwrap() - 1.0).abs() < 1e-9);
    let record = |k: usize| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(outs[k].join("analysis.json")).unwrap())
            .unwrap()
    };
    assert_eq!(record(0)["units"], serde_json::json!({ "system": "si" }));
    let red = record(1)["units"].clone();
    assert_eq!(red["system"], "reduced");
    assert_eq!(red["sigma_m"], SIGMA_M);
    assert!((red["energy_j"].as_f64().unwrap() - MASS * gravity * SIGMA_M).abs() < 1e-20);

    // The particles export, as a table and as extended XYZ.
    let export = |units, out: &Path| {
        let export = ExportOptions {
            format: None,
            selection: FrameSelection::Measured,
            every: 3,
            from: 0.0,
            to: f64::INFINITY,
            lengths: analyze::extxyz::LengthUnit::Metre,
            units,
        };
        export_particles(std::slice::from_ref(&file), &options, &export, out).unwrap()
    };
    let (si_p, red_p) = (dir.join("p.parquet"), dir.join("p-reduced.parquet"));
    export(Units::Si, &si_p);
    export(units, &red_p);
    assert_reduced("particles", &si_p, &red_p, gravity);
    let xyz = dir.join("p.xyz");
    export(units, &xyz);
    let table = read_parquet(&si_p);
    let text = std::fs::read_to_string(&xyz).unwrap();
    let mut lines = text.lines();
    lines.next();
    let header = extxyz_header(lines.next().unwrap());
    assert_eq!(header["units"], "reduced");
    let t0 = table.column("time").unwrap().f64().unwrap().get(0).unwrap();
    let time: f64 = header["Time"].parse().unwrap();
    assert!((time - t0 * 60.0).abs() < 1e-9, "{time} against {t0} s");
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap_or(f64::NAN))
        .collect();
    let get = |c: &str| table.column(c).unwrap().f64().unwrap().get(0).unwrap();
    assert!((first[1] - get("x") / SIGMA_M).abs() < 1e-9);
    assert!((first[4] - get("vx") / (SIGMA_M * 60.0)).abs() < 1e-9);
    assert!((first[7] - 0.5).abs() < 1e-12, "radius σ/2");

    // A run without gravity has no m g σ: refused, naming the file, the field and the value.
    let bare = dir.join("bare.mcap");
    let weightless = Geometry {
        gravity: 0.0,
        ..geometry()
    };
    write_fixture_of(&bare, &ramp_steps(), true, 1 << 20, weightless);
    let err = Units::of_archive(UnitSystem::Reduced, &bare).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("bare.mcap") && text.contains("gravity") && text.contains("> 0"),
        "{text}"
    );
    assert_eq!(Units::of_archive(UnitSystem::Si, &bare).unwrap(), Units::Si);
    std::fs::remove_dir_all(dir).unwrap();
}

/// The figures of a ramp, a step and a one-level run: each written, or left out with
/// its reason printed in `analysis.json`; every figure states the frames' drive phase;
/// the time plot's data (the timeline) holds every frame, transients included, while
/// the tables keep the measurement windows, and its Γ changes are where Γ changed.
#[test]
fn figures_of_a_ramp_a_step_and_a_one_level_run() {
    let dir = scratch("figures");
    let mut step_steps = ramp_steps();
    for s in &mut step_steps[7..] {
        s.gamma = 3.0;
    }
    let step = ProtocolSummary::Step {
        gamma: 2.0,
        duration: step_steps[7].time,
        gamma_after: 3.0,
        duration_after: 1.0,
    };
    let step_geometry = geometry_of(geometry().boundary().unwrap(), step, vec![2.0, 3.0]);
    let one_level = geometry_of(
        geometry().boundary().unwrap(),
        ProtocolSummary::Ramp,
        vec![2.0],
    );
    let cases = [
        ("ramp", ramp_steps(), geometry(), vec![]),
        ("step", step_steps, step_geometry, vec!["area_vs_gamma"]),
        (
            "one-level",
            ramp_steps()[..7].to_vec(),
            one_level,
            vec!["area_vs_gamma"],
        ),
    ];
    for (name, steps, geometry, left_out) in cases {
        let file = dir.join(format!("{name}.mcap"));
        write_fixture_of(&file, &steps, true, 1 << 20, geometry);
        let options = AnalysisOptions::default();
        let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
        // The timeline: every frame; the tables: the 4 measured frames of each level.
        let timeline = &result.results.frames.as_ref().unwrap().points;
        let times: Vec<f64> = timeline.iter().map(|p| p.time).collect();
        assert_eq!(
            times,
            steps.iter().map(|s| s.time).collect::<Vec<_>>(),
            "{name}"
        );
        assert_eq!(result.rows.len(), 4 * steps.len() / 7, "{name}");
        assert!(timeline.iter().any(|p| !p.measuring), "{name}: transients");
        let changes = analyze::gamma_changes(timeline);
        let expected: Vec<(f64, f64)> = steps
            .windows(2)
            .filter(|w| w[0].gamma != w[1].gamma)
            .map(|w| (w[1].time, w[1].gamma))
            .collect();
        assert_eq!(changes, expected, "{name}");
        assert_eq!(changes.len(), usize::from(steps.len() > 7), "{name}");
        assert_eq!(
            analyze::analyses::frames::figure::measurement_windows(timeline).len(),
            steps.len() / 7,
            "{name}: one measurement window per level"
        );

        let out = dir.join(name);
        let written = report_of_one_file(&result, &file, &options, &ReportOptions::default(), &out);
        let record: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap())
                .unwrap();
        let not_drawn: Vec<&str> = record["figures_not_drawn"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["figure"].as_str().unwrap())
            .collect();
        assert_eq!(not_drawn, left_out, "{name}");
        for figure in ["area_vs_time", "area_vs_gamma", "profile", "snapshot"] {
            for ext in ["png", "svg"] {
                let path = out.join(format!("{figure}.{ext}"));
                assert_eq!(
                    written.contains(&path) && path.exists(),
                    !left_out.contains(&figure),
                    "{name}: {figure}.{ext}"
                );
            }
            let svg = out.join(format!("{figure}.svg"));
            if svg.exists() {
                let text = std::fs::read_to_string(&svg).unwrap();
                assert!(
                    text.contains("drive phase"),
                    "{name}: {figure} states the drive phase"
                );
            }
        }
        if name == "one-level" {
            let reason = record["figures_not_drawn"][0]["reason"].as_str().unwrap();
            assert!(reason.contains("1 Γ value"), "{reason}");
        }
        assert!(
            record["tables_frames"]
                .as_str()
                .unwrap()
                .contains("measurement windows"),
            "{name}"
        );
        // The snapshot names its colours; the profile has a curve per level.
        let snapshot = std::fs::read_to_string(out.join("snapshot.svg")).unwrap();
        for (label, _) in analyze::plot::SNAPSHOT_COLOURS {
            assert!(snapshot.contains(label), "{name}: snapshot legend {label}");
        }
        let profile = std::fs::read_to_string(out.join("profile.svg")).unwrap();
        for level in &result.levels {
            assert!(
                profile.contains(&format!("level {}, Γ = {}", level.level, level.gamma)),
                "{name}: profile of level {}",
                level.level
            );
        }
    }
    // Without the timeline there is no time plot, and the reason is given.
    let file = dir.join("ramp.mcap");
    let options = AnalysisOptions {
        timeline: false,
        ..AnalysisOptions::default()
    };
    let result = analyze_run(std::slice::from_ref(&file), &options, |_| {}).unwrap();
    assert!(result.results.frames.as_ref().unwrap().points.is_empty());
    let report = ReportOptions::default();
    let why = analyze::report::figures_not_drawn(&result, &options, &report);
    assert_eq!(why.len(), 1);
    assert_eq!(why[0].0, "area_vs_time");
    // KEEP_FIGURES=1 keeps them for a look.
    if std::env::var_os("KEEP_FIGURES").is_none() {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn run_refuses_a_used_output_directory_and_writes_only_what_was_asked() {
    let (dir, file) = ramp_fixture("overwrite");
    let bin = env!("CARGO_BIN_EXE_analyze");
    let out = dir.join("out");
    let files = |dir: &Path| -> std::collections::BTreeSet<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect()
    };
    let analyze = |extra: &[&str]| {
        std::process::Command::new(bin)
            .args(["run", "--all-frames", "--format", "csv"])
            .args(extra)
            .arg("-o")
            .arg(&out)
            .arg(&file)
            .output()
            .unwrap()
    };
    let first = analyze(&[]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert!(files(&out).contains("snapshot.png") && files(&out).contains("frames.csv"));
    let before = files(&out);
    // Again into it: refused, nothing touched.
    let again = analyze(&["--no-plots"]);
    assert_eq!(again.status.code(), Some(1));
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(
        err.contains("is not empty") && err.contains("--overwrite"),
        "{err}"
    );
    assert_eq!(files(&out), before);
    // --overwrite --no-plots: the tables replaced, no figure left behind; a file of the
    // user's is kept.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let replaced = analyze(&["--overwrite", "--no-plots"]);
    assert!(
        replaced.status.success(),
        "{}",
        String::from_utf8_lossy(&replaced.stderr)
    );
    let now = files(&out);
    assert!(
        now.iter()
            .all(|f| !f.ends_with(".png") && !f.ends_with(".svg")),
        "{now:?}"
    );
    assert!(
        now.contains("frames.csv") && now.contains("notes.txt"),
        "{now:?}"
    );
    // --only ramp,lindemann: their tables and figures only, no snapshot, no frames table.
    let only = analyze(&["--overwrite", "--only", "ramp,lindemann"]);
    assert!(
        only.status.success(),
        "{}",
        String::from_utf8_lossy(&only.stderr)
    );
    let now = files(&out);
    assert!(!now.iter().any(|f| f.starts_with("snapshot.")), "{now:?}");
    assert!(
        !now.contains("frames.csv") && !now.contains("profile.csv"),
        "{now:?}"
    );
    assert!(
        now.contains("ramp.csv") && now.contains("lindemann.csv"),
        "{now:?}"
    );
    // An empty directory is used as it is.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let run = std::process::Command::new(bin)
        .args(["run", "--all-frames", "--no-plots", "--format", "csv", "-o"])
        .arg(&empty)
        .arg(&file)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

/// Numbers on the command line that would size an allocation beyond memory (edge-profile
/// bins of 1e-300 σ, a range of ±1e308) or compare false everywhere (NaN thresholds and
/// time windows) are refused before anything is read, naming the option, for `run`,
/// `export` and `sweep`; the output is not made.
#[test]
fn command_line_numbers_that_size_memory_or_are_nan_are_refused() {
    let (dir, file) = ramp_fixture("bad-numbers");
    let bin = env!("CARGO_BIN_EXE_analyze");
    let out = dir.join("out");
    let refused = |args: &[&str], wanted: &str| {
        let run = std::process::Command::new(bin).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(wanted), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    };
    let f = file.to_str().unwrap();
    let o = out.to_str().unwrap();
    for bins in [
        &["--bin-width", "1e-300"][..],
        &["--bin-width", "5e-324"],
        &["--bin-width", "1e-9"],
        &["--profile-max", "1e300"],
        &["--profile-min", "-1e308", "--profile-max", "1e308"],
    ] {
        let mut args = vec!["run", "--no-plots", "-o", o, f];
        args.extend_from_slice(bins);
        refused(&args, "profile bins");
    }
    refused(
        &["run", "--transition-threshold", "nan", "-o", o, f],
        "--transition-threshold",
    );
    refused(
        &["run", "--transition-threshold", "1.5", "-o", o, f],
        "--transition-threshold",
    );
    let xyz = dir.join("x.xyz");
    let x = xyz.to_str().unwrap();
    refused(&["export", "--from", "nan", "-o", x, f], "from = NaN");
    refused(&["export", "--to", "nan", "-o", x, f], "to = NaN");
    refused(
        &["export", "--bin-width", "1e-300", "-o", x, f],
        "profile bins",
    );
    assert!(!out.exists() && !xyz.exists());
    // A sweep of one finished run.
    let sweep = dir.join("sw");
    std::fs::create_dir_all(sweep.join("runs").join("0000")).unwrap();
    std::fs::write(sweep.join("manifest.csv"), "id,x\n0000,1\n").unwrap();
    std::fs::copy(&file, sweep.join("runs").join("0000").join("run.mcap")).unwrap();
    let s = sweep.to_str().unwrap();
    refused(
        &["sweep", s, "--bin-width", "1e-300", "-o", o],
        "profile bins",
    );
    refused(
        &["sweep", s, "--transition-threshold", "nan", "-o", o],
        "--transition-threshold",
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(dir).unwrap();
}

/// The summary section's first byte of a finished archive (from its footer).
fn summary_start(bytes: &[u8]) -> usize {
    let footer = bytes.len() - 8 - 29;
    u64::from_le_bytes(bytes[footer + 9..footer + 17].try_into().unwrap()) as usize
}

/// `analyze sweep` over a sweep whose members are a finished archive, the same with a
/// byte flipped in its data, the same with a byte flipped in its summary section, and
/// random bytes: the good member is merged, the others are listed (id, file, reason) on
/// stderr and in the runs table, and the exit status is 1. A cache table under
/// OUT/runs/ that does not read (junk, cut short) is rebuilt from the archives.
#[test]
fn a_damaged_or_junk_member_is_listed_and_the_good_ones_are_merged() {
    let dir = scratch("sweep-damaged");
    let mut steps = ramp_steps();
    let last = steps.len() - 1;
    steps[last].events.push((EventKind::RunFinished, 1));
    let good = dir.join("good.mcap");
    write_fixture(&good, &steps, true, 1 << 20);
    let bytes = std::fs::read(&good).unwrap();
    let sweep = dir.join("sw");
    let member = |id: &str| sweep.join("runs").join(id).join("run.mcap");
    let mut data_flip = bytes.clone();
    data_flip[summary_start(&bytes) / 2] ^= 0x04;
    let mut summary_flip = bytes.clone();
    summary_flip[(summary_start(&bytes) + bytes.len() - 37) / 2] ^= 0x04;
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    let junk: Vec<u8> = (0..3000)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 24) as u8
        })
        .collect();
    std::fs::create_dir_all(&sweep).unwrap();
    std::fs::write(
        sweep.join("manifest.csv"),
        "id,x\n0000,1\n0001,2\n0002,3\n0003,4\n",
    )
    .unwrap();
    for (id, content) in [
        ("0000", &bytes),
        ("0001", &data_flip),
        ("0002", &summary_flip),
        ("0003", &junk),
    ] {
        std::fs::create_dir_all(member(id).parent().unwrap()).unwrap();
        std::fs::write(member(id), content).unwrap();
    }
    let out = dir.join("out");
    let analyse = || {
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_analyze"))
            .args(["sweep", "--no-plots", "-o"])
            .arg(&out)
            .arg(&sweep)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr).into_owned();
        assert!(!err.contains("panicked"), "{err}");
        (run.status.code(), err)
    };
    let (code, err) = analyse();
    assert_eq!(code, Some(1), "{err}");
    let line = |err: &str, id: &str| -> String {
        err.lines()
            .find(|l| l.starts_with(&format!("run {id} (damaged): ")))
            .unwrap_or_else(|| panic!("run {id} is not listed: {err}"))
            .to_string()
    };
    for (id, reason) in [
        ("0001", "is corrupt"),
        ("0002", "its summary section is damaged"),
        ("0003", "is not a vlayer archive"),
    ] {
        let l = line(&err, id);
        assert!(
            l.contains(member(id).to_str().unwrap()) && l.contains(reason),
            "{id}: {l}"
        );
    }
    assert!(!err.contains("run 0000 ("), "{err}");
    assert!(
        err.contains("3 of 4 runs could not be used (0001 damaged, 0002 damaged, 0003 damaged;"),
        "{err}"
    );
    // The good member's levels are merged; the runs table names the bad ones.
    let levels = read_parquet(&out.join("levels.parquet"));
    let ids = levels.column("id").unwrap().str().unwrap().clone();
    let ids: Vec<&str> = (0..ids.len()).map(|k| ids.get(k).unwrap()).collect();
    assert_eq!(ids, ["0000", "0000"]);
    let runs = read_parquet(&out.join("runs.parquet"));
    let text = |name: &str| -> Vec<String> {
        let c = runs.column(name).unwrap().str().unwrap().clone();
        (0..c.len())
            .map(|k| c.get(k).unwrap().to_string())
            .collect()
    };
    assert_eq!(text("state"), ["finished", "damaged", "damaged", "damaged"]);
    let problems = text("problem");
    assert_eq!(problems[0], "");
    for (k, id) in ["0001", "0002", "0003"].iter().enumerate() {
        assert!(
            problems[k + 1].starts_with(&format!("{}: ", member(id).display())),
            "{problems:?}"
        );
    }
    let merged = std::fs::read(out.join("levels.csv")).unwrap();

    // A cache table that does not read is rebuilt, with a note; the merge is the same.
    let cache = out.join("runs").join("0000.parquet");
    let whole = std::fs::read(&cache).unwrap();
    for damaged in [junk[..1000].to_vec(), whole[..whole.len() / 2].to_vec()] {
        std::fs::write(&cache, &damaged).unwrap();
        let (code, err) = analyse();
        assert_eq!(code, Some(1), "{err}");
        assert!(
            err.contains(&format!(
                "note: run 0000: the cache file {}",
                cache.display()
            )) && err.contains("it is rebuilt from the run's archives"),
            "{err}"
        );
        assert!(err.contains("1 runs analysed, 0 unchanged"), "{err}");
        assert_eq!(std::fs::read(out.join("levels.csv")).unwrap(), merged);
        assert!(read_parquet(&cache).height() == 2);
    }
    // An intact cache is used as it is.
    let (_, err) = analyse();
    assert!(
        err.contains("0 runs analysed, 1 unchanged") && !err.contains("note:"),
        "{err}"
    );

    // Once the members are whole again, all four are merged and the exit status is 0.
    for id in ["0001", "0002", "0003"] {
        std::fs::write(member(id), &bytes).unwrap();
    }
    let (code, err) = analyse();
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(read_parquet(&out.join("levels.parquet")).height(), 8);
    std::fs::remove_dir_all(dir).unwrap();
}

/// The fixture's particles as a polydisperse layer: even ids 0.9 σ, odd ids 1.1 σ, so
/// the number mean is σ (to rounding); the record's `diameter` is that mean.
fn polydisperse_geometry() -> (Geometry, Vec<f64>) {
    let n = configuration(9).0.len();
    let diameters: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 0.9 } else { 1.1 } * SIGMA_M)
        .collect();
    let mut g = geometry().with_diameters(diameters.clone());
    g.diameter = diameters.iter().sum::<f64>() / n as f64;
    assert_eq!(g.check(), Ok(()));
    (g, diameters)
}

/// A scratch directory `name` holding `run.mcap`, the ramp fixture written with the
/// polydisperse record of [`polydisperse_geometry`].
fn polydisperse_fixture(name: &str) -> (PathBuf, PathBuf, Vec<f64>) {
    let dir = scratch(name);
    let file = dir.join("run.mcap");
    let (g, diameters) = polydisperse_geometry();
    write_fixture_of(&file, &ramp_steps(), true, 1 << 20, g);
    (dir, file, diameters)
}

/// A polydisperse archive (a `vlayer.Geometry/v2` record) reads with its diameters;
/// `analyze run` says on stderr, naming the file, that the phase, density and Lindemann
/// analyses take every sphere as of the number-mean σ, and records it in
/// `analysis.json`; a run of equal spheres gets no such warning. `analyze info` shows
/// the diameters' range.
#[test]
fn a_polydisperse_run_warns_that_the_analyses_take_the_mean_diameter() {
    let (dir, file, diameters) = polydisperse_fixture("polydisperse-run");
    let frames = analyze::RunFrames::open(std::slice::from_ref(&file)).unwrap();
    assert_eq!(frames.geometry().diameters.as_deref(), Some(&diameters[..]));
    assert_eq!(frames.geometry().diameter_of(1), Some(1.1 * SIGMA_M));
    let bin = env!("CARGO_BIN_EXE_analyze");
    let run = |file: &Path, out: &Path| {
        succeeds(
            std::process::Command::new(bin)
                .args([
                    "--threads",
                    "1",
                    "run",
                    "--format",
                    "csv",
                    "--no-plots",
                    "-o",
                ])
                .arg(out)
                .arg(file),
        )
    };
    let out = dir.join("out");
    let stderr = String::from_utf8(run(&file, &out).stderr).unwrap();
    let warning = stderr
        .lines()
        .find(|l| l.contains("polydisperse"))
        .unwrap_or_else(|| panic!("no polydisperse warning:\n{stderr}"));
    println!("{warning}");
    assert!(
        warning.starts_with("warning: ")
            && warning.contains(&file.display().to_string())
            && warning.contains("phase")
            && warning.contains("density")
            && warning.contains("Lindemann")
            && warning.contains("number-mean diameter σ"),
        "{warning}"
    );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    let warnings: Vec<&str> = record["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        warnings.contains(&warning.trim_start_matches("warning: ")),
        "{warnings:?}"
    );
    let info = succeeds(std::process::Command::new(bin).arg("info").arg(&file));
    let text = String::from_utf8(info.stdout).unwrap();
    assert!(
        text.contains("diameters       per particle (polydisperse")
            && text.contains(&format!("{:e} m … {:e} m", 0.9 * SIGMA_M, 1.1 * SIGMA_M))
            && text.contains("vlayer.Geometry/v2"),
        "{text}"
    );
    // Equal spheres: no warning, and the record is v1.
    let (mono_dir, mono) = ramp_fixture("monodisperse-run");
    let stderr = String::from_utf8(run(&mono, &mono_dir.join("out")).stderr).unwrap();
    assert!(!stderr.contains("polydisperse"), "{stderr}");
    let info = succeeds(std::process::Command::new(bin).arg("info").arg(&mono));
    let text = String::from_utf8(info.stdout).unwrap();
    assert!(
        text.contains("vlayer.Geometry/v1") && !text.contains("diameters  "),
        "{text}"
    );
    std::fs::remove_dir_all(dir).unwrap();
    std::fs::remove_dir_all(mono_dir).unwrap();
}

/// The extxyz export of a polydisperse run gives each particle its own radius d_i/2
/// (in metres, and in units of the mean σ), the two sizes of the fixture both present.
#[test]
fn a_polydisperse_extxyz_gives_each_particle_its_own_radius() {
    let (dir, file, diameters) = polydisperse_fixture("polydisperse-extxyz");
    use analyze::extxyz::LengthUnit;
    let sigma = diameters.iter().sum::<f64>() / diameters.len() as f64;
    for (lengths, scale, name) in [
        (LengthUnit::Metre, 1.0, "p.xyz"),
        (LengthUnit::Sigma, 1.0 / sigma, "sigma.xyz"),
    ] {
        let export = ExportOptions {
            format: None,
            selection: FrameSelection::Measured,
            every: 3,
            from: 0.0,
            to: f64::INFINITY,
            lengths,
            units: analyze::columns::Units::Si,
        };
        let xyz = dir.join(name);
        let n = export_particles(
            std::slice::from_ref(&file),
            &AnalysisOptions::default(),
            &export,
            &xyz,
        )
        .unwrap();
        assert_eq!(n, 3);
        let text = std::fs::read_to_string(&xyz).unwrap();
        let mut lines = text.lines();
        let (mut frames, mut radii) = (0, std::collections::BTreeSet::new());
        while let Some(count) = lines.next() {
            let count: usize = count.trim().parse().unwrap();
            let header = extxyz_header(lines.next().unwrap());
            assert!(header["Properties"].contains(":Radius:R:1:"));
            for _ in 0..count {
                let cols: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
                let id: usize = cols[0].parse().unwrap();
                let radius: f64 = cols[7].parse().unwrap();
                assert_eq!(radius, 0.5 * diameters[id] * scale, "particle {id}");
                radii.insert(radius.to_bits());
            }
            frames += 1;
        }
        assert_eq!((frames, radii.len()), (3, 2), "{name}");
        // ASE reads the same radii, particle by particle, from every frame.
        if tests::python_ready("ase.io", "the extxyz ASE check", "pip install ase") {
            let want: Vec<f64> = diameters.iter().map(|d| 0.5 * d * scale).collect();
            let script = "import sys, json, ase.io\n\
                frames = ase.io.read(sys.argv[1], index=':')\n\
                want = json.loads(sys.argv[2])\n\
                for f in frames:\n\
                \x20   got = [float(r) for r in f.arrays['Radius']]\n\
                \x20   ids = [int(i) for i in f.arrays['id']]\n\
                \x20   assert all(got[k] == want[i] for k, i in enumerate(ids)), (got[:4], ids[:4])\n\
                print(len(frames), len(frames[0]))\n";
            let out = std::process::Command::new("python3")
                .args(["-c", script])
                .arg(&xyz)
                .arg(serde_json::to_string(&want).unwrap())
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "ASE: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let seen = String::from_utf8_lossy(&out.stdout);
            assert_eq!(seen.trim(), format!("3 {}", diameters.len()), "{name}");
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// The files of one polydisperse run (a run and its continuation) must carry the same
/// per-particle diameters; a continuation with other diameters, or none, is another run.
#[test]
fn chained_files_of_other_diameters_are_not_one_run() {
    let dir = scratch("polydisperse-chain");
    let steps = ramp_steps();
    let rest: Vec<Step> = steps[6..].to_vec();
    let (g, diameters) = polydisperse_geometry();
    let write = |path: &Path, steps: &[Step], g: Geometry, checkpoints, resumed_from| {
        write_fixture_full(
            path,
            steps,
            true,
            1 << 20,
            (g, run_metadata()),
            checkpoints,
            resumed_from,
        )
    };
    let (first, second) = (dir.join("a.mcap"), dir.join("b.mcap"));
    write(&first, &steps[..9], g.clone(), true, None);
    write(&second, &rest, g.clone(), false, Some(600));
    let all = AnalysisOptions {
        selection: FrameSelection::All,
        ..AnalysisOptions::default()
    };
    let r = analyze_run(&[first.clone(), second.clone()], &all, |_| {}).unwrap();
    assert_eq!(r.geometry.diameters.as_deref(), Some(&diameters[..]));
    assert_eq!(r.rows.len(), 14);
    // One particle of another size.
    let mut other = diameters.clone();
    other.swap(0, 1);
    let mut changed = g.clone().with_diameters(other);
    changed.diameter = g.diameter;
    let third = dir.join("c.mcap");
    write(&third, &rest, changed, false, Some(600));
    let err = analyze_run(&[first.clone(), third], &all, |_| {}).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, Error::NotOneRun { .. }), "{text}");
    assert!(
        text.contains("diameter of particle 0") && text.contains("c.mcap"),
        "{text}"
    );
    // A continuation of equal spheres (v1) continues no polydisperse run.
    let fourth = dir.join("d.mcap");
    write(&fourth, &rest, geometry(), false, Some(600));
    let err = analyze_run(&[first, fourth], &all, |_| {}).unwrap_err();
    assert!(
        err.to_string()
            .contains("it has no per-particle diameters (a vlayer.Geometry/v1 record"),
        "{err}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}
