//! A measurement prototype of issue 18's redesigned step (directions 1 and 2 of
//! BENCHMARKS.md, "Engine redesign"), built beside the engine to learn what the
//! redesign would buy before any of it goes in. What every variant shares:
//!
//! - structure-of-arrays state (x, y, z, half-step velocities and spins, one array
//!   each), double-buffered like the engine's;
//! - clusters of 4 particles: the plane is cut into strips about 2 σ wide, each strip's
//!   particles are sorted along y and cut into fours (the last one padded with dummies
//!   far away), so a cluster covers about 2 σ × 2 σ;
//! - a full cluster-pair list (each pair of clusters listed at both ends), built from
//!   the clusters' in-plane bounding boxes with the engine's cutoff σ + skin and
//!   rebuilt, with a re-sort, when some particle has moved half the skin; the row
//!   variants derive per-particle rows (the engine's full list) from it;
//! - the per-particle path, 4 particles at a time with AVX2: the plate test (a scalar
//!   contact for a lane that touches), the velocity-Verlet update, the displacement
//!   since the list was built and the health test (direction 1);
//! - the usual scalar contact (the engine's own kernel) for the few pairs found
//!   touching.
//!
//! The pair paths ([`Path`]): 4 × 4 cluster pairs with AVX2 (direction 2, in the style
//! of GROMACS's CPU kernels); per-particle rows one entry at a time; rows 8 entries at a
//! time with AVX-512 gathers; rows 4 entries at a time from a second, packed copy of the
//! positions (4 loads and a transpose); the same without a branch per hit (the hits
//! appended to a buffer by branch-free stores, the contacts evaluated from it); a half
//! list (each pair once, the reactions added serially in task order, then the
//! per-particle path in a second parallel pass).
//!
//! Only the reference scene's law (linear spring-dashpot, Coulomb-viscous friction, no
//! clamp) in a periodic box; no checkpoints. It keeps the engine's statistics (contacts,
//! largest overlap, power in, dissipation, elastic energy) and its order of force sums
//! (pairs in increasing memory index, then the bottom and top plates), but not its
//! memory order, so its trajectory agrees with the engine's to round-off only (the run
//! prints by how much, 20 steps on).
//!
//! `redesign N WARM STEPS ROUNDS`: the engine runs WARM steps of the reference scene
//! (friction on, Γ = 1.85, from a random start); from its state the engine and each
//! variant run 20 steps and their states are compared; then each runs STEPS steps, in
//! turn, ROUNDS times, and the ns per particle-step of each round are printed.
//! `MODE=engine|clusters|rows|rows512|packed|half|flat` times only that one (for callgrind, which
//! has no AVX-512: there the rows512 variant is left out); `THREADS` sets the thread
//! count (default 1); `SKIN` the neighbor skin in diameters (default the scene's 0.2);
//! `PROBE=no-pairs` is a timing probe, not physics: the variants
//! skip the pair path altogether (an ideal gas between the plates), which times the rest
//! of their step.

#[cfg(target_arch = "x86_64")]
mod reference;

#[cfg(target_arch = "x86_64")]
mod prototype {
    use simulate::boundary::{PeriodicBox, Side};
    use simulate::contact::{
        Coefficients, ContactForce, CoulombViscous, Geometry, Unclamped, contact, cross,
    };
    use simulate::engine::{Drive, Loads, Start, State, build};
    use simulate::init::initial_state;
    use simulate::scene::{Boundary, Scene};

    use std::arch::x86_64::*;

    /// Particles per cluster, the SIMD width of AVX2 on f64.
    const L: usize = 4;
    /// Clusters per parallel task (64 particles, as the engine's chunks).
    const TASK: usize = 16;
    /// Image code of the zero shift.
    const NO_SHIFT: u32 = 4;
    const NONE: u32 = u32::MAX;

    /// The pair path of a prototype.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum Path {
        /// 4 × 4 cluster pairs screened with AVX2 (directions 1 and 2).
        Clusters,
        /// Per-particle rows screened one entry at a time (direction 1 alone).
        Rows,
        /// Per-particle rows screened 8 entries at a time with AVX-512 gathers.
        Rows512,
        /// Per-particle rows screened 4 entries at a time with AVX2, from the positions
        /// kept a second time as 32-byte groups (4 loads and a transpose, no gather).
        Packed,
        /// A half list (each pair once, j > i, Newton's third law): the pass screens and
        /// evaluates each contact once, each task keeps the partners' reactions, which are
        /// added serially in task order (so the sums do not depend on the thread count),
        /// then the per-particle path runs over the sums.
        Half,
        /// The packed rows, screened without a branch per hit: each block's touching
        /// partners are appended to a task buffer with branch-free stores, and the
        /// contacts run afterwards in one loop over it.
        Flat,
    }

    impl Path {
        fn name(self) -> &'static str {
            match self {
                Path::Clusters => "clusters",
                Path::Rows => "rows",
                Path::Rows512 => "rows512",
                Path::Packed => "packed",
                Path::Half => "half",
                Path::Flat => "flat",
            }
        }
    }

    #[derive(Debug, Clone, Copy, Default)]
    struct Stats {
        max_disp2: f64,
        pair_visits: u64,
        wall_contacts: u64,
        max_overlap: f64,
        power_in: f64,
        dissipation: f64,
        elastic: f64,
        fault: Option<usize>,
    }

    /// Per-slot arrays of one state buffer.
    #[derive(Clone, Default)]
    struct Buf {
        x: Vec<f64>,
        y: Vec<f64>,
        z: Vec<f64>,
        vx: Vec<f64>,
        vy: Vec<f64>,
        vz: Vec<f64>,
        wx: Vec<f64>,
        wy: Vec<f64>,
        wz: Vec<f64>,
        /// Positions again, one 32-byte group per slot (x, y, z, 0), for [`Path::Packed`]
        /// and [`Path::Flat`].
        p: Vec<P4>,
    }

    /// One slot's position, padded to a 32-byte aligned group.
    #[derive(Clone, Copy, Default)]
    #[repr(C, align(32))]
    struct P4([f64; 4]);

    impl Buf {
        fn zeros(s: usize) -> Buf {
            let z = || vec![0.0; s];
            Buf {
                x: z(),
                y: z(),
                z: z(),
                vx: z(),
                vy: z(),
                vz: z(),
                wx: z(),
                wy: z(),
                wz: z(),
                p: vec![P4::default(); s],
            }
        }
        fn arrays(&self) -> [&Vec<f64>; 9] {
            [
                &self.x, &self.y, &self.z, &self.vx, &self.vy, &self.vz, &self.wx, &self.wy,
                &self.wz,
            ]
        }
        fn arrays_mut(&mut self) -> [&mut Vec<f64>; 9] {
            [
                &mut self.x,
                &mut self.y,
                &mut self.z,
                &mut self.vx,
                &mut self.vy,
                &mut self.vz,
                &mut self.wx,
                &mut self.wy,
                &mut self.wz,
            ]
        }
    }

    struct Proto {
        n: usize,
        /// Particle id of each slot (NONE for a dummy).
        ids: Vec<u32>,
        buf: [Buf; 2],
        cur: usize,
        /// Full-step velocities of the last observed pass, per slot.
        obs_v: [Vec<f64>; 3],
        obs_x: [Vec<f64>; 3],
        /// The state of the last observed pass, id order.
        last: State,
        rx: Vec<f64>,
        ry: Vec<f64>,
        /// Cluster-pair list: offsets per i-cluster, entries j-cluster | image code << 24.
        starts: Vec<u32>,
        entries: Vec<u32>,
        /// Which pair path the passes take; the row paths walk per-particle rows (offsets
        /// per slot, entries j slot | image code << 28, increasing j; padded with a dummy's
        /// slot to a multiple of 8 for `Rows512`, of 4 for `Packed` and of [`FLAT_PAD`]
        /// for `Flat`).
        path: Path,
        /// See [`Ctx::no_pairs`] (environment variable `PROBE=no-pairs`).
        no_pairs: bool,
        /// The half list's force and torque sums and largest overlaps, per slot, and each
        /// task's reactions ([`Path::Half`]).
        acc: [Vec<f64>; 7],
        reactions: Vec<Vec<Reaction>>,
        /// Whether a slot's row holds a periodic image (the SIMD row paths screen those in
        /// scalar).
        crosses: Vec<bool>,
        row_starts: Vec<u32>,
        row_entries: Vec<u32>,
        shifts: [[f64; 2]; 9],
        side: PeriodicBox,
        sigma: f64,
        skin: f64,
        mass: f64,
        inertia: f64,
        gap: f64,
        dt: f64,
        max_overlap: f64,
        pair: Coefficients,
        plates: Coefficients,
        drive: Drive,
        step: u64,
        builds: u64,
    }

    /// Raw output pointers of one pass (each task writes the slots of its own clusters).
    #[derive(Clone, Copy)]
    struct Out {
        next: [*mut f64; 9],
        packed: *mut P4,
        obs: [*mut f64; 6],
    }
    // SAFETY: tasks write disjoint slot ranges of arrays that outlive the pass and are not
    // otherwise accessed during it.
    unsafe impl Sync for Out {}
    unsafe impl Send for Out {}

    impl Proto {
        /// From the engine's state at step `step` (id order) and its loads: predicts the
        /// next evaluation point as the engine does on resume, then clusters.
        fn new(
            scene: &Scene,
            state: &State,
            loads: &Loads,
            step: u64,
            gamma: f64,
            path: Path,
        ) -> Proto {
            let Boundary::Periodic { lx, ly } = scene.boundary else {
                panic!("the prototype handles a periodic box only")
            };
            assert!(!scene.no_attraction && scene.has_spins() && !scene.has_history());
            let n = state.len();
            let side = PeriodicBox::new(lx, ly);
            let mut p = Proto {
                n,
                ids: (0..n as u32).collect(),
                buf: [Buf::zeros(n), Buf::zeros(n)],
                cur: 0,
                obs_v: Default::default(),
                obs_x: Default::default(),
                last: State::default(),
                rx: Vec::new(),
                ry: Vec::new(),
                starts: Vec::new(),
                entries: Vec::new(),
                path,
                no_pairs: std::env::var("PROBE").is_ok_and(|v| v == "no-pairs"),
                crosses: Vec::new(),
                acc: Default::default(),
                reactions: Vec::new(),
                row_starts: Vec::new(),
                row_entries: Vec::new(),
                shifts: side.shift_table(),
                side,
                sigma: scene.diameter,
                skin: scene.skin,
                mass: scene.mass,
                inertia: scene.inertia,
                gap: scene.gap,
                dt: scene.dt,
                max_overlap: scene.max_overlap,
                pair: Coefficients::from(&scene.pair),
                plates: Coefficients::from(&scene.plates),
                drive: Drive::new(scene, gamma),
                step,
                builds: 0,
            };
            let (h, dt) = (0.5 * p.dt, p.dt);
            let (inv_m, inv_i) = (1.0 / p.mass, 1.0 / p.inertia);
            let b = &mut p.buf[0];
            for i in 0..n {
                let (x, v, f) = (
                    [state.x[i], state.y[i], state.z[i]],
                    [state.vx[i], state.vy[i], state.vz[i]],
                    [loads.fx[i], loads.fy[i], loads.fz[i]],
                );
                let mut xn = [0.0; 3];
                let mut vh = [0.0; 3];
                for d in 0..3 {
                    let a = f[d] * inv_m;
                    vh[d] = v[d] + h * a;
                    xn[d] = x[d] + dt * vh[d];
                }
                (b.x[i], b.y[i], b.z[i]) = (xn[0], xn[1], xn[2]);
                (b.vx[i], b.vy[i], b.vz[i]) = (vh[0], vh[1], vh[2]);
                b.wx[i] = state.wx[i] + h * (loads.tx[i] * inv_i);
                b.wy[i] = state.wy[i] + h * (loads.ty[i] * inv_i);
                b.wz[i] = state.wz[i] + h * (loads.tz[i] * inv_i);
            }
            p.rebuild();
            p
        }

        /// Wraps, re-sorts into clusters and builds the cluster-pair list from the current
        /// buffer.
        fn rebuild(&mut self) {
            self.builds += 1;
            let (lx, sigma) = (self.side.lx, self.sigma);
            let cut = sigma + self.skin;
            let b = &self.buf[self.cur];
            // Real particles: (slot, wrapped x, wrapped y).
            let mut real: Vec<(usize, f64, f64)> = (0..self.ids.len())
                .filter(|&s| self.ids[s] != NONE)
                .map(|s| {
                    let (x, y) = self.side.wrap(b.x[s], b.y[s]);
                    (s, x, y)
                })
                .collect();
            let strips = ((lx / (2.0 * sigma)).floor() as usize).max(3);
            let strip_w = lx / strips as f64;
            let strip_of = |x: f64| ((x / strip_w) as usize).min(strips - 1);
            real.sort_by(|a, b| {
                strip_of(a.1)
                    .cmp(&strip_of(b.1))
                    .then(a.2.total_cmp(&b.2))
                    .then(self.ids[a.0].cmp(&self.ids[b.0]))
            });
            // Clusters: per strip, fours along y.
            let mut slot_src: Vec<Option<usize>> = Vec::new();
            let mut strip_clusters: Vec<(usize, usize)> = Vec::with_capacity(strips);
            let mut k = 0;
            for s in 0..strips {
                let first = slot_src.len() / L;
                while k < real.len() && strip_of(real[k].1) == s {
                    slot_src.push(Some(k));
                    k += 1;
                }
                while !slot_src.len().is_multiple_of(L) {
                    slot_src.push(None);
                }
                strip_clusters.push((first, slot_src.len() / L));
            }
            // One cluster of dummies at the end, so that there is always one to pad rows
            // with, and an even cluster count (8-slot groups).
            slot_src.extend([None; L]);
            if !(slot_src.len() / L).is_multiple_of(2) {
                slot_src.extend([None; L]);
            }
            let far = slot_src.len() - 1;
            let slots = slot_src.len();
            let nc = slots / L;
            let (plate_z, _, _) = self.drive.at(self.step as f64 * self.dt);
            let mut nb = Buf::zeros(slots);
            let mut ids = vec![NONE; slots];
            {
                let src = b.arrays();
                let dst = nb.arrays_mut();
                for (slot, s) in slot_src.iter().enumerate() {
                    match *s {
                        Some(k) => {
                            let (from, x, y) = real[k];
                            ids[slot] = self.ids[from];
                            for a in 0..9 {
                                dst[a][slot] = src[a][from];
                            }
                            dst[0][slot] = x;
                            dst[1][slot] = y;
                        }
                        None => {
                            // A dummy: far from everything in the plane, and from every
                            // other dummy; mid-gap, at rest.
                            dst[0][slot] = 1e10 + 10.0 * slot as f64;
                            dst[1][slot] = 0.0;
                            dst[2][slot] = plate_z + 0.5 * self.gap;
                        }
                    }
                }
            }
            // Bounding boxes over the real members.
            let mut bbox = vec![
                [
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY
                ];
                nc
            ];
            for (slot, id) in ids.iter().enumerate() {
                if *id != NONE {
                    let c = &mut bbox[slot / L];
                    let (x, y) = (nb.x[slot], nb.y[slot]);
                    c[0] = c[0].min(x);
                    c[1] = c[1].max(x);
                    c[2] = c[2].min(y);
                    c[3] = c[3].max(y);
                }
            }
            let mut starts = Vec::with_capacity(nc + 1);
            let mut entries = Vec::new();
            let mut row: Vec<u32> = Vec::new();
            let mut strip_of_cluster = vec![0usize; nc];
            for (s, &(a, z)) in strip_clusters.iter().enumerate() {
                for c in strip_of_cluster.iter_mut().take(z).skip(a) {
                    *c = s;
                }
            }
            starts.push(0u32);
            for ci in 0..nc {
                row.clear();
                let bi = bbox[ci];
                if bi[0].is_finite() {
                    let s = strip_of_cluster[ci] as isize;
                    for ds in -1..=1isize {
                        let t = s + ds;
                        // Shift so that (xi − xj) + sx is the separation from j's image.
                        let (t, sx) = if t < 0 {
                            (t + strips as isize, 2)
                        } else if t >= strips as isize {
                            (t - strips as isize, 0)
                        } else {
                            (t, 1)
                        };
                        let (a, z) = strip_clusters[t as usize];
                        for sy in 0..3u32 {
                            let [shift_x, shift_y] = self.shifts[(sx + 3 * sy) as usize];
                            // j's image spans y − shift_y; the clusters of a strip are in
                            // increasing y, so the candidates are a contiguous run.
                            let lo =
                                a + bbox[a..z].partition_point(|c| c[3] - shift_y < bi[2] - cut);
                            for cj in lo..z {
                                let bj = bbox[cj];
                                if !bj[0].is_finite() {
                                    continue;
                                }
                                if bj[2] - shift_y > bi[3] + cut {
                                    break;
                                }
                                let gx = (bj[0] - shift_x - bi[1])
                                    .max(bi[0] - (bj[1] - shift_x))
                                    .max(0.0);
                                let gy = (bj[2] - shift_y - bi[3])
                                    .max(bi[2] - (bj[3] - shift_y))
                                    .max(0.0);
                                if gx * gx + gy * gy < cut * cut {
                                    row.push(cj as u32 | ((sx + 3 * sy) << 24));
                                }
                            }
                        }
                    }
                }
                row.sort_unstable();
                entries.extend_from_slice(&row);
                starts.push(entries.len() as u32);
            }
            assert!(nc < 1 << 24 && slots < 1 << 28);
            if self.path != Path::Clusters {
                // Per-particle rows from the cluster pairs: the pairs within the cutoff.
                self.row_starts.clear();
                self.row_entries.clear();
                self.crosses = vec![false; slots];
                self.row_starts.push(0);
                let mut r: Vec<u32> = Vec::new();
                for i in 0..slots {
                    r.clear();
                    if ids[i] != NONE {
                        let ci = i / L;
                        for &e in &entries[starts[ci] as usize..starts[ci + 1] as usize] {
                            let (cj, code) = ((e & 0xff_ffff) as usize, e >> 24);
                            let sh = self.shifts[code as usize];
                            for j in cj * L..cj * L + L {
                                if ids[j] == NONE
                                    || (j == i && code == NO_SHIFT)
                                    || (self.path == Path::Half && j <= i)
                                {
                                    continue;
                                }
                                let dx = nb.x[i] - nb.x[j] + sh[0];
                                let dy = nb.y[i] - nb.y[j] + sh[1];
                                if dx * dx + dy * dy < cut * cut {
                                    r.push(j as u32 | (code << 28));
                                }
                            }
                        }
                    }
                    r.sort_unstable_by_key(|e| e & 0x0fff_ffff);
                    self.crosses[i] = r.iter().any(|e| e >> 28 != NO_SHIFT);
                    let pad = match self.path {
                        Path::Rows512 => 8,
                        Path::Packed => 4,
                        Path::Flat => FLAT_PAD,
                        _ => 1,
                    };
                    if pad > 1 {
                        while !r.len().is_multiple_of(pad) {
                            r.push(far as u32 | (NO_SHIFT << 28));
                        }
                    }
                    self.row_entries.extend_from_slice(&r);
                    self.row_starts.push(self.row_entries.len() as u32);
                }
            }
            for slot in 0..slots {
                nb.p[slot] = P4([nb.x[slot], nb.y[slot], nb.z[slot], 0.0]);
            }
            self.rx = nb.x.clone();
            self.ry = nb.y.clone();
            self.ids = ids;
            self.buf = [nb.clone(), nb];
            self.cur = 0;
            self.starts = starts;
            self.entries = entries;
            for v in &mut self.acc {
                *v = vec![0.0; slots];
            }
            self.reactions = vec![Vec::new(); nc.div_ceil(TASK)];
            for v in self.obs_v.iter_mut().chain(self.obs_x.iter_mut()) {
                *v = vec![0.0; slots];
            }
        }

        fn advance(&mut self, steps: u64) {
            for k in 0..steps {
                let observed = k + 1 == steps;
                let s = self.pass(observed);
                if let Some(slot) = s.fault {
                    panic!(
                        "prototype: particle {} unhealthy at step {}",
                        self.ids[slot],
                        self.step + 1
                    );
                }
                self.step += 1;
                if observed {
                    self.last = self.observed_state();
                }
                let half = 0.5 * self.skin;
                self.cur = 1 - self.cur;
                if s.max_disp2 > half * half {
                    self.rebuild();
                }
            }
        }

        fn pass(&mut self, observed: bool) -> Stats {
            use rayon::prelude::*;
            let cur = self.cur;
            let (a, b) = self.buf.split_at_mut(1);
            let (inb, outb) = if cur == 0 {
                (&a[0], &mut b[0])
            } else {
                (&b[0], &mut a[0])
            };
            let out = Out {
                next: outb.arrays_mut().map(|v| v.as_mut_ptr()),
                packed: outb.p.as_mut_ptr(),
                obs: [
                    self.obs_x[0].as_mut_ptr(),
                    self.obs_x[1].as_mut_ptr(),
                    self.obs_x[2].as_mut_ptr(),
                    self.obs_v[0].as_mut_ptr(),
                    self.obs_v[1].as_mut_ptr(),
                    self.obs_v[2].as_mut_ptr(),
                ],
            };
            let t = (self.step + 1) as f64 * self.dt;
            let (plate_z, plate_v, _) = self.drive.at(t);
            let ctx = Ctx {
                inb,
                ids: &self.ids,
                rx: &self.rx,
                ry: &self.ry,
                starts: &self.starts,
                entries: &self.entries,
                path: self.path,
                crosses: &self.crosses,
                row_starts: &self.row_starts,
                row_entries: &self.row_entries,
                shifts: self.shifts,
                sigma: self.sigma,
                mass: self.mass,
                inertia: self.inertia,
                gravity: self.drive.gravity,
                gap: self.gap,
                dt: self.dt,
                max_overlap: self.max_overlap,
                pair: self.pair,
                plates: self.plates,
                plate_z,
                plate_v,
                observed,
                no_pairs: self.no_pairs,
            };
            let nc = self.ids.len() / L;
            let ctx = &ctx;
            if self.path == Path::Half {
                return half_pass(ctx, out, &mut self.acc, &mut self.reactions, nc);
            }
            let chunks: Vec<Stats> = (0..nc.div_ceil(TASK))
                .into_par_iter()
                .map(move |t| {
                    let out = out;
                    let (c0, c1) = (t * TASK, ((t + 1) * TASK).min(nc));
                    // SAFETY: AVX2 was detected in `main` before any pass runs, AVX-512 before
                    // a prototype with that path was made.
                    unsafe { task(ctx, out, c0, c1) }
                })
                .collect();
            merge(&chunks)
        }

        /// The state the last pass observed, id order.
        fn observed_state(&self) -> State {
            let mut s = State {
                x: vec![0.0; self.n],
                y: vec![0.0; self.n],
                z: vec![0.0; self.n],
                vx: vec![0.0; self.n],
                vy: vec![0.0; self.n],
                vz: vec![0.0; self.n],
                ..State::default()
            };
            for (slot, &id) in self.ids.iter().enumerate() {
                if id != NONE {
                    let i = id as usize;
                    (s.x[i], s.y[i]) = self.side.wrap(self.obs_x[0][slot], self.obs_x[1][slot]);
                    s.z[i] = self.obs_x[2][slot];
                    s.vx[i] = self.obs_v[0][slot];
                    s.vy[i] = self.obs_v[1][slot];
                    s.vz[i] = self.obs_v[2][slot];
                }
            }
            s
        }
    }

    /// The step's statistics from the tasks', in task order.
    fn merge(chunks: &[Stats]) -> Stats {
        let mut s = Stats::default();
        for c in chunks {
            s.max_disp2 = s.max_disp2.max(c.max_disp2);
            s.pair_visits += c.pair_visits;
            s.wall_contacts += c.wall_contacts;
            s.max_overlap = s.max_overlap.max(c.max_overlap);
            s.power_in += c.power_in;
            s.dissipation += c.dissipation;
            s.elastic += c.elastic;
            if s.fault.is_none() {
                s.fault = c.fault;
            }
        }
        s
    }

    /// What a contact of the half list does to its second particle.
    #[derive(Clone, Copy)]
    struct Reaction {
        j: usize,
        force: [f64; 3],
        torque: [f64; 3],
        overlap: f64,
    }

    /// Raw pointers to the half list's per-slot sums (each task of the first phase writes
    /// its own slots).
    #[derive(Clone, Copy)]
    struct AccOut([*mut f64; 7]);
    // SAFETY: as for `Out`.
    unsafe impl Sync for AccOut {}
    unsafe impl Send for AccOut {}

    /// One pass over the half list: contacts (parallel), reactions (serial, task order),
    /// the per-particle path (parallel).
    fn half_pass(
        c: &Ctx,
        out: Out,
        acc: &mut [Vec<f64>; 7],
        reactions: &mut [Vec<Reaction>],
        nc: usize,
    ) -> Stats {
        use rayon::prelude::*;
        let slots = nc * L;
        assert!(acc.iter().all(|v| v.len() == slots) && reactions.len() == nc.div_ceil(TASK));
        let ptr = AccOut(std::array::from_fn(|k| acc[k].as_mut_ptr()));
        let first: Vec<Stats> = reactions
            .par_iter_mut()
            .enumerate()
            .map(move |(t, list)| {
                let ptr = ptr;
                let (c0, c1) = (t * TASK, ((t + 1) * TASK).min(nc));
                half_contacts(c, ptr, c0 * L, (c1 - c0) * L, list)
            })
            .collect();
        for list in reactions.iter() {
            for r in list {
                for d in 0..3 {
                    acc[d][r.j] += r.force[d];
                    acc[3 + d][r.j] += r.torque[d];
                }
                if r.overlap > acc[6][r.j] {
                    acc[6][r.j] = r.overlap;
                }
            }
        }
        let acc = &*acc;
        let second: Vec<Stats> = (0..nc.div_ceil(TASK))
            .into_par_iter()
            .map(move |t| {
                let out = out;
                let (c0, c1) = (t * TASK, ((t + 1) * TASK).min(nc));
                let (base, m) = (c0 * L, (c1 - c0) * L);
                let mut sums = Sums {
                    f: [[0.0; L * TASK]; 3],
                    t: [[0.0; L * TASK]; 3],
                    worst: [0.0; L * TASK],
                };
                for d in 0..3 {
                    sums.f[d][..m].copy_from_slice(&acc[d][base..base + m]);
                    sums.t[d][..m].copy_from_slice(&acc[3 + d][base..base + m]);
                }
                sums.worst[..m].copy_from_slice(&acc[6][base..base + m]);
                let mut s = Stats::default();
                // SAFETY: AVX2 was detected in `main`; `out` points at arrays of the slot
                // count.
                unsafe { per_particle_avx2(c, out, base, m, &mut sums, &mut s) }
            })
            .collect();
        let mut s = merge(&first);
        let t = merge(&second);
        s.max_disp2 = t.max_disp2;
        s.wall_contacts = t.wall_contacts;
        s.max_overlap = s.max_overlap.max(t.max_overlap);
        s.power_in = t.power_in;
        s.dissipation += t.dissipation;
        s.elastic += t.elastic;
        s.fault = t.fault;
        s
    }

    /// The first phase of a half-list pass for slots base..base + m: each contact once, its
    /// share for the slot summed here, its reaction kept in `list`.
    #[inline(never)]
    fn half_contacts(
        c: &Ctx,
        acc: AccOut,
        base: usize,
        m: usize,
        list: &mut Vec<Reaction>,
    ) -> Stats {
        let b = c.inb;
        let mut s = Stats::default();
        list.clear();
        let r = 0.5 * c.sigma;
        let gravity_force = -c.mass * c.gravity;
        let (rs, re) = (c.row_starts, c.row_entries);
        assert!(rs.len() == b.x.len() + 1 && rs[b.x.len()] as usize == re.len());
        for i in base..base + m {
            let mut f = [0.0, 0.0, gravity_force];
            let mut tq = [0.0; 3];
            let mut worst = 0.0f64;
            let hit = |j, sep| {
                let (k, normal, overlap) = pair_force(c, i, j, sep);
                let t = cross(k.tangential, normal);
                let t = [r * t[0], r * t[1], r * t[2]];
                for d in 0..3 {
                    f[d] += k.force[d];
                    tq[d] += t[d];
                }
                if overlap > worst {
                    worst = overlap;
                }
                s.pair_visits += 2;
                s.dissipation += k.dissipation;
                s.elastic += k.elastic_energy;
                // Seen from j every vector is negated: −F, and the same torque.
                list.push(Reaction {
                    j,
                    force: [-k.force[0], -k.force[1], -k.force[2]],
                    torque: t,
                    overlap,
                });
            };
            if !c.no_pairs {
                // SAFETY: i < the slot count; the rows are as built (lengths checked
                // above).
                unsafe { screen_row(c, i, hit) };
            }
            // SAFETY: `acc` points at arrays of the slot count, and i is one of them.
            unsafe {
                for d in 0..3 {
                    *acc.0[d].add(i) = f[d];
                    *acc.0[3 + d].add(i) = tq[d];
                }
                *acc.0[6].add(i) = worst;
            }
        }
        s
    }

    /// What a task reads.
    struct Ctx<'a> {
        inb: &'a Buf,
        ids: &'a [u32],
        rx: &'a [f64],
        ry: &'a [f64],
        starts: &'a [u32],
        entries: &'a [u32],
        path: Path,
        crosses: &'a [bool],
        row_starts: &'a [u32],
        row_entries: &'a [u32],
        shifts: [[f64; 2]; 9],
        sigma: f64,
        mass: f64,
        inertia: f64,
        gravity: f64,
        gap: f64,
        dt: f64,
        max_overlap: f64,
        pair: Coefficients,
        plates: Coefficients,
        plate_z: f64,
        plate_v: f64,
        observed: bool,
        /// A timing probe, not physics: no pair path at all (an ideal gas between the
        /// plates), to time the rest of the step.
        no_pairs: bool,
    }

    /// A task's force and torque sums, indexed by slot − the task's first slot.
    struct Sums {
        f: [[f64; L * TASK]; 3],
        t: [[f64; L * TASK]; 3],
        worst: [f64; L * TASK],
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn add(
        sums: &mut Sums,
        k: usize,
        c: &ContactForce,
        n: [f64; 3],
        r: f64,
        share: f64,
        s: &mut Stats,
    ) {
        for d in 0..3 {
            sums.f[d][k] += c.force[d];
        }
        let t = cross(c.tangential, n);
        for d in 0..3 {
            sums.t[d][k] += r * t[d];
        }
        s.dissipation += share * c.dissipation;
        s.elastic += share * c.elastic_energy;
    }

    /// The separation of slots i and j (j's image `code`), as the engine computes it.
    #[inline(always)]
    fn separation(c: &Ctx, i: usize, j: usize, code: u32) -> [f64; 4] {
        let b = c.inb;
        let (mut dx, mut dy) = (b.x[i] - b.x[j], b.y[i] - b.y[j]);
        if code != NO_SHIFT {
            let sh = c.shifts[code as usize];
            dx += sh[0];
            dy += sh[1];
        }
        let dz = b.z[i] - b.z[j];
        [dx, dy, dz, dx * dx + dy * dy + dz * dz]
    }

    /// The contacts of slot i with the partners a SIMD screen found touching: lane l of
    /// `hits` set means slot `j(l)`, seen through image `code`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn hit_contacts(
        c: &Ctx,
        i: usize,
        base: usize,
        mut hits: u32,
        code: u32,
        j: impl Fn(usize) -> usize,
        sums: &mut Sums,
        s: &mut Stats,
    ) {
        while hits != 0 {
            let j = j(hits.trailing_zeros() as usize);
            hits &= hits - 1;
            pair_contact(c, i, j, separation(c, i, j, code), i - base, sums, s);
        }
    }

    /// The pair contact of slots i and j at separation `sep` ([`separation`]), as the
    /// engine computes it.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn pair_contact(
        c: &Ctx,
        i: usize,
        j: usize,
        [dx, dy, dz, d2]: [f64; 4],
        k: usize,
        sums: &mut Sums,
        s: &mut Stats,
    ) {
        let (f, normal, overlap) = pair_force(c, i, j, [dx, dy, dz, d2]);
        let k = k % (L * TASK);
        if overlap > sums.worst[k] {
            sums.worst[k] = overlap;
        }
        s.pair_visits += 1;
        add(sums, k, &f, normal, 0.5 * c.sigma, 0.5, s);
    }

    /// The contact of slots i and j at separation `sep`, as the engine computes it: what
    /// it does to i, the unit normal and the overlap.
    #[inline(always)]
    fn pair_force(
        c: &Ctx,
        i: usize,
        j: usize,
        [dx, dy, dz, d2]: [f64; 4],
    ) -> (ContactForce, [f64; 3], f64) {
        let b = c.inb;
        let r = 0.5 * c.sigma;
        let d = d2.sqrt();
        let inv = 1.0 / d;
        let normal = [dx * inv, dy * inv, dz * inv];
        // SAFETY: i and j are slots of the arrays (callers pass listed pairs).
        let at = |v: &Vec<f64>, k: usize| unsafe { *v.get_unchecked(k) };
        let g = Geometry {
            overlap: c.sigma - d,
            normal,
            relative_velocity: [
                at(&b.vx, i) - at(&b.vx, j),
                at(&b.vy, i) - at(&b.vy, j),
                at(&b.vz, i) - at(&b.vz, j),
            ],
            spin_sum: [
                r * (at(&b.wx, i) + at(&b.wx, j)),
                r * (at(&b.wy, i) + at(&b.wy, j)),
                r * (at(&b.wz, i) + at(&b.wz, j)),
            ],
            spin_difference: [0.0; 3],
        };
        (
            contact::<Unclamped, CoulombViscous>(&c.pair, &g),
            normal,
            g.overlap,
        )
    }

    /// The plate contacts of slot i (bottom, then top), as the engine computes them.
    #[inline(never)]
    fn plate_contacts(c: &Ctx, i: usize, k: usize, sums: &mut Sums, s: &mut Stats) {
        let b = c.inb;
        let r = 0.5 * c.sigma;
        let zi = b.z[i];
        let below = r - (zi - c.plate_z);
        let above = r - (c.plate_z + c.gap - zi);
        let wi = [b.wx[i], b.wy[i], b.wz[i]];
        let spin_self = [r * wi[0], r * wi[1], r * wi[2]];
        let rel = [b.vx[i], b.vy[i], b.vz[i] - c.plate_v];
        for (overlap, nz) in [(below, 1.0), (above, -1.0)] {
            if overlap > 0.0 {
                let normal = [0.0, 0.0, nz];
                let g = Geometry {
                    overlap,
                    normal,
                    relative_velocity: rel,
                    spin_sum: spin_self,
                    spin_difference: wi,
                };
                let f = contact::<Unclamped, CoulombViscous>(&c.plates, &g);
                s.power_in += f.force[2] * c.plate_v;
                s.wall_contacts += 1;
                if overlap > sums.worst[k] {
                    sums.worst[k] = overlap;
                }
                add(sums, k, &f, normal, r, 1.0, s);
            }
        }
    }

    /// One task: clusters c0..c1, the pair path, then the per-particle path.
    ///
    /// # Safety
    /// AVX2 must be present, and AVX-512F for [`Path::Rows512`]; `out` must point at
    /// arrays of the slot count.
    unsafe fn task(c: &Ctx, out: Out, c0: usize, c1: usize) -> Stats {
        let mut s = Stats::default();
        let base = c0 * L;
        let m = (c1 - c0) * L;
        let gravity_force = -c.mass * c.gravity;
        let mut sums = Sums {
            f: [[0.0; L * TASK], [0.0; L * TASK], [gravity_force; L * TASK]],
            t: [[0.0; L * TASK]; 3],
            worst: [0.0; L * TASK],
        };
        // SAFETY: the features each path needs are present (this function's contract).
        unsafe {
            match c.path {
                _ if c.no_pairs => {}
                Path::Rows => rows(c, base, m, &mut sums, &mut s),
                Path::Clusters => clusters_avx2(c, c0, c1, &mut sums, &mut s),
                Path::Rows512 => rows_avx512(c, base, m, &mut sums, &mut s),
                Path::Packed => rows_packed_avx2::<false>(c, base, m, &mut sums, &mut s),
                Path::Half => unreachable!("the half list has its own pass"),
                Path::Flat => rows_packed_avx2::<true>(c, base, m, &mut sums, &mut s),
            }
            per_particle_avx2(c, out, base, m, &mut sums, &mut s)
        }
    }

    /// The pair path over per-particle rows, one entry at a time.
    #[inline(never)]
    fn rows(c: &Ctx, base: usize, m: usize, sums: &mut Sums, s: &mut Stats) {
        let (rs, re) = (c.row_starts, c.row_entries);
        let slots = c.inb.x.len();
        assert!(base + m <= slots && rs.len() == slots + 1 && rs[slots] as usize == re.len());
        for i in base..base + m {
            // SAFETY: i < the slot count, the rows as built (lengths checked above).
            unsafe { row_scalar(c, i, base, sums, s) };
        }
    }

    /// Slot i's row, one entry at a time.
    ///
    /// # Safety
    /// As for [`screen_row`].
    #[inline(always)]
    unsafe fn row_scalar(c: &Ctx, i: usize, base: usize, sums: &mut Sums, s: &mut Stats) {
        // SAFETY: this function's contract.
        unsafe { screen_row(c, i, |j, sep| pair_contact(c, i, j, sep, i - base, sums, s)) }
    }

    /// Screens slot i's row one entry at a time and calls `hit` with each partner found
    /// touching and the separation (as [`separation`] gives it).
    ///
    /// # Safety
    /// i < the slot count, and the rows are as built: offsets of length slots + 1,
    /// increasing up to the entry count, every j < the slot count, every code < 9.
    #[inline(always)]
    unsafe fn screen_row(c: &Ctx, i: usize, mut hit: impl FnMut(usize, [f64; 4])) {
        let b = c.inb;
        let (px, py, pz) = (b.x.as_ptr(), b.y.as_ptr(), b.z.as_ptr());
        let sigma2 = c.sigma * c.sigma;
        let (rs, re) = (c.row_starts, c.row_entries);
        // SAFETY: this function's contract.
        unsafe {
            let row =
                re.get_unchecked(*rs.get_unchecked(i) as usize..*rs.get_unchecked(i + 1) as usize);
            let (xi, yi, zi) = (*px.add(i), *py.add(i), *pz.add(i));
            for &e in row {
                let j = (e & 0x0fff_ffff) as usize;
                let code = e >> 28;
                let (mut dx, mut dy) = (xi - *px.add(j), yi - *py.add(j));
                if code != NO_SHIFT {
                    let sh = c.shifts.get_unchecked(code as usize);
                    dx += sh[0];
                    dy += sh[1];
                }
                let dz = zi - *pz.add(j);
                let d2 = dx * dx + dy * dy + dz * dz;
                if d2 < sigma2 {
                    hit(j, [dx, dy, dz, d2]);
                }
            }
        }
    }

    /// The pair path over per-particle rows (padded to fours, or to [`FLAT_PAD`] with
    /// `DEFER`), 4 entries at a time from the packed positions; a row with periodic
    /// images is screened entry by entry. With `DEFER` ([`Path::Flat`]) no branch is
    /// taken per hit: each block's touching partners are appended to a buffer by
    /// branch-free stores, and the contacts are evaluated from it, in the same order,
    /// whenever it could overflow and at the end.
    ///
    /// # Safety
    /// AVX2 must be present.
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    unsafe fn rows_packed_avx2<const DEFER: bool>(
        c: &Ctx,
        base: usize,
        m: usize,
        sums: &mut Sums,
        s: &mut Stats,
    ) {
        let b = c.inb;
        let (px, py, pz) = (b.x.as_ptr(), b.y.as_ptr(), b.z.as_ptr());
        let pk = b.p.as_ptr() as *const f64;
        let vsigma2 = _mm256_set1_pd(c.sigma * c.sigma);
        let (rs, re) = (c.row_starts, c.row_entries);
        assert!(rs.len() == b.x.len() + 1 && rs[b.x.len()] as usize == re.len());
        assert!(b.p.len() == b.x.len() && base + m <= b.x.len());
        let mut pending = [[0u32; 2]; PENDING];
        let mut n = 0;
        let flush = |pending: &[[u32; 2]], sums: &mut Sums, s: &mut Stats| {
            for &[i, j] in pending {
                let (i, j) = (i as usize, j as usize);
                pair_contact(c, i, j, separation(c, i, j, NO_SHIFT), i - base, sums, s);
            }
        };
        for i in base..base + m {
            if c.crosses[i] {
                flush(&pending[..n], sums, s);
                n = 0;
                // SAFETY: as for `rows`.
                unsafe { row_scalar(c, i, base, sums, s) };
                continue;
            }
            // SAFETY: as for `row_scalar`; rows are padded to multiples of 4 entries, and
            // with `DEFER` n + 4 <= PENDING before every block.
            unsafe {
                let (lo, hi) = (rs[i] as usize, rs[i + 1] as usize);
                let (xi, yi, zi) = (*px.add(i), *py.add(i), *pz.add(i));
                let vi = [_mm256_set1_pd(xi), _mm256_set1_pd(yi), _mm256_set1_pd(zi)];
                let mut k = lo;
                while k < hi {
                    if DEFER && n + 4 > PENDING {
                        flush(&pending[..n], sums, s);
                        n = 0;
                    }
                    let e = re.get_unchecked(k..k + 4);
                    let j = [0, 1, 2, 3].map(|l| e[l] & 0x0fff_ffff);
                    let hits = touching4(pk, j, vi, vsigma2);
                    if DEFER {
                        for (l, &j) in j.iter().enumerate() {
                            *pending.get_unchecked_mut(n) = [i as u32, j];
                            n += ((hits >> l) & 1) as usize;
                        }
                    } else {
                        hit_contacts(c, i, base, hits, NO_SHIFT, |l| j[l] as usize, sums, s);
                    }
                    k += 4;
                }
            }
        }
        flush(&pending[..n], sums, s);
    }

    /// Which of the four slots `j` (packed positions at `pk`) are closer than σ (whose
    /// square is `sigma2`) to the position `xi` (each coordinate in every lane): bit l for
    /// slot j[l].
    ///
    /// # Safety
    /// AVX2 must be present; every j < the slot count of the packed array.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn touching4(pk: *const f64, j: [u32; 4], xi: [__m256d; 3], sigma2: __m256d) -> u32 {
        // SAFETY: this function's contract; the packed groups are 32-byte aligned.
        let p = j.map(|j| unsafe { _mm256_load_pd(pk.add(4 * j as usize)) });
        // Transpose: (x, y, z, 0) of four slots into x, y and z of the four.
        let t0 = _mm256_unpacklo_pd(p[0], p[1]); // x0 x1 z0 z1
        let t1 = _mm256_unpackhi_pd(p[0], p[1]); // y0 y1 0 0
        let t2 = _mm256_unpacklo_pd(p[2], p[3]); // x2 x3 z2 z3
        let t3 = _mm256_unpackhi_pd(p[2], p[3]); // y2 y3 0 0
        let dx = _mm256_sub_pd(xi[0], _mm256_permute2f128_pd::<0x20>(t0, t2));
        let dy = _mm256_sub_pd(xi[1], _mm256_permute2f128_pd::<0x20>(t1, t3));
        let dz = _mm256_sub_pd(xi[2], _mm256_permute2f128_pd::<0x31>(t0, t2));
        let d2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
            _mm256_mul_pd(dz, dz),
        );
        _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d2, sigma2)) as u32
    }

    /// The row padding of [`Path::Flat`]: 4 (rows of 1–4 entries take one block, 5–8
    /// two); 8 (nearly every row two blocks, so the row loop's trip count is
    /// predictable) was measured too, and was slower.
    const FLAT_PAD: usize = 4;

    /// Touching pairs found by the deferring screen ([`Path::Flat`]) and not yet
    /// evaluated, at the most.
    const PENDING: usize = 256;

    /// The pair path over cluster pairs, 4 × 4 squared distances at a time.
    ///
    /// # Safety
    /// AVX2 must be present.
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    unsafe fn clusters_avx2(c: &Ctx, c0: usize, c1: usize, sums: &mut Sums, s: &mut Stats) {
        let b = c.inb;
        let base = c0 * L;
        let sigma2 = _mm256_set1_pd(c.sigma * c.sigma);
        let (px, py, pz) = (b.x.as_ptr(), b.y.as_ptr(), b.z.as_ptr());
        for ci in c0..c1 {
            let ib = ci * L;
            let (xi, yi, zi): ([f64; L], [f64; L], [f64; L]) = (
                std::array::from_fn(|a| b.x[ib + a]),
                std::array::from_fn(|a| b.y[ib + a]),
                std::array::from_fn(|a| b.z[ib + a]),
            );
            let row = &c.entries[c.starts[ci] as usize..c.starts[ci + 1] as usize];
            for &e in row {
                let cj = (e & 0xff_ffff) as usize;
                let code = e >> 24;
                let jb = cj * L;
                // SAFETY: cj < the cluster count, so jb + 4 <= the slot count.
                let (xj, yj, zj) = unsafe {
                    (
                        _mm256_loadu_pd(px.add(jb)),
                        _mm256_loadu_pd(py.add(jb)),
                        _mm256_loadu_pd(pz.add(jb)),
                    )
                };
                let shifted = code != NO_SHIFT;
                let sh = c.shifts[code as usize];
                let (sx, sy) = (_mm256_set1_pd(sh[0]), _mm256_set1_pd(sh[1]));
                let diagonal = cj == ci && !shifted;
                for a in 0..L {
                    let mut dx = _mm256_sub_pd(_mm256_set1_pd(xi[a]), xj);
                    let mut dy = _mm256_sub_pd(_mm256_set1_pd(yi[a]), yj);
                    if shifted {
                        dx = _mm256_add_pd(dx, sx);
                        dy = _mm256_add_pd(dy, sy);
                    }
                    let dz = _mm256_sub_pd(_mm256_set1_pd(zi[a]), zj);
                    let d2 = _mm256_add_pd(
                        _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                        _mm256_mul_pd(dz, dz),
                    );
                    let mut hits =
                        _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d2, sigma2)) as u32;
                    if diagonal {
                        hits &= !(1 << a);
                    }
                    hit_contacts(c, ib + a, base, hits, code, |l| jb + l, sums, s);
                }
            }
        }
    }

    /// The pair path over per-particle rows, 8 entries at a time (AVX-512 gathers); a row
    /// with periodic images is screened entry by entry.
    ///
    /// # Safety
    /// AVX-512F and AVX2 must be present.
    #[target_feature(enable = "avx512f,avx2")]
    #[inline(never)]
    unsafe fn rows_avx512(c: &Ctx, base: usize, m: usize, sums: &mut Sums, s: &mut Stats) {
        let b = c.inb;
        let (px, py, pz) = (b.x.as_ptr(), b.y.as_ptr(), b.z.as_ptr());
        let sigma2 = c.sigma * c.sigma;
        let vsigma2 = _mm512_set1_pd(sigma2);
        let (rs, re) = (c.row_starts, c.row_entries);
        assert!(rs.len() == b.x.len() + 1 && rs[b.x.len()] as usize == re.len());
        let index_mask = _mm256_set1_epi32(0x0fff_ffff);
        for i in base..base + m {
            // SAFETY: as in `rows`; rows are padded to multiples of 8 entries.
            unsafe {
                let (lo, hi) = (rs[i] as usize, rs[i + 1] as usize);
                let (xi, yi, zi) = (*px.add(i), *py.add(i), *pz.add(i));
                if *c.crosses.get_unchecked(i) {
                    row_scalar(c, i, base, sums, s);
                    continue;
                }
                let (vxi, vyi, vzi) = (_mm512_set1_pd(xi), _mm512_set1_pd(yi), _mm512_set1_pd(zi));
                let mut k = lo;
                while k < hi {
                    let idx = _mm256_and_si256(
                        _mm256_loadu_si256(re.as_ptr().add(k) as *const __m256i),
                        index_mask,
                    );
                    let xj = _mm512_i32gather_pd::<8>(idx, px);
                    let yj = _mm512_i32gather_pd::<8>(idx, py);
                    let zj = _mm512_i32gather_pd::<8>(idx, pz);
                    let dx = _mm512_sub_pd(vxi, xj);
                    let dy = _mm512_sub_pd(vyi, yj);
                    let dz = _mm512_sub_pd(vzi, zj);
                    let d2 = _mm512_add_pd(
                        _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                        _mm512_mul_pd(dz, dz),
                    );
                    let hits = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(d2, vsigma2) as u32;
                    let j = |l: usize| (re[k + l] & 0x0fff_ffff) as usize;
                    hit_contacts(c, i, base, hits, NO_SHIFT, j, sums, s);
                    k += 8;
                }
            }
        }
    }

    /// The per-particle path of a task's slots base..base + m, 4 at a time.
    ///
    /// # Safety
    /// AVX2 must be present; `out` must point at arrays of the slot count.
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    unsafe fn per_particle_avx2(
        c: &Ctx,
        out: Out,
        base: usize,
        m: usize,
        sums: &mut Sums,
        s: &mut Stats,
    ) -> Stats {
        let b = c.inb;
        let (px, py, pz) = (b.x.as_ptr(), b.y.as_ptr(), b.z.as_ptr());
        // Per-particle path, 4 slots at a time.
        let r = 0.5 * c.sigma;
        let (vr, vpz, vtop) = (
            _mm256_set1_pd(r),
            _mm256_set1_pd(c.plate_z),
            _mm256_set1_pd(c.plate_z + c.gap),
        );
        let zero = _mm256_setzero_pd();
        let (h, dt) = (0.5 * c.dt, c.dt);
        let (vh, vdt) = (_mm256_set1_pd(h), _mm256_set1_pd(dt));
        let (inv_m, inv_i) = (
            _mm256_set1_pd(1.0 / c.mass),
            _mm256_set1_pd(1.0 / c.inertia),
        );
        let vmax = _mm256_set1_pd(c.max_overlap);
        let mut disp = zero;
        let mut worst_all = zero;
        for g in (0..m).step_by(L) {
            let slot = base + g;
            // SAFETY: slot + 4 <= the slot count; local index g + 4 <= L * TASK.
            unsafe {
                let z = _mm256_loadu_pd(pz.add(slot));
                let below = _mm256_sub_pd(vr, _mm256_sub_pd(z, vpz));
                let above = _mm256_sub_pd(vr, _mm256_sub_pd(vtop, z));
                let touch = _mm256_movemask_pd(_mm256_or_pd(
                    _mm256_cmp_pd::<_CMP_GT_OQ>(below, zero),
                    _mm256_cmp_pd::<_CMP_GT_OQ>(above, zero),
                ));
                let mut t = touch as u32;
                while t != 0 {
                    let lane = t.trailing_zeros() as usize;
                    t &= t - 1;
                    plate_contacts(c, slot + lane, g + lane, sums, s);
                }
                let x = [
                    _mm256_loadu_pd(px.add(slot)),
                    _mm256_loadu_pd(py.add(slot)),
                    z,
                ];
                let v = [
                    _mm256_loadu_pd(b.vx.as_ptr().add(slot)),
                    _mm256_loadu_pd(b.vy.as_ptr().add(slot)),
                    _mm256_loadu_pd(b.vz.as_ptr().add(slot)),
                ];
                let w = [
                    _mm256_loadu_pd(b.wx.as_ptr().add(slot)),
                    _mm256_loadu_pd(b.wy.as_ptr().add(slot)),
                    _mm256_loadu_pd(b.wz.as_ptr().add(slot)),
                ];
                let mut xn = [zero; 3];
                let mut fsum = zero;
                for d in 0..3 {
                    let f = _mm256_loadu_pd(sums.f[d].as_ptr().add(g));
                    fsum = _mm256_add_pd(fsum, f);
                    let acc = _mm256_mul_pd(f, inv_m);
                    let ha = _mm256_mul_pd(vh, acc);
                    let full = _mm256_add_pd(v[d], ha);
                    let half = _mm256_add_pd(full, ha);
                    xn[d] = _mm256_add_pd(x[d], _mm256_mul_pd(vdt, half));
                    _mm256_storeu_pd(out.next[d].add(slot), xn[d]);
                    _mm256_storeu_pd(out.next[3 + d].add(slot), half);
                    if c.observed {
                        _mm256_storeu_pd(out.obs[d].add(slot), x[d]);
                        _mm256_storeu_pd(out.obs[3 + d].add(slot), full);
                    }
                    let tq = _mm256_loadu_pd(sums.t[d].as_ptr().add(g));
                    let ha = _mm256_mul_pd(vh, _mm256_mul_pd(tq, inv_i));
                    let spin = _mm256_add_pd(_mm256_add_pd(w[d], ha), ha);
                    _mm256_storeu_pd(out.next[6 + d].add(slot), spin);
                }
                if matches!(c.path, Path::Packed | Path::Flat) {
                    let t0 = _mm256_unpacklo_pd(xn[0], xn[1]); // x0 y0 x2 y2
                    let t1 = _mm256_unpackhi_pd(xn[0], xn[1]); // x1 y1 x3 y3
                    let t2 = _mm256_unpacklo_pd(xn[2], zero); // z0 0 z2 0
                    let t3 = _mm256_unpackhi_pd(xn[2], zero); // z1 0 z3 0
                    let q = out.packed as *mut f64;
                    _mm256_store_pd(q.add(4 * slot), _mm256_permute2f128_pd::<0x20>(t0, t2));
                    _mm256_store_pd(q.add(4 * slot + 4), _mm256_permute2f128_pd::<0x20>(t1, t3));
                    _mm256_store_pd(q.add(4 * slot + 8), _mm256_permute2f128_pd::<0x31>(t0, t2));
                    _mm256_store_pd(q.add(4 * slot + 12), _mm256_permute2f128_pd::<0x31>(t1, t3));
                }
                let ddx = _mm256_sub_pd(xn[0], _mm256_loadu_pd(c.rx.as_ptr().add(slot)));
                let ddy = _mm256_sub_pd(xn[1], _mm256_loadu_pd(c.ry.as_ptr().add(slot)));
                let d2 = _mm256_add_pd(_mm256_mul_pd(ddx, ddx), _mm256_mul_pd(ddy, ddy));
                disp = _mm256_max_pd(disp, d2);
                let worst = _mm256_loadu_pd(sums.worst.as_ptr().add(g));
                worst_all = _mm256_max_pd(worst_all, worst);
                // Health: inside the gap, overlap within bounds, everything finite
                // (x − x is NaN for an infinite or NaN x).
                let check = _mm256_add_pd(_mm256_add_pd(d2, xn[2]), fsum);
                let ok = _mm256_and_pd(
                    _mm256_and_pd(
                        _mm256_cmp_pd::<_CMP_GT_OQ>(z, vpz),
                        _mm256_cmp_pd::<_CMP_LT_OQ>(z, vtop),
                    ),
                    _mm256_and_pd(
                        _mm256_cmp_pd::<_CMP_LE_OQ>(worst, vmax),
                        _mm256_cmp_pd::<_CMP_ORD_Q>(_mm256_sub_pd(check, check), zero),
                    ),
                );
                let bad = !_mm256_movemask_pd(ok) & 0xf;
                if bad != 0 && s.fault.is_none() {
                    for lane in 0..L {
                        if bad & (1 << lane) != 0 && c.ids[slot + lane] != NONE {
                            s.fault = Some(slot + lane);
                            break;
                        }
                    }
                }
            }
        }
        let mut lanes = [0.0; L];
        // SAFETY: four lanes into a four-element array.
        unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), disp) };
        s.max_disp2 = lanes.iter().fold(0.0, |a: f64, &b| a.max(b));
        unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), worst_all) };
        s.max_overlap = lanes.iter().fold(0.0, |a: f64, &b| a.max(b));
        *s
    }

    pub fn main() {
        if !is_x86_feature_detected!("avx2") {
            eprintln!("redesign: the prototype needs a CPU with AVX2");
            std::process::exit(2);
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            eprintln!("redesign: the prototype is written for x86-64 with AVX2");
            std::process::exit(2);
        }
        let a: Vec<String> = std::env::args().skip(1).collect();
        let arg = |i: usize, d: usize| a.get(i).and_then(|v| v.parse().ok()).unwrap_or(d);
        let (n, warm, steps, rounds) = (arg(0, 2000), arg(1, 5000), arg(2, 2000), arg(3, 3));
        let scene = crate::reference::scene(n, |raw| {
            if let Some(skin) = std::env::var("SKIN").ok().and_then(|v| v.parse().ok()) {
                raw.integration.skin_diameters = Some(skin);
            }
        });
        let state = initial_state(&scene).unwrap();
        let threads: usize = std::env::var("THREADS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(1);
        let mode = std::env::var("MODE").unwrap_or_default();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run(&scene, &state, warm as u64, steps as u64, rounds, &mode));
    }

    fn run(scene: &Scene, state: &State, warm: u64, steps: u64, rounds: usize, mode: &str) {
        let gamma = 1.85;
        let n = state.len();
        let mut e = build(scene, Start::Fresh { state, step: 0 }, gamma).unwrap();
        e.advance(warm).unwrap();
        let (s0, l0) = (e.state(), e.loads());
        let avx512 = is_x86_feature_detected!("avx512f");
        let paths: Vec<Path> = [
            Path::Clusters,
            Path::Rows,
            Path::Rows512,
            Path::Packed,
            Path::Half,
            Path::Flat,
        ]
        .into_iter()
        .filter(|&p| p != Path::Rows512 || avx512)
        .collect();
        let mut protos: Vec<Proto> = paths
            .iter()
            .map(|&path| Proto::new(scene, &s0, &l0, e.step(), gamma, path))
            .collect();
        if mode.is_empty() {
            // The trajectories 20 steps on from the same state.
            e.advance(20).unwrap();
            let se = e.state();
            let side = protos[0].side;
            let rms = (se
                .vx
                .iter()
                .chain(&se.vy)
                .chain(&se.vz)
                .map(|v| v * v)
                .sum::<f64>()
                / (3 * n) as f64)
                .sqrt();
            for p in protos.iter_mut() {
                let name = p.path.name();
                p.advance(20);
                let sp = &p.last;
                let (mut dx, mut dv): (f64, f64) = (0.0, 0.0);
                for i in 0..n {
                    let (ex, ey) = side.separation(se.x[i] - sp.x[i], se.y[i] - sp.y[i]);
                    dx = dx
                        .max(ex.abs())
                        .max(ey.abs())
                        .max((se.z[i] - sp.z[i]).abs());
                    dv = dv
                        .max((se.vx[i] - sp.vx[i]).abs())
                        .max((se.vy[i] - sp.vy[i]).abs())
                        .max((se.vz[i] - sp.vz[i]).abs());
                }
                println!(
                    "{name}: after 20 steps the largest position difference is {:.3e} σ, velocity {:.3e} of the rms speed",
                    dx / scene.diameter,
                    dv / rms
                );
            }
        }
        let ps = (steps * n as u64) as f64;
        let timed = |f: &mut dyn FnMut()| {
            let t0 = std::time::Instant::now();
            f();
            t0.elapsed().as_secs_f64() * 1e9 / ps
        };
        for round in 0..rounds {
            let mut line = format!("round {round}, ns per particle-step:");
            if mode.is_empty() || mode == "engine" {
                let ns = timed(&mut || e.advance(steps).unwrap());
                line += &format!(" engine {ns:.2}");
            }
            for p in protos.iter_mut() {
                let name = p.path.name();
                if mode.is_empty() || mode == name {
                    let ns = timed(&mut || p.advance(steps));
                    line += &format!(" {name} {ns:.2}");
                }
            }
            println!("{line}");
        }
        println!(
            "engine: {} list builds, {:.2} entries per particle",
            e.neighbor_builds(),
            e.neighbor_entries() as f64 / n as f64
        );
        for p in protos.iter() {
            let name = p.path.name();
            let tests = if p.path == Path::Clusters {
                p.entries.len() * L * L
            } else {
                p.row_entries.len()
            };
            println!(
                "{name}: {} builds, {:.2} pair tests per particle, {} slots",
                p.builds,
                tests as f64 / n as f64,
                p.ids.len()
            );
        }
    }
}

fn main() {
    #[cfg(target_arch = "x86_64")]
    prototype::main();
    #[cfg(not(target_arch = "x86_64"))]
    {
        eprintln!("redesign: the prototype is written for x86-64 with AVX2");
        std::process::exit(2);
    }
}
