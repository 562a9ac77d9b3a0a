//! One snapshot of the layer as the analysis sees it: particle positions and
//! velocities with stable ids, the plate region and the plate height.
//!
//! Units are those of the source (SI for runs: m, m/s, kg). Nothing here knows about
//! the archive format; the MCAP reader converts its messages into this type.

use std::collections::HashSet;

use crate::box2d::PlaneBox;
use crate::error::{Error, Result, positive};

/// A snapshot of the layer.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Simulated time, s.
    pub time: f64,
    /// Integration step of the snapshot.
    pub step: u64,
    /// Commanded Γ at this frame.
    pub gamma: f64,
    /// Drive phase ωt + φ of the frame, reduced to [0, 2π), rad: where the plates are
    /// in their stroke (temperatures depend on it).
    pub drive_phase: f64,
    /// The in-plane region (periodic box or circular plate).
    pub region: PlaneBox,
    /// Height of the bottom plate's surface, same units as positions.
    pub plate_z: f64,
    /// Distance between the plates h.
    pub gap: f64,
    /// Sphere diameter σ.
    pub sigma: f64,
    /// Sphere mass m (temperatures are m⟨δv²⟩, in mass · velocity²).
    pub mass: f64,
    /// Stable particle ids.
    pub ids: Vec<u32>,
    /// Positions (x, y, z), in the order of `ids`.
    pub positions: Vec<[f64; 3]>,
    /// Velocities (v_x, v_y, v_z), in the order of `ids`.
    pub velocities: Vec<[f64; 3]>,
}

impl Frame {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether the frame holds no particle.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Mid-gap height plate_z + h/2, the plane that separates the two layers.
    pub fn mid_gap(&self) -> f64 {
        self.plate_z + 0.5 * self.gap
    }

    /// Positions projected on the plate.
    pub fn projected(&self) -> Vec<[f64; 2]> {
        self.positions.iter().map(|p| [p[0], p[1]]).collect()
    }

    /// Packing fraction ρ = N / N_max with N_max = A_p / ((√3/2) σ²).
    pub fn packing_fraction(&self) -> f64 {
        self.len() as f64 * hexagonal_cell_area(self.sigma) / self.region.area()
    }

    /// Checks lengths, finiteness, ids and the region; every analysis calls this first.
    pub fn validate(&self) -> Result<()> {
        self.region.validate()?;
        positive("sigma", self.sigma)?;
        positive("mass", self.mass)?;
        positive("gap", self.gap)?;
        if !self.plate_z.is_finite() {
            return Err(Error::InvalidParameter {
                name: "plate_z",
                value: self.plate_z,
                allowed: "finite",
            });
        }
        let n = self.ids.len();
        for (what, found) in [
            ("positions", self.positions.len()),
            ("velocities", self.velocities.len()),
        ] {
            if found != n {
                return Err(Error::LengthMismatch {
                    what,
                    expected: n,
                    found,
                });
            }
        }
        let mut seen = HashSet::with_capacity(n);
        for (index, ((&id, p), v)) in self
            .ids
            .iter()
            .zip(&self.positions)
            .zip(&self.velocities)
            .enumerate()
        {
            if !seen.insert(id) {
                return Err(Error::DuplicateId { id });
            }
            if !p.iter().all(|c| c.is_finite()) {
                return Err(Error::NonFinite {
                    what: "position",
                    index,
                });
            }
            if !v.iter().all(|c| c.is_finite()) {
                return Err(Error::NonFinite {
                    what: "velocity",
                    index,
                });
            }
            self.region.check_inside(index, [p[0], p[1]])?;
        }
        Ok(())
    }
}

/// Area per sphere of a hexagonally close-packed monolayer, (√3/2) σ².
pub fn hexagonal_cell_area(sigma: f64) -> f64 {
    0.5 * 3f64.sqrt() * sigma * sigma
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> Frame {
        Frame {
            time: 0.0,
            step: 0,
            gamma: 1.0,
            drive_phase: 0.0,
            region: PlaneBox::periodic(4.0, 4.0).unwrap(),
            plate_z: 0.0,
            gap: 1.75,
            sigma: 1.0,
            mass: 1.0,
            ids: vec![0, 1],
            positions: vec![[0.5, 0.5, 0.5], [2.0, 2.0, 1.25]],
            velocities: vec![[0.0; 3]; 2],
        }
    }

    #[test]
    fn valid_frame_passes_and_defects_are_named() {
        assert!(frame().validate().is_ok());
        let mut f = frame();
        f.velocities.pop();
        assert!(matches!(
            f.validate(),
            Err(Error::LengthMismatch {
                what: "velocities",
                expected: 2,
                found: 1
            })
        ));
        let mut f = frame();
        f.ids[1] = 0;
        assert!(matches!(f.validate(), Err(Error::DuplicateId { id: 0 })));
        let mut f = frame();
        f.positions[1][2] = f64::NAN;
        assert!(matches!(
            f.validate(),
            Err(Error::NonFinite {
                what: "position",
                index: 1
            })
        ));
        let mut f = frame();
        f.sigma = 0.0;
        assert!(matches!(
            f.validate(),
            Err(Error::InvalidParameter { name: "sigma", .. })
        ));
    }

    #[test]
    fn packing_fraction_follows_the_hexagonal_convention() {
        let f = frame();
        let expected = 2.0 * (3f64.sqrt() / 2.0) / 16.0;
        assert!((f.packing_fraction() - expected).abs() < 1e-15);
        assert!((f.mid_gap() - 0.875).abs() < 1e-15);
    }
}
