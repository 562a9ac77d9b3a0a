//! Crystallites followed through a window of frames by particle membership, and the
//! rigid motion (translation and rotation) of each one removed frame by frame. The
//! Lindemann ratios ([`crate::lindemann`]) measure what is left: the particles' motion
//! about their sites.
//!
//! **Following.** In every frame the square clusters of the classifier
//! ([`crate::phase::Cluster`]) are matched to the crystallites of the frames before,
//! through the members they share:
//! - a cluster holding fewer than `min_size` of the followed particles is a fragment:
//!   its particles keep their crystallite and the frame does not relabel them (a
//!   particle whose label flickers, or a few that a flickering row cuts off, is not a
//!   new crystallite);
//! - a cluster continues the crystallite most of its particles last belonged to (ties:
//!   the smaller crystallite number); a cluster none of whose particles belonged to one
//!   starts a new crystallite;
//! - **split**: when several clusters continue the same crystallite, the one holding
//!   most of its particles keeps it (ties: the lower cluster index, i.e. the larger
//!   cluster) and each other one starts a new crystallite, recorded as a split;
//! - **merge**: a crystallite that no cluster continues, while some of its particles
//!   are in a cluster that continues another one, has merged into it (recorded once,
//!   into the cluster holding most of its particles);
//! - a particle that is not square in a frame keeps the crystallite it last had.
//!
//! Over the window, each particle belongs to the crystallite it was labelled with in
//! most frames (ties: the smaller number); that fixed membership is what the rigid
//! motion is fitted to, so a crystallite that split is still fitted as one body, and
//! the table lists the events so the reader sees where that applied.
//!
//! **Made whole.** Each member's positions are unwrapped in time (frame to frame), so
//! members on either side of a periodic boundary stay a box length apart for the whole
//! window; their centroid would then lie between the two halves, and a rotation fitted
//! about it would be dominated by the image offsets. Before its motion is fitted, a
//! crystallite is therefore joined across the boundary by its bonds ([`make_whole`]):
//! from one member, each bonded member is placed at the image that reproduces the bond
//! (minimum image between the members' time-averaged positions); a part with no bond to
//! the placed ones is placed at the image nearest the nearest placed member. A
//! crystallite whose bonds wind around the periodic box (a bond closes a loop with a
//! box length left over) spans the box in that direction and has no whole shape: only
//! its drift is removed ([`Motion::Drift`]; a rotation of a crystal that wraps around
//! the box onto itself is not possible anyway), and the Lindemann table says so.
//!
//! **Rigid motion.** For a crystallite with members m and unwrapped positions u_m(t)
//! (made whole), the centroid c(t) = ⟨u_m(t)⟩_m is removed, y_m(t) = u_m(t) − c(t), and the
//! rotation θ(t) that best maps a reference shape r_m onto y_m(t) in the least-squares
//! sense (2-D Kabsch: θ = atan2(Σ r_m × y_m, Σ r_m · y_m)) is undone,
//! x_m(t) = R(−θ(t)) y_m(t). The reference starts as the first frame's shape and is
//! replaced by the time average of x three times (each pass shrinks the first frame's
//! noise in the reference by a factor of the window length). Removing translation and
//! rotation takes 3 of the 2n degrees of freedom of a crystallite of n members per
//! frame; the drift alone, 2 of them.

use std::collections::{BTreeMap, VecDeque};

use rayon::prelude::*;

use crate::box2d::PlaneBox;
use crate::error::Result;
use crate::neighbors::{NeighborQuery, NeighborRule};

/// What happened to a crystallite in a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// Part of crystallite `from` became the new crystallite `into`.
    Split,
    /// Crystallite `from` joined crystallite `into`.
    Merge,
}

impl EventKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Split => "split",
            Self::Merge => "merge",
        }
    }
}

/// A split or merge, at a frame of the window (0 = its first frame).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CrystalliteEvent {
    pub frame: usize,
    pub kind: EventKind,
    pub from: u32,
    pub into: u32,
}

/// The result of following the crystallites through a window.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// Crystallite of each followed particle over the window (`None`: never in a
    /// cluster of at least `min_size` followed particles).
    pub crystallite: Vec<Option<u32>>,
    pub events: Vec<CrystalliteEvent>,
}

/// Follows crystallites through `frames` frames. `cluster(t, m)` is the frame-`t`
/// cluster index of followed particle `m` (`None` when it is not square); `members`
/// is the number of followed particles.
pub fn track(
    frames: usize,
    members: usize,
    min_size: usize,
    cluster: impl Fn(usize, usize) -> Option<u32>,
) -> Tracking {
    let mut last: Vec<Option<u32>> = vec![None; members];
    let mut votes: Vec<BTreeMap<u32, usize>> = vec![BTreeMap::new(); members];
    let mut events = Vec::new();
    let mut next_id = 0u32;
    for t in 0..frames {
        let mut clusters: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
        for m in 0..members {
            if let Some(k) = cluster(t, m) {
                clusters.entry(k).or_default().push(m);
            }
        }
        clusters.retain(|_, v| v.len() >= min_size.max(1));
        // For each cluster: how many of its members last belonged to each crystallite.
        let shares: BTreeMap<u32, BTreeMap<u32, usize>> = clusters
            .iter()
            .map(|(&k, ms)| {
                let mut c = BTreeMap::new();
                for &m in ms {
                    if let Some(id) = last[m] {
                        *c.entry(id).or_insert(0usize) += 1;
                    }
                }
                (k, c)
            })
            .collect();
        // Claims of each crystallite: (share, cluster), winner first.
        let mut claims: BTreeMap<u32, Vec<(usize, u32)>> = BTreeMap::new();
        for (&k, c) in &shares {
            if let Some((id, n)) = largest_share(c) {
                claims.entry(id).or_default().push((n, k));
            }
        }
        let mut assigned: BTreeMap<u32, u32> = BTreeMap::new();
        for (&id, list) in &mut claims {
            list.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
            assigned.insert(list[0].1, id);
            for &(_, k) in &list[1..] {
                assigned.insert(k, next_id);
                events.push(CrystalliteEvent {
                    frame: t,
                    kind: EventKind::Split,
                    from: id,
                    into: next_id,
                });
                next_id += 1;
            }
        }
        for &k in clusters.keys() {
            assigned.entry(k).or_insert_with(|| {
                next_id += 1;
                next_id - 1
            });
        }
        // Merges: crystallites no cluster continues whose members sit in a cluster.
        let continued: Vec<u32> = claims.keys().copied().collect();
        let mut merged: BTreeMap<u32, (usize, u32)> = BTreeMap::new();
        for (&k, c) in &shares {
            for (&id, &n) in c {
                if continued.contains(&id) {
                    continue;
                }
                let e = merged.entry(id).or_insert((0, k));
                if n > e.0 {
                    *e = (n, k);
                }
            }
        }
        for (id, (_, k)) in merged {
            events.push(CrystalliteEvent {
                frame: t,
                kind: EventKind::Merge,
                from: id,
                into: assigned[&k],
            });
        }
        for (k, ms) in &clusters {
            let id = assigned[k];
            for &m in ms {
                last[m] = Some(id);
                *votes[m].entry(id).or_insert(0) += 1;
            }
        }
    }
    let crystallite = votes
        .iter()
        .map(|v| largest_share(v).map(|(id, _)| id))
        .collect();
    Tracking {
        crystallite,
        events,
    }
}

/// The crystallite with the largest count, ties to the smaller number (a `BTreeMap`
/// iterates its keys in ascending order).
fn largest_share(counts: &BTreeMap<u32, usize>) -> Option<(u32, usize)> {
    counts
        .iter()
        .fold(None, |acc: Option<(u32, usize)>, (&id, &n)| match acc {
            Some((_, best)) if best >= n => acc,
            _ => Some((id, n)),
        })
}

/// A crystallite joined across the periodic boundary ([`make_whole`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Joined {
    /// The image shift of each member (a whole number of box lengths per axis) that
    /// makes the crystallite whole: member m lies at its position plus `shifts[m]`.
    Whole(Vec<[f64; 2]>),
    /// Its bonds wind around the periodic box in x and/or y: no shift makes it whole.
    Spans { x: bool, y: bool },
}

/// Joins a crystallite whose members' time-averaged (time-unwrapped) positions are
/// `sites` across the periodic boundary of `region`, through the bonds between members
/// closer than `bond_length` (see the module docs, "Made whole"). On a circular plate,
/// which has no images, every shift is zero.
pub fn make_whole(sites: &[[f64; 2]], region: PlaneBox, bond_length: f64) -> Result<Joined> {
    let n = sites.len();
    let PlaneBox::Periodic { lx, ly } = region else {
        return Ok(Joined::Whole(vec![[0.0; 2]; n]));
    };
    let wrapped: Vec<[f64; 2]> = sites.iter().map(|&s| region.wrap_point(s)).collect();
    let list =
        NeighborQuery::new(&wrapped, region)?.neighbors(NeighborRule::Ball { r: bond_length })?;
    // The image of member m nearest `at`, as its shift.
    let shift_towards = |m: usize, at: [f64; 2]| {
        [
            lx * ((at[0] - sites[m][0]) / lx).round(),
            ly * ((at[1] - sites[m][1]) / ly).round(),
        ]
    };
    let mut shifts: Vec<Option<[f64; 2]>> = vec![None; n];
    let placed = |shifts: &[Option<[f64; 2]>], m: usize| {
        shifts[m].map(|s| [sites[m][0] + s[0], sites[m][1] + s[1]])
    };
    let mut spans = [false; 2];
    let mut queue = VecDeque::new();
    for root in 0..n {
        if shifts[root].is_some() {
            continue;
        }
        // A part with no bond to the placed members: the image nearest the nearest one.
        let nearest = (0..n)
            .filter_map(|m| placed(&shifts, m))
            .map(|p| {
                let d = region.delta(p, sites[root]);
                (d[0].hypot(d[1]), [p[0] + d[0], p[1] + d[1]])
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        shifts[root] = Some(nearest.map_or([0.0; 2], |(_, at)| shift_towards(root, at)));
        queue.push_back(root);
        while let Some(i) = queue.pop_front() {
            let p = placed(&shifts, i).expect("queued members are placed");
            for b in list.bonds(i) {
                let j = b.j as usize;
                let want = [p[0] + b.delta[0], p[1] + b.delta[1]];
                match placed(&shifts, j) {
                    None => {
                        shifts[j] = Some(shift_towards(j, want));
                        queue.push_back(j);
                    }
                    Some(q) => {
                        spans[0] |= (q[0] - want[0]).abs() > 0.5 * lx;
                        spans[1] |= (q[1] - want[1]).abs() > 0.5 * ly;
                    }
                }
            }
        }
    }
    Ok(if spans[0] || spans[1] {
        Joined::Spans {
            x: spans[0],
            y: spans[1],
        }
    } else {
        Joined::Whole(
            shifts
                .into_iter()
                .map(|s| s.expect("every member is placed"))
                .collect(),
        )
    })
}

/// Which rigid motion [`remove_rigid_motion`] removes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// Translation and rotation (a crystallite made whole).
    DriftAndRotation,
    /// Translation only (a crystallite that spans the periodic box).
    Drift,
}

/// One crystallite's positions with its rigid motion removed.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidFit {
    /// x_m(t), member-major: `relative[m][t]`, about the centroid, in the reference
    /// orientation.
    pub relative: Vec<Vec<[f64; 2]>>,
    /// Time average of the centroid c(t).
    pub mean_centroid: [f64; 2],
    /// Largest |θ(t) − θ(0)| over the window, rad.
    pub max_rotation: f64,
    /// Largest |c(t) − c(0)| over the window, length units of the positions.
    pub max_drift: f64,
}

/// Removes the rigid translation and, with [`Motion::DriftAndRotation`], the rotation
/// of a crystallite whose members' unwrapped positions, made whole, are `at(m, t)` (see
/// the module docs).
pub fn remove_rigid_motion(
    members: usize,
    frames: usize,
    motion: Motion,
    at: impl Fn(usize, usize) -> [f64; 2] + Sync,
) -> RigidFit {
    let n = members as f64;
    let centroid: Vec<[f64; 2]> = (0..frames)
        .map(|t| {
            let s = (0..members).fold([0.0; 2], |a, m| {
                let p = at(m, t);
                [a[0] + p[0], a[1] + p[1]]
            });
            [s[0] / n, s[1] / n]
        })
        .collect();
    let shape: Vec<Vec<[f64; 2]>> = (0..members)
        .into_par_iter()
        .map(|m| {
            (0..frames)
                .map(|t| {
                    let p = at(m, t);
                    [p[0] - centroid[t][0], p[1] - centroid[t][1]]
                })
                .collect()
        })
        .collect();
    let mut reference: Vec<[f64; 2]> = shape.iter().map(|y| y[0]).collect();
    let mut theta = vec![0.0; frames];
    let mut relative = shape.clone();
    let passes = match motion {
        Motion::DriftAndRotation => 4,
        Motion::Drift => 0,
    };
    for _ in 0..passes {
        theta = (0..frames)
            .into_par_iter()
            .map(|t| {
                let (cross, dot) = (0..members).fold((0.0, 0.0), |(c, d), m| {
                    let (r, y) = (reference[m], shape[m][t]);
                    (c + r[0] * y[1] - r[1] * y[0], d + r[0] * y[0] + r[1] * y[1])
                });
                cross.atan2(dot)
            })
            .collect();
        relative = shape
            .par_iter()
            .map(|y| {
                y.iter()
                    .zip(&theta)
                    .map(|(p, &th)| {
                        let (s, c) = th.sin_cos();
                        [c * p[0] + s * p[1], -s * p[0] + c * p[1]]
                    })
                    .collect()
            })
            .collect();
        reference = relative.iter().map(|x| mean(x)).collect();
    }
    let max_rotation = theta
        .iter()
        .map(|th| (th - theta[0]).abs())
        .fold(0.0, f64::max);
    let max_drift = centroid
        .iter()
        .map(|c| (c[0] - centroid[0][0]).hypot(c[1] - centroid[0][1]))
        .fold(0.0, f64::max);
    RigidFit {
        relative,
        mean_centroid: mean(&centroid),
        max_rotation,
        max_drift,
    }
}

/// Mean of a non-empty list of points.
pub(crate) fn mean(points: &[[f64; 2]]) -> [f64; 2] {
    let s = points
        .iter()
        .fold([0.0; 2], |a, p| [a[0] + p[0], a[1] + p[1]]);
    let n = points.len() as f64;
    [s[0] / n, s[1] / n]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_split_and_a_merge_are_recorded_and_membership_follows_the_majority() {
        // Six particles; frames 0-1 one cluster, frames 2-3 split into {0,1,2} and
        // {3,4,5}, frame 4 one cluster again (its cluster index changes: 7).
        let cluster = |t: usize, m: usize| -> Option<u32> {
            match t {
                0 | 1 => Some(0),
                2 | 3 => Some(if m < 3 { 0 } else { 1 }),
                _ => Some(7),
            }
        };
        let tr = track(5, 6, 2, cluster);
        assert_eq!(
            tr.events,
            vec![
                CrystalliteEvent {
                    frame: 2,
                    kind: EventKind::Split,
                    from: 0,
                    into: 1
                },
                CrystalliteEvent {
                    frame: 4,
                    kind: EventKind::Merge,
                    from: 1,
                    into: 0
                },
            ]
        );
        // Members 3-5 were in crystallite 0 in frames 0, 1, 4 and in 1 in frames 2, 3.
        assert_eq!(tr.crystallite, vec![Some(0); 6]);
    }

    #[test]
    fn fragments_below_the_minimum_size_do_not_relabel() {
        // Particle 5 is cut off alone in frame 1, then not square in frame 2.
        let cluster = |t: usize, m: usize| -> Option<u32> {
            match (t, m) {
                (1, 5) => Some(3),
                (2, 5) => None,
                _ => Some(0),
            }
        };
        let tr = track(3, 6, 2, cluster);
        assert!(tr.events.is_empty(), "{:?}", tr.events);
        assert_eq!(tr.crystallite, vec![Some(0); 6]);
    }

    /// Sites of an n × m square lattice of spacing 1 from `origin`, unwrapped in time
    /// as the accumulator would have them: each at the image given by `image(site)`.
    fn lattice(
        n: usize,
        m: usize,
        origin: [f64; 2],
        image: impl Fn([f64; 2]) -> [f64; 2],
    ) -> Vec<[f64; 2]> {
        (0..n * m)
            .map(|k| image([origin[0] + (k % n) as f64, origin[1] + (k / n) as f64]))
            .collect()
    }

    #[test]
    fn a_crystallite_split_by_the_boundary_is_made_whole() {
        let region = PlaneBox::periodic(20.0, 16.0).unwrap();
        // 6 × 5 sites from x = 17: those past x = 20 sit at their wrapped image, and the
        // member order mixes the two halves.
        let sites = lattice(6, 5, [17.0, 3.0], |p| region.wrap_point(p));
        let Joined::Whole(shifts) = make_whole(&sites, region, 1.2).unwrap() else {
            panic!("a patch smaller than the box is made whole");
        };
        let whole: Vec<[f64; 2]> = sites
            .iter()
            .zip(&shifts)
            .map(|(p, s)| [p[0] + s[0], p[1] + s[1]])
            .collect();
        let expected = lattice(6, 5, [17.0, 3.0], |p| p);
        for (w, e) in whole.iter().zip(&expected) {
            // Whole up to one common image of the first member's.
            assert!(
                (w[0] - e[0]).abs() < 1e-12 && (w[1] - e[1]).abs() < 1e-12,
                "{w:?} vs {e:?}"
            );
        }
        assert!(shifts.iter().any(|s| s[0] == 20.0) && shifts.iter().all(|s| s[1] == 0.0));
    }

    #[test]
    fn a_part_without_bonds_joins_at_the_image_nearest_the_rest() {
        let region = PlaneBox::periodic(20.0, 20.0).unwrap();
        let mut sites = lattice(3, 3, [18.5, 5.0], |p| region.wrap_point(p));
        // Two sites 1.5 spacings beyond the patch's right edge, across the boundary.
        sites.push([2.0, 5.0]);
        sites.push([2.0, 6.0]);
        let Joined::Whole(shifts) = make_whole(&sites, region, 1.2).unwrap() else {
            panic!("made whole");
        };
        let x = |m: usize| sites[m][0] + shifts[m][0];
        assert_eq!(x(9) - x(0), 3.5);
        assert_eq!(x(10), x(9));
    }

    #[test]
    fn a_crystallite_wound_around_the_box_spans_it() {
        let region = PlaneBox::periodic(10.0, 12.0).unwrap();
        // A stripe across the whole box in x, 4 rows high; and the box filled.
        let stripe = lattice(10, 4, [0.5, 2.0], |p| p);
        assert_eq!(
            make_whole(&stripe, region, 1.2).unwrap(),
            Joined::Spans { x: true, y: false }
        );
        let full = lattice(10, 12, [0.5, 0.5], |p| p);
        assert_eq!(
            make_whole(&full, region, 1.2).unwrap(),
            Joined::Spans { x: true, y: true }
        );
        // On a plate nothing has images.
        let plate = PlaneBox::disk(30.0).unwrap();
        let patch = lattice(4, 4, [-2.0, -2.0], |p| p);
        assert_eq!(
            make_whole(&patch, plate, 1.2).unwrap(),
            Joined::Whole(vec![[0.0; 2]; 16])
        );
    }

    #[test]
    fn drift_alone_leaves_the_rotation() {
        let shape: Vec<[f64; 2]> = (0..9)
            .map(|k| [(k % 3) as f64 - 1.0, (k / 3) as f64 - 1.0])
            .collect();
        let at = |m: usize, t: usize| {
            let (s, c) = (0.1 * t as f64).sin_cos();
            let p = shape[m];
            [c * p[0] - s * p[1] + t as f64, s * p[0] + c * p[1]]
        };
        let fit = remove_rigid_motion(9, 3, Motion::Drift, at);
        assert_eq!(fit.max_rotation, 0.0);
        assert!((fit.max_drift - 2.0).abs() < 1e-12);
        // The corner's position about the centroid still turns.
        let corner = &fit.relative[0];
        assert!((corner[2][0] - at(0, 2)[0] + 2.0).abs() < 1e-12);
        assert!((corner[2][0] - corner[0][0]).abs() > 0.1);
    }

    #[test]
    fn rigid_rotation_and_translation_are_removed_exactly() {
        let shape: Vec<[f64; 2]> = (0..25)
            .map(|k| [(k % 5) as f64 - 2.0, (k / 5) as f64 - 2.0])
            .collect();
        let at = |m: usize, t: usize| {
            let (s, c) = (0.03 * t as f64).sin_cos();
            let p = shape[m];
            [
                c * p[0] - s * p[1] + 0.4 * t as f64 + 10.0,
                s * p[0] + c * p[1] - 0.1 * t as f64,
            ]
        };
        let fit = remove_rigid_motion(25, 11, Motion::DriftAndRotation, at);
        for x in &fit.relative {
            for p in x {
                assert!((p[0] - x[0][0]).abs() < 1e-12 && (p[1] - x[0][1]).abs() < 1e-12);
            }
        }
        assert!((fit.max_rotation - 0.3).abs() < 1e-12);
        assert!((fit.max_drift - (4.0f64.powi(2) + 1.0).sqrt()).abs() < 1e-12);
        assert!((fit.mean_centroid[0] - 12.0).abs() < 1e-12);
    }
}
