//! Source localization from first boundary hits (§5.4): ALG1 (boundary integration), ALG2
//! (maximum likelihood over the exact discrete harmonic measure), and the Cramér–Rao bound of
//! the family `{ω_z}`.
//!
//! * ALG1 (§5.4.2): `ẑ = Σ_b z_b ω'(b)`, `ω'` the empirical exit distribution. The coordinates
//!   are harmonic in any planar domain (holes included, every boundary monitored), so
//!   `E ẑ = z` up to the discretization; for the unit disk `E|ẑ − z|² = (1 − |z|²)/N` for
//!   Brownian motion. Not meaningful on a non-planar surface without a conformal map (not
//!   done here).
//! * ALG2 (§5.4.3): maximize `ℓ(z) = Σ_b n_b log ω_z(b)`: the grid start is the best interior
//!   node; on a TM network the maximum is then refined continuously inside the faces around it,
//!   `ω_z` interpolated linearly from the corners (log of a linear function: concave per face).
//!   `k` indistinguishable sources: the mixture `ω = (1/k) Σ_j ω_{z_j}`: for `k = 2` the
//!   exhaustive search over node pairs (networks up to 4000 interior nodes), else greedy
//!   insertion and coordinate ascent; then the face refinement of each source in turn.
//!   Only the columns `h_b` of the boundary nodes that were hit are solved for.
//! * The bound: `I(z) = Σ_b ∇ω_z(b) ∇ω_z(b)ᵀ / ω_z(b)` in the tangent plane at `z`
//!   (`∇` by a least-squares fit over the one-ring; two hops on a UDG), `CRB_rms(N) = sqrt(tr I⁻¹ / N)`.
use super::{HarmonicMeasure, Network, WalksError};
use std::collections::BTreeMap;

/// ALG1: `Σ_b z_b c_b / Σ_b c_b` over boundary indices (counts in [`Network::boundary`] order).
pub fn integrate(net: &Network, counts: &[u64]) -> Result<[f64; 3], WalksError> {
    check_counts(net, counts)?;
    let n: u64 = counts.iter().sum();
    let mut z = [0.0; 3];
    for (k, &c) in counts.iter().enumerate() {
        let p = net.positions[net.boundary[k]];
        for i in 0..3 {
            z[i] += c as f64 * p[i];
        }
    }
    Ok(z.map(|v| v / n as f64))
}

fn check_counts(net: &Network, counts: &[u64]) -> Result<(), WalksError> {
    if counts.len() != net.boundary.len() {
        return Err(WalksError::BadHits(format!("{} counts for {} boundary nodes", counts.len(), net.boundary.len())));
    }
    if counts.iter().all(|&c| c == 0) {
        return Err(WalksError::BadHits("no message was received".into()));
    }
    Ok(())
}

/// Columns `h_b` (over interior nodes) of boundary indices, solved on demand and kept.
#[derive(Debug, Default, Clone)]
pub struct ColumnCache {
    cols: BTreeMap<usize, Vec<f64>>,
    /// Number of solves done so far.
    pub solves: usize,
}

impl ColumnCache {
    /// An empty cache.
    pub fn new() -> ColumnCache {
        ColumnCache::default()
    }
    /// Solve (batched) for the boundary indices not yet present.
    pub fn ensure(&mut self, hm: &HarmonicMeasure, bs: &[usize]) -> Result<(), WalksError> {
        let missing: Vec<usize> = bs.iter().copied().filter(|b| !self.cols.contains_key(b)).collect();
        if missing.is_empty() {
            return Ok(());
        }
        let cols = hm.columns(&missing)?;
        self.solves += missing.len();
        for (b, c) in missing.into_iter().zip(cols) {
            self.cols.insert(b, c);
        }
        Ok(())
    }
    fn get(&self, b: usize) -> &[f64] {
        &self.cols[&b]
    }
    /// The column `h_b` of boundary index `b` (over interior nodes); panics when absent —
    /// call [`Self::ensure`] first (crate-internal use only).
    pub(crate) fn column(&self, b: usize) -> &[f64] {
        &self.cols[&b]
    }
}

/// A candidate source: a node, or a point in a face (barycentric coordinates).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Site {
    /// An interior node id.
    Node(usize),
    /// A point inside face `face` with barycentric coordinates `bary`.
    Face { face: usize, bary: [f64; 3] },
}

/// The result of ALG2.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MleFit {
    /// The estimated sources (positions).
    pub sources: Vec<[f64; 3]>,
    /// Where each source lies.
    pub sites: Vec<Site>,
    /// `Σ_b n_b log ω(b)` at the estimate (natural log).
    pub log_likelihood: f64,
    /// The best node-only log-likelihood (the grid start).
    pub grid_log_likelihood: f64,
    /// Column solves used.
    pub solves: usize,
}

struct Lik<'a> {
    net: &'a Network,
    hits: Vec<(usize, f64)>, // (boundary index, count)
}

impl Lik<'_> {
    /// ω values over the hit nodes at a site.
    fn values(&self, cache: &ColumnCache, s: Site) -> Vec<f64> {
        let net = self.net;
        let node_val = |v: usize, b: usize| -> f64 {
            if net.is_boundary[v] {
                if net.local[v] == b { 1.0 } else { 0.0 }
            } else {
                cache.get(b)[net.local[v]]
            }
        };
        self.hits
            .iter()
            .map(|&(b, _)| match s {
                Site::Node(v) => node_val(v, b),
                Site::Face { face, bary } => {
                    let t = net.faces[face];
                    (0..3).map(|i| bary[i] * node_val(t[i] as usize, b)).sum()
                }
            })
            .collect()
    }
    fn loglik(&self, vals: &[Vec<f64>]) -> f64 {
        let k = vals.len() as f64;
        let mut s = 0.0;
        for (i, &(_, n)) in self.hits.iter().enumerate() {
            let p: f64 = vals.iter().map(|v| v[i]).sum::<f64>() / k;
            if p <= 0.0 {
                return f64::NEG_INFINITY;
            }
            s += n * p.ln();
        }
        s
    }
}

/// Position of a site.
pub fn site_position(net: &Network, s: Site) -> [f64; 3] {
    match s {
        Site::Node(v) => net.positions[v],
        Site::Face { face, bary } => {
            let t = net.faces[face];
            let mut p = [0.0; 3];
            for i in 0..3 {
                for c in 0..3 {
                    p[c] += bary[i] * net.positions[t[i] as usize][c];
                }
            }
            p
        }
    }
}

/// ALG2 with `k ≥ 1` indistinguishable sources (equal shares). `cache` keeps the solved
/// columns (pass the same cache for many observations on one network).
pub fn mle(hm: &HarmonicMeasure, counts: &[u64], k: usize, cache: &mut ColumnCache) -> Result<MleFit, WalksError> {
    let net = hm.network();
    check_counts(net, counts)?;
    if k == 0 {
        return Err(WalksError::BadParameter { name: "sources".into(), value: 0.0, why: "need at least one source".into() });
    }
    let hits: Vec<(usize, f64)> = counts.iter().enumerate().filter(|(_, &c)| c > 0).map(|(b, &c)| (b, c as f64)).collect();
    let bs: Vec<usize> = hits.iter().map(|h| h.0).collect();
    let before = cache.solves;
    cache.ensure(hm, &bs)?;
    let lik = Lik { net, hits };
    let node_vals: Vec<Vec<f64>> = net.interior.iter().map(|&v| lik.values(cache, Site::Node(v))).collect();
    // grid start: best single node, then coordinate ascent over nodes for each source
    let single: Vec<f64> = node_vals.iter().map(|v| lik.loglik(std::slice::from_ref(v))).collect();
    let best = argmax(&single);
    let mut idx = vec![best; k];
    let mut cur = if k == 1 { single[best] } else { f64::NEG_INFINITY };
    if k == 2 && net.interior.len() <= 4000 {
        // two sources: the exhaustive node-pair search (the global optimum over node pairs;
        // coordinate ascent from the one-source optimum, which sits between the sources, gets
        // stuck), O(|I|² · hits)
        let ni = net.interior.len();
        let (mut bp, mut bl) = ((best, best), f64::NEG_INFINITY);
        for i in 0..ni {
            for j in i..ni {
                let (a, b) = (&node_vals[i], &node_vals[j]);
                let mut l = 0.0;
                for (h, &(_, n)) in lik.hits.iter().enumerate() {
                    let p = 0.5 * (a[h] + b[h]);
                    if p <= 0.0 {
                        l = f64::NEG_INFINITY;
                        break;
                    }
                    l += n * p.ln();
                }
                if l > bl {
                    bl = l;
                    bp = (i, j);
                }
            }
        }
        idx = vec![bp.0, bp.1];
        cur = bl;
    } else if k > 1 {
        // greedy: add sources one at a time, then sweep
        for j in 1..k {
            let mut bj = (0usize, f64::NEG_INFINITY);
            for c in 0..net.interior.len() {
                idx[j] = c;
                let vals: Vec<Vec<f64>> = idx[..=j].iter().map(|&i| node_vals[i].clone()).collect();
                let l = lik.loglik(&vals);
                if l > bj.1 {
                    bj = (c, l);
                }
            }
            idx[j] = bj.0;
            cur = bj.1;
        }
        for _sweep in 0..10 {
            let mut improved = false;
            for j in 0..k {
                let keep = idx[j];
                let mut bj = (keep, cur);
                for c in 0..net.interior.len() {
                    idx[j] = c;
                    let vals: Vec<Vec<f64>> = idx.iter().map(|&i| node_vals[i].clone()).collect();
                    let l = lik.loglik(&vals);
                    if l > bj.1 {
                        bj = (c, l);
                    }
                }
                idx[j] = bj.0;
                if bj.1 > cur {
                    improved = true;
                    cur = bj.1;
                }
            }
            if !improved {
                break;
            }
        }
    }
    let grid = cur;
    let mut sites: Vec<Site> = idx.iter().map(|&i| Site::Node(net.interior[i])).collect();
    let mut vals: Vec<Vec<f64>> = idx.iter().map(|&i| node_vals[i].clone()).collect();
    if !net.faces.is_empty() {
        let v2f = vertex_faces(net);
        for _round in 0..2 {
            for j in 0..k {
                let center = match sites[j] {
                    Site::Node(v) => v,
                    Site::Face { face, bary } => net.faces[face][argmax(&bary)] as usize,
                };
                let mut best = (sites[j], cur, vals[j].clone());
                for &f in &v2f[center] {
                    let (s, l, v) = refine_face(&lik, cache, &vals, j, f);
                    if l > best.1 {
                        best = (s, l, v);
                    }
                }
                sites[j] = best.0;
                cur = best.1;
                vals[j] = best.2;
            }
        }
    }
    Ok(MleFit {
        sources: sites.iter().map(|&s| site_position(net, s)).collect(),
        sites,
        log_likelihood: cur,
        grid_log_likelihood: grid,
        solves: cache.solves - before,
    })
}

/// Maximize over face `f` for source `j` (others fixed): shrinking barycentric lattices.
fn refine_face(lik: &Lik, cache: &ColumnCache, vals: &[Vec<f64>], j: usize, f: usize) -> (Site, f64, Vec<f64>) {
    let mut corners = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut best: (Site, f64, Vec<f64>) = (Site::Face { face: f, bary: [1.0 / 3.0; 3] }, f64::NEG_INFINITY, Vec::new());
    let s = 8usize;
    let mut trial = vals.to_vec();
    for _it in 0..8 {
        for a in 0..=s {
            for b in 0..=(s - a) {
                let (wa, wb) = (a as f64 / s as f64, b as f64 / s as f64);
                let wc = 1.0 - wa - wb;
                let mut bary = [0.0; 3];
                for i in 0..3 {
                    bary[i] = (wa * corners[0][i] + wb * corners[1][i] + wc * corners[2][i]).max(0.0);
                }
                let sum: f64 = bary.iter().sum();
                let bary = bary.map(|x| x / sum);
                let site = Site::Face { face: f, bary };
                trial[j] = lik.values(cache, site);
                let l = lik.loglik(&trial);
                if l > best.1 {
                    best = (site, l, trial[j].clone());
                }
            }
        }
        let Site::Face { bary: c, .. } = best.0 else { break };
        // shrink the lattice triangle around the best point, clipped to the face
        for corner in corners.iter_mut() {
            let mut q = [0.0; 3];
            for i in 0..3 {
                q[i] = (c[i] + (corner[i] - c[i]) * 0.4).max(0.0);
            }
            let s: f64 = q.iter().sum();
            *corner = q.map(|x| x / s);
        }
    }
    best
}

fn argmax(x: &[f64]) -> usize {
    let mut b = 0;
    for i in 1..x.len() {
        if x[i] > x[b] {
            b = i;
        }
    }
    b
}

/// Faces around each vertex.
pub fn vertex_faces(net: &Network) -> Vec<Vec<usize>> {
    let mut v2f = vec![Vec::new(); net.n_nodes()];
    for (f, t) in net.faces.iter().enumerate() {
        for &v in t {
            v2f[v as usize].push(f);
        }
    }
    v2f
}

/// `ω_v(·)` and the gradients `∇ω_z(b)|_{z=v}` (in the tangent frame at `v`: the xy axes
/// for planar networks, the principal directions of the neighbourhood otherwise), by the
/// least-squares fit of `u ↦ ω_u(b)` over the one-ring of `v` on a TM network, the two-hop
/// neighbourhood on a UDG (a boundary neighbour `c` has `ω_c = δ_c`); one row solve per
/// neighbour.
pub fn gradients(hm: &HarmonicMeasure, v: usize) -> Result<(Vec<f64>, Vec<[f64; 2]>), WalksError> {
    let net = hm.network();
    let p0 = hm.row(v)?;
    let nb = net.boundary.len();
    // TM: the one-ring; UDG (no faces, ω irregular from node to node): the two-hop ring
    let mut nbrs: Vec<usize> = net.row(v).map(|(u, _)| u).collect();
    if net.faces.is_empty() {
        let mut set: std::collections::BTreeSet<usize> = nbrs.iter().copied().collect();
        for &u in &nbrs {
            if !net.is_boundary[u] {
                set.extend(net.row(u).map(|(x, _)| x));
            }
        }
        set.remove(&v);
        nbrs = set.into_iter().collect();
    }
    let x0 = net.positions[v];
    let offs: Vec<[f64; 3]> = nbrs.iter().map(|&u| sub(net.positions[u], x0)).collect();
    let (e1, e2) = tangent_frame(&offs);
    let d: Vec<[f64; 2]> = offs.iter().map(|o| [dot(*o, e1), dot(*o, e2)]).collect();
    // normal equations of the fit g · d_u ≈ ω_u − ω_v
    let mut a = [[0.0; 2]; 2];
    for q in &d {
        a[0][0] += q[0] * q[0];
        a[0][1] += q[0] * q[1];
        a[1][1] += q[1] * q[1];
    }
    a[1][0] = a[0][1];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    if !(det.abs() > 0.0) {
        return Err(WalksError::BadNode { node: v, why: "one-ring too degenerate for a gradient".into() });
    }
    let inv = [[a[1][1] / det, -a[0][1] / det], [-a[1][0] / det, a[0][0] / det]];
    let mut rhs = vec![[0.0f64; 2]; nb];
    for (q, &u) in d.iter().zip(&nbrs) {
        let pu: Vec<f64> = if net.is_boundary[u] {
            let mut r = vec![0.0; nb];
            r[net.local[u]] = 1.0;
            r
        } else {
            hm.row(u)?
        };
        for b in 0..nb {
            let dp = pu[b] - p0[b];
            rhs[b][0] += q[0] * dp;
            rhs[b][1] += q[1] * dp;
        }
    }
    let grads = rhs.iter().map(|r| [inv[0][0] * r[0] + inv[0][1] * r[1], inv[1][0] * r[0] + inv[1][1] * r[1]]).collect();
    Ok((p0, grads))
}

/// The Fisher information of `{ω_z}` at the interior node `v` (2×2, in an orthonormal
/// tangent frame at `v`: the xy axes for planar networks, the principal directions of the
/// one-ring otherwise) and `tr I⁻¹` (the Cramér–Rao bound on `E|ẑ − z|²` for one message),
/// from [`gradients`].
pub fn fisher(hm: &HarmonicMeasure, v: usize) -> Result<([[f64; 2]; 2], f64), WalksError> {
    let (p0, g) = gradients(hm, v)?;
    let nb = p0.len();
    let mut fi = [[0.0; 2]; 2];
    for b in 0..nb {
        if p0[b] <= 1e-300 {
            continue;
        }
        let g = g[b];
        for i in 0..2 {
            for j in 0..2 {
                fi[i][j] += g[i] * g[j] / p0[b];
            }
        }
    }
    let det = fi[0][0] * fi[1][1] - fi[0][1] * fi[1][0];
    let tr_inv = if det > 0.0 { (fi[0][0] + fi[1][1]) / det } else { f64::INFINITY };
    Ok((fi, tr_inv))
}

/// The Cramér–Rao bound on the RMS error for `n` messages: `sqrt(tr I⁻¹ / n)`.
pub fn crb_rms(tr_inv: f64, n: usize) -> f64 {
    (tr_inv / n as f64).sqrt()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Orthonormal tangent frame: xy when every offset is planar, else the two principal axes of
/// the offsets' covariance.
fn tangent_frame(offs: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    if offs.iter().all(|o| o[2] == 0.0) {
        return ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    }
    let mut c = nalgebra::Matrix3::<f64>::zeros();
    for o in offs {
        let v = nalgebra::Vector3::new(o[0], o[1], o[2]);
        c += v * v.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(c);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let col = |i: usize| {
        let v = eig.eigenvectors.column(i);
        [v[0], v[1], v[2]]
    };
    (col(idx[0]), col(idx[1]))
}

/// Euclidean distance.
pub fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = sub(a, b);
    dot(d, d).sqrt()
}
