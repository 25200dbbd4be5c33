//! Networks, exact discrete harmonic measure, Monte Carlo walks (dissertation ch. 5).
use conformal::report::CheckPolicy;
use conformal::walks::harmonic_measure::{locate, HarmonicMeasureParams};
use conformal::walks::network::{Domain, Network, WeightKind};
use conformal::walks::random_walk::{simulate, WalkParams};
use conformal::walks::{HarmonicMeasure, WalksError};
use std::f64::consts::PI;

#[test]
fn generators_are_deterministic_and_sized() {
    let d = Domain::Disk.tm(1000, WeightKind::Uniform).unwrap();
    // V = 1 + 3k(k+1) with k = 18: 1027
    assert_eq!(d.n_nodes(), 1027);
    assert_eq!(d.boundary.len(), 6 * 18);
    for dom in [Domain::Disk, Domain::Irregular, Domain::Holes, Domain::Terrain] {
        let t = dom.tm(1000, WeightKind::Uniform).unwrap();
        assert!((t.n_nodes() as f64 - 1000.0).abs() < 150.0, "{dom:?}: {}", t.n_nodes());
        for p in &t.positions {
            assert!(p[0].abs() <= 1.0 + 1e-12 && p[1].abs() <= 1.0 + 1e-12 && (0.0..=1.0).contains(&p[2]));
        }
        let a = dom.udg(1000, 10.0, 7).unwrap();
        let b = dom.udg(1000, 10.0, 7).unwrap();
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.neighbors, b.neighbors);
        assert!(a.n_nodes() > 950, "{dom:?} kept {}", a.n_nodes());
        assert!((a.mean_valence() - 10.0).abs() < 2.5, "{dom:?} valence {}", a.mean_valence());
        let c = dom.udg(1000, 10.0, 8).unwrap();
        assert_ne!(a.positions, c.positions);
    }
    let (area, per) = Domain::Holes.area_perimeter();
    assert!((area - (2.0 - 2.0 * PI / 16.0)).abs() < 1e-12 && (per - (6.0 + PI)).abs() < 1e-12);
}

#[test]
fn typed_errors_name_the_node() {
    // node 2 is isolated
    let pos = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [5.0, 5.0, 0.0]];
    let e = Network::from_edges(pos.clone(), &[(0, 1, 1.0)], vec![true, false, false], vec![]).unwrap_err();
    assert!(matches!(e, WalksError::Unreachable { node: 2 }), "{e}");
    let e = Network::from_edges(pos.clone(), &[(0, 1, -1.0), (1, 2, 1.0)], vec![true, false, false], vec![]).unwrap_err();
    assert!(matches!(e, WalksError::BadWeight { u: 0, v: 1, .. }), "{e}");
    let e = Network::from_edges(pos, &[(0, 1, 1.0), (1, 2, 1.0)], vec![false, false, false], vec![]).unwrap_err();
    assert!(matches!(e, WalksError::Degenerate(_)), "{e}");
    let net = Domain::Disk.tm(100, WeightKind::Uniform).unwrap();
    let b = net.boundary[0];
    assert!(matches!(simulate(&net, b, &WalkParams::default()), Err(WalksError::BadNode { .. })));
    let hm = HarmonicMeasure::new(&net).unwrap();
    assert!(matches!(hm.row(b), Err(WalksError::BadNode { node, .. }) if node == b));
    // the step cap is a typed error naming the walk
    let e = simulate(&net, 0, &WalkParams { n_walks: 10, seed: 1, max_steps: 1 }).unwrap_err();
    assert!(matches!(e, WalksError::StepCap { source_node: 0, cap: 1, .. }), "{e}");
}

/// Rows by the transposed solve (one per source) equal rows of the column matrix (one solve per
/// boundary node): two computations of the same exit distribution; every row sums to 1.
#[test]
fn harmonic_measure_rows_and_columns_agree() {
    for net in [Domain::Irregular.tm(400, WeightKind::Uniform).unwrap(), Domain::Holes.udg(600, 10.0, 3).unwrap(), Domain::Terrain.tm(300, WeightKind::Uniform).unwrap()] {
        let hm = HarmonicMeasure::new(&net).unwrap();
        let (rows, report) = hm.matrix(&HarmonicMeasureParams::default()).unwrap();
        assert!(report.all_passed());
        let c = report.check("harmonic_measure_rows").unwrap();
        assert!(c.value < 1e-11, "{c:?}");
        for &k in &[0usize, net.interior.len() / 2, net.interior.len() - 1] {
            let (r, _) = hm.source(net.interior[k], &HarmonicMeasureParams::default()).unwrap();
            let d = r.iter().zip(&rows[k]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(d < 1e-12, "row {k}: {d}");
        }
    }
}

/// Thm 5.12: cotangent weights on a planar Delaunay mesh reproduce linear functions; uniform
/// weights on the same mesh do not (planted defect: the gate returns the report and rows).
#[test]
fn linear_reproduction_cotangent_vs_uniform() {
    let params = HarmonicMeasureParams { linear_reproduction: Some(1e-10), ..Default::default() };
    let net = Domain::Disk.tm(500, WeightKind::Cotangent).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let (_, report) = hm.matrix(&params).unwrap();
    let c = report.check("harmonic_measure_linear_reproduction").unwrap();
    assert!(c.pass && c.value < 1e-12, "{c:?}");
    let bad = Domain::Disk.tm(500, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&bad).unwrap();
    let err = hm.matrix(&params).unwrap_err();
    let WalksError::CheckFailed(f) = err else { panic!("expected a failed check") };
    let c = f.report.check("harmonic_measure_linear_reproduction").unwrap();
    assert!(!c.pass && c.value > 1e-4, "{c:?}");
    assert!(f.result::<Vec<Vec<f64>>>().is_some());
    let lenient = HarmonicMeasureParams { policy: CheckPolicy::Lenient, ..params };
    let (_, r) = hm.matrix(&lenient).unwrap();
    assert!(r.lenient && !r.all_passed());
}

/// Planted defects for the probability checks: a perturbed row fails, a negative entry fails.
#[test]
fn probability_check_catches_planted_defects() {
    let net = Domain::Disk.tm(200, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let mut row = hm.row(0).unwrap();
    let tol = HarmonicMeasureParams::default().sum_tolerance;
    assert!(verify::harmonic_measure::exit_distributions(std::slice::from_ref(&row), tol).pass);
    row[3] += 1e-6;
    assert!(!verify::harmonic_measure::exit_distributions(std::slice::from_ref(&row), tol).pass);
    row[3] -= 1e-6;
    // a negative entry with the sum kept at 1
    let x = row[4];
    row[4] = -x;
    row[5] += 2.0 * x;
    let c = verify::harmonic_measure::exit_distributions(&[row], tol);
    assert!(!c.pass && (c.value - x).abs() < 1e-15, "{c:?}");
}

/// Monte Carlo hits agree with the exact measure at every boundary node: the largest
/// standardized deviation is below the Bonferroni bound (family-wise α = 1e-3), and a
/// planted defect (hits of another source) fails it.
#[test]
fn monte_carlo_matches_exact_measure() {
    let net = Domain::Disk.tm(300, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let src = net.interior[40];
    let exact = hm.row(src).unwrap();
    let hits = simulate(&net, src, &WalkParams { n_walks: 200_000, seed: 11, max_steps: 1_000_000 }).unwrap();
    assert_eq!(hits.counts.iter().sum::<u64>(), 200_000);
    let m = net.boundary.len();
    let zmax = verify::harmonic_measure::bonferroni_z(m, 1e-3);
    assert!(zmax > 3.0 && zmax < 5.0, "{zmax}");
    let c = verify::harmonic_measure::monte_carlo_agreement(&hits.counts, &exact, zmax);
    assert!(c.pass, "{c:?}");
    eprintln!("MC vs exact: {}", c.detail);
    // thread count does not change the hits
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let again = pool.install(|| simulate(&net, src, &WalkParams { n_walks: 200_000, seed: 11, max_steps: 1_000_000 }).unwrap());
    assert_eq!(again, hits);
    // planted: hits of a different source
    let other = simulate(&net, net.interior[net.interior.len() - 1], &WalkParams { n_walks: 200_000, seed: 11, max_steps: 1_000_000 }).unwrap();
    assert!(!verify::harmonic_measure::monte_carlo_agreement(&other.counts, &exact, zmax).pass);
    // cotangent (non-uniform) transitions too
    let cot = Domain::Disk.tm(300, WeightKind::Cotangent).unwrap();
    let hm = HarmonicMeasure::new(&cot).unwrap();
    let exact = hm.row(src).unwrap();
    let hits = simulate(&cot, src, &WalkParams { n_walks: 200_000, seed: 12, max_steps: 1_000_000 }).unwrap();
    let c = verify::harmonic_measure::monte_carlo_agreement(&hits.counts, &exact, zmax);
    assert!(c.pass, "{c:?}");
}

/// The exact discrete harmonic measure converges to the Poisson kernel
/// (1 − |z|²)/(2π|e^{iθ} − z|²) per unit boundary length on the unit disk (cotangent weights).
/// Error: max over boundary nodes of |ω_z(b)/ℓ_b − P(z, θ_b)| (ℓ_b = half the two adjacent
/// boundary edges), at z = (0.3, 0.2), at three resolutions doubling the ring count.
#[test]
fn disk_measure_converges_to_poisson_kernel() {
    let z = [0.3, 0.2];
    let mut errs = Vec::new();
    for n in [271usize, 1027, 3997] {
        let net = Domain::Disk.tm(n, WeightKind::Cotangent).unwrap();
        let hm = HarmonicMeasure::new(&net).unwrap();
        let (f, bary) = locate(&net, z[0], z[1]).unwrap();
        let row = hm.row_at(f, bary).unwrap();
        let nb = net.boundary.len();
        let mut e = 0.0f64;
        for (k, &b) in net.boundary.iter().enumerate() {
            let p = net.positions[b];
            let th = p[1].atan2(p[0]);
            let ell = 2.0 * PI / nb as f64; // boundary nodes are equally spaced on the circle
            let dz2 = (th.cos() - z[0]).powi(2) + (th.sin() - z[1]).powi(2);
            let pk = (1.0 - z[0] * z[0] - z[1] * z[1]) / (2.0 * PI * dz2);
            e = e.max((row[k] / ell - pk).abs());
        }
        errs.push(e);
    }
    let o1 = (errs[0] / errs[1]).log2();
    let o2 = (errs[1] / errs[2]).log2();
    eprintln!("Poisson kernel errors {errs:?}, orders {o1:.3} {o2:.3}");
    assert!(o1 >= 0.9 && o2 >= 0.9, "orders {o1} {o2}, errors {errs:?}");
    assert!(errs[2] < 0.05, "{errs:?}");
}

/// A failed harmonic-measure check reaches `conformal::Error::check_failure`.
#[test]
fn crate_error_finds_the_walks_check_failure() {
    let net = Domain::Disk.tm(200, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let params = HarmonicMeasureParams { linear_reproduction: Some(1e-10), ..Default::default() };
    let e: conformal::Error = hm.matrix(&params).unwrap_err().into();
    let f = e.check_failure().expect("check failure");
    assert_eq!(f.failed()[0].name, "harmonic_measure_linear_reproduction");
}

/// Direct sampling of exits from the exact measure (alias method) agrees with the exact
/// distribution under the same Bonferroni check as the walks, and is seeded.
#[test]
fn sampled_exits_match_exact_measure() {
    use conformal::walks::random_walk::sample_exits;
    let net = Domain::Holes.udg(2000, 10.0, 5).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let w = hm.row(net.interior[17]).unwrap();
    let c = sample_exits(&w, 500_000, 9).unwrap();
    assert_eq!(c, sample_exits(&w, 500_000, 9).unwrap());
    assert_eq!(c.iter().sum::<u64>(), 500_000);
    let zmax = verify::harmonic_measure::bonferroni_z(w.len(), 1e-3);
    let chk = verify::harmonic_measure::monte_carlo_agreement(&c, &w, zmax);
    assert!(chk.pass, "{chk:?}");
    // planted: sampling a different source's distribution fails
    let w2 = hm.row(net.interior[net.interior.len() / 2]).unwrap();
    assert!(!verify::harmonic_measure::monte_carlo_agreement(&sample_exits(&w2, 500_000, 9).unwrap(), &w, zmax).pass);
    assert!(sample_exits(&[0.0, -1.0], 10, 1).is_err());
}
