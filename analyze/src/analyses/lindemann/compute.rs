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
//! rigid translation and rotation is removed frame by frame, after the crystallite is
//! joined across the periodic boundary by its bonds ([`crate::crystallite`]: the
//! following, split and merge rules, the joining and the fit; a crystallite that spans
//! the box has only its drift removed, and is counted and flagged apart). Crystallites of fewer than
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
//! **Every particle of the crystal.** Near melting the population is biased: a
//! particle's label flickers more the farther it strays, so "square in at least half
//! the frames" keeps the least-displaced particles, and L of the population is low
//! (in a synthetic bilayer jittered by u = 0.15 a over 40 frames, 38 % of the particles
//! are square in any one frame, the population keeps 119 of 1600, and L = 0.199 where
//! the crystal has 0.210). Beside it the window is measured over a population that
//! does not depend on the labels' flicker: every particle of the square crystallites
//! (at least `min_crystallite`) found in one frame of the particles' time-averaged
//! positions and heights, classified like any frame ([`CrystalLindemann`]); the
//! average takes out the jitter, so that frame shows the crystal the particles
//! vibrate about. The population's share of those particles is reported with it. The
//! same crystallites are measured in every sub-window of the convergence rows.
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
use crate::crystallite::{
    CrystalliteEvent, Joined, Motion, make_whole, mean, remove_rigid_motion, track,
};
use crate::error::{Error, Result, positive, unit_interval};
use crate::frame::Frame;
use crate::neighbors::{NeighborQuery, NeighborRule};
use crate::phase::{AnalyzedFrame, Phase, PhaseParams, analyze_frame};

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
    /// Whether its crystallite spans the periodic box, so that only its drift was
    /// removed ([`crate::crystallite::make_whole`]).
    pub crystallite_spans_box: bool,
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
    /// Sub-windows that gave the ratios of every particle of the crystal
    /// ([`CrystalLindemann`], the whole window's crystallites), and their means.
    pub measured_all: usize,
    pub classic_all: Option<f64>,
    pub relative_all: Option<f64>,
}

/// A split or merge of crystallites, with the time of its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedEvent {
    pub time: f64,
    pub event: CrystalliteEvent,
}

/// The ratios over every particle of the crystallites found in the window's mean
/// positions (see the module docs, "Every particle of the crystal").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrystalLindemann {
    /// Particles of those crystallites.
    pub particles: usize,
    /// The crystallites (square clusters of at least `min_crystallite` of the mean
    /// positions), and how many of them span the periodic box.
    pub crystallites: usize,
    pub spanning_crystallites: usize,
    /// Classic ratio √⟨|δ|²⟩ / a and relative ratio γ_L over all their particles.
    pub classic: f64,
    pub relative: f64,
    /// Lattice spacing a from their sites.
    pub lattice_spacing: f64,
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
    /// Crystallites that span the periodic box: only their drift was removed.
    pub spanning_crystallites: usize,
    /// Largest rotation and drift removed from a crystallite over the window.
    pub max_rotation: f64,
    pub max_drift: f64,
    /// Splits and merges, in frame order.
    pub events: Vec<TimedEvent>,
    /// One row per measured particle, in id order.
    pub per_particle: Vec<ParticleLindemann>,
    /// The ratios over every particle of the crystallites of the window's mean
    /// positions; `None` when those hold fewer than `min_particles` particles in
    /// crystallites of at least `min_crystallite`, or no bond.
    pub crystal: Option<CrystalLindemann>,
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

    /// The population's share of the crystal: |S| over the particles of the crystallites
    /// of the window's mean positions (`None` without those).
    pub fn population_share(&self) -> Option<f64> {
        self.crystal
            .map(|c| self.particles as f64 / c.particles as f64)
    }
}

/// Accumulates a window of frames for the Lindemann ratios.
#[derive(Debug, Clone)]
pub struct Lindemann {
    params: LindemannParams,
    region: Option<PlaneBox>,
    /// The window's first frame and the classifier's options, for the frame of mean
    /// positions.
    first: Option<(Frame, PhaseParams)>,
    slot_of: HashMap<u32, usize>,
    ids: Vec<u32>,
    /// Whether each slot was present in every frame so far.
    present: Vec<bool>,
    last_raw: Vec<[f64; 2]>,
    /// Per slot: sum over the frames of its height above the plate.
    height_sum: Vec<f64>,
    /// Per frame and slot, frame-major (`[t * slots + s]`): unwrapped position,
    /// square cluster index (`None`: not square).
    unwrapped: Vec<[f64; 2]>,
    cluster: Vec<Option<u32>>,
    /// Per frame: time, and the sum and count of interior square cells.
    times: Vec<f64>,
    interior_area: Vec<(f64, usize)>,
}

/// Crystallites measured over frames `t0..t1`: their ratios and rows.
struct Fitted {
    classic: f64,
    relative: f64,
    lattice_spacing: f64,
    bonds: usize,
    spanning: usize,
    max_rotation: f64,
    max_drift: f64,
    per_particle: Vec<ParticleLindemann>,
}

impl Lindemann {
    pub fn new(params: LindemannParams) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            region: None,
            first: None,
            slot_of: HashMap::new(),
            ids: Vec::new(),
            present: Vec::new(),
            last_raw: Vec::new(),
            height_sum: Vec::new(),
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
            self.first = Some((f.clone(), s.params));
            self.ids = f.ids.clone();
            self.slot_of = f.ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
            self.present = vec![true; f.len()];
            self.last_raw = f.positions.iter().map(|p| [p[0], p[1]]).collect();
            self.height_sum = f.positions.iter().map(|p| p[2] - f.plate_z).collect();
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
            self.height_sum[slot] += f.positions[i][2] - f.plate_z;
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
        let crystal = self.mean_position_crystallites()?;
        result.crystal = self.measure_crystal(0, frames, &crystal)?;
        let mut convergence = vec![ConvergenceRow {
            frames,
            duration: result.duration,
            windows: 1,
            measured: 1,
            classic: Some(result.classic),
            relative: Some(result.relative),
            measured_all: usize::from(result.crystal.is_some()),
            classic_all: result.crystal.map(|c| c.classic),
            relative_all: result.crystal.map(|c| c.relative),
        }];
        let mut parts = 2;
        while frames / parts >= self.params.min_frames {
            let len = frames / parts;
            let (mut classic, mut relative, mut measured, mut duration) = (0.0, 0.0, 0, 0.0);
            let (mut classic_all, mut relative_all, mut measured_all) = (0.0, 0.0, 0);
            for k in 0..parts {
                let (t0, t1) = (k * len, (k + 1) * len);
                duration += self.times[t1 - 1] - self.times[t0];
                if let Ok(r) = self.measure(t0, t1) {
                    classic += r.classic;
                    relative += r.relative;
                    measured += 1;
                }
                if let Some(c) = self.measure_crystal(t0, t1, &crystal)? {
                    classic_all += c.classic;
                    relative_all += c.relative;
                    measured_all += 1;
                }
            }
            let mean = |sum: f64, n: usize| (n > 0).then(|| sum / n as f64);
            convergence.push(ConvergenceRow {
                frames: len,
                duration: duration / parts as f64,
                windows: parts,
                measured,
                classic: mean(classic, measured),
                relative: mean(relative, measured),
                measured_all,
                classic_all: mean(classic_all, measured_all),
                relative_all: mean(relative_all, measured_all),
            });
            parts *= 2;
        }
        result.convergence = convergence;
        Ok(result)
    }

    /// The error of a window with too little to measure.
    fn too_little(reason: String) -> Error {
        Error::NothingToMeasure {
            accumulator: "lindemann",
            reason,
        }
    }

    /// The ratios of the population over frames `t0..t1` (no convergence rows, no
    /// crystal).
    fn measure(&self, t0: usize, t1: usize) -> Result<LindemannResult> {
        let p = &self.params;
        let t_count = t1 - t0;
        if t_count < p.min_frames {
            return Err(Self::too_little(format!(
                "the window has {t_count} frame(s); a ratio needs at least {} (lindemann min_frames)",
                p.min_frames
            )));
        }
        let slots = self.ids.len();
        let need = (p.min_share * t_count as f64).ceil().max(1.0) as usize;
        let candidates: Vec<usize> = (0..slots)
            .filter(|&s| self.present[s] && self.square_frames(t0, t1, s) >= need)
            .collect();
        let tracking = track(t_count, candidates.len(), p.min_crystallite, |t, m| {
            self.cluster[(t0 + t) * slots + candidates[m]]
        });
        let mut groups: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
        for (m, c) in tracking.crystallite.iter().enumerate() {
            if let Some(c) = c {
                groups.entry(*c).or_default().push(candidates[m]);
            }
        }
        groups.retain(|_, g| g.len() >= p.min_crystallite);
        let population: usize = groups.values().map(Vec::len).sum();
        if population < p.min_particles {
            return Err(Self::too_little(format!(
                "{population} particle(s) were square in at least {need} of the {t_count} frames and in a crystallite of at least {} (of {} square in that many frames); a ratio needs at least {} (lindemann min_particles)",
                p.min_crystallite,
                candidates.len(),
                p.min_particles
            )));
        }
        let fitted = self.fit(t0, t1, &groups, self.density_spacing(t0, t1)?)?;
        let events = tracking
            .events
            .into_iter()
            .map(|event| TimedEvent {
                time: self.times[t0 + event.frame],
                event,
            })
            .collect();
        Ok(LindemannResult {
            classic: fitted.classic,
            relative: fitted.relative,
            lattice_spacing: fitted.lattice_spacing,
            particles: population,
            fragment_particles: candidates.len() - population,
            bonds: fitted.bonds,
            frames: t_count,
            duration: self.times[t1 - 1] - self.times[t0],
            crystallites: groups.len(),
            spanning_crystallites: fitted.spanning,
            max_rotation: fitted.max_rotation,
            max_drift: fitted.max_drift,
            events,
            per_particle: fitted.per_particle,
            crystal: None,
            convergence: Vec::new(),
        })
    }

    /// Frames of `t0..t1` in which slot `s` was square.
    fn square_frames(&self, t0: usize, t1: usize, s: usize) -> usize {
        let slots = self.ids.len();
        (t0..t1)
            .filter(|&t| self.cluster[t * slots + s].is_some())
            .count()
    }

    /// The unwrapped position of slot `s` in frame `t`.
    fn at(&self, t: usize, s: usize) -> [f64; 2] {
        self.unwrapped[t * self.ids.len() + s]
    }

    /// a₀ from the density: the root of the mean interior square cell over `t0..t1`.
    fn density_spacing(&self, t0: usize, t1: usize) -> Result<f64> {
        let (area, cells) = self.interior_area[t0..t1]
            .iter()
            .fold((0.0, 0usize), |(a, n), &(b, m)| (a + b, n + m));
        if cells == 0 {
            return Err(Self::too_little(format!(
                "no square particle lay deeper than {INTERIOR_DEPTH} σ inside the crystal in any frame, so the lattice spacing is unknown"
            )));
        }
        Ok((area / cells as f64).sqrt())
    }

    /// The crystallites of the window's mean positions: the particles present in every
    /// frame, each at its time-averaged position and height, classified as one frame;
    /// its square clusters of at least `min_crystallite` particles, as slots.
    fn mean_position_crystallites(&self) -> Result<BTreeMap<u32, Vec<usize>>> {
        let (first, phase) = self.first.as_ref().expect("a frame was accumulated");
        let frames = self.times.len();
        let slots: Vec<usize> = (0..self.ids.len()).filter(|&s| self.present[s]).collect();
        let positions = slots
            .iter()
            .map(|&s| {
                let xy = mean(&(0..frames).map(|t| self.at(t, s)).collect::<Vec<_>>());
                let w = first.region.wrap_point(xy);
                [w[0], w[1], self.height_sum[s] / frames as f64]
            })
            .collect();
        let frame = Frame {
            plate_z: 0.0,
            ids: slots.iter().map(|&s| self.ids[s]).collect(),
            positions,
            velocities: vec![[0.0; 3]; slots.len()],
            ..first.clone()
        };
        let structure = analyze_frame(frame, phase)?.structure;
        let mut groups: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
        for (k, c) in structure.cluster.iter().enumerate() {
            if let Some(c) = c {
                groups.entry(*c).or_default().push(slots[k]);
            }
        }
        groups.retain(|_, g| g.len() >= self.params.min_crystallite);
        Ok(groups)
    }

    /// The ratios over every particle of `crystal` (the mean positions' crystallites)
    /// over frames `t0..t1`; `None` when there is too little to measure.
    fn measure_crystal(
        &self,
        t0: usize,
        t1: usize,
        crystal: &BTreeMap<u32, Vec<usize>>,
    ) -> Result<Option<CrystalLindemann>> {
        let particles: usize = crystal.values().map(Vec::len).sum();
        if particles < self.params.min_particles || t1 - t0 < self.params.min_frames {
            return Ok(None);
        }
        let fitted = match self
            .density_spacing(t0, t1)
            .and_then(|a0| self.fit(t0, t1, crystal, a0))
        {
            Ok(f) => f,
            Err(Error::NothingToMeasure { .. }) => return Ok(None),
            Err(e) => return Err(e),
        };
        Ok(Some(CrystalLindemann {
            particles,
            crystallites: crystal.len(),
            spanning_crystallites: fitted.spanning,
            classic: fitted.classic,
            relative: fitted.relative,
            lattice_spacing: fitted.lattice_spacing,
        }))
    }

    /// Both ratios of the crystallites `groups` (slots of each) over frames `t0..t1`:
    /// each crystallite made whole and its rigid motion removed, the lattice spacing
    /// from the bonds (shorter than `bond_cutoff` × `a_density`) between the
    /// time-averaged sites.
    fn fit(
        &self,
        t0: usize,
        t1: usize,
        groups: &BTreeMap<u32, Vec<usize>>,
        a_density: f64,
    ) -> Result<Fitted> {
        let p = &self.params;
        let region = self.region.expect("a frame was accumulated");
        let t_count = t1 - t0;
        let bond_length = p.bond_cutoff * a_density;
        struct Member {
            slot: usize,
            crystallite: u32,
            spans: bool,
            deviations: Vec<[f64; 2]>,
            site: [f64; 2],
        }
        let population: usize = groups.values().map(Vec::len).sum();
        let mut members: Vec<Member> = Vec::with_capacity(population);
        let (mut max_rotation, mut max_drift, mut spanning) = (0.0f64, 0.0f64, 0usize);
        for (&c, group) in groups {
            let sites: Vec<[f64; 2]> = group
                .iter()
                .map(|&s| mean(&(t0..t1).map(|t| self.at(t, s)).collect::<Vec<_>>()))
                .collect();
            let (shifts, motion) = match make_whole(&sites, region, bond_length)? {
                Joined::Whole(shifts) => (shifts, Motion::DriftAndRotation),
                Joined::Spans { .. } => (vec![[0.0; 2]; group.len()], Motion::Drift),
            };
            let spans = motion == Motion::Drift;
            spanning += usize::from(spans);
            let fit = remove_rigid_motion(group.len(), t_count, motion, |m, t| {
                let (q, d) = (self.at(t0 + t, group[m]), shifts[m]);
                [q[0] + d[0], q[1] + d[1]]
            });
            max_rotation = max_rotation.max(fit.max_rotation);
            max_drift = max_drift.max(fit.max_drift);
            for (&slot, x) in group.iter().zip(fit.relative) {
                let centre = mean(&x);
                members.push(Member {
                    slot,
                    crystallite: c,
                    spans,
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
        let list = query.neighbors(NeighborRule::Ball { r: bond_length })?;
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
            return Err(Self::too_little(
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
                let mean_position = mean(&(t0..t1).map(|t| self.at(t, m.slot)).collect::<Vec<_>>());
                let row = ParticleLindemann {
                    id: self.ids[m.slot],
                    crystallite: m.crystallite,
                    crystallite_spans_box: m.spans,
                    square_share: self.square_frames(t0, t1, m.slot) as f64 / t,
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
        Ok(Fitted {
            classic: msd.sqrt() / a,
            relative: t / (t - 1.0) * bond_msd / a2,
            lattice_spacing: a,
            bonds,
            spanning,
            max_rotation,
            max_drift,
            per_particle: per_particle.into_iter().map(|r| r.0).collect(),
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
