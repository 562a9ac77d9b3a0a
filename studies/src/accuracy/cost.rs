//! Cost growth: engine wall time per simulated second and heap memory per particle
//! against N, at the scene's density and time step.

use std::time::Instant;

use anyhow::Result;
use simulate::scene::Scene;

/// One N of the cost table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostRow {
    pub count: usize,
    pub steps: u64,
    pub ns_per_particle_step: f64,
    pub wall_per_simulated_second: f64,
    /// Heap memory the engine holds while stepping (state, neighbor list, cells), bytes
    /// per particle (NaN when the counting allocator is not installed).
    pub bytes_per_particle: f64,
}

/// Times `steps` steps (after `warm` untimed ones) of `scene` from its initial condition.
pub fn measure(scene: &Scene, warm: u64, steps: u64) -> Result<CostRow> {
    let before = super::alloc::live_bytes();
    let mut e = super::measure::from_initial_condition(scene)?;
    e.advance(warm)?;
    let after = super::alloc::live_bytes();
    let t0 = Instant::now();
    e.advance(steps)?;
    let wall = t0.elapsed().as_secs_f64();
    let n = scene.count as f64;
    Ok(CostRow {
        count: scene.count,
        steps,
        ns_per_particle_step: wall * 1e9 / (steps as f64 * n),
        wall_per_simulated_second: wall / (steps as f64 * scene.dt),
        bytes_per_particle: match (before, after) {
            (Some(b), Some(a)) => (a as f64 - b as f64) / n,
            _ => f64::NAN,
        },
    })
}
