//! The plate seen from above: a periodic rectangle or a circular plate, as a small
//! copyable value with inline minimum-image arithmetic for inner loops.
//!
//! Conventions follow the simulator: a periodic box is `[0, lx) × [0, ly)`, a circular
//! plate is centred on the origin. Lengths are in the frame's units (metres for runs).

use crate::error::{Error, Result, positive};

/// The in-plane region the particles live in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlaneBox {
    /// Periodic in x and y with these side lengths.
    Periodic { lx: f64, ly: f64 },
    /// A circular plate of this diameter centred on the origin, no periodic images.
    Disk { diameter: f64 },
}

impl PlaneBox {
    /// A periodic box; both sides must be finite and positive.
    pub fn periodic(lx: f64, ly: f64) -> Result<Self> {
        Ok(Self::Periodic {
            lx: positive("box lx", lx)?,
            ly: positive("box ly", ly)?,
        })
    }

    /// A circular plate centred on the origin.
    pub fn disk(diameter: f64) -> Result<Self> {
        Ok(Self::Disk {
            diameter: positive("plate diameter", diameter)?,
        })
    }

    /// Re-checks a value built directly from the enum variants.
    pub fn validate(self) -> Result<Self> {
        match self {
            Self::Periodic { lx, ly } => Self::periodic(lx, ly),
            Self::Disk { diameter } => Self::disk(diameter),
        }
    }

    /// Plate area A_p.
    pub fn area(self) -> f64 {
        match self {
            Self::Periodic { lx, ly } => lx * ly,
            Self::Disk { diameter } => std::f64::consts::PI * diameter * diameter / 4.0,
        }
    }

    /// Whether the box has periodic images.
    pub fn is_periodic(self) -> bool {
        matches!(self, Self::Periodic { .. })
    }

    /// The largest radius up to which minimum-image distances are unique: half the
    /// smaller side of a periodic box, unbounded for a plate.
    pub fn max_unique_radius(self) -> f64 {
        match self {
            Self::Periodic { lx, ly } => 0.5 * lx.min(ly),
            Self::Disk { .. } => f64::INFINITY,
        }
    }

    /// Minimum-image form of a separation vector (identity without periodic images).
    #[inline]
    pub fn wrap_delta(self, d: [f64; 2]) -> [f64; 2] {
        match self {
            Self::Periodic { lx, ly } => [
                d[0] - lx * (d[0] / lx).round(),
                d[1] - ly * (d[1] / ly).round(),
            ],
            Self::Disk { .. } => d,
        }
    }

    /// Minimum-image separation `b − a`.
    #[inline]
    pub fn delta(self, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        self.wrap_delta([b[0] - a[0], b[1] - a[1]])
    }

    /// A point mapped into the primary box `[0, lx) × [0, ly)` (identity on a plate).
    #[inline]
    pub fn wrap_point(self, p: [f64; 2]) -> [f64; 2] {
        match self {
            Self::Periodic { lx, ly } => [wrap_coordinate(p[0], lx), wrap_coordinate(p[1], ly)],
            Self::Disk { .. } => p,
        }
    }

    /// The same box seen after rotating the plane by 90°: sides swapped.
    pub fn rotated_quarter(self) -> Self {
        match self {
            Self::Periodic { lx, ly } => Self::Periodic { lx: ly, ly: lx },
            disk => disk,
        }
    }

    /// Checks that a projected position is inside the region (always true when periodic).
    pub(crate) fn check_inside(self, index: usize, p: [f64; 2]) -> Result<()> {
        if let Self::Disk { diameter } = self {
            let radius = diameter / 2.0;
            let distance = p[0].hypot(p[1]);
            // A particle touching the side wall has its centre σ/2 inside, so any
            // centre beyond the rim (allowing for f32 storage) is corrupt data.
            if distance > radius * (1.0 + 1e-6) {
                return Err(Error::OutsidePlate {
                    index,
                    distance,
                    radius,
                });
            }
        }
        Ok(())
    }
}

/// `x` mapped into `[0, l)`; robust against `x` landing exactly on `l` after rounding.
#[inline]
fn wrap_coordinate(x: f64, l: f64) -> f64 {
    let w = x - l * (x / l).floor();
    if w >= l { 0.0 } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn minimum_image_is_shortest_and_equivalent(
            lx in 0.5f64..50.0, ly in 0.5f64..50.0, dx in -200.0f64..200.0, dy in -200.0f64..200.0,
        ) {
            let b = PlaneBox::periodic(lx, ly).unwrap();
            let w = b.wrap_delta([dx, dy]);
            prop_assert!(w[0].abs() <= 0.5 * lx * (1.0 + 1e-12));
            prop_assert!(w[1].abs() <= 0.5 * ly * (1.0 + 1e-12));
            let nx = (dx - w[0]) / lx;
            let ny = (dy - w[1]) / ly;
            prop_assert!((nx - nx.round()).abs() < 1e-9);
            prop_assert!((ny - ny.round()).abs() < 1e-9);
        }

        #[test]
        fn wrapped_points_lie_in_the_primary_box(lx in 0.5f64..50.0, x in -1e3f64..1e3) {
            let b = PlaneBox::periodic(lx, lx).unwrap();
            let p = b.wrap_point([x, -x]);
            prop_assert!((0.0..lx).contains(&p[0]) && (0.0..lx).contains(&p[1]));
        }
    }

    #[test]
    fn plate_has_no_images_and_rejects_outside_points() {
        let b = PlaneBox::disk(10.0).unwrap();
        assert_eq!(b.wrap_delta([7.0, -9.0]), [7.0, -9.0]);
        assert!((b.area() - 25.0 * std::f64::consts::PI).abs() < 1e-12);
        assert!(b.check_inside(0, [4.9, 0.0]).is_ok());
        assert!(matches!(
            b.check_inside(3, [4.0, 4.0]),
            Err(Error::OutsidePlate { index: 3, .. })
        ));
    }

    #[test]
    fn bad_boxes_are_refused() {
        assert!(PlaneBox::periodic(0.0, 1.0).is_err());
        assert!(PlaneBox::periodic(1.0, f64::NAN).is_err());
        assert!(PlaneBox::disk(-1.0).is_err());
    }
}
