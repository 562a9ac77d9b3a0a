//! The LAMMPS bridge without LAMMPS: a small step run of ours, its deck (the t = 0 state
//! in the plates' frame and the schedule), and its frames written as the deck's dump
//! would hold them and imported back: the imported archive must hold our frames again
//! (to f32 rounding of the frame transform), with the template's events, and the
//! study's measure must read it. The side-by-side with LAMMPS itself is
//! `studies/scripts/lammps_step.sh` (not in CI).

use std::path::{Path, PathBuf};

use schemas::{ArchiveReader, Message};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vlayer-lammps-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 0.5 s step run (Γ 2 → 3 at 0.3 s) of the quick scene.
fn step_run(dir: &Path) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut text = std::fs::read_to_string(root.join("data/scenes/quick.toml")).unwrap();
    text = text.replace(
        "kind = \"fixed\"\ngamma = 2.0\nduration = 0.5",
        "kind = \"step\"\ngamma = 2.0\nduration = 0.3\ngamma_after = 3.0\nduration_after = 0.2",
    );
    assert!(
        text.contains("gamma_after"),
        "the quick scene's protocol changed"
    );
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let archive = dir.join("run.mcap");
    simulate::run::run(
        &scene,
        &archive,
        &simulate::run::RunOptions {
            quiet: true,
            overwrite: true,
            ..Default::default()
        },
    )
    .unwrap();
    archive
}

fn frames(archive: &Path) -> Vec<schemas::ParticleFrame64> {
    ArchiveReader::open(archive)
        .unwrap()
        .messages()
        .unwrap()
        .filter_map(|m| m.unwrap().into_frame64())
        .collect()
}

#[test]
fn the_deck_follows_the_archive_and_an_imported_dump_gives_its_frames_back() {
    let dir = scratch("roundtrip");
    let archive = step_run(&dir);
    let t = studies::lammps::template(&archive).unwrap();
    assert_eq!(t.changes.len(), 1, "one Γ change: {:?}", t.changes);
    assert_eq!(t.changes[0].1, 3.0);

    // The deck: the state file has every particle; the schedule runs exactly to the Γ
    // change, jumps the velocities once, and runs on to the end.
    let deck = dir.join("deck");
    studies::lammps::write_deck(&t, &deck).unwrap();
    let data = std::fs::read_to_string(deck.join("state.data")).unwrap();
    assert!(data.contains("200 atoms") && data.contains("Velocities"));
    let protocol = std::fs::read_to_string(deck.join("protocol.in")).unwrap();
    let runs: Vec<u64> = protocol
        .lines()
        .filter_map(|l| l.strip_prefix("run "))
        .map(|n| n.parse().unwrap())
        .collect();
    assert_eq!(runs, vec![t.changes[0].0, t.end_step - t.changes[0].0]);
    assert_eq!(protocol.matches("velocity all set").count(), 1);
    // The jump is −(A₂ − A₁) ω cos(ωt + φ) at the change, about −(3 − 2) g/ω at a
    // period end of a scene with φ = 0.
    let jump: f64 = protocol
        .lines()
        .find_map(|l| l.strip_prefix("velocity all set NULL NULL "))
        .and_then(|l| l.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    let expected = -(3.0 - 2.0) * t.scene.gravity / t.scene.omega;
    assert!(
        (jump - expected).abs() < 1e-3 * expected.abs(),
        "jump {jump} against {expected}"
    );

    // Our frames as a dump in the plates' frame, imported back.
    let ours = frames(&archive);
    let dump = dir.join("dump.lammpstrj");
    studies::lammps::write_dump_of(&t.scene, &ours, &dump).unwrap();
    let imported = dir.join("imported.mcap");
    let done =
        studies::lammps::import(&archive, &dump, &imported, "LAMMPS (test, no LAMMPS)").unwrap();
    assert_eq!(done.frames, ours.len());
    let back = frames(&imported);
    assert_eq!(back.len(), ours.len());
    let (mut dx, mut dv) = (0.0f64, 0.0f64);
    for (a, b) in ours.iter().zip(&back) {
        assert_eq!((a.step, &a.ids, a.gamma), (b.step, &b.ids, b.gamma));
        for (x, y) in a.position.iter().zip(&b.position) {
            dx = dx.max((x - y).abs());
        }
        for (x, y) in a.velocity.iter().zip(&b.velocity) {
            dv = dv.max((x - y).abs());
        }
    }
    // f32 frames: one more rounding, of millimetre positions (≤ 1e-10 m) and of speeds
    // below 1 m/s (≤ 1e-7 m/s).
    assert!(dx < 1e-9 && dv < 1e-6, "worst differences {dx} m, {dv} m/s");
    let reader = ArchiveReader::open(&imported).unwrap();
    assert!(reader.run_metadata().unwrap().tool.starts_with("LAMMPS"));
    let kinds: Vec<&str> = reader
        .messages()
        .unwrap()
        .filter_map(|m| match m.unwrap() {
            Message::Event(e) => Some(e.event_kind().unwrap().name()),
            Message::Diagnostics(_) | Message::Checkpoint(_) => Some("ours"),
            _ => None,
        })
        .collect();
    assert!(kinds.contains(&"gamma_changed") && kinds.contains(&"run_finished"));
    assert!(!kinds.contains(&"ours"), "our diagnostics are left out");
    assert_eq!(reader.final_state().unwrap(), schemas::RunState::Finished);

    // The study's measure reads both archives alike.
    let table = studies::model::measure_archives(&[archive, imported], 0.3).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 4, "{table}");
    assert_eq!(
        lines[1].split_once(',').unwrap().1,
        lines[2].split_once(',').unwrap().1,
        "the same frames give the same verdicts:\n{table}"
    );
    assert!(lines[3].contains("melts"), "{table}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_dump_missing_a_frame_is_refused() {
    let dir = scratch("missing");
    let archive = step_run(&dir);
    let t = studies::lammps::template(&archive).unwrap();
    let mut ours = frames(&archive);
    ours.remove(3);
    let dump = dir.join("dump.lammpstrj");
    studies::lammps::write_dump_of(&t.scene, &ours, &dump).unwrap();
    let err = studies::lammps::import(&archive, &dump, &dir.join("x.mcap"), "test").unwrap_err();
    assert!(
        format!("{err:#}").contains("no snapshot at step"),
        "{err:#}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
