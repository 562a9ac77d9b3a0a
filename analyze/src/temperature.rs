//! Granular temperature of a group of particles, per component, about the group's
//! mean velocity (docs/physics.md §5):
//!
//! T_xy = m ⟨(v_x − v̄_x)² + (v_y − v̄_y)²⟩ / 2,   T_z = m ⟨(v_z − v̄_z)²⟩,
//!
//! v̄ the group mean, so the layer's vertical centre-of-mass motion (driven by the
//! plates) is not counted as heat. Units: mass × velocity² (J for SI runs). Both means
//! are taken over the group in index order in one thread, so the value does not depend
//! on the thread count.
//!
//! A group of fewer than [`MIN_PARTICLES`] particles has no temperature (`None`, a null
//! in the tables), never 0: one particle about its own mean velocity would be a
//! temperature of exactly 0.

/// The fewest particles (or particle samples, in a bin of the edge profile) a mean over
/// particles is given for; over fewer, it is null.
pub const MIN_PARTICLES: usize = 10;

/// Temperature of one group of particles in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupTemperature {
    /// Number of particles in the group.
    pub count: usize,
    /// In-plane temperature T_xy.
    pub t_xy: f64,
    /// Vertical temperature T_z.
    pub t_z: f64,
    /// The group's mean velocity v̄.
    pub mean_velocity: [f64; 3],
}

/// Mean velocity of the selected particles; `None` for an empty selection.
pub fn mean_velocity(
    velocities: &[[f64; 3]],
    selected: impl Fn(usize) -> bool,
) -> Option<[f64; 3]> {
    let mut sum = [0.0; 3];
    let mut count = 0usize;
    for (i, v) in velocities.iter().enumerate() {
        if selected(i) {
            for d in 0..3 {
                sum[d] += v[d];
            }
            count += 1;
        }
    }
    (count > 0).then(|| sum.map(|s| s / count as f64))
}

/// Temperature of the particles with `selected(i)`; `None` for a group of fewer than
/// [`MIN_PARTICLES`].
pub fn group_temperature(
    velocities: &[[f64; 3]],
    mass: f64,
    selected: impl Fn(usize) -> bool,
) -> Option<GroupTemperature> {
    let mean = mean_velocity(velocities, &selected)?;
    let (mut sxy, mut sz, mut count) = (0.0, 0.0, 0usize);
    for (i, v) in velocities.iter().enumerate() {
        if selected(i) {
            let d = [v[0] - mean[0], v[1] - mean[1], v[2] - mean[2]];
            sxy += d[0] * d[0] + d[1] * d[1];
            sz += d[2] * d[2];
            count += 1;
        }
    }
    if count < MIN_PARTICLES {
        return None;
    }
    let n = count as f64;
    Some(GroupTemperature {
        count,
        t_xy: 0.5 * mass * sxy / n,
        t_z: mass * sz / n,
        mean_velocity: mean,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temperature_ignores_the_common_motion() {
        // Ten pairs of particles moving apart in x on top of a common drift (3, −1, 2).
        let v = [[4.0, -1.0, 2.5], [2.0, -1.0, 1.5]].repeat(5);
        let t = group_temperature(&v, 2.0, |_| true).unwrap();
        assert_eq!(t.count, 10);
        assert!((t.t_xy - 0.5 * 2.0 * 1.0).abs() < 1e-15);
        assert!((t.t_z - 2.0 * 0.25).abs() < 1e-15);
        assert_eq!(t.mean_velocity, [3.0, -1.0, 2.0]);
        assert!(group_temperature(&v, 1.0, |_| false).is_none());
    }

    #[test]
    fn a_group_of_fewer_than_ten_particles_has_no_temperature() {
        let v: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 0.0, -(i as f64)]).collect();
        // One particle about its own mean would be exactly 0: it is None instead.
        assert_eq!(group_temperature(&v, 1.0, |i| i == 3), None);
        assert_eq!(group_temperature(&v, 1.0, |i| i < 9), None);
        let ten = group_temperature(&v, 1.0, |_| true).unwrap();
        assert_eq!(ten.count, MIN_PARTICLES);
        assert!(ten.t_xy > 0.0 && ten.t_z > 0.0);
    }
}
