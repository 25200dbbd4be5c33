//! The evaluator of one Ricci flow (module doc of [`super`]): for conformal factors `u`, the
//! circle-packing edge lengths `l(u)` (Eq. 3.16's cosine laws in E², H², S²), the corner
//! angles, the angle sums (compensated) and the Hessian `H = ∂K/∂u` in a fixed CSC pattern,
//! with the certified triangle inequality deciding whether `u` is admissible.
use super::super::circle_packing::radius_from_u;
use super::{Geometry, MAX_NAMED, MAX_STEP_FACES, PI_LO};
use crate::hyperbolic::cosine_law::{self, check_lengths};
use crate::linalg::sparse::csc_from_parts;
use crate::{EdgeId, FaceId, HalfEdgeMesh, VertexId};
use faer::sparse::SparseColMat;
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------------
// the evaluator: lengths, angles, curvature and Hessian for given u

/// Why an evaluation at some `u` failed.
#[derive(Debug, Clone, Default)]
pub(super) struct Invalid {
    pub(super) vertices: Vec<usize>,
    pub(super) faces: Vec<usize>,
    pub(super) n_vertices: usize,
    pub(super) n_faces: usize,
    /// Every inadmissible face while there are at most [`MAX_STEP_FACES`] (empty beyond):
    /// the line search finds its next step from them.
    pub(super) step_faces: Vec<usize>,
    pub(super) reason: Option<String>,
    /// Only the Hessian failed (a non-finite entry): the lengths and angles are valid.
    pub(super) hessian_only: bool,
}

impl Invalid {
    /// Count the inadmissible face `f` (faces in increasing order): named while fewer than
    /// [`MAX_NAMED`], kept for the step while there are at most [`MAX_STEP_FACES`].
    fn count_face(&mut self, f: usize) {
        self.n_faces += 1;
        if self.faces.len() < MAX_NAMED {
            self.faces.push(f);
        }
        if self.n_faces <= MAX_STEP_FACES {
            self.step_faces.push(f);
        } else {
            self.step_faces.clear();
        }
    }

    pub(super) fn describe(&self, faces_v: &[[u32; 3]]) -> String {
        let mut s = String::new();
        if self.n_faces > 0 {
            let named: Vec<String> = self
                .faces
                .iter()
                .map(|&f| {
                    let t = faces_v[f];
                    format!("face {f} (vertices {}, {}, {})", t[0], t[1], t[2])
                })
                .collect();
            s.push_str(&format!(
                "{} face(s) violate the certified triangle inequality, e.g. {}",
                self.n_faces,
                named.join(", ")
            ));
        }
        if self.n_vertices > 0 {
            if !s.is_empty() {
                s.push_str("; ");
            }
            s.push_str(&format!(
                "{} vertex/vertices leave the admissible conformal factors, e.g. {:?}",
                self.n_vertices, self.vertices
            ));
        }
        if let Some(r) = &self.reason {
            if !s.is_empty() {
                s.push_str("; ");
            }
            s.push_str(r);
        }
        s
    }
}

/// Precomputed connectivity and buffers of one flow.
pub(super) struct Evaluator<'a> {
    pub(super) g: Geometry,
    pub(super) eta: &'a [f64],
    pub(super) n: usize,
    pub(super) face_v: Vec<[u32; 3]>,
    /// Edge opposite corner k.
    pub(super) face_e: Vec<[u32; 3]>,
    pub(super) edge_v: Vec<[u32; 2]>,
    pub(super) is_boundary: Vec<bool>,
    // per vertex
    pub(super) r: Vec<f64>,
    pub(super) sr: Vec<f64>,
    pub(super) cr: Vec<f64>,
    // per edge
    pub(super) l: Vec<f64>,
    pub(super) sl: Vec<f64>,
    /// `∂l_e/∂u_a`, `∂l_e/∂u_b` for the edge `e = (a, b)` of `edge_v` (filled with the
    /// Hessian: each edge's are shared by its two faces)
    pub(super) dl: Vec<[f64; 2]>,
    // per vertex
    pub(super) angle_sum: Vec<f64>,
    /// Rounding error of `angle_sum` (compensated summation, TwoSum).
    pub(super) angle_lo: Vec<f64>,
    // Hessian H = ∂K/∂u in CSC with a fixed pattern
    pub(super) col_ptr: Vec<usize>,
    pub(super) row_idx: Vec<usize>,
    pub(super) val: Vec<f64>,
    pub(super) face_pos: Vec<[u32; 9]>,
    /// Per face its terms of the last evaluation (buffer of [`Self::evaluate`]).
    face_terms: Vec<FaceTerms>,
}

/// Elements per parallel task of [`Evaluator::evaluate`].
const PAR_CHUNK: usize = 2048;

/// One face's part of an evaluation.
#[derive(Clone, Copy, Default)]
struct FaceTerms {
    ok: bool,
    theta: [f64; 3],
    jac: [[f64; 3]; 3],
}

impl<'a> Evaluator<'a> {
    pub(super) fn new(mesh: &HalfEdgeMesh, g: Geometry, eta: &'a [f64]) -> Evaluator<'a> {
        let n = mesh.n_vertices();
        let nf = mesh.n_faces();
        let ne = mesh.n_edges();
        let mut face_v = Vec::with_capacity(nf);
        let mut face_e = Vec::with_capacity(nf);
        for f in 0..nf {
            let fid = FaceId::from_idx(f);
            let vs = mesh.face_vertices(fid);
            let es = mesh.face_edges(fid);
            face_v.push([vs[0].0, vs[1].0, vs[2].0]);
            // face_edges[k] joins corners k, k+1: opposite corner k+2.
            face_e.push([es[1].0, es[2].0, es[0].0]);
        }
        let edge_v = (0..ne)
            .map(|e| {
                let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
                [a.0, b.0]
            })
            .collect();
        let is_boundary = (0..n).map(|v| mesh.is_boundary_vertex(VertexId::from_idx(v))).collect();
        // Pattern: vertex adjacency plus diagonal, rows sorted per column: per column its
        // face neighbours (two per incident face) and itself, in one flat buffer (no
        // per-vertex allocation), sorted and deduplicated.
        let mut start = vec![0usize; n + 1];
        for t in &face_v {
            for &v in t {
                start[v as usize + 1] += 2;
            }
        }
        for j in 0..n {
            start[j + 1] += start[j] + 1;
        }
        let mut fill: Vec<usize> = start[..n].to_vec();
        let mut flat = vec![0usize; start[n]];
        for t in &face_v {
            for k in 0..3 {
                let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
                flat[fill[a]] = b;
                fill[a] += 1;
                flat[fill[b]] = a;
                fill[b] += 1;
            }
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(start[n]);
        col_ptr.push(0);
        for j in 0..n {
            let rows = &mut flat[start[j]..start[j + 1]];
            rows[rows.len() - 1] = j;
            rows.sort_unstable();
            let first = row_idx.len();
            for &i in rows.iter() {
                if row_idx.len() == first || row_idx[row_idx.len() - 1] != i {
                    row_idx.push(i);
                }
            }
            col_ptr.push(row_idx.len());
        }
        drop(flat);
        let pos = |i: usize, j: usize| -> u32 {
            let s = &row_idx[col_ptr[j]..col_ptr[j + 1]];
            // (i, j) is in the pattern by construction
            (col_ptr[j] + s.binary_search(&i).unwrap_or(0)) as u32
        };
        let face_pos = face_v
            .iter()
            .map(|t| {
                let mut p = [0u32; 9];
                for a in 0..3 {
                    for b in 0..3 {
                        p[3 * a + b] = pos(t[a] as usize, t[b] as usize);
                    }
                }
                p
            })
            .collect();
        let nnz = row_idx.len();
        Evaluator {
            g,
            eta,
            n,
            face_v,
            face_e,
            edge_v,
            is_boundary,
            r: vec![0.0; n],
            sr: vec![0.0; n],
            cr: vec![0.0; n],
            l: vec![0.0; ne],
            sl: vec![0.0; ne],
            dl: vec![[0.0; 2]; ne],
            angle_sum: vec![0.0; n],
            angle_lo: vec![0.0; n],
            col_ptr,
            row_idx,
            val: vec![0.0; nnz],
            face_pos,
            face_terms: Vec::new(),
        }
    }

    /// Lengths, angles and curvature at `u` (and the Hessian when `hessian`). On failure the
    /// buffers hold garbage and the failing elements are returned.
    ///
    /// The radii, the edge lengths and each face's angles and angle derivatives are computed
    /// element by element in parallel (each a function of its own inputs only); the angle sums
    /// (compensated) and the Hessian entries are then accumulated serially in face order, and
    /// the failures are named in element order: the same bits and the same verdict as the
    /// serial loops on any number of threads (`evaluation_is_the_same_on_any_thread_count`).
    pub(super) fn evaluate(&mut self, u: &[f64], hessian: bool) -> Result<(), Invalid> {
        use rayon::prelude::*;
        let g = self.g;
        let mut bad = Invalid::default();
        let vertex_ok = self
            .r
            .par_iter_mut()
            .zip(self.sr.par_iter_mut())
            .zip(self.cr.par_iter_mut())
            .zip(u.par_iter())
            .with_min_len(PAR_CHUNK)
            .all(|(((r, sr), cr), &ui)| match vertex_radius(g, ui) {
                Some((a, b, c)) => {
                    (*r, *sr, *cr) = (a, b, c);
                    true
                }
                None => false,
            });
        if !vertex_ok {
            for (i, &ui) in u.iter().enumerate() {
                if vertex_radius(g, ui).is_none() {
                    bad.n_vertices += 1;
                    if bad.vertices.len() < MAX_NAMED {
                        bad.vertices.push(i);
                    }
                }
            }
            return Err(bad);
        }
        {
            let mut l = std::mem::take(&mut self.l);
            let mut sl = std::mem::take(&mut self.sl);
            let mut dl = std::mem::take(&mut self.dl);
            let this = &*self;
            let (r, sr, eta, edge_v) = (&this.r, &this.sr, this.eta, &this.edge_v);
            let edges_ok = l
                .par_iter_mut()
                .zip(sl.par_iter_mut())
                .zip(dl.par_iter_mut())
                .enumerate()
                .with_min_len(PAR_CHUNK)
                .all(|(e, ((le, sle), dle))| {
                    let [a, b] = edge_v[e];
                    let (a, b) = (a as usize, b as usize);
                    match edge_length(g, r[a], r[b], sr[a], sr[b], eta[e]) {
                        Some((x, sx)) => {
                            *le = x;
                            *sle = sx;
                            if hessian {
                                *dle = [this.dl_du(a, b, eta[e], x, sx), this.dl_du(b, a, eta[e], x, sx)];
                            }
                            true
                        }
                        None => false,
                    }
                });
            self.l = l;
            self.sl = sl;
            self.dl = dl;
            if !edges_ok {
                for (e, &[a, b]) in self.edge_v.iter().enumerate() {
                    let (a, b) = (a as usize, b as usize);
                    if edge_length(g, self.r[a], self.r[b], self.sr[a], self.sr[b], self.eta[e]).is_none() {
                        bad.reason = Some(format!(
                            "edge {e} (vertices {a}-{b}) has no length for radii {}, {} and weight {}",
                            self.r[a], self.r[b], self.eta[e]
                        ));
                        return Err(bad);
                    }
                }
            }
        }
        // the certified triangle inequality of every face first (the lengths only): a trial
        // step that breaks it (the flows' first full Newton steps on cut surfaces) is rejected
        // without the angles and the Hessian, about half of an evaluation (conte69's cut
        // cortex: 2 such trials per flow). Its failing faces are named in face order, as the
        // serial loop below names them.
        let lengths_ok = {
            let this = &*self;
            (0..this.face_v.len()).into_par_iter().with_min_len(PAR_CHUNK).all(|f| this.face_lengths_ok(f))
        };
        if !lengths_ok {
            for f in 0..self.face_v.len() {
                if !self.face_lengths_ok(f) {
                    bad.count_face(f);
                }
            }
            return Err(bad);
        }
        // per face: its angles and (with the Hessian) its symmetrized angle Jacobian
        let mut terms = std::mem::take(&mut self.face_terms);
        terms.resize(self.face_v.len(), FaceTerms::default());
        {
            let this = &*self;
            terms.par_iter_mut().enumerate().with_min_len(PAR_CHUNK).for_each(|(f, out)| *out = this.face_terms(f, hessian));
        }
        self.angle_sum.iter_mut().for_each(|x| *x = 0.0);
        self.angle_lo.iter_mut().for_each(|x| *x = 0.0);
        if hessian {
            self.val.iter_mut().for_each(|x| *x = 0.0);
        }
        for (f, term) in terms.iter().enumerate() {
            if !term.ok {
                bad.count_face(f);
                continue;
            }
            if bad.n_faces > 0 {
                // the evaluation fails: the remaining faces are only counted (same test, same
                // flag), their angle sums and Hessian entries would be discarded
                continue;
            }
            let t = self.face_v[f];
            for k in 0..3 {
                // TwoSum: the rounding of each addition is kept in angle_lo
                let v = t[k] as usize;
                let (a, b) = (self.angle_sum[v], term.theta[k]);
                let s = a + b;
                let bb = s - a;
                self.angle_lo[v] += (a - (s - bb)) + (b - bb);
                self.angle_sum[v] = s;
            }
            if hessian {
                let p = &self.face_pos[f];
                for a in 0..3 {
                    for b in 0..3 {
                        // H = ∂K/∂u = −Σ ∂θ/∂u
                        self.val[p[3 * a + b] as usize] -= term.jac[a][b];
                    }
                }
            }
        }
        self.face_terms = terms;
        if bad.n_faces > 0 {
            return Err(bad);
        }
        if hessian {
            if let Some(p) = self.val.iter().position(|v| !v.is_finite()) {
                bad.reason = Some(format!("Hessian entry {p} is not finite"));
                bad.hessian_only = true;
                return Err(bad);
            }
        }
        Ok(())
    }

    /// Whether face `f`'s current lengths pass the certified triangle inequality
    /// ([`check_lengths`]).
    fn face_lengths_ok(&self, f: usize) -> bool {
        let es = self.face_e[f];
        check_lengths(self.g, [self.l[es[0] as usize], self.l[es[1] as usize], self.l[es[2] as usize]]).is_ok()
    }

    /// Face `f`'s angles and (with `hessian`) its symmetrized Jacobian `∂θ/∂u` from the current
    /// lengths (which passed [`Self::face_lengths_ok`]) and their derivatives; `ok: false`
    /// where the angles fail.
    fn face_terms(&self, f: usize, hessian: bool) -> FaceTerms {
        let g = self.g;
        let t = self.face_v[f];
        let es = self.face_e[f];
        let l = [self.l[es[0] as usize], self.l[es[1] as usize], self.l[es[2] as usize]];
        let Ok(data) = cosine_law::angle_data_unchecked(g, l, hessian) else {
            return FaceTerms::default();
        };
        let mut jac = [[0.0f64; 3]; 3];
        if hessian {
            let d = cosine_law::derivatives_from_data(&data);
            // M[m][c] = ∂l_m/∂u_c for the edge m opposite corner m (zero for c = m).
            let mut m = [[0.0f64; 3]; 3];
            for k in 0..3 {
                let (a, b) = ((k + 1) % 3, (k + 2) % 3);
                let e = es[k] as usize;
                // the edge's derivatives in its own vertex order (the same evaluation of
                // `dl_du` the face would make)
                let [d0, d1] = self.dl[e];
                if t[a] == self.edge_v[e][0] {
                    m[k][a] = d0;
                    m[k][b] = d1;
                } else {
                    m[k][a] = d1;
                    m[k][b] = d0;
                }
            }
            for i in 0..3 {
                for c in 0..3 {
                    jac[i][c] = d[i][0] * m[0][c] + d[i][1] * m[1][c] + d[i][2] * m[2][c];
                }
            }
            for i in 0..3 {
                for c in (i + 1)..3 {
                    let s = 0.5 * (jac[i][c] + jac[c][i]);
                    jac[i][c] = s;
                    jac[c][i] = s;
                }
            }
            if g == Geometry::Euclidean {
                for i in 0..3 {
                    jac[i][i] = -(jac[i][(i + 1) % 3] + jac[i][(i + 2) % 3]);
                }
            }
        }
        FaceTerms { ok: true, theta: data.theta, jac }
    }

    /// Whether each of `faces` is admissible at `u` by the test of [`Self::evaluate`] (the
    /// certified triangle inequality, then the angles), computing only their corners' radii
    /// and their edges' lengths, bit for bit as `evaluate` does. The buffers are untouched.
    pub(super) fn faces_admissible(&self, u: &[f64], faces: &[usize]) -> bool {
        let g = self.g;
        let radius = |v: usize| vertex_radius(g, u[v]).map(|(r, s, _)| (r, s));
        faces.iter().all(|&f| {
            let mut l = [0.0; 3];
            for (k, &e) in self.face_e[f].iter().enumerate() {
                let e = e as usize;
                let [a, b] = self.edge_v[e];
                let (Some((ra, sa)), Some((rb, sb))) = (radius(a as usize), radius(b as usize)) else {
                    return false;
                };
                match edge_length(g, ra, rb, sa, sb, self.eta[e]) {
                    Some((le, _)) => l[k] = le,
                    None => return false,
                }
            }
            check_lengths(g, l).and_then(|_| cosine_law::angle_data_unchecked(g, l, false)).is_ok()
        })
    }

    /// `∂l/∂u_a` for the edge `(a, b)` with weight `eta`, length `l`, `S(l)` = `sl`.
    #[inline(always)]
    pub(super) fn dl_du(&self, a: usize, b: usize, eta: f64, l: f64, sl: f64) -> f64 {
        let (ra, rb) = (self.r[a], self.r[b]);
        match self.g {
            // l ∂l/∂r_a = r_a + r_b η, ∂r/∂u = r.
            Geometry::Euclidean => ra * (ra + rb * eta) / l,
            // sinh l ∂l/∂r_a = sinh r_a cosh r_b + cosh r_a sinh r_b η, ∂r/∂u = sinh r.
            Geometry::Hyperbolic => {
                let num = if eta < 0.0 {
                    (ra - rb).sinh() + self.cr[a] * self.sr[b] * (1.0 + eta)
                } else {
                    self.sr[a] * self.cr[b] + self.cr[a] * self.sr[b] * eta
                };
                self.sr[a] * num / sl
            }
            // sin l ∂l/∂r_a = sin r_a cos r_b + cos r_a sin r_b η, ∂r/∂u = sin r.
            Geometry::Spherical => {
                let num = if eta < 0.0 {
                    (ra - rb).sin() + self.cr[a] * self.sr[b] * (1.0 + eta)
                } else {
                    self.sr[a] * self.cr[b] + self.cr[a] * self.sr[b] * eta
                };
                self.sr[a] * num / sl
            }
        }
    }

    /// Curvature `K_i` from the current angle sums.
    /// `K_i = 2π − Σθ` (π at boundary vertices), evaluated without the two systematic
    /// roundings of a naive f64 evaluation: the angle sum is compensated (TwoSum) and the
    /// rounding of `2π` itself (`2π − fl(2π) ≈ 2.4e-16`) is added back. Without the latter
    /// every converged vertex is left with a true curvature of +2.4e-16, which sums to
    /// `V·2.4e-16` over the surface (1.9e-10 at 786k vertices) and shows as a relation
    /// residual of the Fuchsian group growing linearly with the mesh size.
    pub(super) fn curvature_into(&self, k: &mut [f64]) {
        for i in 0..self.n {
            let (full, lo) = if self.is_boundary[i] { (PI, PI_LO) } else { (2.0 * PI, 2.0 * PI_LO) };
            k[i] = ((full - self.angle_sum[i]) - self.angle_lo[i]) + lo;
        }
    }

    pub(super) fn face_lengths(&self) -> Vec<[f64; 3]> {
        self.face_e
            .iter()
            .map(|es| [self.l[es[0] as usize], self.l[es[1] as usize], self.l[es[2] as usize]])
            .collect()
    }

    pub(super) fn matrix(&self) -> SparseColMat<usize, f64> {
        csc_from_parts(self.n, self.n, self.col_ptr.clone(), self.row_idx.clone(), self.val.clone())
    }

    /// Replace the rows and columns of `held` vertices by the identity.
    pub(super) fn hold_rows(&mut self, held: &[bool]) {
        for j in 0..self.n {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[p];
                if held[i] || held[j] {
                    self.val[p] = if i == j { 1.0 } else { 0.0 };
                }
            }
        }
    }
}

/// The circle radius `r` of conformal factor `u` and its `S(r)`, `C(r)` (E²: `r`, 1; H²:
/// sinh, cosh; S²: sin, cos), or `None` where `u` is not admissible.
#[inline(always)]
fn vertex_radius(g: Geometry, u: f64) -> Option<(f64, f64, f64)> {
    let r = radius_from_u(g, u).ok()?;
    Some(match g {
        Geometry::Euclidean => (r, r, 1.0),
        Geometry::Hyperbolic => (r, r.sinh(), r.cosh()),
        Geometry::Spherical => {
            let (s, c) = r.sin_cos();
            (r, s, c)
        }
    })
}

/// Circle-packing edge length and `S(l)` (`l`, `sinh l`, `sin l`) from radii `r` and their
/// `S(r)` (the same cancellation-free forms as [`super::circle_packing::edge_length`]).
#[inline(always)]
pub(super) fn edge_length(g: Geometry, ra: f64, rb: f64, sa: f64, sb: f64, eta: f64) -> Option<(f64, f64)> {
    if !(eta.is_finite() && eta >= -1.0) {
        return None;
    }
    let p = 1.0 + eta;
    let (l, sl) = match g {
        Geometry::Euclidean => {
            let d = ra - rb;
            let l = (d * d + 2.0 * ra * rb * p).sqrt();
            (l, l)
        }
        Geometry::Hyperbolic => {
            let h = (0.5 * (ra - rb)).sinh();
            let s = h * h + 0.5 * sa * sb * p;
            let q = s.sqrt();
            // sinh l = 2 sinh(l/2) cosh(l/2) = 2 q sqrt(1 + q²)
            (2.0 * q.asinh(), 2.0 * q * (1.0 + s).sqrt())
        }
        Geometry::Spherical => {
            let h = (0.5 * (ra - rb)).sin();
            let prod = 0.5 * sa * sb;
            let s = h * h + prod * p;
            let c0 = (0.5 * (ra + rb)).cos();
            let c = c0 * c0 + prod * (1.0 - eta);
            if c < 0.0 {
                return None;
            }
            let l = 2.0 * s.sqrt().atan2(c.sqrt());
            (l, l.sin())
        }
    };
    (l.is_finite() && l > 0.0 && sl.is_finite()).then_some((l, sl))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ricci::circle_packing::{triangle_angles_and_jacobian, u_from_radius};
    use rand::{Rng, SeedableRng};

    /// The `s × s` grid of vertices `i·s + j`, each square split along its diagonal
    /// `v → v + s + 1`.
    fn grid(s: u32) -> HalfEdgeMesh {
        let mut tris = Vec::new();
        for i in 0..s - 1 {
            for j in 0..s - 1 {
                let v = i * s + j;
                tris.push([v, v + 1, v + s + 1]);
                tris.push([v, v + s + 1, v + s]);
            }
        }
        HalfEdgeMesh::from_triangles((s * s) as usize, &tris).unwrap()
    }

    /// The parallel evaluation gives the serial one's bits (lengths, angle sums and their
    /// roundings, Hessian values) and the same verdict (failing faces named in face order) on
    /// 1 and 3 threads, on a 60×60 grid (7k faces: several parallel tasks) in H² with random
    /// radii and inversive distances. Planted: the angle sums accumulated in reversed face
    /// order differ in the bits, so an order change of the accumulation would show.
    #[test]
    fn evaluation_is_the_same_on_any_thread_count() {
        let mesh = grid(60);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let eta: Vec<f64> = (0..mesh.n_edges()).map(|_| rng.random_range(1.0..2.0)).collect();
        let u: Vec<f64> = (0..mesh.n_vertices()).map(|_| u_from_radius(Geometry::Hyperbolic, rng.random_range(0.1..0.15)).unwrap()).collect();
        // an inadmissible u: adjacent huge circles among small ones break their faces' inequality
        let mut u_bad = u.clone();
        for v in [70usize, 71, 131, 1801, 1802, 1862, 3000, 3001, 3061] {
            u_bad[v] = u_from_radius(Geometry::Hyperbolic, 6.0).unwrap();
        }
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut ev = Evaluator::new(&mesh, Geometry::Hyperbolic, &eta);
                ev.evaluate(&u, true).unwrap();
                let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                let good = (bits(&ev.l), bits(&ev.angle_sum), bits(&ev.angle_lo), bits(&ev.val));
                let bad = ev.evaluate(&u_bad, true).unwrap_err();
                ev.evaluate(&u, true).unwrap();
                (good, (bad.n_faces, bad.faces, bad.step_faces, bad.n_vertices), ev)
            })
        };
        let (g1, b1, ev) = run(1);
        let (g3, b3, _) = run(3);
        assert!(b1.0 > 0, "the planted circles must break faces");
        assert!(g1 == g3, "evaluation bits differ between 1 and 3 threads");
        assert_eq!(b1, b3);
        // planted: reversed accumulation order
        let mut sum = vec![0.0f64; mesh.n_vertices()];
        for (f, t) in ev.face_terms.iter().enumerate().rev() {
            for k in 0..3 {
                sum[ev.face_v[f][k] as usize] += t.theta[k];
            }
        }
        assert!(sum.iter().zip(&ev.angle_sum).any(|(a, b)| a.to_bits() != b.to_bits()), "a reversed order must show in the bits");
    }

    /// The evaluator's Hessian is symmetric bit for bit (each face's symmetrized Jacobian is
    /// subtracted at both positions of an entry, in face order), with and without held rows,
    /// in all three geometries on a 30×30 grid with random radii and inversive distances: the
    /// premise of the flow's refactorizations by value (`SparseCholesky::factor_values`, no
    /// symmetry check). Planted: one off-diagonal value moved by one ulp is found.
    #[test]
    fn evaluator_hessian_is_symmetric_bit_for_bit() {
        let mesh = grid(30);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        // the first (i, j), i ≠ j, whose mirror (j, i) does not hold the same bits
        let asymmetric = |ev: &Evaluator, val: &[f64]| -> Option<(usize, usize)> {
            (0..ev.n).find_map(|j| {
                (ev.col_ptr[j]..ev.col_ptr[j + 1]).find_map(|p| {
                    let i = ev.row_idx[p];
                    let col = &ev.row_idx[ev.col_ptr[i]..ev.col_ptr[i + 1]];
                    let q = ev.col_ptr[i] + col.binary_search(&j).ok()?;
                    (val[p].to_bits() != val[q].to_bits()).then_some((i, j))
                })
            })
        };
        for g in [Geometry::Euclidean, Geometry::Hyperbolic, Geometry::Spherical] {
            let eta: Vec<f64> = (0..mesh.n_edges()).map(|_| rng.random_range(0.3..1.5)).collect();
            let r = if g == Geometry::Spherical { 0.01..0.02 } else { 0.1..0.15 };
            let u: Vec<f64> = (0..mesh.n_vertices()).map(|_| u_from_radius(g, rng.random_range(r.clone())).unwrap()).collect();
            let mut ev = Evaluator::new(&mesh, g, &eta);
            ev.evaluate(&u, true).unwrap();
            assert_eq!(asymmetric(&ev, &ev.val), None, "{g:?}");
            let held: Vec<bool> = (0..ev.n).map(|v| v % 17 == 0).collect();
            ev.hold_rows(&held);
            assert_eq!(asymmetric(&ev, &ev.val), None, "{g:?} with held rows");
            // planted: one ulp off at an off-diagonal entry
            let p = (ev.col_ptr[40]..ev.col_ptr[41]).find(|&p| ev.row_idx[p] != 40).unwrap();
            let mut planted = ev.val.clone();
            planted[p] = f64::from_bits(planted[p].to_bits() + 1);
            assert!(asymmetric(&ev, &planted).is_some(), "{g:?}: the planted ulp must be found");
        }
    }

    /// The optimized per-face Jacobian of the evaluator equals the reference
    /// `triangle_angles_and_jacobian` (tested against central differences there).
    #[test]
    fn evaluator_hessian_matches_reference_jacobian() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mesh = HalfEdgeMesh::from_triangles(3, &[[0, 1, 2]]).unwrap();
        for g in [Geometry::Euclidean, Geometry::Hyperbolic, Geometry::Spherical] {
            let mut tested = 0;
            while tested < 200 {
                let r: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.05..1.2));
                let eta_f: [f64; 3] = std::array::from_fn(|_| rng.random_range(-0.5..2.0));
                let Ok(reference) = triangle_angles_and_jacobian(g, r, eta_f) else { continue };
                // eta per EdgeId: edge of face_edges[k] joins corners k, k+1 (opposite k+2)
                let es = mesh.face_edges(FaceId::from_idx(0));
                let mut eta = vec![0.0; 3];
                for k in 0..3 {
                    eta[es[k].idx()] = eta_f[(k + 2) % 3];
                }
                let u: Vec<f64> = r.iter().map(|&ri| u_from_radius(g, ri).unwrap()).collect();
                let mut ev = Evaluator::new(&mesh, g, &eta);
                ev.evaluate(&u, true).unwrap();
                let h = ev.matrix();
                for a in 0..3 {
                    assert!((ev.angle_sum[a] - reference.angles[a]).abs() <= 1e-15 * 4.0, "{g:?}");
                    for b in 0..3 {
                        let got = {
                            let col = &ev.row_idx[ev.col_ptr[b]..ev.col_ptr[b + 1]];
                            let p = ev.col_ptr[b] + col.iter().position(|&i| i == a).unwrap();
                            h.val()[p]
                        };
                        let want = -reference.jacobian[a][b];
                        assert!(
                            (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
                            "{g:?} r {r:?} eta {eta_f:?} ({a},{b}): {got} vs {want}"
                        );
                    }
                }
                tested += 1;
            }
        }
    }

    /// `faces_admissible` decides each face as `evaluate` does, bit for bit: on random radii
    /// and weights of a strip of triangles (admissible and not, in all three geometries), a
    /// face is admissible alone exactly when `evaluate` does not name it, and `evaluate`
    /// records every failing face in `step_faces` (`evaluate` names the faces failing the
    /// triangle inequality first, without computing angles; a face whose angles alone fail,
    /// non-finite by overflow, is named once every inequality holds — none in these samples). Planted: the weight of one edge of an
    /// admissible face moved below −1 makes that face inadmissible for both.
    #[test]
    fn faces_admissible_agrees_with_the_evaluation() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        // a strip of 8 triangles over 10 vertices
        let tris: Vec<[u32; 3]> = (0..8u32).map(|i| if i % 2 == 0 { [i, i + 1, i + 2] } else { [i + 1, i, i + 2] }).collect();
        let mesh = HalfEdgeMesh::from_triangles(10, &tris).unwrap();
        let (mut seen_bad, mut seen_good) = (0, 0);
        for g in [Geometry::Euclidean, Geometry::Hyperbolic, Geometry::Spherical] {
            for _ in 0..300 {
                let r: Vec<f64> = (0..10).map(|_| rng.random_range(0.05..1.2)).collect();
                let mut eta: Vec<f64> = (0..mesh.n_edges()).map(|_| rng.random_range(-0.95..3.0)).collect();
                let u: Vec<f64> = r.iter().map(|&ri| u_from_radius(g, ri).unwrap()).collect();
                let all: Vec<usize> = (0..mesh.n_faces()).collect();
                let bad_faces = {
                    let mut ev = Evaluator::new(&mesh, g, &eta);
                    match ev.evaluate(&u, false) {
                        Ok(()) => vec![],
                        Err(bad) if bad.reason.is_some() => {
                            // an edge without a length (S²) ends the evaluation before the
                            // faces: no face list, and the faces together are not admissible
                            assert!(bad.step_faces.is_empty() && !ev.faces_admissible(&u, &all), "{g:?}");
                            continue;
                        }
                        Err(bad) => {
                            assert_eq!(bad.step_faces.len(), bad.n_faces, "{g:?}");
                            bad.step_faces
                        }
                    }
                };
                let ev = Evaluator::new(&mesh, g, &eta);
                for f in 0..mesh.n_faces() {
                    let alone = ev.faces_admissible(&u, &[f]);
                    assert_eq!(alone, !bad_faces.contains(&f), "{g:?} face {f}");
                    if alone { seen_good += 1 } else { seen_bad += 1 }
                }
                assert_eq!(ev.faces_admissible(&u, &all), bad_faces.is_empty());
                // planted: one edge of an admissible face gets an impossible weight
                if let Some(f) = (0..mesh.n_faces()).find(|f| !bad_faces.contains(f)) {
                    let e = ev.face_e[f][0] as usize;
                    eta[e] = -1.5;
                    let planted = Evaluator::new(&mesh, g, &eta);
                    assert!(!planted.faces_admissible(&u, &[f]), "{g:?}: a weight below -1 passed");
                    let mut ev2 = Evaluator::new(&mesh, g, &eta);
                    assert!(ev2.evaluate(&u, false).is_err_and(|b| b.step_faces.contains(&f) || b.reason.is_some()));
                }
            }
        }
        assert!(seen_bad > 100 && seen_good > 100, "both verdicts exercised: {seen_bad} inadmissible, {seen_good} admissible");
    }
}
