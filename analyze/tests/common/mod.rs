//! Synthetic configurations for the tests: analytic lattices, random non-overlapping
//! liquids, crystal patches in a liquid. σ = 1, m = 1, bottom plate at z = 0.
#![allow(dead_code)]

use analyze::{Frame, PlaneBox};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

pub const SIGMA: f64 = 1.0;
/// The reference gap h = 1.75 σ.
pub const GAP: f64 = 1.75;
/// Heights of the two layers of a checkerboard bilayer (touching either plate).
pub const Z_LOW: f64 = 0.5 * SIGMA;
pub const Z_HIGH: f64 = GAP - 0.5 * SIGMA;

pub fn rng(seed: u64) -> ChaCha8Rng {
    use rand::SeedableRng;
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn frame(region: PlaneBox, positions: Vec<[f64; 3]>) -> Frame {
    let n = positions.len();
    Frame {
        time: 0.0,
        step: 0,
        gamma: 2.0,
        drive_phase: 0.0,
        region,
        plate_z: 0.0,
        gap: GAP,
        sigma: SIGMA,
        mass: 1.0,
        ids: (0..n as u32).collect(),
        positions,
        velocities: vec![[0.0; 3]; n],
    }
}

/// An n × n square lattice of spacing a with checkerboard heights, sites at
/// `origin + ((i + ½) a, (j + ½) a)`.
pub fn square_patch(n: usize, a: f64, origin: [f64; 2]) -> Vec<[f64; 3]> {
    (0..n * n)
        .map(|k| {
            let (i, j) = (k % n, k / n);
            let z = if (i + j) % 2 == 0 { Z_LOW } else { Z_HIGH };
            [
                origin[0] + (i as f64 + 0.5) * a,
                origin[1] + (j as f64 + 0.5) * a,
                z,
            ]
        })
        .collect()
}

/// A periodic n × n square bilayer of spacing a (fills its box).
pub fn square_bilayer(n: usize, a: f64) -> Frame {
    let l = n as f64 * a;
    frame(
        PlaneBox::periodic(l, l).unwrap(),
        square_patch(n, a, [0.0, 0.0]),
    )
}

/// A periodic triangular monolayer of spacing a on the bottom plate; `ny` must be even.
pub fn triangular_monolayer(nx: usize, ny: usize, a: f64) -> Frame {
    assert!(ny.is_multiple_of(2));
    let row = a * 3f64.sqrt() / 2.0;
    let pos = (0..nx * ny)
        .map(|k| {
            let (i, j) = (k % nx, k / nx);
            [
                (i as f64 + 0.25 + 0.5 * (j % 2) as f64) * a,
                (j as f64 + 0.5) * row,
                Z_LOW,
            ]
        })
        .collect();
    frame(
        PlaneBox::periodic(nx as f64 * a, ny as f64 * row).unwrap(),
        pos,
    )
}

/// Adds Gaussian noise of rms `s` to x and y of every position.
pub fn jitter_xy(positions: &mut [[f64; 3]], s: f64, rng: &mut ChaCha8Rng) {
    let normal = Normal::new(0.0, s).unwrap();
    for p in positions {
        p[0] += normal.sample(rng);
        p[1] += normal.sample(rng);
    }
}

fn overlaps(region: PlaneBox, a: [f64; 3], b: [f64; 3]) -> bool {
    let d = region.delta([a[0], a[1]], [b[0], b[1]]);
    let dz = a[2] - b[2];
    d[0] * d[0] + d[1] * d[1] + dz * dz < SIGMA * SIGMA
}

/// Random sequential addition of spheres between the plates until the packing
/// fraction ρ = N/N_max reaches `rho` (counting `fixed` spheres), each new sphere
/// non-overlapping in 3-D with every other and accepted by `allowed(x, y)`. Returns
/// the new spheres only. Panics if the target cannot be reached.
pub fn random_liquid(
    region: PlaneBox,
    rho: f64,
    fixed: &[[f64; 3]],
    allowed: impl Fn(f64, f64) -> bool,
    rng: &mut ChaCha8Rng,
) -> Vec<[f64; 3]> {
    let target = (rho * region.area() / (0.5 * 3f64.sqrt() * SIGMA * SIGMA)).round() as usize;
    let (lo, hi, ext) = match region {
        PlaneBox::Periodic { lx, ly } => ([0.0, 0.0], [lx, ly], [lx, ly]),
        PlaneBox::Disk { diameter } => ([-diameter / 2.0; 2], [diameter / 2.0; 2], [diameter; 2]),
    };
    let cells = [
        (ext[0] / SIGMA).floor().max(1.0) as usize,
        (ext[1] / SIGMA).floor().max(1.0) as usize,
    ];
    let cell_of = |p: [f64; 3]| -> [usize; 2] {
        [0, 1].map(|d| {
            ((((p[d] - lo[d]) / ext[d]) * cells[d] as f64).floor() as isize)
                .clamp(0, cells[d] as isize - 1) as usize
        })
    };
    let mut grid: Vec<Vec<[f64; 3]>> = vec![Vec::new(); cells[0] * cells[1]];
    for &p in fixed {
        let c = cell_of(p);
        grid[c[0] + cells[0] * c[1]].push(p);
    }
    let mut out = Vec::new();
    let mut attempts = 0usize;
    while fixed.len() + out.len() < target {
        attempts += 1;
        assert!(attempts < 200_000_000, "RSA could not reach ρ = {rho}");
        let p = [
            rng.random_range(lo[0]..hi[0]),
            rng.random_range(lo[1]..hi[1]),
            rng.random_range(0.5 * SIGMA..GAP - 0.5 * SIGMA),
        ];
        if let PlaneBox::Disk { diameter } = region
            && p[0].hypot(p[1]) > diameter / 2.0 - 0.5 * SIGMA
        {
            continue;
        }
        if !allowed(p[0], p[1]) {
            continue;
        }
        let c = cell_of(p);
        let mut clash = false;
        'search: for ox in -1isize..=1 {
            for oy in -1isize..=1 {
                let (cx, cy) = (c[0] as isize + ox, c[1] as isize + oy);
                let (cx, cy) = if region.is_periodic() {
                    (
                        cx.rem_euclid(cells[0] as isize),
                        cy.rem_euclid(cells[1] as isize),
                    )
                } else if cx < 0 || cy < 0 || cx >= cells[0] as isize || cy >= cells[1] as isize {
                    continue;
                } else {
                    (cx, cy)
                };
                for &q in &grid[cx as usize + cells[0] * cy as usize] {
                    if overlaps(region, p, q) {
                        clash = true;
                        break 'search;
                    }
                }
            }
        }
        if !clash {
            grid[c[0] + cells[0] * c[1]].push(p);
            out.push(p);
        }
    }
    out
}

/// Gaussian velocities with T_xy = m⟨v_x² + v_y²⟩/2 = `t_xy` and T_z = m⟨v_z²⟩ = `t_z`
/// (m = 1): per-axis standard deviations √t_xy in x, y and √t_z in z.
pub fn thermal_velocity(t_xy: f64, t_z: f64, rng: &mut ChaCha8Rng) -> [f64; 3] {
    let xy = Normal::new(0.0, t_xy.sqrt()).unwrap();
    let z = Normal::new(0.0, t_z.sqrt()).unwrap();
    [xy.sample(rng), xy.sample(rng), z.sample(rng)]
}

/// A random non-overlapping liquid of packing fraction `rho` in a periodic
/// `side × side` box, for densities random sequential addition cannot reach (it jams
/// near ρ ≈ 0.75 in a 1.75 σ gap): RSA at ρ = 0.6 in a larger box, then compression
/// in x and y, each step as large as the closest pair allows (at most 1 % in length),
/// with a few hard-sphere Monte Carlo sweeps in between to open space. The sweeps are
/// kept to the minimum the compression needs, so the result stays close to random.
pub fn dense_liquid(side: f64, rho: f64, rng: &mut ChaCha8Rng) -> Frame {
    let rho0 = 0.6_f64.min(rho);
    let mut l = side * (rho / rho0).sqrt();
    let n = (rho * side * side / (0.5 * 3f64.sqrt() * SIGMA * SIGMA)).round() as usize;
    let start = PlaneBox::periodic(l, l).unwrap();
    let mut pos = random_liquid(
        start,
        n as f64 * 0.5 * 3f64.sqrt() / (l * l),
        &[],
        |_, _| true,
        rng,
    );
    assert_eq!(pos.len(), n);
    let mut step = 0.1 * SIGMA;
    while l > side {
        let (accepted, tried) = mc_sweeps(&mut pos, l, step, 3, rng);
        let rate = accepted as f64 / tried as f64;
        step = (step * if rate > 0.4 { 1.2 } else { 0.8 }).clamp(1e-3, 0.3);
        let s_min = closest_scale(&pos, l);
        let s = (s_min * (1.0 + 1e-9)).max(side / l).max(0.99);
        if s < 1.0 {
            for p in &mut pos {
                p[0] *= s;
                p[1] *= s;
            }
            l *= s;
        }
        if (l - side).abs() < 1e-12 * side {
            l = side;
        }
    }
    let region = PlaneBox::periodic(side, side).unwrap();
    for p in &mut pos {
        let w = region.wrap_point([p[0], p[1]]);
        (p[0], p[1]) = (w[0], w[1]);
    }
    frame(region, pos)
}

/// Neighbour cells of size ≥ 1.05 σ in an `l × l` periodic box.
fn box_grid(pos: &[[f64; 3]], l: f64) -> (usize, Vec<Vec<usize>>) {
    let nc = ((l / (1.05 * SIGMA)).floor() as usize).max(1);
    let mut grid = vec![Vec::new(); nc * nc];
    for (i, p) in pos.iter().enumerate() {
        grid[grid_cell(p, l, nc)].push(i);
    }
    (nc, grid)
}

fn grid_cell(p: &[f64; 3], l: f64, nc: usize) -> usize {
    let c = |x: f64| ((x.rem_euclid(l) / l * nc as f64) as usize).min(nc - 1);
    c(p[0]) + nc * c(p[1])
}

fn for_near(grid: &[Vec<usize>], nc: usize, cell: usize, mut f: impl FnMut(usize)) {
    let (cx, cy) = ((cell % nc) as isize, (cell / nc) as isize);
    let mut seen = Vec::with_capacity(9);
    for ox in -1..=1 {
        for oy in -1..=1 {
            let c = (cx + ox).rem_euclid(nc as isize) as usize
                + nc * (cy + oy).rem_euclid(nc as isize) as usize;
            if !seen.contains(&c) {
                seen.push(c);
                grid[c].iter().for_each(|&j| f(j));
            }
        }
    }
}

/// Smallest factor by which x, y can shrink before some pair overlaps in 3-D.
fn closest_scale(pos: &[[f64; 3]], l: f64) -> f64 {
    let region = PlaneBox::periodic(l, l).unwrap();
    let (nc, grid) = box_grid(pos, l);
    let mut s_min: f64 = 0.0;
    for (i, p) in pos.iter().enumerate() {
        for_near(&grid, nc, grid_cell(p, l, nc), |j| {
            if j > i {
                let q = pos[j];
                let d = region.delta([p[0], p[1]], [q[0], q[1]]);
                let dz = p[2] - q[2];
                let rxy2 = d[0] * d[0] + d[1] * d[1];
                if dz.abs() < SIGMA && rxy2 > 0.0 {
                    s_min = s_min.max(((SIGMA * SIGMA - dz * dz) / rxy2).sqrt());
                }
            }
        });
    }
    s_min
}

/// `sweeps` hard-sphere Monte Carlo sweeps; returns (accepted, tried).
fn mc_sweeps(
    pos: &mut [[f64; 3]],
    l: f64,
    step: f64,
    sweeps: usize,
    rng: &mut ChaCha8Rng,
) -> (usize, usize) {
    let region = PlaneBox::periodic(l, l).unwrap();
    let (nc, mut grid) = box_grid(pos, l);
    let (mut accepted, mut tried) = (0, 0);
    for _ in 0..sweeps * pos.len() {
        let i = rng.random_range(0..pos.len());
        let old = pos[i];
        let new = [
            old[0] + rng.random_range(-step..step),
            old[1] + rng.random_range(-step..step),
            old[2] + rng.random_range(-step..step),
        ];
        tried += 1;
        if new[2] < 0.5 * SIGMA || new[2] > GAP - 0.5 * SIGMA {
            continue;
        }
        let mut clash = false;
        for_near(&grid, nc, grid_cell(&new, l, nc), |j| {
            if j != i && !clash {
                clash = overlaps(region, new, pos[j]);
            }
        });
        if !clash {
            let (from, to) = (grid_cell(&old, l, nc), grid_cell(&new, l, nc));
            if from != to {
                grid[from].retain(|&k| k != i);
                grid[to].push(i);
            }
            pos[i] = new;
            accepted += 1;
        }
    }
    (accepted, tried)
}
