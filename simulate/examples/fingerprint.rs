//! Bit-level fingerprints of short runs of scene variants that use every contact part,
//! both side boundaries and both kernels, on 1 and 2 threads, for checking that a change
//! to the engine leaves every trajectory bit-identical: run it before and after the
//! change and compare the output (the `fingerprints` test of the `tests` crate compares
//! `fingerprint 1000` with `data/golden/fingerprints.txt`).
//! `fingerprint [STEPS]` (default 6000: STEPS/100 calls of uneven length, ≈ 0.9 STEPS steps).

// The variants and the hash, shared with the test.
#[path = "../../tests/src/fingerprint.rs"]
mod fingerprint;

fn main() {
    let steps: u64 = std::env::args()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(6000);
    for line in fingerprint::lines(steps) {
        println!("{line}");
    }
}
