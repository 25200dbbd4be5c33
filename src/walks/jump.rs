//! Fast exact Monte Carlo walks by jumps over precomputed local exit distributions
//! (strong Markov property; the same first-hit law as [`super::random_walk::simulate`]).
//!
//! Regions: the interior nodes are covered greedily (increasing id) by centers `c` such that
//! every interior node `v` is within `s` steps (through interior nodes) of its center `c(v)`
//! (`s = core_radius`). The region of `c` is `R(c)` = the interior nodes within `2s` steps
//! of `c`, its exits `X(c)` the nodes outside `R(c)` adjacent to it (boundary nodes, and
//! interior nodes `2s + 1` steps from `c`, hence at least `s + 1` steps from every node it
//! serves). The walk from `v ∈ R(c)` stopped when it first leaves `R(c)` exits at `e ∈ X(c)`
//! with probability
//!
//! `q_v(e) = h_e(v)`, `L_RR h_e = W_Re`, `L = D − W`
//!
//! (the local Dirichlet problem of §5.3.5 on `R(c)`, the harmonic measure of `R(c)`: one
//! sparse Cholesky factorization of `L_RR` per region and one block solve for all its exit
//! nodes, [`crate::linalg::SparseCholesky::solve_block_in_place`]). By the
//! strong Markov property the walk that jumps `v → e ~ q_v` (with the region of `c(v)`) and
//! repeats from `e` until `e` is a boundary node has exactly the first boundary hit law of the
//! plain walk `P = D⁻¹W`; it only skips the steps inside each region. Each `q_v` is stored as
//! a Walker alias table; one jump is one 64-bit draw (the slot from the high 32 bits by
//! Lemire's multiply-shift, the alias coin from the low 32 bits against a 32-bit threshold).
//! Deviations from the exact law: the rounding of the local solves (relative residual
//! ≤ 1e-10, measured row sums within ~1e-14 of 1, reported as `max_sum_error`) and the 2⁻³²
//! quantization of slot and coin (relative ~1e-9 per jump), both far below any Monte Carlo
//! resolution.
//!
//! Seeded and thread-count independent: the walks are cut into fixed chunks of 4096; chunk
//! `c` draws from ChaCha8 (`seed`, stream `c`), its walks advanced 16 at a time (`LANES`) in a
//! fixed order (so the lanes' table look-ups overlap in memory), and the chunks' integer
//! counts are summed.
use super::random_walk::{Hits, WalkParams};
use super::{Network, WalksError};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Walks advanced together in one chunk (see [`JumpTable::walk_chunk`]).
const LANES: usize = 16;

/// Parameters of [`JumpTable::new`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct JumpParams {
    /// `s`: every interior node is within `s` steps of its region's center; regions have
    /// radius `2s` steps, so one jump moves at least `s + 1` steps (or ends on the boundary).
    pub core_radius: usize,
}

impl Default for JumpParams {
    /// `core_radius = 12` (regions of radius 24 steps: ~1800 nodes and ~150 exits on a TM);
    /// measured faster than 8 for table + 10⁶ walks on the 10k-node disk (see
    /// `benches/walks.rs`, which takes `WALKS_CORE` to compare).
    fn default() -> Self {
        JumpParams { core_radius: 12 }
    }
}

/// The alias tables of the local exit distributions `q_v` of every interior node.
#[derive(Debug, Clone)]
pub struct JumpTable {
    /// Per node id: `(first slot, slot count)`; count 0 for boundary (absorbing) nodes.
    span: Vec<(u32, u32)>,
    /// Slots `[threshold, target, alias]` (node ids): keep `target` when the low 32 bits of
    /// the draw are below `threshold`, else go to `alias`. Interleaved: one cache line a jump.
    slots: Vec<[u32; 3]>,
    /// Number of regions (centers).
    pub n_regions: usize,
    /// Largest `|Σ_e q_v(e) − 1|` over the local solves (rounding).
    pub max_sum_error: f64,
    /// Smallest `q_v(e)` before clamping (≥ −rounding).
    pub min_entry: f64,
    /// Seconds spent building the tables.
    pub build_seconds: f64,
    /// Seconds per build stage: `cover` (greedy centres), `solves` (local factorizations,
    /// solves and alias tables, parallel over regions), `assemble` (concatenating the tables).
    pub build_stages: Vec<(&'static str, f64)>,
}

impl JumpTable {
    /// Build the tables for every interior node of `net` (parallel over nodes, deterministic).
    pub fn new(net: &Network, params: &JumpParams) -> Result<JumpTable, WalksError> {
        let sr = params.core_radius;
        if sr == 0 || sr > 1000 {
            return Err(WalksError::BadParameter { name: "core_radius".into(), value: sr as f64, why: "must be in 1..=1000".into() });
        }
        let t0 = std::time::Instant::now();
        let n = net.n_nodes();
        let mut slot_of = vec![u32::MAX; n];
        for (i, &v) in net.interior.iter().enumerate() {
            slot_of[v] = i as u32;
        }
        let n_interior = net.interior.len();
        // greedy cover: centers in increasing id, each claims the uncovered nodes within s steps
        let mut owner = vec![usize::MAX; n];
        let mut centers: Vec<(usize, Vec<usize>)> = Vec::new();
        for &v in &net.interior {
            if owner[v] != usize::MAX {
                continue;
            }
            let ball = interior_ball(net, v, sr);
            let core: Vec<usize> = ball.into_iter().filter(|&u| owner[u] == usize::MAX).collect();
            for &u in &core {
                owner[u] = centers.len();
            }
            centers.push((v, core));
        }
        let t_cover = t0.elapsed().as_secs_f64();
        let parts: Vec<Result<Vec<Local>, WalksError>> = centers.par_iter().map(|(c, core)| region_exits(net, *c, core, 2 * sr)).collect();
        let mut locals: Vec<Option<Local>> = (0..net.interior.len()).map(|_| None).collect();
        for p in parts {
            for l in p? {
                let i = slot_of[l.node] as usize;
                locals[i] = Some(l);
            }
        }
        let t_solves = t0.elapsed().as_secs_f64();
        let mut span = vec![(0u32, 0u32); n];
        let mut slots: Vec<[u32; 3]> = Vec::new();
        let (mut max_sum_error, mut min_entry) = (0.0f64, f64::INFINITY);
        for (i, l) in locals.into_iter().enumerate() {
            let l = l.ok_or(WalksError::Unreachable { node: net.interior[i] })?;
            max_sum_error = max_sum_error.max(l.sum_error);
            min_entry = min_entry.min(l.min_entry);
            if slots.len() + l.slots.len() > u32::MAX as usize {
                return Err(WalksError::BadParameter { name: "core_radius".into(), value: sr as f64, why: "the tables exceed 2^32 slots: use a smaller core radius".into() });
            }
            span[l.node] = (slots.len() as u32, l.slots.len() as u32);
            slots.extend_from_slice(&l.slots);
        }
        let _ = n_interior;
        let total = t0.elapsed().as_secs_f64();
        let build_stages = vec![("cover", t_cover), ("solves", t_solves - t_cover), ("assemble", total - t_solves)];
        Ok(JumpTable { span, slots, n_regions: centers.len(), max_sum_error, min_entry, build_seconds: total, build_stages })
    }

    /// Total number of alias slots.
    pub fn n_slots(&self) -> usize {
        self.slots.len()
    }

    /// Bytes held by the tables (slots and per-node spans).
    pub fn memory_bytes(&self) -> usize {
        self.slots.len() * std::mem::size_of::<[u32; 3]>() + self.span.len() * std::mem::size_of::<(u32, u32)>()
    }

    /// The local exit distribution `q_v` of interior node `v` as `(node, probability)` pairs
    /// reconstructed from its alias table (for checks).
    pub fn exit_distribution(&self, v: usize) -> Option<Vec<(usize, f64)>> {
        let (a, len) = *self.span.get(v)?;
        if len == 0 {
            return None;
        }
        let m = len as f64;
        let mut acc: std::collections::BTreeMap<usize, f64> = std::collections::BTreeMap::new();
        for s in &self.slots[a as usize..(a + len) as usize] {
            let keep = s[0] as f64 / 4294967296.0;
            *acc.entry(s[1] as usize).or_default() += keep / m;
            *acc.entry(s[2] as usize).or_default() += (1.0 - keep) / m;
        }
        Some(acc.into_iter().filter(|e| e.1 > 0.0).collect())
    }

    /// The walks `range` of one chunk from `source`, [`LANES`] at a time: each pass of the
    /// inner loop advances every unfinished lane by one jump (drawing one 64-bit number per
    /// lane, lanes in order), so the independent table look-ups of the lanes overlap in
    /// memory instead of waiting one after another; a finished lane records its hit and takes
    /// the chunk's next walk. Deterministic for a given chunk stream. Returns the jumps.
    fn walk_chunk(&self, rng: &mut ChaCha8Rng, net: &Network, source: usize, range: std::ops::Range<usize>, cap: usize, counts: &mut [u64]) -> Result<u64, WalksError> {
        let mut next = range.start;
        let mut u = [usize::MAX; LANES];
        let mut steps = [0usize; LANES];
        let mut index = [0usize; LANES];
        let mut active = 0;
        for l in 0..LANES {
            if next < range.end {
                (u[l], index[l]) = (source, next);
                next += 1;
                active += 1;
            }
        }
        let mut jumps = 0u64;
        while active > 0 {
            for l in 0..LANES {
                let x = u[l];
                if x == usize::MAX {
                    continue;
                }
                let (a, len) = self.span[x];
                if len == 0 {
                    counts[net.local[x]] += 1;
                    jumps += steps[l] as u64;
                    if next < range.end {
                        (u[l], steps[l], index[l]) = (source, 0, next);
                        next += 1;
                    } else {
                        u[l] = usize::MAX;
                        active -= 1;
                    }
                    continue;
                }
                if steps[l] >= cap {
                    return Err(WalksError::StepCap { walk: index[l], source_node: source, cap });
                }
                let r = rng.next_u64();
                let s = &self.slots[a as usize + (((r >> 32) * len as u64) >> 32) as usize];
                u[l] = if (r as u32) < s[0] { s[1] } else { s[2] } as usize;
                steps[l] += 1;
            }
        }
        Ok(jumps)
    }

    /// `params.n_walks` walks from the interior node `source`, in parallel (rayon, chunks of
    /// 4096 walks, one ChaCha8 stream per chunk), counting first boundary hits (in [`Network::boundary`] order) exactly as
    /// [`super::random_walk::simulate`] does; `Hits::total_steps` counts *jumps*, and
    /// `params.max_steps` caps the jumps of one walk. `net` must be the network the table was
    /// built from.
    pub fn simulate(&self, net: &Network, source: usize, params: &WalkParams) -> Result<Hits, WalksError> {
        if source >= net.n_nodes() || net.is_boundary[source] || self.span.len() != net.n_nodes() {
            return Err(WalksError::BadNode { node: source, why: "a walk source must be an interior node of the table's network".into() });
        }
        if params.n_walks == 0 {
            return Err(WalksError::BadParameter { name: "n_walks".into(), value: 0.0, why: "need at least one walk".into() });
        }
        let nb = net.boundary.len();
        const CHUNK: usize = 4096;
        let n_chunks = params.n_walks.div_ceil(CHUNK);
        let parts: Vec<Result<(Vec<u64>, u64), WalksError>> = (0..n_chunks)
            .into_par_iter()
            .map(|c| {
                let mut counts = vec![0u64; nb];
                let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
                rng.set_stream(c as u64);
                let jumps = self.walk_chunk(&mut rng, net, source, c * CHUNK..((c + 1) * CHUNK).min(params.n_walks), params.max_steps, &mut counts)?;
                Ok((counts, jumps))
            })
            .collect();
        let (counts, total) = super::random_walk::merge_chunks(parts, nb)?;
        Ok(Hits { source, n_walks: params.n_walks, seed: params.seed, counts, total_steps: total })
    }
}

struct Local {
    node: usize,
    /// Alias slots `[threshold, target, alias]` of `q_node`.
    slots: Vec<[u32; 3]>,
    sum_error: f64,
    min_entry: f64,
}

/// Interior nodes within `k` steps of `v` through interior nodes (positive weights), BFS
/// order (layer by layer, ids increasing within a layer).
fn interior_ball(net: &Network, v: usize, k: usize) -> Vec<usize> {
    let mut seen = std::collections::HashSet::new();
    seen.insert(v);
    let mut out = vec![v];
    let mut frontier = vec![v];
    for _ in 0..k {
        let mut next = Vec::new();
        for &u in &frontier {
            for (x, w) in net.row(u) {
                if w > 0.0 && !net.is_boundary[x] && seen.insert(x) {
                    next.push(x);
                }
            }
        }
        if next.is_empty() {
            break;
        }
        next.sort_unstable();
        out.extend_from_slice(&next);
        frontier = next;
    }
    out
}

/// The region `R(c)` (radius `k`), one factorization of `L_RR` ([`crate::linalg::SparseCholesky`]: faer's AMD-ordered
/// Cholesky, one block triangular solve), one block solve for all exit nodes at once
/// (right-hand sides `W_Re`), and the alias table of the exit distribution `q_v` of every core
/// node `v`.
fn region_exits(net: &Network, c: usize, core: &[usize], k: usize) -> Result<Vec<Local>, WalksError> {
    let region = interior_ball(net, c, k);
    let pos: std::collections::HashMap<usize, usize> = region.iter().enumerate().map(|(i, &u)| (u, i)).collect();
    let m = region.len();
    let mut diag = vec![0.0; m];
    let mut off: Vec<Vec<(u32, f64)>> = vec![Vec::new(); m];
    let mut exits: std::collections::BTreeMap<usize, Vec<(usize, f64)>> = std::collections::BTreeMap::new();
    for (i, &u) in region.iter().enumerate() {
        let mut d = 0.0;
        for (x, w) in net.row(u) {
            d += w;
            match pos.get(&x) {
                Some(&j) if w != 0.0 => off[i].push((j as u32, -w)),
                Some(_) => {}
                None if w > 0.0 => exits.entry(x).or_default().push((i, w)),
                None => {}
            }
        }
        diag[i] = d;
    }
    let mut trip: Vec<faer::sparse::Triplet<usize, usize, f64>> = Vec::with_capacity(m + off.iter().map(Vec::len).sum::<usize>());
    for (i, row) in off.iter().enumerate() {
        trip.push(faer::sparse::Triplet::new(i, i, diag[i]));
        for &(j, a) in row {
            trip.push(faer::sparse::Triplet::new(i, j as usize, a));
        }
    }
    let a = faer::sparse::SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &trip)
        .map_err(|e| WalksError::Degenerate(format!("jump region around node {c}: matrix assembly failed: {e:?}")))?;
    let chol = crate::linalg::SparseCholesky::new(&a)?;
    let exit_ids: Vec<usize> = exits.keys().copied().collect();
    let ne = exit_ids.len();
    // right-hand sides column by column: b[e * m + i] = w(region node i, exit e); all of them
    // in one block solve (faer's supernodal / simplicial triangular solves, no refinement: every
    // exit distribution's sum is checked against 1 below, `sum_error`)
    let mut h = vec![0.0; m * ne];
    for (e, col) in exits.values().enumerate() {
        for &(i, w) in col {
            h[e * m + i] += w;
        }
    }
    chol.solve_block_in_place(&mut h, ne)?;
    if let Some(bad) = h.iter().position(|x| !x.is_finite()) {
        return Err(WalksError::Degenerate(format!("local solve of the jump region around node {c}: entry {bad} is not finite")));
    }
    let mut out = Vec::with_capacity(core.len());
    let mut q = vec![0.0; ne];
    for &v in core {
        let i = pos[&v];
        for (e, qe) in q.iter_mut().enumerate() {
            *qe = h[e * m + i];
        }
        let q = &q[..];
        let sum: f64 = q.iter().sum();
        let min_entry = q.iter().cloned().fold(f64::INFINITY, f64::min);
        let (mut ex, mut pr) = (Vec::new(), Vec::new());
        for (e, &p) in exit_ids.iter().zip(q) {
            if p > 0.0 {
                ex.push(*e as u32);
                pr.push(p);
            }
        }
        let (t, a, th) = alias_table(&ex, &pr).ok_or(WalksError::Unreachable { node: v })?;
        let slots = th.into_iter().zip(t).zip(a).map(|((th, t), a)| [th, t, a]).collect();
        out.push(Local { node: v, slots, sum_error: (sum - 1.0).abs(), min_entry });
    }
    Ok(out)
}

/// Vose's alias table with 32-bit thresholds; `None` when nothing is positive.
fn alias_table(items: &[u32], w: &[f64]) -> Option<(Vec<u32>, Vec<u32>, Vec<u32>)> {
    let m = w.len();
    let total: f64 = w.iter().sum();
    if m == 0 || !(total > 0.0) || !total.is_finite() {
        return None;
    }
    let (prob, alias) = super::random_walk::vose_alias(w, total);
    let th: Vec<u32> = prob.iter().map(|&p| if p >= 1.0 { u32::MAX } else { (p * 4294967296.0).round().clamp(0.0, u32::MAX as f64) as u32 }).collect();
    Some((items.to_vec(), alias.iter().map(|&a| items[a]).collect(), th))
}
