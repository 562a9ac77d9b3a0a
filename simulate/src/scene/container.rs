//! The `[container]` table: the gap between the plates and the side boundary (a
//! periodic box or a circular cell), sized from ρ or given directly, and the densest
//! packing a gap holds.

use super::particles::Particles;
use super::raw::RawContainer;
use super::{Check, D, HEX_AREA_FACTOR};
use std::f64::consts::PI;

/// Side boundary of the layer: the archive's own type (the geometry record carries it).
pub use schemas::geometry::Boundary;

/// Largest ρ a gap of `gap` diameters can hold: the hexagonal monolayer (ρ = 1) or the
/// square bilayer whose projected spacing a satisfies a² + (h−σ)² ≥ σ² and a√2 ≥ σ.
pub fn max_packing_fraction(gap_diameters: f64) -> f64 {
    let dz = gap_diameters - 1.0;
    if dz >= 1.0 {
        // Two full layers fit: twice the monolayer at least.
        return 2.0;
    }
    let a = (1.0 - dz * dz).sqrt().max(std::f64::consts::FRAC_1_SQRT_2);
    (HEX_AREA_FACTOR / (a * a)).max(1.0)
}

/// The resolved `[container]` table.
pub(super) struct Container {
    /// Plate-to-plate gap h, m.
    pub(super) gap: f64,
    pub(super) boundary: Boundary,
    /// A_p, m².
    pub(super) plate_area: f64,
    /// N_max = A_p/((√3/2)σ²).
    pub(super) n_max: f64,
    /// ρ = N/N_max.
    pub(super) packing_fraction: f64,
}

/// `skin` is the Verlet skin, m (a periodic box must exceed 2(σ + skin)).
pub(super) fn resolve(
    c: &mut Check,
    k: &RawContainer,
    particles: &Particles,
    skin: f64,
) -> Container {
    let &Particles {
        count_known,
        count,
        diameter,
        ..
    } = particles;
    let gap_d = c.num(
        "container.gap_diameters",
        k.gap_diameters,
        D.gap_diameters,
        |x| x > 1.0 && x <= 10.0,
        "1 < h/σ ≤ 10 (the gap must hold a sphere)",
    );
    let gap = gap_d * diameter;
    let side = c.choice("container.side", &k.side, D.side, &["periodic", "circular"]);
    let rho_max = max_packing_fraction(gap_d);
    // The bound exactly as compared (a rounded one can print as the rejected value).
    let rho_allowed = format!("0 < ρ ≤ {rho_max} (densest packing a {gap_d} σ gap holds)");
    let rho = c.opt(
        "container.packing_fraction",
        k.packing_fraction,
        |x| x > 0.0 && x <= rho_max,
        &rho_allowed,
    );
    let hex = HEX_AREA_FACTOR * diameter * diameter;
    let (boundary, plate_area) = match side {
        "periodic" => {
            if let Some(d) = k.cell_diameter {
                c.fail("container.cell_diameter", d, "only for side = \"circular\"");
            }
            let min_side = 2.0 * (diameter + skin);
            let box_allowed =
                format!("≥ 2(σ + skin) = {min_side:.6e} m, so minimum-image distances are unique");
            let aspect = c.num("container.aspect", k.aspect, D.aspect, |x| x > 0.0, "> 0");
            let (lx, ly) = match (rho, k.box_x, k.box_y, k.packing_fraction.is_some()) {
                (_, Some(_), Some(_), true) => {
                    c.fail(
                        "container.packing_fraction",
                        k.packing_fraction.unwrap_or(0.0),
                        "give packing_fraction or box_x and box_y, not both",
                    );
                    (f64::NAN, f64::NAN)
                }
                (Some(r), None, None, _) => {
                    let area = count as f64 * hex / r;
                    let lx = (area / aspect).sqrt();
                    (lx, lx * aspect)
                }
                (None, Some(x), Some(y), false) => (x, y),
                (None, None, None, false) => {
                    c.fail(
                        "container.packing_fraction",
                        "(missing)",
                        "give packing_fraction, or box_x and box_y",
                    );
                    (f64::NAN, f64::NAN)
                }
                (_, x, y, _) if x.is_some() != y.is_some() => {
                    c.fail(
                        if x.is_some() {
                            "container.box_y"
                        } else {
                            "container.box_x"
                        },
                        "(missing)",
                        "box_x and box_y go together",
                    );
                    (f64::NAN, f64::NAN)
                }
                _ => (f64::NAN, f64::NAN),
            };
            for (key, v) in [("container.box_x", lx), ("container.box_y", ly)] {
                if v.is_finite() && v < min_side && (count_known || rho.is_none()) {
                    c.fail(
                        key,
                        format!("{v:.6e} m ({:.3} σ)", v / diameter),
                        format!("{box_allowed}; raise N or lower packing_fraction"),
                    );
                }
                if !v.is_finite() && rho.is_none() && k.box_x.is_some() && k.box_y.is_some() {
                    c.fail(key, v, "finite > 0 m");
                }
            }
            match rho {
                Some(r) => too_wide(
                    c,
                    "container.packing_fraction",
                    r,
                    lx.max(ly),
                    diameter,
                    count,
                ),
                None => {
                    // A non-finite side is refused above.
                    for (key, v) in [("container.box_x", lx), ("container.box_y", ly)] {
                        if v.is_finite() {
                            too_wide(c, key, v, v, diameter, count);
                        }
                    }
                }
            }
            (Boundary::Periodic { lx, ly }, lx * ly)
        }
        _ => {
            for (key, v) in [
                ("container.box_x", k.box_x),
                ("container.box_y", k.box_y),
                ("container.aspect", k.aspect),
            ] {
                if let Some(v) = v {
                    c.fail(key, v, "only for side = \"periodic\"");
                }
            }
            let d = match (rho, k.cell_diameter) {
                (Some(_), Some(_)) => {
                    c.fail(
                        "container.cell_diameter",
                        k.cell_diameter.unwrap_or(0.0),
                        "give packing_fraction or cell_diameter, not both",
                    );
                    f64::NAN
                }
                (Some(r), None) => (4.0 * count as f64 * hex / (r * PI)).sqrt(),
                (None, Some(d)) if d.is_finite() && d > diameter => d,
                (None, Some(d)) => {
                    c.fail(
                        "container.cell_diameter",
                        d,
                        format!("> σ = {diameter:e} m (the cell must hold one sphere)"),
                    );
                    f64::NAN
                }
                (None, None) => {
                    if k.packing_fraction.is_none() {
                        c.fail(
                            "container.cell_diameter",
                            "(missing)",
                            "give cell_diameter or packing_fraction",
                        );
                    }
                    f64::NAN
                }
            };
            match rho {
                Some(r) => too_wide(c, "container.packing_fraction", r, d, diameter, count),
                None => too_wide(c, "container.cell_diameter", d, d, diameter, count),
            }
            (Boundary::Circular { diameter: d }, PI * d * d / 4.0)
        }
    };
    let n_max = plate_area / hex;
    let packing_fraction = count as f64 / n_max;
    if count_known && packing_fraction.is_finite() && packing_fraction > rho_max && rho.is_none() {
        c.fail(
            "container",
            format!("ρ = N/N_max = {packing_fraction:.4}"),
            format!("{rho_allowed}; enlarge the box or cell"),
        );
    }
    Container {
        gap,
        boundary,
        plate_area,
        n_max,
        packing_fraction,
    }
}

/// Widest box side or cell diameter, in sphere diameters: far beyond any layer this
/// code is for (10⁷ spheres at ρ = 0.8 make a square box of about 3300 σ), and it keeps
/// every position of an f32 frame finite and resolved to a small fraction of σ
/// (`packing_fraction = 1e-300` with N = 1 made a box of 1.5e147 m).
pub const MAX_BOX_DIAMETERS: f64 = 1e6;

/// Refuses a box side or cell diameter `width` wider than [`MAX_BOX_DIAMETERS`] σ, under
/// `key` of value `value` (the key it came from).
fn too_wide(c: &mut Check, key: &str, value: f64, width: f64, diameter: f64, count: usize) {
    // An infinite width (ρ = 5e-324 overflows the area) is too wide too; NaN stands for a
    // problem reported already.
    if !width.is_nan() && diameter > 0.0 && width / diameter > MAX_BOX_DIAMETERS {
        c.fail(
            key,
            format!("{value:e}"),
            format!(
                "gives a box side or cell diameter of {width:.4e} m ({:.3e} σ) for N = {count}; at most {MAX_BOX_DIAMETERS:e} σ (raise N or packing_fraction)",
                width / diameter
            ),
        );
    }
}
