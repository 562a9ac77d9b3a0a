//! Side boundaries: a periodic x–y box (minimum image, wrapping) or a circular side
//! wall. The engine is generic over [`Side`], so a periodic scene never tests a wall.

/// A side boundary as the force loop sees it.
pub trait Side: Copy + Send + Sync + 'static {
    /// Whether particles can touch a side wall.
    const WALL: bool;
    /// Whether separations need periodic images.
    const PERIODIC: bool;
    /// Minimum-image separation and its image code: the true separation is
    /// `(dx, dy) + shift_table()[code]`.
    fn image(&self, dx: f64, dy: f64) -> (f64, f64, u32);
    /// In-plane shift of each image code.
    fn shift_table(&self) -> [[f64; 2]; 9];
    /// In-plane separation of two positions (minimum image when periodic).
    fn separation(&self, dx: f64, dy: f64) -> (f64, f64);
    /// Maps a position back into the primary cell.
    fn wrap(&self, x: f64, y: f64) -> (f64, f64);
    /// The rectangle the cell grid covers: (x0, y0, width, height, periodic).
    fn grid_extent(&self) -> (f64, f64, f64, f64, bool);
    /// Overlap and inward unit normal of a sphere of radius `r` at (x, y) with the
    /// side wall, when touching.
    fn wall_contact(&self, x: f64, y: f64, r: f64) -> Option<(f64, [f64; 2])>;
    /// Whether (x, y) lies inside the container.
    fn contains(&self, x: f64, y: f64) -> bool;
}

/// Periodic box [0, lx) × [0, ly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicBox {
    pub lx: f64,
    pub ly: f64,
    half_x: f64,
    half_y: f64,
}

impl PeriodicBox {
    pub fn new(lx: f64, ly: f64) -> Self {
        PeriodicBox {
            lx,
            ly,
            half_x: lx / 2.0,
            half_y: ly / 2.0,
        }
    }
}

#[inline(always)]
fn minimum_image(d: f64, l: f64, half: f64) -> f64 {
    if d > half {
        d - l
    } else if d < -half {
        d + l
    } else {
        d
    }
}

#[inline(always)]
fn wrap_into(x: f64, l: f64) -> f64 {
    if x >= l {
        let w = x - l;
        // Guard the rounding case x − l == l (and far flyers, which the run checks catch).
        if w >= l { x.rem_euclid(l) } else { w }
    } else if x < 0.0 {
        let w = x + l;
        if w >= l || w < 0.0 {
            x.rem_euclid(l).min(l.next_down())
        } else {
            w
        }
    } else {
        x
    }
}

#[inline(always)]
fn image_1d(d: f64, l: f64, half: f64) -> (f64, u32) {
    if d > half {
        (d - l, 0)
    } else if d < -half {
        (d + l, 2)
    } else {
        (d, 1)
    }
}

impl Side for PeriodicBox {
    const WALL: bool = false;
    const PERIODIC: bool = true;
    #[inline(always)]
    fn image(&self, dx: f64, dy: f64) -> (f64, f64, u32) {
        let (x, cx) = image_1d(dx, self.lx, self.half_x);
        let (y, cy) = image_1d(dy, self.ly, self.half_y);
        (x, y, cx + 3 * cy)
    }
    fn shift_table(&self) -> [[f64; 2]; 9] {
        let s = [-self.lx, 0.0, self.lx];
        let t = [-self.ly, 0.0, self.ly];
        std::array::from_fn(|c| [s[c % 3], t[c / 3]])
    }
    #[inline(always)]
    fn separation(&self, dx: f64, dy: f64) -> (f64, f64) {
        (
            minimum_image(dx, self.lx, self.half_x),
            minimum_image(dy, self.ly, self.half_y),
        )
    }
    #[inline(always)]
    fn wrap(&self, x: f64, y: f64) -> (f64, f64) {
        (wrap_into(x, self.lx), wrap_into(y, self.ly))
    }
    fn grid_extent(&self) -> (f64, f64, f64, f64, bool) {
        (0.0, 0.0, self.lx, self.ly, true)
    }
    #[inline(always)]
    fn wall_contact(&self, _: f64, _: f64, _: f64) -> Option<(f64, [f64; 2])> {
        None
    }
    fn contains(&self, x: f64, y: f64) -> bool {
        (0.0..self.lx).contains(&x) && (0.0..self.ly).contains(&y)
    }
}

/// Circular side wall of radius `radius`, centred on the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircularWall {
    pub radius: f64,
}

impl Side for CircularWall {
    const WALL: bool = true;
    const PERIODIC: bool = false;
    #[inline(always)]
    fn image(&self, dx: f64, dy: f64) -> (f64, f64, u32) {
        (dx, dy, 4)
    }
    fn shift_table(&self) -> [[f64; 2]; 9] {
        [[0.0; 2]; 9]
    }
    #[inline(always)]
    fn separation(&self, dx: f64, dy: f64) -> (f64, f64) {
        (dx, dy)
    }
    #[inline(always)]
    fn wrap(&self, x: f64, y: f64) -> (f64, f64) {
        (x, y)
    }
    fn grid_extent(&self) -> (f64, f64, f64, f64, bool) {
        (
            -self.radius,
            -self.radius,
            2.0 * self.radius,
            2.0 * self.radius,
            false,
        )
    }
    #[inline(always)]
    fn wall_contact(&self, x: f64, y: f64, r: f64) -> Option<(f64, [f64; 2])> {
        let d2 = x * x + y * y;
        let reach = self.radius - r;
        if d2 <= reach * reach {
            return None;
        }
        let d = d2.sqrt();
        let overlap = d - reach;
        Some((overlap, [-x / d, -y / d]))
    }
    fn contains(&self, x: f64, y: f64) -> bool {
        x * x + y * y <= self.radius * self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_stays_in_box() {
        let b = PeriodicBox::new(2.0, 3.0);
        for x in [-4.1, -2.0, -1e-17, 0.0, 1.999_999, 2.0, 2.5, 5.9] {
            let (w, _) = b.wrap(x, 0.0);
            assert!((0.0..2.0).contains(&w), "{x} -> {w}");
        }
    }

    #[test]
    fn minimum_image_is_shortest() {
        let b = PeriodicBox::new(2.0, 2.0);
        assert_eq!(b.separation(1.5, -1.5), (-0.5, 0.5));
        assert_eq!(b.separation(0.5, -0.5), (0.5, -0.5));
    }

    #[test]
    fn image_code_reproduces_minimum_image() {
        let b = PeriodicBox::new(2.0, 3.0);
        let table = b.shift_table();
        for (dx, dy) in [(1.5, -1.6), (0.2, 2.9), (-1.2, 0.0), (0.0, -2.0)] {
            let (x, y, code) = b.image(dx, dy);
            assert_eq!((x, y), b.separation(dx, dy));
            let s = table[code as usize];
            assert_eq!((dx + s[0], dy + s[1]), (x, y));
        }
    }

    #[test]
    fn circular_wall_contact() {
        let w = CircularWall { radius: 10.0 };
        assert!(w.wall_contact(9.0, 0.0, 0.5).is_none());
        let (overlap, n) = w.wall_contact(0.0, 9.75, 0.5).unwrap();
        assert!((overlap - 0.25).abs() < 1e-12);
        assert!((n[1] + 1.0).abs() < 1e-12 && n[0].abs() < 1e-12);
    }
}
