//! The exact discrete harmonic measure (§5.3.5): `ω_v(b)` = probability that the walk from
//! interior node `v` first reaches the boundary at `b`.
//!
//! With `P = D⁻¹W` and boundary nodes absorbing, `h_b(v) = ω_v(b)` is the solution of
//! `h(v) = Σ_u P_vu h(u)` (interior `v`), `h = δ_b` on the boundary. Multiplying by `D`:
//! `(D − W)_II h_I = W_Ib`, so the interior-by-boundary matrix is `H = L_II⁻¹ W_IB` with
//! `L = D − W`. `W` is symmetric, hence so is `L_II` (symmetric positive definite when every
//! interior node reaches the boundary — which [`Network`] guarantees), although `P` is not:
//!
//! * one column `h_b` (all sources, one boundary node) = one solve `L_II x = W_Ib`;
//! * one row `ω_v(·)` (one source) = `e_vᵀ L_II⁻¹ W_IB = xᵀ W_IB` with `L_IIᵀ x = L_II x = e_v`:
//!   one solve of the transposed system, then `ω_v(b) = Σ_{u ∈ I} x_u w_ub`.
//!
//! One sparse Cholesky factorization ([`crate::linalg::SparseCholesky`]) serves every solve.
use super::{Network, WalksError};
use crate::linalg::{SparseCholesky, Triplets};
use crate::report::{CheckPolicy, Report};

/// Parameters of the checked harmonic-measure computations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicMeasureParams {
    /// Gate (default) or lenient.
    pub policy: CheckPolicy,
    /// Tolerance of `Σ_b ω_v(b) = 1`, `ω ≥ 0` per row (dimensionless).
    pub sum_tolerance: f64,
    /// When set, also check the reproduction of linear functions (Thm 5.12; only for cotangent
    /// weights on a planar Delaunay mesh), with this tolerance relative to the domain diameter.
    pub linear_reproduction: Option<f64>,
}

/// Why [`HarmonicMeasureParams::sum_tolerance`] defaults to 1e-9.
pub const SUM_TOLERANCE_REASON: &str = "each solve is refined to a relative residual below 1e-10 (linalg::SolveOptions); the row sum of L_II^-1 W_IB deviates from 1 by at most cond(L_II) times that, and cond(L_II) = O(N) for a walk network: 1e-9 covers N up to ~10 000 at the refinement target, measured deviations are ~1e-14";

impl Default for HarmonicMeasureParams {
    fn default() -> Self {
        HarmonicMeasureParams { policy: CheckPolicy::Gate, sum_tolerance: 1e-9, linear_reproduction: None }
    }
}

/// The factorization of `L_II` of a network, ready for row / column solves.
pub struct HarmonicMeasure<'a> {
    net: &'a Network,
    chol: SparseCholesky,
    /// Seconds spent in assembly + factorization.
    pub factor_seconds: f64,
}

impl std::fmt::Debug for HarmonicMeasure<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "HarmonicMeasure {{ interior: {}, boundary: {} }}", self.net.interior.len(), self.net.boundary.len())
    }
}

impl<'a> HarmonicMeasure<'a> {
    /// Assemble `L_II` (`L_vv = d_v`, `L_vu = −w_vu` for interior `u`) and factor it once.
    pub fn new(net: &'a Network) -> Result<HarmonicMeasure<'a>, WalksError> {
        let t0 = std::time::Instant::now();
        let ni = net.interior.len();
        let mut t = Triplets::with_capacity(ni, ni, net.neighbors.len() + ni);
        for (i, &v) in net.interior.iter().enumerate() {
            let mut d = 0.0;
            for (u, w) in net.row(v) {
                d += w;
                if !net.is_boundary[u] {
                    t.push(i, net.local[u], -w);
                }
            }
            t.push(i, i, d);
        }
        let a = t.to_csc()?;
        let chol = SparseCholesky::new(&a)?;
        Ok(HarmonicMeasure { net, chol, factor_seconds: t0.elapsed().as_secs_f64() })
    }

    /// The network.
    pub fn network(&self) -> &Network {
        self.net
    }

    /// `ω_v(·)` over the boundary nodes (in [`Network::boundary`] order) of the interior node
    /// `v` (node id): one solve of the transposed system. Unchecked; see [`Self::source`].
    pub fn row(&self, v: usize) -> Result<Vec<f64>, WalksError> {
        let net = self.net;
        if v >= net.n_nodes() || net.is_boundary[v] {
            return Err(WalksError::BadNode { node: v, why: "a source must be an interior node".into() });
        }
        let mut e = vec![0.0; net.interior.len()];
        e[net.local[v]] = 1.0;
        let x = self.chol.solve(&e)?.x;
        Ok(self.apply_w_ib(&x))
    }

    /// `ω_z(·)` at a point inside face `f` of a TM network with barycentric coordinates
    /// `bary`: the linear interpolation `Σ_i λ_i ω_{v_i}(·)` of the corner rows, a boundary
    /// corner `c` contributing `δ_c` (its walk stops at once). Three solves at most.
    pub fn row_at(&self, f: usize, bary: [f64; 3]) -> Result<Vec<f64>, WalksError> {
        let net = self.net;
        let t = *net.faces.get(f).ok_or_else(|| WalksError::BadNode { node: f, why: "face index out of range (or not a TM network)".into() })?;
        let mut out = vec![0.0; net.boundary.len()];
        for k in 0..3 {
            let v = t[k] as usize;
            if bary[k] == 0.0 {
                continue;
            }
            if net.is_boundary[v] {
                out[net.local[v]] += bary[k];
            } else {
                for (o, r) in out.iter_mut().zip(self.row(v)?) {
                    *o += bary[k] * r;
                }
            }
        }
        Ok(out)
    }

    /// The discrete harmonic extension of boundary values `g` (in [`Network::boundary`]
    /// order) for this network's walk: `f_I = L_II⁻¹ W_IB g`, i.e. `f(v) = Σ_b ω_v(b) g(b)`
    /// (the expected value of `g` at the exit), over interior nodes ([`Network::interior`]
    /// order). One solve.
    pub fn harmonic_extension(&self, g: &[f64]) -> Result<Vec<f64>, WalksError> {
        let net = self.net;
        if g.len() != net.boundary.len() {
            return Err(WalksError::BadParameter { name: "boundary values".into(), value: g.len() as f64, why: format!("need one per boundary node ({})", net.boundary.len()) });
        }
        let mut rhs = vec![0.0; net.interior.len()];
        for (k, &b) in net.boundary.iter().enumerate() {
            for (u, w) in net.row(b) {
                if !net.is_boundary[u] {
                    rhs[net.local[u]] += w * g[k];
                }
            }
        }
        Ok(self.chol.solve(&rhs)?.x)
    }

    /// `xᵀ W_IB` for an interior vector `x`.
    fn apply_w_ib(&self, x: &[f64]) -> Vec<f64> {
        let net = self.net;
        net.boundary
            .iter()
            .map(|&b| {
                let mut s = 0.0;
                for (u, w) in net.row(b) {
                    if !net.is_boundary[u] {
                        s += x[net.local[u]] * w;
                    }
                }
                s
            })
            .collect()
    }

    /// Checked single-source exit distribution: the row and a report with the
    /// `harmonic_measure_rows` check (gated by `params.policy`).
    pub fn source(&self, v: usize, params: &HarmonicMeasureParams) -> Result<(Vec<f64>, Report), WalksError> {
        let row = self.row(v)?;
        let mut report = Report::new("harmonic_measure_source");
        report.time("factor", self.factor_seconds);
        report.push_check(verify::harmonic_measure::exit_distributions(std::slice::from_ref(&row), params.sum_tolerance).because(SUM_TOLERANCE_REASON));
        report.lenient = params.policy == CheckPolicy::Lenient;
        let row = report.gate(row, params.policy).map_err(WalksError::CheckFailed)?;
        Ok((row, report))
    }

    /// Columns `h_b` (over interior nodes, [`Network::interior`] order) for the boundary
    /// indices `bs` (positions in [`Network::boundary`]): one solve each, batched.
    pub fn columns(&self, bs: &[usize]) -> Result<Vec<Vec<f64>>, WalksError> {
        let net = self.net;
        let ni = net.interior.len();
        let mut rhs = Vec::with_capacity(bs.len());
        for &k in bs {
            let b = *net.boundary.get(k).ok_or_else(|| WalksError::BadNode { node: k, why: format!("boundary index {k} out of range ({} boundary nodes)", net.boundary.len()) })?;
            let mut r = vec![0.0; ni];
            for (u, w) in net.row(b) {
                if !net.is_boundary[u] {
                    r[net.local[u]] += w;
                }
            }
            rhs.push(r);
        }
        let mut out = Vec::with_capacity(bs.len());
        // moderate batches keep the dense right-hand-side block small
        for chunk in rhs.chunks(64) {
            for s in self.chol.solve_many(chunk)? {
                out.push(s.x);
            }
        }
        Ok(out)
    }

    /// The full interior-by-boundary matrix as rows `ω_v(·)` (one per interior node, in
    /// [`Network::interior`] order), one solve per boundary node, with the checks: every row a
    /// probability vector, and (when asked) linear reproduction. Gated by `params.policy`.
    pub fn matrix(&self, params: &HarmonicMeasureParams) -> Result<(Vec<Vec<f64>>, Report), WalksError> {
        let net = self.net;
        let mut report = Report::new("harmonic_measure_matrix");
        report.time("factor", self.factor_seconds);
        let all: Vec<usize> = (0..net.boundary.len()).collect();
        let cols = report.timed("solve", || self.columns(&all))?;
        let ni = net.interior.len();
        let nb = net.boundary.len();
        let mut rows = vec![vec![0.0; nb]; ni];
        for (k, c) in cols.iter().enumerate() {
            for i in 0..ni {
                rows[i][k] = c[i];
            }
        }
        report.push_check(verify::harmonic_measure::exit_distributions(&rows, params.sum_tolerance).because(SUM_TOLERANCE_REASON));
        if let Some(tol) = params.linear_reproduction {
            let bpos: Vec<[f64; 3]> = net.boundary.iter().map(|&b| net.positions[b]).collect();
            let spos: Vec<[f64; 3]> = net.interior.iter().map(|&v| net.positions[v]).collect();
            let diam = diameter(&net.positions);
            report.push_check(
                verify::harmonic_measure::linear_reproduction(&bpos, &rows, &spos, tol * diam)
                    .because("Thm 5.12: on a planar Delaunay mesh with cotangent weights the coordinates are discrete-harmonic, so the exit distribution reproduces them exactly; only rounding of the solves (relative residual ≤ 1e-10 times cond(L_II)) remains"),
            );
        }
        report.lenient = params.policy == CheckPolicy::Lenient;
        let rows = report.gate(rows, params.policy).map_err(WalksError::CheckFailed)?;
        Ok((rows, report))
    }
}

/// Largest coordinate extent (bounding-box diagonal) of the points.
pub fn diameter(p: &[[f64; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for q in p {
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
}

/// Barycentric coordinates of `(x, y)` in the triangle `p` projected to the xy plane (`None`
/// when the projection is degenerate); negative entries mean outside.
pub(crate) fn barycentric_xy(p: [[f64; 3]; 3], x: f64, y: f64) -> Option<[f64; 3]> {
    let det = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
    if det == 0.0 {
        return None;
    }
    let l1 = ((x - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (y - p[0][1])) / det;
    let l2 = ((p[1][0] - p[0][0]) * (y - p[0][1]) - (x - p[0][0]) * (p[1][1] - p[0][1])) / det;
    Some([1.0 - l1 - l2, l1, l2])
}

/// The face of a planar TM network containing `(x, y)` and its barycentric coordinates
/// (projection to the xy plane; linear search). `None` outside every face.
pub fn locate(net: &Network, x: f64, y: f64) -> Option<(usize, [f64; 3])> {
    let mut best: Option<(usize, [f64; 3], f64)> = None;
    for (f, t) in net.faces.iter().enumerate() {
        let Some(l) = barycentric_xy(t.map(|v| net.positions[v as usize]), x, y) else {
            continue;
        };
        let m = l.iter().cloned().fold(f64::INFINITY, f64::min);
        if best.as_ref().is_none_or(|b| m > b.2) {
            best = Some((f, l, m));
        }
    }
    best.filter(|b| b.2 >= -1e-12).map(|b| (b.0, b.1.map(|v| v.max(0.0))))
}
