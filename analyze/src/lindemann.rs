//! Lindemann ratios of the square crystal over a window of frames (docs/physics.md §5):
//! one value per window, its convergence with the window length, and one value per
//! particle.
//!
//! **Population.** A particle counts when it is present in every frame of the window
//! and square in at least [`LindemannParams::min_share`] of them (default one half). Near
//! melting a crystal particle's label flickers from frame to frame, so "square in every
//! frame" would keep a handful of particles out of thousands.
//!
//! **Crystallites.** Positions are unwrapped across periodic boundaries frame to frame
//! (a particle moves less than half a box between frames). The population is divided
//! into crystallites followed through the window by membership, and each crystallite's
//! rigid translation and rotation is removed frame by frame ([`crate::crystallite`]:
//! the following, split and merge rules and the fit). Crystallites of fewer than
//! [`LindemannParams::min_crystallite`] members are left out. With x_i(t) a particle's
//! position relative to its crystallite, δ_i(t) = x_i(t) − x̄_i is its displacement from
//! its time average over the T frames of the window.
//!
//! - **classic**: L = √⟨|δ_i(t)|²⟩_{i,t} / a. For independent Gaussian jitter of rms s
//!   per axis, E|δ|² = 2s²(1 − 1/T)(1 − 3/(2n)) for crystallites of n members (the time
//!   average absorbs one degree of freedom of T, the rigid motion three of 2n), so
//!   L ≈ (s/a)·√(2(1 − 1/T)).
//! - **relative** (Zahn, Lenke & Maret, PRL 82, 2721 (1999); Bedanov et al. 1985):
//!   γ_L = ⟨|Δu_i − Δu_j|²⟩ / (2a²) over neighbour bonds (i, j) within a crystallite,
//!   with Δu_i = x_i(t') − x_i(t) the displacement between two snapshots, averaged over
//!   *all* snapshot pairs t < t' of the window. The identity
//!   Σ_{t<t'} |D(t') − D(t)|² = T Σ_t |D(t) − D̄|² turns this into
//!   γ_L = T/(T − 1) · ⟨|δ_i − δ_j|²⟩_t / a², computed from the time-average
//!   deviations in one pass. For uncorrelated snapshots with jitter s it is 4s²/a²
//!   for any T.
//!
//! **Lattice spacing** a, from the whole crystal: the mean length of all bonds between
//! the time-averaged sites of the measured particles (each crystallite's sites in its
//! own rest frame; the average takes out the jitter, so the bonds are the lattice's).
//! Bonds join members of one crystallite whose sites are closer than
//! [`LindemannParams::bond_cutoff`] × a₀ (1.2 separates a square lattice's first
//! shell, at a, from its second, at √2 a), where a₀ comes from the crystal's density:
//! a₀² is the mean Voronoi cell area of the square particles of every frame of the
//! window that lie farther than [`INTERIOR_DEPTH`] σ from every other particle (the
//! cells of the edge row reach into the liquid). In a square bilayer seen from above
//! each particle's cell is a₀² = a², whatever the jitter, since the cells tile the
//! plate. Neither estimate depends on how many particles pass the population rule, as
//! the spacing of the bonds of a sparse subset did.
//!
//! **Too little to measure.** Fewer than [`LindemannParams::min_frames`] frames or
//! fewer than [`LindemannParams::min_particles`] particles in the population give no
//! ratio but an error saying so; the run reports it as a warning.
//!
//! **Convergence.** The window is also cut into 2, 4, 8, … consecutive sub-windows (as
//! long as they hold at least `min_frames` frames); each is measured on its own
//! (population, crystallites, spacing) and the table gives the mean ratio per
//! sub-window length, so the reader sees whether the value depends on the length.
//!
//! Memory: the window's positions, labels and clusters are kept, 25 bytes per particle
//! and frame.

use std::collections::{BTreeMap, HashMap};

use rayon::prelude::*;

use crate::box2d::PlaneBox;
use crate::crystallite::{CrystalliteEvent, mean, remove_rigid_motion, track};
use crate::error::{Error, Result, positive, unit_interval};
use crate::neighbors::{NeighborQuery, NeighborRule};
use crate::phase::{AnalyzedFrame, Phase};

/// Particles closer than this many σ to a non-square particle are the crystal's edge
/// and left out of the spacing estimate.
pub const INTERIOR_DEPTH: f64 = 1.2;

/// Options of the Lindemann accumulator; the defaults are [`LindemannParams::default`]'s
/// (tested).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LindemannParams {
    /// Smallest share of the window's frames a particle must be square in. Default 0.5.
    pub min_share: f64,
    /// Bond cutoff in units of the density's lattice spacing a₀. Default 1.2.
    pub bond_cutoff: f64,
    /// Smallest crystallite (followed particles) whose motion is fitted; smaller
    /// clusters are fragments. Default 10.
    pub min_crystallite: usize,
    /// Fewest particles that give a ratio. Default 25.
    pub min_particles: usize,
    /// Fewest frames that give a ratio. Default 4: the time average then absorbs at
    /// most a quarter of the jitter's variance (the factor 1 − 1/T).
    pub min_frames: usize,
}

impl Default for LindemannParams {
    fn default() -> Self {
        Self {
            min_share: 0.5,
            bond_cutoff: 1.2,
            min_crystallite: 10,
            min_particles: 25,
            min_frames: 4,
        }
    }
}

impl LindemannParams {
    /// Checks every option's range.
    pub fn validate(&self) -> Result<()> {
        unit_interval("lindemann min_share", self.min_share)?;
        positive("lindemann bond_cutoff", self.bond_cutoff)?;
        for (name, value, least) in [
            ("lindemann min_crystallite", self.min_crystallite, 3),
            ("lindemann min_particles", self.min_particles, 2),
            ("lindemann min_frames", self.min_frames, 2),
        ] {
            if value < least {
                return Err(Error::InvalidParameter {
                    name,
                    value: value as f64,
                    allowed: match least {
                        3 => "≥ 3 (a rotation needs three points)",
                        _ => "≥ 2",
                    },
                });
            }
        }
        Ok(())
    }
}

/// One particle's Lindemann numbers over the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleLindemann {
    pub id: u32,
    /// Its crystallite (numbers as in [`LindemannResult::events`]).
    pub crystallite: u32,
    /// Share of the window's frames in which it was square.
    pub square_share: f64,
    /// √⟨|δ_i|²⟩_t / a.
    pub classic: f64,
    /// T/(T − 1) ⟨|δ_i − δ_j|²⟩_{t, j} / a² over its bonds; `None` without a bond.
    pub relative: Option<f64>,
    /// Bonds of the particle.
    pub bonds: usize,
    /// Time-averaged position (lab frame, wrapped into the box).
    pub position: [f64; 2],
}

/// The ratios of windows of one length (see the module docs, "Convergence").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvergenceRow {
    /// Frames per sub-window.
    pub frames: usize,
    /// Mean duration of the sub-windows (last frame's time − first's).
    pub duration: f64,
    /// Sub-windows of this length, and how many gave a ratio.
    pub windows: usize,
    pub measured: usize,
    /// Means over the sub-windows that gave a ratio (`None` when none did).
    pub classic: Option<f64>,
    pub relative: Option<f64>,
}

/// A split or merge of crystallites, with the time of its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedEvent {
    pub time: f64,
    pub event: CrystalliteEvent,
}

/// The Lindemann ratios of a window.
#[derive(Debug, Clone, PartialEq)]
pub struct LindemannResult {
    /// Classic ratio √⟨|δ|²⟩ / a.
    pub classic: f64,
    /// Relative (bond) ratio γ_L.
    pub relative: f64,
    /// Lattice spacing a, same length unit as the frames.
    pub lattice_spacing: f64,
    /// Particles measured (|S|).
    pub particles: usize,
    /// Particles square in enough frames but in no crystallite of the minimum size.
    pub fragment_particles: usize,
    /// Directed bonds the relative ratio averages over.
    pub bonds: usize,
    /// Frames in the window (T) and its duration.
    pub frames: usize,
    pub duration: f64,
    /// Crystallites fitted.
    pub crystallites: usize,
    /// Largest rotation and drift removed from a crystallite over the window.
    pub max_rotation: f64,
    pub max_drift: f64,
    /// Splits and merges, in frame order.
    pub events: Vec<TimedEvent>,
    /// One row per measured particle, in id order.
    pub per_particle: Vec<ParticleLindemann>,
    /// Ratio against sub-window length, longest first (the first row is this window).
    pub convergence: Vec<ConvergenceRow>,
}

impl LindemannResult {
    pub fn splits(&self) -> usize {
        self.count(crate::crystallite::EventKind::Split)
    }

    pub fn merges(&self) -> usize {
        self.count(crate::crystallite::EventKind::Merge)
    }

    fn count(&self, kind: crate::crystallite::EventKind) -> usize {
        self.events.iter().filter(|e| e.event.kind == kind).count()
    }
}

/// Accumulates a window of frames for the Lindemann ratios.
#[derive(Debug, Clone)]
pub struct Lindemann {
    params: LindemannParams,
    region: Option<PlaneBox>,
    slot_of: HashMap<u32, usize>,
    ids: Vec<u32>,
    /// Whether each slot was present in every frame so far.
    present: Vec<bool>,
    last_raw: Vec<[f64; 2]>,
    /// Per frame and slot, frame-major (`[t * slots + s]`): unwrapped position,
    /// square cluster index (`None`: not square).
    unwrapped: Vec<[f64; 2]>,
    cluster: Vec<Option<u32>>,
    /// Per frame: time, and the sum and count of interior square cells.
    times: Vec<f64>,
    interior_area: Vec<(f64, usize)>,
}

impl Lindemann {
    pub fn new(params: LindemannParams) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            region: None,
            slot_of: HashMap::new(),
            ids: Vec::new(),
            present: Vec::new(),
            last_raw: Vec::new(),
            unwrapped: Vec::new(),
            cluster: Vec::new(),
            times: Vec::new(),
            interior_area: Vec::new(),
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
        let depth = INTERIOR_DEPTH * f.sigma;
        let interior = (0..f.len())
            .filter(|&i| {
                s.phase[i] == Phase::Square
                    && s.edge_distance.as_ref().is_none_or(|d| d[i] < -depth)
            })
            .fold((0.0, 0usize), |(a, n), i| (a + s.cell_area[i], n + 1));
        self.interior_area.push(interior);
        self.times.push(f.time);
        if self.ids.is_empty() {
            self.ids = f.ids.clone();
            self.slot_of = f.ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
            self.present = vec![true; f.len()];
            self.last_raw = f.positions.iter().map(|p| [p[0], p[1]]).collect();
            self.unwrapped.extend_from_slice(&self.last_raw);
            self.cluster.extend_from_slice(&s.cluster);
            return Ok(());
        }
        let slots = self.ids.len();
        let base = self.unwrapped.len() - slots;
        let mut next: Vec<[f64; 2]> = self.unwrapped[base..].to_vec();
        let mut clusters = vec![None; slots];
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
            clusters[slot] = s.cluster[i];
        }
        for (p, present) in self.present.iter_mut().zip(&seen) {
            *p &= present;
        }
        self.unwrapped.extend_from_slice(&next);
        self.cluster.extend_from_slice(&clusters);
        Ok(())
    }

    /// Both ratios over the accumulated window, their convergence and the per-particle
    /// table.
    pub fn finish(self) -> Result<LindemannResult> {
        let frames = self.times.len();
        if frames == 0 {
            return Err(Error::NoFrames {
                accumulator: "lindemann",
                reason: "a window needs frames",
            });
        }
        let mut result = self.measure(0, frames)?;
        let mut convergence = vec![ConvergenceRow {
            frames,
            duration: result.duration,
            windows: 1,
            measured: 1,
            classic: Some(result.classic),
            relative: Some(result.relative),
        }];
        let mut parts = 2;
        while frames / parts >= self.params.min_frames {
            let len = frames / parts;
            let (mut classic, mut relative, mut measured, mut duration) = (0.0, 0.0, 0, 0.0);
            for k in 0..parts {
                duration += self.times[(k + 1) * len - 1] - self.times[k * len];
                if let Ok(r) = self.measure(k * len, (k + 1) * len) {
                    classic += r.classic;
                    relative += r.relative;
                    measured += 1;
                }
            }
            let m = measured as f64;
            convergence.push(ConvergenceRow {
                frames: len,
                duration: duration / parts as f64,
                windows: parts,
                measured,
                classic: (measured > 0).then(|| classic / m),
                relative: (measured > 0).then(|| relative / m),
            });
            parts *= 2;
        }
        result.convergence = convergence;
        Ok(result)
    }

    /// The ratios over frames `t0..t1` (no convergence rows).
    fn measure(&self, t0: usize, t1: usize) -> Result<LindemannResult> {
        let p = &self.params;
        let t_count = t1 - t0;
        let too_little = |reason: String| Error::NothingToMeasure {
            accumulator: "lindemann",
            reason,
        };
        if t_count < p.min_frames {
            return Err(too_little(format!(
                "the window has {t_count} frame(s); a ratio needs at least {} (lindemann min_frames)",
                p.min_frames
            )));
        }
        let region = self.region.expect("a frame was accumulated");
        let slots = self.ids.len();
        let cluster = |t: usize, s: usize| self.cluster[t * slots + s];
        let at = |t: usize, s: usize| self.unwrapped[t * slots + s];
        let need = (p.min_share * t_count as f64).ceil().max(1.0) as usize;
        let square_frames = |s: usize| (t0..t1).filter(|&t| cluster(t, s).is_some()).count();
        let candidates: Vec<usize> = (0..slots)
            .filter(|&s| self.present[s] && square_frames(s) >= need)
            .collect();
        let tracking = track(t_count, candidates.len(), p.min_crystallite, |t, m| {
            cluster(t0 + t, candidates[m])
        });
        let mut groups: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
        for (m, c) in tracking.crystallite.iter().enumerate() {
            if let Some(c) = c {
                groups.entry(*c).or_default().push(m);
            }
        }
        groups.retain(|_, g| g.len() >= p.min_crystallite);
        let population: usize = groups.values().map(Vec::len).sum();
        if population < p.min_particles {
            return Err(too_little(format!(
                "{population} particle(s) were square in at least {need} of the {t_count} frames and in a crystallite of at least {} (of {} square in that many frames); a ratio needs at least {} (lindemann min_particles)",
                p.min_crystallite,
                candidates.len(),
                p.min_particles
            )));
        }
        let (area, cells) = self.interior_area[t0..t1]
            .iter()
            .fold((0.0, 0usize), |(a, n), &(b, m)| (a + b, n + m));
        if cells == 0 {
            return Err(too_little(format!(
                "no square particle lay deeper than {INTERIOR_DEPTH} σ inside the crystal in any frame, so the lattice spacing is unknown"
            )));
        }
        let a_density = (area / cells as f64).sqrt();

        // Per crystallite: rigid motion removed, deviations from the time average.
        struct Member {
            slot: usize,
            crystallite: u32,
            deviations: Vec<[f64; 2]>,
            site: [f64; 2],
        }
        let mut members: Vec<Member> = Vec::with_capacity(population);
        let (mut max_rotation, mut max_drift) = (0.0f64, 0.0f64);
        for (&c, group) in &groups {
            let fit = remove_rigid_motion(group.len(), t_count, |m, t| {
                at(t0 + t, candidates[group[m]])
            });
            max_rotation = max_rotation.max(fit.max_rotation);
            max_drift = max_drift.max(fit.max_drift);
            for (m, x) in group.iter().zip(fit.relative) {
                let centre = mean(&x);
                members.push(Member {
                    slot: candidates[*m],
                    crystallite: c,
                    deviations: x
                        .iter()
                        .map(|q| [q[0] - centre[0], q[1] - centre[1]])
                        .collect(),
                    site: [
                        centre[0] + fit.mean_centroid[0],
                        centre[1] + fit.mean_centroid[1],
                    ],
                });
            }
        }
        members.sort_by_key(|m| self.ids[m.slot]);
        let sites: Vec<[f64; 2]> = members.iter().map(|m| region.wrap_point(m.site)).collect();
        let query = NeighborQuery::new(&sites, region)?;
        let list = query.neighbors(NeighborRule::Ball {
            r: p.bond_cutoff * a_density,
        })?;
        let members = &members;
        let bonds_of = |i: usize| {
            list.bonds(i)
                .iter()
                .map(|b| b.j as usize)
                .filter(move |&j| members[j].crystallite == members[i].crystallite)
        };
        let (length_sum, length_count) = (0..members.len())
            .flat_map(|i| {
                list.bonds(i)
                    .iter()
                    .filter(move |b| members[b.j as usize].crystallite == members[i].crystallite)
                    .map(|b| b.distance())
            })
            .fold((0.0, 0usize), |(s, n), d| (s + d, n + 1));
        if length_count == 0 {
            return Err(too_little(
                "no bond between the measured particles".to_owned(),
            ));
        }
        let a = length_sum / length_count as f64;
        let t = t_count as f64;
        let a2 = a * a;
        let squared = |d: &[[f64; 2]]| d.iter().map(|v| v[0] * v[0] + v[1] * v[1]).sum::<f64>();
        let per_particle: Vec<(ParticleLindemann, f64, f64)> = (0..members.len())
            .into_par_iter()
            .map(|i| {
                let m = &members[i];
                let own = squared(&m.deviations);
                let (mut bond_sum, mut bonds) = (0.0, 0usize);
                for j in bonds_of(i) {
                    bonds += 1;
                    bond_sum += m
                        .deviations
                        .iter()
                        .zip(&members[j].deviations)
                        .map(|(u, v)| (u[0] - v[0]).powi(2) + (u[1] - v[1]).powi(2))
                        .sum::<f64>();
                }
                let mean_position = mean(&(t0..t1).map(|t| at(t, m.slot)).collect::<Vec<_>>());
                let row = ParticleLindemann {
                    id: self.ids[m.slot],
                    crystallite: m.crystallite,
                    square_share: square_frames(m.slot) as f64 / t,
                    classic: (own / t).sqrt() / a,
                    relative: (bonds > 0)
                        .then(|| t / (t - 1.0) * bond_sum / (bonds as f64 * t) / a2),
                    bonds,
                    position: region.wrap_point(mean_position),
                };
                (row, own, bond_sum)
            })
            .collect();
        let bonds = length_count;
        let msd = per_particle.iter().map(|r| r.1).sum::<f64>() / (population as f64 * t);
        let bond_msd = per_particle.iter().map(|r| r.2).sum::<f64>() / (bonds as f64 * t);
        let events = tracking
            .events
            .into_iter()
            .map(|event| TimedEvent {
                time: self.times[t0 + event.frame],
                event,
            })
            .collect();
        Ok(LindemannResult {
            classic: msd.sqrt() / a,
            relative: t / (t - 1.0) * bond_msd / a2,
            lattice_spacing: a,
            particles: population,
            fragment_particles: candidates.len() - population,
            bonds,
            frames: t_count,
            duration: self.times[t1 - 1] - self.times[t0],
            crystallites: groups.len(),
            max_rotation,
            max_drift,
            events,
            per_particle: per_particle.into_iter().map(|r| r.0).collect(),
            convergence: Vec::new(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documented_defaults_hold_and_validate() {
        let p = LindemannParams::default();
        assert_eq!((p.min_share, p.bond_cutoff), (0.5, 1.2));
        assert_eq!(
            (p.min_crystallite, p.min_particles, p.min_frames),
            (10, 25, 4)
        );
        assert!(p.validate().is_ok());
        for bad in [
            LindemannParams {
                min_share: 1.5,
                ..p
            },
            LindemannParams {
                bond_cutoff: 0.0,
                ..p
            },
            LindemannParams {
                min_crystallite: 2,
                ..p
            },
            LindemannParams { min_frames: 1, ..p },
        ] {
            assert!(matches!(
                Lindemann::new(bad),
                Err(Error::InvalidParameter { .. })
            ));
        }
    }
}
