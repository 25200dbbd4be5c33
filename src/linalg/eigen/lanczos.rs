//! Block thick-restart Lanczos with full reorthogonalisation on the shift-inverted operator.

use super::super::LinalgError;
use faer::reborrow::ReborrowMut;
use faer::{Mat, MatMut, MatRef, Par, Side};
use rand::{Rng, SeedableRng};
use super::operator::ShiftInvert;
use super::EigenPhases;

/// Rows per chunk of the row-parallel dense kernels for an `n × p` by `p × q` (or `pᵀ q`)
/// product: about `2²¹ / (p·q)` rows (at least 2048), so narrow products run as one chunk and
/// wide ones split for the threads. The chunking depends on the shapes only, never on the
/// number of threads, so every rounding (and the result) is bit-identical for any thread count.
pub(super) fn row_chunk(p: usize, q: usize) -> usize {
    ((1usize << 21) / (p * q).max(1)).max(2048)
}

/// `aᵀ b` (`a`: `n × p`, `b`: `n × q`), summed over fixed row chunks in chunk order.
pub(super) fn gram_tn(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    use faer::linalg::matmul::matmul;
    use faer::Accum;
    use rayon::prelude::*;
    let (p, q) = (a.ncols(), b.ncols());
    let parts: Vec<Mat<f64>> = a
        .par_row_chunks(row_chunk(p, q))
        .zip(b.par_row_chunks(row_chunk(p, q)))
        .map(|(ac, bc)| {
            let mut g = Mat::<f64>::zeros(p, q);
            matmul(g.as_mut(), Accum::Replace, ac.transpose(), bc, 1.0, Par::Seq);
            g
        })
        .collect();
    let mut g = Mat::<f64>::zeros(p, q);
    for part in &parts {
        g += part;
    }
    g
}

/// `w ← w + alpha · a h` (`accumulate`) or `w ← alpha · a h`, row chunks in parallel.
pub(super) fn mul_rows(w: MatMut<'_, f64>, a: MatRef<'_, f64>, h: MatRef<'_, f64>, alpha: f64, accumulate: bool) {
    use faer::linalg::matmul::matmul;
    use faer::Accum;
    use rayon::prelude::*;
    let acc = if accumulate { Accum::Add } else { Accum::Replace };
    let rows = row_chunk(a.ncols(), w.ncols());
    w.par_row_chunks_mut(rows).zip(a.par_row_chunks(rows)).for_each(|(wc, ac)| {
        matmul(wc, acc, ac, h, alpha, Par::Seq);
    });
}

/// `w ← w − B_S h_S`: the classical Gram–Schmidt update with only the basis columns `sel`
/// (ascending) and the matching rows of `h` (`h`: `B.ncols() × w.ncols()`), streaming just those
/// columns of `B`. Row chunks of fixed size run in parallel; within a row every column of `sel` is
/// subtracted in the order given, so the result is bit-identical for any thread count.
pub(super) fn sub_selected(w: MatMut<'_, f64>, basis: MatRef<'_, f64>, sel: &[usize], h: MatRef<'_, f64>) {
    use rayon::prelude::*;
    const ROWS: usize = 1024;
    let b = w.ncols();
    if w.row_stride() != 1 || basis.row_stride() != 1 {
        // not column-major (never for the solver's own matrices): the same update as a product
        let hs = Mat::<f64>::from_fn(basis.ncols(), b, |i, c| if sel.binary_search(&i).is_ok() { h[(i, c)] } else { 0.0 });
        mul_rows(w, basis, hs.as_ref(), -1.0, true);
        return;
    }
    w.par_row_chunks_mut(ROWS).zip(basis.par_row_chunks(ROWS)).for_each(|(mut wc, bc)| {
        let col = |i: usize| bc.col(i).try_as_col_major().map(|c| c.as_slice()).unwrap_or(&[]);
        for c in 0..b {
            let Some(wcol) = wc.rb_mut().col_mut(c).try_as_col_major_mut() else { continue };
            let wcol = wcol.as_slice_mut();
            let len = wcol.len();
            for grp in sel.chunks(4) {
                if let [i0, i1, i2, i3] = *grp {
                    let (v0, v1, v2, v3) = (&col(i0)[..len], &col(i1)[..len], &col(i2)[..len], &col(i3)[..len]);
                    let (h0, h1, h2, h3) = (h[(i0, c)], h[(i1, c)], h[(i2, c)], h[(i3, c)]);
                    for r in 0..len {
                        wcol[r] = wcol[r] - v0[r] * h0 - v1[r] * h1 - v2[r] * h2 - v3[r] * h3;
                    }
                } else {
                    for &i in grp {
                        let (vi, hi) = (&col(i)[..len], h[(i, c)]);
                        for r in 0..len {
                            wcol[r] -= vi[r] * hi;
                        }
                    }
                }
            }
        }
    });
}

/// One classical Gram–Schmidt pass against the orthonormal columns of `basis`:
/// `w ← w − B (Bᵀ w)`, returning `Bᵀ w`.
pub(super) fn project_out(w: MatMut<'_, f64>, basis: MatRef<'_, f64>) -> Mat<f64> {
    let h = gram_tn(basis, w.as_ref());
    mul_rows(w, basis, h.as_ref(), -1.0, true);
    h
}

/// Orthonormalise the columns of `w` by Cholesky QR twice (`G = wᵀw = L Lᵀ`, `w ← w L⁻ᵀ`,
/// twice: two Gram matrices and two triangular updates instead of column-by-column
/// Gram–Schmidt; the second pass restores orthogonality to rounding while
/// `cond(w) ≲ 1/√ε`). Returns the upper triangular `R` with `w_in = w_out R`, or `None`
/// (and `w` unchanged) when a pivot ratio `min L_ii / max L_ii` falls below `1e-6` or the
/// block is below `1e-13 · scale` (numerically rank deficient: the caller's column-wise path
/// handles it).
pub(super) fn chol_qr2(w: &mut Mat<f64>, scale: f64) -> Option<Mat<f64>> {
    let b = w.ncols();
    let n = w.nrows();
    let mut rtot = Mat::<f64>::identity(b, b);
    let mut cur = w.clone();
    for _ in 0..2 {
        let g = gram_tn(cur.as_ref(), cur.as_ref());
        let llt = g.llt(Side::Lower).ok()?;
        let l = llt.L().to_owned();
        let diag: Vec<f64> = (0..b).map(|i| l[(i, i)]).collect();
        let dmax = diag.iter().cloned().fold(0.0f64, f64::max);
        let dmin = diag.iter().cloned().fold(f64::INFINITY, f64::min);
        if !(dmax.is_finite() && dmin > 1e-6 * dmax && dmin > 1e-13 * scale) {
            return None;
        }
        let mut rinv = Mat::<f64>::identity(b, b);
        faer::linalg::triangular_solve::solve_upper_triangular_in_place(l.transpose(), rinv.as_mut(), Par::Seq);
        let mut next = Mat::<f64>::zeros(n, b);
        mul_rows(next.as_mut(), cur.as_ref(), rinv.as_ref(), 1.0, false);
        cur = next;
        rtot = l.transpose() * &rtot;
    }
    *w = cur;
    Some(rtot)
}

/// The largest overlap `|vᵢᵀ q|` of a new Lanczos block `Q` with the basis that is accepted
/// without a full Gram–Schmidt pass (see `thick_restart_lanczos`). The returned vectors'
/// M-orthonormality is gated at `1e-8`; an overlap bound of `1e-12` per basis vector keeps
/// `VᵀV − I` (and hence the Ritz vectors' Gram matrix) below `m · 1e-12 ≈ 1e-10` even in the
/// worst case, and the projected matrix's error (`≈ 1e-12 θ`) two orders below the Ritz
/// tolerance `1e-10 θ`.
pub(super) const REORTH_OVERLAP: f64 = 1e-12;

/// How often each reorthogonalisation path ran.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct ReorthCounts {
    /// Blocks accepted after the local pass (every overlap with the basis within [`REORTH_OVERLAP`]).
    pub(super) skipped: usize,
    /// Blocks that needed the full classical Gram–Schmidt pass.
    pub(super) full: usize,
    /// ... and a second one (DGKS).
    pub(super) second: usize,
    /// Basis vectors the updates were projected against, summed over the updated blocks.
    pub(super) columns: usize,
    /// ... and the basis size at those blocks, summed (what full updates would stream).
    pub(super) columns_possible: usize,
}

/// Block thick-restart Lanczos (Wu & Simon 2000, with blocks of `bs` vectors) with
/// measured full reorthogonalisation for
/// the `want` largest eigenvalues of the symmetric positive definite operator `op`
/// (dimension `n`), subspace dimension about `m`.
///
/// After the basis `V` (`m` columns) is built, `K V = V T + V₊ R Eᵀ` with `T = Vᵀ K V`
/// symmetric (computed from the Gram–Schmidt coefficients), `V₊` the next block and `R` its
/// `bs × bs` triangular coupling; the Ritz pairs `(θ_i, V y_i)` of `T` have residual
/// `‖R y_i[last bs rows]‖`. A pair counts as converged when that residual is at most
/// `tol · θ_i`. If the `want` largest have not all converged, the best `p ≥ want` Ritz vectors
/// are kept, `T` becomes `diag(θ)` (its border is recomputed by the next step's projection),
/// `V₊` moves to columns `p..p+bs` and the iteration continues. Reorthogonalisation of each
/// new block `w`: a classical Gram–Schmidt pass against the two blocks it couples to (the
/// whole basis after a restart), then the Gram product `h = Vᵀw` with the whole basis and
/// Cholesky QR `w = Q R`: when every overlap `|(h R⁻¹)ᵢⱼ| = |vᵢᵀ qⱼ|` is at most
/// [`REORTH_OVERLAP`] the block is kept (the basis is orthonormal to that level, measured, not
/// estimated); otherwise the update `w ← w − V_S h_S` runs with only the basis vectors `S` whose
/// overlap exceeds `reorth_overlap / 2` (the others stay within the accepted level, measured, and
/// their coefficients stay out of `T` as in the skipped case), and a full second one where it cancelled
/// (DGKS, as ARPACK's `dsaitr`). A rank-deficient block (an
/// invariant subspace) is completed with random vectors orthogonal to the basis, so the
/// other members of a multiple eigenvalue can still enter. Vectors in `locked` are projected
/// out of every block (deflation).
///
/// Returns `(θ descending, Ritz vectors n × want, converged count, restarts)`. faer's own
/// `partial_self_adjoint_eigen` (0.24.4) is not used: its locking step overwrites a retained
/// Ritz vector with a locked one when a converged pair follows an unconverged one (it
/// duplicated eigenvectors of clustered eigenvalues in our tests), and it is single-vector.
/// The residual tolerance of the guard pairs (those beyond the `strict` ones): `√tol`, at most
/// `1e-4`, never below `tol`. A guard pair is never returned; its Rayleigh quotient (an upper
/// bound of its eigenvalue, accurate to about the square of the residual over the gap) places the
/// inertia threshold, and a guard that is too far off can only make the count exceed the computed
/// ones (a recovery run), never certify a missing pair.
pub(super) fn guard_tolerance(tol: f64) -> f64 {
    tol.sqrt().min(1e-4).max(tol)
}

#[allow(clippy::too_many_arguments)]
pub(super) fn thick_restart_lanczos(
    op: &ShiftInvert<'_>,
    n: usize,
    want: usize,
    m: usize,
    bs: usize,
    tol: f64,
    reorth_overlap: f64,
    strict: usize,
    max_restarts: usize,
    seed: u64,
    locked: Option<MatRef<'_, f64>>,
    phases: &mut EigenPhases,
    on_restart: &mut dyn FnMut(&[f64], &[f64]),
) -> Result<(Vec<f64>, Mat<f64>, usize, usize), LinalgError> {
    let nlocked = locked.map(|l| l.ncols()).unwrap_or(0);
    let avail = n.saturating_sub(nlocked);
    // the subspace: a multiple of bs above want, leaving room for the next block
    let bs = bs.max(1).min(avail.saturating_sub(want) / 3).max(1);
    let mut m = m.max(want + 2 * bs);
    m = m.div_ceil(bs) * bs;
    while m + bs > avail && m > want + bs {
        m -= bs;
    }
    if m + bs > avail || m <= want {
        return Err(LinalgError::Solver(format!("the Lanczos subspace ({m} + {bs}) does not fit dimension {avail}: use the dense path")));
    }
    let guard_tol = guard_tolerance(tol);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut v = Mat::<f64>::zeros(n, m + bs);
    let mut t = Mat::<f64>::zeros(m, m);
    let mut w = Mat::<f64>::zeros(n, bs);
    let mut h = Mat::<f64>::zeros(m + bs, bs);
    let mut r_last = Mat::<f64>::zeros(bs, bs);
    let deflate = |w: MatMut<'_, f64>| {
        if let Some(lk) = locked {
            let mut w = w;
            for _ in 0..2 {
                project_out(w.rb_mut(), lk);
            }
        }
    };
    // orthonormalise the columns of w against v[:, 0..cols] (block classical Gram-Schmidt,
    // a second pass where the first cancelled: DGKS) and among themselves (classical
    // Gram-Schmidt with reorthogonalisation, column by column); returns R (w = V h + Q R);
    // rank-deficient columns are replaced by random vectors with zero coupling
    let mut theta_scale = 0.0f64;
    let orthonormalise = |w: &mut Mat<f64>, v: &Mat<f64>, cols: usize, local_from: usize, rng: &mut rand_chacha::ChaCha8Rng, hsum: Option<&mut Mat<f64>>, theta_scale: f64, stats: &mut ReorthCounts| -> Result<Mat<f64>, LinalgError> {
        let b = w.ncols();
        let mut hs = Mat::<f64>::zeros(cols, b);
        if cols > 0 {
            let basis = v.as_ref().get(.., 0..cols);
            let norms = |w: &Mat<f64>| -> Vec<f64> { (0..b).map(|c| w.col(c).norm_l2()).collect() };
            // the first projection: in exact arithmetic K v_j only couples to the blocks
            // v_{j-1}, v_j (local_from..cols); the first block of a cycle couples to the
            // whole basis (the thick restart's arrowhead)
            let from = local_from.min(cols);
            let hh = project_out(w.as_mut(), v.as_ref().get(.., from..cols));
            hs.as_mut().get_mut(from..cols, ..).copy_from(hh.as_ref());
            // what rounding left along the whole basis, measured exactly: the Gram matrix
            // h = Vᵀw (one pass over the basis); the block is accepted as it is when, after
            // Cholesky QR (w = Q R), every overlap |Vᵀ Q| = |h R⁻¹| is at most
            // REORTH_OVERLAP, so the basis stays orthonormal to that level and the projected
            // matrix T exact to it relative to θ; otherwise the full classical Gram–Schmidt
            // pass w -= V h runs (and a second one where it cancelled: DGKS, as ARPACK's dsaitr)
            let before = norms(w);
            let h = gram_tn(basis, w.as_ref());
            let w_keep = w.clone();
            let mut sel: Option<Vec<usize>> = None;
            if let Some(r) = chol_qr2(w, theta_scale) {
                let mut rinv = Mat::<f64>::identity(b, b);
                faer::linalg::triangular_solve::solve_upper_triangular_in_place(r.as_ref(), rinv.as_mut(), Par::Seq);
                let overlap = &h * &rinv;
                let worst = (0..b).flat_map(|c| (0..cols).map(move |i| (i, c))).map(|(i, c)| overlap[(i, c)].abs()).fold(0.0f64, f64::max);
                if worst <= reorth_overlap && worst.is_finite() {
                    stats.skipped += 1;
                    if let Some(hsum) = hsum {
                        hsum.as_mut().get_mut(0..cols, 0..b).copy_from(hs.as_ref());
                    }
                    return Ok(r);
                }
                *w = w_keep;
                if worst.is_finite() {
                    // only the basis vectors with an overlap above half the accepted one are
                    // projected out (half: the slightly smaller norm of the updated block cannot
                    // lift a left-out overlap above `reorth_overlap`): every other overlap stays
                    // at most that (measured), as in the skipped case, and its coefficient stays
                    // out of T as there
                    sel = Some((0..cols).filter(|&i| (0..b).any(|c| overlap[(i, c)].abs() > 0.5 * reorth_overlap)).collect());
                }
            }
            stats.full += 1;
            stats.columns_possible += cols;
            match &sel {
                Some(sel) => {
                    stats.columns += sel.len();
                    sub_selected(w.as_mut(), basis, sel, h.as_ref());
                    for &i in sel {
                        for c in 0..b {
                            hs[(i, c)] += h[(i, c)];
                        }
                    }
                }
                None => {
                    stats.columns += cols;
                    mul_rows(w.as_mut(), basis, h.as_ref(), -1.0, true);
                    hs += &h;
                }
            }
            if (0..b).any(|c| w.col(c).norm_l2() < std::f64::consts::FRAC_1_SQRT_2 * before[c]) {
                stats.second += 1;
                let hh = project_out(w.as_mut(), basis);
                hs += &hh;
            }
        }
        if let Some(hsum) = hsum {
            hsum.as_mut().get_mut(0..cols, 0..b).copy_from(hs.as_ref());
        }
        // the block among itself: Cholesky QR twice (CholQR2), while the block is well
        // conditioned; otherwise (near rank deficiency) column-wise Gram-Schmidt below, which
        // completes a deficient block with random directions
        if let Some(r) = chol_qr2(w, theta_scale) {
            return Ok(r);
        }
        let mut r = Mat::<f64>::zeros(b, b);
        for c in 0..b {
            let before = w.col(c).norm_l2();
            if c > 0 {
                let (prev, mut cur) = w.as_mut().split_at_col_mut(c);
                let prev = prev.as_ref();
                for _ in 0..2 {
                    let d = project_out(cur.rb_mut().get_mut(.., 0..1), prev);
                    for c2 in 0..c {
                        r[(c2, c)] += d[(c2, 0)];
                    }
                }
            }
            let mut nc = w.col(c).norm_l2();
            if !nc.is_finite() {
                return Err(LinalgError::NonFinite("the Lanczos block overflowed".into()));
            }
            if nc <= 1e-13 * theta_scale.max(before).max(f64::MIN_POSITIVE) {
                // rank deficiency: a random direction orthogonal to everything so far
                let mut one = Mat::<f64>::from_fn(n, 1, |_, _| rng.random::<f64>() - 0.5);
                deflate(one.as_mut());
                for _ in 0..2 {
                    if cols > 0 {
                        project_out(one.as_mut(), v.as_ref().get(.., 0..cols));
                    }
                    if c > 0 {
                        project_out(one.as_mut(), w.as_ref().get(.., 0..c));
                    }
                }
                nc = one.col(0).norm_l2();
                if !(nc > 0.0) {
                    return Err(LinalgError::Solver("Lanczos could not extend the basis".into()));
                }
                let inv = 1.0 / nc;
                w.col_mut(c).copy_from(one.col(0));
                w.col_mut(c).iter_mut().for_each(|x| *x *= inv);
                for c2 in 0..b {
                    r[(c2, c)] = 0.0;
                }
                continue;
            }
            r[(c, c)] = nc;
            let inv = 1.0 / nc;
            w.col_mut(c).iter_mut().for_each(|x| *x *= inv);
        }
        Ok(r)
    };
    let mut counts = ReorthCounts::default();
    for c in 0..bs {
        for i in 0..n {
            w[(i, c)] = rng.random::<f64>() - 0.5;
        }
    }
    deflate(w.as_mut());
    orthonormalise(&mut w, &v, 0, 0, &mut rng, None, 0.0, &mut counts)?;
    v.as_mut().get_mut(.., 0..bs).copy_from(w.as_ref());
    let mut j0 = 0usize;
    let mut restarts = 0usize;
    loop {
        let mut j = j0;
        while j < m {
            op.apply_block(w.as_mut(), v.as_ref().get(.., j..j + bs));
            let to = std::time::Instant::now();
            deflate(w.as_mut());
            // the first block of a cycle couples to the whole basis (the thick restart's arrowhead)
            let local_from = if j == j0 { 0 } else { j - bs };
            let r = orthonormalise(&mut w, &v, j + bs, local_from, &mut rng, Some(&mut h), theta_scale, &mut counts)?;
            phases.orthogonalisation += to.elapsed().as_secs_f64();
            for c in 0..bs {
                for i in 0..j + bs {
                    t[(i, j + c)] = h[(i, c)];
                }
                theta_scale = theta_scale.max(h[(j + c, c)].abs());
            }
            v.as_mut().get_mut(.., j + bs..j + 2 * bs).copy_from(w.as_ref());
            r_last = r;
            j += bs;
        }
        let trr = std::time::Instant::now();
        let ts = Mat::<f64>::from_fn(m, m, |i, k| if i <= k { t[(i, k)] } else { t[(k, i)] });
        let evd = ts
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| LinalgError::Solver(format!("projected eigenproblem failed: {e:?}")))?;
        let s = evd.S();
        let u = evd.U();
        let mut idx: Vec<usize> = (0..m).collect();
        idx.sort_by(|&a, &b| s[b].total_cmp(&s[a]));
        let res: Vec<f64> = idx
            .iter()
            .map(|&c| {
                let mut acc = 0.0;
                for a in 0..bs {
                    let mut x = 0.0;
                    for b2 in 0..bs {
                        x += r_last[(a, b2)] * u[(m - bs + b2, c)];
                    }
                    acc += x * x;
                }
                acc.sqrt()
            })
            .collect();
        // the first `strict` pairs (and any pair within 1e-3 relative of the last of them, so a
        // cluster straddling `strict` is converged whole) to `tol`; the guard pairs beyond
        // them only to `guard_tol`: they place the inertia threshold and are not returned
        let theta_strict = if strict > 0 { s[idx[strict.min(want) - 1]].abs() } else { f64::INFINITY };
        let conv = (0..want)
            .take_while(|&i| {
                let strict_i = i < strict || s[idx[i]].abs() >= theta_strict * (1.0 - 1e-3);
                res[i] <= (if strict_i { tol } else { guard_tol }) * s[idx[i]].abs()
            })
            .count();
        phases.rayleigh_ritz += trr.elapsed().as_secs_f64();
        if conv >= want || restarts >= max_restarts {
            let tb = std::time::Instant::now();
            let yk = Mat::<f64>::from_fn(m, want, |r, c| u[(r, idx[c])]);
            let mut x = Mat::<f64>::zeros(n, want);
            mul_rows(x.as_mut(), v.as_ref().get(.., 0..m), yk.as_ref(), 1.0, false);
            let theta: Vec<f64> = (0..want).map(|c| s[idx[c]]).collect();
            phases.back_transform += tb.elapsed().as_secs_f64();
            phases.reorth_skipped += counts.skipped;
            phases.reorth_full += counts.full;
            phases.reorth_second += counts.second;
            phases.reorth_columns += counts.columns;
            phases.reorth_columns_possible += counts.columns_possible;
            return Ok((theta, x, conv, restarts));
        }
        // the caller sees the Ritz values (descending) and relative residuals of the wanted
        // pairs before each restart (the spectrum driver starts its inertia count early)
        {
            let th: Vec<f64> = (0..want).map(|c| s[idx[c]]).collect();
            let rel: Vec<f64> = (0..want).map(|c| res[c] / s[idx[c]].abs().max(f64::MIN_POSITIVE)).collect();
            on_restart(&th, &rel);
        }
        let tr = std::time::Instant::now();
        restarts += 1;
        log::info!("lanczos ({n} rows, {want} pairs): restart {restarts}, {conv} converged");
        // keep p Ritz vectors, m - p a multiple of bs, p >= want
        let mut p = m - bs * (m - want).div_ceil(2 * bs);
        if p < want {
            p = want;
        }
        while (m - p) % bs != 0 {
            p -= 1;
        }
        if p < want.min(m - bs) {
            p = m - bs;
        }
        let yp = Mat::<f64>::from_fn(m, p, |r, c| u[(r, idx[c])]);
        let mut vp = Mat::<f64>::zeros(n, p);
        mul_rows(vp.as_mut(), v.as_ref().get(.., 0..m), yp.as_ref(), 1.0, false);
        v.as_mut().get_mut(.., 0..p).copy_from(vp.as_ref());
        let next = v.as_ref().get(.., m..m + bs).to_owned();
        v.as_mut().get_mut(.., p..p + bs).copy_from(next.as_ref());
        t.fill(0.0);
        for c in 0..p {
            t[(c, c)] = s[idx[c]];
        }
        phases.restarts += tr.elapsed().as_secs_f64();
        j0 = p;
    }
}
