//! The jump sampler (exact jumps over precomputed local exit distributions) against the exact
//! harmonic measure and the plain stepping sampler (dissertation §5.3.5).
use conformal::walks::network::{Domain, WeightKind};
use conformal::walks::random_walk::{simulate, WalkParams};
use conformal::walks::{HarmonicMeasure, JumpParams, JumpTable, Network};

fn nearest_interior(net: &Network, x: f64, y: f64) -> usize {
    *net.interior.iter().min_by(|&&a, &&b| {
        let (p, q) = (net.positions[a], net.positions[b]);
        (p[0] - x).hypot(p[1] - y).total_cmp(&(q[0] - x).hypot(q[1] - y))
    }).unwrap()
}

fn params(n: usize, seed: u64) -> WalkParams {
    WalkParams { n_walks: n, seed, max_steps: 1_000_000 }
}

/// Every local exit distribution is a probability vector (rounding only), and the jump
/// sampler's first hits agree with the exact harmonic measure at every boundary node (largest
/// standardized deviation below the Bonferroni bound, family-wise α = 1e-3), on TM networks
/// with uniform and cotangent weights and on a UDG with holes, for several core radii.
#[test]
fn jump_hits_match_exact_measure() {
    let cases: Vec<(&str, Network, usize)> = vec![
        ("disk TM uniform", Domain::Disk.tm(1000, WeightKind::Uniform).unwrap(), 4),
        ("disk TM cotangent", Domain::Disk.tm(1000, WeightKind::Cotangent).unwrap(), 8),
        ("irregular TM uniform", Domain::Irregular.tm(1500, WeightKind::Uniform).unwrap(), 3),
        ("holes UDG", Domain::Holes.udg(2000, 10.0, 4).unwrap(), 2),
        ("terrain TM uniform", Domain::Terrain.tm(800, WeightKind::Uniform).unwrap(), 5),
    ];
    for (name, net, s) in cases {
        let table = JumpTable::new(&net, &JumpParams { core_radius: s }).unwrap();
        assert!(table.max_sum_error < 1e-12 && table.min_entry > -1e-12, "{name}: {} {}", table.max_sum_error, table.min_entry);
        let v = nearest_interior(&net, 0.15, -0.1);
        let q = table.exit_distribution(v).unwrap();
        assert!((q.iter().map(|e| e.1).sum::<f64>() - 1.0).abs() < 1e-12);
        let hm = HarmonicMeasure::new(&net).unwrap();
        let exact = hm.row(v).unwrap();
        let hits = table.simulate(&net, v, &params(1_000_000, 21)).unwrap();
        assert_eq!(hits.counts.iter().sum::<u64>(), 1_000_000);
        let zmax = verify::harmonic_measure::bonferroni_z(exact.len(), 1e-3);
        let c = verify::harmonic_measure::monte_carlo_agreement(&hits.counts, &exact, zmax);
        eprintln!("{name} (s = {s}, {} regions, {:.1} jumps/walk): {}", table.n_regions, hits.total_steps as f64 / 1e6, c.detail);
        assert!(c.pass, "{name}: {c:?}");
    }
}

/// The jump sampler and the plain stepping sampler draw from the same law: the two-sample
/// chi-square score stays below 4.26 (one-sided α = 1e-5); and a planted defect — the jump
/// table of the *uniform* walk used for the *cotangent* walk's network, a different law — is
/// caught both against the exact measure and against the plain sampler.
#[test]
fn jump_and_plain_samplers_agree_and_planted_law_fails() {
    let cot = Domain::Disk.tm(600, WeightKind::Cotangent).unwrap();
    let v = nearest_interior(&cot, 0.5, 0.3);
    let table = JumpTable::new(&cot, &JumpParams { core_radius: 4 }).unwrap();
    let jump = table.simulate(&cot, v, &params(400_000, 5)).unwrap();
    let plain = simulate(&cot, v, &params(400_000, 6)).unwrap();
    let c = verify::harmonic_measure::two_sample_agreement(&jump.counts, &plain.counts, 4.26);
    eprintln!("jump vs plain: {}", c.detail);
    assert!(c.pass, "{c:?}");
    // planted: the uniform walk's tables on the cotangent network (same nodes, other weights)
    let uni = Domain::Disk.tm(600, WeightKind::Uniform).unwrap();
    let wrong = JumpTable::new(&uni, &JumpParams { core_radius: 4 }).unwrap();
    let bad = wrong.simulate(&cot, v, &params(400_000, 5)).unwrap();
    let c = verify::harmonic_measure::two_sample_agreement(&bad.counts, &plain.counts, 4.26);
    eprintln!("planted (uniform tables, cotangent walk): {}", c.detail);
    assert!(!c.pass, "{c:?}");
    let exact = HarmonicMeasure::new(&cot).unwrap().row(v).unwrap();
    let zmax = verify::harmonic_measure::bonferroni_z(exact.len(), 1e-3);
    assert!(verify::harmonic_measure::monte_carlo_agreement(&jump.counts, &exact, zmax).pass);
    assert!(!verify::harmonic_measure::monte_carlo_agreement(&bad.counts, &exact, zmax).pass);
}

/// Seeded and deterministic: the same seed gives the same bits for 1 and 2 threads, another
/// seed other counts; bad sources and a jump cap are typed errors.
#[test]
fn jump_sampler_is_deterministic_and_typed() {
    let net = Domain::Irregular.tm(800, WeightKind::Uniform).unwrap();
    let table = JumpTable::new(&net, &JumpParams::default()).unwrap();
    let again = JumpTable::new(&net, &JumpParams::default()).unwrap();
    assert_eq!(table.n_slots(), again.n_slots());
    let v = net.interior[100];
    let a = table.simulate(&net, v, &params(50_000, 3)).unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let b = one.install(|| again.simulate(&net, v, &params(50_000, 3)).unwrap());
    assert_eq!(a, b);
    assert_ne!(a.counts, table.simulate(&net, v, &params(50_000, 4)).unwrap().counts);
    let e = table.simulate(&net, net.boundary[0], &params(10, 1)).unwrap_err();
    assert!(matches!(e, conformal::walks::WalksError::BadNode { .. }), "{e}");
    let e = table.simulate(&net, v, &WalkParams { n_walks: 10, seed: 1, max_steps: 0 }).unwrap_err();
    assert!(matches!(e, conformal::walks::WalksError::StepCap { cap: 0, .. }), "{e}");
    assert!(JumpTable::new(&net, &JumpParams { core_radius: 0 }).is_err());
}
