//! ALG1 through harmonic disk coordinates of the network's own walk (§5.4.2; non-planar
//! domains and the uniform walk).
use conformal::walks::coords::DiskCoordinates;
use conformal::walks::localize::{distance, integrate};
use conformal::walks::network::{Domain, WeightKind};
use conformal::walks::random_walk::simulate;
use conformal::walks::{HarmonicMeasure, WalkParams};
use rand::{Rng, SeedableRng};

/// The exit mean of the disk coordinates equals the source's coordinates (two computations:
/// row solves vs the harmonic extension), so ALG1 mapped back is unbiased at every node for
/// the uniform walk, where the plain positions are biased (planted contrast: raw ALG1's exact
/// bias ≥ 0.01 somewhere, the mapped one ≤ 1e-9 everywhere); on the terrain the raw
/// positions' exit mean lies in the boundary plane (bias ≥ the height), the mapped one is 0.
#[test]
fn mapped_alg1_is_unbiased_for_the_walk_that_ran() {
    for dom in [Domain::Disk, Domain::Irregular, Domain::Terrain] {
        let net = dom.tm(600, WeightKind::Uniform).unwrap();
        let hm = HarmonicMeasure::new(&net).unwrap();
        let dc = DiskCoordinates::new(&hm).unwrap();
        let (mut worst_map, mut worst_raw) = (0.0f64, 0.0f64);
        for &v in net.interior.iter().step_by(7) {
            let w = hm.row(v).unwrap();
            let (mut m, mut r) = ([0.0; 2], [0.0; 3]);
            for (k, &b) in net.boundary.iter().enumerate() {
                for d in 0..2 {
                    m[d] += w[k] * dc.uv[b][d];
                }
                for d in 0..3 {
                    r[d] += w[k] * net.positions[b][d];
                }
            }
            assert!((m[0] - dc.uv[v][0]).hypot(m[1] - dc.uv[v][1]) < 1e-10, "{dom:?} node {v}");
            let back = dc.to_surface(&net, m).unwrap();
            worst_map = worst_map.max(distance(back, net.positions[v]));
            worst_raw = worst_raw.max(distance(r, net.positions[v]));
        }
        eprintln!("{dom:?}: exact ALG1 bias, mapped {worst_map:.2e}, raw positions {worst_raw:.4}");
        assert!(worst_map < 1e-9 && worst_raw > 0.01, "{dom:?}: {worst_map} {worst_raw}");
    }
    let holes = Domain::Holes.tm(600, WeightKind::Uniform).unwrap();
    assert!(DiskCoordinates::new(&HarmonicMeasure::new(&holes).unwrap()).is_err());
}

/// The chapter's non-planar experiment for ALG1 (terrain TM ≈ 1000 nodes, uniform walk,
/// 100 messages, 100 seeded random sources): mapped ALG1's Error_ave, beside raw-position
/// ALG1 on the planar irregular domain for scale. Asserted ≤ 0.12 (measured 0.069, README; the chapter 0.08 for its MLE).
#[test]
fn terrain_alg1_through_the_disk() {
    let net = Domain::Terrain.tm(1000, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let dc = DiskCoordinates::new(&hm).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let (mut tot, mut raw) = (0.0, 0.0);
    for s in 0..100u64 {
        let v = net.interior[rng.random_range(0..net.interior.len())];
        let h = simulate(&net, v, &WalkParams { n_walks: 100, seed: 77 + s, max_steps: 10_000_000 }).unwrap();
        let (p, _) = dc.integrate(&net, &h.counts).unwrap();
        tot += distance(p, net.positions[v]);
        raw += distance(integrate(&net, &h.counts).unwrap(), net.positions[v]);
    }
    let (ave, ave_raw) = (tot / 100.0, raw / 100.0);
    eprintln!("terrain TM ALG1 Error_ave: through the disk {ave:.4}, raw positions {ave_raw:.4}");
    assert!(ave <= 0.12 && ave < ave_raw, "{ave} vs raw {ave_raw}");
}

/// The ALG1 dispatcher: planar networks (TM and UDG) integrate with the positions, the
/// terrain TM goes through the disk, the terrain UDG is a typed error saying why (never the
/// silent raw 3D average); planarity is decided exactly (one node lifted by 1e-12 is not
/// planar).
#[test]
fn alg1_routes_are_explicit() {
    use conformal::walks::coords::{alg1, is_planar, Alg1Route, MapBack};
    use conformal::walks::random_walk::{simulate, WalkParams};
    use conformal::walks::{Domain, HarmonicMeasure, WalksError, WeightKind};
    let run = |net: &conformal::walks::Network| {
        let hm = HarmonicMeasure::new(net).unwrap();
        let h = simulate(net, net.interior[net.interior.len() / 3], &WalkParams { n_walks: 300, seed: 5, max_steps: 10_000_000 }).unwrap();
        alg1(&hm, &h.counts).map(|a| a.route)
    };
    let disk = Domain::Disk.tm(400, WeightKind::Uniform).unwrap();
    assert_eq!(run(&disk).unwrap(), Alg1Route::Planar);
    let udg = Domain::Irregular.udg(600, 10.0, 2).unwrap();
    assert_eq!(run(&udg).unwrap(), Alg1Route::Planar);
    let terrain = Domain::Terrain.tm(500, WeightKind::Uniform).unwrap();
    assert!(matches!(run(&terrain).unwrap(), Alg1Route::Disk { .. }));
    let tudg = Domain::Terrain.udg(600, 10.0, 2).unwrap();
    assert!(matches!(run(&tudg).unwrap(), Alg1Route::Disk { map_back: MapBack::LocalAffine, .. }));
    // a non-planar UDG with holes: the holes UDG lifted onto z = 0.2 x² — still a typed
    // error saying why (its sensors are three bands, not one), never the raw 3D average
    let e = run(&lifted_holes_udg()).unwrap_err();
    assert!(matches!(e, WalksError::Alg1Unavailable(_)), "{e}");
    assert!(e.to_string().contains("mle") && e.to_string().contains("band"), "{e}");
    let mut p = disk.positions.clone();
    assert!(is_planar(&p));
    p[7][2] += 1e-12;
    assert!(!is_planar(&p));
}

/// The holes UDG (600 nodes, seed 2) lifted onto `z = 0.2 x²`, the same sensors and radius.
fn lifted_holes_udg() -> conformal::walks::Network {
    let flat = Domain::Holes.udg(600, 10.0, 2).unwrap();
    let r = (10.0 * Domain::Holes.area_perimeter().0 / (std::f64::consts::PI * 600.0)).sqrt();
    let pts = flat.positions.iter().map(|p| [p[0], p[1], 0.2 * p[0] * p[0]]).collect();
    conformal::walks::Network::unit_disk_graph(pts, r, flat.is_boundary.clone()).unwrap()
}

/// Terrain UDG ALG1 experiment: `n` seeded sources, `m` walks each; Error_ave of ALG1 through
/// `dc` (an optional planted defect applied to the disk estimate before mapping back).
fn udg_alg1_error(net: &conformal::walks::Network, dc: &DiskCoordinates, defect: fn([f64; 2]) -> [f64; 2]) -> f64 {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut tot = 0.0;
    for s in 0..100u64 {
        let v = net.interior[rng.random_range(0..net.interior.len())];
        let h = simulate(net, v, &WalkParams { n_walks: 100, seed: 77 + s, max_steps: 10_000_000 }).unwrap();
        let (_, w) = dc.integrate(net, &h.counts).unwrap();
        let p = dc.to_surface(net, defect(w)).unwrap();
        tot += distance(p, net.positions[v]);
    }
    tot / 100.0
}

/// ALG1 on the non-planar UDG (terrain, 1000 nodes, mean degree 10, 100 messages, 100 seeded
/// sources): the sensor band on the circle by angle, the harmonic extension of the walk, the
/// local affine map back. The exit mean of the disk coordinates is the source's disk point
/// (1e-10: the coordinates are harmonic for the walk that ran), and mapping that point back
/// lands near the source (the map-back bias, mean over nodes, asserted ≤ 2× the README's
/// figure); Error_ave asserted ≤ 2× the README's figure. Planted defects: the sensors put on
/// the circle in id order instead of by angle (a wrong boundary ordering), and the disk
/// estimate mapped back with u and v swapped (a wrong map back) — each at least doubles the
/// error. Determinism: two constructions give the same bits.
#[test]
fn terrain_udg_alg1_through_the_disk() {
    use conformal::walks::coords::{band_angles, MapBack};
    let net = Domain::Terrain.udg(1000, 10.0, 1).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let dc = DiskCoordinates::new(&hm).unwrap();
    assert_eq!(dc.map_back(), MapBack::LocalAffine);
    let (mut worst_mean, mut bias) = (0.0f64, 0.0);
    let sample: Vec<usize> = net.interior.iter().copied().step_by(5).collect();
    for &v in &sample {
        let w = hm.row(v).unwrap();
        let mut m = [0.0; 2];
        for (k, &b) in net.boundary.iter().enumerate() {
            for d in 0..2 {
                m[d] += w[k] * dc.uv[b][d];
            }
        }
        worst_mean = worst_mean.max((m[0] - dc.uv[v][0]).hypot(m[1] - dc.uv[v][1]));
        bias += distance(dc.to_surface(&net, m).unwrap(), net.positions[v]) / sample.len() as f64;
    }
    let ave = udg_alg1_error(&net, &dc, |w| w);
    // the fit size (informational): Error_ave and map-back bias for k = 6 … 40
    for k in [6, 8, 12, 20, 40] {
        let d = DiskCoordinates::new(&hm).unwrap().with_fit_nodes(k);
        let b: f64 = sample.iter().map(|&v| {
            let w = hm.row(v).unwrap();
            let mut m = [0.0; 2];
            for (j, &bb) in net.boundary.iter().enumerate() {
                m[0] += w[j] * d.uv[bb][0];
                m[1] += w[j] * d.uv[bb][1];
            }
            distance(d.to_surface(&net, m).unwrap(), net.positions[v])
        }).sum::<f64>() / sample.len() as f64;
        eprintln!("k = {k}: Error_ave {:.4}, map-back bias {b:.4}", udg_alg1_error(&net, &d, |w| w));
    }
    // planted defect 1: the sensors on the circle in id order (uniform spacing), not by angle
    let nb = net.boundary.len();
    let ids: Vec<f64> = (0..nb).map(|k| 2.0 * std::f64::consts::PI * k as f64 / nb as f64).collect();
    let wrong_order = DiskCoordinates::from_boundary_angles(&hm, &ids).unwrap();
    let ave_order = udg_alg1_error(&net, &wrong_order, |w| w);
    // planted defect 2: the disk estimate mapped back with u and v swapped
    let ave_swap = udg_alg1_error(&net, &dc, |w| [w[1], w[0]]);
    eprintln!("terrain UDG ({} nodes, {nb} sensors) ALG1: exit-mean error {worst_mean:.1e}, map-back bias {bias:.4}, Error_ave {ave:.4}; planted: id-order boundary {ave_order:.4}, swapped map back {ave_swap:.4}", net.n_nodes());
    assert!(worst_mean < 1e-10, "{worst_mean}");
    assert!(bias <= 2.0 * BIAS_README, "map-back bias {bias}");
    assert!(ave <= 2.0 * ALG1_TERRAIN_UDG_README && ave >= 0.5 * ALG1_TERRAIN_UDG_README, "{ave}");
    assert!(ave_order >= 2.0 * ave && ave_swap >= 2.0 * ave, "{ave} {ave_order} {ave_swap}");
    // determinism: the same construction, the same bits
    let again = DiskCoordinates::new(&hm).unwrap();
    assert!(dc.uv.iter().zip(&again.uv).all(|(a, b)| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())));
    assert_eq!(band_angles(&net).unwrap(), band_angles(&net).unwrap());
    assert_eq!(udg_alg1_error(&net, &again, |w| w).to_bits(), ave.to_bits());
}

/// README figures for the terrain UDG (1000 nodes, seed 1, 100 messages, 100 sources).
const ALG1_TERRAIN_UDG_README: f64 = 0.095;
const BIAS_README: f64 = 0.024;
