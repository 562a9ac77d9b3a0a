//! Old archives keep resuming: `data/fixtures/flat-law/hertz-spring.mcap` was written,
//! and resumed into `hertz-spring-continued.mcap`, by the engine of a0391eb, the last
//! build whose contact law was one flat struct (its `scene_json` holds that layout, with
//! every field in use: Hertz with Tsuji damping, the tangential spring, viscous rolling,
//! walls with their own restitution). This build must read that scene back as the scene
//! its file resolves to, resume the archive to exactly the messages the old build wrote
//! (checkpoints and contact history included), and write the same `scene_json` itself.

use schemas::{ArchiveReader, EventKind, Message};
use simulate::run::{RunOptions, resume};
use simulate::scene::Scene;
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    tests::workspace().join("data/fixtures/flat-law").join(name)
}

fn scene_json(path: &std::path::Path) -> String {
    ArchiveReader::open(path)
        .unwrap()
        .run_metadata()
        .unwrap()
        .scene_json
}

#[test]
fn the_flat_law_reads_back_as_the_scene_its_file_resolves_to() {
    let stored: Scene = serde_json::from_str(&scene_json(&fixture("hertz-spring.mcap")))
        .expect("the old layout deserializes");
    let (resolved, _) = Scene::from_file(&fixture("hertz-spring.toml")).unwrap();
    assert!(stored == resolved, "{stored:#?}\nagainst\n{resolved:#?}");
    assert!(stored.has_history() && stored.side_wall.is_some());
    // This build writes the same layout (so the old build can resume its archives too).
    assert_eq!(
        serde_json::to_string_pretty(&resolved).unwrap(),
        scene_json(&fixture("hertz-spring.mcap"))
    );
}

#[test]
fn an_archive_of_the_flat_law_resumes_to_the_bits_the_old_build_wrote() {
    let out = tests::scratch_path("flat-law", "continued.mcap");
    let options = RunOptions {
        quiet: true,
        overwrite: true,
        ..Default::default()
    };
    resume(&fixture("hertz-spring.mcap"), &out, &options).unwrap();
    // The `resumed` event names the file resumed from, which was another path then.
    let normalized = |path: &std::path::Path| -> Vec<Message> {
        tests::archive_messages(path)
            .into_iter()
            .map(|m| match m {
                Message::Event(e) if e.kind == EventKind::Resumed.code() => {
                    let step = e.detail.rsplit_once(" at step ").map(|(_, s)| s.to_owned());
                    Message::Event(schemas::ProtocolEvent {
                        detail: format!("at step {}", step.expect("names its step")),
                        ..e
                    })
                }
                other => other,
            })
            .collect()
    };
    let (now, then) = (
        normalized(&out),
        normalized(&fixture("hertz-spring-continued.mcap")),
    );
    let histories = then
        .iter()
        .filter(|m| matches!(m, Message::ContactHistory(_)))
        .count();
    let frames = then
        .iter()
        .filter(|m| matches!(m, Message::Frame64(_)))
        .count();
    assert!(
        histories >= 2 && frames >= 3,
        "{histories} histories, {frames} frames"
    );
    assert_eq!(now.len(), then.len(), "message counts");
    for (k, (a, b)) in now.iter().zip(&then).enumerate() {
        assert!(a == b, "message {k} differs:\n{a:?}\nagainst\n{b:?}");
    }
    assert_eq!(
        scene_json(&out),
        scene_json(&fixture("hertz-spring-continued.mcap"))
    );
}
