//! Per-frame structure on configurations with known answers: analytic lattices, random
//! liquids, crystal patches, symmetry operations, and the brute-force reference.

mod common;

use analyze::neighbors::{brute_force, brute_force_voronoi};
use analyze::{
    BondOrder, NeighborList, NeighborQuery, NeighborRule, Phase, PhaseParams, PlaneBox,
    analyze_frame,
};
use common::*;

const RULES_SQUARE: [NeighborRule; 4] = [
    NeighborRule::Nearest { k: 4 },
    NeighborRule::Ball { r: 1.2 * 0.75 },
    NeighborRule::Voronoi,
    NeighborRule::VoronoiWeighted,
];

fn params_with(square: NeighborRule, hexagonal: NeighborRule) -> PhaseParams {
    PhaseParams {
        square_neighbors: square,
        hexagonal_neighbors: hexagonal,
        ..PhaseParams::default()
    }
}

#[test]
fn perfect_square_bilayer_is_all_square_with_unit_psi4() {
    let a = 0.75;
    for rule in RULES_SQUARE {
        let result = analyze_frame(
            square_bilayer(12, a),
            &params_with(rule, NeighborRule::VoronoiWeighted),
        )
        .unwrap();
        let s = &result.structure;
        for (i, p) in s.psi4.iter().enumerate() {
            assert!(
                (p.norm() - 1.0).abs() < 1e-12,
                "{rule:?}: |ψ₄({i})| = {}",
                p.norm()
            );
        }
        assert!(s.phase.iter().all(|&p| p == Phase::Square), "{rule:?}");
        assert!(s.psi4_coherence.iter().all(|&c| (c - 1.0).abs() < 1e-12));
        assert!(s.other_layer_fraction.iter().all(|&f| f == 1.0));
        assert_eq!(s.summary.square_fraction, 1.0);
        assert_eq!(s.clusters.len(), 1);
        assert_eq!(s.summary.largest_cluster_size, 144);
        assert!((s.summary.square_area_fraction - 1.0).abs() < 1e-12);
        assert!(
            s.edge_distance.is_none(),
            "an all-square frame has no crystal boundary"
        );
    }
}

#[test]
fn perfect_triangular_monolayer_is_all_hexagonal_with_unit_psi6() {
    let a = 1.0;
    let rules = [
        NeighborRule::Nearest { k: 6 },
        NeighborRule::Ball { r: 1.2 * a },
        NeighborRule::Voronoi,
        NeighborRule::VoronoiWeighted,
    ];
    for rule in rules {
        let result =
            analyze_frame(triangular_monolayer(12, 14, a), &params_with(rule, rule)).unwrap();
        let s = &result.structure;
        for (i, p) in s.psi6.iter().enumerate() {
            assert!(
                (p.norm() - 1.0).abs() < 1e-12,
                "{rule:?}: |ψ₆({i})| = {}",
                p.norm()
            );
            assert!(
                s.psi4[i].norm() < 1e-12,
                "{rule:?}: a triangular lattice has ψ₄ = 0"
            );
        }
        assert!(s.phase.iter().all(|&p| p == Phase::Hexagonal), "{rule:?}");
        assert_eq!(s.summary.hexagonal_fraction, 1.0);
        assert_eq!(s.summary.square_area, 0.0);
        // No square particle: +0.0, not the −0.0 of an empty float sum (the viewer file
        // and the figures print it as it is).
        assert!(s.summary.square_area.is_sign_positive());
        assert!(s.summary.square_area_fraction.is_sign_positive());
        // The ρ convention: a close-packed monolayer has ρ = 1.
        assert!((result.frame.packing_fraction() - 1.0).abs() < 1e-12);
    }
}

fn random_liquid_frame(seed: u64, rho: f64, side: f64) -> analyze::Frame {
    dense_liquid(side, rho, &mut rng(seed))
}

/// Calibration of the defaults, liquid side: random non-overlapping liquids at ρ = 0.8
/// in the 1.75 σ gap are (almost) never called crystal.
#[test]
fn calibration_random_dense_liquid_is_liquid() {
    for seed in 1..=3 {
        let f = random_liquid_frame(seed, 0.8, 30.0);
        assert!((f.packing_fraction() - 0.8).abs() < 2e-3);
        let s = analyze_frame(f, &PhaseParams::default()).unwrap().structure;
        println!(
            "seed {seed}: square {:.4}, hexagonal {:.4}, liquid {:.4}",
            s.summary.square_fraction, s.summary.hexagonal_fraction, s.summary.liquid_fraction
        );
        assert!(
            s.summary.square_fraction < 0.01,
            "square fraction {}",
            s.summary.square_fraction
        );
        assert!(
            s.summary.hexagonal_fraction < 0.01,
            "hexagonal fraction {}",
            s.summary.hexagonal_fraction
        );
        assert!(s.summary.square_area_fraction < 0.01);
    }
}

/// Calibration of the defaults, crystal side: lattices with independent Gaussian
/// jitter of rms s per axis keep their labels (all of them at s/a = 0.05, nearly all
/// at 0.08, i.e. a classic Lindemann ratio ≈ 0.11).
#[test]
fn calibration_jittered_crystals_keep_their_labels() {
    let mut r = rng(3);
    for (s_over_a, min_fraction) in [(0.05, 1.0), (0.08, 0.95)] {
        let (mut square, mut hexagonal, mut total) = (0, 0, 0);
        for _ in 0..5 {
            let a = 0.75;
            let mut f = square_bilayer(20, a);
            jitter_xy(&mut f.positions, s_over_a * a, &mut r);
            square += analyze_frame(f, &PhaseParams::default())
                .unwrap()
                .structure
                .summary
                .square_count;
            let mut f = triangular_monolayer(20, 20, 1.0);
            jitter_xy(&mut f.positions, s_over_a, &mut r);
            hexagonal += analyze_frame(f, &PhaseParams::default())
                .unwrap()
                .structure
                .summary
                .hexagonal_count;
            total += 400;
        }
        let (square, hexagonal) = (
            square as f64 / total as f64,
            hexagonal as f64 / total as f64,
        );
        println!(
            "s/a = {s_over_a}: square bilayer {square:.4} square, triangular {hexagonal:.4} hexagonal"
        );
        assert!(square >= min_fraction && hexagonal >= min_fraction);
    }
}

/// Trap 1: |ψ₄| alone is high for a noticeable share of a random dense liquid; the
/// layer and coherence tests reject nearly all of them.
#[test]
fn bare_psi4_threshold_labels_a_dense_liquid_square_but_the_classifier_does_not() {
    let params = PhaseParams::default();
    let mut bare = 0usize;
    let mut classified = 0usize;
    let mut total = 0usize;
    for seed in 10..12 {
        let s = analyze_frame(random_liquid_frame(seed, 0.8, 30.0), &params)
            .unwrap()
            .structure;
        bare += s
            .psi4
            .iter()
            .filter(|p| p.norm() >= params.psi4_min)
            .count();
        classified += s.summary.square_count;
        total += s.phase.len();
    }
    let (bare, classified) = (bare as f64 / total as f64, classified as f64 / total as f64);
    println!(
        "bare |ψ₄| ≥ {}: {bare:.4}; classifier: {classified:.4}",
        params.psi4_min
    );
    assert!(
        bare > 0.05,
        "the trap did not trigger: bare fraction {bare}"
    );
    assert!(
        classified < 0.1 * bare,
        "classifier fraction {classified} vs bare {bare}"
    );
}

/// Trap 2: on a slightly jittered square lattice plain Voronoi counts the tiny diagonal
/// facets as full neighbours (e^{4iθ} = −1 for them) and spoils ψ₄.
#[test]
fn plain_voronoi_spoils_psi4_on_a_jittered_square_lattice() {
    let a = 0.75;
    let mut f = square_bilayer(20, a);
    jitter_xy(&mut f.positions, 0.01 * a, &mut rng(7));
    let query = NeighborQuery::new(&f.projected(), f.region).unwrap();
    let mean_psi4 = |rule| {
        let psi = BondOrder::SQUARE.compute(&query.neighbors(rule).unwrap());
        psi.iter().map(|p| p.norm()).sum::<f64>() / psi.len() as f64
    };
    let plain = mean_psi4(NeighborRule::Voronoi);
    let weighted = mean_psi4(NeighborRule::VoronoiWeighted);
    let nearest = mean_psi4(NeighborRule::Nearest { k: 4 });
    println!("mean |ψ₄|: plain Voronoi {plain:.3}, weighted {weighted:.3}, 4 nearest {nearest:.3}");
    assert!(plain < 0.7, "plain Voronoi {plain}");
    assert!(weighted > 0.95, "weighted Voronoi {weighted}");
    assert!(nearest > 0.95, "4 nearest {nearest}");
    // And the classifier with its default (weighted) rule still calls it all square.
    let s = analyze_frame(f, &PhaseParams::default()).unwrap().structure;
    assert_eq!(s.summary.square_fraction, 1.0);
}

/// A square patch (jittered, so no exact ties) in a liquid filling a circular plate.
fn patch_on_plate(seed: u64, n: usize, diameter: f64) -> analyze::Frame {
    let a = 0.75;
    let half = 0.5 * n as f64 * a;
    let mut r = rng(seed);
    let mut patch = square_patch(n, a, [-half, -half]);
    jitter_xy(&mut patch, 0.01 * a, &mut r);
    let region = PlaneBox::disk(diameter).unwrap();
    let liquid = random_liquid(
        region,
        0.8,
        &patch,
        |x, y| x.abs() > half || y.abs() > half,
        &mut r,
    );
    patch.extend(liquid);
    frame(region, patch)
}

fn rotated(f: &analyze::Frame, angle: f64) -> analyze::Frame {
    let (s, c) = angle.sin_cos();
    let mut g = f.clone();
    for p in &mut g.positions {
        *p = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
    }
    g
}

#[test]
fn rotation_leaves_order_moduli_and_labels_unchanged() {
    let diameter = 30.0;
    let f = patch_on_plate(21, 10, diameter);
    let g = rotated(&f, 0.7);
    let interior = |p: &[f64; 3]| p[0].hypot(p[1]) < 0.5 * diameter - 4.0;
    for params in [
        params_with(
            NeighborRule::Nearest { k: 4 },
            NeighborRule::Nearest { k: 6 },
        ),
        PhaseParams::default(),
    ] {
        let a = analyze_frame(f.clone(), &params).unwrap().structure;
        let b = analyze_frame(g.clone(), &params).unwrap().structure;
        // With nearest-k every particle must agree; with Voronoi, cells touching the
        // (polygonal) rim may change, so compare particles well inside.
        let voronoi = params.square_neighbors == NeighborRule::VoronoiWeighted;
        let mut compared = 0;
        for i in 0..f.len() {
            if voronoi && !interior(&f.positions[i]) {
                continue;
            }
            compared += 1;
            assert!(
                (a.psi4[i].norm() - b.psi4[i].norm()).abs() < 1e-9,
                "{params:?} particle {i}"
            );
            assert!(
                (a.psi6[i].norm() - b.psi6[i].norm()).abs() < 1e-9,
                "{params:?} particle {i}"
            );
            assert!((a.psi4_coherence[i] - b.psi4_coherence[i]).abs() < 1e-9);
            assert_eq!(a.phase[i], b.phase[i], "{params:?} particle {i}");
        }
        assert!(compared > f.len() / 2);
        assert!(
            a.summary.square_count > 50,
            "the patch must be found: {}",
            a.summary.square_count
        );
    }
}

#[test]
fn quarter_turn_of_a_periodic_box_changes_nothing() {
    let a = 0.75;
    let region = PlaneBox::periodic(24.0, 18.0).unwrap();
    let mut r = rng(5);
    let mut pos = square_patch(10, a, [6.0, 5.0]);
    jitter_xy(&mut pos, 0.01 * a, &mut r);
    let liquid = random_liquid(
        region,
        0.8,
        &pos,
        |x, y| !((6.0..13.5).contains(&x) && (5.0..12.5).contains(&y)),
        &mut r,
    );
    pos.extend(liquid);
    let f = frame(region, pos);
    let mut g = f.clone();
    g.region = region.rotated_quarter();
    for p in &mut g.positions {
        *p = [-p[1], p[0], p[2]];
    }
    let sa = analyze_frame(f, &PhaseParams::default()).unwrap().structure;
    let sb = analyze_frame(g, &PhaseParams::default()).unwrap().structure;
    for i in 0..sa.phase.len() {
        assert!((sa.psi4[i].norm() - sb.psi4[i].norm()).abs() < 1e-9);
        assert!((sa.psi6[i].norm() - sb.psi6[i].norm()).abs() < 1e-9);
        assert!((sa.cell_area[i] - sb.cell_area[i]).abs() < 1e-9);
        assert_eq!(sa.phase[i], sb.phase[i]);
    }
    assert!((sa.summary.square_area_fraction - sb.summary.square_area_fraction).abs() < 1e-12);
}

fn assert_same_lists(a: &NeighborList, b: &NeighborList, what: &str) {
    assert_eq!(a.len(), b.len());
    for i in 0..a.len() {
        let mut x = a.bonds(i).to_vec();
        let mut y = b.bonds(i).to_vec();
        x.sort_by_key(|b| b.j);
        y.sort_by_key(|b| b.j);
        assert_eq!(
            x.iter().map(|b| b.j).collect::<Vec<_>>(),
            y.iter().map(|b| b.j).collect::<Vec<_>>(),
            "{what}: neighbours of {i}"
        );
        for (p, q) in x.iter().zip(&y) {
            assert!(
                (p.weight - q.weight).abs() < 1e-9,
                "{what}: weight of bond {i}-{}",
                p.j
            );
            assert!(
                (p.delta[0] - q.delta[0]).abs() < 1e-9 && (p.delta[1] - q.delta[1]).abs() < 1e-9
            );
        }
    }
}

#[test]
fn cell_list_agrees_with_the_brute_force_reference() {
    let rules = [
        NeighborRule::Nearest { k: 1 },
        NeighborRule::Nearest { k: 4 },
        NeighborRule::Nearest { k: 6 },
        NeighborRule::Ball { r: 0.9 },
        NeighborRule::Ball { r: 1.6 },
        NeighborRule::Voronoi,
        NeighborRule::VoronoiWeighted,
    ];
    // Periodic boxes down to a few cells across, and a plate; liquids of three densities.
    let cases = [
        (PlaneBox::periodic(14.0, 14.0).unwrap(), 0.8, 31),
        (PlaneBox::periodic(4.5, 4.5).unwrap(), 0.7, 32),
        (PlaneBox::periodic(20.0, 20.0).unwrap(), 0.3, 33),
        (PlaneBox::disk(16.0).unwrap(), 0.7, 34),
    ];
    for (region, rho, seed) in cases {
        let pos = match region {
            PlaneBox::Periodic { lx, .. } if rho > 0.6 => {
                dense_liquid(lx, rho, &mut rng(seed)).positions
            }
            _ => random_liquid(region, rho, &[], |_, _| true, &mut rng(seed)),
        };
        let points: Vec<[f64; 2]> = pos.iter().map(|p| [p[0], p[1]]).collect();
        let query = NeighborQuery::new(&points, region).unwrap();
        for rule in rules {
            let fast = query.neighbors(rule).unwrap();
            let slow = brute_force(&points, region, rule).unwrap();
            let what = format!("{region:?} ρ={rho} {rule:?}");
            assert_same_lists(&fast, &slow, &what);
            for order in [BondOrder::SQUARE, BondOrder::HEXAGONAL, BondOrder { k: 3 }] {
                let (pf, ps) = (order.compute(&fast), order.compute(&slow));
                for (x, y) in pf.iter().zip(&ps) {
                    assert!((x - y).norm() < 1e-12, "{what} ψ_{}", order.k);
                }
            }
        }
        let fast = query.voronoi().unwrap();
        let slow = brute_force_voronoi(&points, region).unwrap();
        for (x, y) in fast.areas.iter().zip(&slow.areas) {
            assert!((x - y).abs() < 1e-9);
        }
        // The cells tile the plate (a plate's rim is a circumscribed 256-gon).
        let total: f64 = fast.areas.iter().sum();
        let expected = match region {
            PlaneBox::Periodic { .. } => region.area(),
            PlaneBox::Disk { diameter } => {
                let m = analyze::voronoi::WALL_SIDES as f64;
                m * (std::f64::consts::PI / m).tan() * diameter * diameter / 4.0
            }
        };
        assert!(
            (total - expected).abs() < 1e-9 * expected,
            "{region:?}: Σ areas {total} vs {expected}"
        );
    }
}

#[test]
fn too_small_boxes_and_bad_rules_are_refused() {
    let pos = vec![[0.5, 0.5], [1.5, 0.5], [0.5, 1.5]];
    let region = PlaneBox::periodic(2.0, 2.0).unwrap();
    let q = NeighborQuery::new(&pos, region).unwrap();
    assert!(matches!(
        q.neighbors(NeighborRule::Ball { r: 1.5 }),
        Err(analyze::Error::BoxTooSmall { .. })
    ));
    assert!(matches!(
        q.neighbors(NeighborRule::Nearest { k: 5 }),
        Err(analyze::Error::NotEnoughNeighbors { k: 5, .. })
    ));
    assert!(q.neighbors(NeighborRule::Nearest { k: 0 }).is_err());
    assert!(q.neighbors(NeighborRule::Ball { r: -1.0 }).is_err());
    let outside = vec![[9.0, 0.0]];
    assert!(matches!(
        NeighborQuery::new(&outside, PlaneBox::disk(4.0).unwrap()),
        Err(analyze::Error::OutsidePlate { index: 0, .. })
    ));
}

/// A square patch of n × n sites (spacing a) in a liquid: A_c should be the patch's
/// n² a². The uncertain part is the patch's outer row of 4(n − 1) sites, whose cells
/// straddle the interface and whose classification depends on their liquid neighbours,
/// and the liquid row just outside it; the error bound is one row of width a along
/// the perimeter, |A_c − n² a²| ≤ 4 n a², a relative error of 4/n. The (n − 2)²
/// interior sites have cells of exactly a² (no liquid particle is within √2 a of them)
/// and must all be square, which gives the tighter lower bound A_c ≥ (n − 2)² a².
#[test]
fn square_patch_area_fraction_is_within_one_boundary_row() {
    let a = 0.75;
    for (n, side, seed) in [(8usize, 20.0, 41u64), (16, 30.0, 42)] {
        let region = PlaneBox::periodic(side, side).unwrap();
        let origin = [0.5 * (side - n as f64 * a); 2];
        let (lo, hi) = (origin[0], origin[0] + n as f64 * a);
        let mut pos = square_patch(n, a, origin);
        let liquid = random_liquid(
            region,
            0.8,
            &pos,
            |x, y| !((lo..hi).contains(&x) && (lo..hi).contains(&y)),
            &mut rng(seed),
        );
        pos.extend(liquid);
        let s = analyze_frame(frame(region, pos), &PhaseParams::default())
            .unwrap()
            .structure;
        let ac = s.summary.square_area_fraction * region.area();
        let exact = (n * n) as f64 * a * a;
        println!(
            "n = {n}: A_c = {ac:.3}, n²a² = {exact:.3}, relative error {:.3} (bound {:.3}); A_c/A_p = {:.4}",
            (ac - exact) / exact,
            4.0 / n as f64,
            s.summary.square_area_fraction
        );
        assert!((ac - exact).abs() <= 4.0 * n as f64 * a * a);
        assert!(ac >= ((n - 2) * (n - 2)) as f64 * a * a - 1e-9);
        for k in 0..n * n {
            let (i, j) = (k % n, k / n);
            if (1..n - 1).contains(&i) && (1..n - 1).contains(&j) {
                assert_eq!(s.phase[k], Phase::Square, "interior site ({i}, {j})");
                assert!((s.cell_area[k] - a * a).abs() < 1e-9);
            }
        }
        // The patch is one cluster, the largest.
        assert!(s.summary.largest_cluster_size >= (n - 2) * (n - 2));
        assert_eq!(s.cluster[n + 1], Some(0));
    }
}

#[test]
fn separate_patches_are_separate_clusters() {
    let a = 0.75;
    let region = PlaneBox::periodic(30.0, 20.0).unwrap();
    let mut pos = square_patch(10, a, [3.0, 5.0]);
    pos.extend(square_patch(6, a, [18.0, 5.0]));
    let inside = |x: f64, y: f64| {
        ((3.0..10.5).contains(&x) && (5.0..12.5).contains(&y))
            || ((18.0..22.5).contains(&x) && (5.0..9.5).contains(&y))
    };
    let liquid = random_liquid(region, 0.8, &pos, |x, y| !inside(x, y), &mut rng(51));
    pos.extend(liquid);
    let s = analyze_frame(frame(region, pos), &PhaseParams::default())
        .unwrap()
        .structure;
    assert!(s.clusters.len() >= 2);
    let (big, small) = (s.clusters[0], s.clusters[1]);
    assert!((64..=100 + 20).contains(&big.size), "big {big:?}");
    assert!((16..=36 + 12).contains(&small.size), "small {small:?}");
    assert_eq!(s.cluster[11], Some(0), "an interior site of the big patch");
    assert_eq!(
        s.cluster[100 + 7],
        Some(1),
        "an interior site of the small patch"
    );
    assert!((s.summary.largest_cluster_area - big.area).abs() < 1e-12);
    let total: f64 = s.clusters.iter().map(|c| c.area).sum();
    assert!((total - s.summary.square_area).abs() < 1e-9);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let f = patch_on_plate(61, 12, 28.0);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| analyze_frame(f.clone(), &PhaseParams::default()).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(3));
    assert_eq!(one, run(8));
}
