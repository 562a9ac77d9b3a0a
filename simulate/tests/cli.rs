//! The `simulate` binary as a user meets it: exit codes and messages on bad input, and a
//! run killed with SIGKILL leaves an archive whose complete chunks read back and from
//! which `resume` continues exactly as the uninterrupted run did.

use schemas::{ArchiveReader, Message, ReadError};
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_simulate");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vlayer-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs `cmd`, which must succeed.
fn succeed(cmd: &mut Command) -> std::process::Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn frames(path: &PathBuf) -> (Vec<schemas::ParticleFrame64>, bool) {
    let reader = ArchiveReader::open(path).unwrap();
    let mut out = Vec::new();
    let mut truncated = false;
    for m in reader.messages().unwrap() {
        match m {
            Ok(Message::Frame64(f)) => out.push(f),
            Ok(_) => {}
            Err(ReadError::Truncated { .. }) => truncated = true,
            Err(e) => panic!("{e}"),
        }
    }
    (out, truncated)
}

#[test]
fn bad_scene_exits_nonzero_naming_file_and_key() {
    let scene = scratch("bad.toml");
    std::fs::write(
        &scene,
        "[particles]\ncount = 10\ncolor = 3\n[protocol]\ngamma = 1\nduration = 1\n",
    )
    .unwrap();
    let out = Command::new(BIN).arg("check").arg(&scene).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml") && err.contains("color"), "{err}");
    let out = Command::new(BIN)
        .args(["run", "/nonexistent/scene.toml", "-o"])
        .arg(scratch("x.mcap"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/scene.toml"));
    // Zero threads is refused (rayon alone would read it as "all cores").
    let out = Command::new(BIN)
        .args(["run", "data/scenes/quick.toml", "--threads", "0", "-o"])
        .arg(scratch("zero.mcap"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--threads") && err.contains("at least 1"),
        "{err}"
    );
    assert!(!scratch("zero.mcap").exists());
    // A thread count far above the cores is a usage error, refused before any pool.
    for args in [
        &["--threads", "99999999999"][..],
        &["--stop-after", "nan"],
        &["--stop-after", "-1"],
    ] {
        let out = Command::new(BIN)
            .args(["run", "data/scenes/quick.toml", "-o"])
            .arg(scratch("many.mcap"))
            .args(args)
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(args[0]) && err.contains(args[1]), "{err}");
        assert!(!scratch("many.mcap").exists());
    }
}

#[test]
fn a_run_that_fails_exits_1_and_ends_its_archive_with_run_failed() {
    // Every impact exceeds this overlap bound: the engine stops the run as unstable.
    let scene = scratch("fails.toml");
    std::fs::write(
        &scene,
        "[particles]\ncount = 100\n[container]\npacking_fraction = 0.8\n\
         [integration]\nmax_overlap_diameters = 1e-9\n[protocol]\ngamma = 3.0\nduration = 2.0\n",
    )
    .unwrap();
    let out = scratch("fails.mcap");
    let run = Command::new(BIN)
        .args(["run", "-q", "--overwrite", "-o"])
        .arg(&out)
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("run_failed"), "{err}");
    let reader = ArchiveReader::open(&out).unwrap();
    assert_eq!(reader.final_state().unwrap(), schemas::RunState::Failed);
}

#[test]
fn run_makes_a_missing_output_directory_and_says_why_it_cannot() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    // A fresh checkout has no out/: the README's first command writes out/quick.mcap.
    let dir = scratch("made");
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("deeper").join("q.mcap");
    let stopped = Command::new(BIN)
        .args([
            "run",
            "data/scenes/quick.toml",
            "--quiet",
            "--stop-after",
            "0.05",
            "-o",
        ])
        .arg(&out)
        .current_dir(root)
        .status()
        .unwrap();
    assert_eq!(stopped.code(), Some(3), "--stop-after exits 3");
    let reader = ArchiveReader::open(&out).unwrap();
    let read = reader
        .messages()
        .unwrap()
        .map(|m| m.map(|_| ()))
        .collect::<Result<Vec<_>, _>>();
    assert!(!read.unwrap().is_empty());
    // A directory that cannot be made (a file is in the way): a non-zero exit and one
    // message that names the output, the directory and the cause, each once.
    let file = scratch("plain-file");
    std::fs::write(&file, "not a directory").unwrap();
    let out = Command::new(BIN)
        .args(["run", "data/scenes/quick.toml", "--quiet", "-o"])
        .arg(file.join("q.mcap"))
        .current_dir(root)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot create the directory"), "{err}");
    assert_eq!(err.matches("q.mcap").count(), 1, "{err}");
    assert_eq!(
        err.matches("a file of that name is in the way").count(),
        1,
        "{err}"
    );
}

#[test]
fn sigkilled_run_is_readable_and_resumes_exactly() {
    let scene = scratch("kill.toml");
    std::fs::write(
        &scene,
        r#"
[particles]
count = 1000
[container]
packing_fraction = 0.85
[contact]
friction = 0.5
[protocol]
gamma = 2.0
duration = 1.5
[output]
precision = "f64"
checkpoint_every = 0.05
"#,
    )
    .unwrap();
    let (full, killed, resumed) = (
        scratch("full.mcap"),
        scratch("killed.mcap"),
        scratch("resumed.mcap"),
    );
    let ok = Command::new(BIN)
        .args(["run", "-q", "--overwrite", "-o"])
        .arg(&full)
        .arg(&scene)
        .status()
        .unwrap();
    assert!(ok.success());
    let (all, _) = frames(&full);

    let mut child = Command::new(BIN)
        .args(["run", "-q", "--overwrite", "-o"])
        .arg(&killed)
        .arg(&scene)
        .spawn()
        .unwrap();
    // Kill it once a few hundred kB (several checkpoints) are on disk, mid-run.
    let t0 = Instant::now();
    while std::fs::metadata(&killed).map(|m| m.len()).unwrap_or(0) < 600_000 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "run produced too little output"
        );
        if child.try_wait().unwrap().is_some() {
            panic!("run finished before it could be killed; make the scene longer");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let (head, truncated) = frames(&killed);
    assert!(truncated, "a killed run's archive must read as truncated");
    assert!(!head.is_empty() && head.len() < all.len());
    assert_eq!(
        head[..],
        all[..head.len()],
        "frames before the kill differ from the full run"
    );

    succeed(
        Command::new(BIN)
            .args(["resume", "-q", "--overwrite", "-o"])
            .arg(&resumed)
            .arg(&killed),
    );
    let (tail, truncated) = frames(&resumed);
    assert!(!truncated && !tail.is_empty());
    // The continuation opens with the run's geometry, at its own first step.
    let geometry = |p: &PathBuf| ArchiveReader::open(p).unwrap().geometry().unwrap().unwrap();
    let (g0, g1) = (geometry(&full), geometry(&resumed));
    assert_eq!((g0.time, g0.step), (0.0, 0));
    assert!(
        g1.step > 0 && g1.step < tail[0].step,
        "{} {}",
        g1.step,
        tail[0].step
    );
    assert_eq!(
        schemas::Geometry {
            time: 0.0,
            step: 0,
            ..g1
        },
        g0
    );
    let start = all
        .iter()
        .position(|f| f.step == tail[0].step)
        .expect("resumed frames are on the full run's schedule");
    assert_eq!(
        tail[..],
        all[start..],
        "resumed frames differ from the uninterrupted run"
    );
}

/// Starts `simulate run` of a 30 s scene (minutes of wall time) into `NAME.mcap`, its
/// scene written to `NAME.toml`.
fn spawn_long_run(name: &str) -> (std::process::Child, PathBuf) {
    let scene = scratch(&format!("{name}.toml"));
    std::fs::write(
        &scene,
        "[particles]\ncount = 1000\n[container]\npacking_fraction = 0.85\n[protocol]\ngamma = 2.0\nduration = 30.0\n",
    )
    .unwrap();
    let out = scratch(&format!("{name}.mcap"));
    let child = Command::new(BIN)
        .args(["run", "-q", "--overwrite", "-o"])
        .arg(&out)
        .arg(&scene)
        .spawn()
        .unwrap();
    (child, out)
}

/// Sends `signal` (a `kill` option such as "-TERM") to a long run once it has written
/// some data, and returns its exit code and archive.
fn signalled_run(name: &str, signal: &str) -> (Option<i32>, PathBuf) {
    let (mut child, out) = spawn_long_run(name);
    let t0 = Instant::now();
    while std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0) < 200_000 {
        assert!(t0.elapsed() < Duration::from_secs(120));
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    (child.wait().unwrap().code(), out)
}

#[test]
fn sigint_exits_130_and_the_archive_says_interrupted() {
    let (code, out) = signalled_run("int", "-INT");
    assert_eq!(code, Some(130), "SIGINT exits 128 + 2");
    let reader = ArchiveReader::open(&out).unwrap();
    assert_eq!(
        reader.final_state().unwrap(),
        schemas::RunState::Interrupted
    );
}

#[test]
fn sigterm_finishes_the_archive_with_an_interrupted_event() {
    let (code, out) = signalled_run("term", "-TERM");
    assert_eq!(code, Some(143), "SIGTERM exits 128 + 15");
    let reader = ArchiveReader::open(&out).unwrap();
    assert!(
        reader.summary().unwrap().is_finished_cleanly(),
        "SIGTERM must leave a complete file"
    );
    assert_eq!(
        reader.final_state().unwrap(),
        schemas::RunState::Interrupted
    );
    let events: Vec<u8> = reader
        .messages()
        .unwrap()
        .filter_map(|m| match m.unwrap() {
            Message::Event(e) => Some(e.kind),
            _ => None,
        })
        .collect();
    assert_eq!(
        events.last(),
        Some(&schemas::EventKind::RunInterrupted.code())
    );
    assert!(
        reader
            .messages()
            .unwrap()
            .any(|m| matches!(m, Ok(Message::Checkpoint(_)))),
        "a checkpoint to resume from"
    );
}

#[test]
fn check_refuses_a_scene_whose_initial_condition_cannot_be_made() {
    // Valid keys and values, but no hexagonal lattice fits this many spheres in the box:
    // `run` could not start, so `check` must not call the scene valid.
    let scene = scratch("hexagonal-too-dense.toml");
    std::fs::write(
        &scene,
        "[particles]\ncount = 300\n[container]\npacking_fraction = 0.95\n\
         [initial]\nkind = \"hexagonal\"\n[protocol]\ngamma = 2\nduration = 1\n",
    )
    .unwrap();
    let out = Command::new(BIN).arg("check").arg(&scene).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("hexagonal-too-dense.toml") && err.contains("initial.kind = \"hexagonal\""),
        "{err}"
    );
}

/// The number after `key` in `text` (up to the next space).
fn number_after(text: &str, key: &str) -> f64 {
    let rest = &text[text
        .find(key)
        .unwrap_or_else(|| panic!("no {key:?} in {text}"))
        + key.len()..];
    // A number may end a clause ("e = 0.9500,", "v = 0.01 m/s:").
    let word = rest.split_whitespace().next().unwrap();
    word.trim_end_matches([',', ':']).parse().unwrap()
}

#[test]
fn check_estimates_the_cost_from_a_timing_of_the_scene_here() {
    let out = succeed(
        Command::new(BIN)
            .args(["check", "data/scenes/quick.toml"])
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/..")),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let n = number_after(&text, "N = ");
    let ns = number_after(&text, " here at ");
    let steps = number_after(&text, "timed on this machine: ");
    let seconds = number_after(&text, "from its initial condition in ");
    // The rate is the timed steps' (printed to 3 digits for the time: 1 % tolerance).
    let rate = seconds * 1e9 / (steps * n);
    assert!(
        ns > 0.0 && (ns - rate).abs() <= 0.01 * rate + 0.05,
        "{ns} vs {rate}\n{text}"
    );
    // And the estimate is the run's particle-steps at that rate.
    let cost = &text[text.find("\ncost\n").expect("a cost section")..];
    let particle_steps = number_after(cost, " steps = ");
    let estimate = number_after(&text, "particle-steps ≈ ");
    let expect = particle_steps * ns * 1e-9;
    assert!(
        (estimate - expect).abs() <= 0.06 + 0.01 * expect,
        "{estimate} vs {expect}\n{text}"
    );
    // --threads chooses the pool the cost is timed on, as it does for `run`.
    let out = succeed(
        Command::new(BIN)
            .args(["check", "data/scenes/quick.toml", "--threads", "1"])
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/..")),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains(" s on 1 thread "), "{text}");
    let out = Command::new(BIN)
        .args(["check", "data/scenes/quick.toml", "--threads", "0"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn set_overrides_a_scene_key_and_the_archive_records_it() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let out = scratch("set.mcap");
    succeed(
        Command::new(BIN)
            .args(["run", "data/scenes/quick.toml", "--quiet", "--overwrite"])
            .args(["--set", "contact.damping=262.5", "--set", "initial.seed=11"])
            .args(["--set", "protocol.duration=0.02", "-o"])
            .arg(&out)
            .current_dir(root),
    );
    let reader = ArchiveReader::open(&out).unwrap();
    let scene: serde_json::Value =
        serde_json::from_str(&reader.run_metadata().unwrap().scene_json).unwrap();
    assert_eq!(scene["pair"]["damping"], 262.5, "{scene}");
    assert_eq!(scene["initial"]["seed"], 11, "{scene}");
    // The geometry record is the first message, and says what scene_json says.
    let first = reader.messages().unwrap().next().unwrap().unwrap();
    let Message::Geometry(g) = first else {
        panic!("the first message is {:?}, not the geometry", first.kind());
    };
    assert_eq!(reader.geometry().unwrap().as_ref(), Some(&g));
    assert_eq!((g.time, g.step, g.count), (0.0, 0, 200));
    assert_eq!(g.diameter, scene["diameter"].as_f64().unwrap());
    assert_eq!(g.mass, scene["mass"].as_f64().unwrap());
    assert_eq!(g.gap, scene["gap"].as_f64().unwrap());
    assert_eq!(g.frequency, scene["frequency"].as_f64().unwrap());
    assert_eq!(g.gravity, scene["gravity"].as_f64().unwrap());
    assert_eq!(
        g.packing_fraction,
        scene["packing_fraction"].as_f64().unwrap()
    );
    let periodic = &scene["boundary"]["Periodic"];
    assert_eq!(
        g.boundary(),
        Ok(schemas::geometry::Boundary::Periodic {
            lx: periodic["lx"].as_f64().unwrap(),
            ly: periodic["ly"].as_f64().unwrap(),
        })
    );
    assert_eq!(
        g.protocol(),
        Ok(schemas::geometry::ProtocolSummary::Fixed {
            gamma: 2.0,
            duration: 0.02
        })
    );
    assert_eq!(g.levels, [2.0]);
    assert_eq!(
        g.frame_phase,
        scene["output"]["frame_phase"].as_f64().unwrap()
    );
    assert_eq!(g.check(), Ok(()));
    let text = reader.scene().unwrap().unwrap();
    assert!(
        text.contains("#   contact.damping=262.5") && text.contains("damping = 262.5"),
        "{text}"
    );
    let started = reader
        .messages()
        .unwrap()
        .find_map(|m| match m {
            Ok(Message::Event(e)) if e.kind == 0 => Some(e.detail),
            _ => None,
        })
        .unwrap();
    assert!(
        started.contains("--set contact.damping=262.5, initial.seed=11, protocol.duration=0.02"),
        "{started}"
    );
    // An unknown key is a usage error naming the key and --set; a bad value is
    // refused by the scene's own validation, marked as coming from --set.
    let bad = Command::new(BIN)
        .args([
            "check",
            "data/scenes/quick.toml",
            "--set",
            "contact.dampin=1",
        ])
        .current_dir(root)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{err}");
    assert!(
        err.contains("contact.dampin") && err.contains("--set"),
        "{err}"
    );
    let bad = Command::new(BIN)
        .args([
            "check",
            "data/scenes/quick.toml",
            "--set",
            "contact.damping=-1",
        ])
        .current_dir(root)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(1), "{err}");
    assert!(
        err.contains("quick.toml") && err.contains("contact.damping = -1 (from --set)"),
        "{err}"
    );
}

#[test]
fn a_second_writer_of_the_same_output_is_refused_naming_the_first_pid() {
    let (mut first, out) = spawn_long_run("locked");
    let scene = scratch("locked.toml");
    let lock = simulate::lock::lock_path(&out);
    let t0 = Instant::now();
    while simulate::lock::probe(&out) == simulate::lock::LockState::Free {
        assert!(t0.elapsed() < Duration::from_secs(60), "no lock taken");
        assert!(first.try_wait().unwrap().is_none(), "first run ended early");
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(
        simulate::lock::probe(&out),
        simulate::lock::LockState::HeldBy(Some(first.id()))
    );
    let len_before = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
    let second = Command::new(BIN)
        .args(["run", "-q", "--overwrite", "-o"])
        .arg(&out)
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(second.status.code(), Some(1));
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        err.contains(&format!("PID {}", first.id())) && err.contains("locked.mcap"),
        "{err}"
    );
    // The refused writer truncated nothing.
    assert!(std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0) >= len_before);
    first.kill().unwrap();
    first.wait().unwrap();
    // The killed holder's lock is gone with it: a new writer takes the stale file over.
    assert_eq!(simulate::lock::probe(&out), simulate::lock::LockState::Free);
    let _ = std::fs::remove_file(lock);
}

/// Runs `simulate ARGS -q --overwrite -o OUT INPUT`, which must fail with exit 1 and a
/// message holding `expect`; its standard error.
fn refused(args: &[&str], out: &std::path::Path, input: &std::path::Path, expect: &str) -> String {
    let run = Command::new(BIN)
        .args(args)
        .args(["-q", "--overwrite", "-o"])
        .arg(out)
        .arg(input)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr).into_owned();
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(err.contains(expect), "{err}");
    err
}

#[test]
fn a_live_run_is_not_written_through_a_link_nor_its_lock_nor_resumed() {
    let (mut first, out) = spawn_long_run("live");
    let scene = scratch("live.toml");
    let t0 = Instant::now();
    while simulate::lock::probe(&out) == simulate::lock::LockState::Free {
        assert!(t0.elapsed() < Duration::from_secs(60), "no lock taken");
        assert!(first.try_wait().unwrap().is_none(), "first run ended early");
        std::thread::sleep(Duration::from_millis(10));
    }
    let pid = format!("PID {}", first.id());
    let dir = out.parent().unwrap();
    let (sym, hard) = (dir.join("live-sym.mcap"), dir.join("live-hard.mcap"));
    let _ = std::fs::remove_file(&sym);
    let _ = std::fs::remove_file(&hard);
    std::os::unix::fs::symlink(&out, &sym).unwrap();
    std::fs::hard_link(&out, &hard).unwrap();
    // Through a symlink: the lock of the file it leads to.
    refused(&["run"], &sym, &scene, &pid);
    // Through a hard link: the archive's own inode is locked.
    refused(&["run"], &hard, &scene, "under another name");
    // The lock file as an output: refused, and the lock stays the first run's.
    let lock = simulate::lock::lock_path(&out);
    refused(&["run"], &lock, &scene, "lock file of a run writing");
    assert_eq!(
        std::fs::read_to_string(&lock).unwrap(),
        first.id().to_string()
    );
    // A resume of the live run (by any name) would fork it.
    let fork = scratch("live-fork.mcap");
    refused(
        &["resume"],
        &fork,
        &out,
        &format!("being written now (by {pid})"),
    );
    refused(&["resume"], &fork, &hard, "being written now");
    assert!(!fork.exists());
    first.kill().unwrap();
    first.wait().unwrap();
    for p in [sym, hard, out, lock] {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn a_planted_lock_file_is_refused_and_its_target_kept() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let scene = PathBuf::from(format!("{root}/data/scenes/quick.toml"));
    let victim = scratch("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let out = scratch("planted.mcap");
    let lock = simulate::lock::lock_path(&out);
    let _ = std::fs::remove_file(&lock);
    std::os::unix::fs::symlink(&victim, &lock).unwrap();
    refused(&["run"], &out, &scene, "is a symbolic link");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert!(!out.exists());
    std::fs::remove_file(&lock).unwrap();
}

/// As [`refused`], with OUT the same file as INPUT, which must be left as it was.
fn refused_as_own_input(
    args: &[&str],
    out: &std::path::Path,
    input: &std::path::Path,
    expect: &str,
) {
    let before = std::fs::read(input).unwrap();
    refused(args, out, input, expect);
    assert_eq!(std::fs::read(input).unwrap(), before);
}

#[test]
fn output_that_is_the_input_is_refused() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let scene = scratch("self.toml");
    std::fs::copy(format!("{root}/data/scenes/quick.toml"), &scene).unwrap();
    // The same file under another spelling.
    let alias = scene.parent().unwrap().join(".").join("self.toml");
    refused_as_own_input(&["run"], &alias, &scene, "is the scene file");
    let archive = scratch("self.mcap");
    let _stopped = Command::new(BIN)
        .args(["run", "-q", "--overwrite", "--stop-after", "0.05", "-o"])
        .arg(&archive)
        .arg(&scene)
        .status()
        .unwrap();
    refused_as_own_input(&["resume"], &archive, &archive, "is the archive to resume");
}

/// `check` states each law's restitution and contact time at 0.01 m/s, the plates' peak
/// speed Aω and 0.3 m/s; for the soft Hertz scene the Tsuji restitution is the
/// calibrated 0.95 at all three, and the contact time falls with speed as v^{-1/5}
/// (to the 4 printed digits).
#[test]
fn check_prints_restitution_and_contact_time_at_the_typical_impact_speeds() {
    let out = succeed(
        Command::new(BIN)
            .args(["check", "data/scenes/soft-hertz.toml"])
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/..")),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.contains("impacts (unclamped)"))
        .unwrap_or_else(|| panic!("no impact line\n{text}"));
    let parts: Vec<&str> = line.split("   v = ").skip(1).collect();
    assert_eq!(parts.len(), 3, "{line}");
    assert!(parts[1].contains("m/s = Aω"), "{line}");
    let mut speeds_times = Vec::new();
    for p in &parts {
        let v = number_after(&format!("v = {p}"), "v = ");
        assert!((number_after(p, "e = ") - 0.95).abs() < 1e-4, "{line}");
        speeds_times.push((v, number_after(p, "t_c = ")));
    }
    assert_eq!(
        (speeds_times[0].0, speeds_times[2].0),
        (0.01, 0.3),
        "{line}"
    );
    let (v0, t0) = speeds_times[0];
    for &(v, t) in &speeds_times[1..] {
        let want = t0 * (v / v0).powf(-0.2);
        assert!(
            (t - want).abs() < 1e-3 * want,
            "t_c {t} at {v} m/s, want {want}\n{line}"
        );
    }
}

/// With the tangential spring, `check` prints k_t for each law: (2/7) k_n by default
/// for the linear law of `tangential-spring.toml`; none for a law without the spring.
#[test]
fn check_prints_the_tangential_spring_stiffness() {
    let run = |scene: &str| {
        let out = succeed(
            Command::new(BIN)
                .args(["check", scene])
                .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/..")),
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let text = run("data/scenes/tangential-spring.toml");
    for partner in ["pair", "plates"] {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(partner) && l.contains("k_n = "))
            .unwrap_or_else(|| panic!("no {partner} law line\n{text}"));
        let k_n = number_after(line, "k_n = ");
        let ratio = number_after(line, "k_t = ");
        assert!((ratio - 2.0 / 7.0).abs() < 1e-4, "{line}");
        let printed = number_after(&line[line.find("k_t = ").unwrap()..], "k_n = ");
        assert!(
            (printed - 2.0 / 7.0 * k_n).abs() < 1e-3,
            "k_t {printed} N/m, k_n {k_n}: {line}"
        );
    }
    assert!(!run("data/scenes/steel.toml").contains("k_t = "));
}

#[test]
fn check_samples_the_largest_allowed_n() {
    let scene = scratch("ten-million.toml");
    std::fs::write(
        &scene,
        "[particles]\ncount = 10000000\n[container]\npacking_fraction = 0.85\n[protocol]\ngamma = 2.0\nduration = 1.0\n",
    )
    .unwrap();
    let out = succeed(Command::new(BIN).arg("check").arg(&scene));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("N = 10000000") && text.contains("a sample of 20000 particles"),
        "{text}"
    );
}

#[test]
fn a_write_failure_mid_run_says_what_the_archive_kept() {
    // The file-size limit makes a write fail mid-run as a full disk would (with EFBIG;
    // SIGXFSZ is ignored so that the write returns the error).
    let scene = scratch("limited.toml");
    std::fs::write(
        &scene,
        "[particles]\ncount = 1000\n[container]\npacking_fraction = 0.85\n[protocol]\ngamma = 2.0\nduration = 30.0\n[output]\ncheckpoint_every = 0.05\n",
    )
    .unwrap();
    let out = scratch("limited.mcap");
    let run = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f 1500; exec {BIN} run -q --overwrite -o {} {}",
            out.display(),
            scene.display()
        ))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("File too large") && err.contains("keeps every message up to t ="),
        "{err}"
    );
    assert!(err.contains("from its last checkpoint"), "{err}");
    // And it does: the complete chunks read back and resume finds the checkpoint.
    let reader = ArchiveReader::open(&out).unwrap();
    let kept = reader.messages().unwrap().take_while(Result::is_ok).count();
    assert!(kept > 100, "{kept} messages kept");
    let point = simulate::run::resume_point(&out).unwrap();
    assert!(point.checkpoint.is_some());
}

#[test]
fn a_run_whose_output_is_not_a_terminal_prints_progress_lines() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let out = scratch("progress.mcap");
    // stderr is a pipe here; an interval of 0 prints a line at every drive-period end.
    let done = succeed(
        Command::new(BIN)
            .args([
                "run",
                "data/scenes/quick.toml",
                "--overwrite",
                "--threads",
                "1",
            ])
            .args(["--set", "protocol.duration=0.05", "-o"])
            .arg(&out)
            .env(simulate::progress::INTERVAL_VAR, "0")
            .current_dir(root),
    );
    let err = String::from_utf8_lossy(&done.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .collect();
    assert!(lines.len() >= 2, "{err}");
    let last = lines.last().unwrap();
    for part in [
        "t = ",
        " s of ≤ ",
        "Γ = ",
        "level 1 of 1 running",
        "particle-steps/s",
        "ETA ≤ ",
    ] {
        assert!(last.contains(part), "{part:?} missing from {last:?}");
    }
    // With --quiet, none.
    let quiet = succeed(
        Command::new(BIN)
            .args(["run", "data/scenes/quick.toml", "--overwrite", "--quiet"])
            .args(["--set", "protocol.duration=0.02", "-o"])
            .arg(&out)
            .env(simulate::progress::INTERVAL_VAR, "0")
            .current_dir(root),
    );
    assert!(
        quiet.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&quiet.stderr)
    );
    // A bad interval is refused before the run, naming the variable and the value.
    let bad = Command::new(BIN)
        .args(["run", "data/scenes/quick.toml", "--overwrite", "-o"])
        .arg(scratch("progress-bad.mcap"))
        .env(simulate::progress::INTERVAL_VAR, "soon")
        .current_dir(root)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("VLAYER_PROGRESS_SECONDS=\"soon\""), "{err}");
    assert!(!scratch("progress-bad.mcap").exists());
}

#[test]
fn a_mistyped_key_in_a_scene_file_gets_the_hint_that_set_gives() {
    let scene = scratch("typo.toml");
    std::fs::write(
        &scene,
        "[particles]\ncount = 10\n[contact]\ndampng = 200.0\n[protocol]\ngamma = 1\nduration = 1\n",
    )
    .unwrap();
    let out = Command::new(BIN).arg("check").arg(&scene).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let file = String::from_utf8_lossy(&out.stderr);
    assert!(
        file.contains("typo.toml") && file.contains("line 4"),
        "{file}"
    );
    assert!(
        file.contains("`contact.dampng` is not a scene key (`simulate scene-doc` lists them); did you mean `contact.damping`?"),
        "{file}"
    );
    assert!(!file.contains("expected one of"), "{file}");
    let out = Command::new(BIN)
        .args([
            "check",
            "data/scenes/quick.toml",
            "--set",
            "contact.dampng=200",
        ])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap();
    let set = String::from_utf8_lossy(&out.stderr);
    assert!(set.contains("did you mean `contact.damping`?"), "{set}");
    // A key at the top level and a whole unknown table are named too.
    std::fs::write(&scene, "[particles]\ncount = 10\n[partcles]\ncount = 3\n").unwrap();
    let out = Command::new(BIN).arg("check").arg(&scene).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("`partcles` is not a scene key"), "{err}");
}
