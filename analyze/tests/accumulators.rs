//! Accumulators over frames with known answers: Lindemann ratios of translated and
//! jittered crystals, edge profiles of a crystal and a liquid at two temperatures.

mod common;

use analyze::{
    AnalyzedFrame, EdgeProfile, Error, Lindemann, LindemannParams, PhaseParams, PlaneBox,
    ProfileParams, analyze_frame,
};
use common::*;
use rand_distr::Distribution;

fn analyzed(f: analyze::Frame) -> AnalyzedFrame {
    analyze_frame(f, &PhaseParams::default()).unwrap()
}

#[test]
fn rigid_translation_gives_zero_lindemann_ratios() {
    let a = 0.75;
    let base = square_bilayer(12, a);
    let mut acc = Lindemann::new(LindemannParams::default()).unwrap();
    for t in 0..10 {
        let mut f = base.clone();
        // Drift across the periodic boundary several times over the window.
        let shift = [1.37 * t as f64, -0.61 * t as f64];
        for p in &mut f.positions {
            let w = f.region.wrap_point([p[0] + shift[0], p[1] + shift[1]]);
            (p[0], p[1]) = (w[0], w[1]);
        }
        f.time = t as f64;
        acc.accumulate(&analyzed(f)).unwrap();
    }
    let r = acc.finish().unwrap();
    assert_eq!((r.particles, r.frames), (144, 10));
    assert!(
        (r.lattice_spacing - a).abs() < 1e-9,
        "a = {}",
        r.lattice_spacing
    );
    assert_eq!(r.bonds, 144 * 4);
    assert!(r.classic < 1e-9, "classic {}", r.classic);
    assert!(r.relative < 1e-9, "relative {}", r.relative);
}

/// The bounds of issue 17 for a crystal with independent jitter of rms u per axis over
/// a window of w frames: classic within 3 % of the band between √(2(1 − 1/w))·u/a and
/// √2·u/a, γ_L within 6 % of 4u²/a².
fn assert_analytic(r: &analyze::LindemannResult, u_over_a: f64, what: &str) {
    let w = r.frames as f64;
    let (lo, hi) = (
        (2.0 * (1.0 - 1.0 / w)).sqrt() * u_over_a,
        2f64.sqrt() * u_over_a,
    );
    let relative = 4.0 * u_over_a * u_over_a;
    println!(
        "{what}: classic {:.5} (band {lo:.5}..{hi:.5}), relative {:.6} (analytic {relative:.6}), a = {:.5}, {} particles in {} crystallite(s), {} bonds, rotation {:.4}, drift {:.4}, {} splits, {} merges",
        r.classic,
        r.relative,
        r.lattice_spacing,
        r.particles,
        r.crystallites,
        r.bonds,
        r.max_rotation,
        r.max_drift,
        r.splits(),
        r.merges()
    );
    assert!(
        r.classic >= 0.97 * lo && r.classic <= 1.03 * hi,
        "{what}: classic {} outside {lo}..{hi} ± 3 %",
        r.classic
    );
    assert!(
        (r.relative / relative - 1.0).abs() < 0.06,
        "{what}: relative {} vs {relative}",
        r.relative
    );
}

/// Issue 17: a thermal square crystal (independent jitter of rms u per axis in every
/// frame) whose labels flicker. At u = 0.1 a most particles are liquid in some frame,
/// which left 19 of 1600 particles to the old "square in every frame" rule and ratios
/// 3-40 times too small. Both ratios must now match the analytic values at 0.05 a and
/// 0.1 a; at 0.2 a, where the classifier hardly sees a crystal, the answer is either a
/// value within the same bounds or no value and a reason.
#[test]
fn thermal_crystal_with_flickering_labels_gives_the_analytic_ratios() {
    let (n, a, frames) = (30usize, 0.75, 30usize);
    let base = square_bilayer(n, a);
    let mut r = rng(17);
    for u_over_a in [0.05, 0.1, 0.2] {
        let mut acc = Lindemann::new(LindemannParams::default()).unwrap();
        let mut always = vec![true; n * n];
        for t in 0..frames {
            let mut f = base.clone();
            f.time = 0.1 * t as f64;
            jitter_xy(&mut f.positions, u_over_a * a, &mut r);
            let f = analyzed(f);
            for (k, p) in f.structure.phase.iter().enumerate() {
                always[k] &= *p == analyze::Phase::Square;
            }
            acc.accumulate(&f).unwrap();
        }
        let always = always.iter().filter(|&&k| k).count();
        match acc.finish() {
            Ok(res) => {
                let what = format!("u = {u_over_a} a ({always} square in every frame)");
                assert_analytic(&res, u_over_a, &what);
                assert!((res.lattice_spacing / a - 1.0).abs() < 0.01, "{what}");
                assert_eq!(res.per_particle.len(), res.particles);
                assert_eq!(res.convergence[0].frames, frames);
                assert_eq!(
                    res.convergence.iter().map(|c| c.frames).collect::<Vec<_>>(),
                    [30, 15, 7],
                    "sub-windows of at least 4 frames"
                );
                let halves = res.convergence[1];
                assert_eq!((halves.windows, halves.measured), (2, 2));
                // Shorter windows lose more to the time average: √(1 − 1/T).
                assert!(halves.classic.unwrap() < res.classic);
                assert!((halves.relative.unwrap() / res.relative - 1.0).abs() < 0.06);
                if u_over_a == 0.1 {
                    // The flicker really happened, and the new rule kept the crystal.
                    assert!(always < n * n / 2, "{always} never flickered");
                    assert!(res.particles > 9 * n * n / 10, "{} kept", res.particles);
                }
            }
            Err(e) => {
                println!("u = {u_over_a} a: {e} ({always} square in every frame)");
                assert!(u_over_a > 0.15, "u = {u_over_a} a must give a value: {e}");
                assert!(matches!(e, Error::NothingToMeasure { .. }));
            }
        }
    }
}

/// A square patch of 16 × 16 in a liquid, jittered (u = 0.05 a) and moved by `motion`
/// (frame, position → position) with its surroundings; the analytic bounds must hold.
fn moving_patches(
    region: PlaneBox,
    origins: &[[f64; 2]],
    motion: impl Fn(usize, usize, [f64; 2]) -> [f64; 2],
) -> analyze::LindemannResult {
    let (a, n, frames, u_over_a) = (0.75, 16usize, 20usize, 0.05);
    let mut r = rng(5);
    let mut pos = Vec::new();
    for o in origins {
        pos.extend(square_patch(n, a, *o));
    }
    let crystal = pos.len();
    let inside = |x: f64, y: f64| {
        origins.iter().any(|o| {
            (o[0]..o[0] + n as f64 * a).contains(&x) && (o[1]..o[1] + n as f64 * a).contains(&y)
        })
    };
    let liquid = random_liquid(region, 0.8, &pos, |x, y| !inside(x, y), &mut r);
    pos.extend(liquid);
    let mut acc = Lindemann::new(LindemannParams::default()).unwrap();
    for t in 0..frames {
        let mut f = frame(region, pos.clone());
        f.time = 0.1 * t as f64;
        jitter_xy(&mut f.positions[..crystal], u_over_a * a, &mut r);
        for (k, p) in f.positions.iter_mut().enumerate() {
            let q = region.wrap_point(motion(t, k, [p[0], p[1]]));
            (p[0], p[1]) = (q[0], q[1]);
        }
        acc.accumulate(&analyzed(f)).unwrap();
    }
    let res = acc.finish().unwrap();
    assert_analytic(
        &res,
        u_over_a,
        &format!("{} moving patch(es)", origins.len()),
    );
    assert!(
        res.particles >= crystal * 3 / 4,
        "{} of {crystal}",
        res.particles
    );
    assert!((res.lattice_spacing / a - 1.0).abs() < 0.02);
    res
}

/// Two crystallites drifting apart (±0.02 σ per frame, one across the periodic
/// boundary) in a still liquid: removing the crystal's mean drift alone would leave
/// each one's drift in its particles' displacements (classic ≈ 0.15 instead of 0.07).
#[test]
fn drifting_crystallites_have_their_own_translation_removed() {
    let region = PlaneBox::periodic(40.0, 24.0).unwrap();
    let res = moving_patches(region, &[[0.5, 6.0], [20.0, 6.0]], |t, k, p| {
        let v = match k {
            0..256 => -0.02,
            256..512 => 0.02,
            _ => 0.0,
        };
        [p[0] + v * t as f64, p[1]]
    });
    assert_eq!(res.crystallites, 2);
    assert!(
        (res.max_drift - 0.38).abs() < 0.02,
        "drift {}",
        res.max_drift
    );
}

/// A crystallite turning by 0.01 rad per frame (its corners move 1.6 σ over the
/// window) with its surroundings, about the centre of a circular plate.
#[test]
fn rotating_crystallite_has_its_rotation_removed() {
    let region = PlaneBox::disk(30.0).unwrap();
    let res = moving_patches(region, &[[-6.0, -6.0]], |t, _, p| {
        let (s, c) = (0.01 * t as f64).sin_cos();
        [c * p[0] - s * p[1], s * p[0] + c * p[1]]
    });
    assert_eq!(res.crystallites, 1);
    assert!(
        (res.max_rotation - 0.19).abs() < 0.005,
        "rotation {}",
        res.max_rotation
    );
}

/// Independent Gaussian jitter of rms s per axis about a fixed lattice in every frame:
/// relative γ_L = 4 s²/a² exactly in expectation (see `lindemann` docs), classic
/// L = (s/a) √(2 (1 − 1/T)(1 − 1/N)): the deviation from the T-frame time average has
/// variance s²(1 − 1/T) per axis and removing the N-particle mean drift takes another
/// factor (1 − 1/N).
#[test]
fn gaussian_jitter_matches_the_analytic_lindemann_ratios() {
    let (n, a, frames) = (20usize, 0.75, 40usize);
    let base = square_bilayer(n, a);
    let mut r = rng(3);
    for s_over_a in [0.02, 0.05] {
        let s = s_over_a * a;
        let mut acc = Lindemann::new(LindemannParams::default()).unwrap();
        for _ in 0..frames {
            let mut f = base.clone();
            jitter_xy(&mut f.positions, s, &mut r);
            acc.accumulate(&analyzed(f)).unwrap();
        }
        let res = acc.finish().unwrap();
        assert_eq!(
            res.particles,
            n * n,
            "every particle must stay square at s/a = {s_over_a}"
        );
        let (t, m) = (frames as f64, (n * n) as f64);
        let classic = s_over_a * (2.0 * (1.0 - 1.0 / t) * (1.0 - 1.0 / m)).sqrt();
        let relative = 4.0 * s_over_a * s_over_a;
        println!(
            "s/a = {s_over_a}: classic {:.5} (analytic {classic:.5}), relative {:.6} (analytic {relative:.6}), a = {:.5}",
            res.classic, res.relative, res.lattice_spacing
        );
        assert!((res.classic / classic - 1.0).abs() < 0.05);
        assert!((res.relative / relative - 1.0).abs() < 0.05);
        assert!((res.lattice_spacing / a - 1.0).abs() < 0.01);
    }
}

#[test]
fn lindemann_refuses_empty_windows_and_liquids() {
    let acc = Lindemann::new(LindemannParams::default()).unwrap();
    assert!(matches!(acc.finish(), Err(Error::NoFrames { .. })));
    let region = PlaneBox::periodic(15.0, 15.0).unwrap();
    let mut acc = Lindemann::new(LindemannParams::default()).unwrap();
    for seed in 0..3 {
        let pos = random_liquid(region, 0.6, &[], |_, _| true, &mut rng(100 + seed));
        let mut f = frame(region, pos);
        f.ids.reverse();
        acc.accumulate(&analyzed(f)).unwrap();
    }
    assert!(matches!(acc.finish(), Err(Error::NothingToMeasure { .. })));
    assert!(
        Lindemann::new(LindemannParams {
            bond_cutoff: 0.0,
            ..LindemannParams::default()
        })
        .is_err()
    );
}

/// A square crystal at (T_xy, T_z) = (1, 0.5) in a liquid at (4, 3): far from the edge
/// the profile must give each phase's temperatures within 4 standard errors
/// (T_xy per sample is exponential, s.d. T; T_z is T·χ²₁, s.d. √2 T).
#[test]
fn edge_profile_recovers_crystal_and_liquid_temperatures_far_from_the_edge() {
    let (a, n, side) = (0.75, 28usize, 40.0);
    let region = PlaneBox::periodic(side, side).unwrap();
    let origin = [0.5 * (side - n as f64 * a); 2];
    let (lo, hi) = (origin[0], origin[0] + n as f64 * a);
    let mut r = rng(77);
    let mut pos = square_patch(n, a, origin);
    let liquid = random_liquid(
        region,
        0.8,
        &pos,
        |x, y| !((lo..hi).contains(&x) && (lo..hi).contains(&y)),
        &mut r,
    );
    pos.extend(liquid);
    let (crystal_t, liquid_t) = ((1.0, 0.5), (4.0, 3.0));
    let mut profile = EdgeProfile::new(ProfileParams::default()).unwrap();
    profile.accumulate(&analyzed(square_bilayer(4, a)));
    let frames = 12;
    for _ in 0..frames {
        let mut f = frame(region, pos.clone());
        for (k, v) in f.velocities.iter_mut().enumerate() {
            let (txy, tz) = if k < n * n { crystal_t } else { liquid_t };
            *v = thermal_velocity(txy, tz, &mut r);
        }
        profile.accumulate(&analyzed(f));
    }
    let table = profile.finish().unwrap();
    assert_eq!((table.frames, table.skipped_frames), (frames, 1));
    let pooled = |keep: &dyn Fn(f64) -> bool| {
        let (mut n, mut txy, mut tz) = (0u64, 0.0, 0.0);
        for k in 0..table.distance.len() {
            if keep(table.distance[k]) && table.t_xy[k].is_finite() {
                n += table.count[k];
                txy += table.t_xy[k] * table.count[k] as f64;
                tz += table.t_z[k] * table.count[k] as f64;
            }
        }
        (n, txy / n as f64, tz / n as f64)
    };
    for (name, keep, (txy, tz)) in [
        (
            "crystal",
            &(|d: f64| d < -4.0) as &dyn Fn(f64) -> bool,
            crystal_t,
        ),
        ("liquid", &|d: f64| d > 4.0, liquid_t),
    ] {
        let (count, m_xy, m_z) = pooled(keep);
        let se = 1.0 / (count as f64).sqrt();
        println!(
            "{name}: {count} samples, T_xy {m_xy:.4} (imposed {txy}), T_z {m_z:.4} (imposed {tz})"
        );
        assert!(count > 2000, "{name}: only {count} samples");
        assert!((m_xy - txy).abs() < 4.0 * txy * se, "{name} T_xy");
        assert!((m_z - tz).abs() < 4.0 * 2f64.sqrt() * tz * se, "{name} T_z");
    }
    // Crystal interior: density of a square bilayer of spacing a, |ψ₄| = 1.
    let inner = table.distance.iter().position(|&d| d > -6.0).unwrap() - 1;
    assert!(table.count[inner] > 0);
    let rho_crystal = 0.5 * 3f64.sqrt() / (a * a);
    assert!(
        (table.density[inner] - rho_crystal).abs() < 1e-9,
        "density {}",
        table.density[inner]
    );
    assert!((table.psi4[inner] - 1.0).abs() < 1e-9);
    // Nobody sits on the boundary itself: the first samples are ~ a spacing away.
    let zero = table.distance.iter().position(|&d| d > 0.0).unwrap();
    assert_eq!(table.count[zero - 1] + table.count[zero], 0);
    assert!(table.t_xy[zero - 1].is_nan());
    // A bin of fewer than 10 samples has no means (null in the table), only its count:
    // in one frame, the deepest bins of the crystal hold a few particles each.
    let mut one = EdgeProfile::new(ProfileParams::default()).unwrap();
    one.accumulate(&analyzed(frame(region, pos.clone())));
    let one = one.finish().unwrap();
    assert!(
        one.count.iter().any(|&n| n > 0 && n < 10),
        "no sparse bin: {:?}",
        one.count
    );
    for table in [&table, &one] {
        for k in 0..table.count.len() {
            let means = [table.t_xy[k], table.t_z[k], table.density[k], table.psi4[k]];
            let enough = table.count[k] >= analyze::temperature::MIN_PARTICLES as u64;
            assert!(
                means.iter().all(|m| m.is_finite() == enough),
                "bin {k}: {} samples, {means:?}",
                table.count[k]
            );
        }
    }
}

#[test]
fn edge_profile_without_a_boundary_is_an_error() {
    let mut p = EdgeProfile::new(ProfileParams::default()).unwrap();
    p.accumulate(&analyzed(square_bilayer(6, 0.75)));
    assert!(matches!(p.finish(), Err(Error::NoFrames { .. })));
    assert!(
        EdgeProfile::new(ProfileParams {
            bin_width: 0.0,
            ..ProfileParams::default()
        })
        .is_err()
    );
}

/// The step response reads the fall of A_c/A_p after the step from the frame rows: the
/// reference is the mean before the step, the times are the first frames at or below
/// half of it and at zero.
#[test]
fn step_response_times_the_fall_to_half_and_to_nothing() {
    let summary = analyzed(square_bilayer(6, 0.75)).structure.summary;
    let row = |time: f64, gamma: f64, area: f64| analyze::FrameRow {
        time,
        step: 0,
        gamma,
        drive_phase: 0.0,
        stage: None,
        measuring: true,
        level: 0,
        summary: analyze::FrameSummary {
            square_area_fraction: area,
            ..summary
        },
    };
    let rows = [
        row(0.0, 2.0, 0.6),
        row(0.5, 2.0, 0.4),
        row(1.0, 3.0, 0.5),
        row(1.5, 3.0, 0.25),
        row(2.0, 3.0, 0.1),
        row(2.5, 3.0, 0.0),
    ];
    let r = analyze::step::step_response(&rows, 2.0, 3.0, 1.0);
    assert_eq!(r.reference, Some(0.5));
    assert_eq!(r.after.len(), 4);
    assert_eq!((r.time_to_half, r.time_to_zero), (Some(0.5), Some(1.5)));
    let r = analyze::step::step_response(&rows[..5], 2.0, 3.0, 1.0);
    assert_eq!(r.time_to_zero, None);
}

/// `value` within the relative `tolerance` of the `exact` one.
fn assert_near(what: &str, value: f64, exact: f64, tolerance: f64) {
    assert!(
        (value / exact - 1.0).abs() < tolerance,
        "{what} = {value} against the exact {exact} (tolerance {tolerance})"
    );
}

/// The crystal of issue 26: a circular two-layer square patch of radius R = 16 σ
/// (projected spacing a = 0.75 σ, turned 7° at t = 0) centred at `start`, in a periodic
/// 48 × 48 σ box filled with a random liquid to ρ = 0.8, over 50 frames. The patch
/// drifts (0.06, −0.04) σ and turns `turn` rad per frame; each crystal particle sits at
/// its moving site plus Gaussian noise of rms u_i = a (0.04 + 0.03 (r_i/R)²) per axis,
/// r_i its site's distance from the centre; the liquid random-walks 0.05 σ per frame per
/// axis in the frame drifting with the crystal. Returns the ratios and the exact ones
/// over the particles measured: classic √(2(1 − 1/W) ⟨u_i²⟩)/a, relative
/// 4 Σ b_i u_i² / (a² Σ b_i) over each particle's b_i bonds (γ_L = 2(u_i² + u_j²)/a² per
/// bond for independent noise).
fn turning_patch(start: [f64; 2], turn: f64, seed: u64) -> (analyze::LindemannResult, f64, f64) {
    let (a, radius, side, frames) = (0.75, 16.0, 48.0, 50usize);
    let (drift, walk) = ([0.06, -0.04], 0.05);
    let region = PlaneBox::periodic(side, side).unwrap();
    let mut r = rng(seed);
    let reach = (radius / a) as i32 + 1;
    let mut sites = Vec::new();
    for i in -reach..=reach {
        for j in -reach..=reach {
            let s = [i as f64 * a, j as f64 * a];
            if s[0].hypot(s[1]) <= radius {
                let z = if (i + j).rem_euclid(2) == 0 {
                    Z_LOW
                } else {
                    Z_HIGH
                };
                sites.push([s[0], s[1], z]);
            }
        }
    }
    let rms: Vec<f64> = sites
        .iter()
        .map(|s| a * (0.04 + 0.03 * (s[0].hypot(s[1]) / radius).powi(2)))
        .collect();
    let place = |t: usize, s: [f64; 3]| -> [f64; 3] {
        let (sin, cos) = (7f64.to_radians() + turn * t as f64).sin_cos();
        let p = region.wrap_point([
            start[0] + drift[0] * t as f64 + cos * s[0] - sin * s[1],
            start[1] + drift[1] * t as f64 + sin * s[0] + cos * s[1],
        ]);
        [p[0], p[1], s[2]]
    };
    let crystal: Vec<[f64; 3]> = sites.iter().map(|&s| place(0, s)).collect();
    let outside = |x: f64, y: f64| {
        let d = region.delta(start, [x, y]);
        d[0].hypot(d[1]) > radius + 0.5
    };
    let mut liquid = random_liquid(region, 0.8, &crystal, outside, &mut r);
    let step = rand_distr::Normal::new(0.0, walk).unwrap();
    let mut acc = Lindemann::new(LindemannParams::default()).unwrap();
    for t in 0..frames {
        let mut positions: Vec<[f64; 3]> = sites
            .iter()
            .zip(&rms)
            .map(|(&s, &u)| {
                let noise = rand_distr::Normal::new(0.0, u).unwrap();
                let p = place(t, s);
                [
                    p[0] + noise.sample(&mut r),
                    p[1] + noise.sample(&mut r),
                    p[2],
                ]
            })
            .collect();
        if t > 0 {
            for p in &mut liquid {
                p[0] += drift[0] + step.sample(&mut r);
                p[1] += drift[1] + step.sample(&mut r);
            }
        }
        positions.extend(&liquid);
        for p in &mut positions {
            let w = region.wrap_point([p[0], p[1]]);
            (p[0], p[1]) = (w[0], w[1]);
        }
        let mut f = frame(region, positions);
        f.time = 0.1 * t as f64;
        acc.accumulate(&analyzed(f)).unwrap();
    }
    let res = acc.finish().unwrap();
    let u2 = |id: u32| rms[id as usize].powi(2);
    assert!(
        res.per_particle
            .iter()
            .all(|p| (p.id as usize) < sites.len()),
        "a liquid particle was measured"
    );
    let n = res.per_particle.len() as f64;
    let w = frames as f64;
    let classic =
        (2.0 * (1.0 - 1.0 / w) * res.per_particle.iter().map(|p| u2(p.id)).sum::<f64>() / n).sqrt()
            / a;
    let bonds: usize = res.per_particle.iter().map(|p| p.bonds).sum();
    let relative = 4.0
        * res
            .per_particle
            .iter()
            .map(|p| p.bonds as f64 * u2(p.id))
            .sum::<f64>()
        / (a * a * bonds as f64);
    println!(
        "start {start:?}, turn {turn} rad/frame: L = {:.5} (exact {classic:.5}), γ_L = {:.5} (exact {relative:.5}), {} of {} crystal particles in {} crystallite(s) ({} spanning the box), rotation {:.5} rad, drift {:.4} σ, a = {:.5}",
        res.classic,
        res.relative,
        res.particles,
        sites.len(),
        res.crystallites,
        res.spanning_crystallites,
        res.max_rotation,
        res.max_drift,
        res.lattice_spacing
    );
    assert_eq!(res.crystallites, 1);
    assert!(
        res.particles * 10 >= sites.len() * 9,
        "{} measured",
        res.particles
    );
    let total_drift = (frames - 1) as f64 * drift[0].hypot(drift[1]);
    assert!(
        (res.max_drift / total_drift - 1.0).abs() < 0.01,
        "drift {}",
        res.max_drift
    );
    let total_turn = (frames - 1) as f64 * turn;
    if turn == 0.0 {
        assert!(res.max_rotation < 0.002, "rotation {}", res.max_rotation);
    } else {
        assert!(
            (res.max_rotation / total_turn - 1.0).abs() < 0.01,
            "rotation {} of {total_turn}",
            res.max_rotation
        );
    }
    assert_near("L", res.classic, classic, 0.02);
    assert_near("γ_L", res.relative, relative, 0.03);
    (res, classic, relative)
}

/// Issue 26, inside the box: the patch never touches the boundary.
#[test]
fn turning_patch_inside_the_box_gives_the_exact_ratios() {
    let (res, ..) = turning_patch([22.53, 24.98], 0.2f64.to_radians(), 26);
    assert_eq!(res.spanning_crystallites, 0);
}

/// Issue 26, straddling the x boundary in every frame, drift only.
#[test]
fn drifting_patch_across_the_boundary_gives_the_exact_ratios() {
    let (res, ..) = turning_patch([-1.47, 24.98], 0.0, 27);
    assert_eq!(res.spanning_crystallites, 0);
}

/// Issue 26, straddling the x boundary in every frame, drifting and turning: the patch
/// is made whole before its rotation is fitted (before, L came out 0.733 and the
/// rotation 0.0126 rad of 0.171).
#[test]
fn turning_patch_across_the_boundary_gives_the_exact_ratios() {
    let (res, ..) = turning_patch([-1.47, 24.98], 0.2f64.to_radians(), 28);
    assert_eq!(res.spanning_crystallites, 0);
}

/// Issue 26, part 2: near melting (u = 0.15 a) the labels flicker, and the population
/// (square in at least half the frames) keeps the least-displaced particles, so its
/// ratio is low. The ratios over every particle of the crystallites of the window's mean
/// positions are the crystal's: here one crystallite filling the periodic box (it spans
/// it, so only its drift is removed: 2 of 2N degrees of freedom), classic
/// √(2(1 − 1/W)(1 − 1/N)) u/a and relative 4u²/a², within 2 % and 3 %.
#[test]
fn near_melting_every_particle_of_the_crystal_gives_the_exact_ratios() {
    let (n, a, frames, u_over_a) = (40usize, 0.75, 40usize, 0.15);
    let base = square_bilayer(n, a);
    let mut r = rng(2612);
    let mut acc = Lindemann::new(LindemannParams::default()).unwrap();
    let mut square = 0usize;
    for t in 0..frames {
        let mut f = base.clone();
        f.time = 0.1 * t as f64;
        jitter_xy(&mut f.positions, u_over_a * a, &mut r);
        let f = analyzed(f);
        square += f
            .structure
            .phase
            .iter()
            .filter(|&&p| p == analyze::Phase::Square)
            .count();
        acc.accumulate(&f).unwrap();
    }
    let res = acc.finish().unwrap();
    let crystal = res.crystal.expect("the mean positions are a crystal");
    let (w, big_n) = (frames as f64, (n * n) as f64);
    let classic = (2.0 * (1.0 - 1.0 / w) * (1.0 - 1.0 / big_n)).sqrt() * u_over_a;
    let relative = 4.0 * u_over_a * u_over_a;
    let share = res.population_share().unwrap();
    println!(
        "u = {u_over_a} a, W = {frames}: {:.1} % square per frame; population {} of {} (share {share:.4}): L = {:.5}, γ_L = {:.5}; every particle: L = {:.5} (exact {classic:.5}), γ_L = {:.5} (exact {relative:.5}), a = {:.5}",
        100.0 * square as f64 / (frames * n * n) as f64,
        res.particles,
        crystal.particles,
        res.classic,
        res.relative,
        crystal.classic,
        crystal.relative,
        crystal.lattice_spacing
    );
    for c in &res.convergence {
        println!(
            "  W = {:>2}: {} of {} sub-windows, L_all = {:?}, γ_L,all = {:?}",
            c.frames, c.measured_all, c.windows, c.classic_all, c.relative_all
        );
    }
    assert_eq!((crystal.particles, crystal.crystallites), (n * n, 1));
    assert_eq!(
        crystal.spanning_crystallites, 1,
        "the crystal fills the box"
    );
    assert!((crystal.lattice_spacing / a - 1.0).abs() < 0.01);
    assert_near("L over every particle", crystal.classic, classic, 0.02);
    assert_near("γ_L over every particle", crystal.relative, relative, 0.03);
    // The population is a small, biased part of the crystal.
    assert!(share < 0.5, "share {share}");
    assert_eq!(share, res.particles as f64 / big_n);
    assert!(res.classic < 0.97 * crystal.classic && res.relative < 0.97 * crystal.relative);
    // Every sub-window measures the whole crystal, and shorter windows give less:
    // √(1 − 1/T).
    let first = &res.convergence[0];
    assert_eq!(
        (first.measured_all, first.classic_all),
        (1, Some(crystal.classic))
    );
    for pair in res.convergence.windows(2) {
        let (long, short) = (&pair[0], &pair[1]);
        assert_eq!(short.measured_all, short.windows);
        let expect = ((1.0 - 1.0 / short.frames as f64) / (1.0 - 1.0 / long.frames as f64)).sqrt();
        let ratio = short.classic_all.unwrap() / long.classic_all.unwrap();
        assert!(
            (ratio / expect - 1.0).abs() < 0.02,
            "W {} → {}: {ratio} vs {expect}",
            long.frames,
            short.frames
        );
    }
}
