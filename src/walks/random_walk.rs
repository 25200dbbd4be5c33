//! Seeded parallel Monte Carlo walks recording the first boundary hit (§5.3.5).
//!
//! Walk number `i` draws from its own ChaCha8 stream (`seed`, stream `i`), so the hits are
//! identical whatever the number of threads; per-chunk hit counts are integers, summed in
//! any order to the same totals.
use super::{Network, WalksError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Parameters of a batch of walks.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct WalkParams {
    /// Number of walks (messages).
    pub n_walks: usize,
    /// Seed of the ChaCha8 streams.
    pub seed: u64,
    /// Step cap per walk; a walk that exceeds it is an error ([`WalksError::StepCap`]).
    pub max_steps: usize,
}

impl Default for WalkParams {
    fn default() -> Self {
        WalkParams { n_walks: 1000, seed: 0, max_steps: 100_000_000 }
    }
}

/// The outcome of a batch of walks from one source.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Hits {
    /// Source node id.
    pub source: usize,
    /// Number of walks.
    pub n_walks: usize,
    /// Seed used.
    pub seed: u64,
    /// Exit count per boundary node ([`Network::boundary`] order).
    pub counts: Vec<u64>,
    /// Total steps taken by all walks.
    pub total_steps: u64,
}

/// Precomputed cumulative transition probabilities (only for non-uniform weights).
fn cumulative(net: &Network) -> Vec<f64> {
    let mut cum = vec![0.0; net.weights.len()];
    for u in 0..net.n_nodes() {
        let r = net.offsets[u]..net.offsets[u + 1];
        let d: f64 = net.weights[r.clone()].iter().sum();
        let mut s = 0.0;
        for k in r {
            s += net.weights[k];
            cum[k] = s / d;
        }
    }
    cum
}

/// One walk from `source` with stream `index`: the boundary node id it hits and the steps.
fn walk(net: &Network, cum: &[f64], source: usize, seed: u64, index: usize, cap: usize) -> Result<(usize, u64), WalksError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    let mut u = source;
    let mut steps = 0u64;
    while !net.is_boundary[u] {
        if steps as usize >= cap {
            return Err(WalksError::StepCap { walk: index, source_node: source, cap });
        }
        let (a, b) = (net.offsets[u], net.offsets[u + 1]);
        let k = if net.uniform {
            a + rng.random_range(0..(b - a))
        } else {
            let x: f64 = rng.random();
            let seg = &cum[a..b];
            a + seg.partition_point(|&c| c <= x).min(b - a - 1)
        };
        u = net.neighbors[k] as usize;
        steps += 1;
    }
    Ok((u, steps))
}

/// Sum the per-chunk `(hit counts over the nb boundary nodes, steps)` of a parallel walk run, in
/// chunk order (so the result does not depend on the thread count); the first error wins.
pub(crate) fn merge_chunks(parts: Vec<Result<(Vec<u64>, u64), WalksError>>, nb: usize) -> Result<(Vec<u64>, u64), WalksError> {
    let mut counts = vec![0u64; nb];
    let mut total = 0u64;
    for p in parts {
        let (c, s) = p?;
        for (x, y) in counts.iter_mut().zip(c) {
            *x += y;
        }
        total += s;
    }
    Ok((counts, total))
}

/// `params.n_walks` walks from the interior node `source`, in parallel (rayon), counting the
/// first boundary hits. Errors: a boundary or unknown source, zero walks, or a walk past the
/// step cap (the first such walk index is named).
pub fn simulate(net: &Network, source: usize, params: &WalkParams) -> Result<Hits, WalksError> {
    if source >= net.n_nodes() || net.is_boundary[source] {
        return Err(WalksError::BadNode { node: source, why: "a walk source must be an interior node".into() });
    }
    if params.n_walks == 0 {
        return Err(WalksError::BadParameter { name: "n_walks".into(), value: 0.0, why: "need at least one walk".into() });
    }
    let cum = if net.uniform { Vec::new() } else { cumulative(net) };
    let nb = net.boundary.len();
    const CHUNK: usize = 4096;
    let n_chunks = params.n_walks.div_ceil(CHUNK);
    let parts: Vec<Result<(Vec<u64>, u64), WalksError>> = (0..n_chunks)
        .into_par_iter()
        .map(|c| {
            let mut counts = vec![0u64; nb];
            let mut steps = 0u64;
            for i in c * CHUNK..((c + 1) * CHUNK).min(params.n_walks) {
                let (b, s) = walk(net, &cum, source, params.seed, i, params.max_steps)?;
                counts[net.local[b]] += 1;
                steps += s;
            }
            Ok((counts, steps))
        })
        .collect();
    let (counts, total_steps) = merge_chunks(parts, nb)?;
    Ok(Hits { source, n_walks: params.n_walks, seed: params.seed, counts, total_steps })
}

/// Walks from several sources: message `m` (of `n_messages`) leaves source `m mod k`
/// (equal shares), stream offset per source so that every walk has its own stream.
/// Returns the pooled counts (the observer cannot tell the sources apart).
pub fn simulate_mixture(net: &Network, sources: &[usize], n_messages: usize, seed: u64, max_steps: usize) -> Result<Vec<u64>, WalksError> {
    let k = sources.len();
    if k == 0 {
        return Err(WalksError::BadParameter { name: "sources".into(), value: 0.0, why: "need at least one source".into() });
    }
    let mut total = vec![0u64; net.boundary.len()];
    for (j, &s) in sources.iter().enumerate() {
        let n = n_messages / k + usize::from(j < n_messages % k);
        if n == 0 {
            continue;
        }
        let h = simulate(net, s, &WalkParams { n_walks: n, seed: seed.wrapping_add((j as u64) << 40), max_steps })?;
        for (x, y) in total.iter_mut().zip(h.counts) {
            *x += y;
        }
    }
    Ok(total)
}

/// Vose's alias table of the non-negative weights `w` (sum `total > 0`): per slot `i` the
/// probability `prob[i]` of keeping `i`, else `alias[i]` (slots left at the end keep
/// themselves with probability 1). Shared by [`sample_exits`] and the jump sampler's tables.
pub(crate) fn vose_alias(w: &[f64], total: f64) -> (Vec<f64>, Vec<usize>) {
    let m = w.len();
    let mut prob: Vec<f64> = w.iter().map(|x| x * m as f64 / total).collect();
    let mut alias: Vec<usize> = (0..m).collect();
    let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..m).partition(|&i| prob[i] < 1.0);
    while let (Some(s), Some(&l)) = (small.pop(), large.last()) {
        alias[s] = l;
        prob[l] -= 1.0 - prob[s];
        if prob[l] < 1.0 {
            large.pop();
            small.push(l);
        }
    }
    for i in large.into_iter().chain(small) {
        prob[i] = 1.0;
        alias[i] = i;
    }
    (prob, alias)
}

/// Exit nodes of `n` messages drawn directly from a known exit distribution `omega`
/// (boundary order; e.g. [`super::HarmonicMeasure::row`]) instead of walking: Walker's alias
/// method, one ChaCha8 stream (`seed`), O(|∂|) setup + O(1) per message. The counts have the
/// law of [`simulate`]'s (the exit distribution *is* ω), not its sample path; use it where
/// only exits matter and the walk itself is too slow (large networks, many messages).
/// Negative entries (rounding) count as 0; errors when nothing is positive.
pub fn sample_exits(omega: &[f64], n: usize, seed: u64) -> Result<Vec<u64>, WalksError> {
    let m = omega.len();
    let w: Vec<f64> = omega.iter().map(|&x| if x.is_finite() && x > 0.0 { x } else { 0.0 }).collect();
    let total: f64 = w.iter().sum();
    if !(total > 0.0) {
        return Err(WalksError::BadHits("the exit distribution has no positive entry".into()));
    }
    let (prob, alias) = vose_alias(&w, total);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut counts = vec![0u64; m];
    for _ in 0..n {
        let i = rng.random_range(0..m);
        let u: f64 = rng.random();
        let k = if u < prob[i] { i } else { alias[i] };
        counts[k] += 1;
    }
    Ok(counts)
}
