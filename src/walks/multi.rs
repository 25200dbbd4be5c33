//! ALG2 beyond one source (§5.4.3): a source moving on a line, the Cramér–Rao bound of `k`
//! indistinguishable sources, and the chapter's two-source grid experiment (§5.5, Fig. 46).
//!
//! * Moving source: message `i` (in the order received) leaves `z_i = z₀ + i ε e^{iθ}`
//!   (`ε` known); the MLE maximizes `Σ_i log ω_{z_i}(b_i)` over the three real parameters
//!   `(z₀, θ)`: a grid start (every interior node × 36 directions), then Nelder–Mead.
//!   `ω_z` at a point is the linear interpolation of the corner rows inside the face that
//!   contains `z` ([`FaceLocator`]; planar TM networks only).
//! * Bound of the line: `I = Σ_i J_iᵀ I(z_i) J_i`, `J_i = ∂z_i/∂(x₀, y₀, θ)`, `I(z)` the
//!   one-message Fisher information at the node nearest `z_i`; `CRB(z₀) = sqrt(tr [I⁻¹]_{z₀})`,
//!   `CRB(θ) = sqrt([I⁻¹]_{θθ})`.
//! * `k` sources: the one-message law is the mixture `ω = (1/k) Σ_j ω_{z_j}`; its Fisher
//!   information is the `2k × 2k` matrix `I_{jl} = Σ_b ∇ω_{z_j}(b) ∇ω_{z_l}(b)ᵀ / (k² ω(b))`,
//!   and the bound on the per-source RMS error for `N` messages is `sqrt(tr I⁻¹ / (k N))`.
//! * Two-source grid (the chapter's Fig. 46): candidate sources at the centres of an `n × n`
//!   grid over the bounding box (those inside the domain); the estimate is the candidate pair
//!   maximizing the likelihood of the pooled counts under the exact mixture — the chapter
//!   compares simulated reference distributions by a p-value, the exact likelihood is the
//!   same decision without reference noise.
use super::harmonic_measure::HarmonicMeasure;
use super::localize::{gradients, ColumnCache};
use super::{Network, WalksError};

/// Point location in a planar TM network: a bucket grid over the xy bounding box.
#[derive(Debug, Clone)]
pub struct FaceLocator {
    lo: [f64; 2],
    cell: f64,
    dims: [usize; 2],
    buckets: Vec<Vec<u32>>,
}

impl FaceLocator {
    /// Buckets of about one face each. Errors for a network without faces (a UDG).
    pub fn new(net: &Network) -> Result<FaceLocator, WalksError> {
        FaceLocator::from_parts(&net.positions, &net.faces)
    }

    /// The same over explicit positions (xy used) and triangles.
    pub fn from_parts(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<FaceLocator, WalksError> {
        if faces.is_empty() {
            return Err(WalksError::BadParameter { name: "network".into(), value: 0.0, why: "point location needs a TM network (faces)".into() });
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in positions {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let nf = faces.len() as f64;
        let area = ((hi[0] - lo[0]) * (hi[1] - lo[1])).max(1e-300);
        let cell = (area / nf).sqrt().max(1e-12);
        let dims = [((hi[0] - lo[0]) / cell).ceil().max(1.0) as usize, ((hi[1] - lo[1]) / cell).ceil().max(1.0) as usize];
        let mut buckets = vec![Vec::new(); dims[0] * dims[1]];
        for (f, t) in faces.iter().enumerate() {
            let (mut a, mut b) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for &v in t {
                let p = positions[v as usize];
                for k in 0..2 {
                    a[k] = a[k].min(p[k]);
                    b[k] = b[k].max(p[k]);
                }
            }
            let i0 = (((a[0] - lo[0]) / cell).floor().max(0.0) as usize).min(dims[0] - 1);
            let i1 = (((b[0] - lo[0]) / cell).floor().max(0.0) as usize).min(dims[0] - 1);
            let j0 = (((a[1] - lo[1]) / cell).floor().max(0.0) as usize).min(dims[1] - 1);
            let j1 = (((b[1] - lo[1]) / cell).floor().max(0.0) as usize).min(dims[1] - 1);
            for i in i0..=i1 {
                for j in j0..=j1 {
                    buckets[j * dims[0] + i].push(f as u32);
                }
            }
        }
        Ok(FaceLocator { lo, cell, dims, buckets })
    }

    /// The face containing `(x, y)` (xy projection) and its barycentric coordinates, or `None`
    /// outside the mesh.
    pub fn locate(&self, net: &Network, x: f64, y: f64) -> Option<(usize, [f64; 3])> {
        self.locate_in(&net.positions, &net.faces, x, y)
    }

    /// [`Self::locate`] over the positions and triangles given to [`Self::from_parts`].
    pub fn locate_in(&self, positions: &[[f64; 3]], faces: &[[u32; 3]], x: f64, y: f64) -> Option<(usize, [f64; 3])> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let i = ((x - self.lo[0]) / self.cell).floor();
        let j = ((y - self.lo[1]) / self.cell).floor();
        if i < 0.0 || j < 0.0 || i >= self.dims[0] as f64 || j >= self.dims[1] as f64 {
            return None;
        }
        let mut best: Option<(usize, [f64; 3], f64)> = None;
        for &f in &self.buckets[j as usize * self.dims[0] + i as usize] {
            let t = faces[f as usize];
            let Some(l) = super::harmonic_measure::barycentric_xy(t.map(|v| positions[v as usize]), x, y) else {
                continue;
            };
            let m = l.iter().cloned().fold(f64::INFINITY, f64::min);
            if best.as_ref().is_none_or(|b| m > b.2) {
                best = Some((f as usize, l, m));
            }
        }
        best.filter(|b| b.2 >= -1e-12).map(|b| {
            let l = b.1.map(|v| v.max(0.0));
            let s: f64 = l.iter().sum();
            (b.0, l.map(|v| v / s))
        })
    }
}

/// `ω_z(b)` for the hit boundary indices `bs` (columns in `cache`) at the point `(x, y)`;
/// `None` outside the mesh.
fn values_at(net: &Network, loc: &FaceLocator, cache: &ColumnCache, bs: &[usize], x: f64, y: f64) -> Option<Vec<f64>> {
    let (f, bary) = loc.locate(net, x, y)?;
    let t = net.faces[f];
    Some(
        bs.iter()
            .map(|&b| {
                (0..3)
                    .map(|i| {
                        let v = t[i] as usize;
                        let w = if net.is_boundary[v] { if net.local[v] == b { 1.0 } else { 0.0 } } else { cache.column(b)[net.local[v]] };
                        bary[i] * w
                    })
                    .sum()
            })
            .collect(),
    )
}

/// The result of [`mle_line`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LineFit {
    /// Estimated initial position `z₀` (xy).
    pub z0: [f64; 2],
    /// Estimated direction `θ` (radians, in `(−π, π]`).
    pub theta: f64,
    /// `Σ_i log ω_{z_i}(b_i)` at the estimate.
    pub log_likelihood: f64,
    /// Column solves used.
    pub solves: usize,
}

fn line_loglik(net: &Network, loc: &FaceLocator, cache: &ColumnCache, hits: &[usize], eps: f64, p: [f64; 3]) -> f64 {
    let (c, s) = (p[2].cos(), p[2].sin());
    let mut l = 0.0;
    for (i, &b) in hits.iter().enumerate() {
        let (x, y) = (p[0] + i as f64 * eps * c, p[1] + i as f64 * eps * s);
        match values_at(net, loc, cache, &[b], x, y) {
            Some(v) if v[0] > 0.0 => l += v[0].ln(),
            _ => return f64::NEG_INFINITY,
        }
    }
    l
}

/// ALG2 for a source moving on a line: `hits[i]` is the boundary index (in
/// [`Network::boundary`] order) hit by message `i`, sent from `z₀ + i ε e^{iθ}`; estimates
/// `(z₀, θ)` with `ε` known. Planar TM networks only (typed error otherwise).
pub fn mle_line(hm: &HarmonicMeasure, hits: &[usize], eps: f64, cache: &mut ColumnCache) -> Result<LineFit, WalksError> {
    let net = hm.network();
    if hits.is_empty() {
        return Err(WalksError::BadHits("no message was received".into()));
    }
    if let Some(&b) = hits.iter().find(|&&b| b >= net.boundary.len()) {
        return Err(WalksError::BadHits(format!("boundary index {b} out of range ({} boundary nodes)", net.boundary.len())));
    }
    if !(eps.is_finite() && eps >= 0.0) {
        return Err(WalksError::BadParameter { name: "spacing".into(), value: eps, why: "must be finite and non-negative".into() });
    }
    if net.positions.iter().any(|p| p[2] != 0.0) {
        return Err(WalksError::BadParameter { name: "network".into(), value: 0.0, why: "the moving-source MLE needs a planar TM network".into() });
    }
    let loc = FaceLocator::new(net)?;
    let before = cache.solves;
    let mut bs: Vec<usize> = hits.to_vec();
    bs.sort_unstable();
    bs.dedup();
    cache.ensure(hm, &bs)?;
    // grid start: every interior node x 36 directions
    let mut best = ([0.0; 3], f64::NEG_INFINITY);
    for &v in &net.interior {
        let p = net.positions[v];
        for d in 0..36 {
            let th = -std::f64::consts::PI + (d as f64 + 0.5) * std::f64::consts::PI / 18.0;
            let q = [p[0], p[1], th];
            let l = line_loglik(net, &loc, cache, hits, eps, q);
            if l > best.1 {
                best = (q, l);
            }
        }
    }
    if !best.1.is_finite() {
        return Err(WalksError::BadHits("no line inside the domain explains the hits".into()));
    }
    // Nelder-Mead on (x0, y0, theta) from the grid start
    let h = (net.positions.len() as f64).sqrt().recip() * 2.0;
    let f = |q: [f64; 3]| -line_loglik(net, &loc, cache, hits, eps, q);
    let (q, fq) = nelder_mead(f, best.0, [h, h, std::f64::consts::PI / 36.0], 400);
    let (q, l) = if -fq > best.1 { (q, -fq) } else { best };
    let theta = (q[2] + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    Ok(LineFit { z0: [q[0], q[1]], theta, log_likelihood: l, solves: cache.solves - before })
}

/// Nelder–Mead minimization in 3 dimensions (standard coefficients), deterministic.
fn nelder_mead(f: impl Fn([f64; 3]) -> f64, x0: [f64; 3], step: [f64; 3], iters: usize) -> ([f64; 3], f64) {
    let mut s: Vec<([f64; 3], f64)> = vec![(x0, f(x0))];
    for k in 0..3 {
        let mut x = x0;
        x[k] += step[k];
        s.push((x, f(x)));
    }
    let fin = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    for _ in 0..iters {
        s.sort_by(|a, b| fin(a.1).total_cmp(&fin(b.1)));
        let mut c = [0.0; 3];
        for p in &s[..3] {
            for k in 0..3 {
                c[k] += p.0[k] / 3.0;
            }
        }
        let lin = |t: f64| {
            let mut x = [0.0; 3];
            for k in 0..3 {
                x[k] = c[k] + t * (s[3].0[k] - c[k]);
            }
            x
        };
        let xr = lin(-1.0);
        let fr = fin(f(xr));
        if fr < s[0].1 {
            let xe = lin(-2.0);
            let fe = fin(f(xe));
            s[3] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < s[2].1 {
            s[3] = (xr, fr);
        } else {
            let xc = lin(0.5);
            let fc = fin(f(xc));
            if fc < s[3].1 {
                s[3] = (xc, fc);
            } else {
                let b = s[0].0;
                for p in s.iter_mut().skip(1) {
                    for k in 0..3 {
                        p.0[k] = b[k] + 0.5 * (p.0[k] - b[k]);
                    }
                    p.1 = fin(f(p.0));
                }
            }
        }
        let spread = (s[3].1 - s[0].1).abs();
        if spread.is_finite() && spread < 1e-10 {
            break;
        }
    }
    s.sort_by(|a, b| fin(a.1).total_cmp(&fin(b.1)));
    s[0]
}

fn nearest_interior(net: &Network, x: f64, y: f64) -> usize {
    let mut best = (net.interior[0], f64::INFINITY);
    for &v in &net.interior {
        let p = net.positions[v];
        let d = (p[0] - x).powi(2) + (p[1] - y).powi(2);
        if d < best.1 {
            best = (v, d);
        }
    }
    best.0
}

/// Inverse of a small symmetric positive definite matrix (Cholesky); `None` when singular.
fn spd_inverse(a: &nalgebra::DMatrix<f64>) -> Option<nalgebra::DMatrix<f64>> {
    nalgebra::Cholesky::new(a.clone()).map(|c| c.inverse())
}

/// The Cramér–Rao bounds of the moving source `(z₀, θ)` with `n` messages at spacing `eps`:
/// `(CRB on |ẑ₀ − z₀| RMS, CRB on θ RMS)`. The one-message information at `z_i` is taken at
/// the interior node nearest `z_i` ([`gradients`]); infinite when the information is
/// singular.
pub fn crb_line(hm: &HarmonicMeasure, z0: [f64; 2], theta: f64, eps: f64, n: usize) -> Result<(f64, f64), WalksError> {
    let net = hm.network();
    let mut info = nalgebra::DMatrix::<f64>::zeros(3, 3);
    let mut memo: std::collections::BTreeMap<usize, [[f64; 2]; 2]> = std::collections::BTreeMap::new();
    for i in 0..n {
        let (x, y) = (z0[0] + i as f64 * eps * theta.cos(), z0[1] + i as f64 * eps * theta.sin());
        let v = nearest_interior(net, x, y);
        let fi = match memo.get(&v) {
            Some(f) => *f,
            None => {
                let f = super::localize::fisher(hm, v)?.0;
                memo.insert(v, f);
                f
            }
        };
        let s = i as f64 * eps;
        let j = [[1.0, 0.0, -s * theta.sin()], [0.0, 1.0, s * theta.cos()]];
        for a in 0..3 {
            for b in 0..3 {
                let mut acc = 0.0;
                for p in 0..2 {
                    for q in 0..2 {
                        acc += j[p][a] * fi[p][q] * j[q][b];
                    }
                }
                info[(a, b)] += acc;
            }
        }
    }
    Ok(match spd_inverse(&info) {
        Some(inv) => ((inv[(0, 0)] + inv[(1, 1)]).max(0.0).sqrt(), inv[(2, 2)].max(0.0).sqrt()),
        None => (f64::INFINITY, f64::INFINITY),
    })
}

/// The Cramér–Rao bound on the per-source RMS error of `k = sources.len()` indistinguishable
/// sources (interior node ids, equal shares) for `n` pooled messages: `sqrt(tr I⁻¹ / (k n))`
/// with the `2k × 2k` Fisher information of the mixture. Infinite when singular (e.g. two
/// coincident sources).
pub fn crb_mixture(hm: &HarmonicMeasure, sources: &[usize], n: usize) -> Result<f64, WalksError> {
    let k = sources.len();
    if k == 0 || n == 0 {
        return Err(WalksError::BadParameter { name: "sources".into(), value: k as f64, why: "need at least one source and one message".into() });
    }
    let g: Vec<(Vec<f64>, Vec<[f64; 2]>)> = sources.iter().map(|&v| gradients(hm, v)).collect::<Result<_, _>>()?;
    let nb = g[0].0.len();
    let kf = k as f64;
    let mut info = nalgebra::DMatrix::<f64>::zeros(2 * k, 2 * k);
    for b in 0..nb {
        let w: f64 = g.iter().map(|x| x.0[b]).sum::<f64>() / kf;
        if w <= 1e-300 {
            continue;
        }
        for j in 0..k {
            for l in 0..k {
                for p in 0..2 {
                    for q in 0..2 {
                        info[(2 * j + p, 2 * l + q)] += g[j].1[b][p] * g[l].1[b][q] / (kf * kf * w);
                    }
                }
            }
        }
    }
    Ok(match spd_inverse(&info) {
        Some(inv) => (inv.trace().max(0.0) / (kf * n as f64)).sqrt(),
        None => f64::INFINITY,
    })
}

/// The candidate sources of the two-source grid experiment: centres of the `n × n` grid over
/// the xy bounding box of the network that lie inside a face (TM), with the corner rows
/// interpolated: `(position, ω at that point)`.
pub fn grid_candidates(hm: &HarmonicMeasure, n: usize) -> Result<Vec<([f64; 3], Vec<f64>)>, WalksError> {
    let net = hm.network();
    let loc = FaceLocator::new(net)?;
    if n == 0 {
        return Err(WalksError::BadParameter { name: "grid".into(), value: 0.0, why: "need at least one grid cell".into() });
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &net.positions {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut out = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let x = lo[0] + (i as f64 + 0.5) * (hi[0] - lo[0]) / n as f64;
            let y = lo[1] + (j as f64 + 0.5) * (hi[1] - lo[1]) / n as f64;
            if let Some((f, bary)) = loc.locate(net, x, y) {
                // keep candidates whose face has an interior corner (a point on the boundary
                // would emit nothing but its own node)
                if net.faces[f].iter().all(|&v| net.is_boundary[v as usize]) {
                    continue;
                }
                let row = hm.row_at(f, bary)?;
                let t = net.faces[f];
                let mut p = [0.0; 3];
                for c in 0..3 {
                    for d in 0..3 {
                        p[d] += bary[c] * net.positions[t[c] as usize][d];
                    }
                }
                out.push((p, row));
            }
        }
    }
    Ok(out)
}

/// The two-source grid decision: the candidate pair `(i, j)`, `i ≤ j`, maximizing
/// `Σ_b n_b log((ω_i(b) + ω_j(b))/2)` over pooled `counts`; returns `(i, j, log-likelihood)`.
pub fn best_pair(candidates: &[([f64; 3], Vec<f64>)], counts: &[u64]) -> Result<(usize, usize, f64), WalksError> {
    let hits: Vec<(usize, f64)> = counts.iter().enumerate().filter(|(_, &c)| c > 0).map(|(b, &c)| (b, c as f64)).collect();
    if hits.is_empty() {
        return Err(WalksError::BadHits("no message was received".into()));
    }
    if candidates.is_empty() {
        return Err(WalksError::BadParameter { name: "grid".into(), value: 0.0, why: "no grid candidate inside the domain".into() });
    }
    if let Some(c) = candidates.iter().find(|c| c.1.len() != counts.len()) {
        return Err(WalksError::BadHits(format!("{} counts for candidate rows of {} boundary nodes", counts.len(), c.1.len())));
    }
    let vals: Vec<Vec<f64>> = candidates.iter().map(|c| hits.iter().map(|&(b, _)| c.1[b].max(0.0)).collect()).collect();
    let mut best = (0usize, 0usize, f64::NEG_INFINITY);
    for i in 0..vals.len() {
        for j in i..vals.len() {
            let mut l = 0.0;
            for (h, &(_, n)) in hits.iter().enumerate() {
                let p = 0.5 * (vals[i][h] + vals[j][h]);
                if p <= 0.0 {
                    l = f64::NEG_INFINITY;
                    break;
                }
                l += n * p.ln();
            }
            if l > best.2 {
                best = (i, j, l);
            }
        }
    }
    Ok(best)
}
