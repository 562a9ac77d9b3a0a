//! Initial conditions: random non-overlapping placement (random positions, then an
//! overlap-removing relaxation), or an ordered square bilayer or hexagonal monolayer
//! with jitter; random Gaussian velocities. Deterministic for a given seed.
//!
//! Plain random sequential addition jams near ρ ≈ 0.7 in a 1.75 σ gap; placing all
//! spheres at random and then pushing overlapping pairs apart (each by half the
//! overlap, all at once, repeated) reaches the dense scenes (ρ = 0.95) in a few hundred
//! sweeps.

use crate::boundary::{CircularWall, PeriodicBox, Side};
use crate::engine::State;
use crate::neighbors::{INDEX_MASK, NeighborList};
use crate::scene::{Boundary, InitialKind, Scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Separation the relaxation aims for, in σ (a hair above contact).
const TARGET: f64 = 1.0 + 1e-4;
/// Largest overlap left after relaxation, in σ.
const TOLERANCE: f64 = 1e-6;
const MAX_SWEEPS: usize = 20_000;

#[derive(Debug, thiserror::Error)]
pub enum InitError {
    #[error("initial.kind = \"{kind}\": {reason}")]
    Lattice { kind: &'static str, reason: String },
    #[error(
        "could not place {count} spheres without overlap at ρ = {rho:.4} in a {gap:.3} σ gap after {sweeps} relaxation sweeps (largest overlap {overlap:.2e} σ); lower container.packing_fraction or use initial.kind = \"square_bilayer\""
    )]
    Jammed {
        count: usize,
        rho: f64,
        gap: f64,
        sweeps: usize,
        overlap: f64,
    },
}

/// The initial state of a scene, with the plates at their t = 0 position.
pub fn initial_state(scene: &Scene) -> Result<State, InitError> {
    let mut rng = ChaCha8Rng::seed_from_u64(scene.initial.seed);
    let (x, y, z) = match scene.boundary {
        Boundary::Periodic { lx, ly } => place(scene, &PeriodicBox::new(lx, ly), &mut rng)?,
        Boundary::Circular { diameter } => place(
            scene,
            &CircularWall {
                radius: diameter / 2.0,
            },
            &mut rng,
        )?,
    };
    let n = scene.count;
    let normal = Normal::new(0.0, scene.initial.velocity_rms.max(f64::MIN_POSITIVE))
        .expect("rms is positive and finite");
    let mut v: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(n));
    for _ in 0..n {
        for c in &mut v {
            c.push(if scene.initial.velocity_rms > 0.0 {
                normal.sample(&mut rng)
            } else {
                0.0
            });
        }
    }
    if n > 1 {
        // No net drift of the layer.
        for c in &mut v {
            let mean = c.iter().sum::<f64>() / n as f64;
            c.iter_mut().for_each(|x| *x -= mean);
        }
    }
    let [vx, vy, vz] = v;
    let spin = if scene.has_spins() {
        vec![0.0; n]
    } else {
        Vec::new()
    };
    Ok(State {
        x,
        y,
        z,
        vx,
        vy,
        vz,
        wx: spin.clone(),
        wy: spin.clone(),
        wz: spin,
    })
}

type Positions = (Vec<f64>, Vec<f64>, Vec<f64>);

fn place<B: Side>(scene: &Scene, side: &B, rng: &mut ChaCha8Rng) -> Result<Positions, InitError> {
    // A polydisperse layer is placed between the plates (and inside a circular cell)
    // as if every sphere were the largest; only the pairs' overlaps use the sizes.
    let r = scene.max_diameter() / 2.0;
    let plate = scene.amplitude(scene.protocol.initial_gamma()) * scene.phase.sin();
    let (z_lo, z_hi) = (plate + r, plate + scene.gap - r);
    let (mut x, mut y, mut z) = match scene.initial.kind {
        InitialKind::Random => random(scene, rng, z_lo, z_hi),
        InitialKind::SquareBilayer => lattice(scene, rng, z_lo, z_hi, true)?,
        InitialKind::Hexagonal => lattice(scene, rng, z_lo, z_hi, false)?,
    };
    if scene.initial.kind != InitialKind::Random && scene.initial.jitter > 0.0 {
        let normal = Normal::new(0.0, scene.initial.jitter).expect("jitter is positive");
        for i in 0..x.len() {
            let (wx, wy) = side.wrap(x[i] + normal.sample(rng), y[i] + normal.sample(rng));
            x[i] = wx;
            y[i] = wy;
            z[i] = (z[i] + 0.1 * normal.sample(rng)).clamp(z_lo, z_hi);
        }
    }
    relax(scene, side, &mut x, &mut y, &mut z, z_lo, z_hi)?;
    Ok((x, y, z))
}

/// Largest distance from the centre a sphere's centre may have in a circular cell.
fn reach(scene: &Scene) -> Option<f64> {
    match scene.boundary {
        Boundary::Circular { diameter } => Some(diameter / 2.0 - scene.max_diameter() / 2.0),
        Boundary::Periodic { .. } => None,
    }
}

fn random(scene: &Scene, rng: &mut ChaCha8Rng, z_lo: f64, z_hi: f64) -> Positions {
    let n = scene.count;
    let (mut x, mut y, mut z) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    // Once, not per sphere: a polydisperse layer's reach scans every diameter.
    let reach = reach(scene);
    for _ in 0..n {
        match (scene.boundary, reach) {
            (Boundary::Periodic { lx, ly }, _) => {
                x.push(rng.random::<f64>() * lx);
                y.push(rng.random::<f64>() * ly);
            }
            (_, reach) => {
                let reach = reach.unwrap_or(0.0).max(0.0);
                let rad = reach * rng.random::<f64>().sqrt();
                let angle = std::f64::consts::TAU * rng.random::<f64>();
                x.push(rad * angle.cos());
                y.push(rad * angle.sin());
            }
        }
        z.push(z_lo + (z_hi - z_lo) * rng.random::<f64>());
    }
    (x, y, z)
}

/// Sites of a square (checkerboard heights) or triangular lattice.
fn lattice(
    scene: &Scene,
    rng: &mut ChaCha8Rng,
    z_lo: f64,
    z_hi: f64,
    square: bool,
) -> Result<Positions, InitError> {
    let n = scene.count;
    let sigma = scene.diameter;
    let kind = if square {
        "square_bilayer"
    } else {
        "hexagonal"
    };
    let fail = |reason: String| InitError::Lattice { kind, reason };
    let mut sites: Vec<(f64, f64, f64)> = Vec::new();
    match scene.boundary {
        Boundary::Periodic { lx, ly } => {
            let even = |v: f64| (((v / 2.0).round() as usize).max(1)) * 2;
            let (nx, ny) = if square {
                let nx = even((n as f64 * lx / ly).sqrt());
                (nx, even((n as f64 / nx as f64).ceil()).max(2))
            } else {
                let nx = ((n as f64 * lx / (ly * 0.866_025_403_784_438_6))
                    .sqrt()
                    .round() as usize)
                    .max(1);
                (nx, even((n as f64 / nx as f64).ceil()).max(2))
            };
            let (ax, ay) = (lx / nx as f64, ly / ny as f64);
            for iy in 0..ny {
                for ix in 0..nx {
                    if square {
                        let top = (ix + iy) % 2 == 1;
                        sites.push((
                            (ix as f64 + 0.5) * ax,
                            (iy as f64 + 0.5) * ay,
                            if top { z_hi } else { z_lo },
                        ));
                    } else {
                        let shift = if iy % 2 == 1 { 0.5 } else { 0.0 };
                        sites.push((
                            ((ix as f64 + 0.25 + shift) * ax),
                            (iy as f64 + 0.5) * ay,
                            z_lo,
                        ));
                    }
                }
            }
            let dz = z_hi - z_lo;
            let closest = if square {
                let a = ax.min(ay);
                ((a * a + dz * dz).sqrt())
                    .min((ax * ax + ay * ay).sqrt())
                    .min(2.0 * a)
            } else {
                ax.min((ax * ax / 4.0 + ay * ay).sqrt())
            };
            if closest < sigma * (1.0 - 1e-9) {
                return Err(fail(format!(
                    "a {nx} × {ny} lattice in this box puts spheres {:.4} σ apart (< 1 σ); lower container.packing_fraction",
                    closest / sigma
                )));
            }
        }
        Boundary::Circular { .. } => {
            let reach = reach(scene).unwrap_or(0.0);
            // Lattice spacing from the density, shrunk until enough sites fit the disk.
            let mut a = if square {
                (scene.plate_area / n as f64).sqrt()
            } else {
                (scene.plate_area / (n as f64 * 0.866_025_403_784_438_6)).sqrt()
            };
            loop {
                sites.clear();
                let m = (reach / a).ceil() as i64 + 1;
                let row = if square {
                    a
                } else {
                    a * 0.866_025_403_784_438_6
                };
                for iy in -m..=m {
                    for ix in -m..=m {
                        let (sx, sy, zz) = if square {
                            let top = (ix + iy).rem_euclid(2) == 1;
                            (ix as f64 * a, iy as f64 * a, if top { z_hi } else { z_lo })
                        } else {
                            let shift = if iy.rem_euclid(2) == 1 { 0.5 * a } else { 0.0 };
                            (ix as f64 * a + shift, iy as f64 * row, z_lo)
                        };
                        if sx * sx + sy * sy <= reach * reach {
                            sites.push((sx, sy, zz));
                        }
                    }
                }
                if sites.len() >= n {
                    break;
                }
                a *= 0.99;
            }
            let dz = z_hi - z_lo;
            let closest = if square {
                (a * a + dz * dz).sqrt().min(a * std::f64::consts::SQRT_2)
            } else {
                a
            };
            if closest < sigma * (1.0 - 1e-9) {
                return Err(fail(format!(
                    "the lattice that fits {n} spheres in this cell has spacing {:.4} σ (neighbours {:.4} σ apart); lower container.packing_fraction",
                    a / sigma,
                    closest / sigma
                )));
            }
            // Innermost sites first, so vacancies sit at the rim.
            sites.sort_by(|p, q| (p.0 * p.0 + p.1 * p.1).total_cmp(&(q.0 * q.0 + q.1 * q.1)));
            sites.truncate(n);
        }
    }
    // Random vacancies where the lattice has more sites than spheres.
    while sites.len() > n {
        let k = rng.random_range(0..sites.len());
        sites.swap_remove(k);
    }
    Ok((
        sites.iter().map(|s| s.0).collect(),
        sites.iter().map(|s| s.1).collect(),
        sites.iter().map(|s| s.2).collect(),
    ))
}

/// Pushes overlapping spheres apart until no overlap exceeds [`TOLERANCE`].
fn relax<B: Side>(
    scene: &Scene,
    side: &B,
    x: &mut [f64],
    y: &mut [f64],
    z: &mut [f64],
    z_lo: f64,
    z_hi: f64,
) -> Result<(), InitError> {
    let n = x.len();
    let sigma = scene.diameter;
    // Contact distances: R_i + R_j, σ for every pair of a monodisperse layer.
    let half = |i: usize| scene.diameters.get(i).map_or(0.5 * sigma, |d| 0.5 * d);
    let target = TARGET * scene.max_diameter();
    let reach = reach(scene);
    let mut list = NeighborList::default();
    let skin = 0.3 * sigma;
    let mut d = vec![[0.0f64; 3]; n];
    let mut worst = 0.0;
    for sweep in 0..MAX_SWEEPS {
        if sweep == 0 || {
            let mut m = 0.0f64;
            for i in 0..n {
                let (dx, dy) =
                    side.separation(x[i] - list.reference_x[i], y[i] - list.reference_y[i]);
                m = m.max(dx * dx + dy * dy);
            }
            m > (skin / 2.0) * (skin / 2.0)
        } {
            list.build(side, x, y, target + skin);
        }
        worst = 0.0f64;
        for (i, di) in d.iter_mut().enumerate() {
            *di = [0.0; 3];
            for &j in list.of(i) {
                let j = (j & INDEX_MASK) as usize;
                let (dx, dy) = side.separation(x[i] - x[j], y[i] - y[j]);
                let dz = z[i] - z[j];
                let r2 = dx * dx + dy * dy + dz * dz;
                let contact = half(i) + half(j);
                let target = TARGET * contact;
                if r2 >= target * target {
                    continue;
                }
                let r = r2.sqrt();
                worst = worst.max(contact - r);
                let push = 0.5 * (target - r);
                let (ux, uy, uz) = if r > 1e-12 * sigma {
                    (dx / r, dy / r, dz / r)
                } else {
                    // Coincident centres: separate along a direction fixed by the indices.
                    let a = (i * 7919 + j * 104729) as f64;
                    (a.cos(), a.sin(), 0.0)
                };
                di[0] += push * ux;
                di[1] += push * uy;
                di[2] += push * uz;
            }
        }
        if worst <= TOLERANCE * sigma {
            return Ok(());
        }
        for i in 0..n {
            let (mut xi, mut yi) = side.wrap(x[i] + d[i][0], y[i] + d[i][1]);
            if let Some(reach) = reach {
                let rr = (xi * xi + yi * yi).sqrt();
                if rr > reach {
                    xi *= reach / rr;
                    yi *= reach / rr;
                }
            }
            x[i] = xi;
            y[i] = yi;
            z[i] = (z[i] + d[i][2]).clamp(z_lo, z_hi);
        }
    }
    Err(InitError::Jammed {
        count: n,
        rho: scene.packing_fraction,
        gap: scene.gap / sigma,
        sweeps: MAX_SWEEPS,
        overlap: worst / sigma,
    })
}
