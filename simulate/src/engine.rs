//! The integrator: velocity Verlet over struct-of-arrays f64 state, one parallel pass
//! per step, generic over the contact parts and the side boundary.
//!
//! One pass evaluates, for every particle i, the forces at x_{n+1} (with half-step
//! velocities, as LAMMPS's nve/sphere does), completes v_{n+1} = v_{n+½} + a dt/2, and
//! predicts v_{n+3/2} and x_{n+2} into the other half of a double buffer. Each particle
//! sums its own contacts over a full neighbor list in index order, so no two tasks write
//! the same value and the trajectory is bit-identical for any number of threads. The
//! pass's stages (pair row, plates, side wall, integration, health check) and what each
//! may read and write are in `engine/pass.rs`.

use crate::boundary::{CircularWall, PeriodicBox, Side};
use crate::contact::{
    Clamped, Composite, ContactModel, CoulombViscous, Damping, Elastic, Linear, NoSpins,
    NoTangential, Rolling, Unclamped, WithHistory, WithSpins,
};
use crate::history::{self, History, PairHistory};
use crate::neighbors::{Grid, NeighborList};
use crate::scene::ContactLaw;
use crate::scene::{Boundary, Scene};
use rayon::prelude::*;
use std::marker::PhantomData;

mod pass;

/// Particle state at one step, SI units, in id order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct State {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    pub vz: Vec<f64>,
    /// Angular velocities (empty without spins).
    pub wx: Vec<f64>,
    pub wy: Vec<f64>,
    pub wz: Vec<f64>,
}

impl State {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// Forces and torques at one step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Loads {
    pub fx: Vec<f64>,
    pub fy: Vec<f64>,
    pub fz: Vec<f64>,
    /// Torques (empty without spins).
    pub tx: Vec<f64>,
    pub ty: Vec<f64>,
    pub tz: Vec<f64>,
}

/// A run that went bad.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("run stopped at step {step} (t = {time:.6} s): particle {particle} {what}; {hint}")]
pub struct Unstable {
    pub particle: usize,
    pub step: u64,
    pub time: f64,
    pub what: String,
    pub hint: String,
}

/// What went wrong with a particle, found inside the pass.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    NotFinite,
    BelowPlate(f64),
    AbovePlate(f64),
    OutsideWall(f64),
    Overlap(f64),
}

/// Per-step counters of the last pass.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepStats {
    /// Pair contacts (each counted once).
    pub pair_contacts: u64,
    pub wall_contacts: u64,
    /// Largest overlap of the step, m.
    pub max_overlap: f64,
    /// Power the plates and wall put in, W.
    pub power_in: f64,
    /// Power dissipated in contacts, W.
    pub dissipation: f64,
    /// Elastic energy in all contacts, J.
    pub elastic_energy: f64,
}

/// Sums over a stretch of steps (reset by [`Dynamics::take_totals`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Totals {
    pub steps: u64,
    pub energy_injected: f64,
    pub energy_dissipated: f64,
    pub max_overlap: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct ChunkStats {
    max_disp2: f64,
    pair_visits: u64,
    wall_contacts: u64,
    max_overlap: f64,
    power_in: f64,
    dissipation: f64,
    elastic: f64,
    fault: Option<(usize, Fault)>,
}

/// The plates' sinusoidal drive: what the engine needs to move them. Γ itself is the
/// protocol's ([`crate::protocol::ProtocolState::gamma`]); the engine is told it
/// ([`Dynamics::set_gamma`]) and keeps only the amplitude it gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    pub omega: f64,
    pub phase: f64,
    pub gravity: f64,
    pub amplitude: f64,
}

impl Drive {
    pub fn new(scene: &Scene, gamma: f64) -> Self {
        Drive {
            omega: scene.omega,
            phase: scene.phase,
            gravity: scene.gravity,
            amplitude: scene.amplitude(gamma),
        }
    }
    /// Bottom-plate position, velocity and acceleration at time t.
    #[inline]
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let arg = self.omega * t + self.phase;
        let (s, c) = arg.sin_cos();
        let a = self.amplitude;
        (a * s, a * self.omega * c, -a * self.omega * self.omega * s)
    }
    /// The drive phase ωt + φ at time t, in [0, 2π).
    pub fn phase_at(&self, t: f64) -> f64 {
        (self.omega * t + self.phase).rem_euclid(std::f64::consts::TAU)
    }
    pub fn set_gamma(&mut self, gamma: f64) {
        self.amplitude = crate::scene::drive_amplitude(gamma, self.gravity, self.omega);
    }
}

/// The engine as the protocol sees it, whatever its contact parts.
pub trait Dynamics: Send {
    /// Advances `steps` steps, stopping at the first sign of a bad run.
    fn advance(&mut self, steps: u64) -> Result<(), Unstable>;
    /// Current step n; the state is at t = n dt.
    fn step(&self) -> u64;
    fn time(&self) -> f64;
    fn drive(&self) -> Drive;
    /// Changes Γ from the next step on.
    fn set_gamma(&mut self, gamma: f64);
    /// Positions (wrapped into a periodic box), velocities and spins at the current
    /// step, in id order.
    fn state(&self) -> State;
    /// Forces and torques at the current step, in id order.
    fn loads(&self) -> Loads;
    /// The full state in memory order, from which [`build`] resumes bit for bit.
    fn snapshot(&self) -> Snapshot;
    /// Counters of the last step.
    fn last_stats(&self) -> StepStats;
    /// Totals since the last call, then resets them.
    fn take_totals(&mut self) -> Totals;
    /// Neighbor-list builds so far.
    fn neighbor_builds(&self) -> u64;
    /// Entries in the current neighbor list (each pair appears twice).
    fn neighbor_entries(&self) -> usize;
}

/// One particle's 3-vector, stored together so that one base pointer reaches all three.
type V3 = [f64; 3];

fn interleave(x: &[f64], y: &[f64], z: &[f64]) -> Vec<V3> {
    x.iter()
        .zip(y)
        .zip(z)
        .map(|((&a, &b), &c)| [a, b, c])
        .collect()
}

fn column(v: &[V3], d: usize) -> Vec<f64> {
    v.iter().map(|p| p[d]).collect()
}

/// Steps between wrapping periodic positions back into the box and re-sorting the
/// particles in memory by cell (for cache locality). A fixed schedule, so that the
/// memory order, and with it every floating-point sum, is a function of the step alone.
pub const REORDER_EVERY: u64 = 1024;

/// How an engine starts.
pub enum Start<'a> {
    /// From a state in id order at step `step`; forces are evaluated from it.
    Fresh { state: &'a State, step: u64 },
    /// From a checkpoint's snapshot (memory order, forces included).
    Resume(&'a Snapshot),
}

/// The integrator's full state in its memory order, for checkpoints.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Snapshot {
    pub step: u64,
    /// Particle id of each memory slot.
    pub ids: Vec<u32>,
    /// Positions as integrated (periodic ones are wrapped every [`REORDER_EVERY`] steps).
    pub state: State,
    pub loads: Loads,
    /// Per-contact history (`None` for a contact law without any).
    pub history: Option<Box<History>>,
}

/// The contact model an engine is compiled for (no data).
type Parts<M> = PhantomData<fn() -> M>;

/// The integrator for one contact model and side boundary.
pub struct Engine<M: ContactModel, B> {
    n: usize,
    radius: f64,
    diameter: f64,
    /// The largest diameter (σ when monodisperse): the neighbour list's and the
    /// cells' reach.
    reach: f64,
    /// Per-slot sizes of a polydisperse layer, in memory order (empty when
    /// monodisperse).
    sizes: Vec<pass::Size>,
    mass: f64,
    inertia: f64,
    gap: f64,
    dt: f64,
    max_overlap: f64,
    skin: f64,
    pair: M::Law,
    plates: M::Law,
    wall: M::Law,
    side: B,
    drive: Drive,
    step: u64,
    /// Particle id of each memory slot.
    ids: Vec<u32>,
    /// Double buffers of (positions, half-step velocities, half-step spins), each
    /// particle's three components together (empty spins without spins).
    pos: [Vec<V3>; 2],
    half: [Vec<V3>; 2],
    half_spin: [Vec<V3>; 2],
    /// Index of the buffer holding the next evaluation point x_{n+1}.
    cur: usize,
    vel: [Vec<f64>; 3],
    spin: [Vec<f64>; 3],
    force: [Vec<f64>; 3],
    torque: [Vec<f64>; 3],
    list: NeighborList,
    /// Per-contact history (empty without [`ContactModel::HISTORY`]): one vector per
    /// entry of `list`, and per slot one for each [`Wall`].
    pair_history: Vec<V3>,
    wall_history: Vec<[V3; 3]>,
    stats: StepStats,
    totals: Totals,
    _parts: Parts<M>,
}

#[inline(always)]
fn kick_drift(x: f64, v: f64, a: f64, half_dt: f64, dt: f64) -> (f64, f64) {
    let vh = v + half_dt * a;
    (x + dt * vh, vh)
}

fn permute<X: Copy>(v: &mut Vec<X>, order: &[u32]) {
    if !v.is_empty() {
        *v = order.iter().map(|&k| v[k as usize]).collect();
    }
}

impl<M: ContactModel, B: Side> Engine<M, B> {
    pub fn new(scene: &Scene, side: B, start: Start<'_>, gamma: f64) -> Result<Self, Unstable> {
        let spins = M::SPINS;
        let (state, loads, ids, step) = match start {
            Start::Fresh { state, step } => (state, None, (0..state.len() as u32).collect(), step),
            Start::Resume(snap) => (&snap.state, Some(&snap.loads), snap.ids.clone(), snap.step),
        };
        let n = state.len();
        let zeros = |len: usize| vec![0.0; len];
        let spin_len = if spins { n } else { 0 };
        let spin0 = if !spins {
            [Vec::new(), Vec::new(), Vec::new()]
        } else if state.wx.len() != n {
            [zeros(n), zeros(n), zeros(n)]
        } else {
            [state.wx.clone(), state.wy.clone(), state.wz.clone()]
        };
        let wall = scene.side_wall.as_ref().unwrap_or(&scene.plates);
        let sizes = if scene.diameters.is_empty() {
            Vec::new()
        } else {
            assert_eq!(
                scene.diameters.len(),
                n,
                "one diameter per particle (the scene resolver and the archive reader check it)"
            );
            let size = |d| pass::Size::new(d, scene.diameter, scene.mass, scene.gravity);
            ids.iter()
                .map(|&id| size(scene.diameters[id as usize]))
                .collect()
        };
        let mut e = Engine {
            n,
            radius: scene.diameter / 2.0,
            diameter: scene.diameter,
            reach: scene.max_diameter(),
            sizes,
            mass: scene.mass,
            inertia: scene.inertia,
            gap: scene.gap,
            dt: scene.dt,
            max_overlap: scene.max_overlap,
            skin: scene.skin,
            pair: M::law(&scene.pair, scene.no_attraction, scene.dt),
            plates: M::law(&scene.plates, scene.no_attraction, scene.dt),
            wall: M::law(wall, scene.no_attraction, scene.dt),
            side,
            drive: Drive::new(scene, gamma),
            step,
            ids,
            pos: [interleave(&state.x, &state.y, &state.z), vec![[0.0; 3]; n]],
            half: [
                interleave(&state.vx, &state.vy, &state.vz),
                vec![[0.0; 3]; n],
            ],
            half_spin: [
                interleave(&spin0[0], &spin0[1], &spin0[2]),
                vec![[0.0; 3]; spin_len],
            ],
            cur: 0,
            vel: [state.vx.clone(), state.vy.clone(), state.vz.clone()],
            spin: spin0,
            force: [zeros(n), zeros(n), zeros(n)],
            torque: [zeros(spin_len), zeros(spin_len), zeros(spin_len)],
            list: NeighborList::default(),
            pair_history: Vec::new(),
            wall_history: if M::HISTORY {
                vec![[[0.0; 3]; 3]; n]
            } else {
                Vec::new()
            },
            stats: StepStats::default(),
            totals: Totals::default(),
            _parts: PhantomData,
        };
        let carried = match start {
            Start::Resume(snap) if M::HISTORY => {
                snap.history.as_deref().cloned().unwrap_or_default()
            }
            _ => History::default(),
        };
        match loads {
            None => {
                // Sort in memory, then forces at x_n with v_n and the first kick and drift.
                e.reorder(0);
                e.pass::<true, true>()?;
            }
            Some(l) => {
                e.force = [l.fx.clone(), l.fy.clone(), l.fz.clone()];
                if spins {
                    e.torque = [l.tx.clone(), l.ty.clone(), l.tz.clone()];
                }
                e.predict_from_loads();
                if M::HISTORY {
                    e.wall_history = history::wall_slots(&e.ids, &carried.walls);
                }
                e.build_list(&carried.pairs);
            }
        }
        e.totals = Totals::default();
        Ok(e)
    }

    fn rebuild(&mut self) {
        let carried = self.carried_pairs();
        self.build_list(&carried);
    }

    /// The live pair histories, keyed by ids (none without history).
    fn carried_pairs(&self) -> Vec<PairHistory> {
        if M::HISTORY {
            history::collect_pairs(&self.ids, &self.list, &self.pair_history)
        } else {
            Vec::new()
        }
    }

    /// Builds the neighbor list from the current positions, with `carried` pair
    /// histories on its entries.
    fn build_list(&mut self, carried: &[PairHistory]) {
        let cutoff = self.reach + self.skin;
        let p = &self.pos[self.cur];
        self.list
            .build(&self.side, &column(p, 0), &column(p, 1), cutoff);
        if M::HISTORY {
            self.pair_history = history::pair_slots(&self.ids, &self.list, carried);
        }
    }

    /// Wraps periodic positions of buffer `b` (and of the other one) into the box and
    /// sorts every live array by cell, then rebuilds the neighbor list.
    fn reorder(&mut self, b: usize) {
        let carried = self.carried_pairs();
        let grid = Grid::new(&self.side, self.reach + self.skin);
        for buffer in &mut self.pos {
            if B::PERIODIC {
                for p in buffer.iter_mut() {
                    let (x, y) = self.side.wrap(p[0], p[1]);
                    p[0] = x;
                    p[1] = y;
                }
            }
        }
        let cells: Vec<usize> = self.pos[b]
            .iter()
            .map(|p| grid.cell_of(p[0], p[1]))
            .collect();
        let (_, order) = grid.sort(&cells);
        self.ids = order.iter().map(|&k| self.ids[k as usize]).collect();
        let [p0, p1] = &mut self.pos;
        for v in [p0, p1, &mut self.half[b], &mut self.half_spin[b]] {
            permute(v, &order);
        }
        let live = [
            &mut self.vel,
            &mut self.spin,
            &mut self.force,
            &mut self.torque,
        ];
        for group in live {
            for v in group.iter_mut() {
                permute(v, &order);
            }
        }
        permute(&mut self.wall_history, &order);
        permute(&mut self.sizes, &order);
        self.cur = b;
        self.build_list(&carried);
    }

    /// From (x_n, v_n, F_n) predict x_{n+1}, v_{n+½} with the same arithmetic the pass
    /// uses, so a resumed run continues bit for bit.
    fn predict_from_loads(&mut self) {
        let (h, dt) = (0.5 * self.dt, self.dt);
        let next = 1 - self.cur;
        for i in 0..self.n {
            let (inv_m, inv_i) = match self.sizes.get(i) {
                Some(s) => (s.inv_mass, s.inv_inertia),
                None => (1.0 / self.mass, 1.0 / self.inertia),
            };
            for d in 0..3 {
                let (x, vh) = kick_drift(
                    self.pos[self.cur][i][d],
                    self.vel[d][i],
                    self.force[d][i] * inv_m,
                    h,
                    dt,
                );
                self.pos[next][i][d] = x;
                self.half[next][i][d] = vh;
            }
            if M::SPINS {
                for d in 0..3 {
                    // Same expression as in the pass: α = τ/I first.
                    let alpha = self.torque[d][i] * inv_i;
                    self.half_spin[next][i][d] = self.spin[d][i] + h * alpha;
                }
            }
        }
        self.cur = next;
    }

    /// One parallel pass: forces at the evaluation point, completion of the step,
    /// prediction of the next. With `PRIME`, the evaluation velocities are taken as the
    /// full-step velocities (the very first step of a fresh start). Only an `OBSERVED`
    /// pass stores the full-step velocities, spins, forces and torques, which the next
    /// steps never read: they are for frames, diagnostics and checkpoints.
    fn pass<const PRIME: bool, const OBSERVED: bool>(&mut self) -> Result<(), Unstable> {
        let n = self.n;
        let cur = self.cur;
        let next = 1 - cur;
        // Every array the pass reads or writes has the length the stages assume (n, or
        // 0 for what the model has no use for): checked once here. The one unchecked
        // read, a neighbour's state by its list index, relies on it (`pass::neighbor`),
        // and `pass::split` cuts every output into whole chunks.
        let spin_len = if M::SPINS { n } else { 0 };
        assert!(
            self.pos.iter().all(|v| v.len() == n)
                && self.half.iter().all(|v| v.len() == n)
                && self.half_spin.iter().all(|v| v.len() == spin_len)
                && self.vel.iter().all(|v| v.len() == n)
                && self.force.iter().all(|v| v.len() == n)
                && self.spin.iter().all(|v| v.len() == spin_len)
                && self.torque.iter().all(|v| v.len() == spin_len)
                && self.list.offsets.len() == n + 1
                && self.list.reference_x.len() == n
                && self.list.reference_y.len() == n
                && self.list.crosses.len() == n
                && (!M::HISTORY
                    || (self.pair_history.len() == self.list.neighbors.len()
                        && self.wall_history.len() == n))
                && (self.sizes.is_empty() || self.sizes.len() == n),
            "engine arrays out of step with the particle count {n}"
        );
        // Time of the evaluation point.
        let eval_step = if PRIME { self.step } else { self.step + 1 };
        let t = eval_step as f64 * self.dt;
        let (plate_z, plate_v, _) = self.drive.at(t);
        let dt = self.dt;

        let [pos_a, pos_b] = &mut self.pos;
        let [half_a, half_b] = &mut self.half;
        let [hs_a, hs_b] = &mut self.half_spin;
        let (pos_in, pos_out) = if cur == 0 {
            (&*pos_a, pos_b)
        } else {
            (&*pos_b, pos_a)
        };
        let (half_in, half_out) = if cur == 0 {
            (&*half_a, half_b)
        } else {
            (&*half_b, half_a)
        };
        let (hs_in, hs_out) = if cur == 0 {
            (&*hs_a, hs_b)
        } else {
            (&*hs_b, hs_a)
        };
        let list = &self.list;
        assert!(list.offsets[n] as usize == list.neighbors.len());
        let inp = pass::PassIn::<M, B> {
            pos: pos_in,
            half: half_in,
            half_spin: hs_in,
            offsets: &list.offsets,
            neighbors: &list.neighbors,
            shifts: list.shifts,
            crosses: &list.crosses,
            reference_x: &list.reference_x,
            reference_y: &list.reference_y,
            sizes: &self.sizes,
            pair: self.pair,
            plates: self.plates,
            wall: self.wall,
            side: self.side,
            plate_z,
            plate_v,
            gap: self.gap,
            max_overlap: self.max_overlap,
            radius: self.radius,
            diameter: self.diameter,
            diameter2: self.diameter * self.diameter,
            gravity_force: -self.mass * self.drive.gravity,
            inv_mass: 1.0 / self.mass,
            inv_inertia: 1.0 / self.inertia,
            dt,
        };
        let outputs = pass::Outputs {
            pos: pos_out,
            half: half_out,
            half_spin: hs_out,
            vel: &mut self.vel,
            spin: &mut self.spin,
            force: &mut self.force,
            torque: &mut self.torque,
            pair_history: &mut self.pair_history,
            wall_history: &mut self.wall_history,
        };
        // A polydisperse layer runs the stages compiled for per-particle sizes; a
        // monodisperse one keeps its own, which never read them.
        let pieces = pass::split::<M, OBSERVED>(n, &list.offsets, outputs).into_par_iter();
        let chunks: Vec<ChunkStats> = if self.sizes.is_empty() {
            pieces
                .map(|out| pass::chunk::<M, B, PRIME, OBSERVED, false>(inp, out))
                .collect()
        } else {
            pieces
                .map(|out| pass::chunk::<M, B, PRIME, OBSERVED, true>(inp, out))
                .collect()
        };

        let mut stats = StepStats::default();
        let mut max_disp2 = 0.0f64;
        let mut pair_visits = 0;
        let mut fault = None;
        for c in &chunks {
            max_disp2 = max_disp2.max(c.max_disp2);
            pair_visits += c.pair_visits;
            stats.wall_contacts += c.wall_contacts;
            stats.max_overlap = stats.max_overlap.max(c.max_overlap);
            stats.power_in += c.power_in;
            stats.dissipation += c.dissipation;
            stats.elastic_energy += c.elastic;
            if fault.is_none() {
                fault = c.fault;
            }
        }
        stats.pair_contacts = pair_visits / 2;
        if let Some((i, f)) = fault {
            return Err(self.unstable(self.ids[i] as usize, eval_step, t, f));
        }
        self.stats = stats;
        if !PRIME {
            self.step += 1;
        }
        self.totals.steps += 1;
        self.totals.energy_injected += stats.power_in * dt;
        self.totals.energy_dissipated += stats.dissipation * dt;
        self.totals.max_overlap = self.totals.max_overlap.max(stats.max_overlap);
        self.cur = next;
        let half_skin = 0.5 * self.skin;
        if !PRIME && self.step.is_multiple_of(REORDER_EVERY) {
            self.reorder(next);
        } else if max_disp2 > half_skin * half_skin || !max_disp2.is_finite() {
            self.rebuild();
        }
        Ok(())
    }

    fn unstable(&self, particle: usize, step: u64, time: f64, fault: Fault) -> Unstable {
        let sigma = self.diameter;
        let stiffer = "reduce integration.dt (raise steps_per_contact) or stiffen the contact (shorter contact_time)";
        let (what, hint) = match fault {
            Fault::NotFinite => (
                "has a non-finite position or force".to_string(),
                format!("the integration diverged; {stiffer}"),
            ),
            Fault::BelowPlate(d) => (
                format!(
                    "passed through the bottom plate (centre {:.4} σ below it)",
                    -d / sigma
                ),
                format!("the plate contact is too soft or dt too coarse for this drive; {stiffer}"),
            ),
            Fault::AbovePlate(d) => (
                format!(
                    "passed through the top plate (centre {:.4} σ above it)",
                    d / sigma
                ),
                format!("the plate contact is too soft or dt too coarse for this drive; {stiffer}"),
            ),
            Fault::OutsideWall(r) => (
                format!("left the circular cell (centre at r = {:.4} σ)", r / sigma),
                format!("the side-wall contact is too soft; {stiffer}"),
            ),
            Fault::Overlap(o) => (
                format!(
                    "overlaps by {:.4} σ, more than integration.max_overlap_diameters = {:.4}",
                    o / sigma,
                    self.max_overlap / sigma
                ),
                format!(
                    "impacts are too hard for this spring; {stiffer}, or raise max_overlap_diameters if this is intended"
                ),
            ),
        };
        Unstable {
            particle,
            step,
            time,
            what,
            hint,
        }
    }

    /// Copies memory-order arrays into id order.
    fn by_id(&self, v: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; v.len()];
        for (slot, &id) in self.ids.iter().enumerate().take(v.len()) {
            out[id as usize] = v[slot];
        }
        out
    }
}

impl<M: ContactModel, B: Side> Dynamics for Engine<M, B> {
    fn advance(&mut self, steps: u64) -> Result<(), Unstable> {
        // Full-step velocities and forces are stored only where the state can be
        // looked at: after the last step of each call.
        for k in 0..steps {
            if k + 1 == steps {
                self.pass::<false, true>()?;
            } else {
                self.pass::<false, false>()?;
            }
        }
        Ok(())
    }
    fn step(&self) -> u64 {
        self.step
    }
    fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }
    fn drive(&self) -> Drive {
        self.drive
    }
    fn set_gamma(&mut self, gamma: f64) {
        self.drive.set_gamma(gamma);
    }
    fn state(&self) -> State {
        // The current step's positions are in the buffer the last pass read from;
        // frames show periodic positions wrapped into the box.
        let p = &self.pos[1 - self.cur];
        let (mut x, mut y) = (column(p, 0), column(p, 1));
        for i in 0..self.n {
            let (wx, wy) = self.side.wrap(x[i], y[i]);
            x[i] = wx;
            y[i] = wy;
        }
        State {
            x: self.by_id(&x),
            y: self.by_id(&y),
            z: self.by_id(&column(p, 2)),
            vx: self.by_id(&self.vel[0]),
            vy: self.by_id(&self.vel[1]),
            vz: self.by_id(&self.vel[2]),
            wx: self.by_id(&self.spin[0]),
            wy: self.by_id(&self.spin[1]),
            wz: self.by_id(&self.spin[2]),
        }
    }
    fn snapshot(&self) -> Snapshot {
        let p = &self.pos[1 - self.cur];
        Snapshot {
            step: self.step,
            ids: self.ids.clone(),
            state: State {
                x: column(p, 0),
                y: column(p, 1),
                z: column(p, 2),
                vx: self.vel[0].clone(),
                vy: self.vel[1].clone(),
                vz: self.vel[2].clone(),
                wx: self.spin[0].clone(),
                wy: self.spin[1].clone(),
                wz: self.spin[2].clone(),
            },
            loads: Loads {
                fx: self.force[0].clone(),
                fy: self.force[1].clone(),
                fz: self.force[2].clone(),
                tx: self.torque[0].clone(),
                ty: self.torque[1].clone(),
                tz: self.torque[2].clone(),
            },
            history: M::HISTORY.then(|| {
                Box::new(History {
                    pairs: self.carried_pairs(),
                    walls: history::collect_walls(&self.ids, &self.wall_history),
                })
            }),
        }
    }
    fn loads(&self) -> Loads {
        Loads {
            fx: self.by_id(&self.force[0]),
            fy: self.by_id(&self.force[1]),
            fz: self.by_id(&self.force[2]),
            tx: self.by_id(&self.torque[0]),
            ty: self.by_id(&self.torque[1]),
            tz: self.by_id(&self.torque[2]),
        }
    }
    fn last_stats(&self) -> StepStats {
        self.stats
    }
    fn take_totals(&mut self) -> Totals {
        std::mem::take(&mut self.totals)
    }
    fn neighbor_builds(&self) -> u64 {
        self.list.builds
    }
    fn neighbor_entries(&self) -> usize {
        self.list.neighbors.len()
    }
}

/// The contact laws of a scene: pair, plates and (circular cells) side wall.
fn laws(scene: &Scene) -> impl Iterator<Item = &ContactLaw> {
    [
        Some(&scene.pair),
        Some(&scene.plates),
        scene.side_wall.as_ref(),
    ]
    .into_iter()
    .flatten()
}

/// Whether every law of the scene is one of the monomorphized common laws (a linear
/// spring with viscous damping).
fn common(scene: &Scene) -> bool {
    !scene.tangential.history()
        && laws(scene).all(|l| {
            l.elastic.part() == Elastic::Linear
                && l.damping.part() == Damping::Viscous
                && l.rolling.part() == Rolling::None
        })
}

/// The contact parts and boundary a scene resolves to, for `simulate check`.
pub fn parts(scene: &Scene) -> [(&'static str, String); 7] {
    let damped = laws(scene).any(|l| l.equivalent_damping() > 0.0);
    let elastic = scene.pair.elastic.part().name();
    let damping = if !damped {
        "none".to_string()
    } else {
        scene.pair.damping.part().name().to_string()
    };
    let clamp = if scene.no_attraction {
        "clamped at zero"
    } else {
        "none"
    };
    let tangential = scene.tangential.name();
    let side = match scene.boundary {
        Boundary::Periodic { .. } => "periodic box (no side wall)",
        Boundary::Circular { .. } => "circular side wall",
    };
    let kernel = if common(scene) {
        "monomorphized"
    } else {
        "parts dispatched per contact"
    };
    [
        ("normal", elastic.to_string()),
        ("normal damping", damping),
        ("normal clamp", clamp.to_string()),
        ("tangential", tangential.to_string()),
        ("rolling", scene.pair.rolling.part().name().to_string()),
        ("side", side.to_string()),
        ("kernel", kernel.to_string()),
    ]
}

/// Builds the engine for a scene: the contact model and the side boundary are picked
/// here, once, and the force loop is compiled for exactly that combination. The
/// common laws get their own kernels; any other runs through [`Composite`].
pub fn build(scene: &Scene, start: Start<'_>, gamma: f64) -> Result<Box<dyn Dynamics>, Unstable> {
    build_with(scene, start, gamma, !common(scene))
}

/// [`build`], with the composite (run-time dispatched) kernel even for a common law
/// when `composite` is set: it gives the same bits (tested) and lets its cost be
/// measured against the monomorphized kernel.
pub fn build_with(
    scene: &Scene,
    start: Start<'_>,
    gamma: f64,
    composite: bool,
) -> Result<Box<dyn Dynamics>, Unstable> {
    macro_rules! with_side {
        ($m:ty) => {
            match scene.boundary {
                Boundary::Periodic { lx, ly } => Box::new(Engine::<$m, PeriodicBox>::new(
                    scene,
                    PeriodicBox::new(lx, ly),
                    start,
                    gamma,
                )?) as Box<dyn Dynamics>,
                Boundary::Circular { diameter } => Box::new(Engine::<$m, CircularWall>::new(
                    scene,
                    CircularWall {
                        radius: diameter / 2.0,
                    },
                    start,
                    gamma,
                )?),
            }
        };
    }
    let spins = scene.has_spins();
    if scene.tangential.history() {
        // Per-contact history only where a law needs it, dispatched per contact.
        return Ok(with_side!(Composite<WithHistory>));
    }
    Ok(match (composite, spins, scene.no_attraction) {
        (true, true, _) => with_side!(Composite<WithSpins>),
        (true, false, _) => with_side!(Composite<NoSpins>),
        (false, true, true) => with_side!(Linear<Clamped, CoulombViscous>),
        (false, true, false) => with_side!(Linear<Unclamped, CoulombViscous>),
        (false, false, true) => with_side!(Linear<Clamped, NoTangential>),
        (false, false, false) => with_side!(Linear<Unclamped, NoTangential>),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbors::INDEX_MASK;

    /// Each end of a pair updates its own copy of the spring; after 1500 steps of a dense
    /// driven layer (list rebuilds, one re-sort) every copy is the exact negation of its
    /// mirror, so the two ends' tangential forces are exactly opposite.
    #[test]
    fn pair_springs_stay_exact_mirrors() {
        let s = Scene::from_toml(
            "[particles]\ncount = 300\n[container]\npacking_fraction = 0.85\n[initial]\n\
             seed = 5\n[protocol]\ngamma = 2.5\nduration = 1.0\n[contact]\n\
             tangential = \"spring\"\n",
            "mirrors",
        )
        .unwrap();
        let Boundary::Periodic { lx, ly } = s.boundary else {
            panic!("a periodic scene")
        };
        let state = crate::init::initial_state(&s).unwrap();
        let start = Start::Fresh {
            state: &state,
            step: 0,
        };
        let mut e = Engine::<Composite<WithHistory>, PeriodicBox>::new(
            &s,
            PeriodicBox::new(lx, ly),
            start,
            2.5,
        )
        .unwrap();
        e.advance(1500).unwrap();
        let list = &e.list;
        let mut live = 0;
        for i in 0..e.n {
            for k in list.offsets[i] as usize..list.offsets[i + 1] as usize {
                let j = (list.neighbors[k] & INDEX_MASK) as usize;
                let back = history::entry(list, j, i).expect("the list is symmetric");
                let (a, b) = (e.pair_history[k], e.pair_history[back]);
                assert_eq!(a, [-b[0], -b[1], -b[2]], "pair ({i}, {j})");
                live += usize::from(a != [0.0; 3]);
            }
        }
        assert!(live > 100, "only {live} spring copies loaded");
    }
}
