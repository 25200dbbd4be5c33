//! The period matrix of a closed surface from harmonic 1-forms discretized by Lagrange finite
//! elements of order 1 or 2 (dissertation §3.3–3.4, Eq. 3.8, 3.10, 3.14–3.15; for genus 1 the
//! conformal modulus `τ`).
//!
//! [`super::holomorphic::holomorphic_basis`] represents a harmonic form as a discrete 1-form on
//! edges, `ω_k = τ_k + d g_k` with `g_k` piecewise linear — the conforming P1 element, whose
//! inner products carry an `O(h²)` discretization error. Here the same construction is done
//! with `g_k` in the **quadratic** (P2) Lagrange space of the same triangles (one unknown per
//! vertex and one per edge midpoint), which is exact for quadratic `g` and converges at a higher
//! order on smooth regions (measured on the corpus tori: the P2 modulus is 4–20× closer to the
//! limit of refinement than the P1 one, see `tests/uniformization_cross.rs`).
//!
//! For every class `k` (the integer cochain `τ_k` dual to the tree–cotree loop `γ_k`):
//! 1. `v_k`: the Whitney form of `τ_k`, constant on each face (`τ_k` is closed, so on face
//!    `f` it is the gradient of the linear function with edge differences `τ_k`).
//! 2. `ω_k = v_k + ∇g_k` minimizing `∫|v_k + ∇g_k|²` over `g_k ∈ P_p` (`p = 1, 2`): the
//!    Neumann problem `K g_k = −b_k`, `K_nm = ∫∇φ_n·∇φ_m`, `b_{k,n} = ∫ v_k·∇φ_n` (one sparse
//!    Cholesky for all `k`), the discrete harmonic representative of the class.
//! 3. `B_kl = ∫ ω_k·ω_l = ∫ ω_k∧⋆ω_l` (Eq. 3.10, the Gram matrix) and `W_kl = ∫ ω_k∧ω_l =
//!    Σ_f A_f (v_k × v_l)` (Eq. 3.8; exact parts integrate to 0, so `W` is the intersection
//!    pairing of the classes, an integer matrix up to rounding).
//! 4. `⋆ω_k = Σ_j C_kj ω_j` from `W Cᵀ = B` (Eq. 3.14–3.15), the periods
//!    `∮_{γ_j} (ω_k + i⋆ω_k) = P_kj + i Σ_m C_km P_mj` with the integer periods
//!    `P_kj = ∮_{γ_j} τ_k`.
//! 5. Genus 1: `τ = B/A` for the periods `A`, `B` of `ω_1 + i⋆ω_1` along `γ_1`, `γ_2` (the
//!    sign of `γ_2` chosen so that `Im τ > 0`), reduced by
//!    [`super::holomorphic::reduce_modular_detailed`] — the same convention as
//!    [`super::holomorphic::torus_map`], whose `τ` the order-1 result reproduces.
use super::holomorphic::{dense_solve, reduce_modular_detailed, topology_string};
use super::MapError;
use crate::linalg::sparse::Triplets;
use crate::linalg::NeumannSolver;
use crate::metric::EdgeLengths;
use crate::report::{CheckPolicy, Report};
use crate::topology::loops::dual_cochain;
use crate::topology::tree_cotree::generators;
use crate::{HalfEdgeMesh, HalfedgeId, VertexId};

/// Order of the Lagrange elements of the exact part `g_k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementOrder {
    /// Piecewise linear (the cotangent discretization of [`super::holomorphic`]).
    Linear,
    /// Piecewise quadratic: vertex and edge-midpoint unknowns.
    Quadratic,
}

/// Parameters of [`period_matrix`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodMatrixParams {
    /// Element order (default [`ElementOrder::Quadratic`]).
    pub order: ElementOrder,
    /// Base point of the tree–cotree loops (default: [`crate::topology::tree_cotree::default_root`]).
    pub root: Option<VertexId>,
    /// Largest accepted relative residual of the Neumann solves (default 1e-9).
    pub solve_tolerance: f64,
    /// Largest accepted `max |W − round(W)|`: the wedge pairing must be the integer
    /// intersection form (default 1e-8).
    pub wedge_tolerance: f64,
    /// What a failed check does (default [`CheckPolicy::Gate`]: [`MapError::CheckFailed`]
    /// carrying the report and the [`PeriodMatrix`]; `Lenient`: `Ok` with `report.lenient`).
    pub policy: CheckPolicy,
}

impl Default for PeriodMatrixParams {
    fn default() -> Self {
        PeriodMatrixParams {
            order: ElementOrder::Quadratic,
            root: None,
            solve_tolerance: 1e-9,
            wedge_tolerance: 1e-8,
            policy: CheckPolicy::Gate,
        }
    }
}

/// The result of [`period_matrix`].
#[derive(Debug, Clone)]
pub struct PeriodMatrix {
    /// Genus `g`; the matrices below are `2g × 2g`.
    pub genus: usize,
    /// The element order used.
    pub order: ElementOrder,
    /// `B_kl = ∫ ω_k·ω_l` (Eq. 3.10).
    pub gram: Vec<Vec<f64>>,
    /// `W_kl = ∫ ω_k∧ω_l` (Eq. 3.8).
    pub wedge: Vec<Vec<f64>>,
    /// `C` of Eq. 3.15: `⋆ω_k = Σ_j C[k][j] ω_j`.
    pub conjugate_coefficients: Vec<Vec<f64>>,
    /// `periods[k][j] = [∮_{γ_j} ω_k, ∮_{γ_j} ⋆ω_k]`.
    pub periods: Vec<Vec<[f64; 2]>>,
    /// Genus 1: the modulus reduced to the fundamental domain of `SL(2, ℤ)`.
    pub tau: Option<[f64; 2]>,
    /// Genus 1: `τ = B/A` before the reduction (`Im τ > 0`).
    pub tau_unreduced: Option<[f64; 2]>,
    /// Number of unknowns of the exact part (vertices, plus edges for P2).
    pub n_unknowns: usize,
}

/// Affine function of the barycentric coordinates: `c[0] + c[1]λ₀ + c[2]λ₁ + c[3]λ₂`.
type Affine = [f64; 4];

/// `∫_T p q dA / A` for affine `p, q` in the barycentrics (`∫λ_a = A/3`,
/// `∫λ_a λ_b = A(1 + δ_ab)/12`).
fn mean_product(p: &Affine, q: &Affine) -> f64 {
    let sp = p[1] + p[2] + p[3];
    let sq = q[1] + q[2] + q[3];
    let mut s = p[0] * q[0] + (p[0] * sq + q[0] * sp) / 3.0;
    for a in 0..3 {
        for b in 0..3 {
            s += p[1 + a] * q[1 + b] * if a == b { 2.0 } else { 1.0 } / 12.0;
        }
    }
    s
}

/// `∫_T p dA / A` for affine `p`.
fn mean(p: &Affine) -> f64 {
    p[0] + (p[1] + p[2] + p[3]) / 3.0
}

/// The gradients of the local basis functions as `∇φ_n = Σ_a P[n][a] ∇λ_a`.
/// Linear: `φ_a = λ_a`. Quadratic: `φ_a = λ_a(2λ_a − 1)` (corners `a = 0, 1, 2`) and
/// `φ_{3+k} = 4 λ_k λ_{k+1}` (midpoint of the edge from corner `k` to corner `k+1`).
fn local_gradients(order: ElementOrder) -> Vec<[Affine; 3]> {
    let mut out = Vec::new();
    for a in 0..3 {
        let mut g = [[0.0; 4]; 3];
        match order {
            ElementOrder::Linear => g[a][0] = 1.0,
            ElementOrder::Quadratic => {
                g[a][0] = -1.0;
                g[a][1 + a] = 4.0;
            }
        }
        out.push(g);
    }
    if order == ElementOrder::Quadratic {
        for k in 0..3 {
            let k1 = (k + 1) % 3;
            let mut g = [[0.0; 4]; 3];
            g[k][1 + k1] = 4.0;
            g[k1][1 + k] = 4.0;
            out.push(g);
        }
    }
    out
}

/// One face in local coordinates: area and the gradients of its barycentric coordinates.
struct LocalFace {
    area: f64,
    grad: [[f64; 2]; 3],
}

/// Corner `0` at the origin, corner `1` on the positive x axis, counter-clockwise; `l[k]` is
/// the length of the edge from corner `k` to corner `k+1`; `area` from Kahan's formula.
fn local_face(l: [f64; 3], area: f64) -> Option<LocalFace> {
    let (l01, l12, l20) = (l[0], l[1], l[2]);
    if !(area > 0.0 && area.is_finite() && l01 > 0.0) {
        return None;
    }
    let x = (l01 * l01 + l20 * l20 - l12 * l12) / (2.0 * l01);
    let y = 2.0 * area / l01;
    let p = [[0.0, 0.0], [l01, 0.0], [x, y]];
    let mut grad = [[0.0; 2]; 3];
    for (i, g) in grad.iter_mut().enumerate() {
        let (a, b) = (p[(i + 1) % 3], p[(i + 2) % 3]);
        // ∇λ_i = J(p_{i+2} − p_{i+1}) / (2A), J = rotation by +90°
        *g = [-(b[1] - a[1]) / (2.0 * area), (b[0] - a[0]) / (2.0 * area)];
    }
    Some(LocalFace { area, grad })
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The period matrix of a connected closed surface of genus `g ≥ 1` from harmonic
/// representatives with exact parts in the Lagrange space of `params.order` (module docs,
/// Eq. 3.8, 3.10, 3.14–3.15); for genus 1 also `τ`.
///
/// Errors: [`MapError::WrongTopology`] unless the mesh is connected, closed, of genus ≥ 1; a
/// degenerate face (named); solver errors; [`MapError::CheckFailed`] carrying the report and
/// the [`PeriodMatrix`] (`failure.result::<PeriodMatrix>()`) when a check fails, unless
/// `params.policy` is `Lenient`. The report holds the solve residuals and the checks, all from
/// `verify::periods` on plain data: `solve_residual` (`‖K g + b‖/‖b‖` recomputed from the CSC
/// arrays), `wedge_integrality` (`W` is the unimodular integer intersection form and equals
/// verify's own wedge of the cochains), `gram_positive_definite` (verify's own Cholesky of `B`)
/// and, for genus 1, `modular_reduction`. `max |C² + I|` is a measurement.
pub fn period_matrix(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &PeriodMatrixParams,
) -> Result<(PeriodMatrix, Report), MapError> {
    lengths.check_mesh(mesh)?;
    let genus = mesh.genus().unwrap_or(0);
    if mesh.n_components() != 1 || !mesh.boundary_loops().is_empty() || genus < 1 {
        return Err(MapError::WrongTopology {
            expected: "a connected closed surface of genus >= 1".into(),
            found: topology_string(mesh),
        });
    }
    for (name, v) in [("solve_tolerance", params.solve_tolerance), ("wedge_tolerance", params.wedge_tolerance)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(MapError::InvalidParameter(format!("{name} = {v} must be finite and positive")));
        }
    }
    let mut report = Report::new("period_matrix");
    let l = lengths.as_slice();
    let gens = generators(mesh, l, params.root)?;
    let n = gens.genus_cycles.len();
    if n != 2 * genus {
        return Err(MapError::Solver(format!("tree-cotree returned {n} generators for genus {genus}")));
    }
    let mut cochains: Vec<Vec<f64>> = Vec::with_capacity(n);
    for c in &gens.genus_cycles {
        cochains.push(dual_cochain(mesh, c)?.into_iter().map(f64::from).collect());
    }
    let nv = mesh.n_vertices();
    let nf = mesh.n_faces();
    let areas = crate::metric::angles::face_areas(mesh, lengths)?;
    let basis = local_gradients(params.order);
    let nloc = basis.len();
    let n_unknowns = match params.order {
        ElementOrder::Linear => nv,
        ElementOrder::Quadratic => nv + mesh.n_edges(),
    };
    let he = |f: usize, k: usize| HalfedgeId((3 * f + k) as u32);
    let mut trip = Triplets::with_capacity(n_unknowns, n_unknowns, nf * nloc * nloc);
    let mut rhs = vec![vec![0.0; n_unknowns]; n];
    // per face: the constant Whitney vectors v_k and the mean basis gradients (for B and W)
    let mut face_v: Vec<Vec<[f64; 2]>> = vec![Vec::with_capacity(nf); n];
    let mut faces: Vec<(LocalFace, [usize; 6])> = Vec::with_capacity(nf);
    for f in 0..nf {
        let fl = [l[mesh.edge(he(f, 0)).idx()], l[mesh.edge(he(f, 1)).idx()], l[mesh.edge(he(f, 2)).idx()]];
        let lf = local_face(fl, areas[f]).ok_or_else(|| {
            MapError::Solver(format!("face {f} is degenerate (edge lengths {fl:?}, area {:e})", areas[f]))
        })?;
        let vs = mesh.face_vertices(crate::FaceId(f as u32));
        let mut dof = [0usize; 6];
        for k in 0..3 {
            dof[k] = vs[k].idx();
            dof[3 + k] = nv + mesh.edge(he(f, k)).idx();
        }
        // gradients of the local basis: ∇φ_n = Σ_a P[n][a] ∇λ_a, so
        // K_nm = Σ_ac (∇λ_a·∇λ_c) ∫ P[n][a] P[m][c]
        let mut gg = [[0.0; 3]; 3];
        for a in 0..3 {
            for c in 0..3 {
                gg[a][c] = dot(lf.grad[a], lf.grad[c]);
            }
        }
        for (i, pn) in basis.iter().enumerate() {
            for (j, pm) in basis.iter().enumerate().skip(i) {
                let mut s = 0.0;
                for a in 0..3 {
                    for c in 0..3 {
                        s += gg[a][c] * mean_product(&pn[a], &pm[c]);
                    }
                }
                // computed once per pair: the assembled matrix is exactly symmetric
                trip.push(dof[i], dof[j], lf.area * s);
                if j != i {
                    trip.push(dof[j], dof[i], lf.area * s);
                }
            }
        }
        for k in 0..n {
            // v = f1 ∇λ_1 + f2 ∇λ_2 with f0 = 0, f1 = τ(0→1), f2 = τ(0→1) + τ(1→2)
            let c = |m: usize| crate::dec::operators::halfedge_form(mesh, &cochains[k], he(f, m));
            let (f1, f2) = (c(0), c(0) + c(1));
            let v = [f1 * lf.grad[1][0] + f2 * lf.grad[2][0], f1 * lf.grad[1][1] + f2 * lf.grad[2][1]];
            for (i, pn) in basis.iter().enumerate() {
                let mut s = 0.0;
                for a in 0..3 {
                    s += dot(v, lf.grad[a]) * mean(&pn[a]);
                }
                rhs[k][dof[i]] += lf.area * s;
            }
            face_v[k].push(v);
        }
        faces.push((lf, dof));
    }
    let kmat = trip.to_csc()?;
    let solver = NeumannSolver::new(&kmat)?;
    let mut exact_parts = Vec::with_capacity(n);
    let mut negs = Vec::with_capacity(n);
    for b in &rhs {
        let neg: Vec<f64> = b.iter().map(|x| -x).collect();
        let s = solver.solve(&neg)?;
        report.residuals.push(s.residual);
        exact_parts.push(s.x);
        negs.push(neg);
    }
    {
        let sym = kmat.symbolic();
        let systems: Vec<(&[f64], &[f64])> = exact_parts.iter().zip(&negs).map(|(x, b)| (&x[..], &b[..])).collect();
        report.push_check(
            verify::periods::linear_residual_check(n_unknowns, sym.col_ptr(), sym.row_idx(), kmat.val(), &systems, params.solve_tolerance)
                .because(format!("one sparse Cholesky of an SPD stiffness matrix: backward stable, measured relative residual <= 5.7e-14 on the corpus; {:e} is the caller's bound", params.solve_tolerance)),
        );
    }
    // B and W, face by face: ω = v + Σ_n g_n ∇φ_n, ∫ω_k·ω_l = A(v_k·v_l + v_k·⟨∇g_l⟩ + v_l·⟨∇g_k⟩ + ⟨∇g_k·∇g_l⟩)
    let mut gram = vec![vec![0.0; n]; n];
    let mut wedge = vec![vec![0.0; n]; n];
    let mut gram_c = vec![vec![0.0; n]; n];
    for (f, (lf, dof)) in faces.iter().enumerate() {
        // ∇g_k = Σ_a q_{k,a}(λ) ∇λ_a with affine q
        let q: Vec<[Affine; 3]> = (0..n)
            .map(|k| {
                let mut acc = [[0.0; 4]; 3];
                for (i, pn) in basis.iter().enumerate() {
                    let gi = exact_parts[k][dof[i]];
                    for a in 0..3 {
                        for t in 0..4 {
                            acc[a][t] += gi * pn[a][t];
                        }
                    }
                }
                acc
            })
            .collect();
        for k in 0..n {
            for m in k..n {
                let (vk, vm) = (face_v[k][f], face_v[m][f]);
                let mut s = dot(vk, vm);
                for a in 0..3 {
                    s += dot(vk, lf.grad[a]) * mean(&q[m][a]) + dot(vm, lf.grad[a]) * mean(&q[k][a]);
                    for c in 0..3 {
                        s += dot(lf.grad[a], lf.grad[c]) * mean_product(&q[k][a], &q[m][c]);
                    }
                }
                // compensated accumulation over faces
                let y = lf.area * s - gram_c[k][m];
                let t = gram[k][m] + y;
                gram_c[k][m] = (t - gram[k][m]) - y;
                gram[k][m] = t;
                if m > k {
                    wedge[k][m] += lf.area * (vk[0] * vm[1] - vk[1] * vm[0]);
                }
            }
        }
    }
    for k in 0..n {
        for m in 0..k {
            gram[k][m] = gram[m][k];
            wedge[k][m] = -wedge[m][k];
        }
    }
    // W must be the integer intersection pairing, and verify's own wedge of the cochains
    let tris = mesh.triangles().to_vec();
    let edges = super::periods::edge_list(mesh);
    report.push_check(
        verify::periods::intersection_form_check(&tris, &edges, &cochains, &wedge, params.wedge_tolerance).because(
            "W sums A_f (v_k x v_l) of integer cochains: the exact intersection numbers up to the rounding of the face sums (measured <= 1.1e-16)",
        ),
    );
    report.push_check(
        verify::periods::positive_definite_check(&gram, super::holomorphic::GRAM_CONDITION_TOLERANCE)
            .because(super::holomorphic::GRAM_REASON),
    );
    // W Cᵀ = B
    let ct = dense_solve(&wedge, &gram, "conjugate system W C^T = B (Eq. 3.15)")?;
    let coeffs: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| ct[j][i]).collect()).collect();
    let mut integer_periods = vec![vec![0.0; n]; n];
    for k in 0..n {
        for (j, lp) in gens.genus_loops.iter().enumerate() {
            integer_periods[k][j] = super::periods::loop_period(mesh, &cochains[k], lp)?.round();
        }
    }
    let periods: Vec<Vec<[f64; 2]>> = (0..n)
        .map(|k| {
            (0..n)
                .map(|j| [integer_periods[k][j], (0..n).map(|m| coeffs[k][m] * integer_periods[m][j]).sum()])
                .collect()
        })
        .collect();
    let (mut tau, mut tau_unreduced) = (None, None);
    if genus == 1 {
        let (a, b) = (periods[0][0], periods[0][1]);
        let den = a[0] * a[0] + a[1] * a[1];
        if !(den > 0.0 && den.is_finite()) {
            return Err(MapError::Solver(format!("the holomorphic form has period {a:?} along the first generator")));
        }
        let mut t = [(b[0] * a[0] + b[1] * a[1]) / den, (b[1] * a[0] - b[0] * a[1]) / den];
        if t[1] < 0.0 {
            t = [-t[0], -t[1]];
            report.note("Im(B/A) < 0 (gamma_1 . gamma_2 = -1): beta = -gamma_2 is used");
        }
        if !(t[1] > 0.0 && t[0].is_finite() && t[1].is_finite()) {
            return Err(MapError::Solver(format!("degenerate modulus tau = {t:?} (periods {a:?}, {b:?})")));
        }
        let red = reduce_modular_detailed(t);
        report.push_check(verify::periods::modular_reduction_check(t, red.tau, red.matrix, 1e-9).because(
            "the reduction is O(10) exact integer steps on an O(1) modulus: its image is in the fundamental domain and equals M(tau) to rounding",
        ));
        report.measure("tau_re", red.tau[0], "reduced modulus, real part");
        report.measure("tau_im", red.tau[1], "reduced modulus, imaginary part");
        report.note(format!(
            "{:?} elements: tau (unreduced) = {:.12} + {:.12} i, reduced = {:.12} + {:.12} i",
            params.order, t[0], t[1], red.tau[0], red.tau[1]
        ));
        tau = Some(red.tau);
        tau_unreduced = Some(t);
    }
    let mut sq = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let c2: f64 = (0..n).map(|k| coeffs[i][k] * coeffs[k][j]).sum::<f64>() + if i == j { 1.0 } else { 0.0 };
            sq = sq.max(c2.abs());
        }
    }
    report.measure("conjugation_squared_plus_identity", sq, "max |C^2 + I| (discretization error of the conjugation)");
    report.note(format!("{:?} elements, {n_unknowns} unknowns, {} faces", params.order, nf));
    let result = PeriodMatrix {
        genus,
        order: params.order,
        gram,
        wedge,
        conjugate_coefficients: coeffs,
        periods,
        tau,
        tau_unreduced,
        n_unknowns,
    };
    report.lenient = params.policy == CheckPolicy::Lenient;
    let result = report.gate(result, params.policy).map_err(MapError::CheckFailed)?;
    Ok((result, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn genus_zero_is_refused_with_its_topology() {
        let m = crate::mesh::generate::icosphere(1).unwrap();
        let he = HalfEdgeMesh::new(&m).unwrap();
        let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
        match period_matrix(&he, &l, &PeriodMatrixParams::default()) {
            Err(MapError::WrongTopology { found, .. }) => assert!(found.contains("genus 0"), "{found}"),
            other => panic!("expected WrongTopology, got {other:?}"),
        }
        let bad = PeriodMatrixParams { solve_tolerance: f64::NAN, ..Default::default() };
        let t = crate::mesh::generate::torus(1.0, 0.3, 12, 6).unwrap();
        let th = HalfEdgeMesh::new(&t).unwrap();
        let tl = EdgeLengths::from_positions(&th, t.positions()).unwrap();
        assert!(matches!(period_matrix(&th, &tl, &bad), Err(MapError::InvalidParameter(_))));
    }

    #[test]
    fn local_stiffness_reproduces_linear_and_quadratic_energies() {
        // right triangle (0,0), (1,0), (0,1): ∫|∇x|² = 1/2, ∫|∇(x²)|² = ∫4x² = 1/3
        let lf = local_face([1.0, 2f64.sqrt(), 1.0], 0.5).unwrap();
        let basis = local_gradients(ElementOrder::Quadratic);
        let energy = |vals: [f64; 6]| {
            let mut s = 0.0;
            for (i, pn) in basis.iter().enumerate() {
                for (j, pm) in basis.iter().enumerate() {
                    let mut k = 0.0;
                    for a in 0..3 {
                        for c in 0..3 {
                            k += dot(lf.grad[a], lf.grad[c]) * mean_product(&pn[a], &pm[c]);
                        }
                    }
                    s += vals[i] * vals[j] * lf.area * k;
                }
            }
            s
        };
        // nodes: corners (0,0), (1,0), (0,1); midpoints (½,0), (½,½), (0,½)
        let x = [0.0, 1.0, 0.0, 0.5, 0.5, 0.0];
        assert!((energy(x) - 0.5).abs() < 1e-15);
        let x2 = x.map(|t| t * t);
        assert!((energy(x2) - 1.0 / 3.0).abs() < 1e-15, "{}", energy(x2));
        let c = [1.0; 6];
        // constants are in the kernel: zero up to the rounding of O(1) entries
        assert!(energy(c).abs() < 1e-13, "{}", energy(c));
    }
}
