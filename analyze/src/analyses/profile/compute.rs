//! Profiles across the edge of the square crystal: temperature, density and |ψ₄| as a
//! function of the signed distance to the crystal boundary, averaged over frames.
//!
//! **Signed distance.** For a square particle, minus the in-plane distance to the
//! nearest non-square particle; for any other particle, plus the distance to the
//! nearest square particle (minimum image). The boundary therefore lies between the
//! two first rows, and no particle sits closer to it than about one interparticle
//! spacing: the first bin on either side of 0 holds the edge rows.
//!
//! **Per bin** (width in units of σ), over all accumulated frames:
//! - T_xy = ⟨m|v_xy − v̄_xy|²/2⟩ and T_z = ⟨m(v_z − v̄_z)²⟩, with v̄ the mean velocity
//!   of *all* particles of the same frame (the layer's centre-of-mass motion,
//!   including its vertical motion with the plates, is removed; subtracting a per-bin
//!   mean instead would bias sparsely populated bins by a factor 1 − 1/n);
//! - density ρ_bin = (√3/2)σ² · n / Σ A_i, the number of particles per area their
//!   Voronoi cells cover, in the units of the packing fraction ρ = N/N_max;
//! - mean |ψ₄| and the sample count.
//!
//! A bin of fewer than [`MIN_PARTICLES`] samples has no means (NaN here, nulls in the
//! table); its count is kept.
//!
//! Frames without a boundary (no square particle, or only square ones) are skipped and
//! counted; particles beyond the binned range are counted, not silently dropped.

use crate::error::{Error, Result, positive};
use crate::frame::hexagonal_cell_area;
use crate::phase::AnalyzedFrame;
use crate::temperature::{MIN_PARTICLES, mean_velocity};

/// Signed distance of each particle to the crystal boundary, which every analysed
/// frame computes ([`crate::phase`]).
pub use crate::phase::signed_edge_distance;

/// Binning of the edge profile, in units of σ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileParams {
    /// Bin width. Default 0.5 σ.
    pub bin_width: f64,
    /// Lower edge of the first bin. Default −15 σ.
    pub min: f64,
    /// Upper edge of the last bin. Default +15 σ.
    pub max: f64,
}

impl Default for ProfileParams {
    fn default() -> Self {
        Self {
            bin_width: 0.5,
            min: -15.0,
            max: 15.0,
        }
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct BinSums {
    count: u64,
    t_xy: f64,
    t_z: f64,
    psi4: f64,
    area: f64,
}

/// Accumulates the edge profile over frames.
#[derive(Debug, Clone)]
pub struct EdgeProfile {
    params: ProfileParams,
    bins: Vec<BinSums>,
    frames: usize,
    skipped_frames: usize,
    out_of_range: u64,
}

/// The finished edge profile; bins of fewer than [`MIN_PARTICLES`] samples hold NaN
/// means (and their count).
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileTable {
    /// Bin centres, units of σ (negative inside the crystal).
    pub distance: Vec<f64>,
    /// Particle samples per bin (particles × frames).
    pub count: Vec<u64>,
    pub t_xy: Vec<f64>,
    pub t_z: Vec<f64>,
    /// Local packing fraction ρ (units of N/N_max).
    pub density: Vec<f64>,
    /// Mean |ψ₄|.
    pub psi4: Vec<f64>,
    /// Frames that contributed.
    pub frames: usize,
    /// Frames without a crystal boundary.
    pub skipped_frames: usize,
    /// Samples beyond the binned range.
    pub out_of_range: u64,
}

/// The most bins an edge profile may have.
pub const MAX_PROFILE_BINS: usize = 100_000;

impl EdgeProfile {
    pub fn new(params: ProfileParams) -> Result<Self> {
        positive("profile bin_width", params.bin_width)?;
        if !(params.min.is_finite() && params.max.is_finite() && params.max > params.min) {
            return Err(Error::InvalidParameter {
                name: "profile max",
                value: params.max,
                allowed: "finite and > profile min",
            });
        }
        // Counted in f64 before anything is allocated: 1e-300 σ bins, or a range of
        // ±1e308 (whose width overflows to inf), would otherwise ask for more memory
        // than exists.
        let bins = ((params.max - params.min) / params.bin_width).ceil();
        if !(bins.is_finite() && bins <= MAX_PROFILE_BINS as f64) {
            return Err(Error::InvalidParameter {
                name: "profile bins, (profile max - profile min) / bin_width",
                value: bins,
                allowed: "at most 100000 (a wider bin or a narrower range)",
            });
        }
        let n = bins as usize;
        Ok(Self {
            params,
            bins: vec![BinSums::default(); n],
            frames: 0,
            skipped_frames: 0,
            out_of_range: 0,
        })
    }

    /// Adds one analysed frame.
    pub fn accumulate(&mut self, analyzed: &AnalyzedFrame) {
        let (f, s) = (&analyzed.frame, &analyzed.structure);
        let (Some(distance), Some(v_mean)) =
            (&s.edge_distance, mean_velocity(&f.velocities, |_| true))
        else {
            self.skipped_frames += 1;
            return;
        };
        self.frames += 1;
        for (i, &d) in distance.iter().enumerate() {
            let x = (d / f.sigma - self.params.min) / self.params.bin_width;
            if !(x >= 0.0 && x < self.bins.len() as f64) {
                self.out_of_range += 1;
                continue;
            }
            let v = f.velocities[i];
            let dv = [v[0] - v_mean[0], v[1] - v_mean[1], v[2] - v_mean[2]];
            let b = &mut self.bins[x as usize];
            b.count += 1;
            b.t_xy += 0.5 * f.mass * (dv[0] * dv[0] + dv[1] * dv[1]);
            b.t_z += f.mass * dv[2] * dv[2];
            b.psi4 += s.psi4[i].norm();
            b.area += s.cell_area[i] / hexagonal_cell_area(f.sigma);
        }
    }

    /// The profile; an error when no frame had a crystal boundary.
    pub fn finish(self) -> Result<ProfileTable> {
        if self.frames == 0 {
            return Err(Error::NoFrames {
                accumulator: "edge profile",
                reason: "no accumulated frame had both square and non-square particles",
            });
        }
        let enough = |n: u64| n >= MIN_PARTICLES as u64;
        let mean = |sum: f64, n: u64| if enough(n) { sum / n as f64 } else { f64::NAN };
        let p = self.params;
        Ok(ProfileTable {
            distance: (0..self.bins.len())
                .map(|k| p.min + (k as f64 + 0.5) * p.bin_width)
                .collect(),
            count: self.bins.iter().map(|b| b.count).collect(),
            t_xy: self.bins.iter().map(|b| mean(b.t_xy, b.count)).collect(),
            t_z: self.bins.iter().map(|b| mean(b.t_z, b.count)).collect(),
            density: self
                .bins
                .iter()
                .map(|b| {
                    if enough(b.count) {
                        b.count as f64 / b.area
                    } else {
                        f64::NAN
                    }
                })
                .collect(),
            psi4: self.bins.iter().map(|b| mean(b.psi4, b.count)).collect(),
            frames: self.frames,
            skipped_frames: self.skipped_frames,
            out_of_range: self.out_of_range,
        })
    }
}
