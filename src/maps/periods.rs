//! Periods and integration of discrete 1-forms, and the invariant checks shared by the
//! holomorphic maps ([`super::holomorphic`]) and the genus-0 maps ([`super::slit`]).
//!
//! A 1-form is stored per edge along the canonical half-edge `edge_halfedge(e)` (see
//! [`crate::dec`]). A complex 1-form `η = α + iβ` is a pair of real ones.
//!
//! * [`loop_period`]: `∮_γ ω = Σ_{h∈γ} ω(h)` along a closed loop of half-edges (Eq. 3.7),
//!   compensated sum;
//! * [`integrate`]: `F(v) = ∫_{root}^{v} ω` along a breadth-first spanning tree; path
//!   independent when ω is closed and its periods vanish (exact forms, or any closed form on a
//!   simply connected mesh);
//! * [`integrate_sliced`]: the same on a surface sliced open ([`Sliced`]), with the form of
//!   the original surface (Eq. 6.17 without exp, the layout of a fundamental domain);
//! * [`form_checks`], [`layout_checks`]: closedness `max |dω|`, harmonicity `max |δω|`
//!   (both from `verify::forms`, relative to the size of the form), flips (exact
//!   `orient2d`, `verify::flips`) and `max |μ|` (`verify::cauchy_riemann`).
use super::MapError;
use crate::dec::operators::halfedge_form;
use crate::metric::curvature::compensated_sum;
use crate::metric::EdgeLengths;
use crate::report::Check;
use crate::topology::cut::Sliced;
use crate::{EdgeId, FaceId, HalfEdgeMesh, HalfedgeId, VertexId};
use std::collections::VecDeque;

/// `∮_γ ω` along the closed loop `lp` (half-edge ids of `mesh`, head to tail), with the
/// per-edge form `omega` (canonical direction). Compensated summation.
pub fn loop_period(mesh: &HalfEdgeMesh, omega: &[f64], lp: &[HalfedgeId]) -> Result<f64, MapError> {
    check_form(mesh, omega)?;
    let mut terms = Vec::with_capacity(lp.len());
    for &h in lp {
        if h.idx() >= mesh.n_halfedges() {
            return Err(MapError::InvalidParameter(format!(
                "loop half-edge {h} does not exist (the mesh has {} half-edges)",
                mesh.n_halfedges()
            )));
        }
        terms.push(halfedge_form(mesh, omega, h));
    }
    Ok(compensated_sum(terms))
}

/// Error unless `omega` has one finite value per edge.
pub(crate) fn check_form(mesh: &HalfEdgeMesh, omega: &[f64]) -> Result<(), MapError> {
    if omega.len() != mesh.n_edges() {
        return Err(MapError::InvalidParameter(format!(
            "1-form has {} values, the mesh has {} edges",
            omega.len(),
            mesh.n_edges()
        )));
    }
    if let Some(e) = omega.iter().position(|x| !x.is_finite()) {
        return Err(MapError::Solver(format!("1-form value on edge {e} is {}", omega[e])));
    }
    Ok(())
}

/// Breadth-first integration of half-edge values `value(h)` (with `value(twin h) = −value(h)`)
/// from `root` over the connectivity `mesh`; `F(root) = 0`. Errors if a vertex is not
/// reached (several components).
fn integrate_by(mesh: &HalfEdgeMesh, root: VertexId, value: impl Fn(HalfedgeId) -> f64) -> Result<Vec<f64>, MapError> {
    let nv = mesh.n_vertices();
    if root.idx() >= nv {
        return Err(MapError::InvalidParameter(format!("root vertex {root} does not exist ({nv} vertices)")));
    }
    let mut out = vec![f64::NAN; nv];
    let mut seen = vec![false; nv];
    let mut queue = VecDeque::new();
    out[root.idx()] = 0.0;
    seen[root.idx()] = true;
    queue.push_back(root);
    while let Some(v) = queue.pop_front() {
        // every face around v gives both of its other corners: head(h) along h, and
        // tail(prev h) against prev h (so boundary edges are crossed in either direction)
        for h in mesh.outgoing(v) {
            let p = mesh.prev(h);
            for (w, dv) in [(mesh.head(h), value(h)), (mesh.tail(p), -value(p))] {
                if !seen[w.idx()] {
                    seen[w.idx()] = true;
                    out[w.idx()] = out[v.idx()] + dv;
                    queue.push_back(w);
                }
            }
        }
    }
    if let Some(v) = seen.iter().position(|s| !s) {
        return Err(MapError::InvalidParameter(format!(
            "vertex {v} is not reachable from the root vertex {root}: the mesh is not connected"
        )));
    }
    Ok(out)
}

/// `F(v) = ∫_{root}^{v} ω` along a breadth-first spanning tree of `mesh` (`F(root) = 0`).
/// Path independent when ω is closed with zero periods; otherwise the tree fixes the branch.
pub fn integrate(mesh: &HalfEdgeMesh, omega: &[f64], root: VertexId) -> Result<Vec<f64>, MapError> {
    check_form(mesh, omega)?;
    integrate_by(mesh, root, |h| halfedge_form(mesh, omega, h))
}

/// The value on half-edge `h` of the sliced surface of a form of the original surface:
/// interior half-edge `3f + k` of the sliced mesh is interior half-edge `3f + k` of the
/// original; a boundary half-edge of the sliced mesh takes minus the value of its twin.
fn sliced_value(original: &HalfEdgeMesh, sliced: &HalfEdgeMesh, omega: &[f64], h: HalfedgeId) -> f64 {
    let nint = sliced.n_interior_halfedges();
    let (g, s) = if h.idx() < nint { (h, 1.0) } else { (sliced.twin(h), -1.0) };
    s * halfedge_form(original, omega, g)
}

/// `F(v) = ∫_{root}^{v} ω` on the sliced surface `sliced` for a closed 1-form `omega` of
/// the original surface `original` (per original edge). On a fundamental domain (a
/// topological disk) the result is path independent; the two copies of a cut vertex differ
/// by the period of ω along the loop crossing the cut there.
pub fn integrate_sliced(
    original: &HalfEdgeMesh,
    sliced: &Sliced,
    omega: &[f64],
    root: VertexId,
) -> Result<Vec<f64>, MapError> {
    check_form(original, omega)?;
    check_sliced(original, sliced)?;
    integrate_by(&sliced.mesh, root, |h| sliced_value(original, &sliced.mesh, omega, h))
}

/// Error unless `sliced` was cut from `original` (same faces).
pub(crate) fn check_sliced(original: &HalfEdgeMesh, sliced: &Sliced) -> Result<(), MapError> {
    if sliced.mesh.n_faces() != original.n_faces() || sliced.to_original.iter().any(|v| v.idx() >= original.n_vertices())
    {
        return Err(MapError::InvalidParameter(format!(
            "the sliced surface ({} faces) was not cut from this mesh ({} faces)",
            sliced.mesh.n_faces(),
            original.n_faces()
        )));
    }
    Ok(())
}

/// The edge list `[tail, head]` of the canonical half-edges (the orientation 1-forms are
/// stored in), for the `verify` checkers.
pub fn edge_list(mesh: &HalfEdgeMesh) -> Vec<[u32; 2]> {
    (0..mesh.n_edges())
        .map(|e| {
            let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
            [a.0, b.0]
        })
        .collect()
}

/// Per-face side lengths `l[k]` opposite corner `k` (the `verify` convention).
pub fn face_lengths(mesh: &HalfEdgeMesh, lengths: &EdgeLengths) -> Vec<[f64; 3]> {
    (0..mesh.n_faces()).map(|f| lengths.face_lengths(mesh, FaceId::from_idx(f))).collect()
}

/// Tolerances of [`form_checks`] and [`layout_checks`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckTolerances {
    /// Relative tolerance of closedness and harmonicity: `max_f |dω(f)| ≤ tol · max_e |ω_e|`
    /// and `max_i |δω_i| ≤ tol · max_i Σ_j |w_ij ω_ij|` (dimensionless).
    pub form: f64,
    /// Largest accepted `max |μ|` of a layout (dimensionless; `|μ| < 1` means the face keeps
    /// its orientation, 0 is conformal).
    pub mu: f64,
}

impl Default for CheckTolerances {
    fn default() -> Self {
        CheckTolerances { form: 1e-8, mu: 0.9 }
    }
}

/// Closedness (`dω = 0` per face, Eq. 3.4) and harmonicity (`δω = 0` at the vertices,
/// Eq. 3.5–3.6) of the 1-form `omega`, by the independent `verify::forms` checkers, with
/// tolerances relative to the size of the form (see [`CheckTolerances::form`]). The checks
/// are named `"{name}_closedness"` and `"{name}_harmonicity"`. `all_vertices` also checks
/// boundary vertices (Neumann fields); otherwise only interior ones (Dirichlet problems).
#[allow(clippy::too_many_arguments)]
pub fn form_checks(
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    face_lengths: &[[f64; 3]],
    weights: &[f64],
    omega: &[f64],
    name: &str,
    all_vertices: bool,
    rel_tol: f64,
) -> Vec<Check> {
    match verify::forms::FormChecker::new(triangles, edges, Some(face_lengths)) {
        Ok(checker) => form_checks_with(&checker, triangles, edges, weights, omega, name, all_vertices, rel_tol),
        Err(e) => ["closedness", "harmonicity"]
            .iter()
            .map(|what| Check {
                name: format!("{name}_{what}"),
                value: verify::UNBOUNDED,
                tolerance: rel_tol,
                pass: false,
                detail: format!("the form could not be checked: {e}"),
                reason: "the checker needs a consistent edge list and face lengths".into(),
            })
            .collect(),
    }
}

/// [`form_checks`] over a prebuilt [`verify::forms::FormChecker`] of the same mesh (the same
/// checks, scales, names and reasons; the edge index, face sides and cotangent weights are
/// built once per mesh instead of once per check).
#[allow(clippy::too_many_arguments)]
pub fn form_checks_with(
    checker: &verify::forms::FormChecker,
    triangles: &[[u32; 3]],
    edges: &[[u32; 2]],
    weights: &[f64],
    omega: &[f64],
    name: &str,
    all_vertices: bool,
    rel_tol: f64,
) -> Vec<Check> {
    let scale_e = omega.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let n = triangles.iter().flatten().map(|&v| v as usize + 1).max().unwrap_or(0);
    let mut vertex_scale = vec![0.0f64; n];
    for ((e, w), o) in edges.iter().zip(weights).zip(omega) {
        let s = (w * o).abs();
        for &v in e {
            if let Some(x) = vertex_scale.get_mut(v as usize) {
                *x += s;
            }
        }
    }
    let scale_v = vertex_scale.iter().fold(0.0f64, |m, x| m.max(*x));
    let mut c = checker.closedness(omega, rel_tol * scale_e.max(f64::MIN_POSITIVE)).because(format!(
        "relative {rel_tol:e} of max |omega_e|: the form is built closed (integer cochain plus an exact part), so dω is rounding of three O(max |omega|) terms"
    ));
    c.name = format!("{name}_closedness");
    let mask: Option<Vec<bool>> = if all_vertices { Some(vec![true; n]) } else { None };
    let mut h = checker.harmonicity(omega, mask.as_deref(), rel_tol * scale_v.max(f64::MIN_POSITIVE)).because(format!(
        "relative {rel_tol:e} of max_i sum_j |w_ij omega_ij|: the co-closedness is a sparse direct solve (relative residual ~1e-13), so δω is rounding of the vertex sums"
    ));
    h.name = format!("{name}_harmonicity");
    vec![c, h]
}

/// Flip count of the planar layout `uv` of `triangles` (exact `orient2d`; tolerance 0 faces)
/// and its `max |μ|` against the source metric `face_lengths` (tolerance `mu_tol`), named
/// `"{name}_flips"` and `"{name}_max_abs_mu"`. Also returns the number of flipped or
/// zero-area faces.
pub fn layout_checks(
    triangles: &[[u32; 3]],
    face_lengths: &[[f64; 3]],
    uv: &[[f64; 2]],
    name: &str,
    mu_tol: f64,
) -> (Vec<Check>, usize) {
    let fr = verify::flips::flip_report(triangles, uv, verify::flips::ExpectedOrientation::CounterClockwise);
    let bad = fr.flipped + fr.zero_area + fr.invalid;
    let mut c = fr
        .check()
        .because("exact orient2d: a conformal layout keeps every face's orientation, one flipped face is a fold");
    c.name = format!("{name}_flips");
    let mut m = verify::cauchy_riemann::beltrami_lengths(triangles, face_lengths, uv).check(mu_tol).because(format!(
        "fold test: |mu| < 1 means the face keeps its orientation; {mu_tol} leaves room for the O(h) |mu| of coarse faces (this is not the conformality check)"
    ));
    m.name = format!("{name}_max_abs_mu");
    (vec![c, m], bad)
}

/// The conformality check of a planar layout `uv` of `triangles` against the source metric
/// `face_lengths`: `verify::cauchy_riemann::BeltramiReport::conformality_check(constant)`,
/// area-weighted mean `|μ| ≤ constant · h` (`h` = mean side / √area, halving under midpoint
/// refinement), named `"{name}_mean_abs_mu"`. `constant` is the algorithm's promise (for
/// [`super::holomorphic::torus_map`]: [`super::holomorphic::TORUS_CONFORMALITY_CONSTANT`]).
/// The reason names the measured figures and `constant`.
pub fn conformality_check(
    triangles: &[[u32; 3]],
    face_lengths: &[[f64; 3]],
    uv: &[[f64; 2]],
    name: &str,
    constant: f64,
) -> Check {
    let mut c = verify::cauchy_riemann::beltrami_lengths(triangles, face_lengths, uv).conformality_check(constant).because(
        format!("a piecewise-linear approximation of a conformal map has |mu| = O(h): measured mean |mu| / h constant under midpoint refinement, <= 2.3 on the corpus tori, <= 2.8 for genus >= 2 with zeros; {constant} is the promise; a smooth stretch keeps |mu| fixed and fails once h is small"),
    );
    c.name = format!("{name}_mean_abs_mu");
    c
}

/// The vertices of a closed half-edge loop, in order (tail of each half-edge), for the
/// `verify` period checkers.
pub fn loop_vertices(mesh: &HalfEdgeMesh, lp: &[HalfedgeId]) -> Vec<u32> {
    lp.iter().map(|&h| mesh.tail(h).0).collect()
}

