//! A cell list in the projected (x, y) plane: particles binned on a grid so that a
//! query visits only nearby cells. Internal machinery of [`crate::neighbors`].
//!
//! Cells are visited in Chebyshev rings around the query's cell. In a periodic box the
//! ring offsets are clipped to one canonical range per axis, so every cell is visited at
//! most once even when the grid has fewer than three cells across; particles in rings
//! beyond `m` are then at least `m` cell sizes away, which bounds nearest searches.

use crate::box2d::PlaneBox;

#[derive(Debug, Clone)]
pub(crate) struct CellList {
    region: PlaneBox,
    origin: [f64; 2],
    n: [usize; 2],
    size: [f64; 2],
    /// `start[c]..start[c + 1]` indexes `members` for cell `c = ix + n_x · iy`.
    start: Vec<usize>,
    members: Vec<u32>,
    /// Points mapped into the primary box.
    points: Vec<[f64; 2]>,
}

impl CellList {
    /// Bins `points` (already wrapped into the region) in cells at least `cell_size` wide.
    pub(crate) fn new(points: Vec<[f64; 2]>, region: PlaneBox, cell_size: f64) -> Self {
        let (origin, extent) = match region {
            PlaneBox::Periodic { lx, ly } => ([0.0, 0.0], [lx, ly]),
            PlaneBox::Disk { diameter } => ([-diameter / 2.0; 2], [diameter; 2]),
        };
        // Never more cells than about four per particle: sparse frames stay cheap.
        let max_cells_per_axis = ((4 * points.len().max(1)) as f64).sqrt().ceil().max(1.0);
        let n = [0, 1].map(|d| {
            ((extent[d] / cell_size)
                .floor()
                .clamp(1.0, max_cells_per_axis)) as usize
        });
        let size = [extent[0] / n[0] as f64, extent[1] / n[1] as f64];
        let mut list = Self {
            region,
            origin,
            n,
            size,
            start: vec![0; n[0] * n[1] + 1],
            members: vec![0; points.len()],
            points,
        };
        let cells: Vec<usize> = list
            .points
            .iter()
            .map(|&p| list.cell_index(list.cell_of(p)))
            .collect();
        for &c in &cells {
            list.start[c + 1] += 1;
        }
        for c in 0..n[0] * n[1] {
            list.start[c + 1] += list.start[c];
        }
        let mut fill = list.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            list.members[fill[c]] = i as u32;
            fill[c] += 1;
        }
        list
    }

    pub(crate) fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    pub(crate) fn region(&self) -> PlaneBox {
        self.region
    }

    /// The smaller cell side: particles in ring `m + 1` and beyond are at least
    /// `m · min_cell_size()` away from any point of the centre cell.
    pub(crate) fn min_cell_size(&self) -> f64 {
        self.size[0].min(self.size[1])
    }

    fn cell_of(&self, p: [f64; 2]) -> [isize; 2] {
        [0, 1].map(|d| {
            let c = ((p[d] - self.origin[d]) / self.size[d]).floor();
            (c.max(0.0) as isize).min(self.n[d] as isize - 1)
        })
    }

    fn cell_index(&self, c: [isize; 2]) -> usize {
        c[0] as usize + self.n[0] * c[1] as usize
    }

    /// Allowed offsets per axis around cell `c`: `[lo, hi]` with each cell reached once.
    fn offset_range(&self, c: [isize; 2]) -> [[isize; 2]; 2] {
        [0, 1].map(|d| {
            let n = self.n[d] as isize;
            if self.region.is_periodic() {
                let lo = -((n - 1) / 2);
                [lo, n - 1 + lo]
            } else {
                [-c[d], n - 1 - c[d]]
            }
        })
    }

    /// Largest ring index that still holds a cell.
    fn last_ring(&self, range: [[isize; 2]; 2]) -> usize {
        range
            .iter()
            .flat_map(|r| [r[0].unsigned_abs(), r[1].unsigned_abs()])
            .max()
            .unwrap_or(0)
    }

    fn visit_cell(&self, c: [isize; 2], o: [isize; 2], f: &mut impl FnMut(u32)) {
        let cell = [0, 1].map(|d| (c[d] + o[d]).rem_euclid(self.n[d] as isize));
        let idx = self.cell_index(cell);
        for &j in &self.members[self.start[idx]..self.start[idx + 1]] {
            f(j);
        }
    }

    /// Calls `f` for every particle in the cells at Chebyshev distance exactly `m`.
    fn visit_ring(&self, c: [isize; 2], range: [[isize; 2]; 2], m: usize, f: &mut impl FnMut(u32)) {
        let m = m as isize;
        let [rx, ry] = range;
        let (x_lo, x_hi) = (rx[0].max(-m), rx[1].min(m));
        let (y_lo, y_hi) = (ry[0].max(-m), ry[1].min(m));
        for ox in x_lo..=x_hi {
            if ox.abs() == m {
                for oy in y_lo..=y_hi {
                    self.visit_cell(c, [ox, oy], f);
                }
            } else {
                for oy in [-m, m] {
                    if (y_lo..=y_hi).contains(&oy) {
                        self.visit_cell(c, [ox, oy], f);
                    }
                }
            }
        }
    }

    /// Calls `f(j, delta, distance²)` for every particle `j ≠ i` with minimum-image
    /// distance below `r` (the caller guarantees `r` ≤ the region's unique radius).
    pub(crate) fn for_each_within(&self, i: usize, r: f64, mut f: impl FnMut(u32, [f64; 2], f64)) {
        let p = self.points[i];
        let c = self.cell_of(p);
        let range = self.offset_range(c);
        let rings = ((r / self.min_cell_size()).ceil() as usize).min(self.last_ring(range));
        let r2 = r * r;
        for m in 0..=rings {
            self.visit_ring(c, range, m, &mut |j| {
                if j as usize != i {
                    let d = self.region.delta(p, self.points[j as usize]);
                    let d2 = d[0] * d[0] + d[1] * d[1];
                    if d2 < r2 {
                        f(j, d, d2);
                    }
                }
            });
        }
    }

    /// The nearest particle `j ≠ i` with `mask[j]`, as `(j, distance)`; ties go to the
    /// smaller index. `None` when no particle matches.
    pub(crate) fn nearest_matching(&self, i: usize, mask: &[bool]) -> Option<(u32, f64)> {
        let p = self.points[i];
        let c = self.cell_of(p);
        let range = self.offset_range(c);
        let mut best: Option<(u32, f64)> = None;
        for m in 0..=self.last_ring(range) {
            self.visit_ring(c, range, m, &mut |j| {
                if j as usize != i && mask[j as usize] {
                    let d = self.region.delta(p, self.points[j as usize]);
                    let d2 = d[0] * d[0] + d[1] * d[1];
                    let better = match best {
                        None => true,
                        Some((bj, b2)) => d2 < b2 || (d2 == b2 && j < bj),
                    };
                    if better {
                        best = Some((j, d2));
                    }
                }
            });
            if let Some((_, b2)) = best {
                let reach = m as f64 * self.min_cell_size();
                if b2 <= reach * reach {
                    break;
                }
            }
        }
        best.map(|(j, d2)| (j, d2.sqrt()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_points(n: usize, l: f64) -> Vec<[f64; 2]> {
        // A deterministic scatter without a random-number generator: a Weyl sequence.
        (0..n)
            .map(|i| {
                let a = (i as f64 * 0.754_877_666_246_692_7).fract();
                let b = (i as f64 * 0.569_840_290_998_053_2).fract();
                [a * l, b * l]
            })
            .collect()
    }

    #[test]
    fn every_cell_is_visited_once_even_on_tiny_grids() {
        for cells in [1.0, 2.0, 3.0, 4.0, 7.0] {
            let l = 10.0;
            let pts = grid_points(60, l);
            let list = CellList::new(pts.clone(), PlaneBox::periodic(l, l).unwrap(), l / cells);
            for i in 0..pts.len() {
                let mut seen = vec![0u32; pts.len()];
                list.for_each_within(i, l / 2.0, |j, _, _| seen[j as usize] += 1);
                assert!(
                    seen.iter().all(|&s| s <= 1),
                    "cell visited twice with {cells} cells"
                );
                let expected = (0..pts.len())
                    .filter(|&j| {
                        let d = list.region().delta(pts[i], pts[j]);
                        j != i && d[0].hypot(d[1]) < l / 2.0
                    })
                    .count();
                assert_eq!(seen.iter().sum::<u32>() as usize, expected);
            }
        }
    }

    #[test]
    fn nearest_matching_agrees_with_a_scan() {
        let l = 12.0;
        let pts = grid_points(200, l);
        let mask: Vec<bool> = (0..pts.len()).map(|j| j % 17 == 3).collect();
        for region in [
            PlaneBox::periodic(l, l).unwrap(),
            PlaneBox::disk(2.0 * l).unwrap(),
        ] {
            let list = CellList::new(pts.clone(), region, 0.9);
            for i in 0..pts.len() {
                let found = list.nearest_matching(i, &mask).unwrap();
                let scan = (0..pts.len())
                    .filter(|&j| j != i && mask[j])
                    .map(|j| {
                        let d = region.delta(pts[i], pts[j]);
                        d[0].hypot(d[1])
                    })
                    .fold(f64::INFINITY, f64::min);
                assert!((found.1 - scan).abs() < 1e-12);
            }
        }
        let none = vec![false; pts.len()];
        let list = CellList::new(pts, PlaneBox::periodic(l, l).unwrap(), 1.0);
        assert_eq!(list.nearest_matching(0, &none), None);
    }
}
