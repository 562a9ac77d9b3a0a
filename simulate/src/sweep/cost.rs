//! `simulate sweep --check`: the number of runs and their cost in core-hours, from the
//! engine timed here once per distinct particle count (the cost per particle-step
//! depends on N through the neighbour structure; the other swept keys change it little),
//! without running anything. The timing runs on as many threads as each run will (1
//! unless `--threads` or the `[slurm]` table's `cpus_per_task` says otherwise), so a
//! one-thread run counts one core.

use super::RunSpec;
use crate::check::{TIMING_SECONDS, time_engine};
use std::collections::BTreeMap;
use std::fmt::Write;

/// The cost of the runs of one particle count.
#[derive(Debug, Clone)]
pub struct CostRow {
    pub count: usize,
    pub runs: usize,
    /// Particle-steps of all these runs (ramps: at their longest).
    pub particle_steps: f64,
    /// Timed on the first run of this count, ns per particle-step.
    pub ns_per_particle_step: f64,
    /// Threads of the timing: those each run will use.
    pub threads: usize,
}

impl CostRow {
    /// Core-hours: wall time at the timed speed times the threads it used.
    pub fn core_hours(&self) -> f64 {
        self.particle_steps * self.ns_per_particle_step * 1e-9 * self.threads as f64 / 3600.0
    }
}

/// Particle-steps of one run: its longest duration over dt, times N.
pub fn particle_steps(run: &RunSpec) -> f64 {
    let s = &run.scene;
    (s.protocol.max_duration() / s.dt).ceil() * s.count as f64
}

/// Times the engine once per distinct N, on the `threads` each run will use, and sums
/// the runs' particle-steps.
pub fn estimate(runs: &[RunSpec], threads: usize) -> Result<Vec<CostRow>, String> {
    let mut by_count: BTreeMap<usize, Vec<&RunSpec>> = BTreeMap::new();
    for r in runs {
        by_count.entry(r.scene.count).or_default().push(r);
    }
    by_count
        .into_iter()
        .map(|(count, of)| {
            let first = of[0];
            let timing = time_engine(&first.scene, TIMING_SECONDS, Some(threads))
                .map_err(|e| format!("run {}: {e}", first.id))?;
            Ok(CostRow {
                count,
                runs: of.len(),
                particle_steps: of.iter().map(|r| particle_steps(r)).sum(),
                ns_per_particle_step: timing.ns_per_particle_step,
                threads: timing.threads,
            })
        })
        .collect()
}

/// The table `--check` prints.
pub fn report(rows: &[CostRow]) -> String {
    let mut out = String::new();
    let runs: usize = rows.iter().map(|r| r.runs).sum();
    let _ = writeln!(
        out,
        "{:>7} {:>5} {:>15} {:>12} {:>8} {:>11}",
        "N", "runs", "particle-steps", "ns/p-step", "threads", "core-hours"
    );
    for r in rows {
        let _ = writeln!(
            out,
            "{:>7} {:>5} {:>15.3e} {:>12.1} {:>8} {:>11.2}",
            r.count,
            r.runs,
            r.particle_steps,
            r.ns_per_particle_step,
            r.threads,
            r.core_hours()
        );
    }
    let total: f64 = rows.iter().map(CostRow::core_hours).sum();
    let steps: f64 = rows.iter().map(|r| r.particle_steps).sum();
    let _ = writeln!(
        out,
        "{:>7} {:>5} {:>15.3e} {:>12} {:>8} {:>11.2}",
        "total", runs, steps, "", "", total
    );
    let _ = writeln!(
        out,
        "(timed here for {TIMING_SECONDS} s per N on the first run of that N, from its initial condition; \
         ramps counted at their longest settling; core-hours = wall time × threads)"
    );
    out
}
