//! The pencil's matrices as the solver holds them: validation, products, the shifted `L + sM`,
//! Rayleigh quotients.
use super::super::LinalgError;
use super::{dim_err, Mass};
use faer::sparse::SparseColMat;

pub(super) fn csc_parts(a: &SparseColMat<usize, f64>) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let a = a.as_ref();
    let n = a.ncols();
    let mut cp = Vec::with_capacity(n + 1);
    let mut ri = Vec::new();
    let mut va = Vec::new();
    cp.push(0);
    for j in 0..n {
        ri.extend_from_slice(a.row_idx_of_col_raw(j));
        va.extend_from_slice(a.val_of_col(j));
        cp.push(ri.len());
    }
    (cp, ri, va)
}

/// A symmetric matrix in CSC form for products (both triangles stored).
#[derive(Debug, Clone)]
pub(super) struct Csc {
    pub(super) n: usize,
    pub(super) cp: Vec<usize>,
    pub(super) ri: Vec<usize>,
    pub(super) va: Vec<f64>,
}

impl Csc {
    pub(super) fn from(a: &SparseColMat<usize, f64>) -> Csc {
        let (cp, ri, va) = csc_parts(a);
        Csc { n: a.ncols(), cp, ri, va }
    }
    pub(super) fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..self.n {
            let xj = x[j];
            if xj == 0.0 {
                continue;
            }
            for p in self.cp[j]..self.cp[j + 1] {
                y[self.ri[p]] += self.va[p] * xj;
            }
        }
    }
    pub(super) fn diag(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.n];
        for j in 0..self.n {
            for p in self.cp[j]..self.cp[j + 1] {
                if self.ri[p] == j {
                    d[j] += self.va[p];
                }
            }
        }
        d
    }
    pub(super) fn max_asymmetry(&self) -> (f64, f64) {
        // (max |a_ij - a_ji|, max |a_ij|) via a transposed copy
        let mut t: Vec<Vec<(usize, f64)>> = vec![Vec::new(); self.n];
        let mut amax: f64 = 0.0;
        for j in 0..self.n {
            for p in self.cp[j]..self.cp[j + 1] {
                t[self.ri[p]].push((j, self.va[p]));
                amax = amax.max(self.va[p].abs());
            }
        }
        let mut worst: f64 = 0.0;
        for j in 0..self.n {
            let mut col: Vec<(usize, f64)> = (self.cp[j]..self.cp[j + 1]).map(|p| (self.ri[p], self.va[p])).collect();
            col.sort_by_key(|e| e.0);
            let mut tr = t[j].clone();
            tr.sort_by_key(|e| e.0);
            let (mut a, mut b) = (0, 0);
            while a < col.len() || b < tr.len() {
                let ra = col.get(a).map(|e| e.0).unwrap_or(usize::MAX);
                let rb = tr.get(b).map(|e| e.0).unwrap_or(usize::MAX);
                if ra == rb {
                    worst = worst.max((col[a].1 - tr[b].1).abs());
                    a += 1;
                    b += 1;
                } else if ra < rb {
                    worst = worst.max(col[a].1.abs());
                    a += 1;
                } else {
                    worst = worst.max(tr[b].1.abs());
                    b += 1;
                }
            }
        }
        (worst, amax)
    }
}

/// The mass operator as used internally.
#[derive(Debug, Clone)]
pub(super) enum MassRep {
    Identity,
    Diagonal(Vec<f64>),
    Sparse(Csc),
}

impl MassRep {
    pub(super) fn mul(&self, x: &[f64], y: &mut [f64]) {
        match self {
            MassRep::Identity => y.copy_from_slice(x),
            MassRep::Diagonal(d) => {
                for i in 0..x.len() {
                    y[i] = d[i] * x[i];
                }
            }
            MassRep::Sparse(m) => m.mul(x, y),
        }
    }
    pub(super) fn trace(&self, n: usize) -> f64 {
        match self {
            MassRep::Identity => n as f64,
            MassRep::Diagonal(d) => d.iter().sum(),
            MassRep::Sparse(m) => m.diag().iter().sum(),
        }
    }
    /// Triplets of `M` (both triangles).
    pub(super) fn triplets(&self, n: usize) -> Vec<(usize, usize, f64)> {
        match self {
            MassRep::Identity => (0..n).map(|i| (i, i, 1.0)).collect(),
            MassRep::Diagonal(d) => d.iter().enumerate().map(|(i, &v)| (i, i, v)).collect(),
            MassRep::Sparse(m) => {
                let mut t = Vec::with_capacity(m.va.len());
                for j in 0..m.n {
                    for p in m.cp[j]..m.cp[j + 1] {
                        t.push((m.ri[p], j, m.va[p]));
                    }
                }
                t
            }
        }
    }
}

pub(super) fn validate(l: &SparseColMat<usize, f64>, mass: &Mass<'_>) -> Result<(Csc, MassRep), LinalgError> {
    let n = l.nrows();
    if l.ncols() != n {
        return Err(dim_err(format!("L is {}x{}, not square", n, l.ncols())));
    }
    let lc = Csc::from(l);
    if let Some(p) = lc.va.iter().position(|v| !v.is_finite()) {
        let j = lc.cp.partition_point(|&c| c <= p).saturating_sub(1);
        return Err(LinalgError::NonFinite(format!("L entry ({}, {j}) is {}", lc.ri[p], lc.va[p])));
    }
    let (asym, amax) = lc.max_asymmetry();
    if asym > 1e-12 * amax.max(f64::MIN_POSITIVE) {
        return Err(LinalgError::NotSymmetric(format!("L: max |L_ij - L_ji| = {asym:e} (max entry {amax:e})")));
    }
    let rep = match *mass {
        Mass::Identity => MassRep::Identity,
        Mass::Diagonal(d) => {
            if d.len() != n {
                return Err(dim_err(format!("diagonal mass has {} entries, L has {n} rows", d.len())));
            }
            if let Some(i) = d.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(LinalgError::NotPositiveDefinite(format!("mass entry {i} is {} (must be positive and finite)", d[i])));
            }
            MassRep::Diagonal(d.to_vec())
        }
        Mass::Sparse(m) => {
            if m.nrows() != n || m.ncols() != n {
                return Err(dim_err(format!("mass is {}x{}, L is {n}x{n}", m.nrows(), m.ncols())));
            }
            let mc = Csc::from(m);
            if let Some(p) = mc.va.iter().position(|v| !v.is_finite()) {
                let j = mc.cp.partition_point(|&c| c <= p).saturating_sub(1);
                return Err(LinalgError::NonFinite(format!("M entry ({}, {j}) is {}", mc.ri[p], mc.va[p])));
            }
            let (asym, amax) = mc.max_asymmetry();
            if asym > 1e-12 * amax.max(f64::MIN_POSITIVE) {
                return Err(LinalgError::NotSymmetric(format!("M: max |M_ij - M_ji| = {asym:e}")));
            }
            if let Some(i) = mc.diag().iter().position(|v| !(*v > 0.0)) {
                return Err(LinalgError::NotPositiveDefinite(format!("mass diagonal entry {i} is not positive")));
            }
            MassRep::Sparse(mc)
        }
    };
    Ok((lc, rep))
}

/// `A = L + s·M` as CSC (both triangles), by triplets.
pub(super) fn shifted(l: &Csc, m: &MassRep, s: f64) -> Result<SparseColMat<usize, f64>, LinalgError> {
    let n = l.n;
    let mut t = super::super::Triplets::with_capacity(n, n, l.va.len() + n);
    for j in 0..n {
        for p in l.cp[j]..l.cp[j + 1] {
            t.push(l.ri[p], j, l.va[p]);
        }
    }
    for (i, j, v) in m.triplets(n) {
        t.push(i, j, s * v);
    }
    t.to_csc()
}

/// A Cholesky factor `P A Pᵀ = R Rᵀ` with the half solves `R⁻¹`, `R⁻ᵀ` the operator needs.


/// Rayleigh quotient and M-normalisation of `x` in place; returns `xᵀLx / xᵀMx`.
pub(super) fn rayleigh_normalise(l: &Csc, m: &MassRep, x: &mut [f64]) -> Result<f64, LinalgError> {
    let n = x.len();
    let mut t = vec![0.0; n];
    m.mul(x, &mut t);
    let xm: f64 = x.iter().zip(&t).map(|(a, b)| a * b).sum();
    l.mul(x, &mut t);
    let xl: f64 = x.iter().zip(&t).map(|(a, b)| a * b).sum();
    if !(xm > 0.0 && xm.is_finite() && xl.is_finite()) {
        return Err(LinalgError::NonFinite(format!("an eigenvector has M-norm² {xm} and energy {xl}")));
    }
    let s = 1.0 / xm.sqrt();
    x.iter_mut().for_each(|v| *v *= s);
    Ok(xl / xm)
}
