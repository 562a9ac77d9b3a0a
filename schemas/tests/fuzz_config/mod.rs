//! The configuration every fuzz target of the workspace runs with (this file is
//! included by path from the simulate and studies targets too).
//!
//! - `VLAYER_FUZZ_CASES`: cases of each property, 256 by default (CI).
//! - `VLAYER_FUZZ_SEED`: unset runs the gate's fixed seed, so the test command gives the
//!   same cases on every machine and a red CI can be replayed; `random` draws a fresh
//!   seed (the long runs of docs/hardening.md); a number runs that seed. The seed is
//!   printed, and `cargo test` shows it beside proptest's minimal failing input.
//!
//! A failure is kept as a named regression test, not a `proptest-regressions` file.

#![allow(dead_code)]

use proptest::test_runner::{Config, RngSeed};

/// The seed the fuzz targets run with when `VLAYER_FUZZ_SEED` is unset.
pub const GATE_SEED: u64 = 1;

/// Cases of each property: `VLAYER_FUZZ_CASES`, 256 by default.
pub fn cases() -> u32 {
    match std::env::var("VLAYER_FUZZ_CASES") {
        Err(_) => 256,
        Ok(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("VLAYER_FUZZ_CASES={v:?}: must be a whole number")),
    }
}

/// The seed: `VLAYER_FUZZ_SEED`, [`GATE_SEED`] when unset.
pub fn seed() -> u64 {
    match std::env::var("VLAYER_FUZZ_SEED").as_deref() {
        Err(_) => GATE_SEED,
        Ok("random") => {
            use std::hash::{BuildHasher, RandomState};
            RandomState::new().hash_one(std::process::id())
        }
        Ok(v) => v.parse().unwrap_or_else(|_| {
            panic!("VLAYER_FUZZ_SEED={v:?}: must be unset, \"random\" or a whole number")
        }),
    }
}

/// The proptest configuration of a fuzz property.
pub fn config() -> Config {
    let (cases, seed) = (cases(), seed());
    eprintln!("VLAYER_FUZZ_SEED={seed} VLAYER_FUZZ_CASES={cases}");
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}
