//! ALG1, ALG2 and the Cramér–Rao bound (dissertation §5.4, §5.5).
use conformal::walks::harmonic_measure::locate;
use conformal::walks::localize::{crb_rms, distance, fisher, integrate, mle, ColumnCache};
use conformal::walks::network::{Domain, WeightKind};
use conformal::walks::random_walk::{simulate, simulate_mixture, WalkParams};
use conformal::walks::HarmonicMeasure;

fn nearest_interior(net: &conformal::walks::Network, x: f64, y: f64) -> usize {
    let mut best = (net.interior[0], f64::INFINITY);
    for &v in &net.interior {
        let p = net.positions[v];
        let d = (p[0] - x).hypot(p[1] - y);
        if d < best.1 {
            best = (v, d);
        }
    }
    best.0
}

/// Unit disk, ALG1 with cotangent transitions (the walk whose exit distribution reproduces
/// linear functions, Thm 5.12): the RMS error of `Σ z_b ω'(b)` for N messages agrees within
/// 15 % with the Brownian prediction sqrt((1 − |z|²)/N), both from the exact exit distribution
/// (bias and variance of one message) and by Monte Carlo over 400 seeded repetitions.
#[test]
fn alg1_rms_matches_brownian_prediction_on_disk() {
    let n_msg = 100usize;
    for kind in [WeightKind::Cotangent] {
        let net = Domain::Disk.tm(1000, kind).unwrap();
        let hm = HarmonicMeasure::new(&net).unwrap();
        for (x, y) in [(0.0, 0.0), (0.3, -0.1), (0.55, 0.3)] {
            let v = nearest_interior(&net, x, y);
            let z = net.positions[v];
            let r2 = z[0] * z[0] + z[1] * z[1];
            let brown = ((1.0 - r2) / n_msg as f64).sqrt();
            let w = hm.row(v).unwrap();
            let mut mean = [0.0; 3];
            let mut m2 = 0.0;
            for (k, &b) in net.boundary.iter().enumerate() {
                let p = net.positions[b];
                for i in 0..3 {
                    mean[i] += w[k] * p[i];
                }
                m2 += w[k] * distance(p, z).powi(2);
            }
            let bias2 = distance(mean, z).powi(2);
            // E|ẑ − z|² = |bias|² + (E|z_b − z|² − |bias|²)/N
            let exact_rms = (bias2 + (m2 - bias2) / n_msg as f64).sqrt();
            assert!((exact_rms / brown - 1.0).abs() < 0.15, "{kind:?} z={z:?}: exact {exact_rms} vs Brownian {brown}");
            let reps = 400;
            let mut se = 0.0;
            for r in 0..reps {
                let h = simulate(&net, v, &WalkParams { n_walks: n_msg, seed: 1000 + r as u64, max_steps: 10_000_000 }).unwrap();
                let e = integrate(&net, &h.counts).unwrap();
                se += distance(e, z).powi(2);
            }
            let mc_rms = (se / reps as f64).sqrt();
            eprintln!("{kind:?} |z|={:.3}: Brownian {brown:.4}, exact {exact_rms:.4}, MC {mc_rms:.4}", r2.sqrt());
            assert!((mc_rms / brown - 1.0).abs() < 0.15, "{kind:?} z={z:?}: MC {mc_rms} vs Brownian {brown}");
        }
    }
}

/// ALG2 on the disk (uniform weights, N = 1000 nodes, 100 messages): RMS error over seeded
/// repetitions against the Cramér–Rao bound at the true source.
#[test]
fn mle_rms_against_cramer_rao() {
    let n_msg = 100usize;
    let net = Domain::Disk.tm(1000, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let mut cache = ColumnCache::new();
    for (x, y) in [(0.1, 0.2), (0.5, -0.2)] {
        let v = nearest_interior(&net, x, y);
        let z = net.positions[v];
        let (_, tr) = fisher(&hm, v).unwrap();
        let crb = crb_rms(tr, n_msg);
        let reps = 100;
        let (mut se, mut se1) = (0.0, 0.0);
        for r in 0..reps {
            let h = simulate(&net, v, &WalkParams { n_walks: n_msg, seed: 5000 + r as u64, max_steps: 10_000_000 }).unwrap();
            let fit = mle(&hm, &h.counts, 1, &mut cache).unwrap();
            assert!(fit.log_likelihood >= fit.grid_log_likelihood);
            se += distance(fit.sources[0], z).powi(2);
            se1 += distance(integrate(&net, &h.counts).unwrap(), z).powi(2);
        }
        let rms = (se / reps as f64).sqrt();
        let rms1 = (se1 / reps as f64).sqrt();
        eprintln!("z={z:?}: MLE rms {rms:.4}, ALG1 rms {rms1:.4}, CRB {crb:.4}, ratio {:.3}", rms / crb);
        assert!(rms <= 1.25 * crb, "MLE rms {rms} vs CRB {crb}");
    }
}

/// The exact likelihood is maximal at the truth for an infinite sample: feeding the exact
/// distribution (scaled counts) of a point inside a face returns that point.
#[test]
fn mle_recovers_point_from_exact_distribution() {
    let net = Domain::Irregular.tm(600, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let (f, bary) = locate(&net, 0.21, -0.13).unwrap();
    let w = hm.row_at(f, bary).unwrap();
    let counts: Vec<u64> = w.iter().map(|p| (p.max(0.0) * 1e9).round() as u64).collect();
    let fit = mle(&hm, &counts, 1, &mut ColumnCache::new()).unwrap();
    let d = distance(fit.sources[0], [0.21, -0.13, 0.0]);
    assert!(d < 5e-3, "{:?} is {d} away", fit.sources[0]);
}

/// Two indistinguishable sources: the mixture MLE finds both (error falls with N_msg).
#[test]
fn two_source_mixture() {
    let net = Domain::Disk.tm(600, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let s = [nearest_interior(&net, -0.4, 0.2), nearest_interior(&net, 0.4, -0.3)];
    let mut cache = ColumnCache::new();
    let mut errs = Vec::new();
    for n_msg in [50usize, 400, 3200] {
        let mut tot = 0.0;
        let reps = 10;
        for r in 0..reps {
            let c = simulate_mixture(&net, &s, n_msg, 77 + r, 10_000_000).unwrap();
            let fit = mle(&hm, &c, 2, &mut cache).unwrap();
            // match estimates to sources (two assignments)
            let (a, b) = (fit.sources[0], fit.sources[1]);
            let (p, q) = (net.positions[s[0]], net.positions[s[1]]);
            let e = ((distance(a, p) + distance(b, q)) / 2.0).min((distance(a, q) + distance(b, p)) / 2.0);
            tot += e;
        }
        errs.push(tot / reps as f64);
    }
    eprintln!("two-source Error_ave vs N_msg (50, 400, 3200): {errs:?}");
    assert!(errs[2] < errs[1] && errs[1] < errs[0], "{errs:?}");
    assert!(errs[0] > 3.0 * errs[2], "{errs:?}");
}

/// Uniform transitions on the rings disk are *not* unbiased for ALG1 (the coordinates are not
/// harmonic for the uniform walk): measured, the bias of the exact exit mean grows towards the
/// boundary and exceeds the cotangent walk's, which vanishes to rounding.
#[test]
fn alg1_bias_uniform_vs_cotangent() {
    let bias = |kind| {
        let net = Domain::Disk.tm(1000, kind).unwrap();
        let hm = HarmonicMeasure::new(&net).unwrap();
        let v = nearest_interior(&net, 0.55, 0.3);
        let w = hm.row(v).unwrap();
        let mut mean = [0.0; 3];
        for (k, &b) in net.boundary.iter().enumerate() {
            for i in 0..3 {
                mean[i] += w[k] * net.positions[b][i];
            }
        }
        distance(mean, net.positions[v])
    };
    let (c, u) = (bias(WeightKind::Cotangent), bias(WeightKind::Uniform));
    eprintln!("ALG1 bias at |z| = 0.61: cotangent {c:.2e}, uniform {u:.4}");
    assert!(c < 1e-12 && u > 0.01, "cotangent {c}, uniform {u}");
}
