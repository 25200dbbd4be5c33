//! Conformal maps of genus-0 surfaces with `n + 1` boundaries `γ_0 (outer), γ_1 … γ_n`
//! (dissertation §6.4.2, Alg. 9, §6.5.1): the planar annulus (Eq. 6.17 with exp), the
//! rectangle of a cylinder (Eq. 6.17 without exp) and the circular slit map.
//!
//! Every map takes the metric as edge lengths, so the heat-diffusion metric of §6.4.1 (or any
//! other) plugs in unchanged. Steps ([`genus_zero_basis`]):
//! 1. **Exact harmonic forms** (Eq. 6.12, 6.15): `f_k` harmonic (`L f_k = 0` at interior
//!    vertices, cotangent Laplacian Eq. 6.13) with `f_k = 1` on `γ_k`, `0` on every other
//!    boundary; `ω_k = d f_k`. One factorization serves all `k`.
//! 2. **Conjugates** `⋆ω_k` (§6.4.2 step 4, done in the space of discrete harmonic fields so
//!    that they are exactly closed): for each inner boundary `γ_j` a closed 1-form `τ_j` dual
//!    to a path of faces from `γ_j` to `γ_0` (`∮_{γ_i} τ_j = δ_ij` for inner `i`,
//!    `∮_{γ_0} τ_j = −1`), projected to the harmonic field `h_j = τ_j + d g_j` with
//!    `δ h_j = 0` at every vertex (Neumann: zero normal component, as `⋆df_k` has). Then
//!    `⋆ω_k = Σ_j C_kj h_j` from the wedge/star-wedge system of Eq. 3.14–3.15:
//!    `Σ_j C_kj ∫ω_i∧h_j = ∫ω_i∧⋆ω_k` for every `i`, i.e. `W Cᵀ = B` with `W_ij = ∫ω_i∧h_j`
//!    (`= ∮_{γ_i} h_j = δ_ij` by Stokes, checked) and `B_ik = ∫ω_i∧⋆ω_k = f_iᵀ L f_k`.
//!    Consequently `∮_{γ_i} ⋆ω_k = C_ki` is the flux of `f_k` through `γ_i`.
//! 3. **Period condition** (Eq. 6.16): `η = Σ_k λ_k (ω_k + i⋆ω_k)` with
//!    `Im ∮_{γ_0} η = 2π`, `Im ∮_{γ_c} η = −2π` for the boundary `γ_c` mapped to the inner
//!    circle and `0` on every other inner boundary: `Σ_k λ_k C_ki = −2π δ_ic` (the outer
//!    period follows, all boundary periods summing to 0).
//! 4. **Integration** (Eq. 6.17): `z(q) = ∫_p^q η` from a base vertex `p ∈ γ_0`; then
//!    `Re z = Σ_k λ_k f_k` exactly, so every boundary maps to a level `|e^z| = const`.
//!    `w = exp(z)` is single valued (annulus and slit maps); without exp the map is
//!    multivalued by `2πi` and is laid out on the surface sliced from `γ_c` to `γ_0`
//!    (rectangle map, `uv = −i z = (Im z, −Re z)`, width `2π`).
//!
//! Orientation: boundary loops are traversed with the surface on their left (outer loop
//! counter-clockwise in the image, inner loops clockwise). The conformal module of a
//! doubly connected surface is `ln(R/r)/(2π) = height/width = 1/C_11 = 1/(f_1ᵀ L f_1)` (the
//! inverse capacity).
use super::holomorphic::{dense_solve, harmonic_projection};
use super::periods::{edge_list, face_lengths, form_checks, integrate, integrate_sliced, layout_checks};
use super::periods::CheckTolerances;
use super::MapError;
use crate::dec::laplace::{cotan_weights, laplacian_from_weights};
use crate::dec::operators::{apply_d0, halfedge_form, halfedge_sign};
use crate::dec::wedge::{star_wedge_integral, wedge_integral};
use crate::linalg::DirichletSolver;
use crate::metric::EdgeLengths;
use crate::report::{Check, CheckPolicy, Report};
use crate::topology::cut::{fundamental_domain, Sliced};
use crate::topology::loops::loop_length;
use crate::{FaceId, HalfEdgeMesh, HalfedgeId, VertexId};
use std::collections::VecDeque;
use std::f64::consts::PI;

/// The harmonic and holomorphic data of a genus-0 surface with `n + 1` boundaries (see the
/// module docs). Inner boundary `k` (index into [`GenusZeroBasis::inner`]) is boundary loop
/// `inner[k]` of the mesh; per-edge forms are along `edge_halfedge(e)`.
#[derive(Debug, Clone)]
pub struct GenusZeroBasis {
    /// Boundary loop index of the outer boundary `γ_0`.
    pub outer: usize,
    /// Boundary loop indices of the inner boundaries `γ_1 … γ_n`, ascending.
    pub inner: Vec<usize>,
    /// `f_k` per vertex (Eq. 6.12): harmonic, 1 on `γ_k`, 0 on the other boundaries.
    pub harmonic_functions: Vec<Vec<f64>>,
    /// `ω_k = d f_k` (Eq. 6.15).
    pub exact: Vec<Vec<f64>>,
    /// `h_j`: the harmonic Neumann field with `∮_{γ_i} h_j = δ_ij` (inner `i`), `∮_{γ_0} h_j = −1`.
    pub closed: Vec<Vec<f64>>,
    /// `⋆ω_k = Σ_j C[k][j] h_j`.
    pub conjugate: Vec<Vec<f64>>,
    /// `C` (row `k`: coefficients of `⋆ω_k`; `C[k][i] = ∮_{γ_i} ⋆ω_k`).
    pub conjugate_coefficients: Vec<Vec<f64>>,
    /// `W_ij = ∫ ω_i∧h_j` (Eq. 3.8; `≈ δ_ij`).
    pub wedge: Vec<Vec<f64>>,
    /// `B_ik = ∫ ω_i∧⋆ω_k` (Eq. 3.10): the Dirichlet energy matrix `f_iᵀ L f_k`.
    pub energy: Vec<Vec<f64>>,
}

fn topology_string(mesh: &HalfEdgeMesh) -> String {
    let g = mesh.genus().map_or("undefined".to_string(), |g| g.to_string());
    format!("genus {g}, {} boundary loops, {} components", mesh.boundary_loops().len(), mesh.n_components())
}

fn check_genus_zero(mesh: &HalfEdgeMesh, min_b: usize, max_b: Option<usize>, what: &str) -> Result<(), MapError> {
    let b = mesh.boundary_loops().len();
    let ok = mesh.n_components() == 1 && mesh.genus() == Some(0) && b >= min_b && max_b.is_none_or(|m| b <= m);
    if !ok {
        return Err(MapError::WrongTopology { expected: what.into(), found: topology_string(mesh) });
    }
    Ok(())
}

/// The index of the longest boundary loop (first one on ties) for the metric `lengths`.
pub fn longest_boundary(mesh: &HalfEdgeMesh, lengths: &EdgeLengths) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, lp) in mesh.boundary_loops().iter().enumerate() {
        let l = loop_length(mesh, lp, lengths.as_slice());
        if best.is_none_or(|(_, bl)| l > bl) {
            best = Some((i, l));
        }
    }
    best.map(|b| b.0)
}

/// Closed 1-form dual to a path of faces from boundary loop `from` to boundary loop `to`
/// (breadth-first through interior edges): `+1` on the boundary edge where the path enters
/// (along the loop `from`), `−1` on each crossed interior edge (along the half-edge of the
/// face before the crossing) and on the exit edge of `to`. Closed on every face;
/// `∮_{from} = 1`, `∮_{to} = −1`, 0 around every other boundary.
pub(crate) fn dual_path_cochain(mesh: &HalfEdgeMesh, from: usize, to: usize) -> Result<Vec<f64>, MapError> {
    let loops = mesh.boundary_loops();
    let nf = mesh.n_faces();
    // exit half-edge of each face on `to`
    let mut exit: Vec<Option<HalfedgeId>> = vec![None; nf];
    for &h in &loops[to] {
        if let Some(f) = mesh.face(h) {
            exit[f.idx()].get_or_insert(h);
        }
    }
    // BFS: parent[f] = (previous face, crossing half-edge in the previous face) or the entry
    let mut parent: Vec<Option<(Option<usize>, HalfedgeId)>> = vec![None; nf];
    let mut queue = VecDeque::new();
    for &h in &loops[from] {
        if let Some(f) = mesh.face(h) {
            if parent[f.idx()].is_none() {
                parent[f.idx()] = Some((None, h));
                queue.push_back(f.idx());
            }
        }
    }
    let mut end = None;
    while let Some(f) = queue.pop_front() {
        if exit[f].is_some() {
            end = Some(f);
            break;
        }
        for k in 0..3 {
            let h = mesh.face_halfedge(FaceId::from_idx(f), k);
            let t = mesh.twin(h);
            if let Some(g) = mesh.face(t) {
                if parent[g.idx()].is_none() {
                    parent[g.idx()] = Some((Some(f), h));
                    queue.push_back(g.idx());
                }
            }
        }
    }
    let end = end.ok_or_else(|| MapError::Solver(format!("no path of faces joins boundary {from} to boundary {to}")))?;
    let mut omega = vec![0.0; mesh.n_edges()];
    let mut add = |h: HalfedgeId, v: f64| omega[mesh.edge(h).idx()] += halfedge_sign(mesh, h) * v;
    if let Some(h) = exit[end] {
        add(h, -1.0);
    }
    let mut f = end;
    let mut steps = 0usize;
    loop {
        let (prev, h) = parent[f].ok_or_else(|| MapError::Solver("broken face path".into()))?;
        match prev {
            Some(p) => {
                add(h, -1.0);
                f = p;
            }
            None => {
                add(h, 1.0);
                break;
            }
        }
        steps += 1;
        if steps > nf {
            return Err(MapError::Solver("face path does not terminate".into()));
        }
    }
    Ok(omega)
}

/// The exact harmonic forms `ω_k = df_k` (Eq. 6.12), the harmonic Neumann fields `h_j` and
/// the conjugates `⋆ω_k` (Eq. 3.14–3.15) of a genus-0 surface with at least two boundaries;
/// `outer` is the boundary loop index of `γ_0` (default [`longest_boundary`]).
///
/// Report: solve residuals; closedness and harmonicity of every `ω_k` (interior vertices),
/// `h_j` and `⋆ω_k` (all vertices); `|W − I|`; the periods of `h_j` on every boundary (all
/// from `verify`). A failed check is [`MapError::CheckFailed`] carrying the basis.
pub fn genus_zero_basis(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    outer: Option<usize>,
) -> Result<(GenusZeroBasis, Report), MapError> {
    let (b, report) = genus_zero_basis_with(mesh, lengths, outer, &CheckTolerances::default())?;
    let b = report.gate(b, CheckPolicy::Gate).map_err(MapError::CheckFailed)?;
    Ok((b, report))
}

/// Why the closedness/harmonicity checks of the forms have their relative tolerance.
const FORM_REASON: &str = "dω = 0 holds exactly for d of a function and to rounding for the projected fields; δω = 0 \
     holds to the solve residual (~1e-12 relative): 1e-8 relative to the size of the form flags a lost solve";

/// Why period and Stokes checks have tolerance 1e-8.
const PERIOD_REASON: &str = "periods are sums of O(n) form values, exact by construction (Stokes, Eq. 6.16) up to \
     rounding and the solve residual (~1e-12); 1e-8 flags a wrong cochain or a lost solve";

fn genus_zero_basis_with(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    outer: Option<usize>,
    tol: &CheckTolerances,
) -> Result<(GenusZeroBasis, Report), MapError> {
    lengths.check_mesh(mesh)?;
    check_genus_zero(mesh, 2, None, "a connected genus-0 surface with at least 2 boundary loops")?;
    let nb = mesh.boundary_loops().len();
    let outer = match outer {
        Some(o) if o < nb => o,
        Some(o) => {
            return Err(MapError::InvalidParameter(format!(
                "outer boundary {o} does not exist (the mesh has {nb} boundary loops)"
            )))
        }
        None => longest_boundary(mesh, lengths).unwrap_or(0),
    };
    let inner: Vec<usize> = (0..nb).filter(|&i| i != outer).collect();
    let n = inner.len();
    let nv = mesh.n_vertices();
    let mut report = Report::new("genus_zero_basis");
    // Eq. 6.12: one factorization, n Dirichlet problems
    let mut loop_of = vec![usize::MAX; nv];
    for (i, _) in mesh.boundary_loops().iter().enumerate() {
        for v in mesh.boundary_loop_vertices(i) {
            loop_of[v.idx()] = i;
        }
    }
    let fixed: Vec<usize> = (0..nv).filter(|&v| loop_of[v] != usize::MAX).collect();
    let weights = cotan_weights(mesh, lengths)?;
    let lap = laplacian_from_weights(mesh, &weights)?;
    let solver = DirichletSolver::new(&lap, &fixed)?;
    let values: Vec<Vec<f64>> =
        inner.iter().map(|&b| fixed.iter().map(|&v| if loop_of[v] == b { 1.0 } else { 0.0 }).collect()).collect();
    let sols = solver.solve_many(&values, None)?;
    let mut harmonic_functions = Vec::with_capacity(n);
    let mut exact = Vec::with_capacity(n);
    for s in sols {
        report.residuals.push(s.residual);
        exact.push(apply_d0(mesh, &s.x)?);
        harmonic_functions.push(s.x);
    }
    // harmonic Neumann fields dual to paths inner[j] -> outer
    let cochains = inner.iter().map(|&b| dual_path_cochain(mesh, b, outer)).collect::<Result<Vec<_>, _>>()?;
    let (closed, res) = harmonic_projection(mesh, &weights, &cochains)?;
    report.residuals.extend(res);
    report.note(format!(
        "{n} Dirichlet solves (Eq. 6.12) and {n} Neumann solves, two factorizations; max relative residual {:.3e}",
        report.residuals.iter().fold(0.0f64, |m, r| m.max(*r))
    ));
    // Eq. 3.14-3.15: W C^T = B
    let mut wedge = vec![vec![0.0; n]; n];
    let mut energy = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..n {
            wedge[i][j] = wedge_integral(mesh, &exact[i], &closed[j])?;
            if j >= i {
                energy[i][j] = star_wedge_integral(mesh, lengths, &exact[i], &exact[j])?;
                energy[j][i] = energy[i][j];
            }
        }
    }
    let mut wc = verify::maps::identity_error("wedge_matrix_identity_error", &wedge, 1e-8).because(PERIOD_REASON);
    wc.detail = format!("W_ij = ∫ df_i ∧ h_j = ∮_{{γ_i}} h_j (Stokes): {}", wc.detail);
    report.push_check(wc);
    let ct = dense_solve(&wedge, &energy, "conjugate system W C^T = B")?;
    let coeffs: Vec<Vec<f64>> = (0..n).map(|k| (0..n).map(|j| ct[j][k]).collect()).collect();
    let ne = mesh.n_edges();
    let conjugate: Vec<Vec<f64>> = coeffs
        .iter()
        .map(|row| {
            let mut s = vec![0.0; ne];
            for (c, h) in row.iter().zip(&closed) {
                for (x, y) in s.iter_mut().zip(h) {
                    *x += c * y;
                }
            }
            s
        })
        .collect();
    // periods of the Neumann fields on every boundary (verify::forms::period_check)
    let edges = edge_list(mesh);
    let loops: Vec<Vec<u32>> =
        (0..mesh.boundary_loops().len()).map(|i| mesh.boundary_loop_vertices(i).iter().map(|v| v.0).collect()).collect();
    let mut worst: Option<Check> = None;
    for (j, h) in closed.iter().enumerate() {
        for (i, lp) in loops.iter().enumerate() {
            let expect = if i == inner[j] {
                1.0
            } else if i == outer {
                -1.0
            } else {
                0.0
            };
            let mut c = verify::forms::period_check(lp, &edges, h, expect, 1e-8);
            c.detail = format!("h_{j} on boundary {i}: {}", c.detail);
            if worst.as_ref().is_none_or(|w| !c.pass || (w.pass && c.value > w.value)) {
                worst = Some(c);
            }
        }
    }
    if let Some(mut c) = worst {
        c.name = "neumann_field_period_error".into();
        c.detail = format!("worst of max |∮_{{γ_i}} h_j − (δ_ij, −1 on the outer loop)|: {}", c.detail);
        report.push_check(c.because(PERIOD_REASON));
    }
    let tris = mesh.triangles().to_vec();
    let fl = face_lengths(mesh, lengths);
    for k in 0..n {
        let f = |name: &str, w: &[f64], all: bool| {
            form_checks(&tris, &edges, &fl, &weights, w, name, all, tol.form)
                .into_iter()
                .map(|c| if c.reason.is_empty() { c.because(FORM_REASON) } else { c })
                .collect::<Vec<_>>()
        };
        report.checks.extend(f(&format!("omega_{k}"), &exact[k], false));
        report.checks.extend(f(&format!("h_{k}"), &closed[k], true));
        report.checks.extend(f(&format!("star_omega_{k}"), &conjugate[k], true));
    }
    Ok((
        GenusZeroBasis {
            outer,
            inner,
            harmonic_functions,
            exact,
            closed,
            conjugate,
            conjugate_coefficients: coeffs,
            wedge,
            energy,
        },
        report,
    ))
}

/// The coefficients `λ_k` of Eq. 6.16 for `η = Σ_k λ_k (ω_k + i⋆ω_k)`: `Im ∮_{γ_i} η =
/// Σ_k λ_k C_ki = −2π` for the inner boundary `c` (index into `basis.inner`) mapped to the
/// inner circle and 0 for the other inner boundaries (hence `+2π` on `γ_0`).
pub fn circle_coefficients(basis: &GenusZeroBasis, c: usize) -> Result<Vec<f64>, MapError> {
    let n = basis.inner.len();
    if c >= n {
        return Err(MapError::InvalidParameter(format!("inner boundary index {c} out of range ({n} inner boundaries)")));
    }
    // Σ_k C[k][i] λ_k = rhs_i  →  (Cᵀ) λ = rhs
    let ct: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|k| basis.conjugate_coefficients[k][i]).collect()).collect();
    let rhs: Vec<Vec<f64>> = (0..n).map(|i| vec![if i == c { -2.0 * PI } else { 0.0 }]).collect();
    let x = dense_solve(&ct, &rhs, "period condition (Eq. 6.16)")?;
    Ok(x.into_iter().map(|r| r[0]).collect())
}

/// What a boundary loop becomes under a planar map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundaryRole {
    /// `γ_0`: the unit circle (annulus, slit map) / the bottom side `v = 0` (rectangle).
    Outer,
    /// `γ_c`: the inner circle of radius `r` / the top side `v = height` (rectangle).
    InnerCircle,
    /// A concentric circular slit (slit map).
    Slit,
}

/// The image of one boundary loop, measured in the log coordinate `z` (`w = e^z`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryImage {
    /// Boundary loop index in the mesh.
    pub loop_index: usize,
    /// Its role.
    pub role: BoundaryRole,
    /// Mean of `|w| = exp(Re z)` over the loop's vertices (the circle or slit radius).
    pub radius: f64,
    /// `max |w| − min |w|` over the loop (0 for an exact circle or slit).
    pub radius_spread: f64,
    /// Smallest angle `arg w` reached walking along the loop (radians, in `[0, 2π)`).
    pub angle_start: f64,
    /// Angular extent `max − min` of the continuous `arg w` along the loop: `2π` for a full
    /// circle, the opening angle for a slit (radians).
    pub angular_extent: f64,
    /// `Im ∮ η / 2π`: +1 outer, −1 inner circle, 0 slit.
    pub winding: f64,
}

/// A planar conformal map of a genus-0 surface with boundaries.
#[derive(Debug, Clone)]
pub struct PlanarMap {
    /// The image per vertex: of the original mesh for the annulus and slit maps (single
    /// valued), of [`PlanarMap::sliced`] for the rectangle map.
    pub uv: Vec<[f64; 2]>,
    /// The triangles `uv` refers to (original or sliced; face ids are the original ones).
    pub triangles: Vec<[u32; 3]>,
    /// The surface sliced from `γ_c` to `γ_0` (rectangle map only).
    pub sliced: Option<Sliced>,
    /// The log coordinate `z = ∫_p^q η` per original vertex (`Im z` on a spanning-tree branch).
    pub z: Vec<[f64; 2]>,
    /// Conformal module `ln(R/r)/(2π) = height/width` (doubly connected surfaces), else `None`.
    pub module: Option<f64>,
    /// Boundary loop index mapped to the outer circle.
    pub outer: usize,
    /// Boundary loop index mapped to the inner circle.
    pub inner_circle: usize,
    /// The image of every boundary loop, by loop index.
    pub boundaries: Vec<BoundaryImage>,
    /// `λ_k` of Eq. 6.16 (by inner boundary, in `basis.inner` order).
    pub lambda: Vec<f64>,
    /// Real part of `η` per edge.
    pub form_re: Vec<f64>,
    /// Imaginary part of `η` per edge.
    pub form_im: Vec<f64>,
    /// The basis the map was built from.
    pub basis: GenusZeroBasis,
}

/// Parameters of [`slit_map_with`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SlitParams {
    /// Boundary loop index mapped to the unit circle (default: the longest boundary).
    pub outer: Option<usize>,
    /// Boundary loop index mapped to the inner circle (default: the longest of the others).
    pub inner_circle: Option<usize>,
    /// Tolerances of the report's checks.
    pub tolerances: CheckTolerances,
    /// The verdict policy ([`crate::report`]): `Gate` (default) turns a failed check into
    /// [`MapError::CheckFailed`] carrying the [`PlanarMap`]; `Lenient` returns `Ok`.
    pub policy: CheckPolicy,
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Annulus,
    Rectangle,
    Slit,
}

fn planar_map(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &SlitParams,
    kind: Kind,
) -> Result<(PlanarMap, Report), MapError> {
    let (basis, mut report) = genus_zero_basis_with(mesh, lengths, params.outer, &params.tolerances)?;
    report.algorithm = match kind {
        Kind::Annulus => "annulus_map",
        Kind::Rectangle => "rectangle_map",
        Kind::Slit => "slit_map",
    }
    .into();
    let outer = basis.outer;
    let c_loop = match params.inner_circle {
        Some(c) if basis.inner.contains(&c) => c,
        Some(c) => {
            return Err(MapError::InvalidParameter(format!(
                "inner circle boundary {c} is not an inner boundary (inner: {:?}, outer {outer})",
                basis.inner
            )))
        }
        None => {
            let mut best = (basis.inner[0], f64::NEG_INFINITY);
            for &i in &basis.inner {
                let l = loop_length(mesh, &mesh.boundary_loops()[i], lengths.as_slice());
                if l > best.1 {
                    best = (i, l);
                }
            }
            best.0
        }
    };
    let c = basis.inner.iter().position(|&i| i == c_loop).unwrap_or(0);
    let lambda = circle_coefficients(&basis, c)?;
    let ne = mesh.n_edges();
    let nv = mesh.n_vertices();
    let (mut re, mut im) = (vec![0.0; ne], vec![0.0; ne]);
    for (k, l) in lambda.iter().enumerate() {
        for e in 0..ne {
            re[e] += l * basis.exact[k][e];
            im[e] += l * basis.conjugate[k][e];
        }
    }
    // Eq. 6.17: base vertex p on the outer boundary
    let p = mesh.boundary_loops()[outer].first().map(|&h| mesh.tail(h)).unwrap_or(VertexId(0));
    let mut x = vec![0.0; nv];
    for (k, l) in lambda.iter().enumerate() {
        for (xv, f) in x.iter_mut().zip(&basis.harmonic_functions[k]) {
            *xv += l * f;
        }
    }
    let y = integrate(mesh, &im, p)?;
    let z: Vec<[f64; 2]> = x.iter().zip(&y).map(|(a, b)| [*a, *b]).collect();
    // boundary images and period checks
    let edges = edge_list(mesh);
    let loops: Vec<Vec<u32>> =
        (0..mesh.boundary_loops().len()).map(|i| mesh.boundary_loop_vertices(i).iter().map(|v| v.0).collect()).collect();
    let w_all: Vec<[f64; 2]> = z.iter().map(|q| [q[0].exp() * q[1].cos(), q[0].exp() * q[1].sin()]).collect();
    let mut boundaries = Vec::with_capacity(mesh.boundary_loops().len());
    for (i, lp) in mesh.boundary_loops().iter().enumerate() {
        let role = if i == outer {
            BoundaryRole::Outer
        } else if i == c_loop {
            BoundaryRole::InnerCircle
        } else {
            BoundaryRole::Slit
        };
        let expect = match role {
            BoundaryRole::Outer => 2.0 * PI,
            BoundaryRole::InnerCircle => -2.0 * PI,
            BoundaryRole::Slit => 0.0,
        };
        let lv = &loops[i];
        let per_im = verify::forms::period(lv, &edges, &im).unwrap_or(f64::NAN);
        let mut ci = verify::forms::period_check(lv, &edges, &im, expect, 1e-8).because(PERIOD_REASON);
        ci.name = format!("boundary_{i}_imaginary_period");
        ci.detail = format!("Im ∮ η (Eq. 6.16): {}", ci.detail);
        report.push_check(ci);
        let mut cr = verify::forms::period_check(lv, &edges, &re, 0.0, 1e-8).because(PERIOD_REASON);
        cr.name = format!("boundary_{i}_real_period");
        cr.detail = format!("Re ∮ η = ∮ d(Σ λ_k f_k): {}", cr.detail);
        report.push_check(cr);
        let (mut rmin, mut rmax, mut rsum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        let mut theta = y[mesh.tail(lp[0]).idx()];
        let (mut tmin, mut tmax) = (theta, theta);
        for &h in lp {
            let r = x[mesh.tail(h).idx()].exp();
            rmin = rmin.min(r);
            rmax = rmax.max(r);
            rsum += r;
            theta += halfedge_form(mesh, &im, h);
            tmin = tmin.min(theta);
            tmax = tmax.max(theta);
        }
        boundaries.push(BoundaryImage {
            loop_index: i,
            role,
            radius: rsum / lp.len() as f64,
            radius_spread: rmax - rmin,
            angle_start: tmin.rem_euclid(2.0 * PI),
            angular_extent: tmax - tmin,
            winding: per_im / (2.0 * PI),
        });
    }
    report.push_check(
        verify::maps::on_circle("outer_boundary_on_unit_circle", &w_all, &loops[outer], [0.0, 0.0], 1.0, 1e-12).because(
            "Re z = Σ λ_k f_k is exactly 0 on the outer loop (Dirichlet data), so |w| = exp(0) = 1 up to rounding of \
             cos/sin",
        ),
    );
    let mut sc = verify::maps::radius_spread("boundary_radius_spread", &w_all, &loops, 1e-9).because(
        "Re z is constant on each boundary up to the Dirichlet solve (the f_k are exact constants there); 1e-9 \
         relative leaves room for exp of sums of λ_k f_k",
    );
    sc.detail = format!("circles and concentric slits: {}", sc.detail);
    report.push_check(sc);
    let fl = face_lengths(mesh, lengths);
    let module = if basis.inner.len() == 1 { Some(-lambda[0] / (2.0 * PI)) } else { None };
    let (uv, triangles, sliced) = match kind {
        Kind::Annulus | Kind::Slit => {
            let w: Vec<[f64; 2]> = z.iter().map(|q| [q[0].exp() * q[1].cos(), q[0].exp() * q[1].sin()]).collect();
            (w, mesh.triangles().to_vec(), None)
        }
        Kind::Rectangle => {
            let sliced = fundamental_domain(mesh, lengths.as_slice())?;
            report.notes.extend(sliced.report.notes.iter().cloned());
            let root = sliced.to_original.iter().position(|&v| v == p).map(VertexId::from_idx).unwrap_or(VertexId(0));
            let ys = integrate_sliced(mesh, &sliced, &im, root)?;
            let base = y[p.idx()];
            let uv: Vec<[f64; 2]> =
                sliced.to_original.iter().zip(&ys).map(|(o, yy)| [yy + base, -x[o.idx()]]).collect();
            let t = sliced.triangles.clone();
            let pos: Vec<[f64; 3]> = uv.iter().map(|p| [p[0], p[1], 0.0]).collect();
            let ms = verify::mesh::mesh_summary(&pos, &t);
            let bad = (ms.euler_characteristic - 1).unsigned_abs() as f64 + (ms.n_components as f64 - 1.0).abs();
            report.push_check(
                Check::at_most(
                    "fundamental_domain_is_disk",
                    bad,
                    0.0,
                    format!("sliced surface: chi {} (1 expected), {} components (1 expected)", ms.euler_characteristic, ms.n_components),
                )
                .because("the cylinder cut along one path between its boundaries is a topological disk: exact counts"),
            );
            (uv, t, Some(sliced))
        }
    };
    let n_slits = boundaries.iter().filter(|b| b.role == BoundaryRole::Slit).count();
    let mu_reason = format!(
        "fold test with margin: |mu| <= {} (dilatation K <= {:.0}) on every face; a folded face has |mu| >= 1",
        params.tolerances.mu,
        (1.0 + params.tolerances.mu) / (1.0 - params.tolerances.mu)
    );
    if n_slits == 0 {
        let (checks, bad) = layout_checks(&triangles, &fl, &uv, "layout", params.tolerances.mu);
        for c in checks {
            let r = if c.name.ends_with("_flips") { super::harmonic::FLIPS_REASON.to_string() } else { mu_reason.clone() };
            report.push_check(c.because(r));
        }
        let b = verify::cauchy_riemann::beltrami_lengths(&triangles, &fl, &uv);
        report.push_check(super::harmonic::conformality_check(&b));
        report.push_check(super::harmonic::p95_check(&b));
        measure_beltrami(&mut report, &b);
        report.note(format!("{bad} flipped or degenerate faces in the layout"));
    } else {
        // The map folds the boundary at both ends of every slit (a critical point of the
        // continuous map on the boundary): the boundary edge straddling a slit tip is
        // folded and its face may flip. Faces touching a slit are counted apart.
        let mut on_slit = vec![false; nv];
        for b in boundaries.iter().filter(|b| b.role == BoundaryRole::Slit) {
            for v in mesh.boundary_loop_vertices(b.loop_index) {
                on_slit[v.idx()] = true;
            }
        }
        let near: Vec<bool> = triangles.iter().map(|t| t.iter().any(|&v| on_slit[v as usize])).collect();
        let fr = verify::flips::flip_report(&triangles, &uv, verify::flips::ExpectedOrientation::CounterClockwise);
        let bad: Vec<usize> = fr.flipped_faces.iter().chain(&fr.zero_area_faces).chain(&fr.invalid_faces).copied().collect();
        let away = bad.iter().filter(|&&f| !near[f]).count();
        let at = bad.len() - away;
        let mut c_away = fr.check();
        c_away.name = "layout_flips_away_from_slits".into();
        c_away.value = away as f64;
        c_away.tolerance = 0.0;
        c_away.pass = away == 0;
        c_away.detail = format!("{away} flipped/degenerate faces not touching a slit ({})", c_away.detail);
        report.push_check(c_away.because(super::harmonic::FLIPS_REASON));
        let mut c_at = fr.check();
        c_at.name = "layout_flips_at_slit_tips".into();
        c_at.value = at as f64;
        c_at.tolerance = 2.0 * n_slits as f64;
        c_at.pass = at <= 2 * n_slits;
        c_at.detail = format!("{at} flipped/degenerate faces touching a slit (at most one per slit tip expected)");
        report.push_check(c_at.because(
            "the continuous slit map folds the boundary at both tips of each slit (a boundary critical point): the \
             face at each tip may flip, nowhere else",
        ));
        let far_tris: Vec<[u32; 3]> =
            triangles.iter().zip(&near).filter(|(_, &n)| !n).map(|(t, _)| *t).collect();
        let far_fl: Vec<[f64; 3]> = fl.iter().zip(&near).filter(|(_, &n)| !n).map(|(l, _)| *l).collect();
        let b = verify::cauchy_riemann::beltrami_lengths(&far_tris, &far_fl, &uv);
        let mut m = b.check(params.tolerances.mu);
        m.name = "layout_max_abs_mu_away_from_slits".into();
        report.push_check(m.because(mu_reason));
        for mut c in [super::harmonic::conformality_check(&b), super::harmonic::p95_check(&b)] {
            c.detail = format!("faces not touching a slit: {}", c.detail);
            report.push_check(c);
        }
        measure_beltrami(&mut report, &b);
        report.note(format!("{} flipped or degenerate faces in the layout, {at} of them at slits", bad.len()));
    }
    if let Some(m) = module {
        report.note(format!("conformal module {m:.12}"));
        report.measure("module", m, "ln(R/r)/(2 pi) = height/width");
    }
    report.lenient = params.policy == CheckPolicy::Lenient;
    let result = PlanarMap {
            uv,
            triangles,
            sliced,
            z,
            module,
            outer,
            inner_circle: c_loop,
            boundaries,
            lambda,
            form_re: re,
            form_im: im,
            basis,
        };
    let result = report.gate(result, params.policy).map_err(MapError::CheckFailed)?;
    Ok((result, report))
}

/// The `|μ|` distribution of a layout, as measurements.
fn measure_beltrami(report: &mut Report, b: &verify::cauchy_riemann::BeltramiReport) {
    report.measure("beltrami_area_weighted_abs_mu", b.area_weighted_mean_abs_mu, "source-area-weighted mean |mu|");
    report.measure("beltrami_p95_abs_mu", b.p95_abs_mu, "source-area-weighted 95th percentile of |mu|");
    report.measure("beltrami_max_abs_mu", b.max_abs_mu, "max |mu|");
    report.measure("mesh_size", b.mesh_size, "h = mean side length / sqrt(source area)");
    if b.mesh_size > 0.0 {
        report.measure("beltrami_mean_over_h", b.area_weighted_mean_abs_mu / b.mesh_size, "area-weighted mean |mu| / h");
    }
}

/// Conformal map of a doubly connected genus-0 surface (two boundary loops) onto the planar
/// annulus `r ≤ |w| ≤ 1` (§6.4.2, Eq. 6.12–6.17 with exp): `w = exp(∫_p^q η)` with
/// `Im ∮_{γ_0} η = 2π`. `outer` (default: the longer boundary) goes to the unit circle.
/// `module = ln(1/r)/(2π)`; `uv` is per original vertex.
pub fn annulus_map(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    outer: Option<usize>,
) -> Result<(PlanarMap, Report), MapError> {
    annulus_map_with(mesh, lengths, &SlitParams { outer, ..Default::default() })
}

/// [`annulus_map`] with explicit parameters (outer boundary, tolerances, verdict policy).
pub fn annulus_map_with(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, params: &SlitParams) -> Result<(PlanarMap, Report), MapError> {
    check_genus_zero(mesh, 2, Some(2), "a connected genus-0 surface with exactly 2 boundary loops")?;
    planar_map(mesh, lengths, params, Kind::Annulus)
}

/// Conformal map of a topological cylinder (genus 0, two boundary loops) onto a rectangle
/// (§6.5.1: Eq. 6.17 without exp): `uv = −i ∫_p^q η = (Im z, −Re z)` on the surface sliced
/// along a path between the boundaries; width `2π` (the period, `u` direction), height
/// `ln(1/r)`; `outer` (default: the longer boundary) is the side `v = 0`.
/// `module = height / width`.
pub fn rectangle_map(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    outer: Option<usize>,
) -> Result<(PlanarMap, Report), MapError> {
    rectangle_map_with(mesh, lengths, &SlitParams { outer, ..Default::default() })
}

/// [`rectangle_map`] with explicit parameters (outer boundary, tolerances, verdict policy).
pub fn rectangle_map_with(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, params: &SlitParams) -> Result<(PlanarMap, Report), MapError> {
    check_genus_zero(mesh, 2, Some(2), "a connected genus-0 surface with exactly 2 boundary loops")?;
    planar_map(mesh, lengths, params, Kind::Rectangle)
}

/// Circular slit map of a genus-0 surface with `n + 1 ≥ 2` boundaries (§6.4.2, Eq. 6.16–6.17,
/// Fig. 49): `outer` (default: the longest boundary) goes to the unit circle, the longest
/// other boundary to a concentric inner circle, every remaining boundary to a concentric
/// circular slit (Eq. 6.16 with zero imaginary period there). `uv` per original vertex;
/// [`PlanarMap::boundaries`] lists the slit radii and angular extents. See
/// [`slit_map_with`] to choose the inner circle.
pub fn slit_map(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    outer: Option<usize>,
) -> Result<(PlanarMap, Report), MapError> {
    slit_map_with(mesh, lengths, &SlitParams { outer, ..Default::default() })
}

/// [`slit_map`] with explicit choices of the outer and inner-circle boundaries and tolerances.
pub fn slit_map_with(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &SlitParams,
) -> Result<(PlanarMap, Report), MapError> {
    check_genus_zero(mesh, 2, None, "a connected genus-0 surface with at least 2 boundary loops")?;
    planar_map(mesh, lengths, params, Kind::Slit)
}
