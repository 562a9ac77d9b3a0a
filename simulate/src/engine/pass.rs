//! The stages of one pass ([`super::Engine::pass`]), in the order each particle goes
//! through them: [`pair_row`] (its row of the neighbour list), [`plates`], [`side`]
//! (the container's wall), [`integrate`] (complete this step, predict the next) and
//! [`health`]. The pass is one fused parallel loop over chunks of [`CHUNK`] particles, for
//! measured reasons (BENCHMARKS.md: a fused pass costs a third fewer instructions than
//! separate force and integration loops); each stage is an `#[inline(always)]` function,
//! so the fused loop compiles as one body.
//!
//! What a stage may read and write is in its signature:
//! - every stage reads the evaluation point and the constants through [`PassIn`] (shared,
//!   read-only);
//! - one particle's running sums travel in [`Loads`], owned by the particle's iteration;
//! - what a chunk writes is in its [`ChunkOut`]: `&mut` sub-slices of every output
//!   holding only the chunk's own particles, and the history entries of their rows
//!   (rows are contiguous in the neighbour list, so the chunks' entries are disjoint
//!   ranges too). [`split`] cuts the outputs into those slices, so no two tasks can
//!   write the same value; the borrow checker, not a comment, says so.
//!
//! Two unchecked reads are left, each with its bound argued where it is: a neighbour's
//! position by its list index ([`neighbor`]), and a particle's row of the list
//! ([`pair_row`]). Both are the loop's most frequent reads; the writes are all checked
//! or proven by the slices' lengths.

use super::{ChunkStats, Fault, V3};
use crate::boundary::Side;
use crate::contact::{ContactForce, ContactGeometry, ContactModel, PairSize, cross};
use crate::history::Wall;
use crate::neighbors::{CHUNK, IMAGE_SHIFT, INDEX_MASK};

/// One sphere's size in a polydisperse layer, with what the stages derive from it
/// (computed once, when the engine is built, and kept in memory order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Size {
    /// R_i, m.
    pub r: f64,
    /// d_i/σ.
    pub rel: f64,
    /// m_i/m = (d_i/σ)³.
    pub mass: f64,
    /// 1/m_i, 1/kg.
    pub inv_mass: f64,
    /// 1/I_i, I_i = m_i d_i²/10.
    pub inv_inertia: f64,
    /// −m_i g, N.
    pub gravity_force: f64,
}

impl Size {
    /// Diameter `d` (m) of a layer of reference diameter σ, mass m and gravity g.
    pub fn new(d: f64, sigma: f64, mass: f64, gravity: f64) -> Size {
        let rel = d / sigma;
        let ratio = rel * rel * rel;
        let m = mass * ratio;
        Size {
            r: 0.5 * d,
            rel,
            mass: ratio,
            inv_mass: 1.0 / m,
            inv_inertia: 10.0 / (m * d * d),
            gravity_force: -m * gravity,
        }
    }

    /// A stand-in for a monodisperse layer's stages, which never read it.
    const UNUSED: Size = Size {
        r: 0.0,
        rel: 0.0,
        mass: 0.0,
        inv_mass: 0.0,
        inv_inertia: 0.0,
        gravity_force: 0.0,
    };
}

/// What every stage of a pass reads: the evaluation point x_{n+1} (positions, half-step
/// velocities and spins, memory order), the neighbour list and the pass's constants.
/// Small and `Copy`: each task keeps its own copy, so the loop holds the data pointers
/// and constants in registers instead of reloading them after its stores.
pub(super) struct PassIn<'a, M: ContactModel, B> {
    pub pos: &'a [V3],
    pub half: &'a [V3],
    /// Half-step spins (empty without spins).
    pub half_spin: &'a [V3],
    /// Neighbour-list rows: row i is `neighbors[offsets[i]..offsets[i + 1]]`.
    pub offsets: &'a [u32],
    pub neighbors: &'a [u32],
    pub shifts: [[f64; 2]; 9],
    /// Whether row i holds a periodic image.
    pub crosses: &'a [bool],
    /// In-plane positions at the last list build (for the skin test).
    pub reference_x: &'a [f64],
    pub reference_y: &'a [f64],
    /// Per-particle sizes (memory order) of a polydisperse layer, empty for a
    /// monodisperse one (whose stages use `radius`, `diameter`, `inv_mass`… instead).
    pub sizes: &'a [Size],
    pub pair: M::Law,
    pub plates: M::Law,
    pub wall: M::Law,
    pub side: B,
    /// Bottom-plate position and velocity at the evaluation time.
    pub plate_z: f64,
    pub plate_v: f64,
    pub gap: f64,
    pub max_overlap: f64,
    pub radius: f64,
    pub diameter: f64,
    /// σ², the contact test's bound (computed once: in the loop it would be a multiply
    /// per list entry).
    pub diameter2: f64,
    pub gravity_force: f64,
    pub inv_mass: f64,
    pub inv_inertia: f64,
    pub dt: f64,
}

impl<M: ContactModel, B: Copy> Clone for PassIn<'_, M, B> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M: ContactModel, B: Copy> Copy for PassIn<'_, M, B> {}

/// The outputs one chunk of a pass writes, each holding only the chunk's particles
/// (length [`ChunkOut::len`], or 0 for an array the contact model has no use for: spins
/// and torques without spins, histories without history).
pub(super) struct ChunkOut<'a> {
    /// The chunk's first particle.
    pub lo: usize,
    /// The predicted state x_{n+2}, v_{n+3/2}, ω_{n+3/2}.
    pub pos: &'a mut [V3],
    pub half: &'a mut [V3],
    pub half_spin: &'a mut [V3],
    /// Full-step velocities, spins, forces and torques (written by an observed pass;
    /// empty in the others).
    pub vel: [&'a mut [f64]; 3],
    pub spin: [&'a mut [f64]; 3],
    pub force: [&'a mut [f64]; 3],
    pub torque: [&'a mut [f64]; 3],
    /// Histories of the entries of the chunk's rows, from entry `offsets[lo]` on.
    pub pair_history: &'a mut [V3],
    /// The chunk's particles' wall histories.
    pub wall_history: &'a mut [[V3; 3]],
}

impl<'a> ChunkOut<'a> {
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// The same outputs, each cut to exactly the length the model uses (`m`, or 0 for
    /// spins without spins, histories without history and the full-step arrays outside
    /// an observed pass), so that writing slot k < m
    /// needs no bounds check. Panics if an output is shorter, which [`split`] rules out.
    #[inline(always)]
    fn exact<M: ContactModel, const OBSERVED: bool>(self, m: usize) -> ChunkOut<'a> {
        let ms = if M::SPINS { m } else { 0 };
        let mh = if M::HISTORY { m } else { 0 };
        let (mo, mos) = if OBSERVED { (m, ms) } else { (0, 0) };
        let cut = |[a, b, c]: [&'a mut [f64]; 3], len: usize| {
            [&mut a[..len], &mut b[..len], &mut c[..len]]
        };
        ChunkOut {
            lo: self.lo,
            pos: &mut self.pos[..m],
            half: &mut self.half[..m],
            half_spin: &mut self.half_spin[..ms],
            vel: cut(self.vel, mo),
            spin: cut(self.spin, mos),
            force: cut(self.force, mo),
            torque: cut(self.torque, mos),
            pair_history: self.pair_history,
            wall_history: &mut self.wall_history[..mh],
        }
    }
}

/// Every array the pass writes, whole.
pub(super) struct Outputs<'a> {
    pub pos: &'a mut [V3],
    pub half: &'a mut [V3],
    pub half_spin: &'a mut [V3],
    pub vel: &'a mut [Vec<f64>; 3],
    pub spin: &'a mut [Vec<f64>; 3],
    pub force: &'a mut [Vec<f64>; 3],
    pub torque: &'a mut [Vec<f64>; 3],
    pub pair_history: &'a mut [V3],
    pub wall_history: &'a mut [[V3; 3]],
}

/// The first `len` elements of `rest` (all of it if shorter: an empty array stays empty
/// in every chunk), leaving the remainder in `rest`.
fn take<'a, T>(rest: &mut &'a mut [T], len: usize) -> &'a mut [T] {
    let all = std::mem::take(rest);
    let (head, tail) = all.split_at_mut(len.min(all.len()));
    *rest = tail;
    head
}

fn take3<'a>(rest: &mut [&'a mut [f64]; 3], len: usize) -> [&'a mut [f64]; 3] {
    let [a, b, c] = rest;
    [take(a, len), take(b, len), take(c, len)]
}

/// Cuts the outputs of `n` particles into the chunks' disjoint pieces, chunk by chunk;
/// `offsets` places each chunk's rows in the history. Every array has length n or 0
/// (histories: the entry count or 0), which the pass asserts before. Only an `OBSERVED`
/// pass gets pieces of the full-step arrays (velocities, spins, forces, torques); the
/// others leave them empty, which halves the cost of the cut.
pub(super) fn split<'a, M: ContactModel, const OBSERVED: bool>(
    n: usize,
    offsets: &[u32],
    out: Outputs<'a>,
) -> Vec<ChunkOut<'a>> {
    let Outputs {
        mut pos,
        mut half,
        mut half_spin,
        vel,
        spin,
        force,
        torque,
        mut pair_history,
        mut wall_history,
    } = out;
    let slices = |v: &'a mut [Vec<f64>; 3]| {
        let [a, b, c] = v;
        [a.as_mut_slice(), b.as_mut_slice(), c.as_mut_slice()]
    };
    // What the model or the pass has no use for is not cut at all (an empty slice in
    // every chunk): decided at compile time, so those arrays cost nothing here.
    let empty3 = || -> [&'a mut [f64]; 3] { [&mut [], &mut [], &mut []] };
    let (spins, history) = (M::SPINS, M::HISTORY);
    let (mut vel, mut spin) = (slices(vel), slices(spin));
    let (mut force, mut torque) = (slices(force), slices(torque));
    (0..n.div_ceil(CHUNK))
        .map(|chunk| {
            let lo = chunk * CHUNK;
            let hi = (lo + CHUNK).min(n);
            let m = hi - lo;
            let entries = if history {
                (offsets[hi] - offsets[lo]) as usize
            } else {
                0
            };
            ChunkOut {
                lo,
                pos: take(&mut pos, m),
                half: take(&mut half, m),
                half_spin: if spins {
                    take(&mut half_spin, m)
                } else {
                    &mut []
                },
                vel: if OBSERVED {
                    take3(&mut vel, m)
                } else {
                    empty3()
                },
                spin: if OBSERVED && spins {
                    take3(&mut spin, m)
                } else {
                    empty3()
                },
                force: if OBSERVED {
                    take3(&mut force, m)
                } else {
                    empty3()
                },
                torque: if OBSERVED && spins {
                    take3(&mut torque, m)
                } else {
                    empty3()
                },
                pair_history: if history {
                    take(&mut pair_history, entries)
                } else {
                    &mut []
                },
                wall_history: if history {
                    take(&mut wall_history, m)
                } else {
                    &mut []
                },
            }
        })
        .collect()
}

/// The per-particle inputs of one chunk, each of the chunk's length, so that reading
/// particle k's entries needs no bounds check.
pub(super) struct ChunkIn<'a> {
    pos: &'a [V3],
    half: &'a [V3],
    half_spin: &'a [V3],
    /// Row starts: row k is `starts[k]..starts[k + 1]` (one more than the particles).
    starts: &'a [u32],
    crosses: &'a [bool],
    reference_x: &'a [f64],
    reference_y: &'a [f64],
    /// Sizes (empty when monodisperse).
    sizes: &'a [Size],
}

impl<'a> ChunkIn<'a> {
    #[inline(always)]
    fn of<M: ContactModel, B, const SIZED: bool>(
        inp: &PassIn<'a, M, B>,
        lo: usize,
        m: usize,
    ) -> ChunkIn<'a> {
        let hi = lo + m;
        ChunkIn {
            pos: &inp.pos[lo..hi],
            half: &inp.half[lo..hi],
            half_spin: if M::SPINS {
                &inp.half_spin[lo..hi]
            } else {
                &[]
            },
            starts: &inp.offsets[lo..=hi],
            crosses: &inp.crosses[lo..hi],
            reference_x: &inp.reference_x[lo..hi],
            reference_y: &inp.reference_y[lo..hi],
            sizes: if SIZED { &inp.sizes[lo..hi] } else { &[] },
        }
    }
}

/// One particle at the evaluation point, as the stages read it.
#[derive(Clone, Copy)]
pub(super) struct Particle {
    /// Memory slot.
    pub i: usize,
    pub x: V3,
    /// Half-step velocity.
    pub v: V3,
    /// Half-step spin (zero without spins).
    pub w: V3,
    /// Its place in the chunk (for the chunk's other per-particle inputs, read where
    /// they are needed: loaded early, they would hold registers across the row).
    pub k: usize,
    /// Its size (polydisperse layers; unused otherwise).
    pub size: Size,
}

impl Particle {
    /// Particle k of the chunk starting at `lo`.
    #[inline(always)]
    fn at<M: ContactModel, const SIZED: bool>(c: &ChunkIn<'_>, lo: usize, k: usize) -> Particle {
        Particle {
            i: lo + k,
            x: c.pos[k],
            v: c.half[k],
            w: if M::SPINS { c.half_spin[k] } else { [0.0; 3] },
            k,
            size: if SIZED { c.sizes[k] } else { Size::UNUSED },
        }
    }
}

/// One particle's running sums over its contacts.
#[derive(Clone, Copy)]
pub(super) struct Loads {
    pub force: V3,
    pub torque: V3,
    /// Deepest overlap so far, m.
    pub worst: f64,
}

impl Loads {
    #[inline(always)]
    pub fn gravity(gravity_force: f64) -> Loads {
        Loads {
            force: [0.0, 0.0, gravity_force],
            torque: [0.0; 3],
            worst: 0.0,
        }
    }

    /// Adds contact `c` with normal `n`; `share` of its dissipation and elastic energy
    /// is this particle's (½ for a pair, which both partners count).
    #[inline(always)]
    fn add<M: ContactModel>(
        &mut self,
        s: &mut ChunkStats,
        c: ContactForce,
        n: V3,
        radius: f64,
        share: f64,
    ) {
        for d in 0..3 {
            self.force[d] += c.force[d];
        }
        if M::SPINS {
            // Torque about the centre: (−R n) × F_t = R F_t × n.
            let t = cross(c.tangential, n);
            for d in 0..3 {
                self.torque[d] += radius * t[d];
            }
        }
        if M::ROLLING {
            for d in 0..3 {
                self.torque[d] += c.rolling[d];
            }
        }
        s.dissipation += share * c.dissipation;
        s.elastic += share * c.elastic_energy;
    }

    #[inline(always)]
    fn touch(&mut self, overlap: f64) {
        if overlap > self.worst {
            self.worst = overlap;
        }
    }
}

/// Neighbour `j`'s entry of `v`.
#[inline(always)]
fn neighbor<T: Copy>(v: &[T], j: usize) -> T {
    // SAFETY: the list was built from arrays of length n (every array `PassIn` holds
    // has that length, asserted at the start of the pass; `sizes` too when it is read,
    // in a polydisperse layer), so every index it stores is < n. A checked read here costs a compare and a branch per list entry, the
    // loop's most frequent operation.
    unsafe { *v.get_unchecked(j) }
}

/// The contacts of particle `p` with its neighbours (row `p.i` of the list), summed
/// into `acc`. `history` is the row's history (empty without history).
#[inline(always)]
pub(super) fn pair_row<M: ContactModel, B: Side, const SIZED: bool>(
    inp: &PassIn<'_, M, B>,
    cin: &ChunkIn<'_>,
    p: &Particle,
    acc: &mut Loads,
    s: &mut ChunkStats,
    history: &mut [V3],
) {
    let (start, end) = (cin.starts[p.k] as usize, cin.starts[p.k + 1] as usize);
    // SAFETY: the offsets increase (checked when the list is built) and end at the
    // entry count (asserted at the start of the pass), so start ≤ end ≤ len. Checked,
    // this slice costs four instructions per particle, a percent of the pass.
    let row = unsafe { inp.neighbors.get_unchecked(start..end) };
    // Rows without periodic images skip adding the zero shift (x + 0.0 is x for every x
    // but −0.0, which no difference of positions is unless a position is −0.0, which the
    // engine never produces). The test is taken out of the loop by hand, one copy of the
    // loop per answer: the compiler does not always do it, and inside the loop it costs
    // a tenth of an entry's instructions.
    if B::PERIODIC && cin.crosses[p.k] {
        row_contacts::<M, B, true, SIZED>(inp, p, row, acc, s, history);
    } else {
        row_contacts::<M, B, false, SIZED>(inp, p, row, acc, s, history);
    }
}

/// The entries of one row, with (`CROSSES`) or without periodic images among them,
/// added to `acc`.
#[inline(always)]
fn row_contacts<M: ContactModel, B: Side, const CROSSES: bool, const SIZED: bool>(
    inp: &PassIn<'_, M, B>,
    p: &Particle,
    row: &[u32],
    acc: &mut Loads,
    s: &mut ChunkStats,
    history: &mut [V3],
) {
    if M::HISTORY {
        for (&entry, h) in row.iter().zip(history.iter_mut()) {
            pair::<M, B, CROSSES, SIZED>(inp, p, entry, acc, s, h);
        }
    } else {
        // A scratch vector for models without history, which never read it.
        let mut scratch = [0.0; 3];
        for &entry in row {
            pair::<M, B, CROSSES, SIZED>(inp, p, entry, acc, s, &mut scratch);
        }
    }
}

/// One neighbour-list entry of particle `p`.
#[inline(always)]
fn pair<M: ContactModel, B: Side, const CROSSES: bool, const SIZED: bool>(
    inp: &PassIn<'_, M, B>,
    p: &Particle,
    entry: u32,
    acc: &mut Loads,
    s: &mut ChunkStats,
    history: &mut V3,
) {
    let j = (entry & INDEX_MASK) as usize;
    let [xi, yi, zi] = p.x;
    let [xj, yj, zj] = neighbor(inp.pos, j);
    let (mut dx, mut dy) = (xi - xj, yi - yj);
    if CROSSES {
        // Image codes are < 9 (checked at build); the table has 9 rows.
        let shift = inp.shifts[(entry >> IMAGE_SHIFT) as usize];
        dx += shift[0];
        dy += shift[1];
    }
    let dz = zi - zj;
    let d2 = dx * dx + dy * dy + dz * dz;
    // The pair's contact distance R_i + R_j (σ when monodisperse).
    let (sigma, sigma2, rj) = if SIZED {
        let rj = neighbor(inp.sizes, j).r;
        let sum = p.size.r + rj;
        (sum, sum * sum, rj)
    } else {
        (inp.diameter, inp.diameter2, inp.radius)
    };
    if d2 >= sigma2 {
        if M::HISTORY {
            // The pair is apart: its spring, if any, is gone.
            *history = [0.0; 3];
        }
        return;
    }
    let d = d2.sqrt();
    let inv = 1.0 / d;
    let normal = [dx * inv, dy * inv, dz * inv];
    let r = if SIZED { p.size.r } else { inp.radius };
    let wi = p.w;
    let spin_sum = if M::SPINS && SIZED {
        let wj = inp.half_spin[j];
        [
            r * wi[0] + rj * wj[0],
            r * wi[1] + rj * wj[1],
            r * wi[2] + rj * wj[2],
        ]
    } else if M::SPINS {
        let wj = inp.half_spin[j];
        [
            r * (wi[0] + wj[0]),
            r * (wi[1] + wj[1]),
            r * (wi[2] + wj[2]),
        ]
    } else {
        [0.0; 3]
    };
    let vi = p.v;
    let g = ContactGeometry {
        overlap: sigma - d,
        normal,
        relative_velocity: {
            let vj = inp.half[j];
            [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]]
        },
        spin_sum,
        spin_difference: if M::ROLLING {
            let wj = inp.half_spin[j];
            [wi[0] - wj[0], wi[1] - wj[1], wi[2] - wj[2]]
        } else {
            [0.0; 3]
        },
    };
    acc.touch(g.overlap);
    s.pair_visits += 1;
    let c = if SIZED {
        let sj = neighbor(inp.sizes, j);
        let law = M::sized(
            &inp.pair,
            PairSize::pair(p.size.rel, p.size.mass, sj.rel, sj.mass),
        );
        M::force(&law, &g, history)
    } else {
        M::force(&inp.pair, &g, history)
    };
    acc.add::<M>(s, c, normal, r, 0.5);
}

/// The spin's contribution R ω at the contact point of a wall.
#[inline(always)]
fn spin_self<M: ContactModel>(r: f64, w: V3) -> V3 {
    if M::SPINS {
        [r * w[0], r * w[1], r * w[2]]
    } else {
        [0.0; 3]
    }
}

/// The contacts of particle `p` with the two plates, which move with the drive and have
/// infinite mass. `walls` holds the particle's wall histories; `touching` records which
/// walls it touches.
#[inline(always)]
pub(super) fn plates<M: ContactModel, B, const SIZED: bool>(
    inp: &PassIn<'_, M, B>,
    p: &Particle,
    acc: &mut Loads,
    s: &mut ChunkStats,
    walls: &mut [V3; 3],
    touching: &mut [bool; 3],
) {
    let r = if SIZED { p.size.r } else { inp.radius };
    let zi = p.x[2];
    let below = r - (zi - inp.plate_z);
    let above = r - (inp.plate_z + inp.gap - zi);
    if below > 0.0 || above > 0.0 {
        let spin = spin_self::<M>(r, p.w);
        let vi = p.v;
        let rel = [vi[0], vi[1], vi[2] - inp.plate_v];
        for (overlap, nz, w) in [(below, 1.0, Wall::Bottom), (above, -1.0, Wall::Top)] {
            if overlap > 0.0 {
                touching[w as usize] = true;
                let normal = [0.0, 0.0, nz];
                let g = ContactGeometry {
                    overlap,
                    normal,
                    relative_velocity: rel,
                    spin_sum: spin,
                    spin_difference: p.w,
                };
                let history = &mut walls[w as usize];
                let c = if SIZED {
                    let law = M::sized(&inp.plates, PairSize::wall(p.size.rel, p.size.mass));
                    M::force(&law, &g, history)
                } else {
                    M::force(&inp.plates, &g, history)
                };
                s.power_in += c.force[2] * inp.plate_v;
                s.wall_contacts += 1;
                acc.touch(overlap);
                acc.add::<M>(s, c, normal, r, 1.0);
            }
        }
    }
}

/// The contact of particle `p` with the container's side wall, if it has one.
#[inline(always)]
pub(super) fn side<M: ContactModel, B: Side, const SIZED: bool>(
    inp: &PassIn<'_, M, B>,
    p: &Particle,
    acc: &mut Loads,
    s: &mut ChunkStats,
    walls: &mut [V3; 3],
    touching: &mut [bool; 3],
) {
    let r = if SIZED { p.size.r } else { inp.radius };
    if B::WALL
        && let Some((overlap, n2)) = inp.side.wall_contact(p.x[0], p.x[1], r)
    {
        let normal = [n2[0], n2[1], 0.0];
        let g = ContactGeometry {
            overlap,
            normal,
            relative_velocity: p.v,
            spin_sum: spin_self::<M>(r, p.w),
            spin_difference: p.w,
        };
        s.wall_contacts += 1;
        acc.touch(overlap);
        touching[Wall::Side as usize] = true;
        let history = &mut walls[Wall::Side as usize];
        let c = if SIZED {
            let law = M::sized(&inp.wall, PairSize::wall(p.size.rel, p.size.mass));
            M::force(&law, &g, history)
        } else {
            M::force(&inp.wall, &g, history)
        };
        acc.add::<M>(s, c, normal, r, 1.0);
    }
}

/// Completes this step for particle `p` (v_{n+1}, ω_{n+1}, stored by an `OBSERVED` pass
/// with the loads) and predicts the next point (x_{n+2}, v_{n+3/2}, ω_{n+3/2}) into
/// slot `k` of the chunk. With `PRIME`, the evaluation velocities are the full-step
/// ones. Returns x_{n+2}.
#[inline(always)]
pub(super) fn integrate<
    M: ContactModel,
    B,
    const PRIME: bool,
    const OBSERVED: bool,
    const SIZED: bool,
>(
    inp: &PassIn<'_, M, B>,
    p: &Particle,
    acc: &Loads,
    out: &mut ChunkOut<'_>,
    k: usize,
) -> V3 {
    let (h, dt) = (0.5 * inp.dt, inp.dt);
    let (inv_mass, inv_inertia) = if SIZED {
        (p.size.inv_mass, p.size.inv_inertia)
    } else {
        (inp.inv_mass, inp.inv_inertia)
    };
    let mut xn = [0.0; 3];
    let mut vn = [0.0; 3];
    for d in 0..3 {
        let a = acc.force[d] * inv_mass;
        let v = if PRIME { p.v[d] } else { p.v[d] + h * a };
        let (x, vh) = super::kick_drift(p.x[d], v, a, h, dt);
        xn[d] = x;
        vn[d] = vh;
        if OBSERVED {
            out.vel[d][k] = v;
            out.force[d][k] = acc.force[d];
        }
    }
    out.pos[k] = xn;
    out.half[k] = vn;
    if M::SPINS {
        let mut wn = [0.0; 3];
        for d in 0..3 {
            let alpha = acc.torque[d] * inv_inertia;
            let w = if PRIME { p.w[d] } else { p.w[d] + h * alpha };
            if OBSERVED {
                out.spin[d][k] = w;
                out.torque[d][k] = acc.torque[d];
            }
            wn[d] = w + h * alpha;
        }
        out.half_spin[k] = wn;
    }
    xn
}

/// The squared in-plane displacement of x_{n+2} since the list was built (for the skin
/// test), and one cheap health test of particle `p`: the first fault of the chunk goes
/// into `s`. NaNs fail every comparison.
#[inline(always)]
pub(super) fn health<M: ContactModel, B: Side>(
    inp: &PassIn<'_, M, B>,
    cin: &ChunkIn<'_>,
    p: &Particle,
    acc: &Loads,
    xn: V3,
    s: &mut ChunkStats,
) {
    let [xi, yi, zi] = p.x;
    let (ddx, ddy) = (xn[0] - cin.reference_x[p.k], xn[1] - cin.reference_y[p.k]);
    let disp2 = ddx * ddx + ddy * ddy;
    // Plain comparisons instead of f64::max (whose NaN handling costs instructions):
    // a NaN disp2 is ignored here and caught by the test below.
    if disp2 > s.max_disp2 {
        s.max_disp2 = disp2;
    }
    let (f, worst, plate_z, gap) = (acc.force, acc.worst, inp.plate_z, inp.gap);
    let healthy = zi > plate_z
        && zi < plate_z + gap
        && worst <= inp.max_overlap
        && (disp2 + xn[2] + f[0] + f[1] + f[2]).is_finite()
        && (!B::WALL || inp.side.contains(xi, yi));
    if !healthy && s.fault.is_none() {
        let fault = if !(xn.iter().chain(f.iter()).all(|v| v.is_finite())) {
            Fault::NotFinite
        } else if zi <= plate_z {
            Fault::BelowPlate(zi - plate_z)
        } else if zi >= plate_z + gap {
            Fault::AbovePlate(zi - plate_z - gap)
        } else if worst > inp.max_overlap {
            Fault::Overlap(worst)
        } else {
            Fault::OutsideWall((xi * xi + yi * yi).sqrt())
        };
        s.fault = Some((p.i, fault));
    }
}

/// One chunk of a pass: every stage for each of its particles, in index order.
#[inline(always)]
pub(super) fn chunk<
    M: ContactModel,
    B: Side,
    const PRIME: bool,
    const OBSERVED: bool,
    const SIZED: bool,
>(
    inp: PassIn<'_, M, B>,
    out: ChunkOut<'_>,
) -> ChunkStats {
    let mut s = ChunkStats::default();
    let (lo, m) = (out.lo, out.len());
    let mut out = out.exact::<M, OBSERVED>(m);
    let cin = ChunkIn::of::<M, B, SIZED>(&inp, lo, m);
    // Every view has the chunk's length (`ChunkIn::of` and `ChunkOut::exact` cut them
    // so); said once here, it lets the compiler drop the loop's bounds checks.
    assert!(
        cin.pos.len() == m
            && cin.half.len() == m
            && (!M::SPINS || cin.half_spin.len() == m)
            && cin.starts.len() == m + 1
            && cin.crosses.len() == m
            && cin.reference_x.len() == m
            && cin.reference_y.len() == m
            && (!SIZED || cin.sizes.len() == m)
    );
    let first_entry = cin.starts[0] as usize;
    for k in 0..m {
        let p = Particle::at::<M, SIZED>(&cin, lo, k);
        let mut acc = Loads::gravity(if SIZED {
            p.size.gravity_force
        } else {
            inp.gravity_force
        });
        let row_history: &mut [V3] = if M::HISTORY {
            let (start, end) = (cin.starts[k] as usize, cin.starts[k + 1] as usize);
            &mut out.pair_history[start - first_entry..end - first_entry]
        } else {
            &mut []
        };
        pair_row::<M, B, SIZED>(&inp, &cin, &p, &mut acc, &mut s, row_history);
        // The particle's wall histories, each kept only while it touches its wall
        // (updated in place; a scratch value without history).
        let mut scratch = [[0.0; 3]; 3];
        let walls = if M::HISTORY {
            &mut out.wall_history[k]
        } else {
            &mut scratch
        };
        let mut touching = [false; 3];
        plates::<M, B, SIZED>(&inp, &p, &mut acc, &mut s, walls, &mut touching);
        side::<M, B, SIZED>(&inp, &p, &mut acc, &mut s, walls, &mut touching);
        if M::HISTORY {
            for w in Wall::ALL {
                if !touching[w as usize] {
                    walls[w as usize] = [0.0; 3];
                }
            }
        }
        if acc.worst > s.max_overlap {
            s.max_overlap = acc.worst;
        }
        let xn = integrate::<M, B, PRIME, OBSERVED, SIZED>(&inp, &p, &acc, &mut out, k);
        health(&inp, &cin, &p, &acc, xn, &mut s);
    }
    s
}
