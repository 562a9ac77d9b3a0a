//! Per-contact history, keyed by particle ids: how the engine's slot-indexed copies
//! (one vector per neighbor-list entry, three per particle for the walls) are carried
//! through a neighbor-list rebuild, a re-sort of the particles in memory, and a
//! checkpoint.
//!
//! A pair's two ends keep copies that are exact negations (see `contact::spring`), so
//! only the copy of the lower id's end is carried; the other is restored as its
//! negation, which is exact. A zero vector is the state of a fresh contact, so only
//! non-zero vectors are carried: an absent one and a zero one are the same.

use crate::neighbors::{INDEX_MASK, NeighborList};

/// One particle's 3-vector.
pub type V3 = [f64; 3];

/// Which wall a wall contact's history belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Wall {
    Bottom = 0,
    Top = 1,
    Side = 2,
}

impl Wall {
    pub const ALL: [Wall; 3] = [Wall::Bottom, Wall::Top, Wall::Side];

    /// The archive's code of the wall.
    pub fn code(self) -> u8 {
        self as u8
    }

    pub fn from_code(code: u8) -> Option<Wall> {
        Wall::ALL.get(code as usize).copied()
    }
}

/// The history of one pair contact: the lower id first, and that end's vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairHistory {
    pub ids: [u32; 2],
    pub value: V3,
}

/// The history of one particle's contact with a wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallHistory {
    pub id: u32,
    pub wall: Wall,
    pub value: V3,
}

/// Every live contact history of an engine, in increasing ids.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct History {
    pub pairs: Vec<PairHistory>,
    pub walls: Vec<WallHistory>,
}

impl History {
    /// The archive message of this history at `step` (time `time`).
    pub fn to_message(&self, time: f64, step: u64) -> schemas::ContactHistory {
        schemas::ContactHistory {
            time,
            step,
            pair_ids: self.pairs.iter().flat_map(|p| p.ids).collect(),
            pair_history: self.pairs.iter().flat_map(|p| p.value).collect(),
            wall_ids: self.walls.iter().map(|w| w.id).collect(),
            walls: self.walls.iter().map(|w| w.wall.code()).collect(),
            wall_history: self.walls.iter().flat_map(|w| w.value).collect(),
        }
    }

    /// The history a message holds, for a run of `count` particles; refuses lengths that
    /// do not match, ids out of range or not in order, unknown wall codes and values that
    /// are not finite, each with what was found.
    pub fn from_message(m: &schemas::ContactHistory, count: usize) -> Result<History, String> {
        let pairs = m.pair_ids.len() / 2;
        let walls = m.wall_ids.len();
        if m.pair_ids.len() != 2 * pairs
            || m.pair_history.len() != 3 * pairs
            || m.walls.len() != walls
            || m.wall_history.len() != 3 * walls
        {
            return Err(format!(
                "its contact history (step {}) holds {} pair ids, {} pair values, {} wall ids, {} wall codes and {} wall values; pairs need 2 ids and 3 values each, wall contacts 1 id, 1 code and 3 values",
                m.step,
                m.pair_ids.len(),
                m.pair_history.len(),
                walls,
                m.walls.len(),
                m.wall_history.len()
            ));
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let value = |v: &[f64], k: usize| [v[3 * k], v[3 * k + 1], v[3 * k + 2]];
        let mut out = History::default();
        for k in 0..pairs {
            let ids = [m.pair_ids[2 * k], m.pair_ids[2 * k + 1]];
            let v = value(&m.pair_history, k);
            if !(ids[0] < ids[1] && (ids[1] as usize) < count && finite(&v)) {
                return Err(format!(
                    "its contact history (step {}) has pair {k} = ids {ids:?} with {v:?}; a pair names two ids below {count}, the lower first, with finite values",
                    m.step
                ));
            }
            out.pairs.push(PairHistory { ids, value: v });
        }
        for k in 0..walls {
            let (id, code) = (m.wall_ids[k], m.walls[k]);
            let v = value(&m.wall_history, k);
            match Wall::from_code(code) {
                Some(wall) if (id as usize) < count && finite(&v) => {
                    out.walls.push(WallHistory { id, wall, value: v })
                }
                _ => {
                    return Err(format!(
                        "its contact history (step {}) has wall contact {k} = id {id}, wall code {code}, {v:?}; ids run below {count}, wall codes are 0 (bottom), 1 (top), 2 (side), values are finite",
                        m.step
                    ));
                }
            }
        }
        Ok(out)
    }
}

/// The non-zero pair histories of `list` (whose entry e holds `pair[e]`), slots named by
/// `ids`, sorted by ids.
pub fn collect_pairs(ids: &[u32], list: &NeighborList, pair: &[V3]) -> Vec<PairHistory> {
    let mut out = Vec::new();
    for (i, row) in list.offsets.windows(2).enumerate() {
        for e in row[0] as usize..row[1] as usize {
            let j = (list.neighbors[e] & INDEX_MASK) as usize;
            if ids[i] < ids[j] && pair[e] != [0.0; 3] {
                out.push(PairHistory {
                    ids: [ids[i], ids[j]],
                    value: pair[e],
                });
            }
        }
    }
    out.sort_unstable_by_key(|p| p.ids);
    out
}

/// The non-zero wall histories of the particles in `ids`'s slots, sorted by id and wall.
pub fn collect_walls(ids: &[u32], walls: &[[V3; 3]]) -> Vec<WallHistory> {
    let mut out = Vec::new();
    for (slot, w) in walls.iter().enumerate() {
        for wall in Wall::ALL {
            let value = w[wall as usize];
            if value != [0.0; 3] {
                out.push(WallHistory {
                    id: ids[slot],
                    wall,
                    value,
                });
            }
        }
    }
    out.sort_unstable_by_key(|w| (w.id, w.wall));
    out
}

/// Where slot `i`'s row of `list` holds slot `j`, if it does (rows are sorted by index).
pub(crate) fn entry(list: &NeighborList, i: usize, j: usize) -> Option<usize> {
    let (lo, hi) = (list.offsets[i] as usize, list.offsets[i + 1] as usize);
    list.neighbors[lo..hi]
        .binary_search_by_key(&(j as u32), |e| e & INDEX_MASK)
        .ok()
        .map(|k| lo + k)
}

/// Slot of each id.
fn slots(ids: &[u32]) -> Vec<usize> {
    let mut slot_of = vec![0; ids.len()];
    for (slot, &id) in ids.iter().enumerate() {
        slot_of[id as usize] = slot;
    }
    slot_of
}

/// The per-entry vectors of `list` holding `carried` (both ends of each pair); zero
/// elsewhere. A carried pair that the list does not hold is dropped: it is farther apart
/// than the listing distance, so it is not in contact.
pub fn pair_slots(ids: &[u32], list: &NeighborList, carried: &[PairHistory]) -> Vec<V3> {
    let mut out = vec![[0.0; 3]; list.neighbors.len()];
    if carried.is_empty() {
        return out;
    }
    let slot_of = slots(ids);
    for p in carried {
        let (i, j) = (slot_of[p.ids[0] as usize], slot_of[p.ids[1] as usize]);
        if let (Some(a), Some(b)) = (entry(list, i, j), entry(list, j, i)) {
            out[a] = p.value;
            out[b] = [-p.value[0], -p.value[1], -p.value[2]];
        }
    }
    out
}

/// The per-slot wall vectors holding `carried`; zero elsewhere.
pub fn wall_slots(ids: &[u32], carried: &[WallHistory]) -> Vec<[V3; 3]> {
    let mut out = vec![[[0.0; 3]; 3]; ids.len()];
    let slot_of = slots(ids);
    for w in carried {
        out[slot_of[w.id as usize]][w.wall as usize] = w.value;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::PeriodicBox;

    /// Carrying pair histories through a re-sort and a rebuild from other positions keeps
    /// each pair's vector on its ids, with the mirrored copy negated.
    #[test]
    fn pair_history_follows_the_ids_through_a_resort() {
        let side = PeriodicBox::new(10.0, 10.0);
        let x = [1.0, 1.5, 5.0, 5.4];
        let y = [1.0, 1.0, 5.0, 5.0];
        let mut list = NeighborList::default();
        list.build(&side, &x, &y, 1.2);
        let ids = [0u32, 1, 2, 3];
        let mut pair = vec![[0.0; 3]; list.neighbors.len()];
        for (i, row) in list.offsets.windows(2).enumerate() {
            for e in row[0] as usize..row[1] as usize {
                let j = (list.neighbors[e] & INDEX_MASK) as usize;
                let s = if i < j { 1.0 } else { -1.0 };
                pair[e] = [s * (i + j) as f64, s, 0.0];
            }
        }
        let carried = collect_pairs(&ids, &list, &pair);
        assert_eq!(carried.len(), 2);
        // Reverse the memory order and rebuild.
        let ids2 = [3u32, 2, 1, 0];
        let (x2, y2): (Vec<f64>, Vec<f64>) = (0..4).rev().map(|k| (x[k], y[k])).unzip();
        let mut list2 = NeighborList::default();
        list2.build(&side, &x2, &y2, 1.2);
        let pair2 = pair_slots(&ids2, &list2, &carried);
        assert_eq!(collect_pairs(&ids2, &list2, &pair2), carried);
        // Slot 0 is id 3, whose partner id 2 (slot 1) is the lower id: it holds the negation.
        let e = entry(&list2, 0, 1).unwrap();
        assert_eq!(pair2[e], [-5.0, -1.0, -0.0]);
        let walls = wall_slots(
            &ids2,
            &[WallHistory {
                id: 1,
                wall: Wall::Top,
                value: [1.0, 2.0, 0.0],
            }],
        );
        assert_eq!(walls[2][1], [1.0, 2.0, 0.0]);
        assert_eq!(collect_walls(&ids2, &walls).len(), 1);
    }
    /// The archive message round-trips, and a damaged one is refused with what is wrong.
    #[test]
    fn the_message_round_trips_and_damaged_ones_are_refused() {
        let h = History {
            pairs: vec![PairHistory {
                ids: [1, 4],
                value: [1e-6, -2e-6, 0.0],
            }],
            walls: vec![WallHistory {
                id: 3,
                wall: Wall::Side,
                value: [0.0, 5e-7, 0.0],
            }],
        };
        let m = h.to_message(0.5, 50);
        assert_eq!(History::from_message(&m, 5), Ok(h));
        let refused = |edit: &dyn Fn(&mut schemas::ContactHistory), want: &str| {
            let mut bad = m.clone();
            edit(&mut bad);
            let err = History::from_message(&bad, 5).unwrap_err();
            assert!(err.contains(want), "{err}");
        };
        refused(&|b| b.pair_history.truncate(2), "2 pair ids, 2 pair values");
        refused(&|b| b.pair_ids = vec![4, 1], "ids [4, 1]");
        refused(&|b| b.pair_ids = vec![1, 5], "below 5");
        refused(&|b| b.walls = vec![3], "wall code 3");
        refused(&|b| b.wall_history[1] = f64::NAN, "NaN");
    }
}
