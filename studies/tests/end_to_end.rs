//! The whole path: `simulate` runs a small scene in which a square crystal nucleates
//! (`data/scenes/crystal-small.toml`), writes its archive, and `analyze` streams it back
//! and finds the crystal, with A_c/A_p where it was measured once.
//!
//! Measured once (engine of 69ba930, 2026-12-18): over the frames at t ≥ 2.5 s the mean
//! A_c/A_p was 0.0580 (frames ranged 0.037–0.080) and the largest cluster had ≥ 25
//! particles in all 91 frames. The trajectory is deterministic (same scene and seed on
//! any thread count), so the value is reproduced exactly by an unchanged engine; the
//! bands below are the frames' own spread, so that an engine change at the round-off
//! level (a different realization of the same physics) still passes and a broken
//! pipeline (no crystal found, a wrong area, frames lost) does not.

use std::path::PathBuf;

#[test]
fn simulate_then_analyze_finds_the_crystal_measured_once() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let scene = root.join("data/scenes/crystal-small.toml");
    let dir = std::env::temp_dir().join(format!("vlayer-e2e-{}", std::process::id()));
    let archive = dir.join("crystal.mcap");
    let options = simulate::run::RunOptions {
        quiet: true,
        ..Default::default()
    };
    let summary = simulate::run::run(&scene, &archive, &options).expect("the run");
    assert_eq!(summary.end, simulate::run::RunEnd::Finished);
    assert_eq!(
        summary.frames, 241,
        "one frame per period over 4 s, both ends included"
    );

    let analysis = analyze::analyze_run(
        std::slice::from_ref(&archive),
        &analyze::AnalysisOptions {
            selection: analyze::FrameSelection::All,
            from: 2.5,
            ..Default::default()
        },
        |_| {},
    )
    .expect("the analysis");
    let rows = &analysis.rows;
    assert_eq!(rows.len(), 91, "the frames at t ≥ 2.5 s");
    let mean = rows
        .iter()
        .map(|r| r.summary.square_area_fraction)
        .sum::<f64>()
        / rows.len() as f64;
    assert!(
        (0.037..=0.080).contains(&mean),
        "mean A_c/A_p {mean} outside the measured frames' range 0.037–0.080 (mean 0.0580)"
    );
    let clustered = rows
        .iter()
        .filter(|r| r.summary.largest_cluster_size >= 25)
        .count();
    assert!(
        clustered * 10 >= rows.len() * 8,
        "a crystallite of ≥ 25 in only {clustered} of {} frames",
        rows.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
