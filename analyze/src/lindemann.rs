//! Lindemann ratios of the crystal over a window of frames (docs/physics.md §5), for the
//! particles that kept one phase (square by default) in every frame of the window.
//!
//! Positions are unwrapped across periodic boundaries frame to frame (a particle moves
//! less than half a box between frames), the crystal's mean drift c(t) over the selected
//! set S is removed, x_i(t) = u_i(t) − c(t), and δ_i(t) = x_i(t) − x̄_i is the
//! displacement from the time average over the T frames of the window.
//!
//! - **classic**: L = √⟨|δ_i(t)|²⟩_{i,t} / a. For independent Gaussian jitter of rms s
//!   per axis, E|δ|² = 2s²(1 − 1/T)(1 − 1/|S|) (the time average and the drift removal
//!   each absorb one degree of freedom), so L = (s/a)·√(2(1 − 1/T)(1 − 1/|S|)).
//! - **relative** (Zahn, Lenke & Maret, PRL 82, 2721 (1999); Bedanov et al. 1985):
//!   γ_L = ⟨|Δu_i − Δu_j|²⟩ / (2a²) over neighbour bonds (i, j), with
//!   Δu_i = x_i(t') − x_i(t) the displacement between two snapshots, averaged over
//!   *all* snapshot pairs t < t' of the window. The identity
//!   Σ_{t<t'} |D(t') − D(t)|² = T Σ_t |D(t) − D̄|² turns this into
//!   γ_L = T/(T − 1) · ⟨|δ_i − δ_j|²⟩_t / a², computed from the time-average
//!   deviations in one pass. For uncorrelated snapshots with jitter s it is 4s²/a²
//!   for any T. Drift cancels in Δu_i − Δu_j.
//!
//! The lattice spacing a is the mean bond length between the time-averaged positions;
//! bonds join members of S closer than [`LindemannParams::bond_cutoff`] × the median
//! nearest-neighbour distance (1.2 separates a square lattice's first shell, at a,
//! from its second, at √2 a, and a triangular lattice's first from its second, √3 a).
//!
//! Memory: the window's positions are kept, 16 bytes per particle and frame.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::box2d::PlaneBox;
use crate::error::{Error, Result, positive};
use crate::neighbors::{NeighborQuery, NeighborRule};
use crate::phase::{AnalyzedFrame, Phase};

/// Options of the Lindemann accumulator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LindemannParams {
    /// The phase a particle must keep in every frame. Default [`Phase::Square`].
    pub phase: Phase,
    /// Bond cutoff in units of the median nearest-neighbour distance. Default 1.2.
    pub bond_cutoff: f64,
}

impl Default for LindemannParams {
    fn default() -> Self {
        Self {
            phase: Phase::Square,
            bond_cutoff: 1.2,
        }
    }
}

/// The two Lindemann ratios of a window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LindemannResult {
    /// Classic ratio √⟨|δ|²⟩ / a.
    pub classic: f64,
    /// Relative (bond) ratio γ_L.
    pub relative: f64,
    /// Lattice spacing a, same length unit as the frames.
    pub lattice_spacing: f64,
    /// Particles that kept the phase in every frame (|S|).
    pub particles: usize,
    /// Directed bonds the relative ratio averages over.
    pub bonds: usize,
    /// Frames in the window (T).
    pub frames: usize,
}

/// Accumulates a window of frames for the Lindemann ratios.
#[derive(Debug, Clone)]
pub struct Lindemann {
    params: LindemannParams,
    region: Option<PlaneBox>,
    slot_of: HashMap<u32, usize>,
    /// Whether each slot was present and in the phase in every frame so far.
    kept: Vec<bool>,
    last_raw: Vec<[f64; 2]>,
    /// Unwrapped positions, frame-major: `unwrapped[t * slots + s]`.
    unwrapped: Vec<[f64; 2]>,
    frames: usize,
}

impl Lindemann {
    pub fn new(params: LindemannParams) -> Result<Self> {
        positive("lindemann bond_cutoff", params.bond_cutoff)?;
        Ok(Self {
            params,
            region: None,
            slot_of: HashMap::new(),
            kept: Vec::new(),
            last_raw: Vec::new(),
            unwrapped: Vec::new(),
            frames: 0,
        })
    }

    /// Adds the next frame of the window (frames in time order).
    pub fn accumulate(&mut self, analyzed: &AnalyzedFrame) -> Result<()> {
        let (f, s) = (&analyzed.frame, &analyzed.structure);
        let region = *self.region.get_or_insert(f.region);
        if region != f.region {
            return Err(Error::Inconsistent {
                accumulator: "lindemann",
                reason: format!(
                    "the region changed within the window ({region:?} → {:?})",
                    f.region
                ),
            });
        }
        if self.frames == 0 {
            self.slot_of = f.ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
            self.kept = s.phase.iter().map(|&p| p == self.params.phase).collect();
            self.last_raw = f.positions.iter().map(|p| [p[0], p[1]]).collect();
            self.unwrapped.extend_from_slice(&self.last_raw);
            self.frames = 1;
            return Ok(());
        }
        let slots = self.kept.len();
        let base = self.unwrapped.len() - slots;
        let mut next: Vec<[f64; 2]> = self.unwrapped[base..].to_vec();
        let mut seen = vec![false; slots];
        for (i, id) in f.ids.iter().enumerate() {
            let Some(&slot) = self.slot_of.get(id) else {
                continue;
            };
            seen[slot] = true;
            let raw = [f.positions[i][0], f.positions[i][1]];
            let step = region.delta(self.last_raw[slot], raw);
            next[slot] = [next[slot][0] + step[0], next[slot][1] + step[1]];
            self.last_raw[slot] = raw;
            if s.phase[i] != self.params.phase {
                self.kept[slot] = false;
            }
        }
        for (k, present) in self.kept.iter_mut().zip(&seen) {
            *k &= present;
        }
        self.unwrapped.extend_from_slice(&next);
        self.frames += 1;
        Ok(())
    }

    /// Both ratios over the accumulated window.
    pub fn finish(self) -> Result<LindemannResult> {
        let t_count = self.frames;
        if t_count < 2 {
            return Err(Error::NoFrames {
                accumulator: "lindemann",
                reason: "a window needs at least two frames",
            });
        }
        let region = self.region.expect("a frame was accumulated");
        let slots = self.kept.len();
        let set: Vec<usize> = (0..slots).filter(|&s| self.kept[s]).collect();
        if set.len() < 2 {
            return Err(Error::NothingToMeasure {
                accumulator: "lindemann",
                reason: format!(
                    "{} particle(s) stayed {} in all {t_count} frames; at least two are needed",
                    set.len(),
                    self.params.phase.name()
                ),
            });
        }
        let at = |t: usize, s: usize| self.unwrapped[t * slots + s];
        let m = set.len() as f64;
        let drift: Vec<[f64; 2]> = (0..t_count)
            .map(|t| {
                let sum = set
                    .iter()
                    .fold([0.0; 2], |a, &s| [a[0] + at(t, s)[0], a[1] + at(t, s)[1]]);
                [sum[0] / m, sum[1] / m]
            })
            .collect();
        // Deviations δ_s(t) from the time average, per selected particle.
        let deviations: Vec<Vec<[f64; 2]>> = set
            .par_iter()
            .map(|&s| {
                let x: Vec<[f64; 2]> = (0..t_count)
                    .map(|t| [at(t, s)[0] - drift[t][0], at(t, s)[1] - drift[t][1]])
                    .collect();
                let mean = x.iter().fold([0.0; 2], |a, p| [a[0] + p[0], a[1] + p[1]]);
                let mean = [mean[0] / t_count as f64, mean[1] / t_count as f64];
                x.into_iter()
                    .map(|p| [p[0] - mean[0], p[1] - mean[1]])
                    .collect()
            })
            .collect();
        // Time-averaged positions (drift removed, then placed back at the mean drift).
        let c_mean = drift
            .iter()
            .fold([0.0; 2], |a, d| [a[0] + d[0], a[1] + d[1]]);
        let c_mean = [c_mean[0] / t_count as f64, c_mean[1] / t_count as f64];
        let averaged: Vec<[f64; 2]> = set
            .iter()
            .zip(&deviations)
            .map(|(&s, dev)| {
                let p = [
                    at(0, s)[0] - drift[0][0] - dev[0][0] + c_mean[0],
                    at(0, s)[1] - drift[0][1] - dev[0][1] + c_mean[1],
                ];
                region.wrap_point(p)
            })
            .collect();
        let bonds = bonds_of(&averaged, region, self.params.bond_cutoff)?;
        if bonds.is_empty() {
            return Err(Error::NothingToMeasure {
                accumulator: "lindemann",
                reason: "no bond between the selected particles".to_owned(),
            });
        }
        let lattice_spacing = bonds.iter().map(|b| b.2).sum::<f64>() / bonds.len() as f64;
        let a2 = lattice_spacing * lattice_spacing;
        let per_particle: Vec<f64> = deviations
            .par_iter()
            .map(|d| d.iter().map(|v| v[0] * v[0] + v[1] * v[1]).sum())
            .collect();
        let msd = per_particle.iter().sum::<f64>() / (m * t_count as f64);
        let per_bond: Vec<f64> = bonds
            .par_iter()
            .map(|&(i, j, _)| {
                deviations[i]
                    .iter()
                    .zip(&deviations[j])
                    .map(|(a, b)| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2))
                    .sum()
            })
            .collect();
        let bond_msd = per_bond.iter().sum::<f64>() / (bonds.len() * t_count) as f64;
        let t = t_count as f64;
        Ok(LindemannResult {
            classic: msd.sqrt() / lattice_spacing,
            relative: t / (t - 1.0) * bond_msd / a2,
            lattice_spacing,
            particles: set.len(),
            bonds: bonds.len(),
            frames: t_count,
        })
    }
}

/// Directed bonds (i, j, length) between points closer than `cutoff` × the median
/// nearest-neighbour distance.
fn bonds_of(
    points: &[[f64; 2]],
    region: PlaneBox,
    cutoff: f64,
) -> Result<Vec<(usize, usize, f64)>> {
    let query = NeighborQuery::new(points, region)?;
    let nearest = query.neighbors(NeighborRule::Nearest { k: 1 })?;
    let mut d1: Vec<f64> = (0..points.len())
        .map(|i| nearest.bonds(i)[0].distance())
        .collect();
    d1.sort_by(f64::total_cmp);
    let median = d1[d1.len() / 2];
    let list = query.neighbors(NeighborRule::Ball { r: cutoff * median })?;
    Ok((0..points.len())
        .flat_map(|i| {
            list.bonds(i)
                .iter()
                .map(move |b| (i, b.j as usize, b.distance()))
        })
        .collect())
}
