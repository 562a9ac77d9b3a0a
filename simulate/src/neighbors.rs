//! Neighbor search for a thin layer: particles are binned in x and y only (the layer is
//! a few diameters thick), and a full Verlet list (each pair stored at both ends, each
//! particle's neighbors in increasing index) is rebuilt only when some particle has
//! moved more than half the skin in the plane since the last build.
//!
//! Pairs are listed when their *in-plane* distance is below σ + skin: the gap bounds
//! the vertical separation, so vertical motion (the whole layer rides the plates)
//! never forces a rebuild. Sorting each list by index makes the force sums independent
//! of when the list was built, which is what lets a resumed run continue bit for bit.

use crate::boundary::Side;
use rayon::prelude::*;

/// Particles per parallel task; fixed so results never depend on the thread count.
pub const CHUNK: usize = 64;

/// A grid of square-ish cells at least `cutoff` wide over the container's plane.
#[derive(Debug, Clone, Copy)]
pub struct Grid {
    x0: f64,
    y0: f64,
    cell_w: f64,
    cell_h: f64,
    pub nx: usize,
    pub ny: usize,
    pub periodic: bool,
}

impl Grid {
    pub fn new<B: Side>(side: &B, cutoff: f64) -> Self {
        let (x0, y0, width, height, periodic) = side.grid_extent();
        let nx = ((width / cutoff).floor() as usize).clamp(1, 4096);
        let ny = ((height / cutoff).floor() as usize).clamp(1, 4096);
        Grid {
            x0,
            y0,
            cell_w: width / nx as f64,
            cell_h: height / ny as f64,
            nx,
            ny,
            periodic,
        }
    }

    /// Row-major cell index; positions slightly outside a non-periodic grid fall in
    /// the rim cells (the run checks catch real escapes).
    #[inline]
    pub fn cell_of(&self, x: f64, y: f64) -> usize {
        // Between wraps a periodic position may lie a little outside the box.
        let (w, h) = (self.cell_w * self.nx as f64, self.cell_h * self.ny as f64);
        let (x, y) = if self.periodic
            && !((self.x0..self.x0 + w).contains(&x) && (self.y0..self.y0 + h).contains(&y))
        {
            (
                self.x0 + (x - self.x0).rem_euclid(w),
                self.y0 + (y - self.y0).rem_euclid(h),
            )
        } else {
            (x, y)
        };
        // Truncation instead of floor (a library call on baseline x86-64): the two differ
        // only below 0, where the clamp maps both to cell 0.
        let cx = (((x - self.x0) / self.cell_w) as isize).clamp(0, self.nx as isize - 1);
        let cy = (((y - self.y0) / self.cell_h) as isize).clamp(0, self.ny as isize - 1);
        cy as usize * self.nx + cx as usize
    }

    /// Stable counting sort by cell: `members[start[c]..start[c+1]]` are the indices in
    /// cell c, increasing.
    pub fn sort(&self, cells: &[usize]) -> (Vec<u32>, Vec<u32>) {
        let mut start = vec![0u32; self.nx * self.ny + 1];
        for &c in cells {
            start[c + 1] += 1;
        }
        for c in 0..self.nx * self.ny {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0u32; cells.len()];
        for (i, &c) in cells.iter().enumerate() {
            members[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        (start, members)
    }
}

/// Bit position of the image code in a list entry: the low bits hold the neighbor's
/// index, the top four its image code (0..9).
pub const IMAGE_SHIFT: u32 = 28;
/// Bits of a list entry holding the neighbor's index.
pub const INDEX_MASK: u32 = (1 << IMAGE_SHIFT) - 1;
/// The image code of a neighbor seen directly (no periodic shift).
pub const NO_SHIFT: u32 = 4;
/// Largest particle count a list can index.
pub const MAX_PARTICLES: usize = INDEX_MASK as usize;
// A scene's largest N must fit in a list entry.
const _: () = assert!(crate::scene::MAX_COUNT as usize <= MAX_PARTICLES);

/// A full neighbor list in compressed-row form.
#[derive(Debug, Default, Clone)]
pub struct NeighborList {
    /// `neighbors[offsets[i]..offsets[i+1]]` are the neighbors of i in increasing index,
    /// each `j | code << IMAGE_SHIFT`: particle j's image seen from i is shifted by
    /// `shifts[code]`, valid until the next build (positions are not wrapped between
    /// builds).
    pub offsets: Vec<u32>,
    pub neighbors: Vec<u32>,
    pub shifts: [[f64; 2]; 9],
    /// Whether particle i has a neighbor seen through a periodic image (code ≠ 4).
    pub crosses: Vec<bool>,
    /// Positions at the last build, for the displacement test.
    pub reference_x: Vec<f64>,
    pub reference_y: Vec<f64>,
    /// Listing distance σ + skin, m.
    pub cutoff: f64,
    /// Number of builds so far.
    pub builds: u64,
}

impl NeighborList {
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.neighbors[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Rebuilds the list from positions `x`, `y`.
    pub fn build<B: Side>(&mut self, side: &B, x: &[f64], y: &[f64], cutoff: f64) {
        let n = x.len();
        let grid = Grid::new(side, cutoff);
        let (nx, ny, periodic) = (grid.nx, grid.ny, grid.periodic);
        let cells: Vec<usize> = (0..n).map(|i| grid.cell_of(x[i], y[i])).collect();
        let (start, members) = grid.sort(&cells);
        // The neighbor columns and rows of each column and row (itself and the two
        // beside it, wrapped when periodic, without repeats when the grid is narrow): a
        // cell's 3×3 stencil is their product, with no division per particle.
        let near = |c: usize, len: usize| -> ([usize; 3], usize) {
            let mut out = [0usize; 3];
            let mut k = 0;
            for d in [-1isize, 0, 1] {
                let mut v = c as isize + d;
                if periodic {
                    v = v.rem_euclid(len as isize);
                } else if v < 0 || v >= len as isize {
                    continue;
                }
                if !out[..k].contains(&(v as usize)) {
                    out[k] = v as usize;
                    k += 1;
                }
            }
            (out, k)
        };
        let columns: Vec<([usize; 3], usize)> = (0..nx).map(|c| near(c, nx)).collect();
        let rows: Vec<([usize; 3], usize)> = (0..ny).map(|c| near(c, ny)).collect();
        let cut2 = cutoff * cutoff;
        let lists: Vec<(Vec<u32>, Vec<u32>, Vec<bool>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|chunk| {
                let lo = chunk * CHUNK;
                let hi = (lo + CHUNK).min(n);
                let mut counts = Vec::with_capacity(hi - lo);
                let mut crosses = Vec::with_capacity(hi - lo);
                let mut list = Vec::with_capacity((hi - lo) * 8);
                let mut mine: Vec<u32> = Vec::with_capacity(64);
                for i in lo..hi {
                    mine.clear();
                    let (xi, yi) = (x[i], y[i]);
                    let (cols, nc) = &columns[cells[i] % nx];
                    let (rws, nr) = &rows[cells[i] / nx];
                    for &row in &rws[..*nr] {
                        for &col in &cols[..*nc] {
                            let cell = row * nx + col;
                            let cands = &members[start[cell] as usize..start[cell + 1] as usize];
                            mine.reserve(cands.len());
                            for &j in cands {
                                let (dx, dy, code) =
                                    side.image(xi - x[j as usize], yi - y[j as usize]);
                                // Without a branch on the outcome, which is close to a coin
                                // toss: always write the entry, keep it only if it is a
                                // neighbor.
                                let keep = (dx * dx + dy * dy < cut2) & (j as usize != i);
                                let len = mine.len();
                                mine.spare_capacity_mut()[0].write(j | code << IMAGE_SHIFT);
                                // SAFETY: capacity was reserved for every candidate of
                                // this cell, and the slot at `len` was just written.
                                unsafe { mine.set_len(len + keep as usize) };
                            }
                        }
                    }
                    mine.sort_unstable_by_key(|e| e & INDEX_MASK);
                    counts.push(mine.len() as u32);
                    crosses.push(mine.iter().any(|&e| e >> IMAGE_SHIFT != NO_SHIFT));
                    list.extend_from_slice(&mine);
                }
                (counts, list, crosses)
            })
            .collect();
        self.offsets.clear();
        self.offsets.reserve(n + 1);
        self.offsets.push(0);
        self.neighbors.clear();
        self.crosses.clear();
        let mut total = 0u32;
        for (counts, list, crosses) in lists {
            self.crosses.extend_from_slice(&crosses);
            for c in counts {
                total += c;
                self.offsets.push(total);
            }
            self.neighbors.extend_from_slice(&list);
        }
        self.reference_x.clear();
        self.reference_x.extend_from_slice(x);
        self.reference_y.clear();
        self.reference_y.extend_from_slice(y);
        // The force loop reads neighbors without bounds checks on the strength of this.
        assert!(
            self.neighbors
                .iter()
                .all(|&e| ((e & INDEX_MASK) as usize) < n && (e >> IMAGE_SHIFT) < 9)
                && self.offsets.windows(2).all(|w| w[0] <= w[1])
        );
        self.cutoff = cutoff;
        self.shifts = side.shift_table();
        self.builds += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::{CircularWall, PeriodicBox};

    fn brute<B: Side>(side: &B, x: &[f64], y: &[f64], cut: f64) -> Vec<Vec<u32>> {
        (0..x.len())
            .map(|i| {
                (0..x.len())
                    .filter(|&j| {
                        let (dx, dy) = side.separation(x[i] - x[j], y[i] - y[j]);
                        j != i && dx * dx + dy * dy < cut * cut
                    })
                    .map(|j| j as u32)
                    .collect()
            })
            .collect()
    }

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn matches_brute_force_periodic_and_circular() {
        let mut s = 7u64;
        for (l, n) in [(2.5, 30), (7.3, 400), (20.0, 900)] {
            let side = PeriodicBox::new(l, l * 0.8);
            let x: Vec<f64> = (0..n).map(|_| lcg(&mut s) * l).collect();
            let y: Vec<f64> = (0..n).map(|_| lcg(&mut s) * l * 0.8).collect();
            let mut list = NeighborList::default();
            list.build(&side, &x, &y, 1.2);
            let want = brute(&side, &x, &y, 1.2);
            for i in 0..n {
                let got: Vec<u32> = list.of(i).iter().map(|e| e & INDEX_MASK).collect();
                assert_eq!(got, want[i], "periodic L={l} particle {i}");
                for &e in list.of(i) {
                    let j = (e & INDEX_MASK) as usize;
                    let s = list.shifts[(e >> IMAGE_SHIFT) as usize];
                    let direct = side.separation(x[i] - x[j], y[i] - y[j]);
                    assert_eq!((x[i] - x[j] + s[0], y[i] - y[j] + s[1]), direct);
                }
                // Rows flagged as not crossing have only zero shifts.
                let shifted = list
                    .of(i)
                    .iter()
                    .any(|&e| list.shifts[(e >> IMAGE_SHIFT) as usize] != [0.0; 2]);
                assert_eq!(list.crosses[i], shifted, "periodic L={l} particle {i}");
            }
            let wall = CircularWall { radius: l / 2.0 };
            let (xc, yc): (Vec<f64>, Vec<f64>) = x
                .iter()
                .zip(&y)
                .map(|(a, b)| (a - l / 2.0, b - l * 0.4))
                .unzip();
            list.build(&wall, &xc, &yc, 1.2);
            let want = brute(&wall, &xc, &yc, 1.2);
            for i in 0..n {
                let got: Vec<u32> = list.of(i).iter().map(|e| e & INDEX_MASK).collect();
                assert_eq!(got, want[i], "circular particle {i}");
            }
        }
    }
}
