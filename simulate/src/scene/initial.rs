//! The `[initial]` table: the kind of start, its seed, velocities and jitter.

use super::raw::RawInitial;
use super::{Check, D};
use serde::{Deserialize, Serialize};

/// Kind of initial condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum InitialKind {
    Random,
    SquareBilayer,
    Hexagonal,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Initial {
    pub kind: InitialKind,
    pub seed: u64,
    /// Per-component rms of the initial velocities, m/s.
    pub velocity_rms: f64,
    /// Rms displacement of an ordered start, m.
    pub jitter: f64,
}

/// σ = `diameter` m; `packing_fraction` is ρ (a hexagonal start holds ρ ≤ 1).
pub(super) fn resolve(
    c: &mut Check,
    ini: &RawInitial,
    diameter: f64,
    packing_fraction: f64,
) -> Initial {
    let kind = match c.choice(
        "initial.kind",
        &ini.kind,
        D.initial_kind,
        &["random", "square_bilayer", "hexagonal"],
    ) {
        "square_bilayer" => InitialKind::SquareBilayer,
        "hexagonal" => InitialKind::Hexagonal,
        _ => InitialKind::Random,
    };
    let initial = Initial {
        kind,
        seed: c.int("initial.seed", ini.seed, D.seed, 0, i64::MAX) as u64,
        velocity_rms: c.num(
            "initial.velocity_rms",
            ini.velocity_rms,
            D.velocity_rms,
            |x| x >= 0.0,
            "≥ 0 m/s",
        ),
        jitter: diameter
            * c.num(
                "initial.jitter_diameters",
                ini.jitter_diameters,
                D.jitter_diameters,
                |x| (0.0..=0.2).contains(&x),
                "0 ≤ jitter ≤ 0.2 diameters",
            ),
    };
    if kind == InitialKind::Hexagonal && packing_fraction > 1.0 {
        c.fail(
            "initial.kind",
            "\"hexagonal\"",
            format!("a hexagonal monolayer holds ρ ≤ 1, this scene has ρ = {packing_fraction:.4}"),
        );
    }
    initial
}
