//! The phase of every particle in one frame (docs/physics.md §5), the clusters of the square
//! phase and the area it covers.
//!
//! A particle is **square-crystal** when all three hold:
//! 1. |ψ₄| ≥ [`PhaseParams::psi4_min`];
//! 2. its projected neighbours sit in the *other* layer: the weighted fraction of its
//!    bonds to particles on the other side of mid-gap is ≥
//!    [`PhaseParams::other_layer_min`] (the checkerboard of the bilayer);
//! 3. its ψ₄ phase agrees with its neighbours': the coherence
//!    c₄(i) = Re[(ψ₄(i)/|ψ₄(i)|)^* ⟨ψ₄(j)⟩_j] (neighbours' weighted mean ψ₄ projected on
//!    i's phase, [`phase_coherence`]) is ≥ [`PhaseParams::square_coherence_min`].
//!    Weighting by the neighbours' |ψ₄| (rather than comparing bare phases) demands
//!    that the neighbours be ordered too, which is what rejects chance square motifs
//!    in a dense liquid.
//!
//! Otherwise it is **hexagonal** when |ψ₆| ≥ [`PhaseParams::psi6_min`], the weighted
//! fraction of bonds within its own layer is ≥ [`PhaseParams::same_layer_min`], and its
//! ψ₆ coherence c₆ is ≥ [`PhaseParams::hexagonal_coherence_min`] (the usual definition asks only
//! for the first two; the third applies the same local-coherence idea to the
//! hexagonal crystal so a dense single-layer liquid is not called crystal). Every
//! other particle is **liquid**.
//!
//! **Defaults** (calibrated by the tests `calibration_*` in `tests/structure.rs`):
//! |ψ₄|, |ψ₆| ≥ 0.5, coherences ≥ 0.5, layer fractions ≥ 0.75. On random
//! non-overlapping liquids at ρ = 0.8 in a 1.75 σ gap they label well under 1 % square,
//! where |ψ₄| ≥ 0.5 alone labels over a quarter; on a square bilayer with independent
//! Gaussian jitter of rms s per axis they keep every particle at s/a = 0.05 and ≥ 95 %
//! at s/a = 0.08 (classic Lindemann ≈ 0.11). Jitter of that kind is harsher than real
//! thermal motion, whose neighbouring displacements are correlated.
//!
//! A particle's layer is +1 above mid-gap (plate_z + h/2), −1 below, 0 within
//! ± [`PhaseParams::layer_dead_zone`]·σ of it. A bond is "other layer" when the two
//! layers are +1 and −1, "same layer" when they are equal (a layer squeezed to mid-gap
//! counts as one layer).
//!
//! Every criterion uses |ψ|, phase differences and heights only, so labels are
//! invariant under rotations and translations of the configuration in the plane.
//!
//! **Area.** A_c is the sum of the Voronoi cell areas of the square particles (all
//! clusters; the largest cluster's area is reported separately), A_p the plate area.
//! The Voronoi cells tile the plate, so A_c/A_p is the share of the plate nearer to a
//! square particle than to any other particle.

use nalgebra::Complex;
use rayon::prelude::*;

use crate::error::{Result, unit_interval};
use crate::frame::Frame;
use crate::neighbors::{NeighborList, NeighborQuery, NeighborRule};
use crate::order::{BondOrder, phase_coherence};
use crate::temperature::{GroupTemperature, group_temperature};

/// The phase label of one particle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Two-layer crystal with square symmetry seen from above.
    Square,
    /// Single-layer crystal with hexagonal symmetry.
    Hexagonal,
    /// Anything else.
    Liquid,
}

impl Phase {
    /// Lower-case name used in tables.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Square => "square",
            Phase::Hexagonal => "hexagonal",
            Phase::Liquid => "liquid",
        }
    }
}

/// Thresholds and neighbour rules of the classifier; see the module docs for how each
/// enters. The defaults are what [`PhaseParams::default`] returns (tested).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseParams {
    /// Neighbours for ψ₄, the layer test, the phase coherence and the clusters.
    /// Default: [`NeighborRule::VoronoiWeighted`] (parameter-free, robust to the
    /// near-degenerate diagonal facets of a square lattice).
    pub square_neighbors: NeighborRule,
    /// Neighbours for ψ₆ and the single-layer test. Default: weighted Voronoi.
    pub hexagonal_neighbors: NeighborRule,
    /// Minimum |ψ₄| of a square particle. Default 0.5.
    pub psi4_min: f64,
    /// Minimum |ψ₆| of a hexagonal particle. Default 0.5.
    pub psi6_min: f64,
    /// Minimum weighted fraction of bonds into the other layer for a square particle.
    /// Default 0.75 (three of four square neighbours).
    pub other_layer_min: f64,
    /// Minimum weighted fraction of bonds within the own layer for a hexagonal particle.
    /// Default 0.75.
    pub same_layer_min: f64,
    /// Minimum ψ₄ coherence c₄ of a square particle. Default 0.5.
    pub square_coherence_min: f64,
    /// Minimum ψ₆ coherence c₆ of a hexagonal particle. Default 0.5.
    pub hexagonal_coherence_min: f64,
    /// Half-width of the band around mid-gap that belongs to neither layer, in units of
    /// σ. Default 0.1 (the bilayer's layers sit at ±(h − σ)/2 = ±0.375 σ for h = 1.75 σ).
    pub layer_dead_zone: f64,
}

impl Default for PhaseParams {
    fn default() -> Self {
        Self {
            square_neighbors: NeighborRule::VoronoiWeighted,
            hexagonal_neighbors: NeighborRule::VoronoiWeighted,
            psi4_min: 0.5,
            psi6_min: 0.5,
            other_layer_min: 0.75,
            same_layer_min: 0.75,
            square_coherence_min: 0.5,
            hexagonal_coherence_min: 0.5,
            layer_dead_zone: 0.1,
        }
    }
}

impl PhaseParams {
    /// Checks every threshold's range and both rules.
    pub fn validate(&self) -> Result<()> {
        self.square_neighbors.validate()?;
        self.hexagonal_neighbors.validate()?;
        unit_interval("psi4_min", self.psi4_min)?;
        unit_interval("psi6_min", self.psi6_min)?;
        unit_interval("other_layer_min", self.other_layer_min)?;
        unit_interval("same_layer_min", self.same_layer_min)?;
        for (name, value) in [
            ("square_coherence_min", self.square_coherence_min),
            ("hexagonal_coherence_min", self.hexagonal_coherence_min),
        ] {
            if !(-1.0..=1.0).contains(&value) {
                return Err(crate::Error::InvalidParameter {
                    name,
                    value,
                    allowed: "in [−1, 1]",
                });
            }
        }
        if !(self.layer_dead_zone.is_finite() && self.layer_dead_zone >= 0.0) {
            return Err(crate::Error::InvalidParameter {
                name: "layer_dead_zone",
                value: self.layer_dead_zone,
                allowed: "finite and ≥ 0 (units of σ)",
            });
        }
        Ok(())
    }
}

/// A connected group of square particles (neighbours under the square rule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cluster {
    /// Number of particles.
    pub size: usize,
    /// Sum of the members' Voronoi cell areas.
    pub area: f64,
    /// Smallest particle index in the cluster (a stable name within the frame).
    pub first: u32,
}

/// Frame-level numbers of one analysed frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameSummary {
    pub particles: usize,
    pub square_count: usize,
    pub hexagonal_count: usize,
    pub liquid_count: usize,
    pub square_fraction: f64,
    pub hexagonal_fraction: f64,
    pub liquid_fraction: f64,
    /// Plate area A_p.
    pub plate_area: f64,
    /// A_c, sum of the square particles' Voronoi areas.
    pub square_area: f64,
    /// A_c / A_p.
    pub square_area_fraction: f64,
    pub cluster_count: usize,
    /// Size of the largest square cluster (0 without one).
    pub largest_cluster_size: usize,
    /// Voronoi area of the largest square cluster.
    pub largest_cluster_area: f64,
    /// Mean |ψ₄| and |ψ₆| over all particles.
    pub mean_psi4: f64,
    pub mean_psi6: f64,
    /// Temperatures of all particles, the square ones and the liquid ones (each about
    /// its own group's mean velocity); `None` for an empty group.
    pub temperature_all: Option<GroupTemperature>,
    pub temperature_square: Option<GroupTemperature>,
    pub temperature_liquid: Option<GroupTemperature>,
}

/// Per-particle structure of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameStructure {
    /// The parameters the frame was classified with.
    pub params: PhaseParams,
    pub psi4: Vec<Complex<f64>>,
    pub psi6: Vec<Complex<f64>>,
    /// −1, 0, +1: below, at, above mid-gap.
    pub layer: Vec<i8>,
    /// Weighted fraction of square-rule bonds into the other layer.
    pub other_layer_fraction: Vec<f64>,
    /// Weighted fraction of hexagonal-rule bonds within the own layer.
    pub same_layer_fraction: Vec<f64>,
    /// Local ψ₄ coherence c₄ over the square-rule bonds (see [`phase_coherence`]).
    pub psi4_coherence: Vec<f64>,
    /// Local ψ₆ coherence c₆ over the hexagonal-rule bonds.
    pub psi6_coherence: Vec<f64>,
    pub phase: Vec<Phase>,
    /// Voronoi cell area of each particle.
    pub cell_area: Vec<f64>,
    /// Index into `clusters` of each square particle.
    pub cluster: Vec<Option<u32>>,
    /// Square clusters, largest first (ties: smaller `first` first).
    pub clusters: Vec<Cluster>,
    /// Signed in-plane distance to the crystal boundary (negative inside the square
    /// phase; see [`signed_edge_distance`]); `None` when the frame has no boundary.
    pub edge_distance: Option<Vec<f64>>,
    pub summary: FrameSummary,
}

/// A frame together with its structure: what the accumulators consume.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyzedFrame {
    pub frame: Frame,
    pub structure: FrameStructure,
}

/// Classifies every particle of `frame` and measures the square phase.
pub fn analyze_frame(frame: Frame, params: &PhaseParams) -> Result<AnalyzedFrame> {
    frame.validate()?;
    params.validate()?;
    let n = frame.len();
    let query = NeighborQuery::new(&frame.projected(), frame.region)?;
    let voronoi = query.voronoi()?;
    let list_for = |rule: NeighborRule| -> Result<NeighborList> {
        match rule {
            NeighborRule::VoronoiWeighted => Ok(voronoi.neighbor_list(true)),
            NeighborRule::Voronoi => Ok(voronoi.neighbor_list(false)),
            other => query.neighbors(other),
        }
    };
    let square_list = list_for(params.square_neighbors)?;
    let hex_list = if params.hexagonal_neighbors == params.square_neighbors {
        square_list.clone()
    } else {
        list_for(params.hexagonal_neighbors)?
    };

    let psi4 = BondOrder::SQUARE.compute(&square_list);
    let psi6 = BondOrder::HEXAGONAL.compute(&hex_list);
    let psi4_coherence = phase_coherence(&psi4, &square_list);
    let psi6_coherence = phase_coherence(&psi6, &hex_list);

    let mid = frame.mid_gap();
    let dead = params.layer_dead_zone * frame.sigma;
    let layer: Vec<i8> = frame
        .positions
        .iter()
        .map(|p| {
            let h = p[2] - mid;
            if h > dead {
                1
            } else if h < -dead {
                -1
            } else {
                0
            }
        })
        .collect();
    let layer_fraction = |list: &NeighborList, same: bool| -> Vec<f64> {
        (0..n)
            .into_par_iter()
            .map(|i| {
                let (mut hit, mut total) = (0.0, 0.0);
                for b in list.bonds(i) {
                    let lj = layer[b.j as usize];
                    let counts = if same {
                        lj == layer[i]
                    } else {
                        lj * layer[i] == -1
                    };
                    if counts {
                        hit += b.weight;
                    }
                    total += b.weight;
                }
                if total > 0.0 { hit / total } else { 0.0 }
            })
            .collect()
    };
    let other_layer_fraction = layer_fraction(&square_list, false);
    let same_layer_fraction = layer_fraction(&hex_list, true);

    let phase: Vec<Phase> = (0..n)
        .map(|i| {
            if psi4[i].norm() >= params.psi4_min
                && other_layer_fraction[i] >= params.other_layer_min
                && psi4_coherence[i] >= params.square_coherence_min
            {
                Phase::Square
            } else if psi6[i].norm() >= params.psi6_min
                && same_layer_fraction[i] >= params.same_layer_min
                && psi6_coherence[i] >= params.hexagonal_coherence_min
            {
                Phase::Hexagonal
            } else {
                Phase::Liquid
            }
        })
        .collect();

    let (cluster, clusters) = square_clusters(&phase, &square_list, &voronoi.areas);
    let edge_distance = signed_edge_distance(&query, &phase);

    let count = |p: Phase| phase.iter().filter(|&&q| q == p).count();
    let (square_count, hexagonal_count, liquid_count) = (
        count(Phase::Square),
        count(Phase::Hexagonal),
        count(Phase::Liquid),
    );
    let nf = n.max(1) as f64;
    let plate_area = frame.region.area();
    // + 0.0: an empty float sum is −0.0.
    let square_area: f64 = (0..n)
        .filter(|&i| phase[i] == Phase::Square)
        .map(|i| voronoi.areas[i])
        .sum::<f64>()
        + 0.0;
    let largest = clusters.first().copied();
    let summary = FrameSummary {
        particles: n,
        square_count,
        hexagonal_count,
        liquid_count,
        square_fraction: square_count as f64 / nf,
        hexagonal_fraction: hexagonal_count as f64 / nf,
        liquid_fraction: liquid_count as f64 / nf,
        plate_area,
        square_area,
        square_area_fraction: square_area / plate_area,
        cluster_count: clusters.len(),
        largest_cluster_size: largest.map_or(0, |c| c.size),
        largest_cluster_area: largest.map_or(0.0, |c| c.area),
        mean_psi4: psi4.iter().map(|p| p.norm()).sum::<f64>() / nf,
        mean_psi6: psi6.iter().map(|p| p.norm()).sum::<f64>() / nf,
        temperature_all: group_temperature(&frame.velocities, frame.mass, |_| true),
        temperature_square: group_temperature(&frame.velocities, frame.mass, |i| {
            phase[i] == Phase::Square
        }),
        temperature_liquid: group_temperature(&frame.velocities, frame.mass, |i| {
            phase[i] == Phase::Liquid
        }),
    };
    let structure = FrameStructure {
        params: *params,
        psi4,
        psi6,
        layer,
        other_layer_fraction,
        same_layer_fraction,
        psi4_coherence,
        psi6_coherence,
        phase,
        cell_area: voronoi.areas,
        cluster,
        clusters,
        edge_distance,
        summary,
    };
    Ok(AnalyzedFrame { frame, structure })
}

/// Union-find over bonds between square particles. Roots are always the smallest
/// index, so the result does not depend on the bond order.
fn square_clusters(
    phase: &[Phase],
    list: &NeighborList,
    areas: &[f64],
) -> (Vec<Option<u32>>, Vec<Cluster>) {
    let n = phase.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for i in 0..n {
        if phase[i] != Phase::Square {
            continue;
        }
        for b in list.bonds(i) {
            let j = b.j as usize;
            if phase[j] == Phase::Square {
                let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
                if ri != rj {
                    let (lo, hi) = (ri.min(rj), ri.max(rj));
                    parent[hi] = lo;
                }
            }
        }
    }
    // Provisional clusters in order of their smallest member, then sorted by size.
    let mut provisional: Vec<Option<usize>> = vec![None; n];
    let mut found: Vec<Cluster> = Vec::new();
    for i in 0..n {
        if phase[i] == Phase::Square {
            let r = root(&mut parent, i);
            let c = match provisional[r] {
                Some(c) => c,
                None => {
                    found.push(Cluster {
                        size: 0,
                        area: 0.0,
                        first: r as u32,
                    });
                    provisional[r] = Some(found.len() - 1);
                    found.len() - 1
                }
            };
            found[c].size += 1;
            found[c].area += areas[i];
        }
    }
    let mut order: Vec<usize> = (0..found.len()).collect();
    order.sort_by(|&a, &b| {
        found[b]
            .size
            .cmp(&found[a].size)
            .then(found[a].first.cmp(&found[b].first))
    });
    let mut rank = vec![0u32; found.len()];
    for (r, &c) in order.iter().enumerate() {
        rank[c] = r as u32;
    }
    let cluster = (0..n)
        .map(|i| {
            (phase[i] == Phase::Square).then(|| {
                rank[provisional[root(&mut parent, i)].expect("square particle has a cluster")]
            })
        })
        .collect();
    let clusters = order.into_iter().map(|c| found[c]).collect();
    (cluster, clusters)
}

/// Signed distance of each particle to the crystal boundary (negative inside the
/// square phase, positive outside; see [`crate::profile`]), or `None` when the frame
/// has no square particle or no other one.
pub fn signed_edge_distance(query: &NeighborQuery, phase: &[Phase]) -> Option<Vec<f64>> {
    use rayon::prelude::*;
    let square: Vec<bool> = phase.iter().map(|&p| p == Phase::Square).collect();
    let other: Vec<bool> = square.iter().map(|s| !s).collect();
    if square.iter().all(|&s| s) || other.iter().all(|&o| o) {
        return None;
    }
    (0..phase.len())
        .into_par_iter()
        .map(|i| {
            if square[i] {
                query.nearest_distance_to(i, &other).map(|d| -d)
            } else {
                query.nearest_distance_to(i, &square)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documented_defaults_hold_and_validate() {
        let p = PhaseParams::default();
        assert_eq!(p.square_neighbors, NeighborRule::VoronoiWeighted);
        assert_eq!(p.hexagonal_neighbors, NeighborRule::VoronoiWeighted);
        assert_eq!((p.psi4_min, p.psi6_min), (0.5, 0.5));
        assert_eq!((p.other_layer_min, p.same_layer_min), (0.75, 0.75));
        assert_eq!(
            (p.square_coherence_min, p.hexagonal_coherence_min),
            (0.5, 0.5)
        );
        assert_eq!(p.layer_dead_zone, 0.1);
        assert!(p.validate().is_ok());
        let bad = PhaseParams { psi4_min: 1.5, ..p };
        assert!(matches!(
            bad.validate(),
            Err(crate::Error::InvalidParameter {
                name: "psi4_min",
                ..
            })
        ));
        let bad = PhaseParams {
            square_neighbors: NeighborRule::Nearest { k: 0 },
            ..p
        };
        assert!(bad.validate().is_err());
    }
}
