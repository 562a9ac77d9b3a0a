//! Old files keep reading: `data/fixtures/v1/ramp-tiny.mcap` was written by the last build
//! of format version 1 before the format began to change (engine of 9a0a64b, scene
//! `data/fixtures/v1/ramp-tiny.toml`). Every later build must decode every message of it,
//! with the counts, metadata and values recorded here when it was captured.

use schemas::*;
use std::collections::BTreeMap;
use std::path::PathBuf;

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/fixtures/v1/ramp-tiny.mcap")
}

#[test]
fn the_v1_fixture_decodes_whole_with_the_values_it_was_captured_with() {
    let reader = ArchiveReader::open(fixture()).expect("the v1 fixture opens");

    let meta = reader.run_metadata().expect("run metadata");
    assert_eq!(meta.format_version, 1);
    assert_eq!(meta.tool, "simulate");
    assert_eq!(meta.seed, 11);
    assert_eq!(meta.frame_precision, "f32");
    let scene = reader
        .scene()
        .expect("scene attachment")
        .expect("has a scene");
    assert!(
        scene.contains("count = 48"),
        "the attached scene is the fixture's"
    );

    // Written before the /geometry channel existed: readers fall back to scene_json.
    assert_eq!(reader.geometry().expect("first message reads"), None);

    let mut counts: BTreeMap<&'static str, u64> = BTreeMap::new();
    let mut events = Vec::new();
    let mut first_frame = None;
    let mut last_checkpoint_step = 0;
    for message in reader.messages().expect("message stream") {
        let message = message.expect("every message of the fixture decodes");
        let channel = match &message {
            Message::Frame32(f) => {
                if first_frame.is_none() {
                    first_frame = Some(f.clone());
                }
                "particles"
            }
            Message::Frame64(_) => "particles64",
            Message::Plate(_) => "plate",
            Message::Event(e) => {
                events.push(EventKind::from_code(e.kind).expect("a known event code"));
                "events"
            }
            Message::Diagnostics(_) => "diagnostics",
            Message::Checkpoint(c) => {
                last_checkpoint_step = c.step;
                "checkpoint"
            }
            Message::Geometry(_) => "geometry",
            Message::ContactHistory(_) => "contact_history",
        };
        *counts.entry(channel).or_default() += 1;
    }
    let expected: BTreeMap<&str, u64> = [
        ("checkpoint", 3),
        ("diagnostics", 18),
        ("events", 13),
        ("particles", 19),
        ("plate", 361),
    ]
    .into();
    assert_eq!(counts, expected);
    assert_eq!(events.first(), Some(&EventKind::RunStarted));
    assert_eq!(events.last(), Some(&EventKind::RunFinished));
    // An old file passes the strict check of sweeps too (every CRC it carries holds).
    assert_eq!(reader.verified_state().unwrap(), RunState::Finished);
    assert_eq!(last_checkpoint_step, 30_000);

    let frame = first_frame.expect("a particle frame");
    assert_eq!(frame.ids, (0..48).collect::<Vec<u32>>());
    assert_eq!(frame.position.len(), 3 * 48);
    assert_eq!(
        frame.spin.len(),
        3 * 48,
        "friction is on: frames carry spins"
    );
    assert!(frame.position.iter().all(|x| x.is_finite()));

    let summary = reader.summary().expect("summary");
    // Times are step · dt (dt = 10 µs here), exactly as written.
    assert_eq!(summary.time_span(), Some((0.0, 30_000.0 * 1e-5)));
}

/// A file without a `/geometry` record has no count to check frames against, so the
/// first particle message's count is the one every later frame and checkpoint must hold:
/// the v1 fixture, copied with its last checkpoint one particle short, is refused when
/// read, naming both messages (it used to read as if nothing were wrong).
#[test]
fn a_v1_file_whose_particle_count_changes_is_refused() {
    let reader = ArchiveReader::open(fixture()).unwrap();
    let meta = reader.run_metadata().unwrap();
    let scene = reader.scene().unwrap().unwrap();
    let mut all: Vec<Message> = reader.messages().unwrap().map(|m| m.unwrap()).collect();
    let last = all
        .iter()
        .rposition(|m| matches!(m, Message::Checkpoint(_)))
        .expect("the fixture has a checkpoint");
    let Message::Checkpoint(c) = &mut all[last] else {
        unreachable!()
    };
    let n = c.ids.len() - 1;
    let step = c.step;
    c.ids.retain(|&id| (id as usize) < n);
    for v in [
        &mut c.position,
        &mut c.velocity,
        &mut c.force,
        &mut c.spin,
        &mut c.torque,
    ] {
        v.truncate(if v.is_empty() { 0 } else { 3 * n });
    }
    let dir = std::env::temp_dir().join(format!("vlayer-v1-count-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("short.mcap");
    let mut w = ArchiveWriter::create(&path, &WriterOptions::new(), &meta, &scene).unwrap();
    for m in &all {
        w.write_message(m).unwrap();
    }
    w.finish().unwrap();

    let copy = ArchiveReader::open(&path).unwrap();
    assert_eq!(
        copy.geometry().unwrap(),
        None,
        "still a file without /geometry"
    );
    let err = copy
        .messages()
        .unwrap()
        .find_map(|m| m.err())
        .expect("the short checkpoint is refused");
    let text = err.to_string();
    assert!(
        matches!(err, ReadError::CountChange { found, first: 48, .. } if found == n),
        "{text}"
    );
    assert!(
        text.contains("short.mcap")
            && text.contains(&format!("step {step}) holds {n} particles"))
            && text.contains("held 48"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
