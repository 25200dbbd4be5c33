//! ALG2 for a source moving on a line, k indistinguishable sources with their Cramér–Rao
//! bound, and the chapter's two-source grid experiment (dissertation §5.4.3, §5.5 Fig. 46).
use conformal::walks::localize::{crb_rms, distance, fisher, mle, ColumnCache};
use conformal::walks::multi::{best_pair, crb_line, crb_mixture, grid_candidates, mle_line, FaceLocator};
use conformal::walks::network::{Domain, WeightKind};
use conformal::walks::random_walk::{sample_exits, simulate_mixture};
use conformal::walks::{HarmonicMeasure, Network};
use rand::{Rng, SeedableRng};

fn nearest_interior(net: &Network, x: f64, y: f64) -> usize {
    *net.interior.iter().min_by(|&&a, &&b| {
        let (p, q) = (net.positions[a], net.positions[b]);
        (p[0] - x).hypot(p[1] - y).total_cmp(&(q[0] - x).hypot(q[1] - y))
    }).unwrap()
}

/// Messages of a moving source: message `i` exits by the exact law of the point `z_i` (the
/// interpolated discrete harmonic measure, the model the MLE assumes), one draw each.
fn line_hits(hm: &HarmonicMeasure, loc: &FaceLocator, z0: [f64; 2], th: f64, eps: f64, n: usize, seed: u64) -> Vec<usize> {
    let net = hm.network();
    (0..n)
        .map(|i| {
            let (x, y) = (z0[0] + i as f64 * eps * th.cos(), z0[1] + i as f64 * eps * th.sin());
            let (f, bary) = loc.locate(net, x, y).unwrap();
            let w = hm.row_at(f, bary).unwrap();
            let c = sample_exits(&w, 1, seed.wrapping_mul(7919).wrapping_add(i as u64)).unwrap();
            c.iter().position(|&k| k == 1).unwrap()
        })
        .collect()
}

/// Moving source on the disk (TM 1027 nodes, uniform walk), 60 messages at spacing 0.02:
/// the RMS errors of ẑ₀ and θ̂ over 12 seeded repetitions are within 2× of their Cramér–Rao
/// bounds; a planted defect (the same hits in reverse order, i.e. the wrong model of who sent
/// what) puts ẑ₀ near the far end of the segment, many bounds away.
#[test]
fn moving_source_on_a_line() {
    let net = Domain::Disk.tm(1000, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let loc = FaceLocator::new(&net).unwrap();
    let (z0, th, eps, n) = ([-0.35, -0.2], 0.6f64, 0.02, 60usize);
    let (crb_z, crb_t) = crb_line(&hm, z0, th, eps, n).unwrap();
    let mut cache = ColumnCache::new();
    let (mut se_z, mut se_t) = (0.0, 0.0);
    let reps = 12;
    for r in 0..reps {
        let hits = line_hits(&hm, &loc, z0, th, eps, n, 100 + r);
        let fit = mle_line(&hm, &hits, eps, &mut cache).unwrap();
        se_z += (fit.z0[0] - z0[0]).powi(2) + (fit.z0[1] - z0[1]).powi(2);
        let dt = (fit.theta - th + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
        se_t += dt * dt;
    }
    let (rz, rt) = ((se_z / reps as f64).sqrt(), (se_t / reps as f64).sqrt());
    eprintln!("moving source: RMS z0 {rz:.4} (CRB {crb_z:.4}), RMS theta {rt:.4} (CRB {crb_t:.4})");
    assert!(rz <= 2.0 * crb_z && rt <= 2.0 * crb_t, "z0 {rz} vs {crb_z}, theta {rt} vs {crb_t}");
    // planted: reversed message order
    let mut hits = line_hits(&hm, &loc, z0, th, eps, n, 100);
    hits.reverse();
    let fit = mle_line(&hm, &hits, eps, &mut cache).unwrap();
    let e = (fit.z0[0] - z0[0]).hypot(fit.z0[1] - z0[1]);
    eprintln!("reversed order: z0 error {e:.3}");
    assert!(e > 5.0 * crb_z && e > 0.5 * eps * n as f64, "{e}");
    // UDG: typed error
    let udg = Domain::Disk.udg(300, 10.0, 1).unwrap();
    let hu = HarmonicMeasure::new(&udg).unwrap();
    assert!(mle_line(&hu, &[0, 1], 0.01, &mut ColumnCache::new()).is_err());
}

/// The mixture bound: for one source it is the one-source bound; two coincident sources are
/// not identifiable (infinite bound); two separated sources lose information against one.
/// The k = 2 MLE's per-source RMS over 40 repetitions of 1600 messages is within 2× of it.
#[test]
fn mixture_bound_and_two_source_mle() {
    let net = Domain::Disk.tm(600, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let (a, b) = (nearest_interior(&net, -0.4, 0.2), nearest_interior(&net, 0.4, -0.3));
    let one = crb_mixture(&hm, &[a], 100).unwrap();
    let direct = crb_rms(fisher(&hm, a).unwrap().1, 100);
    assert!((one / direct - 1.0).abs() < 1e-9, "{one} vs {direct}");
    assert!(!crb_mixture(&hm, &[a, a], 100).unwrap().is_finite());
    let n = 1600;
    let two = crb_mixture(&hm, &[a, b], n).unwrap();
    let single = (0.5 * (crb_rms(fisher(&hm, a).unwrap().1, n / 2).powi(2) + crb_rms(fisher(&hm, b).unwrap().1, n / 2).powi(2))).sqrt();
    assert!(two >= single, "mixture {two} below the labelled bound {single}");
    let mut cache = ColumnCache::new();
    let (p, q) = (net.positions[a], net.positions[b]);
    let mut se = 0.0;
    let reps = 40;
    for r in 0..reps {
        let c = simulate_mixture(&net, &[a, b], n, 900 + r, 10_000_000).unwrap();
        let fit = mle(&hm, &c, 2, &mut cache).unwrap();
        let (x, y) = (fit.sources[0], fit.sources[1]);
        let e1 = distance(x, p).powi(2) + distance(y, q).powi(2);
        let e2 = distance(x, q).powi(2) + distance(y, p).powi(2);
        se += e1.min(e2) / 2.0;
    }
    let rms = (se / reps as f64).sqrt();
    eprintln!("two sources, {n} messages: MLE per-source RMS {rms:.4}, mixture CRB {two:.4}, labelled CRB {single:.4}");
    assert!(rms <= 2.0 * two, "{rms} vs {two}");
}

/// The chapter's two-source grid experiment on the disk (grid 20 × 20 over the box): the
/// exact mixture of a candidate pair fed as counts returns that pair; with simulated walks the
/// matched Error_ave over 30 random pairs falls with N̄_msg (Fig. 46).
#[test]
fn two_source_grid_experiment() {
    let net = Domain::Disk.tm(1000, WeightKind::Uniform).unwrap();
    let hm = HarmonicMeasure::new(&net).unwrap();
    let cand = grid_candidates(&hm, 20).unwrap();
    assert!(cand.len() > 250 && cand.len() < 320, "{}", cand.len());
    let (i, j) = (37, 201);
    let exact: Vec<u64> = cand[i].1.iter().zip(&cand[j].1).map(|(x, y)| (0.5 * (x + y) * 1e9).round() as u64).collect();
    let (bi, bj, _) = best_pair(&cand, &exact).unwrap();
    assert_eq!((bi, bj), (i, j));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let pairs: Vec<(usize, usize)> = (0..30).map(|_| (rng.random_range(0..cand.len()), rng.random_range(0..cand.len()))).collect();
    let mut aves = Vec::new();
    for m in [50usize, 200, 800, 3200] {
        let mut tot = 0.0;
        for (r, &(i, j)) in pairs.iter().enumerate() {
            let mut c = sample_exits(&cand[i].1, m / 2, 40 + r as u64).unwrap();
            for (x, y) in c.iter_mut().zip(sample_exits(&cand[j].1, m - m / 2, 4000 + r as u64).unwrap()) {
                *x += y;
            }
            let (bi, bj, _) = best_pair(&cand, &c).unwrap();
            let (p, q, x, y) = (cand[i].0, cand[j].0, cand[bi].0, cand[bj].0);
            tot += ((distance(x, p) + distance(y, q)) / 2.0).min((distance(x, q) + distance(y, p)) / 2.0);
        }
        aves.push(tot / pairs.len() as f64);
    }
    eprintln!("two-source grid Error_ave at N_msg 50/200/800/3200: {aves:?}");
    assert!(aves.windows(2).all(|w| w[1] < w[0]), "{aves:?}");
    assert!(aves[3] < 0.5 * aves[0], "{aves:?}");
}
