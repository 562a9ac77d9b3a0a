//! Trajectory fingerprints: every bit of the state, the loads and the step statistics of
//! short runs of 13 scene variants (`tests::fingerprint`, which together use every
//! contact part, both side boundaries and both kernels), on 1 and 2 threads, against
//! `data/golden/fingerprints.txt` (the output of `fingerprint 1000`, the example of
//! `simulate`). A refactor must leave every line unchanged; a deliberate change of the
//! physics rewrites the file with `VLAYER_BLESS=1`, and the diff shows which variants
//! moved.
//!
//! Bit-level on purpose: the force loop uses only correctly rounded operations (+, −, ×,
//! ÷, √), so a trajectory does not depend on the compiler's mood; a law's constants come
//! from the C library's exp, ln and pow when the scene is resolved, so another libm may
//! need the file blessed again (the golden forces, with their 1e-9 tolerance, are the
//! test that holds across machines).

use tests::fingerprint::{VARIANTS, lines};
use tests::workspace;

const STEPS: u64 = 1000;

#[test]
fn every_variant_keeps_its_fingerprint() {
    let got = lines(STEPS);
    assert_eq!(got.len(), VARIANTS.len());
    for line in &got {
        // Thread independence, whatever the golden file says: the 2-thread columns repeat
        // the 1-thread ones.
        let (one, two) = line
            .split_once(" 1t ")
            .unwrap()
            .1
            .split_once(" 2t ")
            .unwrap();
        assert_eq!(one, two, "{line}");
    }
    let text = got.join("\n") + "\n";
    let path = workspace().join("data/golden/fingerprints.txt");
    if std::env::var_os("VLAYER_BLESS").is_some() {
        std::fs::write(&path, &text).unwrap();
        return;
    }
    let stored = std::fs::read_to_string(&path).unwrap();
    let moved: Vec<String> = stored
        .lines()
        .zip(got.iter())
        .filter(|(want, have)| want != have)
        .map(|(want, have)| format!("  stored {want}\n  now    {have}"))
        .collect();
    assert!(
        moved.is_empty() && stored.lines().count() == got.len(),
        "fingerprints moved ({} of {} variants):\n{}",
        moved.len(),
        got.len(),
        moved.join("\n")
    );
}
