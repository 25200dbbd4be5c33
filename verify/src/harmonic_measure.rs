//! Checks of probability vectors (harmonic measure, hitting distributions of random walks).
use crate::check::Check;
use crate::{failed, finite_or_unbounded, neumaier_sum};

/// A probability vector: every entry finite and `≥ −tolerance`, and `|Σ p_i − 1| ≤ tolerance`
/// (compensated sum). Value = `max(most negative entry's magnitude, |Σ p − 1|)`,
/// dimensionless.
pub fn probability_vector(p: &[f64], tolerance: f64) -> Check {
    let name = "probability_vector";
    if let Some(i) = p.iter().position(|x| !x.is_finite()) {
        return failed(name, tolerance, format!("entry {i} is not finite"));
    }
    let (mut neg, mut at) = (0.0f64, None);
    for (i, &x) in p.iter().enumerate() {
        if -x > neg {
            neg = -x;
            at = Some(i);
        }
    }
    let s = neumaier_sum(p.iter().copied());
    let dev = (s - 1.0).abs();
    let detail = match at {
        Some(i) => format!("sum {s:.17}; most negative entry {i} = {:.3e}", p[i]),
        None => format!("sum {s:.17}; no negative entry"),
    };
    Check::at_most(name, finite_or_unbounded(neg.max(dev)), tolerance, detail)
}

/// `|Σ p_i − target|` (compensated sum), in the units of `p`.
pub fn sums_to(p: &[f64], target: f64, tolerance: f64) -> Check {
    let name = "sums_to";
    if let Some(i) = p.iter().position(|x| !x.is_finite()) {
        return failed(name, tolerance, format!("entry {i} is not finite"));
    }
    let s = neumaier_sum(p.iter().copied());
    Check::at_most(name, finite_or_unbounded((s - target).abs()), tolerance, format!("sum {s:.17} vs target {target:.17}"))
}

/// Every row of `rows` (one exit distribution `ω_v(·)` per source `v`) is a probability
/// vector within `tolerance` ([`probability_vector`]). Value = the worst row's value; the
/// detail names that row.
pub fn exit_distributions(rows: &[Vec<f64>], tolerance: f64) -> Check {
    let name = "harmonic_measure_rows";
    if rows.is_empty() {
        return failed(name, tolerance, "no row");
    }
    let mut worst = (0usize, -1.0f64, String::new());
    for (i, r) in rows.iter().enumerate() {
        let c = probability_vector(r, tolerance);
        let v = if c.value.is_nan() { f64::INFINITY } else { c.value };
        if v > worst.1 {
            worst = (i, v, c.detail);
        }
    }
    Check::at_most(name, finite_or_unbounded(worst.1), tolerance, format!("worst row {}: {}", worst.0, worst.2))
}

/// Reproduction of linear functions (Thm 5.12): for each source `v` with position
/// `sources[v]` and exit distribution `rows[v]` over boundary nodes at `boundary`,
/// `|Σ_b z_b ω_v(b) − z_v|` (Euclidean, in length units). Value = the maximum over sources.
/// Holds up to rounding for cotangent weights on a planar Delaunay mesh (the coordinates are
/// discrete-harmonic), not for uniform weights.
pub fn linear_reproduction(boundary: &[[f64; 3]], rows: &[Vec<f64>], sources: &[[f64; 3]], tolerance: f64) -> Check {
    let name = "harmonic_measure_linear_reproduction";
    if rows.len() != sources.len() || rows.is_empty() {
        return failed(name, tolerance, format!("{} rows for {} sources", rows.len(), sources.len()));
    }
    let mut worst = (0usize, -1.0f64);
    for (v, r) in rows.iter().enumerate() {
        if r.len() != boundary.len() {
            return failed(name, tolerance, format!("row {v} has {} entries for {} boundary nodes", r.len(), boundary.len()));
        }
        let mut e = 0.0f64;
        for k in 0..3 {
            let s = neumaier_sum(r.iter().zip(boundary).map(|(w, p)| w * p[k]));
            e += (s - sources[v][k]).powi(2);
        }
        let e = e.sqrt();
        let e = if e.is_nan() { f64::INFINITY } else { e };
        if e > worst.1 {
            worst = (v, e);
        }
    }
    Check::at_most(name, finite_or_unbounded(worst.1), tolerance, format!("worst source row {}", worst.0))
}

/// Monte Carlo exit counts against the exact distribution: the largest standardized deviation
/// `max_b |c_b − n p_b| / sqrt(n p_b (1 − p_b))` over boundary nodes (`n = Σ c_b`). A count on
/// a node with `p_b = 0` is an unbounded deviation. Dimensionless (standard errors).
///
/// Where the expected count `n p_b` is below [`EXACT_TAIL_BELOW`] the normal approximation
/// of the count's law is wrong in the tail (one hit where 0.03 are expected is a 5.4σ
/// "deviation" but happens 3 % of the time), so there the deviation is the *exact* binomial
/// two-sided tail probability `P = min(1, 2 min(P(X ≤ c), P(X ≥ c)))` expressed as the
/// standard-normal score with the same two-sided tail, `erfc(z/√2) = P`: a Bonferroni bound
/// on these scores ([`bonferroni_z`]) then has the stated family-wise level at every node.
pub fn monte_carlo_agreement(counts: &[u64], exact: &[f64], tolerance: f64) -> Check {
    let name = "monte_carlo_vs_exact";
    if counts.len() != exact.len() {
        return failed(name, tolerance, format!("{} counts for {} probabilities", counts.len(), exact.len()));
    }
    let n: u64 = counts.iter().sum();
    if n == 0 {
        return failed(name, tolerance, "no walk");
    }
    let nf = n as f64;
    let (mut worst, mut at, mut beyond3) = (0.0f64, 0usize, 0usize);
    for (b, (&c, &p)) in counts.iter().zip(exact).enumerate() {
        let p = p.clamp(0.0, 1.0);
        let var = nf * p * (1.0 - p);
        let dev = (c as f64 - nf * p).abs();
        let z = if var > 0.0 { dev / var.sqrt() } else if dev > 0.0 { f64::INFINITY } else { 0.0 };
        let z = match if nf * p < EXACT_TAIL_BELOW { binomial_two_sided_tail(n, p, c) } else { None } {
            Some(tail) => z_of_two_sided_tail(tail),
            None => z,
        };
        if z > 3.0 {
            beyond3 += 1;
        }
        if z > worst || z.is_nan() {
            worst = z;
            at = b;
        }
    }
    Check::at_most(
        name,
        finite_or_unbounded(worst),
        tolerance,
        format!("{n} walks; worst boundary node {at}: count {} vs expected {:.2}; {beyond3} of {} nodes beyond 3 standard errors", counts[at], nf * exact[at], counts.len()),
    )
}

/// Expected counts below which [`monte_carlo_agreement`] scores a node by its exact binomial
/// tail instead of the normal approximation.
pub const EXACT_TAIL_BELOW: f64 = 100.0;

/// Exact two-sided binomial tail `min(1, 2 min(P(X ≤ c), P(X ≥ c)))`, `X ~ Bin(n, p)`, by the
/// pmf recursion in log space; `None` when `p ∉ (0, 1)` or `c` lies so far out (more than
/// 50 + 20·(np + 1) terms) that the normal score is astronomically large anyway.
fn binomial_two_sided_tail(n: u64, p: f64, c: u64) -> Option<f64> {
    if !(p > 0.0 && p < 1.0) {
        return None;
    }
    let lambda = n as f64 * p;
    if c as f64 > 50.0 + 20.0 * (lambda + 1.0) {
        return None;
    }
    let step = (p / (1.0 - p)).ln();
    let mut lp = n as f64 * (-p).ln_1p(); // ln P(X = 0)
    let mut lower = 0.0; // P(X ≤ c)
    let mut at_c = 0.0;
    for k in 0..=c {
        let t = lp.exp();
        lower += t;
        if k == c {
            at_c = t;
        }
        lp += ((n - k) as f64 / (k + 1) as f64).ln() + step;
    }
    // P(X ≥ c) = P(X = c) + Σ_{k > c}: summed directly (no cancellation) until the terms vanish
    let mut upper = at_c;
    let mut k = c + 1;
    while k <= n {
        let t = lp.exp();
        upper += t;
        if t < 1e-18 * upper && k as f64 > lambda {
            break;
        }
        lp += ((n - k) as f64 / (k + 1) as f64).ln() + step;
        k += 1;
    }
    Some((2.0 * lower.min(upper)).min(1.0))
}

/// The standard-normal score `z ≥ 0` with two-sided tail `erfc(z/√2) = tail` (bisection on
/// the same `erfc` as [`bonferroni_z`]); 40 for a tail that underflowed to 0.
fn z_of_two_sided_tail(tail: f64) -> f64 {
    if !(tail > 0.0) {
        return 40.0;
    }
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if erfc(mid / std::f64::consts::SQRT_2) > tail {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Two samples of exit counts from the same law? The two-sample chi-square statistic
/// `χ² = Σ_b (a_b √(n_b/n_a) − c_b √(n_a/n_b))² / (a_b + c_b)` over the boundary nodes (nodes
/// with fewer than 10 walks in both samples together are pooled into one bin, so every bin
/// has a usable normal approximation), `k` = bins − 1 degrees of freedom, reported as the
/// Wilson–Hilferty standard-normal score `z = ((χ²/k)^{1/3} − 1 + 2/(9k)) / √(2/(9k))`
/// (accurate to ~0.01 in the upper tail for `k ≥ 10`); the check is `z ≤ tolerance`
/// (one-sided: e.g. 4.26 for α = 1e-5). The detail also gives the total variation distance
/// of the two empirical distributions. Dimensionless.
pub fn two_sample_agreement(a: &[u64], c: &[u64], tolerance: f64) -> Check {
    let name = "two_sample_chi_square";
    if a.len() != c.len() {
        return failed(name, tolerance, format!("{} counts against {}", a.len(), c.len()));
    }
    let (na, nc): (u64, u64) = (a.iter().sum(), c.iter().sum());
    if na == 0 || nc == 0 {
        return failed(name, tolerance, "an empty sample");
    }
    let (fa, fc) = (na as f64, nc as f64);
    let (ra, rc) = ((fc / fa).sqrt(), (fa / fc).sqrt());
    let (mut chi2, mut bins, mut pool_a, mut pool_c, mut tv) = (0.0f64, 0usize, 0u64, 0u64, 0.0f64);
    for (&x, &y) in a.iter().zip(c) {
        tv += (x as f64 / fa - y as f64 / fc).abs();
        if x + y == 0 {
            continue;
        }
        if x + y < 10 {
            pool_a += x;
            pool_c += y;
            continue;
        }
        chi2 += (x as f64 * ra - y as f64 * rc).powi(2) / (x + y) as f64;
        bins += 1;
    }
    if pool_a + pool_c > 0 {
        chi2 += (pool_a as f64 * ra - pool_c as f64 * rc).powi(2) / (pool_a + pool_c) as f64;
        bins += 1;
    }
    if bins < 2 {
        return Check::at_most(name, 0.0, tolerance, format!("{na} and {nc} walks all in one bin (nothing to compare)"));
    }
    let k = (bins - 1) as f64;
    let v = 2.0 / (9.0 * k);
    let z = ((chi2 / k).cbrt() - 1.0 + v) / v.sqrt();
    Check::at_most(
        name,
        finite_or_unbounded(z),
        tolerance,
        format!("{na} vs {nc} walks: chi2 {chi2:.1} on {k} degrees of freedom (Wilson-Hilferty z {z:.2}); total variation {:.4}", 0.5 * tv),
    )
}

/// The two-sided standard-normal quantile `z` with `P(|Z| > z) = alpha / m` (Bonferroni:
/// the family of `m` standardized deviations all stay below `z` with probability ≥ 1 − alpha).
/// Bisection on an erfc approximation with relative error < 1.2e-7.
pub fn bonferroni_z(m: usize, alpha: f64) -> f64 {
    let target = alpha / (m.max(1) as f64);
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if erfc(mid / std::f64::consts::SQRT_2) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Complementary error function (Numerical Recipes `erfcc`, relative error < 1.2e-7).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t * (-z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418
                    + t * (-0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
        .exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

#[cfg(test)]
mod tail_tests {
    use super::*;

    /// One hit where 0.03 are expected is no evidence (exact two-sided tail 0.059, score 1.9,
    /// where the normal approximation said 5.4); ten hits there are (score > 8); at moderate
    /// expectations the exact score is close to the normal one; and a wrong law still fails.
    #[test]
    fn exact_tail_scores_small_expectations() {
        let n = 1_000_000u64;
        let p = 0.03 / n as f64;
        let z1 = z_of_two_sided_tail(binomial_two_sided_tail(n, p, 1).unwrap());
        assert!((z1 - 1.89).abs() < 0.02, "{z1}");
        let z10 = z_of_two_sided_tail(binomial_two_sided_tail(n, p, 10).unwrap());
        assert!(z10 > 8.0, "{z10}");
        // expectation 90, count 90 + 3·√90: exact score within 0.35 of the normal 3
        let p = 90.0 / n as f64;
        let c = (90.0 + 3.0 * 90f64.sqrt()).round() as u64;
        let z = z_of_two_sided_tail(binomial_two_sided_tail(n, p, c).unwrap());
        assert!((z - 3.0).abs() < 0.35, "{z}");
        // the check: 4 nodes, the rare one hit once passes; a count moved to it fails
        let exact = [0.5, 0.3, 0.2 - 3e-8, 3e-8];
        let counts = [500_100u64, 299_900, 200_000, 0];
        let mut once = counts;
        once[0] -= 1;
        once[3] = 1;
        let zmax = bonferroni_z(4, 1e-3);
        assert!(monte_carlo_agreement(&once, &exact, zmax).pass);
        let mut many = counts;
        many[0] -= 12;
        many[3] = 12;
        let c = monte_carlo_agreement(&many, &exact, zmax);
        assert!(!c.pass, "{c:?}");
    }
}
