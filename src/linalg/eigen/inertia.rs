//! Eigenvalue counts by Sylvester's law of inertia (`L D Lᵀ` of `L − τM`).

use super::super::LinalgError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, simplicial, supernodal, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering};
use faer::sparse::{SparseColMat, SparseColMatRef};
use faer::{Par, Side};
use super::pencil::{shifted, validate, Csc, MassRep};
use super::{InertiaCount, Mass};

/// Sylvester's law of inertia: the number of eigenvalues of `L φ = λ M φ` below `tau` equals
/// the number of negative pivots of any congruence `L − τM = P ᵀ X D Xᵀ P`; computed with
/// faer's sparse `L D Lᵀ` (no pivoting, no dynamic regularisation) on the AMD ordering.
pub fn inertia_below_pencil(l: &SparseColMat<usize, f64>, mass: Mass<'_>, tau: f64) -> Result<InertiaCount, LinalgError> {
    let (lc, mrep) = validate(l, &mass)?;
    inertia_below(&lc, &mrep, tau)
}

pub(super) fn inertia_below(lc: &Csc, mrep: &MassRep, tau: f64) -> Result<InertiaCount, LinalgError> {
    inertia_below_reusing(lc, mrep, tau, None)
}

/// As [`inertia_below`], reusing the symbolic analysis (AMD ordering, elimination tree,
/// supernodes) of the shift-invert factor when `L − τM` has exactly the pattern it was computed
/// for (`reuse = (symbolic, column pointers, row indices)` of the factored `L + σM`; the same
/// triplets with other values, so the patterns agree unless an entry cancelled). The count does
/// not depend on the ordering (Sylvester: any congruence); only the work is saved.
pub(super) fn inertia_below_reusing(
    lc: &Csc,
    mrep: &MassRep,
    tau: f64,
    reuse: Option<(&SymbolicCholesky<usize>, &[usize], &[usize])>,
) -> Result<InertiaCount, LinalgError> {
    let n = lc.n;
    let a = shifted(lc, mrep, -tau)?;
    let same_pattern = |cp: &[usize], ri: &[usize]| {
        let ar = a.as_ref();
        cp.len() == n + 1 && (0..n).all(|j| ar.row_idx_of_col_raw(j) == &ri[cp[j]..cp[j + 1]])
    };
    let owned;
    let symbolic = match reuse {
        Some((sym, cp, ri)) if same_pattern(cp, ri) => sym,
        _ => {
            owned = factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, Default::default())
                .map_err(|e| LinalgError::Solver(format!("symbolic LDLT failed: {e:?}")))?;
            &owned
        }
    };
    let mut values = vec![0.0; symbolic.len_val()];
    let req = symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default());
    let mut buf = MemBuffer::try_new(req).map_err(|_| LinalgError::Solver("out of memory for the LDLT workspace".into()))?;
    symbolic
        .factorize_numeric_ldlt::<f64>(
            &mut values,
            a.as_ref(),
            Side::Lower,
            LdltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(|e| LinalgError::Solver(format!("LDLT of L - tau M failed: {e:?}")))?;
    // the pivots D, in elimination order
    let mut d = Vec::with_capacity(n);
    match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            let f = SparseColMatRef::<'_, usize, f64>::new(s.factor(), &values);
            for j in 0..n {
                let rows = f.row_idx_of_col_raw(j);
                let vals = f.val_of_col(j);
                let pos = rows.iter().position(|&r| r == j).ok_or_else(|| LinalgError::Solver(format!("no pivot in column {j}")))?;
                d.push(vals[pos]);
            }
            let _ = simplicial::SimplicialLdltRef::<'_, usize, f64>::new(s, &values);
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            let f = supernodal::SupernodalLdltRef::<'_, usize, f64>::new(s, &values);
            for sn in 0..s.n_supernodes() {
                let node = f.supernode(sn);
                let m = node.val();
                for c in 0..m.ncols() {
                    d.push(m[(c, c)]);
                }
            }
        }
    }
    if d.len() != n || d.iter().any(|v| !v.is_finite()) {
        return Err(LinalgError::Solver(format!("LDLT of L - tau M gave {} pivots (n = {n}) or a non-finite pivot", d.len())));
    }
    // diagonal of A in elimination order, for the relative pivot size
    let adiag = {
        let mut ad = vec![0.0; n];
        let diag_l = lc.diag();
        let diag_m = match mrep {
            MassRep::Identity => vec![1.0; n],
            MassRep::Diagonal(m) => m.clone(),
            MassRep::Sparse(m) => m.diag(),
        };
        let orig: Vec<f64> = (0..n).map(|i| (diag_l[i] - tau * diag_m[i]).abs().max(tau.abs() * diag_m[i])).collect();
        match symbolic.perm() {
            Some(p) => {
                let fwd = p.arrays().0;
                for i in 0..n {
                    ad[i] = orig[fwd[i]];
                }
            }
            None => ad.copy_from_slice(&orig),
        }
        ad
    };
    let below = d.iter().filter(|v| **v < 0.0).count();
    let min_rel = d.iter().zip(&adiag).map(|(p, a)| if *a > 0.0 { p.abs() / a } else { p.abs() }).fold(f64::INFINITY, f64::min);
    Ok(InertiaCount { threshold: tau, below, min_relative_pivot: min_rel, expected: 0 })
}
