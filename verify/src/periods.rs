//! Checks of holomorphic 1-forms, period matrices and flat-torus layouts (dissertation §3.4,
//! Eq. 3.8, 3.10, 3.14–3.15), on plain data: triangles, an oriented edge list, per-edge form
//! values (the integral from tail to head, see [`crate::forms`]), vertex loops, small dense
//! matrices and planar layouts. Everything is re-derived here with this crate's own formulas:
//!
//! * **wedge** (Eq. 3.8, the Whitney interpolant): on a face `[a, b, c]` with edge values
//!   `U = (ω(a→b), ω(b→c), ω(c→a))`, `V` likewise for τ,
//!   `∫_f ω∧τ = (1/6) Σ_k (U_k V_{k+1} − U_{k+1} V_k)` (indices mod 3); metric-free. For two
//!   closed integer cochains the total is the intersection number of their classes;
//! * **cotangent inner product** (the star-wedge Eq. 3.10 of closed forms):
//!   `⟨ω, τ⟩ = Σ_e w_e ω_e τ_e`, `w_e = ½(cot α + cot β)` from this crate's own angles;
//! * **conjugation** (Eq. 3.14–3.15): given harmonic forms `ω_k` and candidate conjugates
//!   `⋆ω_k`, the coefficients `C` with `⋆ω_i = Σ_j C_ij ω_j` are recovered from
//!   `∫ω_k∧⋆ω_i = Σ_j C_ij ∫ω_k∧ω_j` (own wedge, own Gaussian elimination); the defining
//!   equations `∫ω_k∧⋆ω_i = ⟨ω_k, ω_i⟩` and `C² = −I` (the discrete conjugation squares to −1
//!   in the limit) are checked apart;
//! * **periods** along vertex loops (as [`crate::forms::period`]) against integers or stored
//!   values; **lattice** consistency of a layout whose vertex copies must differ by
//!   `m·P₁ + n·P₂`; **positive definiteness** by this crate's own Cholesky; **linear solve
//!   residuals** `‖Ax − b‖₂/‖b‖₂` from CSC arrays; the **modular reduction** of τ; the disk
//!   topology of a fundamental domain; the **zero count** `2g − 2` of a holomorphic form.
use crate::check::Check;
use crate::error::InputError;
use crate::lengths::{euler_counts, EdgeIndex};
use crate::{failed, finite_or_unbounded, neumaier_sum, UNBOUNDED};

/// Per face, the three edge values `(ω(a→b), ω(b→c), ω(c→a))`.
fn face_values(index: &EdgeIndex, t: [u32; 3], f: usize, omega: &[f64]) -> Result<[f64; 3], InputError> {
    let mut u = [0.0; 3];
    for k in 0..3 {
        let (a, b) = (t[k], t[(k + 1) % 3]);
        let (e, s) = index.find(a, b).ok_or(InputError::MissingEdge { face: Some(f), a, b })?;
        u[k] = s * omega[e];
    }
    Ok(u)
}

fn check_len(what: &'static str, edges: &[[u32; 2]], x: &[f64]) -> Result<(), InputError> {
    if edges.len() != x.len() {
        return Err(InputError::LengthMismatch { what, expected: edges.len(), found: x.len() });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(InputError::NonFinite { what: "1-form value", index: i });
    }
    Ok(())
}

/// Per face, the three edge values of `omega` ([`face_values`]), one edge index for all.
fn face_table(index: &EdgeIndex, triangles: &[[u32; 3]], omega: &[f64]) -> Result<Vec<[f64; 3]>, InputError> {
    triangles.iter().enumerate().map(|(f, &t)| face_values(index, t, f, omega)).collect()
}

/// `∫ ω∧τ` from per-face edge values (Eq. 3.8), compensated sum.
fn wedge_tables(u: &[[f64; 3]], v: &[[f64; 3]]) -> f64 {
    neumaier_sum(
        u.iter()
            .zip(v)
            .map(|(u, v)| ((u[0] * v[1] - u[1] * v[0]) + (u[1] * v[2] - u[2] * v[1]) + (u[2] * v[0] - u[0] * v[2])) / 6.0),
    )
}

/// `∫ ω∧τ` over all faces (Whitney wedge, Eq. 3.8; see the module doc), compensated sum.
pub fn wedge(triangles: &[[u32; 3]], edges: &[[u32; 2]], omega: &[f64], tau: &[f64]) -> Result<f64, InputError> {
    check_len("omega vs edges", edges, omega)?;
    check_len("tau vs edges", edges, tau)?;
    let index = EdgeIndex::new(edges)?;
    Ok(wedge_tables(&face_table(&index, triangles, omega)?, &face_table(&index, triangles, tau)?))
}

/// The cotangent weight `w_e = ½ Σ cot(angle opposite e)` of every edge of `edges`, from
/// per-face side lengths (`l[k]` opposite corner k). Errors name a degenerate face.
pub fn edge_cotan_weights(
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    face_lengths: &[[f64; 3]],
) -> Result<Vec<f64>, InputError> {
    if triangles.len() != face_lengths.len() {
        return Err(InputError::LengthMismatch {
            what: "face_lengths vs triangles",
            expected: triangles.len(),
            found: face_lengths.len(),
        });
    }
    let index = EdgeIndex::new(edges)?;
    let mut w = vec![0.0; edges.len()];
    for (f, (t, l)) in triangles.iter().zip(face_lengths).enumerate() {
        let th = crate::gauss_bonnet::euclidean_angles(*l).ok_or_else(|| InputError::Malformed {
            what: "face",
            detail: format!("face {f} with side lengths {l:?} is not a triangle"),
        })?;
        for k in 0..3 {
            // the side opposite corner k joins corners k+1 and k+2
            let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            let (e, _) = index.find(a, b).ok_or(InputError::MissingEdge { face: Some(f), a, b })?;
            w[e] += 0.5 / th[k].tan();
        }
    }
    Ok(w)
}

/// `⟨ω, τ⟩ = Σ_e w_e ω_e τ_e` with the weights of [`edge_cotan_weights`] (the star-wedge
/// `∫ω∧⋆τ` of closed forms, Eq. 3.10).
pub fn cotan_inner_product(weights: &[f64], omega: &[f64], tau: &[f64]) -> f64 {
    neumaier_sum(weights.iter().zip(omega).zip(tau).map(|((w, a), b)| w * a * b))
}

/// Solve the small dense system `A x = b` by Gaussian elimination with partial pivoting;
/// `None` when a pivot vanishes (singular) or the result is not finite.
pub fn dense_solve(a: &[Vec<f64>], b: &[f64]) -> Option<Vec<f64>> {
    let n = a.len();
    if b.len() != n || a.iter().any(|r| r.len() != n) {
        return None;
    }
    let mut m: Vec<Vec<f64>> = a.iter().zip(b).map(|(r, &bi)| r.iter().copied().chain([bi]).collect()).collect();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))?;
        if !(m[p][c].abs() > 0.0) {
            return None;
        }
        m.swap(c, p);
        for r in (c + 1)..n {
            let f = m[r][c] / m[c][c];
            for k in c..=n {
                m[r][k] -= f * m[c][k];
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = ((r + 1)..n).map(|k| m[r][k] * x[k]).sum();
        x[r] = (m[r][n] - s) / m[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// What [`conjugation`] re-derives.
#[derive(Debug, Clone, PartialEq)]
pub struct ConjugationReport {
    /// `W_kj = ∫ ω_k∧ω_j` (own wedge).
    pub wedge: Vec<Vec<f64>>,
    /// `⟨ω_k, ω_j⟩` (own cotangent weights).
    pub gram: Vec<Vec<f64>>,
    /// `C` recovered from the given conjugates: `⋆ω_i = Σ_j C_ij ω_j`.
    pub coefficients: Vec<Vec<f64>>,
    /// `max_ki |∫ω_k∧⋆ω_i − ⟨ω_k, ω_i⟩| / max |⟨ω_k, ω_i⟩|` (Eq. 3.14).
    pub defining_residual: f64,
    /// `max_ij |(C² + I)_ij|`.
    pub square_deviation: f64,
    /// Why the data could not be evaluated, if so.
    pub input_error: Option<String>,
}

impl ConjugationReport {
    /// `conjugate_defining_residual`: the given conjugates satisfy Eq. 3.14 (relative).
    pub fn defining_check(&self, tolerance: f64) -> Check {
        let name = "conjugate_defining_residual";
        if let Some(e) = &self.input_error {
            return failed(name, tolerance, e.clone());
        }
        Check::at_most(
            name,
            finite_or_unbounded(self.defining_residual),
            tolerance,
            format!(
                "max |int omega_k ^ *omega_i - <omega_k, omega_i>| / max |<.,.>| = {:.3e} (Eq. 3.14, own wedge and cotangent weights)",
                self.defining_residual
            ),
        )
    }
    /// `conjugation_squared_plus_identity`: `max |C² + I|` of the recovered `C`.
    pub fn square_check(&self, tolerance: f64) -> Check {
        let name = "conjugation_squared_plus_identity";
        if let Some(e) = &self.input_error {
            return failed(name, tolerance, e.clone());
        }
        Check::at_most(
            name,
            finite_or_unbounded(self.square_deviation),
            tolerance,
            format!("max |C^2 + I| = {:.3e}, C recovered from the given conjugates by own wedge", self.square_deviation),
        )
    }
}

/// Re-derive the conjugation of harmonic forms `harmonic[k]` with candidate conjugates
/// `conjugate[k]` (see the module doc).
pub fn conjugation(
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    face_lengths: &[[f64; 3]],
    harmonic: &[Vec<f64>],
    conjugate: &[Vec<f64>],
) -> ConjugationReport {
    let n = harmonic.len();
    let mut rep = ConjugationReport {
        wedge: vec![vec![0.0; n]; n],
        gram: vec![vec![0.0; n]; n],
        coefficients: vec![vec![0.0; n]; n],
        defining_residual: UNBOUNDED,
        square_deviation: UNBOUNDED,
        input_error: None,
    };
    let run = |rep: &mut ConjugationReport| -> Result<(), InputError> {
        if conjugate.len() != n || n == 0 {
            return Err(InputError::Malformed {
                what: "forms",
                detail: format!("{n} harmonic forms, {} conjugates", conjugate.len()),
            });
        }
        let w = edge_cotan_weights(triangles, edges, face_lengths)?;
        let index = EdgeIndex::new(edges)?;
        let mut th = Vec::with_capacity(n);
        let mut tc = Vec::with_capacity(n);
        for k in 0..n {
            check_len("harmonic form vs edges", edges, &harmonic[k])?;
            check_len("conjugate form vs edges", edges, &conjugate[k])?;
            th.push(face_table(&index, triangles, &harmonic[k])?);
            tc.push(face_table(&index, triangles, &conjugate[k])?);
        }
        let mut cross = vec![vec![0.0; n]; n];
        for k in 0..n {
            for j in 0..n {
                rep.wedge[k][j] = wedge_tables(&th[k], &th[j]);
                rep.gram[k][j] = cotan_inner_product(&w, &harmonic[k], &harmonic[j]);
                cross[k][j] = wedge_tables(&th[k], &tc[j]);
            }
        }
        let scale = rep.gram.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut dev = 0.0f64;
        for k in 0..n {
            for i in 0..n {
                dev = dev.max((cross[k][i] - rep.gram[k][i]).abs());
            }
        }
        rep.defining_residual = if scale > 0.0 { dev / scale } else { UNBOUNDED };
        for i in 0..n {
            let rhs: Vec<f64> = (0..n).map(|k| cross[k][i]).collect();
            match dense_solve(&rep.wedge, &rhs) {
                Some(c) => rep.coefficients[i] = c,
                None => {
                    return Err(InputError::Malformed {
                        what: "wedge matrix",
                        detail: "the wedge pairing of the harmonic forms is singular".into(),
                    })
                }
            }
        }
        let c = &rep.coefficients;
        let mut sq = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let s: f64 = (0..n).map(|k| c[i][k] * c[k][j]).sum::<f64>() + if i == j { 1.0 } else { 0.0 };
                sq = if crate::worse(s.abs(), sq) { s.abs() } else { sq };
            }
        }
        rep.square_deviation = sq;
        Ok(())
    };
    if let Err(e) = run(&mut rep) {
        rep.input_error = Some(e.to_string());
    }
    rep
}

/// `out[k][j] = ∮_{loops[j]} forms[k]` (the loop sums of [`crate::forms::period`], one edge
/// index for all loops).
/// The loop is closed (`v_{n−1} → v_0`) unless its list already ends where it starts; errors
/// name a step that is not an edge.
pub fn loop_periods(loops: &[Vec<u32>], edges: &[[u32; 2]], forms: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, InputError> {
    let index = EdgeIndex::new(edges)?;
    let mut steps: Vec<Vec<(usize, f64)>> = Vec::with_capacity(loops.len());
    for lp in loops {
        if lp.len() < 2 {
            return Err(InputError::Malformed { what: "loop", detail: format!("{} vertices is not a loop", lp.len()) });
        }
        let mut verts = lp.clone();
        if verts.first() != verts.last() {
            verts.push(verts[0]);
        }
        let st: Result<Vec<(usize, f64)>, InputError> = verts
            .windows(2)
            .map(|w| index.find(w[0], w[1]).ok_or(InputError::MissingEdge { face: None, a: w[0], b: w[1] }))
            .collect();
        steps.push(st?);
    }
    forms
        .iter()
        .map(|w| {
            check_len("form vs edges", edges, w)?;
            Ok(steps.iter().map(|st| neumaier_sum(st.iter().map(|&(e, s)| s * w[e]))).collect())
        })
        .collect()
}

/// `harmonic_period_error`: the periods of each cochain `cohomology[k]` along the loops are
/// integers and the harmonic representative `harmonic[k]` has the same periods (the harmonic
/// projection keeps the class): value `max_kj max(|∮τ_k − round ∮τ_k|, |∮ω_k − ∮τ_k|)`, in
/// units of the forms.
pub fn cohomology_periods_check(
    loops: &[Vec<u32>],
    edges: &[[u32; 2]],
    cohomology: &[Vec<f64>],
    harmonic: &[Vec<f64>],
    tolerance: f64,
) -> Check {
    let name = "harmonic_period_error";
    if cohomology.len() != harmonic.len() {
        return failed(name, tolerance, format!("{} cochains, {} harmonic forms", cohomology.len(), harmonic.len()));
    }
    let (pt, pw) = match (loop_periods(loops, edges, cohomology), loop_periods(loops, edges, harmonic)) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => return failed(name, tolerance, e.to_string()),
    };
    let (mut worst, mut at) = (0.0f64, (0, 0));
    for k in 0..pt.len() {
        for j in 0..loops.len() {
            let d = (pt[k][j] - pt[k][j].round()).abs().max((pw[k][j] - pt[k][j]).abs());
            if crate::worse(d, worst) {
                worst = d;
                at = (k, j);
            }
        }
    }
    Check::at_most(
        name,
        finite_or_unbounded(worst),
        tolerance,
        format!(
            "max over forms k and loops j of |period(tau_k) - integer| and |period(omega_k) - period(tau_k)|, worst k = {}, j = {} ({} loops)",
            at.0,
            at.1,
            loops.len()
        ),
    )
}

/// `periods_recomputed`: stored periods `stored[k][j] = [∮ re_k, ∮ im_k]` along `loops[j]`
/// match this crate's own loop sums; value `max |stored − recomputed| / (1 + |recomputed|)`.
pub fn stored_periods_check(
    loops: &[Vec<u32>],
    edges: &[[u32; 2]],
    re: &[Vec<f64>],
    im: &[Vec<f64>],
    stored: &[Vec<[f64; 2]>],
    tolerance: f64,
) -> Check {
    let name = "periods_recomputed";
    let (pr, pi) = match (loop_periods(loops, edges, re), loop_periods(loops, edges, im)) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => return failed(name, tolerance, e.to_string()),
    };
    if stored.len() != pr.len() || stored.iter().any(|r| r.len() != loops.len()) || pi.len() != pr.len() {
        return failed(name, tolerance, format!("stored periods are not {} x {}", pr.len(), loops.len()));
    }
    let mut worst = 0.0f64;
    for k in 0..pr.len() {
        for j in 0..loops.len() {
            for (s, r) in [(stored[k][j][0], pr[k][j]), (stored[k][j][1], pi[k][j])] {
                let d = (s - r).abs() / (1.0 + r.abs());
                worst = if crate::worse(d, worst) { d } else { worst };
            }
        }
    }
    Check::at_most(
        name,
        finite_or_unbounded(worst),
        tolerance,
        format!("max |stored - recomputed| / (1 + |recomputed|) over {} forms and {} loops", pr.len(), loops.len()),
    )
}

/// `torus_lattice_consistency`: every two layout vertices `p`, `q` that are copies of one
/// surface vertex (`copies[p] == copies[q]`) differ by a lattice vector `m·P₁ + n·P₂` with
/// integers `m`, `n`; value: the largest distance of the lattice coordinates of `uv[p] − uv[q]`
/// to the integers (dimensionless). A degenerate lattice (`P₁ × P₂ = 0`) fails.
pub fn lattice_check(copies: &[u32], uv: &[[f64; 2]], periods: [[f64; 2]; 2], tolerance: f64) -> Check {
    let name = "torus_lattice_consistency";
    if copies.len() != uv.len() {
        return failed(name, tolerance, format!("{} copy indices for {} layout vertices", copies.len(), uv.len()));
    }
    if let Some(i) = uv.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
        return failed(name, tolerance, format!("layout vertex {i} is not finite"));
    }
    let [p1, p2] = periods;
    let det = p1[0] * p2[1] - p1[1] * p2[0];
    if !(det.abs() > 0.0 && det.is_finite()) {
        return failed(name, tolerance, format!("degenerate lattice: periods {p1:?}, {p2:?}"));
    }
    let mut first: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
    let (mut worst, mut at, mut pairs) = (0.0f64, None, 0usize);
    let (mut saw_m, mut saw_n) = (false, false);
    for (p, &o) in copies.iter().enumerate() {
        let q = *first.entry(o).or_insert(p);
        if q == p {
            continue;
        }
        pairs += 1;
        let d = [uv[p][0] - uv[q][0], uv[p][1] - uv[q][1]];
        // d = m p1 + n p2
        let m = (d[0] * p2[1] - d[1] * p2[0]) / det;
        let n = (p1[0] * d[1] - p1[1] * d[0]) / det;
        saw_m |= m.round() != 0.0;
        saw_n |= n.round() != 0.0;
        let e = (m - m.round()).abs().max((n - n.round()).abs());
        if crate::worse(e, worst) {
            worst = e;
            at = Some((p, q));
        }
    }
    Check::at_most(
        name,
        finite_or_unbounded(worst),
        tolerance,
        format!(
            "{pairs} copy pairs, worst {at:?}; both periods used by the copies: {}",
            if saw_m && saw_n { "yes" } else { "no" }
        ),
    )
}

/// Determinant of a small integer matrix (Bareiss, exact in i128 for the entries of an
/// intersection form); `None` on overflow.
fn integer_det(m: &[Vec<i64>]) -> Option<i128> {
    let n = m.len();
    let mut a: Vec<Vec<i128>> = m.iter().map(|r| r.iter().map(|&x| x as i128).collect()).collect();
    let (mut sign, mut prev) = (1i128, 1i128);
    for k in 0..n {
        if a[k][k] == 0 {
            match ((k + 1)..n).find(|&i| a[i][k] != 0) {
                Some(i) => {
                    a.swap(k, i);
                    sign = -sign;
                }
                None => return Some(0),
            }
        }
        for i in (k + 1)..n {
            for j in (k + 1)..n {
                a[i][j] = (a[i][j].checked_mul(a[k][k])?.checked_sub(a[i][k].checked_mul(a[k][j])?)?) / prev;
            }
        }
        prev = a[k][k];
    }
    if n == 0 {
        return Some(1);
    }
    Some(sign * a[n - 1][n - 1])
}

/// `wedge_integrality`: the matrix `w` claimed to be the wedge pairing `∫τ_k∧τ_l` of the closed
/// integer cochains `cochains` (Eq. 3.8) is the integer intersection form: value
/// `max(|w − round w|, |w + wᵀ|, |w − own wedge|)`; [`UNBOUNDED`] when `round w` is not
/// unimodular (the intersection form of a closed surface in a basis of H¹ has determinant 1).
pub fn intersection_form_check(
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    cochains: &[Vec<f64>],
    w: &[Vec<f64>],
    tolerance: f64,
) -> Check {
    let name = "wedge_integrality";
    let n = cochains.len();
    if w.len() != n || w.iter().any(|r| r.len() != n) {
        return failed(name, tolerance, format!("wedge matrix is not {n} x {n}"));
    }
    let tables: Result<Vec<Vec<[f64; 3]>>, InputError> = EdgeIndex::new(edges).and_then(|index| {
        cochains
            .iter()
            .map(|c| {
                check_len("cochain vs edges", edges, c)?;
                face_table(&index, triangles, c)
            })
            .collect()
    });
    let tables = match tables {
        Ok(t) => t,
        Err(e) => return failed(name, tolerance, e.to_string()),
    };
    let mut dev = 0.0f64;
    for k in 0..n {
        for l in 0..n {
            let own = if k == l { 0.0 } else { wedge_tables(&tables[k], &tables[l]) };
            for d in [(w[k][l] - w[k][l].round()).abs(), (w[k][l] + w[l][k]).abs(), (w[k][l] - own).abs()] {
                dev = if crate::worse(d, dev) { d } else { dev };
            }
        }
    }
    if !dev.is_finite() {
        return failed(name, tolerance, "non-finite wedge matrix");
    }
    let r: Vec<Vec<i64>> = w.iter().map(|row| row.iter().map(|x| x.round() as i64).collect()).collect();
    let det = integer_det(&r);
    let value = if det.map(|d| d.abs()) == Some(1) { dev } else { UNBOUNDED };
    Check::at_most(
        name,
        value,
        tolerance,
        format!("max |W - round W|, |W + W^T|, |W - own wedge| = {dev:.3e}; det round(W) = {det:?} (must be 1)"),
    )
}

/// `gram_positive_definite`: `B` is symmetric positive definite, by this crate's own
/// Cholesky factorization `B = L Lᵀ`: value `max_i B_ii / min_i L_ii²` (the ratio of the
/// largest diagonal entry to the smallest pivot, ≥ 1; [`UNBOUNDED`] when a pivot is not
/// positive or `B` is not symmetric to 1e-12 relative).
pub fn positive_definite_check(b: &[Vec<f64>], tolerance: f64) -> Check {
    let name = "gram_positive_definite";
    let n = b.len();
    if n == 0 || b.iter().any(|r| r.len() != n) {
        return failed(name, tolerance, format!("matrix is not square ({n} rows)"));
    }
    let scale = b.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..n {
        for j in 0..i {
            if !((b[i][j] - b[j][i]).abs() <= 1e-12 * scale) {
                return failed(name, tolerance, format!("not symmetric at ({i}, {j}): {} vs {}", b[i][j], b[j][i]));
            }
        }
    }
    let mut l = vec![vec![0.0f64; n]; n];
    let mut min_pivot = f64::INFINITY;
    for j in 0..n {
        let d = b[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if !(d > 0.0 && d.is_finite()) {
            return Check::at_most(name, UNBOUNDED, tolerance, format!("Cholesky pivot {j} is {d:e}: not positive definite"));
        }
        min_pivot = min_pivot.min(d);
        l[j][j] = d.sqrt();
        for i in (j + 1)..n {
            l[i][j] = (b[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / l[j][j];
        }
    }
    let max_diag = (0..n).map(|i| b[i][i]).fold(0.0f64, f64::max);
    let ratio = max_diag / min_pivot;
    Check::at_most(
        name,
        finite_or_unbounded(ratio),
        tolerance,
        format!("own Cholesky of the {n}x{n} matrix: smallest pivot {min_pivot:.6e}, largest diagonal {max_diag:.6e}"),
    )
}

/// `solve_residual`: `‖A x − b‖₂ / ‖b‖₂` for a square sparse `A` in compressed sparse column
/// form (column `j` holds rows `row_idx[col_ptr[j]..col_ptr[j+1]]`), maximised over the
/// right-hand sides `(x, b)` given. Malformed arrays fail naming the entry.
pub fn linear_residual_check(
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
    values: &[f64],
    solutions: &[(&[f64], &[f64])],
    tolerance: f64,
) -> Check {
    let name = "solve_residual";
    if col_ptr.len() != n + 1 || row_idx.len() != values.len() || col_ptr[n] != values.len() {
        return failed(name, tolerance, format!("CSC arrays do not describe a {n} x {n} matrix"));
    }
    if col_ptr.windows(2).any(|w| w[0] > w[1]) {
        return failed(name, tolerance, "col_ptr decreases");
    }
    if let Some(k) = row_idx.iter().position(|&r| r >= n) {
        return failed(name, tolerance, format!("entry {k} has row {} >= {n}", row_idx[k]));
    }
    let norm = |v: &[f64]| neumaier_sum(v.iter().map(|x| x * x)).sqrt();
    let mut worst = 0.0f64;
    for (s, (x, b)) in solutions.iter().enumerate() {
        if x.len() != n || b.len() != n {
            return failed(name, tolerance, format!("system {s}: vectors of length {}, {} for {n} unknowns", x.len(), b.len()));
        }
        let mut r: Vec<f64> = b.iter().map(|v| -v).collect();
        for j in 0..n {
            for k in col_ptr[j]..col_ptr[j + 1] {
                r[row_idx[k]] += values[k] * x[j];
            }
        }
        let nb = norm(b);
        let rel = if nb > 0.0 { norm(&r) / nb } else { norm(&r) };
        worst = if crate::worse(rel, worst) { rel } else { worst };
    }
    Check::at_most(
        name,
        finite_or_unbounded(worst),
        tolerance,
        format!("max relative residual ||A x - b|| / ||b|| over {} systems, {n} unknowns, {} entries", solutions.len(), values.len()),
    )
}

/// `modular_reduction`: `tau` lies in the fundamental domain of `SL(2, ℤ)`
/// (`|Re τ| ≤ ½`, `|τ| ≥ 1`, `Im τ > 0`) and equals `(a τ₀ + b)/(c τ₀ + d)` for the claimed
/// `matrix = [[a, b], [c, d]]` of determinant 1 (`τ₀` = `tau0`, or `−τ₀` when `Im τ₀ < 0`):
/// value `max(excess outside the domain, |Möbius(τ₀) − τ| / (1 + |τ|))`.
pub fn modular_reduction_check(tau0: [f64; 2], tau: [f64; 2], matrix: [[i64; 2]; 2], tolerance: f64) -> Check {
    let name = "modular_reduction";
    if !(tau0.iter().chain(&tau).all(|x| x.is_finite()) && tau[1] > 0.0 && tau0[1] != 0.0) {
        return failed(name, tolerance, format!("tau0 {tau0:?}, tau {tau:?}: not two points off the real axis"));
    }
    let [[a, b], [c, d]] = matrix;
    let det = (a as i128) * (d as i128) - (b as i128) * (c as i128);
    if det != 1 {
        return failed(name, tolerance, format!("matrix {matrix:?} has determinant {det}, not 1"));
    }
    let t0 = if tau0[1] < 0.0 { [-tau0[0], -tau0[1]] } else { tau0 };
    let (a, b, c, d) = (a as f64, b as f64, c as f64, d as f64);
    let num = [a * t0[0] + b, a * t0[1]];
    let den = [c * t0[0] + d, c * t0[1]];
    let dd = den[0] * den[0] + den[1] * den[1];
    let img = [(num[0] * den[0] + num[1] * den[1]) / dd, (num[1] * den[0] - num[0] * den[1]) / dd];
    let mis = (img[0] - tau[0]).hypot(img[1] - tau[1]) / (1.0 + tau[0].hypot(tau[1]));
    let excess = (tau[0].abs() - 0.5).max(1.0 - tau[0].hypot(tau[1])).max(0.0);
    Check::at_most(
        name,
        finite_or_unbounded(mis.max(excess)),
        tolerance,
        format!("tau {tau:?}: outside the fundamental domain by {excess:.3e}; |M(tau0) - tau| / (1 + |tau|) = {mis:.3e}"),
    )
}

/// Boundary loops of a triangle list (chains of boundary edges), its connected components
/// (through shared vertices) and χ.
fn disk_counts(triangles: &[[u32; 3]]) -> (i64, usize, usize) {
    let edges = crate::lengths::edge_runs(triangles);
    let ec = crate::lengths::euler_counts_of(triangles, &edges);
    let n = crate::lengths::vertex_extent(triangles);
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let union = |p: &mut Vec<usize>, a: usize, b: usize| {
        let (ra, rb) = (find(p, a), find(p, b));
        if ra != rb {
            p[ra] = rb;
        }
    };
    for t in triangles {
        union(&mut parent, t[0] as usize, t[1] as usize);
        union(&mut parent, t[0] as usize, t[2] as usize);
    }
    let mut roots: Vec<usize> = triangles.iter().map(|t| find(&mut parent, t[0] as usize)).collect();
    roots.sort_unstable();
    roots.dedup();
    // boundary loops: components of the graph of boundary edges
    let mut bparent: Vec<usize> = (0..n).collect();
    let mut bverts = Vec::new();
    for (i, &(a, b)) in edges.ends.iter().enumerate() {
        if edges.faces_of(i).len() == 1 {
            union(&mut bparent, a as usize, b as usize);
            bverts.push(a as usize);
        }
    }
    let mut broots: Vec<usize> = bverts.iter().map(|&v| find(&mut bparent, v)).collect();
    broots.sort_unstable();
    broots.dedup();
    (ec.euler_characteristic, broots.len(), roots.len())
}

/// `fundamental_domain_is_disk`: the triangle list is a topological disk: χ = 1, one boundary
/// loop, one component (value `|χ − 1| + |loops − 1| + |components − 1|`, tolerance 0 in
/// practice). Boundary loops are counted as components of the boundary-edge graph, so a
/// boundary pinched at a vertex counts once.
pub fn disk_check(triangles: &[[u32; 3]], tolerance: f64) -> Check {
    let (chi, nb, nc) = disk_counts(triangles);
    Check::at_most(
        "fundamental_domain_is_disk",
        ((chi - 1).abs() + (nb as i64 - 1).abs() + (nc as i64 - 1).abs()) as f64,
        tolerance,
        format!("chi {chi}, {nb} boundary loops, {nc} components (disk: 1, 1, 1)"),
    )
}

/// The winding index of a complex 1-form `(re, im)` (per edge of `edges`) at every vertex of
/// the closed triangle list: `(1/2π) Σ_f arg(η(v→c)/η(v→b))` over the faces `[v, b, c]`
/// (cyclically) at `v`, rounded; `None` where a form value at `v` vanishes or `v` is in no
/// face.
pub fn winding_indices(
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    re: &[f64],
    im: &[f64],
) -> Result<Vec<Option<i64>>, InputError> {
    check_len("re vs edges", edges, re)?;
    check_len("im vs edges", edges, im)?;
    let index = EdgeIndex::new(edges)?;
    let n = crate::lengths::vertex_extent(triangles);
    let mut total = vec![0.0f64; n];
    let mut undefined = vec![false; n];
    let mut referenced = vec![false; n];
    for (f, &t) in triangles.iter().enumerate() {
        let (u, v) = (face_values(&index, t, f, re)?, face_values(&index, t, f, im)?);
        // outgoing values at corner k: to k+1 is (u_k, v_k), to k+2 is −(u_{k+2}, v_{k+2})
        for k in 0..3 {
            let a = [u[k], v[k]];
            let b = [-u[(k + 2) % 3], -v[(k + 2) % 3]];
            let vert = t[k] as usize;
            referenced[vert] = true;
            if (a[0] == 0.0 && a[1] == 0.0) || (b[0] == 0.0 && b[1] == 0.0) {
                undefined[vert] = true;
                continue;
            }
            // arg(b / a) = atan2(a × b, a · b)
            total[vert] += (a[0] * b[1] - a[1] * b[0]).atan2(a[0] * b[0] + a[1] * b[1]);
        }
    }
    Ok((0..n)
        .map(|i| (referenced[i] && !undefined[i]).then(|| (total[i] / std::f64::consts::TAU).round() as i64))
        .collect())
}

/// `zero_order_sum`: a holomorphic 1-form `η = re + i·im` on a closed surface of genus g has
/// zeros of total order `2g − 2`. Zeros are counted as `Σ_v (index_v − 1)` over the vertices
/// ([`winding_indices`]) plus the faces of the integrated `layout` (`layout_triangles`, any
/// cut-open copy of the surface) that are reversed (exact orientation, [`crate::flips`]);
/// g comes from χ of `triangles`. Value `|total − (2g − 2)|` (an integer); a vertex where the
/// form vanishes on an edge fails. For a layout integrated from the form this is an identity
/// of angle sums (`Σ_v 2π index_v = π(F − 2·reversed)`), so it checks the consistency of the
/// form, its layout and the zeros reported, not holomorphicity (that is the conformality
/// check's job): it fails when the layout does not come from the form or an image face has
/// zero area.
pub fn zero_order_check(
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    re: &[f64],
    im: &[f64],
    layout_triangles: &[[u32; 3]],
    layout: &[[f64; 2]],
    tolerance: f64,
) -> Check {
    let name = "zero_order_sum";
    let idx = match winding_indices(triangles, edges, re, im) {
        Ok(i) => i,
        Err(e) => return failed(name, tolerance, e.to_string()),
    };
    let referenced = {
        let mut r = vec![false; idx.len()];
        triangles.iter().flatten().for_each(|&v| r[v as usize] = true);
        r
    };
    if let Some(v) = (0..idx.len()).find(|&v| referenced[v] && idx[v].is_none()) {
        return failed(name, tolerance, format!("the form vanishes on an edge at vertex {v}: index undefined"));
    }
    let ec = euler_counts(triangles);
    if ec.boundary_edges != 0 || ec.euler_characteristic % 2 != 0 {
        return failed(name, tolerance, format!("not a closed orientable surface (chi {}, {} boundary edges)", ec.euler_characteristic, ec.boundary_edges));
    }
    let genus = 1 - ec.euler_characteristic / 2;
    let fr = crate::flips::flip_report(layout_triangles, layout, crate::flips::ExpectedOrientation::CounterClockwise);
    let at_vertices: i64 = idx.iter().flatten().map(|i| i - 1).sum();
    let total = at_vertices + fr.flipped as i64;
    let expected = 2 * genus - 2;
    Check::at_most(
        name,
        (total - expected).abs() as f64,
        tolerance,
        format!(
            "total order {total} ({at_vertices} at vertices, {} reversed faces, {} zero-area), expected 2g - 2 = {expected}",
            fr.flipped, fr.zero_area
        ),
    )
}

/// `generator_count`: a closed orientable surface of genus g has `2g` homology generators,
/// with g from this crate's own χ of `triangles` (`χ = 2 − 2g`): value `|n_loops − 2g|`
/// (an integer). A surface with boundary or odd χ fails. Whether the loops form a basis is
/// checked by [`intersection_form_check`] on their dual forms (unimodular pairing).
pub fn generator_count_check(triangles: &[[u32; 3]], n_loops: usize, tolerance: f64) -> Check {
    let name = "generator_count";
    let ec = euler_counts(triangles);
    if ec.boundary_edges != 0 || ec.euler_characteristic % 2 != 0 || ec.euler_characteristic > 2 {
        return failed(
            name,
            tolerance,
            format!("not a closed orientable surface (chi {}, {} boundary edges)", ec.euler_characteristic, ec.boundary_edges),
        );
    }
    let two_g = 2 - ec.euler_characteristic;
    Check::at_most(
        name,
        (n_loops as i64 - two_g).abs() as f64,
        tolerance,
        format!("{n_loops} loops, 2g = {two_g} (chi {})", ec.euler_characteristic),
    )
}
