//! Walks benchmarks (harness = false; run `cargo bench --bench walks`).
//!
//! 1. Monte Carlo vs exact: `WALKS` walks (default 10⁶; env `WALKS_N`) from a source near the
//!    centre of the uniform-weight disk TM at 2.5k / 10k / 40k nodes by the jump sampler
//!    (`JumpTable`, core radius `WALKS_CORE`, default `JumpParams::default()`; table build
//!    timed apart), against the plain stepping sampler on `WALKS / WALKS_PLAIN_DIV` walks
//!    (default 1/20, scaled to `WALKS` walks in the ratio) and the exact exit distribution of
//!    the same source by one factorization + one transposed solve, in the same run; the jump
//!    hits are checked against the exact measure (Bonferroni). Also: 10⁶ exits sampled
//!    directly from the exact measure (`sample_exits`, alias method). Every figure is printed
//!    as wall time and process CPU time (user + system over all threads, `/proc/self/stat`),
//!    with `/proc/loadavg` beside it, so that a run on the loaded shared machine can be read
//!    (wall ≈ CPU / cores only when the cores are free). `WALKS_SIZES=x1/4,x1,x4` picks the
//!    sizes. `WALKS_SKIP_UDG=1` stops here.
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

/// Process CPU time (user + system, all threads) in seconds from `/proc/self/stat` (clock
/// ticks of 1/100 s); `NaN` where it cannot be read.
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else { return f64::NAN };
    // the fields after the parenthesised command name; utime and stime are fields 14 and 15
    let Some(rest) = s.rfind(')').map(|i| &s[i + 2..]) else { return f64::NAN };
    let f: Vec<&str> = rest.split_whitespace().collect();
    match (f.get(11).and_then(|x| x.parse::<f64>().ok()), f.get(12).and_then(|x| x.parse::<f64>().ok())) {
        (Some(u), Some(t)) => (u + t) / 100.0,
        _ => f64::NAN,
    }
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg").map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" ")).unwrap_or_else(|_| "?".into())
}

/// Wall and CPU seconds of `f`.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let (t, c) = (Instant::now(), cpu_seconds());
    let out = f();
    (out, t.elapsed().as_secs_f64(), cpu_seconds() - c)
}

fn main() {
    let walks: usize = std::env::var("WALKS_N").ok().and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    // the plain stepping sampler is ~30x slower: it runs on a fraction of the walks (printed)
    let plain_frac: usize = std::env::var("WALKS_PLAIN_DIV").ok().and_then(|s| s.parse().ok()).unwrap_or(20);
    let core_radius: usize = std::env::var("WALKS_CORE").ok().and_then(|s| s.parse().ok()).unwrap_or(JumpParams::default().core_radius);
    let sizes: Vec<String> = std::env::var("WALKS_SIZES").map(|s| s.split(',').map(|x| x.to_string()).collect()).unwrap_or_else(|_| vec!["x1/4".into(), "x1".into(), "x4".into()]);
    println!("threads: {}; load average at start {}", rayon::current_num_threads(), loadavg());
    for (scale, n) in [("x1/4", 2_500usize), ("x1", 10_000), ("x4", 40_000)] {
        if !sizes.iter().any(|s| s == scale) {
            continue;
        }
        let net = Domain::Disk.tm(n, WeightKind::Uniform).unwrap();
        let v = centre(&net);
        let (table, t_tab, c_tab) = timed(|| JumpTable::new(&net, &JumpParams { core_radius }).unwrap());
        let (hj, t_jump, c_jump) = timed(|| table.simulate(&net, v, &WalkParams { n_walks: walks, seed: 1, max_steps: usize::MAX }).unwrap());
        let la_jump = loadavg();
        let np = (walks / plain_frac).max(1);
        let (h, t_mc, c_mc) = timed(|| simulate(&net, v, &WalkParams { n_walks: np, seed: 1, max_steps: usize::MAX }).unwrap());
        let plain_per_walk = t_mc / np as f64;
        let (row, t_ex, c_ex) = timed(|| {
            let hm = HarmonicMeasure::new(&net).unwrap();
            hm.row(v).unwrap()
        });
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        let zmax = verify::harmonic_measure::bonferroni_z(row.len(), 1e-3);
        let agree = verify::harmonic_measure::monte_carlo_agreement(&hj.counts, &row, zmax);
        let (c, t_s, _) = timed(|| conformal::walks::random_walk::sample_exits(&row, walks, 3).unwrap());
        assert_eq!(c.iter().sum::<u64>() as usize, walks);
        let stages: Vec<String> = table.build_stages.iter().map(|(k, s)| format!("{k} {s:.3}")).collect();
        println!(
            "disk TM {scale}: {} nodes; jump table (core radius {core_radius}) {t_tab:.3} s wall / {c_tab:.2} s CPU [{}] ({} regions, {} slots, {:.1} MB); \
             {walks} jump walks {t_jump:.3} s wall / {c_jump:.2} s CPU ({:.1} jumps/walk); TABLE + WALKS {:.3} s wall / {:.2} s CPU (load average {la_jump}); \
             plain stepping {np} walks {t_mc:.3} s wall / {c_mc:.2} s CPU ({:.0} steps/walk) = {:.2} s per {walks} walks; ratio plain/jump (walks only) {:.1}, (with table) {:.1}; \
             exact one source (factor + solve) {t_ex:.4} s wall / {c_ex:.2} s CPU; ratio (table + jump walks)/exact {:.1}; jump hits vs exact: {} ({})",
            net.n_nodes(),
            stages.join(", "),
            table.n_regions,
            table.n_slots(),
            table.memory_bytes() as f64 * 1e-6,
            hj.total_steps as f64 / walks as f64,
            t_tab + t_jump,
            c_tab + c_jump,
            h.total_steps as f64 / np as f64,
            plain_per_walk * walks as f64,
            plain_per_walk * walks as f64 / t_jump,
            plain_per_walk * walks as f64 / (t_tab + t_jump),
            (t_tab + t_jump) / t_ex,
            if agree.pass { "pass" } else { "FAIL" },
            agree.detail
        );
        println!("disk TM {scale}: {walks} exits sampled from the exact measure (alias) {t_s:.4} s; exact + sampling {:.4} s; load average {}", t_ex + t_s, loadavg());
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
