//! `simulate sweep`: expansion of a sweep file into runs (product of axes, zip groups,
//! seeds), its manifest, validation before anything is written, and the local backend's
//! idempotence: finished runs are skipped, interrupted ones resumed into a chain whose
//! messages are those of an uninterrupted run; `sweep status` reads it all back.

use schemas::{ArchiveReader, Message, ReadError};
use simulate::sweep::task::{self, Action};
use simulate::sweep::{Sweep, SweepDir};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_simulate");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir()
        .join(format!("vlayer-sweep-{}", std::process::id()))
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A sweep directory with `quick.toml` and the sweep file `body` (after `scene = …`).
fn sweep_file(dir: &Path, body: &str) -> PathBuf {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    std::fs::copy(
        Path::new(root).join("data/scenes/quick.toml"),
        dir.join("quick.toml"),
    )
    .unwrap();
    let path = dir.join("sweep.toml");
    std::fs::write(&path, format!("scene = \"quick.toml\"\n{body}")).unwrap();
    path
}

/// `simulate sweep FILE -o OUT EXTRA…`.
fn simulate_sweep(file: &Path, out: &Path, extra: &[&str]) -> (Option<i32>, String) {
    run(Command::new(BIN)
        .arg("sweep")
        .arg(file)
        .arg("-o")
        .arg(out)
        .args(extra))
}

fn run(cmd: &mut Command) -> (Option<i32>, String) {
    let out = cmd.output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text)
}

#[test]
fn axes_zip_groups_and_seeds_expand_as_a_product_in_file_order() {
    let dir = scratch("expand");
    let file = sweep_file(
        &dir,
        "seeds = [1, 2]\n[axes]\n\"contact.damping\" = [150.0, 200.0, 250.0]\n\
         [[zip]]\nparticles.count = [100, 200]\ncontainer.packing_fraction = [0.7, 0.8]\n",
    );
    let sweep = Sweep::from_file(&file, &[]).unwrap();
    assert_eq!(sweep.runs(), Some(3 * 2 * 2));
    let runs = sweep.expand(simulate::sweep::spec::MAX_RUNS).unwrap();
    // Seeds vary fastest, then the zip group (count and packing fraction together).
    let r = &runs[5];
    assert_eq!(r.id, "0005");
    assert_eq!(r.scene.pair.equivalent_damping(), 200.0);
    assert_eq!(r.scene.count, 100);
    assert!((r.scene.packing_fraction - 0.7).abs() < 1e-12);
    assert_eq!(r.scene.initial.seed, 2);
    assert_eq!(runs[11].scene.count, 200);
    let manifest = simulate::sweep::manifest_csv(&sweep, &runs);
    let lines: Vec<&str> = manifest.lines().collect();
    assert_eq!(
        lines[0],
        "id,contact.damping,particles.count,container.packing_fraction,initial.seed"
    );
    assert_eq!(lines[6], "0005,200.0,100,0.7,2");
    assert_eq!(lines.len(), 13);

    // Written once; the same sweep again is a no-op, another sweep is refused.
    let out = dir.join("out");
    let (code, text) = simulate_sweep(&file, &out, &[]);
    assert_eq!(code, Some(0), "{text}");
    assert_eq!(
        std::fs::read_to_string(out.join("manifest.csv")).unwrap(),
        manifest
    );
    let scene = std::fs::read_to_string(out.join("runs/0005/scene.toml")).unwrap();
    assert!(scene.contains("#   initial.seed=2"), "{scene}");
    let (code, text) = simulate_sweep(&file, &out, &[]);
    assert_eq!(code, Some(0), "{text}");
    let (code, text) = simulate_sweep(&file, &out, &["--set", "protocol.duration=0.4"]);
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("holds another sweep"), "{text}");
}

#[test]
fn every_scene_is_validated_before_anything_is_written() {
    let dir = scratch("invalid");
    // A packing fraction of 0 is refused; the error names the run and its values.
    let file = sweep_file(
        &dir,
        "[axes]\n\"container.packing_fraction\" = [0.8, 0.0]\n",
    );
    let out = dir.join("out");
    let (code, text) = simulate_sweep(&file, &out, &[]);
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("run 0001 (container.packing_fraction=0.0)")
            && text.contains("container.packing_fraction = 0"),
        "{text}"
    );
    assert!(!out.exists());
    // Bad sweep files: an unknown scene key, a zip group of unequal lengths, an unknown
    // top-level key.
    for (body, want) in [
        ("[axes]\n\"contact.dampin\" = [1.0]\n", "contact.damping"),
        (
            "[[zip]]\n\"particles.count\" = [1, 2]\n\"initial.seed\" = [1]\n",
            "vary together",
        ),
        ("seed = [1]\n", "unknown key"),
        ("[axes]\n\"particles.count\" = []\n", "non-empty list"),
    ] {
        let file = sweep_file(&dir, body);
        let (code, text) = simulate_sweep(&file, &out, &[]);
        assert_eq!(code, Some(1), "{body}: {text}");
        assert!(
            text.contains(want) && text.contains("sweep.toml"),
            "{body}: {text}"
        );
    }
}

#[test]
fn check_prints_the_runs_and_their_core_hours_without_writing() {
    let dir = scratch("check");
    let file = sweep_file(
        &dir,
        "seeds = [1, 2, 3]\n[axes]\nparticles.count = [100, 200]\n",
    );
    let out = dir.join("out");
    let (code, text) = simulate_sweep(&file, &out, &["--check"]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("6 runs"), "{text}");
    // One timing per N: a row each, 3 runs each, 0.5 s × 60 Hz... particle-steps exact.
    let sweep = Sweep::from_file(&file, &[]).unwrap();
    let runs = sweep.expand(simulate::sweep::spec::MAX_RUNS).unwrap();
    let steps = |n: usize| {
        runs.iter()
            .filter(|r| r.scene.count == n)
            .map(simulate::sweep::cost::particle_steps)
            .sum::<f64>()
    };
    for n in [100usize, 200] {
        let row = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(&n.to_string()))
            .unwrap_or_else(|| panic!("no row for N = {n}:\n{text}"));
        let f: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(f[1], "3", "{row}");
        let printed: f64 = f[2].parse().unwrap();
        assert!((printed / steps(n) - 1.0).abs() < 1e-3, "{row}");
    }
    assert!(text.contains("total"), "{text}");
    assert!(!out.exists());
    // A run uses 1 thread unless told otherwise, and counts 1 core; --threads 2 counts 2.
    let threads = |text: &str| -> Vec<String> {
        text.lines()
            .filter(|l| l.starts_with("    100") || l.starts_with("    200"))
            .map(|l| l.split_whitespace().nth(4).unwrap().to_string())
            .collect()
    };
    assert_eq!(threads(&text), ["1", "1"], "{text}");
    let (code, text) = simulate_sweep(&file, &out, &["--check", "--threads", "2"]);
    assert_eq!(code, Some(0), "{text}");
    assert_eq!(threads(&text), ["2", "2"], "{text}");
}

/// Every particle frame, plate sample and diagnostics record of a chain of archives, as
/// bytes without wall-clock fields, deduplicated by time (a resumed run repeats what its
/// killed predecessor wrote after its last checkpoint).
fn physics(chain: &[PathBuf]) -> Vec<(u8, u64, String)> {
    let mut out: Vec<(u8, u64, String)> = Vec::new();
    for path in chain {
        for m in ArchiveReader::open(path).unwrap().messages().unwrap() {
            let item = match m {
                Ok(Message::Frame32(f)) => (0, f.time.to_bits(), format!("{f:?}")),
                Ok(Message::Plate(p)) => (1, p.time.to_bits(), format!("{p:?}")),
                Ok(Message::Diagnostics(mut d)) => {
                    d.wall_seconds = 0.0;
                    d.particle_steps_per_second = 0.0;
                    (2, d.time.to_bits(), format!("{d:?}"))
                }
                Ok(_) => continue,
                Err(ReadError::Truncated { .. }) => break,
                Err(e) => panic!("{e}"),
            };
            out.push(item);
        }
    }
    out.sort_by(|a, b| {
        (a.0, f64::from_bits(a.1))
            .partial_cmp(&(b.0, f64::from_bits(b.1)))
            .unwrap()
    });
    out.dedup();
    out
}

/// A sweep of `seeds` (runs of `duration` s, a checkpoint every 0.05 s) expanded in
/// `scratch(name)/out`, with run 0000 run and stopped by `--stop-after stop` (its archive
/// `interrupted`): the sweep file, the sweep directory, and its layout.
fn sweep_with_0000_stopped(
    name: &str,
    seeds: &str,
    duration: f64,
    stop: f64,
) -> (PathBuf, PathBuf, SweepDir) {
    let dir = scratch(name);
    let file = sweep_file(
        &dir,
        &format!(
            "seeds = {seeds}\n[set]\n\"protocol.duration\" = {duration}\n\"output.checkpoint_every\" = 0.05\n"
        ),
    );
    let out = dir.join("out");
    let (code, text) = simulate_sweep(&file, &out, &[]);
    assert_eq!(code, Some(0), "{text}");
    let sd = SweepDir::new(&out);
    let (_, text) = run(Command::new(BIN).arg("sweep-task").arg(&out).args([
        "0000",
        "--quiet",
        "--stop-after",
        &stop.to_string(),
    ]));
    assert_eq!(
        task::final_state(&sd.archive("0000", 0)).unwrap().name(),
        "interrupted",
        "{text}"
    );
    (file, out, sd)
}

#[test]
fn the_local_backend_skips_finished_runs_and_resumes_interrupted_ones() {
    // Run 0000 is stopped part-way, as a requeued or preempted task would be.
    let (file, out, sd) = sweep_with_0000_stopped("local", "[3, 4]", 0.3, 0.12);
    // Runs left and none broken: exit 3 (not done yet), saying so.
    let (code, text) = run(Command::new(BIN).args(["sweep", "status"]).arg(&out));
    assert_eq!(code, Some(3), "{text}");
    assert!(text.contains("2 of 2 runs are not done yet"), "{text}");
    assert!(
        text.contains("0000   interrupted") && text.contains("0001   pending"),
        "{text}"
    );
    // How far it came: to the period end after 0.12 s (60 Hz: 0.133 s) of at most 0.3 s.
    assert!(text.contains("t = 0.133 s of ≤ 0.300 s (44 %)"), "{text}");
    assert!(
        text.contains("simulated: 0.133 s of ≤ 0.600 s (22 %"),
        "{text}"
    );
    // Run 0001 has an archive killed before its first checkpoint: it is replaced.
    std::fs::write(sd.archive("0001", 0), b"not an archive yet").unwrap();
    std::fs::write(sd.archive("0001", 0), {
        let full = std::fs::read(sd.archive("0000", 0)).unwrap();
        full[..600].to_vec()
    })
    .unwrap();
    assert_eq!(
        task::plan(&sd, "0001", false).unwrap(),
        Action::Fresh {
            scene: sd.scene("0001"),
            out: sd.archive("0001", 0)
        }
    );

    // The tasks' logs get a progress line at every period end with an interval of 0.
    let (code, text) = run(Command::new(BIN)
        .arg("sweep")
        .arg(&file)
        .arg("-o")
        .arg(&out)
        .args(["--backend", "local", "-j", "2", "--threads", "1"])
        .env(simulate::progress::INTERVAL_VAR, "0"));
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("2 runs: 2 done"), "{text}");
    assert!(
        text.contains("simulated: 0.600 s of ≤ 0.600 s (100 %"),
        "{text}"
    );
    let log = std::fs::read_to_string(sd.run_dir("0001").join("log.txt")).unwrap();
    assert!(
        log.contains("progress: t = ") && log.contains("level 1 of 1"),
        "{log}"
    );
    assert_eq!(sd.chain("0000").len(), 2);
    assert_eq!(sd.chain("0001").len(), 1);
    assert!(matches!(
        task::plan(&sd, "0000", false).unwrap(),
        Action::Done { .. }
    ));

    // The resumed chain carries exactly the messages of an uninterrupted run.
    let whole = out.parent().unwrap().join("whole.mcap");
    let (code, text) = run(Command::new(BIN)
        .arg("run")
        .arg(sd.scene("0000"))
        .args(["--quiet", "--threads", "2", "-o"])
        .arg(&whole));
    assert_eq!(code, Some(0), "{text}");
    let resumed = physics(&sd.chain("0000"));
    assert!(resumed.len() > 100);
    assert!(resumed == physics(&[whole]), "the resumed chain differs");

    // Again: nothing to do, every task says so and runs nothing.
    let (code, text) = simulate_sweep(&file, &out, &["--backend", "local", "-j", "2"]);
    assert_eq!(code, Some(0), "{text}");
    assert_eq!(sd.chain("0000").len(), 2);
    let log = std::fs::read_to_string(sd.run_dir("0000").join("log.txt")).unwrap();
    assert!(log.contains("finished already"), "{log}");
}

#[test]
fn status_reports_a_running_run_from_its_lock_and_a_signal_interrupts_it() {
    let dir = scratch("running");
    let file = sweep_file(
        &dir,
        "[set]\n\"protocol.duration\" = 60.0\n\"particles.count\" = 1000\n",
    );
    let out = dir.join("out");
    let (code, text) = simulate_sweep(&file, &out, &[]);
    assert_eq!(code, Some(0), "{text}");
    let mut child = Command::new(BIN)
        .arg("sweep-task")
        .arg(&out)
        .args(["0000", "--quiet", "--threads", "1"])
        .spawn()
        .unwrap();
    let lock = simulate::lock::lock_path(&SweepDir::new(&out).archive("0000", 0));
    let t0 = Instant::now();
    while !std::fs::read_to_string(&lock).is_ok_and(|t| !t.is_empty()) {
        assert!(t0.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(20));
    }
    let (_, text) = run(Command::new(BIN).args(["sweep", "status"]).arg(&out));
    assert!(
        text.contains("0000   running") && text.contains(&format!("PID {}", child.id())),
        "{text}"
    );
    // Once its first chunk is written, the run's simulated time shows, and the sweep's.
    let reached = |text: &str| -> Option<f64> {
        let t = text.split("t = ").nth(1)?.split(' ').next()?.parse().ok()?;
        (t > 0.0).then_some(t)
    };
    let t0 = Instant::now();
    let (t, text) = loop {
        let (_, text) = run(Command::new(BIN).args(["sweep", "status"]).arg(&out));
        if let Some(t) = reached(&text) {
            break (t, text);
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "{text}");
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(text.contains(" s of ≤ 60.000 s ("), "{text}");
    assert!(
        text.contains(&format!("simulated: {t:.3} s of ≤ 60.000 s (")),
        "{text}"
    );
    // A second task of the same run is refused while the first writes.
    let (code, text) = run(Command::new(BIN).arg("sweep-task").arg(&out).arg("0000"));
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("is being written by PID"), "{text}");
    Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let exit = child.wait().unwrap();
    assert_eq!(exit.code(), Some(143), "{exit}");
    let (_, text) = run(Command::new(BIN).args(["sweep", "status"]).arg(&out));
    assert!(text.contains("0000   interrupted"), "{text}");
}

#[test]
fn the_example_sweeps_expand_into_valid_scenes() {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../data/sweeps"));
    let mut seen = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let sweep = Sweep::from_file(&path, &[]).unwrap_or_else(|e| panic!("{e}"));
            let runs = sweep
                .expand(simulate::sweep::spec::MAX_RUNS)
                .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(Some(runs.len()), sweep.runs());
            if let Some(table) = &sweep.slurm {
                simulate::sweep::slurm::SlurmOptions::from_table(table, &path)
                    .unwrap_or_else(|e| panic!("{e}"));
            }
            seen += 1;
        }
    }
    assert!(seen >= 2);
    let tiny = Sweep::from_file(&dir.join("tiny.toml"), &[]).unwrap();
    assert_eq!(tiny.runs(), Some(4));
}

/// Run ids are names: `sweep-task DIR ../../escape-run` is refused before any path is
/// made of it, though a scene waits at the place it leads to; so is a manifest holding
/// such an id.
#[test]
fn a_run_id_that_is_a_path_is_refused() {
    let dir = scratch("traversal");
    let file = sweep_file(&dir, "seeds = [1]\n");
    let out = dir.join("a").join("sw");
    let (code, text) = simulate_sweep(&file, &out, &[]);
    assert_eq!(code, Some(0), "{text}");
    // `out/runs/../../escape-run` is `dir/a/escape-run`.
    let escape = dir.join("a").join("escape-run");
    std::fs::create_dir_all(&escape).unwrap();
    std::fs::copy(dir.join("quick.toml"), escape.join("scene.toml")).unwrap();
    for id in ["../../escape-run", "..", "a/b", "x\ntouch PWNED"] {
        let (code, text) = run(Command::new(BIN).arg("sweep-task").arg(&out).arg(id));
        assert_eq!(code, Some(1), "{id:?}: {text}");
        assert!(text.contains("is not a name"), "{id:?}: {text}");
    }
    assert!(!escape.join("run.mcap").exists());
    let manifest = SweepDir::new(&out).manifest();
    std::fs::write(&manifest, "id,initial.seed\n../../escape-run,1\n").unwrap();
    let (code, text) = run(Command::new(BIN).args(["sweep", "status"]).arg(&out));
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("line 2") && text.contains("is not a name"),
        "{text}"
    );
}

/// Every value that goes into the Slurm script is checked before anything is written:
/// a newline in the sweep directory, in a flag or in the `[slurm]` table (each would have
/// run `touch PWNED`), and a `signal_seconds` that wrapped to 5, are refused; a
/// directory with a space and Slurm's `%j` is quoted and its `%` escaped.
#[test]
fn slurm_values_that_would_inject_or_wrap_are_refused() {
    let dir = scratch("slurm-inject");
    let file = sweep_file(&dir, "seeds = [1]\n");
    let slurm = ["--backend", "slurm"];
    let injected = dir.join("sw/x\ntouch PWNED\n#");
    let (code, text) = simulate_sweep(&file, &injected, &slurm);
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("the sweep directory"), "{text}");
    assert!(!dir.join("sw").exists());
    let out = dir.join("out");
    for flag in ["--partition", "--time", "--mem", "--account"] {
        let (code, text) = simulate_sweep(
            &file,
            &out,
            &["--backend", "slurm", flag, "x\ntouch PWNED\n#"],
        );
        assert_eq!(code, Some(2), "{flag}: {text}");
        assert!(text.contains(flag), "{flag}: {text}");
    }
    let (code, text) = simulate_sweep(&file, &out, &["--signal-seconds", "4294967301"]);
    assert_eq!(code, Some(2), "{text}");
    for (table, key) in [
        ("partition = \"x\\ntouch PWNED\\n#\"", "partition"),
        ("extra = [\"--qos=long\\ntouch PWNED\"]", "extra[0]"),
        ("setup = [\"module load gcc\\ntouch PWNED\"]", "setup[0]"),
        ("signal_seconds = 4294967301", "signal_seconds"),
    ] {
        let file = sweep_file(&dir, &format!("seeds = [1]\n[slurm]\n{table}\n"));
        let (code, text) = simulate_sweep(&file, &out, &slurm);
        assert_eq!(code, Some(1), "{key}: {text}");
        assert!(
            text.contains(&format!("[slurm] {key}")) && text.contains("sweep.toml"),
            "{key}: {text}"
        );
    }
    assert!(!out.exists());
    let file = sweep_file(&dir, "seeds = [1]\n");
    let odd = dir.join("slurm a b %j");
    let (code, text) = simulate_sweep(&file, &odd, &slurm);
    assert_eq!(code, Some(0), "{text}");
    let script = std::fs::read_to_string(odd.join("sweep.sbatch")).unwrap();
    let want = format!(
        "#SBATCH --output=\"{}/logs/%A_%a.out\"",
        odd.to_str().unwrap().replace('%', "%%")
    );
    assert!(script.contains(&want), "{want} not in\n{script}");
    assert!(!dir.join("PWNED").exists());
}

/// `n` real-valued scene keys, each of which takes 1.5 as an override.
fn real_keys(n: usize) -> Vec<&'static str> {
    let keys: Vec<&str> = simulate::scene::KEYS
        .iter()
        .map(|k| k.key)
        .filter(|k| {
            *k != "initial.seed"
                && simulate::overrides::Override::new(k, toml_edit::Value::from(1.5))
                    .is_ok_and(|o| o.value.as_float().is_some())
        })
        .take(n)
        .collect();
    assert_eq!(keys.len(), n, "{keys:?}");
    keys
}

/// `[axes]` of `keys`, each of `values` distinct values.
fn axes(keys: &[&str], values: usize) -> String {
    let list: Vec<String> = (1..=values).map(|i| format!("{i}.5")).collect();
    let mut text = "[axes]\n".to_string();
    for k in keys {
        text.push_str(&format!("\"{k}\" = [{}]\n", list.join(", ")));
    }
    text
}

/// The number of runs is counted (with checked arithmetic) before anything is built,
/// and more than `--max-runs` (10⁵ unless raised) is refused, `--check` or not: 10⁹
/// runs used to abort on a 720 GB allocation and 2⁶⁴ runs wrapped to "0 runs".
#[test]
fn a_sweep_of_too_many_runs_is_refused_before_anything_is_built() {
    let dir = scratch("too-many");
    let out = dir.join("out");
    let file = sweep_file(&dir, &axes(&real_keys(9), 10));
    for extra in [&["--check"][..], &[]] {
        let (code, text) = simulate_sweep(&file, &out, extra);
        assert_eq!(code, Some(1), "{text}");
        assert!(
            text.contains("1000000000 runs (10 × 10 × 10 × 10 × 10 × 10 × 10 × 10 × 10), more than the 100000 allowed")
                && text.contains("--max-runs"),
            "{text}"
        );
    }
    let file = sweep_file(&dir, &axes(&real_keys(16), 16));
    let (code, text) = simulate_sweep(&file, &out, &[]);
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("more than 2^64 runs"), "{text}");
    assert!(!out.exists(), "no sweep directory is written");
    // The limit is the flag's: 3 runs pass --max-runs 3 and not --max-runs 2.
    let file = sweep_file(&dir, "seeds = [1, 2, 3]\n");
    let (code, text) = simulate_sweep(&file, &out, &["--check", "--max-runs", "2"]);
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("3 runs (3), more than the 2 allowed"),
        "{text}"
    );
    let (code, text) = simulate_sweep(&file, &out, &["--check", "--max-runs", "3"]);
    assert_eq!(code, Some(0), "{text}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// A swept key overridden by `--set` or `[set]` (the axis value won and the override,
/// NaN here, was never checked), and an axis, seed list or zip group with a value twice
/// (identical runs), are refused naming the key.
#[test]
fn a_swept_key_set_again_or_a_value_given_twice_is_refused() {
    let dir = scratch("set-swept");
    let out = dir.join("out");
    let refused = |body: &str, extra: &[&str], wanted: &[&str]| {
        let file = sweep_file(&dir, body);
        let (code, text) = simulate_sweep(&file, &out, extra);
        assert_eq!(code, Some(1), "{body}: {text}");
        for w in wanted {
            assert!(text.contains(w), "{body}: lacks «{w}»: {text}");
        }
        assert!(!out.exists(), "{body}: a sweep directory was written");
    };
    let axis = "[axes]\n\"contact.damping\" = [150.0, 200.0]\n";
    refused(
        axis,
        &["--set", "contact.damping=nan"],
        &["`contact.damping`: is swept, so --set contact.damping=nan would be overridden"],
    );
    refused(
        &format!("[set]\n\"contact.damping\" = 100.0\n{axis}"),
        &[],
        &["`set.contact.damping`: is also swept"],
    );
    refused(
        "seeds = [1, 1]\n",
        &[],
        &["`initial.seed`: value 1 is given twice (positions 1 and 2)"],
    );
    refused(
        "[axes]\n\"contact.damping\" = [150.0, 200.0, 1.5e2]\n",
        &[],
        &["`contact.damping`: value 1.5e2 is given twice (positions 1 and 3)"],
    );
    refused(
        "[[zip]]\n\"contact.damping\" = [150.0, 150.0]\n\"contact.friction\" = [0.5, 0.5]\n",
        &[],
        &["`contact.damping, contact.friction`: value 150.0, 0.5 is given twice"],
    );
    // Repeats in one column of a zip group are fine when the rows differ.
    let file = sweep_file(
        &dir,
        "[[zip]]\n\"contact.damping\" = [150.0, 150.0]\n\"contact.friction\" = [0.4, 0.5]\n",
    );
    let (code, text) = simulate_sweep(&file, &out, &["--check"]);
    assert_eq!(code, Some(0), "{text}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// Inputs read whole are regular files of at most 16 MiB (`/dev/zero` as a scene, a
/// sweep file or a base scene was read until memory ran out), and what an error quotes
/// of them is cut: a 1 MB key, a 10 MB unterminated string, a 100 kB `--set`.
#[test]
fn special_files_and_huge_echoes_are_refused_briefly() {
    let dir = scratch("special");
    let out = dir.join("out");
    // A bad --set is a usage error (2), the rest exit 1.
    let brief = |code: Option<i32>, text: &str, wanted: &str| {
        let usage = wanted.starts_with("--set");
        assert_eq!(
            code,
            Some(if usage { 2 } else { 1 }),
            "{}",
            &text[..text.len().min(2000)]
        );
        assert!(text.len() < 4000, "{} bytes: {}", text.len(), &text[..2000]);
        assert!(text.contains(wanted), "lacks «{wanted}»: {text}");
    };
    let (code, text) = run(Command::new(BIN).args(["check", "/dev/zero"]));
    brief(
        code,
        &text,
        "/dev/zero: not a regular file (a character device)",
    );
    let (code, text) = simulate_sweep(Path::new("/dev/zero"), &out, &["--check"]);
    brief(code, &text, "/dev/zero: not a regular file");
    let base = dir.join("base-zero.toml");
    std::fs::write(&base, "scene = \"/dev/zero\"\nseeds = [1]\n").unwrap();
    let (code, text) = simulate_sweep(&base, &out, &["--check"]);
    brief(code, &text, "/dev/zero: not a regular file");
    let big = dir.join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(vlayer_cli::MAX_TEXT_INPUT_BYTES + 1)
        .unwrap();
    let (code, text) = run(Command::new(BIN).arg("check").arg(&big));
    brief(code, &text, "larger than 16 MiB");

    let key = "k".repeat(1_000_000);
    let file = sweep_file(&dir, &format!("[axes]\n\"{key}\" = [1.0]\n"));
    let (code, text) = simulate_sweep(&file, &out, &["--check"]);
    brief(code, &text, "more characters left out");
    let file = sweep_file(
        &dir,
        &format!("seeds = [1]\nx = \"{}", "v".repeat(10_000_000)),
    );
    let (code, text) = simulate_sweep(&file, &out, &["--check"]);
    brief(code, &text, "more characters left out");
    let file = sweep_file(&dir, "seeds = [1]\n");
    let long = "w".repeat(100_000);
    for set in [format!("{long}=1"), format!("contact.damping={long}")] {
        let (code, text) = simulate_sweep(&file, &out, &["--check", "--set", &set]);
        brief(code, &text, "--set ");
        assert!(text.contains("more characters left out"), "{text}");
    }
    let scene = dir.join("quick.toml");
    let (code, text) = run(Command::new(BIN)
        .arg("check")
        .arg(&scene)
        .args(["--set", &format!("{long}=1")]));
    brief(code, &text, "--set ");
    assert!(text.contains("not a scene key"), "{text}");
    std::fs::write(
        &scene,
        format!("[particles]\ncount = \"{}\"\n", "s".repeat(1_000_000)),
    )
    .unwrap();
    let (code, text) = run(Command::new(BIN).arg("check").arg(&scene));
    brief(code, &text, "more characters left out");
    assert!(!out.exists());
    std::fs::remove_dir_all(dir).unwrap();
}

/// `sweep-task --stop-after` is parsed as `simulate run`'s is (NaN never stopped the
/// run, `inf` neither), and `--throttle` is at least 1 as the `[slurm]` table's is (0
/// wrote `--array=…%0`).
#[test]
fn sweep_task_and_throttle_numbers_are_checked_as_their_twins_are() {
    let dir = scratch("task-numbers");
    for bad in ["nan", "inf", "-1"] {
        let (code, text) = run(Command::new(BIN)
            .arg("sweep-task")
            .arg(&dir)
            .arg("0000")
            .arg(format!("--stop-after={bad}")));
        assert_eq!(code, Some(2), "{bad}: {text}");
        assert!(
            text.contains("--stop-after") && text.contains("not a simulated time"),
            "{bad}: {text}"
        );
    }
    let file = sweep_file(&dir, "seeds = [1]\n");
    let out = dir.join("out");
    let (code, text) = simulate_sweep(&file, &out, &["--backend", "slurm", "--throttle", "0"]);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("--throttle") && text.contains('0'), "{text}");
    assert!(!out.exists(), "nothing written");
    std::fs::remove_dir_all(dir).unwrap();
}

/// A 1 MB unknown key (in a sweep file, where it is not bounded by the command line's
/// 128 kB) is refused, with a message of bounded length that names the file.
#[test]
fn a_huge_unknown_key_is_refused_with_a_short_message() {
    // That it is refused without comparing megabytes edit by edit is the unit test
    // `only_names_of_about_the_keys_length_are_compared` (simulate/src/overrides.rs).
    let key = "contact.damping".repeat(70_000);
    let err = simulate::overrides::Override::parse(&format!("{key}=1")).unwrap_err();
    assert!(err.to_string().contains("not a scene key"), "{err}");
    let scene = format!("[particles]\ncount = 10\n{}x = 1\n", "k".repeat(1_000_000));
    let err = simulate::scene::Scene::from_toml(&scene, "huge.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("huge.toml") && err.contains("more characters left out") && err.len() < 5000,
        "{err}"
    );
}

/// The summary section's first byte of a finished archive (from its footer).
fn summary_start(bytes: &[u8]) -> usize {
    let footer = bytes.len() - 8 - 29;
    u64::from_le_bytes(bytes[footer + 9..footer + 17].try_into().unwrap()) as usize
}

/// Flips one byte of the file at `path`, at `at(bytes)`.
fn flip(path: &Path, at: impl Fn(&[u8]) -> usize) {
    let mut bytes = std::fs::read(path).unwrap();
    let k = at(&bytes);
    bytes[k] ^= 0x20;
    std::fs::write(path, bytes).unwrap();
}

/// A member archive with one flipped byte (in a chunk of a finished archive, in its
/// summary section, in an earlier archive of a resumed chain) or replaced by junk is
/// `damaged` in `sweep status`, never `done`; re-running the sweep keeps the damaged
/// file as `<name>.damaged` (the archives resumed from it as `.superseded`) and runs
/// the run again, to the messages the undamaged run had.
#[test]
fn a_damaged_member_is_reported_kept_aside_and_run_again() {
    // Run 0000 is a chain of two archives: stopped part-way, then resumed.
    let (file, out, sd) = sweep_with_0000_stopped("damaged", "[1, 2, 3, 4]", 0.2, 0.08);
    let local = ["--backend", "local", "-j", "2"];
    let (code, text) = simulate_sweep(&file, &out, &local);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("4 runs: 4 done"), "{text}");
    assert_eq!(sd.chain("0000").len(), 2);
    let before: Vec<_> = ["0000", "0001", "0002"]
        .iter()
        .map(|id| physics(&sd.chain(id)))
        .collect();

    // 0000: a byte of a chunk of its first (interrupted) archive; 0001: a byte in the
    // middle of the data of its finished archive; 0002: a byte of its summary section;
    // 0003: its archive replaced by random bytes.
    flip(&sd.archive("0000", 0), |b| b.len() / 2);
    flip(&sd.archive("0001", 0), |b| summary_start(b) / 2);
    flip(&sd.archive("0002", 0), |b| {
        (summary_start(b) + b.len() - 37) / 2
    });
    let mut x = 0x2545_f491_4f6c_dd1du64;
    let junk: Vec<u8> = (0..5000)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    std::fs::write(sd.archive("0003", 0), &junk).unwrap();
    let flipped: Vec<Vec<u8>> = [
        sd.archive("0000", 0),
        sd.archive("0001", 0),
        sd.archive("0002", 0),
    ]
    .iter()
    .map(|p| std::fs::read(p).unwrap())
    .collect();

    // A damaged run needs a look: exit 1, saying how many.
    let (code, text) = run(Command::new(BIN).args(["sweep", "status"]).arg(&out));
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("4 of 4 runs failed or are damaged"), "{text}");
    for id in ["0000", "0001", "0002", "0003"] {
        assert!(text.contains(&format!("{id}   damaged")), "{id}: {text}");
    }
    assert!(!text.contains("   done"), "{text}");
    assert!(text.contains("4 runs: 4 damaged"), "{text}");
    let line = |id: &str| {
        text.lines()
            .find(|l| l.starts_with(id))
            .unwrap_or_else(|| panic!("no {id} in {text}"))
            .to_string()
    };
    assert!(line("0000").contains("run.mcap: is corrupt"), "{text}");
    assert!(line("0001").contains("run.mcap: is corrupt"), "{text}");
    assert!(
        line("0002").contains("run.mcap: its summary section is damaged"),
        "{text}"
    );
    assert!(
        line("0003").contains("run.mcap: is not a vlayer archive"),
        "{text}"
    );
    assert!(
        line("0001").contains("keeps it as run.mcap.damaged"),
        "{text}"
    );
    // The reason is cut short; the table names the file, not its whole path.
    for id in ["0000", "0001", "0002", "0003"] {
        assert!(!line(id).contains(out.to_str().unwrap()), "{text}");
        assert!(line(id).chars().count() < 250, "{text}");
    }
    // Nothing of the damaged archives counts as done: 0000's first archive is
    // damaged, so its chain holds nothing intact.
    assert!(
        text.contains("simulated: 0.000 s of ≤ 0.800 s (0 %"),
        "{text}"
    );
    // A task's plan sets the junk aside and starts afresh.
    assert!(matches!(
        task::plan(&sd, "0003", false),
        Ok(Action::Fresh { .. })
    ));
    assert_eq!(
        std::fs::read(sd.run_dir("0003").join("run.mcap.damaged")).unwrap(),
        junk
    );

    // Re-running the sweep runs them again; the damaged files are kept.
    let (code, text) = simulate_sweep(&file, &out, &local);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("4 runs: 4 done"), "{text}");
    assert!(
        text.contains("kept aside: run-1.mcap.superseded, run.mcap.damaged"),
        "{text}"
    );
    for (k, id) in ["0000", "0001", "0002"].iter().enumerate() {
        let kept = sd.run_dir(id).join("run.mcap.damaged");
        assert_eq!(std::fs::read(&kept).unwrap(), flipped[k], "{id}");
        assert_eq!(sd.chain(id).len(), 1, "{id}");
        assert!(physics(&sd.chain(id)) == before[k], "run {id} differs");
        let log = std::fs::read_to_string(sd.run_dir(id).join("log.txt")).unwrap();
        assert!(
            log.contains(&format!("run {id}: ")) && log.contains("run.mcap.damaged and not used"),
            "{log}"
        );
    }
    assert!(sd.run_dir("0000").join("run-1.mcap.superseded").is_file());
    let (code, text) = run(Command::new(BIN).args(["sweep", "status"]).arg(&out));
    assert!(text.contains("4 runs: 4 done"), "{text}");
    assert_eq!(code, Some(0), "every run done: {text}");
    // A second damage never overwrites the first one kept.
    flip(&sd.archive("0001", 0), |b| summary_start(b) / 2);
    let (_, text) = run(Command::new(BIN)
        .arg("sweep-task")
        .arg(&out)
        .args(["0001", "--quiet"]));
    assert!(text.contains("run.mcap.damaged.1"), "{text}");
    assert_eq!(
        std::fs::read(sd.run_dir("0001").join("run.mcap.damaged")).unwrap(),
        flipped[1]
    );
}
