//! `analyze sweep` over a real sweep directory: the merged table has one row per finished
//! run × Γ level with the swept values, unfinished runs are listed and skipped, a second
//! analysis reads only the runs that changed, and the result does not depend on the
//! number of threads.

use analyze::sweep::{SweepOptions, analyze_sweep};
use simulate::run::{RunOptions, resume, run};
use simulate::sweep::{Sweep, SweepDir};
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir()
        .join(format!("vlayer-tests-sweep-{}", std::process::id()))
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A short ramp of 200 spheres, three seeds × two dampings.
const SWEEP: &str = r#"
scene = "quick.toml"
seeds = [1, 2, 3]
[set]
"protocol.kind" = "ramp"
"protocol.gamma_end" = 2.4
"protocol.gamma_step" = 0.4
"protocol.settle_min" = 0.1
"protocol.settle_max" = 0.2
"protocol.measure" = 0.15
[axes]
"contact.damping" = [150.0, 250.0]
"#;

fn quiet() -> RunOptions {
    RunOptions {
        quiet: true,
        ..Default::default()
    }
}

fn csv(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn finished_runs_merge_into_one_table_incrementally_and_thread_count_free() {
    let dir = scratch("sweep");
    // quick.toml without its fixed-protocol duration: the sweep makes it a ramp.
    let quick = std::fs::read_to_string(workspace().join("data/scenes/quick.toml"))
        .unwrap()
        .replace("duration = 0.5\n", "");
    std::fs::write(dir.join("quick.toml"), quick).unwrap();
    std::fs::write(dir.join("sweep.toml"), SWEEP).unwrap();
    let sweep = Sweep::from_file(&dir.join("sweep.toml"), &[]).unwrap();
    let runs = sweep.expand(simulate::sweep::spec::MAX_RUNS).unwrap();
    assert_eq!(runs.len(), 6);
    let sd = SweepDir::new(dir.join("out"));
    simulate::sweep::write(&sd, &sweep, &runs).unwrap();
    // Runs 0000-0004 finish; 0005 stops part-way.
    for r in &runs[..5] {
        run(&sd.scene(&r.id), &sd.archive(&r.id, 0), &quiet()).unwrap();
    }
    let stop = RunOptions {
        stop_after: Some(0.1),
        ..quiet()
    };
    run(&sd.scene("0005"), &sd.archive("0005", 0), &stop).unwrap();

    let out = dir.join("analysis");
    let options = SweepOptions {
        run: analyze::AnalysisOptions::default(),
        transition_threshold: 0.05,
        x_key: None,
        plots: true,
    };
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let report = pool(2).install(|| analyze_sweep(&sd.root, &out, &options).unwrap());
    assert_eq!(report.analysed.len(), 5);
    assert_eq!(
        report.skipped,
        vec![("0005".to_string(), "interrupted".to_string())]
    );
    let levels = csv(&out.join("levels.csv"));
    let header = &levels[0];
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    for name in [
        "id",
        "contact.damping",
        "initial.seed",
        "gamma",
        "square_area_fraction",
        "square_fraction",
        "t_xy_liquid",
        "t_xy_square",
        "lindemann_classic",
        "steady",
    ] {
        col(name);
    }
    // Ramp levels 2.0 and 2.4 (and the first one) for each finished run.
    let ids: std::collections::BTreeSet<&str> =
        levels[1..].iter().map(|r| r[col("id")].as_str()).collect();
    assert_eq!(ids.len(), 5);
    assert!(levels.len() > 5 * 2, "{levels:?}");
    for r in &levels[1..] {
        let run = &runs[r[col("id")].parse::<usize>().unwrap()];
        assert_eq!(
            r[col("contact.damping")].parse::<f64>().unwrap(),
            run.scene.pair.equivalent_damping()
        );
        assert_eq!(
            r[col("initial.seed")].parse::<u64>().unwrap(),
            run.scene.initial.seed
        );
    }
    let summary = csv(&out.join("runs.csv"));
    assert_eq!(summary.len(), 7);
    assert!(
        summary[6].contains(&"interrupted".to_string()),
        "{summary:?}"
    );
    for f in [
        "levels.parquet",
        "runs.parquet",
        "phase_diagram.png",
        "phase_diagram.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }

    // Nothing changed: nothing is read again, and the table is the same, whatever the
    // thread count.
    let before = std::fs::read_to_string(out.join("levels.csv")).unwrap();
    let report = pool(1).install(|| analyze_sweep(&sd.root, &out, &options).unwrap());
    assert!(report.analysed.is_empty());
    assert_eq!(report.cached.len(), 5);
    let fresh = dir.join("analysis-1-thread");
    pool(1).install(|| analyze_sweep(&sd.root, &fresh, &options).unwrap());
    assert_eq!(
        std::fs::read_to_string(fresh.join("levels.csv")).unwrap(),
        before
    );

    // A result cached by another build of the analyzer (which may compute differently)
    // is not reused: run 0000's cache claims another executable, and only it is
    // analysed again, to the same table.
    let json = out.join("runs").join("0000.json");
    let text = std::fs::read_to_string(&json).unwrap();
    let build = concat!("analyze ", env!("CARGO_PKG_VERSION"), " built ");
    assert!(text.contains(build), "{text}");
    let other = text.replacen(build, &format!("{build}1:2;"), 1);
    std::fs::write(&json, other).unwrap();
    let report = analyze_sweep(&sd.root, &out, &options).unwrap();
    assert_eq!(report.analysed, vec!["0000".to_string()]);
    assert_eq!(report.cached.len(), 4);
    assert_eq!(
        std::fs::read_to_string(out.join("levels.csv")).unwrap(),
        before
    );

    // The interrupted run is resumed: only it is analysed.
    resume(&sd.archive("0005", 0), &sd.archive("0005", 1), &quiet()).unwrap();
    let report = analyze_sweep(&sd.root, &out, &options).unwrap();
    assert_eq!(report.analysed, vec!["0005".to_string()]);
    assert_eq!(report.cached.len(), 5);
    assert!(report.skipped.is_empty());
}
