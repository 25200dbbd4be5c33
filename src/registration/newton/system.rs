//! The Newton system of the diffusion (module doc of [`super`]): each edge's residual and
//! exact 2×2 Hessian blocks in the per-vertex charts (`edge_term`), the 2n×2n matrix with
//! its fixed pattern ([`NewtonPattern`], filled by value for every refactorization), the
//! per-vertex incidence that gathers the blocks in edge order with the vertices in parallel,
//! and the residual-only assembly of a sweep that reuses its factorization.
use super::super::register::RegisterError;
use super::{apply_compensated, to_origin, Edge};
use crate::hyperbolic::poincare::log0;
use crate::hyperbolic::C64;
use crate::linalg::{SparseCholesky, Triplets};
use crate::mesh::buckets::Buckets;
use crate::HalfEdgeMesh;

/// Edge `e`'s image `q = K f(w)` and the logs `(l_v, l_w)` of each end's image towards the
/// other's, in the charts at `f(v)` and `f(w)` (the residual part of [`edge_term`]).
#[inline]
pub(super) fn edge_logs(e: &Edge, f: &[C64]) -> Result<(C64, C64, C64), RegisterError> {
    let (fv, fw) = (f[e.v], f[e.w]);
    // compensated: the plain formula's rounding floor is far above the tolerance when the
    // holonomy is large ([`apply_compensated`])
    let q = apply_compensated(&e.m, fw);
    let qw = apply_compensated(&e.minv, fv);
    let lv = log0(to_origin(fv, q)).map_err(|err| RegisterError::Unsupported { method: "hyperbolic", detail: format!("edge {}–{}: image left the disk: {err}", e.v, e.w) })?;
    let lw = log0(to_origin(fw, qw)).map_err(|err| RegisterError::Unsupported { method: "hyperbolic", detail: format!("edge {}–{}: image left the disk: {err}", e.v, e.w) })?;
    Ok((q, lv, lw))
}

/// Only the two residuals `(k l_v, k l_w)` of [`edge_term`] (the same bits): what a sweep that
/// reuses the last factorization needs.
#[inline]
pub(super) fn edge_residuals(e: &Edge, f: &[C64]) -> Result<(C64, C64), RegisterError> {
    let (_, lv, lw) = edge_logs(e, f)?;
    Ok((C64::new(e.k * lv.re, e.k * lv.im), C64::new(e.k * lw.re, e.k * lw.im)))
}

/// The Newton-system terms of edge `e` at the images `f` (see [`diffuse_tied`]).
pub(super) fn edge_term(e: &Edge, f: &[C64]) -> Result<EdgeTerm, RegisterError> {
    let (fv, fw) = (f[e.v], f[e.w]);
    let (q, lv, lw) = edge_logs(e, f)?;
    // P_vw = arg of (T_v ∘ K ∘ T_w⁻¹)'(0) = det K / (c f_w + d)² / (1 − f̄_v q)²
    let [_, _, c, d] = e.m.entries();
    let den1 = c * fw + d;
    let den2 = C64::ONE - fv.conj() * q;
    let p = (e.m.det() / (den1 * den1 * den2 * den2)).unit();
    // Hessian of ½ k ρ²(x, y), x = δ_v, y = P δ_w (frame at f(v)): with u the unit
    // direction of the geodesic and n = i u, in curvature −1
    //   |x − y|² + (c1 − 1)((n·x)² + (n·y)²) − 2 (c2 − 1)(n·x)(n·y),
    //   c1 = ρ coth ρ, c2 = ρ / sinh ρ   (Jacobi fields; the flat limit is |x − y|²).
    let dd = lv.abs();
    let (c1m, c2m, nv) = if dd > 1e-300 {
        let u = lv.scale(1.0 / dd);
        let c1m = if dd < 1e-4 { dd * dd / 3.0 } else { dd / dd.tanh() - 1.0 };
        let c2m = if dd < 1e-4 { -dd * dd / 6.0 } else { dd / dd.sinh() - 1.0 };
        (c1m, c2m, C64::new(-u.im, u.re))
    } else {
        (0.0, 0.0, C64::ZERO)
    };
    let nw = p.conj() * nv;
    let k = e.k;
    // off-diagonal block: −k P (as a real 2×2) − k (c2 − 1) n n_wᵀ
    let block = [
        -k * p.re - k * c2m * nv.re * nw.re,
        k * p.im - k * c2m * nv.re * nw.im,
        -k * p.im - k * c2m * nv.im * nw.re,
        -k * p.re - k * c2m * nv.im * nw.im,
    ];
    Ok(EdgeTerm { block, nv, nw, c1k: k * c1m, rv: C64::new(e.k * lv.re, e.k * lv.im), rw: C64::new(e.k * lw.re, e.k * lw.im) })
}

/// The four (row, column) entries of vertex `v`'s 2×2 diagonal block of the Newton matrix.
pub(super) fn diagonal_block(v: usize) -> [(usize, usize); 4] {
    [(2 * v, 2 * v), (2 * v, 2 * v + 1), (2 * v + 1, 2 * v), (2 * v + 1, 2 * v + 1)]
}

/// The eight (row, column) entries of the two off-diagonal 2×2 blocks of the edge `v–w`.
pub(super) fn edge_blocks(v: usize, w: usize) -> [(usize, usize); 8] {
    [(2 * v, 2 * w), (2 * v, 2 * w + 1), (2 * v + 1, 2 * w), (2 * v + 1, 2 * w + 1), (2 * w, 2 * v), (2 * w, 2 * v + 1), (2 * w + 1, 2 * v), (2 * w + 1, 2 * v + 1)]
}

/// The Newton matrix of the diffusion (`2n × 2n`, real): per vertex its symmetric 2×2
/// diagonal block `diag[v] = [d00, d01, d11]`, per edge `i` with end points `ends(i) = (v, w)`
/// the row-major 2×2 block `blocks[i]` at `(v, w)` and its transpose at `(w, v)`. The pattern
/// depends only on `n` and the end points (so one symbolic analysis serves every sweep).
pub(in crate::registration) fn newton_matrix(
    n: usize,
    ends: impl Fn(usize) -> (usize, usize),
    blocks: &[[f64; 4]],
    diag: &[[f64; 3]],
) -> Result<faer::sparse::SparseColMat<usize, f64>, RegisterError> {
    let mut t = Triplets::with_capacity(2 * n, 2 * n, 4 * n + 8 * blocks.len());
    for (v, d) in diag.iter().enumerate() {
        t.push(2 * v, 2 * v, d[0]);
        t.push(2 * v, 2 * v + 1, d[1]);
        t.push(2 * v + 1, 2 * v, d[1]);
        t.push(2 * v + 1, 2 * v + 1, d[2]);
    }
    for (i, b) in blocks.iter().enumerate() {
        // the real 2×2 block B of (v, w) (row-major b), and Bᵀ at (w, v)
        let (v, w) = ends(i);
        t.push(2 * v, 2 * w, b[0]);
        t.push(2 * v, 2 * w + 1, b[1]);
        t.push(2 * v + 1, 2 * w, b[2]);
        t.push(2 * v + 1, 2 * w + 1, b[3]);
        t.push(2 * w, 2 * v, b[0]);
        t.push(2 * w, 2 * v + 1, b[2]);
        t.push(2 * w + 1, 2 * v, b[1]);
        t.push(2 * w + 1, 2 * v + 1, b[3]);
    }
    t.to_csc().map_err(|e| RegisterError::stage("diffusion matrix", e))
}

/// The compressed pattern of [`newton_matrix`] with, per triplet in its push order (the
/// four diagonal-block entries of each vertex, then the eight entries of each edge's two
/// blocks), the position of its value: refilling the values gives the matrix `to_csc` would
/// build from the same triplets, bit for bit (the first triplet at a position is stored, later
/// ones added in push order), without sorting a million triplets at every factorization.
pub(in crate::registration) struct NewtonPattern {
    pub(super) n: usize,
    /// The end points of each edge block, in push order (the pattern serves only these).
    pub(super) ends: Vec<(u32, u32)>,
    pub(super) col_ptr: Vec<usize>,
    pub(super) row_idx: Vec<usize>,
    /// Value position of each triplet, in push order.
    pub(super) pos: Vec<u32>,
    /// Whether the triplet is the first (in push order) at its position.
    pub(super) first: Vec<bool>,
}

impl NewtonPattern {
    /// The pattern read off the triplet matrix `a` (the reference [`NewtonPattern::from_ends`]
    /// is tested against).
    #[cfg(test)]
    pub(super) fn new(a: &faer::sparse::SparseColMat<usize, f64>, n: usize, ends: impl Fn(usize) -> (usize, usize), n_edges: usize) -> Option<NewtonPattern> {
        let (col_ptr, row_idx, _) = crate::linalg::sparse::compressed_parts(a);
        let nnz = row_idx.len();
        let mut pos = Vec::with_capacity(4 * n + 8 * n_edges);
        let mut find = |i: usize, j: usize| -> Option<()> {
            let s = row_idx.get(col_ptr[j]..col_ptr[j + 1])?;
            let k = s.binary_search(&i).ok()?;
            pos.push(u32::try_from(col_ptr[j] + k).ok()?);
            Some(())
        };
        for v in 0..n {
            for (i, j) in diagonal_block(v) {
                find(i, j)?;
            }
        }
        for e in 0..n_edges {
            let (v, w) = ends(e);
            for (i, j) in edge_blocks(v, w) {
                find(i, j)?;
            }
        }
        let mut seen = vec![false; nnz];
        let first = pos.iter().map(|&p| !std::mem::replace(&mut seen[p as usize], true)).collect();
        let ends = (0..n_edges).map(|e| ends(e)).map(|(v, w)| Some((u32::try_from(v).ok()?, u32::try_from(w).ok()?))).collect::<Option<Vec<_>>>()?;
        Some(NewtonPattern { n, ends, col_ptr, row_idx, pos, first })
    }

    /// The same pattern as the test reference `NewtonPattern::new` of [`newton_matrix`]`(n, ends, ..)`, built
    /// from the end points directly: per vertex `a` the sorted set of `a` and the other ends of
    /// its edges gives the rows `2b, 2b + 1` of the columns `2a, 2a + 1` (no sort of the
    /// triplets, no matrix). `None` if an index does not fit the stored `u32` positions.
    pub(in crate::registration) fn from_ends(n: usize, ends: impl Fn(usize) -> (usize, usize), n_edges: usize) -> Option<NewtonPattern> {
        let ends: Vec<(u32, u32)> = (0..n_edges).map(ends).map(|(v, w)| Some((u32::try_from(v).ok()?, u32::try_from(w).ok()?))).collect::<Option<Vec<_>>>()?;
        // the vertex graph (both directions, the vertex itself), compressed per vertex
        let mut deg = vec![1usize; n + 1];
        for &(v, w) in &ends {
            if (v as usize) >= n || (w as usize) >= n {
                return None;
            }
            deg[v as usize] += 1;
            deg[w as usize] += 1;
        }
        let mut start = vec![0usize; n + 1];
        for a in 0..n {
            start[a + 1] = start[a] + deg[a];
        }
        let mut nb = vec![0u32; start[n]];
        let mut next = start.clone();
        for a in 0..n {
            nb[next[a]] = a as u32;
            next[a] += 1;
        }
        for &(v, w) in &ends {
            nb[next[v as usize]] = w;
            next[v as usize] += 1;
            nb[next[w as usize]] = v;
            next[w as usize] += 1;
        }
        let mut col_ptr = Vec::with_capacity(2 * n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0usize);
        for a in 0..n {
            let s = &mut nb[start[a]..start[a + 1]];
            s.sort_unstable();
            let mut rows = Vec::with_capacity(2 * s.len());
            let mut last = u32::MAX;
            for &b in s.iter() {
                if b != last {
                    rows.push(2 * b as usize);
                    rows.push(2 * b as usize + 1);
                    last = b;
                }
            }
            for _ in 0..2 {
                row_idx.extend_from_slice(&rows);
                col_ptr.push(row_idx.len());
            }
        }
        u32::try_from(row_idx.len()).ok()?;
        let find = |i: usize, j: usize| -> Option<u32> {
            let s = row_idx.get(col_ptr[j]..col_ptr[j + 1])?;
            let k = s.binary_search(&i).ok()?;
            u32::try_from(col_ptr[j] + k).ok()
        };
        let mut pos = Vec::with_capacity(4 * n + 8 * n_edges);
        for v in 0..n {
            for (i, j) in diagonal_block(v) {
                pos.push(find(i, j)?);
            }
        }
        for &(v, w) in &ends {
            let (v, w) = (v as usize, w as usize);
            for (i, j) in edge_blocks(v, w) {
                pos.push(find(i, j)?);
            }
        }
        let mut seen = vec![false; row_idx.len()];
        let first = pos.iter().map(|&p| !std::mem::replace(&mut seen[p as usize], true)).collect();
        Some(NewtonPattern { n, ends, col_ptr, row_idx, pos, first })
    }

    /// The matrix of this pattern with the values `val` (in its storage order).
    #[cfg(test)]
    pub(super) fn matrix(&self, val: Vec<f64>) -> faer::sparse::SparseColMat<usize, f64> {
        crate::linalg::sparse::csc_from_parts(2 * self.n, 2 * self.n, self.col_ptr.clone(), self.row_idx.clone(), val)
    }

    /// Whether this pattern was built for `n` vertices and exactly the end points `ends(i)`
    /// of the `n_edges` edges.
    pub(super) fn serves(&self, n: usize, ends: impl Fn(usize) -> (usize, usize), n_edges: usize) -> bool {
        self.n == n && self.ends.len() == n_edges && self.ends.iter().enumerate().all(|(i, &(v, w))| (v as usize, w as usize) == ends(i))
    }

    /// The Newton matrix of `blocks`, `diag` (as [`newton_matrix`]); `None` when a value is
    /// not finite (the caller then builds it by [`newton_matrix`], whose error names the entry).
    #[cfg(test)]
    pub(super) fn fill(&self, blocks: &[[f64; 4]], diag: &[[f64; 3]]) -> Option<faer::sparse::SparseColMat<usize, f64>> {
        self.fill_values(blocks, diag).map(|val| self.matrix(val))
    }

    /// The values of [`NewtonPattern::fill`]'s matrix in the pattern's storage order (symmetric
    /// by construction: each block and its transpose from the same numbers).
    pub(super) fn fill_values(&self, blocks: &[[f64; 4]], diag: &[[f64; 3]]) -> Option<Vec<f64>> {
        let mut val = vec![0.0f64; self.row_idx.len()];
        let mut k = 0usize;
        let mut put = |x: f64| {
            let p = self.pos[k] as usize;
            if self.first[k] {
                val[p] = x;
            } else {
                val[p] += x;
            }
            k += 1;
        };
        for d in diag {
            put(d[0]);
            put(d[1]);
            put(d[1]);
            put(d[2]);
        }
        for b in blocks {
            put(b[0]);
            put(b[1]);
            put(b[2]);
            put(b[3]);
            put(b[0]);
            put(b[2]);
            put(b[1]);
            put(b[3]);
        }
        if k != self.pos.len() || !val.iter().all(|x| x.is_finite()) {
            return None;
        }
        Some(val)
    }
}

/// The symbolic analysis (ordering, elimination tree) of the Newton matrix on the edges with
/// end points `ends(i)`: of `pattern` when there is one, else of the triplet matrix. Values
/// are a placeholder (zero blocks; the triplet matrix gets an identity diagonal); the
/// factorizations fill in the real ones. AMD of the full 2n pattern. AMD of the vertex graph
/// blown up to 2×2 blocks was tried: slower at 144k in one alternating A/B command under load
/// (diffusion 5.4–5.9 s vs 4.5–4.8 s), faster in single quiet runs (5.0 vs 5.8 s), equal at
/// 36k — no consistent difference, so this one stays (and the custom-ordering API was removed
/// again).
pub(in crate::registration) fn analyze_newton_pattern(
    pattern: Option<&NewtonPattern>,
    n: usize,
    ends: impl Fn(usize) -> (usize, usize),
    n_edges: usize,
) -> Result<SparseCholesky, RegisterError> {
    let analysis = match pattern {
        // (the pattern's arrays directly: no matrix built for it)
        Some(p) => SparseCholesky::analyze_pattern(2 * p.n, p.col_ptr.clone(), p.row_idx.clone(), Default::default()),
        None => SparseCholesky::analyze(&newton_matrix(n, ends, &vec![[0.0; 4]; n_edges], &vec![[1.0, 0.0, 1.0]; n])?),
    };
    analysis.map_err(|e| RegisterError::stage("diffusion: symbolic Cholesky", e))
}

/// The symbolic analysis of the diffusion's Newton matrix on the edges of `hs` in
/// [`energy_edges`]' order, their end points mapped by `master` (empty: the identity; the
/// landmarked diffusion ties a sliding landmark's right copy onto its left copy,
/// [`super::masters`]), and its compressed pattern with the value positions
/// ([`NewtonPattern::from_ends`], `None` if it could not be indexed). Without ties (the closed
/// pipeline, whose diffusion has no constraints) the analysis is that of the matrix's
/// complex-linear part, the preconditioner of its solves ([`super::pcg`]), when its pattern
/// could be indexed; else, and with ties, of the real matrix. It depends on the connectivity
/// only, so the closed pipeline runs it beside the target's uniformization and the landmarked
/// one beside the source's flow; [`diffuse_tied`] uses a prepared pattern and analysis only
/// when they are its own (same end points), and fills even its first Newton matrix into the
/// pattern instead of sorting the triplets (the same bits: the fill is the triplet assembly's,
/// `pattern_fill_matches_the_triplet_assembly`; the pattern the triplet matrix's,
/// `pattern_from_ends_matches_the_triplet_pattern`).
pub(in crate::registration) fn newton_analysis_with_pattern(hs: &HalfEdgeMesh, master: &[usize]) -> Result<(super::NewtonAnalysis, Option<NewtonPattern>), RegisterError> {
    let n = hs.n_vertices();
    if !master.is_empty() && (master.len() != n || master.iter().any(|&m| m >= n)) {
        return Err(RegisterError::Unsupported { method: "hyperbolic", detail: format!("tie map of {} entries for {n} vertices", master.len()) });
    }
    let ends = |e: usize| {
        let [v, w] = hs.edge_vertices(crate::EdgeId(e as u32));
        if master.is_empty() {
            (v.idx(), w.idx())
        } else {
            (master[v.idx()], master[w.idx()])
        }
    };
    let p = NewtonPattern::from_ends(n, ends, hs.n_edges());
    if master.is_empty() {
        if let Some(Ok(c)) = p.as_ref().and_then(super::pcg::ComplexNewton::new) {
            return Ok((super::NewtonAnalysis::Complex(c), p));
        }
    }
    Ok((super::NewtonAnalysis::Real(analyze_newton_pattern(p.as_ref(), n, ends, hs.n_edges())?), p))
}

/// Per vertex its incident edges in edge order, with the side (`false`: the vertex is the
/// edge's `v`, `true`: its `w`): the gather order of [`assemble_system`].
pub(in crate::registration) struct Incidence {
    /// Per vertex `2·edge + side`.
    slots: Buckets<u32>,
}

impl Incidence {
    pub(in crate::registration) fn new(n: usize, edges: &[Edge]) -> Incidence {
        // edges in order: each vertex's list is in edge order
        Incidence { slots: Buckets::new(n, edges.iter().enumerate().flat_map(|(i, e)| [(e.v, 2 * i as u32), (e.w, 2 * i as u32 + 1)])) }
    }

    pub(super) fn of(&self, v: usize) -> &[u32] {
        self.slots.of(v)
    }
}

/// The per-edge terms in parallel (each depends on its edge only: the same bits with any
/// number of threads); the first error in edge order.
pub(super) fn edge_terms<T: Send>(edges: &[Edge], f: &[C64], term: impl Fn(&Edge, &[C64]) -> Result<T, RegisterError> + Sync) -> Result<Vec<T>, RegisterError> {
    use rayon::prelude::*;
    let terms: Vec<Result<T, RegisterError>> = edges.par_iter().with_min_len(1024).map(|e| term(e, f)).collect();
    terms.into_iter().collect()
}

/// The unconstrained Newton system at the images `f` (see [`diffuse_tied`]): per edge its
/// off-diagonal block into `vals`, the diagonal blocks `diag` and the residual `rhs` summed in
/// edge order (both reset first). Each vertex gathers its incident edges' terms in edge order
/// ([`Incidence`]; vertices in parallel): the sums of the serial edge-order accumulation, bit
/// for bit, with any number of threads (`gather_assembly_matches_the_edge_order_sums`).
pub(super) fn assemble_system(edges: &[Edge], inc: &Incidence, f: &[C64], vals: &mut [[f64; 4]], diag: &mut [[f64; 3]], rhs: &mut [f64]) -> Result<(), RegisterError> {
    use rayon::prelude::*;
    let terms = edge_terms(edges, f, edge_term)?;
    vals.par_iter_mut().zip(terms.par_iter()).with_min_len(4096).for_each(|(b, t)| *b = t.block);
    diag.par_iter_mut().zip(rhs.par_chunks_mut(2)).enumerate().with_min_len(1024).for_each(|(v, (d, r))| {
        *d = [0.0; 3];
        r[0] = 0.0;
        r[1] = 0.0;
        for &s in inc.of(v) {
            let (i, side_w) = ((s >> 1) as usize, s & 1 == 1);
            let t = &terms[i];
            let k = edges[i].k;
            let (m, res) = if side_w { (t.nw, t.rw) } else { (t.nv, t.rv) };
            // the serial accumulation's sequence per vertex: + k, then the curvature part
            d[0] += k;
            d[2] += k;
            let c = t.c1k;
            d[0] += c * m.re * m.re;
            d[1] += c * m.re * m.im;
            d[2] += c * m.im * m.im;
            r[0] += res.re;
            r[1] += res.im;
        }
    });
    Ok(())
}

/// Only the residual `rhs` of [`assemble_system`] (the same bits): a sweep that reuses the last
/// factorization needs no new matrix.
pub(super) fn assemble_rhs(edges: &[Edge], inc: &Incidence, f: &[C64], rhs: &mut [f64]) -> Result<(), RegisterError> {
    use rayon::prelude::*;
    let terms = edge_terms(edges, f, edge_residuals)?;
    rhs.par_chunks_mut(2).enumerate().with_min_len(1024).for_each(|(v, r)| {
        r[0] = 0.0;
        r[1] = 0.0;
        for &s in inc.of(v) {
            let (i, side_w) = ((s >> 1) as usize, s & 1 == 1);
            let res = if side_w { terms[i].1 } else { terms[i].0 };
            r[0] += res.re;
            r[1] += res.im;
        }
    });
    Ok(())
}

/// The serial edge-order accumulation [`assemble_system`] reproduces (test reference).
#[cfg(test)]
pub(super) fn assemble_system_serial(edges: &[Edge], f: &[C64], vals: &mut [[f64; 4]], diag: &mut [[f64; 3]], rhs: &mut [f64]) -> Result<(), RegisterError> {
    diag.iter_mut().for_each(|d| *d = [0.0; 3]);
    rhs.iter_mut().for_each(|r| *r = 0.0);
    for (i, e) in edges.iter().enumerate() {
        let term = edge_term(e, f)?;
        vals[i] = term.block;
        let add = |d: &mut [f64; 3], m: C64, c: f64| {
            d[0] += c * m.re * m.re;
            d[1] += c * m.re * m.im;
            d[2] += c * m.im * m.im;
        };
        let k = e.k;
        diag[e.v][0] += k;
        diag[e.v][2] += k;
        diag[e.w][0] += k;
        diag[e.w][2] += k;
        add(&mut diag[e.v], term.nv, term.c1k);
        add(&mut diag[e.w], term.nw, term.c1k);
        rhs[2 * e.v] += term.rv.re;
        rhs[2 * e.v + 1] += term.rv.im;
        rhs[2 * e.w] += term.rw.re;
        rhs[2 * e.w + 1] += term.rw.im;
    }
    Ok(())
}

/// One edge's contribution to the Newton system (see [`diffuse_tied`]): the off-diagonal block,
/// the curvature parts of the two diagonal blocks (`n n^T` scaled), and the two residuals.
pub(super) struct EdgeTerm {
    pub(super) block: [f64; 4],
    pub(super) nv: C64,
    pub(super) nw: C64,
    pub(super) c1k: f64,
    pub(super) rv: C64,
    pub(super) rw: C64,
}

#[cfg(test)]
mod tests {
    use super::super::tests::{random_system, uniform};
    use super::super::*;
    use super::*;

    fn dense(a: &faer::sparse::SparseColMat<usize, f64>) -> Vec<Vec<f64>> {
        let (c, r, v) = crate::linalg::sparse::compressed_parts(a);
        let n = c.len() - 1;
        let mut m = vec![vec![0.0; n]; n];
        for j in 0..n {
            for k in c[j]..c[j + 1] {
                m[r[k]][j] += v[k];
            }
        }
        m
    }

    /// Dense Gaussian elimination with partial pivoting (test sizes only).
    fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
        let n = b.len();
        for i in 0..n {
            let p = (i..n).max_by(|&x, &y| a[x][i].abs().total_cmp(&a[y][i].abs())).unwrap();
            a.swap(i, p);
            b.swap(i, p);
            for r in i + 1..n {
                let f = a[r][i] / a[i][i];
                for c in i..n {
                    a[r][c] -= f * a[i][c];
                }
                b[r] -= f * b[i];
            }
        }
        let mut x = vec![0.0; n];
        for i in (0..n).rev() {
            x[i] = (b[i] - (i + 1..n).map(|c| a[i][c] * x[c]).sum::<f64>()) / a[i][i];
        }
        x
    }

    /// The tied reduction is exact: on a small system with a free vertex, a fixed one, a
    /// boundary vertex on an axis and a landmark vertex's two copies tied (an edge between the
    /// copies, and edges from the right copy to vertices the left copy does not touch: new
    /// couplings), [`constrain_system`] + the master-mapped pattern + [`project_step`] give the
    /// step `T y` of the dense reference `(Tᵀ H T) y = Tᵀ r` with `T`'s columns the allowed
    /// motions (`[u_L; (ℓ_R/ℓ_L) u_R]` for the tie) to 1e-9. Planted: the reference with the
    /// slope ratio 1 (the copies moved by equal arclengths, untied lengths) differs.
    #[test]
    fn tied_reduction_matches_the_dense_restricted_newton_step() {
        let mut rnd = uniform(0x9e37_79b9_7f4a_7c15u64);
        let n = 8;
        let mut f: Vec<C64> = (0..n).map(|_| C64::new(0.6 * rnd() - 0.3, 0.6 * rnd() - 0.3)).collect();
        let ends = [(0usize, 1usize), (0, 2), (0, 4), (1, 5), (1, 6), (2, 3), (3, 4), (4, 5), (5, 6), (6, 7), (7, 2), (1, 7), (3, 6)];
        let edges: Vec<Edge> = ends
            .iter()
            .enumerate()
            .map(|(i, &(v, w))| {
                let m = if i % 3 == 0 { Mobius::disk_automorphism(rnd(), C64::new(0.2 * rnd(), 0.1 * rnd())).unwrap() } else { Mobius::IDENTITY };
                Edge { v, w, k: 0.5 + rnd(), m, minv: m.inverse() }
            })
            .collect();
        let unit = |a: f64| C64::new(a.cos(), a.sin());
        let (ax0, ax1, ax2) = ([unit(0.3), unit(2.9)], [unit(-1.0), unit(1.7)], [unit(4.0), unit(0.9)]);
        f[0] = project_to_axis(project_to_axis(f[0], ax0), ax0);
        f[1] = project_to_axis(project_to_axis(f[1], ax1), ax1);
        f[2] = project_to_axis(project_to_axis(f[2], ax2), ax2);
        let mut constraints = vec![Slide::Free; n];
        constraints[0] = Slide::Landmark { line: 0, at: 1, side: 0, axis: ax0, sign: 1.0 };
        constraints[1] = Slide::Landmark { line: 0, at: 1, side: 1, axis: ax1, sign: -1.0 };
        constraints[2] = Slide::Axis(ax2);
        constraints[3] = Slide::Fixed;
        let mut lines = vec![LandmarkLine { len: vec![[0.3, 0.5], [0.2, 0.7]], sigma: vec![0.0, 0.4, 2.0], copies: vec![[4, 4], [0, 1], [5, 5]], seg: vec![None; 3] }];
        // the unconstrained assembly (as in diffuse_tied)
        let mut diag = vec![[0.0; 3]; n];
        let mut vals = vec![[0.0; 4]; edges.len()];
        let mut rhs = vec![0.0; 2 * n];
        assemble_system(&edges, &Incidence::new(n, &edges), &f, &mut vals, &mut diag, &mut rhs).unwrap();
        let h = dense(&newton_matrix(n, |i| ends[i], &vals, &diag).unwrap());
        let g = rhs.clone();
        // the code's reduced step
        let (mut vals_c, mut diag_c, mut rhs_c) = (vals.clone(), diag.clone(), rhs.clone());
        let (mut lines_r, mut rhs_r) = (lines.clone(), rhs.clone());
        constrain_system(&constraints, &mut lines, &f, &edges, &mut vals_c, &mut diag_c, &mut rhs_c);
        assert_eq!(lines[0].seg[1], Some(0));
        // the residual-only reduction (a sweep reusing the factorization): the same residual
        // bits and segment choice
        constrain_rhs(&constraints, &mut lines_r, &f, &mut rhs_r);
        assert_eq!(rhs_r.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), rhs_c.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        assert_eq!(lines_r[0].seg, lines[0].seg);
        let master = masters(&constraints, &lines);
        assert_eq!(master[1], 0);
        let a = dense(&newton_matrix(n, |i| (master[ends[i].0], master[ends[i].1]), &vals_c, &diag_c).unwrap());
        let y = dense_solve(a, rhs_c);
        let mut delta: Vec<C64> = (0..n).map(|v| C64::new(y[2 * v], y[2 * v + 1])).collect();
        project_step(&constraints, &lines, &f, &mut delta);
        // the dense reference: T's columns are the allowed motions
        let reference = |ratio: f64| -> Vec<C64> {
            let ul = axis_tangent(f[0], ax0);
            let ur = axis_tangent(f[1], ax1).scale(-1.0);
            let ub = axis_tangent(f[2], ax2);
            let mut cols: Vec<Vec<f64>> = Vec::new();
            let mut col = |pairs: &[(usize, C64)]| {
                let mut c = vec![0.0; 2 * n];
                for &(v, d) in pairs {
                    c[2 * v] = d.re;
                    c[2 * v + 1] = d.im;
                }
                cols.push(c);
            };
            col(&[(0, ul), (1, ur.scale(ratio))]);
            col(&[(2, ub)]);
            for v in 4..n {
                col(&[(v, C64::ONE)]);
                col(&[(v, C64::new(0.0, 1.0))]);
            }
            let k = cols.len();
            let hr: Vec<Vec<f64>> = (0..k).map(|i| (0..k).map(|j| (0..2 * n).map(|r| cols[i][r] * (0..2 * n).map(|c| h[r][c] * cols[j][c]).sum::<f64>()).sum()).collect()).collect();
            let gr: Vec<f64> = (0..k).map(|i| (0..2 * n).map(|r| cols[i][r] * g[r]).sum()).collect();
            let yr = dense_solve(hr, gr);
            (0..n).map(|v| C64::new((0..k).map(|i| cols[i][2 * v] * yr[i]).sum(), (0..k).map(|i| cols[i][2 * v + 1] * yr[i]).sum())).collect()
        };
        let want = reference(0.5 / 0.3);
        let scale = want.iter().map(|d| d.abs()).fold(0.0f64, f64::max);
        let err = delta.iter().zip(&want).map(|(a, b)| (*a - *b).abs()).fold(0.0f64, f64::max);
        eprintln!("tied step: |δ| {scale:.3e}, reduction vs dense reference {err:.3e}");
        assert!(scale > 1e-3 && err <= 1e-9 * scale, "reduced step off by {err:e} (|δ| {scale:e})");
        assert_eq!(delta[3], C64::ZERO);
        // planted: equal arclengths for the two copies (ratio 1) is a different step
        let planted = reference(1.0);
        let off = delta.iter().zip(&planted).map(|(a, b)| (*a - *b).abs()).fold(0.0f64, f64::max);
        assert!(off > 1e-6 * scale, "the ratio-1 reference should differ: {off:e}");
    }

    fn bits(a: &faer::sparse::SparseColMat<usize, f64>) -> (Vec<usize>, Vec<usize>, Vec<u64>) {
        let (c, r, v) = crate::linalg::sparse::compressed_parts(a);
        (c, r, v.iter().map(|x| x.to_bits()).collect())
    }

    /// The refilled pattern gives `newton_matrix`'s matrix bit for bit, on a graph with a
    /// repeated edge (two triplets summed at one position) and values including −0.0; a
    /// non-finite value is refused (the caller then reports it through `newton_matrix`).
    /// Planted: one block entry moved by one ulp changes the bits.
    #[test]
    fn pattern_fill_matches_the_triplet_assembly() {
        let n = 5;
        let ends = [(0usize, 1usize), (1, 2), (2, 3), (3, 4), (4, 0), (1, 3), (1, 2)];
        let e = |i: usize| ends[i];
        let blocks: Vec<[f64; 4]> = (0..ends.len()).map(|i| [0.1 * i as f64 - 0.3, -0.0, 1e-17 * i as f64, -(i as f64) / 7.0]).collect();
        let diag: Vec<[f64; 3]> = (0..n).map(|v| [3.0 + v as f64, 0.01 * v as f64 - 0.0, 2.5]).collect();
        let a0 = newton_matrix(n, e, &vec![[0.0; 4]; ends.len()], &vec![[1.0, 0.0, 1.0]; n]).expect("matrix");
        let pat = NewtonPattern::new(&a0, n, e, ends.len()).expect("pattern");
        let want = newton_matrix(n, e, &blocks, &diag).expect("matrix");
        let got = pat.fill(&blocks, &diag).expect("fill");
        assert_eq!(bits(&got), bits(&want));
        let mut planted = blocks.clone();
        planted[6][2] = f64::from_bits(planted[6][2].to_bits() + 1);
        assert_ne!(bits(&pat.fill(&planted, &diag).expect("fill")), bits(&want), "a one-ulp change must show");
        let mut bad = blocks.clone();
        bad[2][0] = f64::NAN;
        assert!(pat.fill(&bad, &diag).is_none());
        assert!(newton_matrix(n, e, &bad, &diag).is_err());
    }

    /// The per-vertex gather of [`assemble_system`] (vertices in parallel) gives the serial
    /// edge-order sums bit for bit, with 1 and 3 threads, and [`assemble_rhs`] the same residual;
    /// each vertex has ~40 incident edges, so a different summation order shows in the bits.
    /// Planted: the gather in reversed edge order differs.
    #[test]
    fn gather_assembly_matches_the_edge_order_sums() {
        let (n, m) = (200, 4000);
        let (f, edges) = random_system(0x5851_f42d_4c95_7f2d, n, m);
        let bits = |d: &[[f64; 3]], r: &[f64], b: &[[f64; 4]]| -> Vec<u64> {
            d.iter().flatten().chain(r).chain(b.iter().flatten()).map(|x| x.to_bits()).collect()
        };
        let (mut d0, mut r0, mut b0) = (vec![[0.0; 3]; n], vec![0.0; 2 * n], vec![[0.0; 4]; m]);
        assemble_system_serial(&edges, &f, &mut b0, &mut d0, &mut r0).unwrap();
        let want = bits(&d0, &r0, &b0);
        let inc = Incidence::new(n, &edges);
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let (mut d, mut r, mut b) = (vec![[9.0; 3]; n], vec![9.0; 2 * n], vec![[9.0; 4]; m]);
            pool.install(|| assemble_system(&edges, &inc, &f, &mut b, &mut d, &mut r)).unwrap();
            assert!(bits(&d, &r, &b) == want, "gather assembly differs from the serial sums ({threads} threads)");
            let mut r2 = vec![9.0; 2 * n];
            pool.install(|| assemble_rhs(&edges, &inc, &f, &mut r2)).unwrap();
            assert_eq!(r2.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), r0.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        }
        // planted: each vertex's edges summed in reverse order
        let mut rev = Incidence::new(n, &edges);
        for v in 0..n {
            let (s, e) = (rev.slots.start[v], rev.slots.start[v + 1]);
            rev.slots.items[s..e].reverse();
        }
        let (mut d, mut r, mut b) = (vec![[0.0; 3]; n], vec![0.0; 2 * n], vec![[0.0; 4]; m]);
        assemble_system(&edges, &rev, &f, &mut b, &mut d, &mut r).unwrap();
        assert!(bits(&d, &r, &b) != want, "a reversed summation order should change some bits");
    }

    /// [`NewtonPattern::from_ends`] is the pattern [`NewtonPattern::new`] reads off the
    /// triplet matrix (column pointers, rows, each triplet's position and first flag), on a
    /// graph with a repeated edge, an edge both of whose ends map to one master (a tied
    /// landmark's two copies) and an isolated vertex. Planted: the pattern of all but the last
    /// three edges differs.
    #[test]
    fn pattern_from_ends_matches_the_triplet_pattern() {
        let n = 7;
        let ends = [(0usize, 1usize), (1, 2), (2, 3), (3, 4), (4, 0), (1, 3), (1, 2), (5, 5), (0, 5)];
        let e = |i: usize| ends[i];
        let a = newton_matrix(n, e, &vec![[0.0; 4]; ends.len()], &vec![[1.0, 0.0, 1.0]; n]).unwrap();
        let want = NewtonPattern::new(&a, n, e, ends.len()).unwrap();
        let got = NewtonPattern::from_ends(n, e, ends.len()).unwrap();
        let key = |p: &NewtonPattern| (p.n, p.ends.clone(), p.col_ptr.clone(), p.row_idx.clone(), p.pos.clone(), p.first.clone());
        assert!(key(&got) == key(&want), "from_ends differs from the triplet pattern");
        let short = NewtonPattern::from_ends(n, e, ends.len() - 3).unwrap();
        let want_short = NewtonPattern::new(&newton_matrix(n, e, &vec![[0.0; 4]; ends.len() - 3], &vec![[1.0, 0.0, 1.0]; n]).unwrap(), n, e, ends.len() - 3).unwrap();
        assert!(key(&short) == key(&want_short));
        assert!(key(&short) != key(&want), "a pattern without the last edges must differ");
        // an end beyond n is refused
        assert!(NewtonPattern::from_ends(3, e, ends.len()).is_none());
    }
}
