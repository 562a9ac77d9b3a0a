//! Bond-orientational order ψ_k, one type for every k (ψ₄ square, ψ₆ hexagonal).
//!
//! ψ_k(i) = Σ_j w_ij exp(i k θ_ij) / Σ_j w_ij, where θ_ij is the angle of r_j − r_i in
//! the plate plane and the neighbours and weights come from a [`NeighborList`]
//! (w_ij = 1 for nearest-k, ball and plain Voronoi, the facet length for weighted
//! Voronoi; Mickel et al., J. Chem. Phys. 138, 044501 (2013)). With unit weights this is
//! the (1/n_i) Σ_j exp(i k θ_ij) of docs/physics.md §5.
//!
//! |ψ_k| ∈ [0, 1] is invariant under rotations of the configuration; arg ψ_k turns by
//! k·α under a rotation by α, so only phase *differences* between particles are
//! rotation-invariant. A particle without neighbours has ψ_k = 0.

use nalgebra::Complex;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::neighbors::{Bond, NeighborList};

/// The k-fold bond-orientational order parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BondOrder {
    /// Symmetry order k (4 for the square phase, 6 for the hexagonal one).
    pub k: u32,
}

impl BondOrder {
    /// ψ₄, the square-lattice order.
    pub const SQUARE: Self = Self { k: 4 };
    /// ψ₆, the triangular-lattice order.
    pub const HEXAGONAL: Self = Self { k: 6 };

    /// A k-fold order parameter; k must be at least 1.
    pub fn new(k: u32) -> Result<Self> {
        if k == 0 {
            return Err(Error::InvalidParameter {
                name: "bond order k",
                value: 0.0,
                allowed: "≥ 1",
            });
        }
        Ok(Self { k })
    }

    /// ψ_k of one particle from its bonds.
    pub fn of_bonds(&self, bonds: &[Bond]) -> Complex<f64> {
        let mut sum = Complex::new(0.0, 0.0);
        let mut total = 0.0;
        for b in bonds {
            let r = b.distance();
            if r > 0.0 && b.weight > 0.0 {
                // exp(ikθ) as the k-th power of the unit bond vector: no atan2 in the loop.
                let unit = Complex::new(b.delta[0] / r, b.delta[1] / r);
                sum += unit.powu(self.k) * b.weight;
                total += b.weight;
            }
        }
        if total > 0.0 { sum / total } else { sum }
    }

    /// ψ_k of every particle; parallel over particles, each value computed in one thread.
    pub fn compute(&self, neighbors: &NeighborList) -> Vec<Complex<f64>> {
        (0..neighbors.len())
            .into_par_iter()
            .map(|i| self.of_bonds(neighbors.bonds(i)))
            .collect()
    }
}

/// Local phase coherence of an order-parameter field: the neighbours' weighted mean
/// ψ projected on particle i's own phase,
///
/// c_i = Re[ (ψ_i/|ψ_i|)^* · Σ_j w_ij ψ_j / Σ_j w_ij ],
///
/// 1 when every neighbour is perfectly ordered with i's phase, near 0 when the
/// neighbours' phases are random *or* their order is weak, negative when they are out
/// of phase; 0 when ψ_i = 0. Rotation-invariant (a rotation by α multiplies every ψ_j
/// by the same e^{ikα}).
pub fn phase_coherence(psi: &[Complex<f64>], neighbors: &NeighborList) -> Vec<f64> {
    (0..neighbors.len())
        .into_par_iter()
        .map(|i| {
            let ni = psi[i].norm();
            if ni == 0.0 {
                return 0.0;
            }
            let own = psi[i].conj() / ni;
            let (mut sum, mut total) = (0.0, 0.0);
            for b in neighbors.bonds(i) {
                sum += b.weight * (own * psi[b.j as usize]).re;
                total += b.weight;
            }
            if total > 0.0 { sum / total } else { 0.0 }
        })
        .collect()
}
