//! Walks benchmarks (harness = false; run `cargo bench --bench walks`).
//!
//! 1. Monte Carlo vs exact: `WALKS` walks (default 10⁶; env `WALKS_N`) from a source near the
//!    centre of the uniform-weight disk TM at 2.5k / 10k / 40k nodes by the jump sampler
//!    (`JumpTable`, core radius `WALKS_CORE`, default `JumpParams::default()`; table build
//!    timed apart), against the plain stepping sampler on `WALKS / WALKS_PLAIN_DIV` walks
//!    (default 1/20, scaled to `WALKS` walks in the ratio) and the exact exit distribution of
//!    the same source by one factorization + one transposed solve, in the same run; the jump
//!    hits are checked against the exact measure (Bonferroni). Also: 10⁶ exits sampled
//!    directly from the exact measure (`sample_exits`, alias method). `WALKS_SKIP_UDG=1` stops
//!    here.
//! 2. The UDG with two holes (mean degree 10) at 25k / 100k / 400k nodes: factorization, the
//!    columns of the sensors hit by 100 messages from one source, and the MLE; total against
//!    the full interior-by-boundary matrix (all boundary columns), which is timed at 25k only
//!    and extrapolated linearly in the boundary count for the larger sizes (printed as such).
use conformal::walks::localize::{mle, ColumnCache};
use conformal::walks::random_walk::{simulate, WalkParams};
use conformal::walks::{Domain, HarmonicMeasure, JumpParams, JumpTable, WeightKind};
use std::time::Instant;

fn centre(net: &conformal::walks::Network) -> usize {
    *net.interior.iter().min_by(|&&a, &&b| {
        let (p, q) = (net.positions[a], net.positions[b]);
        (p[0].hypot(p[1])).total_cmp(&q[0].hypot(q[1]))
    }).unwrap()
}

fn main() {
    let walks: usize = std::env::var("WALKS_N").ok().and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    // the plain stepping sampler is ~30x slower: it runs on a fraction of the walks (printed)
    let plain_frac: usize = std::env::var("WALKS_PLAIN_DIV").ok().and_then(|s| s.parse().ok()).unwrap_or(20);
    let core_radius: usize = std::env::var("WALKS_CORE").ok().and_then(|s| s.parse().ok()).unwrap_or(JumpParams::default().core_radius);
    println!("threads: {}", rayon::current_num_threads());
    for (scale, n) in [("x1/4", 2_500usize), ("x1", 10_000), ("x4", 40_000)] {
        let net = Domain::Disk.tm(n, WeightKind::Uniform).unwrap();
        let v = centre(&net);
        let t = Instant::now();
        let table = JumpTable::new(&net, &JumpParams { core_radius }).unwrap();
        let t_tab = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let hj = table.simulate(&net, v, &WalkParams { n_walks: walks, seed: 1, max_steps: usize::MAX }).unwrap();
        let t_jump = t.elapsed().as_secs_f64();
        let np = (walks / plain_frac).max(1);
        let t = Instant::now();
        let h = simulate(&net, v, &WalkParams { n_walks: np, seed: 1, max_steps: usize::MAX }).unwrap();
        let t_mc = t.elapsed().as_secs_f64();
        let plain_per_walk = t_mc / np as f64;
        let t = Instant::now();
        let hm = HarmonicMeasure::new(&net).unwrap();
        let row = hm.row(v).unwrap();
        let t_ex = t.elapsed().as_secs_f64();
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        let zmax = verify::harmonic_measure::bonferroni_z(row.len(), 1e-3);
        let agree = verify::harmonic_measure::monte_carlo_agreement(&hj.counts, &row, zmax);
        let t = Instant::now();
        let c = conformal::walks::random_walk::sample_exits(&row, walks, 3).unwrap();
        let t_s = t.elapsed().as_secs_f64();
        assert_eq!(c.iter().sum::<u64>() as usize, walks);
        println!(
            "disk TM {scale}: {} nodes; jump table (core radius {core_radius}) {t_tab:.3} s ({} regions, {} slots, {:.1} MB); {walks} jump walks {t_jump:.3} s ({:.1} jumps/walk), table + walks {:.3} s; \
             plain stepping {np} walks {t_mc:.3} s ({:.0} steps/walk) = {:.2} s per {walks} walks; ratio plain/jump (walks only) {:.1}, (with table) {:.1}; \
             exact one source (factor + solve) {t_ex:.4} s; ratio jump walks/exact {:.1}; jump hits vs exact: {} ({})",
            net.n_nodes(),
            table.n_regions,
            table.n_slots(),
            table.n_slots() as f64 * 12e-6,
            hj.total_steps as f64 / walks as f64,
            t_tab + t_jump,
            h.total_steps as f64 / np as f64,
            plain_per_walk * walks as f64,
            plain_per_walk * walks as f64 / t_jump,
            plain_per_walk * walks as f64 / (t_tab + t_jump),
            t_jump / t_ex,
            if agree.pass { "pass" } else { "FAIL" },
            agree.detail
        );
        println!("disk TM {scale}: {walks} exits sampled from the exact measure (alias) {t_s:.4} s; exact + sampling {:.4} s", t_ex + t_s);
    }
    if std::env::var("WALKS_SKIP_UDG").is_ok() {
        return;
    }
    let mut full_per_col = 0.0;
    for (scale, n) in [("x1/4", 25_000usize), ("x1", 100_000), ("x4", 400_000)] {
        let t = Instant::now();
        let net = Domain::Holes.udg(n, 10.0, 1).unwrap();
        let t_gen = t.elapsed().as_secs_f64();
        let v = centre(&net);
        let h = simulate(&net, v, &WalkParams { n_walks: 100, seed: 2, max_steps: usize::MAX }).unwrap();
        let t = Instant::now();
        let hm = HarmonicMeasure::new(&net).unwrap();
        let t_f = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut cache = ColumnCache::new();
        let fit = mle(&hm, &h.counts, 1, &mut cache).unwrap();
        let t_mle = t.elapsed().as_secs_f64();
        let hit = h.counts.iter().filter(|&&c| c > 0).count();
        let nb = net.boundary.len();
        let full = if scale == "x1/4" {
            let t = Instant::now();
            let all: Vec<usize> = (0..nb).collect();
            let _ = hm.columns(&all).unwrap();
            let s = t.elapsed().as_secs_f64();
            full_per_col = s / nb as f64 / net.n_nodes() as f64;
            format!("full matrix {s:.3} s (measured)")
        } else {
            format!("full matrix ~{:.1} s (extrapolated from x1/4 per column and node)", full_per_col * nb as f64 * net.n_nodes() as f64)
        };
        println!(
            "holes UDG {scale}: {} nodes, valence {:.1}, {nb} sensors, {hit} hit; generate {t_gen:.3} s; factor {t_f:.3} s; hit columns + MLE {t_mle:.3} s ({} solves); total (factor + MLE) {:.3} s; {full}; error {:.4}",
            net.n_nodes(),
            net.mean_valence(),
            fit.solves,
            t_f + t_mle,
            conformal::walks::localize::distance(fit.sources[0], net.positions[v])
        );
    }
}
