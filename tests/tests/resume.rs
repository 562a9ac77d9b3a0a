//! Archive round trips through `simulate::run`: a run of 2T and a run stopped at T and
//! resumed for T write identical particle frames, plate samples, events and diagnostics
//! (all but the wall-clock fields) from T on; frames decode to the engine's state.

use schemas::Message;
use simulate::run::{RunEnd, RunOptions, resume, run};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    tests::scratch_path("resume", name)
}

const SCENE: &str = tests::RESUME_LAYER;

fn messages(path: &Path) -> Vec<Message> {
    tests::archive_messages(path)
}

#[test]
fn stopped_and_resumed_run_writes_what_the_uninterrupted_run_wrote() {
    let trip = tests::stop_and_resume("resume-round-trip", SCENE, 0.15);
    assert!(trip.full.frames > 20);
    let (all, resumed, head) = (&trip.all, &trip.resumed, &trip.head);
    let t_stop = trip.stopped.time;
    // The continuation starts with the run's geometry at its first step and its
    // `resumed` event, then repeats the full run's messages after the stop, exactly.
    let (Message::Geometry(g0), Message::Geometry(g1)) = (&all[0], &resumed[0]) else {
        panic!("a run's first message is its geometry");
    };
    assert!(g1.time > 0.0 && g1.time <= t_stop, "{} {t_stop}", g1.time);
    assert_eq!(
        &schemas::Geometry {
            time: 0.0,
            step: 0,
            ..g1.clone()
        },
        g0
    );
    assert!(
        matches!(&resumed[1], Message::Event(e) if e.kind == schemas::EventKind::Resumed.code())
    );
    let after: Vec<&Message> = all.iter().filter(|m| m.time() > t_stop).collect();
    let continued: Vec<&Message> = resumed[2..].iter().collect();
    assert_eq!(
        after.len(),
        continued.len(),
        "message counts after t = {t_stop}"
    );
    let frames = after
        .iter()
        .filter(|m| matches!(m, Message::Frame64(_)))
        .count();
    assert!(frames >= 10, "only {frames} frames compared");
    for (k, (x, y)) in after.iter().zip(&continued).enumerate() {
        assert!(
            x == y,
            "message {k} after the stop differs: {}",
            describe(x, y)
        );
    }
    // The stopped file holds exactly the full run's messages up to the stop, then its
    // interruption event.
    let before: Vec<&Message> = all.iter().filter(|m| m.time() <= t_stop).collect();
    for (x, y) in before.iter().zip(head) {
        if !matches!(x, Message::Event(_) | Message::Checkpoint(_)) {
            assert_eq!(*x, y);
        }
    }
    assert!(head.iter().any(
        |m| matches!(m, Message::Event(e) if e.kind == schemas::EventKind::RunInterrupted.code())
    ));
}

#[test]
fn existing_output_is_not_overwritten_without_asking() {
    let scene = scratch("scene-exists.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let out = scratch("exists.mcap");
    std::fs::write(&out, b"precious").unwrap();
    let err = run(
        &scene,
        &out,
        &RunOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("already exists"), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
}

#[test]
fn unwritable_output_gets_a_clear_error() {
    let scene = scratch("scene-unwritable.toml");
    std::fs::write(&scene, SCENE).unwrap();
    // A missing directory would be made, so the output goes under a plain file.
    let file = scratch("plain-file");
    std::fs::write(&file, b"not a directory").unwrap();
    let out = file.join("run.mcap");
    let err = run(
        &scene,
        &out,
        &RunOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains(&*out.to_string_lossy()) && text.contains("in the way"),
        "{text}"
    );
    if Path::new("/dev/full").exists() {
        let err = run(
            &scene,
            Path::new("/dev/full"),
            &RunOptions {
                quiet: true,
                overwrite: true,
                ..Default::default()
            },
        )
        .unwrap_err();
        let text = format!("{err}");
        assert!(text.contains("/dev/full"), "{text}");
    }
}

/// Where two messages differ, briefly.
fn describe(x: &Message, y: &Message) -> String {
    match (x, y) {
        (Message::Frame64(a), Message::Frame64(b)) => {
            let worst = |p: &[f64], q: &[f64]| {
                p.iter()
                    .zip(q)
                    .map(|(u, v)| (u - v).abs())
                    .fold(0.0, f64::max)
            };
            format!(
                "frame t = {} vs {}: max |Δposition| {:e}, |Δvelocity| {:e}, |Δspin| {:e}",
                a.time,
                b.time,
                worst(&a.position, &b.position),
                worst(&a.velocity, &b.velocity),
                worst(&a.spin, &b.spin)
            )
        }
        _ => format!("{:?} vs {:?}", x.kind(), y.kind()),
    }
}

/// A finished run of `SCENE` into `name.mcap` (made once per test).
fn finished_run(name: &str) -> (PathBuf, PathBuf) {
    let scene = scratch(&format!("{name}.toml"));
    std::fs::write(&scene, SCENE).unwrap();
    let out = scratch(&format!("{name}.mcap"));
    run(&scene, &out, &quiet()).unwrap();
    (scene, out)
}

fn quiet() -> RunOptions {
    RunOptions {
        quiet: true,
        overwrite: true,
        ..Default::default()
    }
}

#[test]
fn a_finished_run_has_nothing_to_resume_unless_extended() {
    let (_, full) = finished_run("done");
    let err = resume(&full, &scratch("nothing.mcap"), &quiet()).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("nothing to resume") && text.contains("--extend"),
        "{text}"
    );
    assert!(
        !scratch("nothing.mcap").exists(),
        "no empty archive is written"
    );

    let last = messages(&full);
    let end = last.iter().map(Message::time).fold(0.0, f64::max);
    let gamma = last
        .iter()
        .rev()
        .find_map(|m| match m {
            Message::Frame64(f) => Some(f.gamma),
            _ => None,
        })
        .unwrap();
    // An extension shorter than a drive period would add nothing; one of 1e300 s would
    // run for ever: both are refused before an output is made.
    for (seconds, wanted) in [
        (0.0, "less than one drive period"),
        (1e-300, "less than one drive period"),
        (1e300, "integration steps in all"),
    ] {
        let out = scratch("not-extended.mcap");
        let err = resume(
            &full,
            &out,
            &RunOptions {
                extend: Some(seconds),
                ..quiet()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains(wanted) && err.contains("--extend"),
            "{seconds}: {err}"
        );
        assert!(!out.exists(), "{seconds}: an archive was written");
    }
    let extended = scratch("extended.mcap");
    let summary = resume(
        &full,
        &extended,
        &RunOptions {
            extend: Some(0.1),
            ..quiet()
        },
    )
    .unwrap();
    assert_eq!(summary.end, RunEnd::Finished);
    assert!(
        (summary.time - (end + 0.1)).abs() < 0.02,
        "{} vs {end}",
        summary.time
    );
    let more = messages(&extended);
    let frames: Vec<_> = more
        .iter()
        .filter_map(|m| match m {
            Message::Frame64(f) => Some(f),
            _ => None,
        })
        .collect();
    assert!(frames.len() >= 5, "{} frames", frames.len());
    assert!(frames.iter().all(|f| f.gamma == gamma && f.time > end));
    assert_eq!(
        schemas::ArchiveReader::open(&extended)
            .unwrap()
            .final_state()
            .unwrap(),
        schemas::RunState::Finished
    );
}

#[test]
fn a_run_killed_before_its_first_checkpoint_resumes_from_the_start() {
    let (_, full) = finished_run("early");
    let bytes = std::fs::read(&full).unwrap();
    // The first checkpoint comes after 0.05 s of a 0.4 s run: a twentieth of the file
    // holds complete chunks but none with a checkpoint.
    let killed = scratch("killed-early.mcap");
    std::fs::write(&killed, &bytes[..bytes.len() / 20]).unwrap();
    let point = simulate::run::resume_point(&killed).unwrap();
    assert!(point.checkpoint.is_none() && point.truncated);
    let continued = scratch("from-start.mcap");
    resume(&killed, &continued, &quiet()).unwrap();
    let all = messages(&full);
    let again = messages(&continued);
    // The same geometry at step 0, then the first event (run_started there, resumed
    // here); everything else is the same.
    assert!(matches!(&again[0], Message::Geometry(g) if g.step == 0));
    assert_eq!(all[0], again[0]);
    assert!(matches!(&again[1], Message::Event(e) if e.kind == schemas::EventKind::Resumed.code()));
    assert_eq!(all.len(), again.len());
    for (k, (x, y)) in all[2..].iter().zip(&again[2..]).enumerate() {
        assert!(x == y, "message {k} differs: {}", describe(x, y));
    }
}

/// Rewrites archive `from` into `to` with its last checkpoint and metadata changed.
fn tampered(
    from: &Path,
    to: &Path,
    checkpoint: impl Fn(&mut schemas::Checkpoint),
    meta: impl Fn(&mut schemas::RunMetadata),
) {
    let reader = schemas::ArchiveReader::open(from).unwrap();
    let mut metadata = reader.run_metadata().unwrap();
    meta(&mut metadata);
    let scene = reader.scene().unwrap().unwrap();
    let mut all: Vec<Message> = reader.messages().unwrap().map(Result::unwrap).collect();
    let last = all
        .iter_mut()
        .rev()
        .find_map(|m| match m {
            Message::Checkpoint(c) => Some(c),
            _ => None,
        })
        .unwrap();
    checkpoint(last);
    // Drop the final event, so the file reads as interrupted-then-killed.
    all.pop();
    let mut w =
        schemas::ArchiveWriter::create(to, &schemas::WriterOptions::new(), &metadata, &scene)
            .unwrap();
    for m in &all {
        w.write_message(m).unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn tampered_checkpoints_and_metadata_are_refused() {
    let (_, full) = finished_run("tamper");
    let bad = scratch("tampered.mcap");
    let refused = |what: &str,
                   checkpoint: &dyn Fn(&mut schemas::Checkpoint),
                   meta: &dyn Fn(&mut schemas::RunMetadata)| {
        tampered(&full, &bad, checkpoint, meta);
        let err = resume(&bad, &scratch("tampered-out.mcap"), &quiet())
            .err()
            .unwrap_or_else(|| panic!("{what}: accepted"));
        err.to_string()
    };
    let text = refused("duplicated id", &|c| c.ids[1] = c.ids[0], &|_| {});
    assert!(
        text.contains("twice") && text.contains("tampered.mcap"),
        "{text}"
    );
    let text = refused("NaN position", &|c| c.position[7] = f64::NAN, &|_| {});
    assert!(
        text.contains("position") && text.contains("NaN") && !text.contains("dt"),
        "{text}"
    );
    let text = refused("absurd box", &|_| {}, &|m| {
        let mut scene: serde_json::Value = serde_json::from_str(&m.scene_json).unwrap();
        scene["boundary"]["Periodic"]["lx"] = serde_json::json!(1e300);
        m.scene_json = scene.to_string();
    });
    assert!(
        text.contains("not a usable scene") && text.contains("lx = 1e300"),
        "{text}"
    );

    // Issue 37: states and geometries the engine would fail on, blaming the time step.
    // Each is refused before an output is made, naming the file, the field, the value
    // and the range allowed.
    let out = scratch("tampered-out.mcap");
    let _ = std::fs::remove_file(&out);
    let text = refused(
        "a particle 1 km up",
        &|c| c.position[3 * 7 + 2] = 1000.0,
        &|_| {},
    );
    assert!(
        text.contains("tampered.mcap")
            && text.contains("z = 1e3 m")
            && text.contains("between the plates")
            && !text.contains("dt"),
        "{text}"
    );
    let text = refused(
        "a particle below the plate",
        &|c| c.position[2] = -1e-3,
        &|_| {},
    );
    assert!(
        text.contains("z = -1e-3 m") && text.contains("between the plates"),
        "{text}"
    );
    let text = refused(
        "a particle far out of the box",
        &|c| c.position[0] = 7.0,
        &|_| {},
    );
    assert!(
        text.contains("x = 7e0 m") && text.contains("periodic box") && !text.contains("dt"),
        "{text}"
    );
    // Two particles a thousandth of σ apart: an overlap of almost σ, which the engine
    // would have found at its first step and blamed on dt.
    let text = refused(
        "two particles on top of each other",
        &|c| {
            for d in 0..3 {
                c.position[3 + d] = c.position[d];
            }
            c.position[3] += 1e-6;
        },
        &|_| {},
    );
    assert!(
        text.contains("tampered.mcap")
            && text.contains("overlapping by 0.999")
            && text.contains("max_overlap_diameters")
            && !text.contains("dt"),
        "{text}"
    );
    fn state_with(c: &mut schemas::Checkpoint, edit: impl Fn(&mut serde_json::Value)) {
        let mut state: serde_json::Value = serde_json::from_str(&c.protocol_state).unwrap();
        edit(&mut state);
        c.protocol_state = state.to_string();
    }
    // A protocol state the scene's protocol cannot be in: a ramp's phase in a step run,
    // and a Γ other than the run's.
    let text = refused(
        "a ramp's phase",
        &|c| {
            state_with(c, |s| {
                s["phase"] = serde_json::json!("Measuring");
            })
        },
        &|_| {},
    );
    assert!(
        text.contains("phase Measuring") && text.contains("a step protocol does not have"),
        "{text}"
    );
    let text = refused(
        "another Γ",
        &|c| {
            state_with(c, |s| {
                let g = s["gamma"].as_f64().unwrap();
                s["gamma"] = serde_json::json!(g + 0.5);
            })
        },
        &|_| {},
    );
    assert!(
        text.contains("gamma = ") && text.contains("that stage of the scene's step protocol"),
        "{text}"
    );
    let text = refused(
        "a negative Γ",
        &|c| {
            state_with(c, |s| {
                s["gamma"] = serde_json::json!(-5.0);
            })
        },
        &|_| {},
    );
    assert!(
        text.contains("gamma = -5") && text.contains("≥ 0"),
        "{text}"
    );
    fn scene_with(m: &mut schemas::RunMetadata, edit: impl Fn(&mut serde_json::Value)) {
        let mut scene: serde_json::Value = serde_json::from_str(&m.scene_json).unwrap();
        edit(&mut scene);
        m.scene_json = scene.to_string();
    }
    // A box of 1e300 m that keeps the plate area (so N, ρ and N_max still agree).
    let text = refused("a consistent box of 1e300 m", &|_| {}, &|m| {
        scene_with(m, |s| {
            let area = s["plate_area"].as_f64().unwrap();
            s["boundary"]["Periodic"]["lx"] = serde_json::json!(1e300);
            s["boundary"]["Periodic"]["ly"] = serde_json::json!(area / 1e300);
        })
    });
    assert!(
        text.contains("not a usable scene")
            && text.contains("boundary.Periodic.lx = 1e300")
            && text.contains("1e6 σ")
            && !text.contains("dt"),
        "{text}"
    );
    let text = refused("a gap of 20 σ", &|_| {}, &|m| {
        scene_with(m, |s| {
            let sigma = s["diameter"].as_f64().unwrap();
            s["gap"] = serde_json::json!(20.0 * sigma);
        })
    });
    assert!(
        text.contains("gap = ") && text.contains("1 < h/σ ≤ 10"),
        "{text}"
    );
    let text = refused("a diameter of 2 m", &|_| {}, &|m| {
        scene_with(m, |s| s["diameter"] = serde_json::json!(2.0))
    });
    assert!(
        text.contains("diameter = 2e0") && text.contains("1e-9 … 1 m"),
        "{text}"
    );
    assert!(!out.exists(), "an output was made");
}

/// A short ramp (4 levels, a checkpoint every 0.25 s) for `--remeasure`.
const RAMP_LAYER: &str = r#"
[particles]
count = 200
[container]
packing_fraction = 0.85
[contact]
contact_time = 5.0e-4
damping = 200.0
friction = 0.5
[initial]
seed = 5
[protocol]
kind = "ramp"
gamma = 2.0
gamma_end = 2.6
gamma_step = 0.2
settle_min = 0.05
settle_max = 0.1
measure = 0.06
steady_window_periods = 3
[output]
precision = "f64"
checkpoint_every = 0.25
"#;

fn events(messages: &[Message]) -> Vec<schemas::ProtocolEvent> {
    messages
        .iter()
        .filter_map(|m| match m {
            Message::Event(e) => Some(e.clone()),
            _ => None,
        })
        .collect()
}

/// Each event carries the Γ the plates are driven at when it is written: a level's
/// events (its measurement's start and end) the level's Γ, though the protocol moves on
/// to the next level before it reports the end; the change and the next level's events
/// the new Γ. Frames and plate samples carry it too.
#[test]
fn a_ramp_stamps_each_event_and_frame_with_the_gamma_in_effect() {
    use schemas::EventKind;
    let scene = scratch("ramp-gamma.toml");
    std::fs::write(&scene, RAMP_LAYER).unwrap();
    let out = scratch("ramp-gamma.mcap");
    assert_eq!(run(&scene, &out, &quiet()).unwrap().end, RunEnd::Finished);
    let all = messages(&out);
    let levels = [2.0, 2.2, 2.4, 2.6];
    let level_gamma = |detail: &str| {
        // "level k (Γ = g), …": the level the event is about.
        let k: usize = detail["level ".len()..]
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        levels[k]
    };
    let (mut ended, mut changed) = (0, 0);
    let mut current = levels[0];
    for m in &all {
        match m {
            Message::Event(e) if e.kind == EventKind::MeasurementEnded.code() => {
                let want = level_gamma(&e.detail);
                assert!((e.gamma - want).abs() < 1e-12, "{e:?}: Γ {want} expected");
                assert_eq!(e.gamma, current, "{e:?}");
                ended += 1;
            }
            Message::Event(e) if e.kind == EventKind::GammaChanged.code() => {
                assert!(e.gamma > current, "{e:?} after Γ = {current}");
                current = e.gamma;
                changed += 1;
            }
            Message::Event(e) => assert_eq!(e.gamma, current, "{e:?}"),
            Message::Plate(p) => assert_eq!(p.gamma, current, "{p:?}"),
            Message::Frame64(f) => assert_eq!(f.gamma, current, "frame at t = {}", f.time),
            _ => {}
        }
    }
    assert_eq!((ended, changed), (4, 3), "events of four levels");
}

#[test]
fn a_ramp_level_is_remeasured_longer_from_the_checkpoint_before_it() {
    use schemas::EventKind;
    use simulate::run::Remeasure;
    let scene = scratch("ramp.toml");
    std::fs::write(&scene, RAMP_LAYER).unwrap();
    let full = scratch("ramp.mcap");
    assert_eq!(run(&scene, &full, &quiet()).unwrap().end, RunEnd::Finished);
    let all = messages(&full);
    let started = |ms: &[Message], level: u32| {
        events(ms)
            .into_iter()
            .find(|e| e.kind == EventKind::MeasurementStarted.code() && e.stage == level)
            .unwrap_or_else(|| panic!("level {level} was measured"))
    };
    // Level 3 of 4 (Γ = 2.4), measured 0.06 s in the ramp, measured again for 0.25 s.
    let original = started(&all, 2);
    let branch = scratch("ramp-level.mcap");
    let options = RunOptions {
        remeasure: Some(Remeasure {
            gamma: 2.4,
            seconds: 0.25,
        }),
        ..quiet()
    };
    let summary = resume(&full, &branch, &options).unwrap();
    assert_eq!(summary.end, RunEnd::Finished);
    let more = messages(&branch);
    let log = events(&more);
    let resumed = log
        .iter()
        .find(|e| e.kind == EventKind::Resumed.code())
        .unwrap();
    assert!(
        resumed
            .detail
            .contains("re-measuring ramp level 3 of 4 (Γ = 2.4) for 0.25 s"),
        "{}",
        resumed.detail
    );
    // It starts from a checkpoint taken before the level's window opened.
    let Message::Geometry(g) = &more[0] else {
        panic!("a continuation starts with its geometry");
    };
    assert!(
        g.step > 0 && g.time <= original.time,
        "{} vs {}",
        g.time,
        original.time
    );
    // Up to that window it replays the ramp exactly: same frames, same window start.
    let again = started(&more, 2);
    assert_eq!((again.step, again.time), (original.step, original.time));
    let frame_at = |ms: &[Message], step: u64| {
        ms.iter().find_map(|m| match m {
            Message::Frame64(f) if f.step == step => Some(f.clone()),
            _ => None,
        })
    };
    let mut compared = 0;
    for m in &more {
        if let Message::Frame64(f) = m
            && f.step <= original.step
        {
            assert_eq!(
                Some(f.clone()),
                frame_at(&all, f.step),
                "frame at step {}",
                f.step
            );
            compared += 1;
        }
    }
    assert!(
        compared >= 5,
        "only {compared} frames compared from t = {} to {}",
        g.time,
        original.time
    );
    // The level is then measured for 0.25 s, and the ramp ends there.
    let ended = log
        .iter()
        .find(|e| e.kind == EventKind::MeasurementEnded.code() && e.time > again.time)
        .expect("the level's window closes");
    assert!(
        (ended.time - original.time - 0.25).abs() < 0.02,
        "window {} s",
        ended.time - original.time
    );
    assert!(
        ended.detail.starts_with("level 2 (Γ = 2.4)"),
        "{}",
        ended.detail
    );
    assert!(
        !log.iter().any(|e| e.stage > 2),
        "the ramp ends at the level"
    );
    assert_eq!(log.last().unwrap().kind, EventKind::RunFinished.code());

    // Refused before an output is made: a Γ that is not a level (the nearest named), a
    // window shorter than a period, --extend with it, and a protocol that is not a ramp.
    for (gamma, seconds, wanted) in [
        (2.5, 0.25, "nearest level is Γ = 2.4"),
        (2.4, 1e-9, "at least one drive period"),
    ] {
        let out = scratch("not-remeasured.mcap");
        let err = resume(
            &full,
            &out,
            &RunOptions {
                remeasure: Some(Remeasure { gamma, seconds }),
                ..quiet()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains(wanted), "{gamma} {seconds}: {err}");
        assert!(!out.exists());
    }
    let err = resume(
        &full,
        &scratch("not-remeasured.mcap"),
        &RunOptions {
            extend: Some(0.1),
            ..options.clone()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("cannot be combined"), "{err}");
    let (_, step_run) = finished_run("not-a-ramp");
    let err = resume(&step_run, &scratch("not-remeasured.mcap"), &options)
        .unwrap_err()
        .to_string();
    assert!(err.contains("not a ramp"), "{err}");
}
