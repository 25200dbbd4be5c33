//! Boundary self-intersection test: the grid-bucketed exact test against the all-pairs
//! baseline, measured in the same process (`cargo bench -p conformal-verify --bench
//! intersections`). The boundary is a closed polygon of `n` edges on a wavy circle
//! `r = 1 + 0.05 sin(7t)` (no crossing, so every reported count is 0), at n = 100 000 (the
//! issue's size) and ×¼, ×4; the all-pairs baseline is run at n/16 (at n = 100 000 it would
//! take 5·10⁹ exact tests) and the ratio printed at that size.
use std::time::Instant;
use verify::intersections::{segment_self_intersections, segment_self_intersections_brute_force};

fn polygon(n: usize) -> (Vec<[f64; 2]>, Vec<[u32; 2]>) {
    let uv = (0..n)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let r = 1.0 + 0.05 * (7.0 * t).sin();
            [r * t.cos(), r * t.sin()]
        })
        .collect();
    let segs = (0..n as u32).map(|i| [i, (i + 1) % n as u32]).collect();
    (uv, segs)
}

fn best_of<F: FnMut() -> usize>(reps: usize, mut f: F) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut out = 0;
    for _ in 0..reps {
        let t = Instant::now();
        out = f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    (best, out)
}

fn main() {
    for n in [25_000usize, 100_000, 400_000] {
        let (uv, segs) = polygon(n);
        let (t_grid, pairs) = best_of(3, || segment_self_intersections(&segs, &uv).pairs.len());
        assert_eq!(pairs, 0);
        let m = n / 16;
        let (uv_s, segs_s) = polygon(m);
        let (t_grid_s, _) = best_of(3, || segment_self_intersections(&segs_s, &uv_s).pairs.len());
        let (t_brute_s, p) = best_of(1, || segment_self_intersections_brute_force(&segs_s, &uv_s).len());
        assert_eq!(p, 0);
        println!(
            "n = {n:>6}: grid {:.3} s ({:.2} us/edge); at n/16 = {m}: all pairs {:.3} s, grid {:.4} s, all-pairs/grid = {:.0}x",
            t_grid,
            1e6 * t_grid / n as f64,
            t_brute_s,
            t_grid_s,
            t_brute_s / t_grid_s
        );
    }
}
