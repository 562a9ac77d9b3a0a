//! Who is a neighbour of whom in the projected (x, y) plane.
//!
//! Finding neighbours is separate from using them: a [`NeighborRule`] says how they are
//! chosen, a [`NeighborQuery`] (cell list over one frame) finds them, and the result is
//! a [`NeighborList`] that the order parameters read. [`brute_force`] is the O(N²)
//! reference the tests hold the cell list against.
//!
//! The choice changes ψ_k noticeably (Mickel et al., J. Chem. Phys. 138, 044501 (2013)),
//! so it is recorded with every result ([`NeighborRule::label`]).

use rayon::prelude::*;

use crate::box2d::PlaneBox;
use crate::cells::CellList;
use crate::error::{Error, Result, positive};
use crate::voronoi::{self, Candidate, Voronoi};

/// How neighbours are chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NeighborRule {
    /// The k nearest particles (ties broken by index), weight 1 each. Not symmetric.
    Nearest { k: usize },
    /// Every particle closer than `r` (same length unit as positions), weight 1 each.
    Ball { r: f64 },
    /// Voronoi neighbours (sharing a cell facet), weight 1 each. Tiny facets created by
    /// small displacements count fully, which is why this rule is fragile.
    Voronoi,
    /// Voronoi neighbours weighted by their facet length ℓ_ij (freud's
    /// `weighted = True`): near-degenerate facets get near-zero weight.
    VoronoiWeighted,
}

impl NeighborRule {
    /// Checks the rule's parameter.
    pub fn validate(self) -> Result<Self> {
        match self {
            Self::Nearest { k: 0 } => Err(Error::InvalidParameter {
                name: "nearest k",
                value: 0.0,
                allowed: "≥ 1",
            }),
            Self::Ball { r } => positive("ball radius", r).map(|_| self),
            _ => Ok(self),
        }
    }

    /// Parses `nearest:K`, `ball:R` (R in units of `length_unit`, e.g. σ), `voronoi` or
    /// `voronoi-weighted`.
    pub fn parse(text: &str, length_unit: f64) -> std::result::Result<Self, String> {
        let bad = || {
            format!(
                "`{text}` is not a neighbour rule: use nearest:K, ball:R (R in σ), voronoi or voronoi-weighted"
            )
        };
        let rule = match text.split_once(':') {
            None if text == "voronoi" => Self::Voronoi,
            None if text == "voronoi-weighted" => Self::VoronoiWeighted,
            Some(("nearest", k)) => Self::Nearest {
                k: k.parse().map_err(|_| bad())?,
            },
            Some(("ball", r)) => Self::Ball {
                r: r.parse::<f64>().map_err(|_| bad())? * length_unit,
            },
            _ => return Err(bad()),
        };
        rule.validate().map_err(|e| e.to_string())
    }

    /// A short text naming the rule, recorded in outputs: `nearest:4`, `ball:1.2e-3`,
    /// `voronoi`, `voronoi-weighted`.
    pub fn label(self) -> String {
        match self {
            Self::Nearest { k } => format!("nearest:{k}"),
            Self::Ball { r } => format!("ball:{r:e}"),
            Self::Voronoi => "voronoi".to_owned(),
            Self::VoronoiWeighted => "voronoi-weighted".to_owned(),
        }
    }
}

/// One neighbour j of a particle i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bond {
    /// Index of the neighbour in the frame.
    pub j: u32,
    /// Weight w_ij (1, or the Voronoi facet length).
    pub weight: f64,
    /// Minimum-image separation r_j − r_i in the plane.
    pub delta: [f64; 2],
}

impl Bond {
    /// In-plane distance |r_j − r_i|.
    pub fn distance(&self) -> f64 {
        self.delta[0].hypot(self.delta[1])
    }
}

/// Neighbours of every particle of a frame, stored contiguously.
#[derive(Debug, Clone, PartialEq)]
pub struct NeighborList {
    rule: NeighborRule,
    offsets: Vec<usize>,
    bonds: Vec<Bond>,
}

impl NeighborList {
    pub(crate) fn from_per_particle(rule: NeighborRule, per_particle: Vec<Vec<Bond>>) -> Self {
        let mut offsets = Vec::with_capacity(per_particle.len() + 1);
        offsets.push(0);
        let mut bonds = Vec::with_capacity(per_particle.iter().map(Vec::len).sum());
        for b in per_particle {
            bonds.extend(b);
            offsets.push(bonds.len());
        }
        Self {
            rule,
            offsets,
            bonds,
        }
    }

    pub(crate) fn map_weights(&self, rule: NeighborRule, f: impl Fn(&Bond) -> f64) -> Self {
        Self {
            rule,
            offsets: self.offsets.clone(),
            bonds: self
                .bonds
                .iter()
                .map(|b| Bond { weight: f(b), ..*b })
                .collect(),
        }
    }

    /// The rule that built this list.
    pub fn rule(&self) -> NeighborRule {
        self.rule
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Whether the list covers no particle.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Neighbours of particle `i`.
    pub fn bonds(&self, i: usize) -> &[Bond] {
        &self.bonds[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Total number of (directed) bonds.
    pub fn bond_count(&self) -> usize {
        self.bonds.len()
    }
}

/// A cell list over one frame's projected positions, answering neighbour queries.
#[derive(Debug, Clone)]
pub struct NeighborQuery {
    cells: CellList,
}

impl NeighborQuery {
    /// Bins the projected positions (wrapped into a periodic box first).
    pub fn new(points: &[[f64; 2]], region: PlaneBox) -> Result<Self> {
        let region = region.validate()?;
        let mut wrapped = Vec::with_capacity(points.len());
        for (i, &p) in points.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(Error::NonFinite {
                    what: "position",
                    index: i,
                });
            }
            region.check_inside(i, p)?;
            wrapped.push(region.wrap_point(p));
        }
        let spacing = voronoi::mean_spacing(region, points.len());
        Ok(Self {
            cells: CellList::new(wrapped, region, spacing),
        })
    }

    /// The region the query lives in.
    pub fn region(&self) -> PlaneBox {
        self.cells.region()
    }

    /// The positions, wrapped into the primary box.
    pub fn points(&self) -> &[[f64; 2]] {
        self.cells.points()
    }

    /// Neighbours of every particle under `rule`; parallel over particles.
    pub fn neighbors(&self, rule: NeighborRule) -> Result<NeighborList> {
        match rule.validate()? {
            NeighborRule::Nearest { k } => self.nearest(k),
            NeighborRule::Ball { r } => self.ball(r),
            NeighborRule::Voronoi => Ok(self.voronoi()?.neighbor_list(false)),
            NeighborRule::VoronoiWeighted => Ok(self.voronoi()?.neighbor_list(true)),
        }
    }

    /// The Voronoi tessellation: cell areas and facet-weighted neighbours.
    pub fn voronoi(&self) -> Result<Voronoi> {
        voronoi::tessellate(&self.cells)
    }

    /// Distance from particle `i` to the nearest other particle `j` with `mask[j]`, or
    /// `None` when none has it.
    pub fn nearest_distance_to(&self, i: usize, mask: &[bool]) -> Option<f64> {
        self.cells.nearest_matching(i, mask).map(|(_, d)| d)
    }

    fn ball(&self, r: f64) -> Result<NeighborList> {
        let half = self.region().max_unique_radius();
        if r > half {
            return Err(Error::BoxTooSmall {
                what: "the ball neighbour rule",
                needed: r,
                half_box: half,
            });
        }
        let per: Vec<Vec<Bond>> = (0..self.points().len())
            .into_par_iter()
            .map(|i| {
                let mut c = Vec::new();
                self.cells
                    .for_each_within(i, r, |j, d, d2| c.push((j, d, d2)));
                into_bonds(c, usize::MAX)
            })
            .collect();
        Ok(NeighborList::from_per_particle(
            NeighborRule::Ball { r },
            per,
        ))
    }

    fn nearest(&self, k: usize) -> Result<NeighborList> {
        let region = self.region();
        let n = self.points().len();
        let cap = match region {
            PlaneBox::Periodic { .. } => region.max_unique_radius(),
            PlaneBox::Disk { diameter } => 1.01 * diameter,
        };
        let spacing = voronoi::mean_spacing(region, n);
        let start = (spacing * (1.0 + (k as f64 / std::f64::consts::PI).sqrt())).min(cap);
        let per: Vec<Result<Vec<Bond>>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut reach = start;
                loop {
                    let mut c = Vec::new();
                    self.cells
                        .for_each_within(i, reach, |j, d, d2| c.push((j, d, d2)));
                    if c.len() >= k {
                        return Ok(into_bonds(c, k));
                    }
                    if reach >= cap {
                        return Err(Error::NotEnoughNeighbors {
                            index: i,
                            k,
                            found: c.len(),
                        });
                    }
                    reach = (2.0 * reach).min(cap);
                }
            })
            .collect();
        let per = per.into_iter().collect::<Result<Vec<_>>>()?;
        Ok(NeighborList::from_per_particle(
            NeighborRule::Nearest { k },
            per,
        ))
    }
}

/// The nearest `keep` candidates (by distance, then index) as unit-weight bonds.
fn into_bonds(mut c: Vec<Candidate>, keep: usize) -> Vec<Bond> {
    c.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)));
    c.truncate(keep);
    c.into_iter()
        .map(|(j, delta, _)| Bond {
            j,
            weight: 1.0,
            delta,
        })
        .collect()
}

/// The O(N²) reference: every pair examined, no cell list. For tests and small frames.
pub fn brute_force(
    points: &[[f64; 2]],
    region: PlaneBox,
    rule: NeighborRule,
) -> Result<NeighborList> {
    let region = region.validate()?;
    let pts: Vec<[f64; 2]> = points.iter().map(|&p| region.wrap_point(p)).collect();
    let n = pts.len();
    let all = |i: usize| -> Vec<Candidate> {
        (0..n)
            .filter(|&j| j != i)
            .map(|j| {
                let d = region.delta(pts[i], pts[j]);
                (j as u32, d, d[0] * d[0] + d[1] * d[1])
            })
            .collect()
    };
    match rule.validate()? {
        NeighborRule::Nearest { k } => {
            if n <= k {
                return Err(Error::NotEnoughNeighbors {
                    index: 0,
                    k,
                    found: n.saturating_sub(1),
                });
            }
            let per = (0..n).map(|i| into_bonds(all(i), k)).collect();
            Ok(NeighborList::from_per_particle(rule, per))
        }
        NeighborRule::Ball { r } => {
            let per = (0..n)
                .map(|i| {
                    into_bonds(
                        all(i).into_iter().filter(|c| c.2 < r * r).collect(),
                        usize::MAX,
                    )
                })
                .collect();
            Ok(NeighborList::from_per_particle(rule, per))
        }
        NeighborRule::Voronoi => {
            Ok(voronoi::tessellate_brute_force(&pts, region)?.neighbor_list(false))
        }
        NeighborRule::VoronoiWeighted => {
            Ok(voronoi::tessellate_brute_force(&pts, region)?.neighbor_list(true))
        }
    }
}

/// The brute-force Voronoi tessellation (areas and facets), for tests.
pub fn brute_force_voronoi(points: &[[f64; 2]], region: PlaneBox) -> Result<Voronoi> {
    let region = region.validate()?;
    let pts: Vec<[f64; 2]> = points.iter().map(|&p| region.wrap_point(p)).collect();
    voronoi::tessellate_brute_force(&pts, region)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_parse_from_their_command_line_form() {
        assert_eq!(
            NeighborRule::parse("nearest:4", 2.0),
            Ok(NeighborRule::Nearest { k: 4 })
        );
        assert_eq!(
            NeighborRule::parse("ball:1.5", 2.0),
            Ok(NeighborRule::Ball { r: 3.0 })
        );
        assert_eq!(
            NeighborRule::parse("voronoi", 1.0),
            Ok(NeighborRule::Voronoi)
        );
        assert_eq!(
            NeighborRule::parse("voronoi-weighted", 1.0),
            Ok(NeighborRule::VoronoiWeighted)
        );
        for bad in ["nearest:0", "nearest:x", "ball:-1", "delaunay", "ball"] {
            assert!(NeighborRule::parse(bad, 1.0).is_err(), "{bad}");
        }
        assert_eq!(NeighborRule::Nearest { k: 6 }.label(), "nearest:6");
    }
}
