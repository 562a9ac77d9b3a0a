//! The 2-D Voronoi tessellation of the projected positions, cell by cell, by clipping a
//! polygon with the perpendicular bisectors of nearby particles (half-planes).
//!
//! Each particle's cell starts as a square of half-width R around it and is clipped by
//! the bisector of every candidate within R, nearest first. A candidate farther than
//! twice the cell's farthest vertex cannot cut it, so the loop stops there, and the cell
//! is exact once that "security radius" 2·max|vertex| is at most R; otherwise R doubles
//! and the cell is rebuilt. Periodic images enter through minimum-image separations,
//! which is exact while R ≤ half the box. A circular plate is a regular
//! [`WALL_SIDES`]-gon circumscribing the disk (area excess π²/(3·WALL_SIDES²) ≈ 1.6·10⁻⁵),
//! so cells at the rim end at the wall and the cells tile the plate.
//!
//! The facet a cell shares with neighbour j has a length ℓ_ij; facets shorter than
//! [`DEGENERATE_FACET`] × the mean spacing are treated as a shared vertex (on a perfect
//! square lattice the diagonal bisectors pass exactly through the cell corners).

use rayon::prelude::*;

use crate::box2d::PlaneBox;
use crate::cells::CellList;
use crate::error::{Error, Result};
use crate::neighbors::{Bond, NeighborList, NeighborRule};

/// Number of sides of the polygon that stands for a circular plate's rim.
pub const WALL_SIDES: usize = 256;

/// Facets shorter than this fraction of the mean interparticle spacing √(A_p/N) are
/// degenerate vertices, not neighbours.
pub const DEGENERATE_FACET: f64 = 1e-9;

const NOT_A_PARTICLE: u32 = u32::MAX;

/// The Voronoi tessellation of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Voronoi {
    /// Cell area of each particle, in length².
    pub areas: Vec<f64>,
    /// Voronoi neighbours, each bond weighted by its facet length ℓ_ij; neighbours in
    /// increasing index order.
    pub facets: NeighborList,
}

impl Voronoi {
    /// The neighbour list of a Voronoi rule: facet-length weights for
    /// [`NeighborRule::VoronoiWeighted`], unit weights for [`NeighborRule::Voronoi`].
    pub(crate) fn neighbor_list(&self, weighted: bool) -> NeighborList {
        if weighted {
            self.facets.clone()
        } else {
            self.facets.map_weights(NeighborRule::Voronoi, |_| 1.0)
        }
    }
}

/// A convex polygon around the origin (the particle); edge `k` runs from vertex `k` to
/// vertex `k + 1` and carries the label of the half-plane that made it.
#[derive(Debug, Default)]
struct Polygon {
    vertices: Vec<[f64; 2]>,
    labels: Vec<u32>,
    next_vertices: Vec<[f64; 2]>,
    next_labels: Vec<u32>,
}

impl Polygon {
    fn reset_square(&mut self, half: f64) {
        self.vertices.clear();
        self.labels.clear();
        self.vertices
            .extend([[-half, -half], [half, -half], [half, half], [-half, half]]);
        self.labels.extend([NOT_A_PARTICLE; 4]);
    }

    /// Keeps the part with n·p ≤ c; the new edge gets `label`.
    fn clip(&mut self, n: [f64; 2], c: f64, label: u32) {
        let m = self.vertices.len();
        let side = |p: [f64; 2]| n[0] * p[0] + n[1] * p[1] - c;
        if self.vertices.iter().all(|&p| side(p) <= 0.0) {
            return;
        }
        self.next_vertices.clear();
        self.next_labels.clear();
        for k in 0..m {
            let a = self.vertices[k];
            let b = self.vertices[(k + 1) % m];
            let (da, db) = (side(a), side(b));
            let cut = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            if da <= 0.0 {
                self.next_vertices.push(a);
                self.next_labels.push(self.labels[k]);
                if db > 0.0 {
                    self.next_vertices.push(cut(da / (da - db)));
                    self.next_labels.push(label);
                }
            } else if db <= 0.0 {
                self.next_vertices.push(cut(da / (da - db)));
                self.next_labels.push(self.labels[k]);
            }
        }
        std::mem::swap(&mut self.vertices, &mut self.next_vertices);
        std::mem::swap(&mut self.labels, &mut self.next_labels);
    }

    fn max_radius2(&self) -> f64 {
        self.vertices
            .iter()
            .map(|p| p[0] * p[0] + p[1] * p[1])
            .fold(0.0, f64::max)
    }

    fn area(&self) -> f64 {
        let m = self.vertices.len();
        let twice: f64 = (0..m)
            .map(|k| {
                let (a, b) = (self.vertices[k], self.vertices[(k + 1) % m]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum();
        0.5 * twice
    }

    /// Lengths of the edges, with their labels.
    fn edges(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        let m = self.vertices.len();
        (0..m).map(move |k| {
            let (a, b) = (self.vertices[k], self.vertices[(k + 1) % m]);
            (self.labels[k], (b[0] - a[0]).hypot(b[1] - a[1]))
        })
    }
}

/// A candidate neighbour: index, separation r_j − r_i, squared distance.
pub(crate) type Candidate = (u32, [f64; 2], f64);

/// One particle's cell clipped by `candidates` (sorted by distance) and, on a plate,
/// by the rim. Returns the area, the bonds and the squared security radius
/// (2 · farthest vertex)².
fn clip_cell(
    poly: &mut Polygon,
    point: [f64; 2],
    region: PlaneBox,
    half: f64,
    candidates: &[Candidate],
    min_facet: f64,
) -> (f64, Vec<Bond>, f64) {
    poly.reset_square(half);
    if let PlaneBox::Disk { diameter } = region {
        let radius = diameter / 2.0;
        // Only rim sides within the starting square's reach can cut the cell.
        if radius - point[0].hypot(point[1]) < half * std::f64::consts::SQRT_2 {
            for s in 0..WALL_SIDES {
                let phi = std::f64::consts::TAU * s as f64 / WALL_SIDES as f64;
                let n = [phi.cos(), phi.sin()];
                poly.clip(
                    n,
                    radius - (n[0] * point[0] + n[1] * point[1]),
                    NOT_A_PARTICLE,
                );
            }
        }
    }
    for (k, &(_, d, d2)) in candidates.iter().enumerate() {
        if d2 > 4.0 * poly.max_radius2() {
            break;
        }
        poly.clip(d, 0.5 * d2, k as u32);
    }
    let mut bonds: Vec<Bond> = poly
        .edges()
        .filter(|&(label, length)| label != NOT_A_PARTICLE && length > min_facet)
        .map(|(label, length)| {
            let (j, delta, _) = candidates[label as usize];
            Bond {
                j,
                weight: length,
                delta,
            }
        })
        .collect();
    bonds.sort_by_key(|b| b.j);
    (poly.area(), bonds, 4.0 * poly.max_radius2())
}

fn sort_candidates(c: &mut [Candidate]) {
    c.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)));
}

/// Mean spacing √(A_p / N), the length scale of the tessellation.
pub(crate) fn mean_spacing(region: PlaneBox, n: usize) -> f64 {
    (region.area() / n.max(1) as f64).sqrt()
}

/// Voronoi tessellation using the cell list; parallel over particles.
pub(crate) fn tessellate(cells: &CellList) -> Result<Voronoi> {
    let region = cells.region();
    let n = cells.points().len();
    let spacing = mean_spacing(region, n);
    let min_facet = DEGENERATE_FACET * spacing;
    // Reaching every particle of a plate: any two points of it are within a diameter.
    let (cap, everything) = match region {
        PlaneBox::Periodic { .. } => (region.max_unique_radius(), f64::INFINITY),
        PlaneBox::Disk { diameter } => (1.01 * diameter, 1.01 * diameter),
    };
    let cells_out: Vec<Result<(f64, Vec<Bond>)>> = (0..n)
        .into_par_iter()
        .map_init(
            || (Polygon::default(), Vec::<Candidate>::new()),
            |(poly, cand), i| {
                let mut reach = (2.5 * spacing).min(cap);
                loop {
                    cand.clear();
                    cells.for_each_within(i, reach, |j, d, d2| cand.push((j, d, d2)));
                    sort_candidates(cand);
                    let (area, bonds, security2) =
                        clip_cell(poly, cells.points()[i], region, reach, cand, min_facet);
                    if security2 <= reach * reach || reach >= everything {
                        return Ok((area, bonds));
                    }
                    if reach >= cap {
                        return Err(Error::BoxTooSmall {
                            what: "the Voronoi cell",
                            needed: security2.sqrt(),
                            half_box: cap,
                        });
                    }
                    reach = (2.0 * reach).min(cap);
                }
            },
        )
        .collect();
    assemble(cells_out)
}

/// Voronoi tessellation clipping every cell against all other particles: the O(N²)
/// reference for tests.
pub(crate) fn tessellate_brute_force(points: &[[f64; 2]], region: PlaneBox) -> Result<Voronoi> {
    let n = points.len();
    let min_facet = DEGENERATE_FACET * mean_spacing(region, n);
    let half = match region {
        PlaneBox::Periodic { lx, ly } => 0.5 * lx.min(ly),
        PlaneBox::Disk { diameter } => 1.01 * diameter,
    };
    let mut poly = Polygon::default();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut cand: Vec<Candidate> = (0..n)
            .filter(|&j| j != i)
            .map(|j| {
                let d = region.delta(points[i], points[j]);
                (j as u32, d, d[0] * d[0] + d[1] * d[1])
            })
            .collect();
        sort_candidates(&mut cand);
        let (area, bonds, security2) =
            clip_cell(&mut poly, points[i], region, half, &cand, min_facet);
        if region.is_periodic() && security2 > half * half {
            return Err(Error::BoxTooSmall {
                what: "the brute-force Voronoi cell",
                needed: security2.sqrt(),
                half_box: half,
            });
        }
        out.push(Ok((area, bonds)));
    }
    assemble(out)
}

fn assemble(cells: Vec<Result<(f64, Vec<Bond>)>>) -> Result<Voronoi> {
    let mut areas = Vec::with_capacity(cells.len());
    let mut bonds = Vec::with_capacity(cells.len());
    for c in cells {
        let (a, b) = c?;
        areas.push(a);
        bonds.push(b);
    }
    Ok(Voronoi {
        areas,
        facets: NeighborList::from_per_particle(NeighborRule::VoronoiWeighted, bonds),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_a_square_by_a_bisector_halves_it() {
        let mut p = Polygon::default();
        p.reset_square(1.0);
        p.clip([1.0, 0.0], 0.0, 7);
        assert!((p.area() - 2.0).abs() < 1e-15);
        let cut: Vec<_> = p.edges().filter(|e| e.0 == 7).collect();
        assert_eq!(cut.len(), 1);
        assert!((cut[0].1 - 2.0).abs() < 1e-15);
    }

    #[test]
    fn square_lattice_cells_are_squares_with_four_facets() {
        let (n, a) = (6usize, 0.8);
        let pts: Vec<[f64; 2]> = (0..n * n)
            .map(|k| [(k % n) as f64 * a + 0.1, (k / n) as f64 * a + 0.1])
            .collect();
        let region = PlaneBox::periodic(n as f64 * a, n as f64 * a).unwrap();
        let cells = CellList::new(pts.clone(), region, a);
        let v = tessellate(&cells).unwrap();
        for i in 0..pts.len() {
            assert!((v.areas[i] - a * a).abs() < 1e-12);
            let b = v.facets.bonds(i);
            assert_eq!(b.len(), 4, "particle {i}: {b:?}");
            assert!(b.iter().all(|b| (b.weight - a).abs() < 1e-12));
        }
    }
}
