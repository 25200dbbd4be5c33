//! Sparse assembly and solvers: cross-checks against dense nalgebra solves, analytic
//! solutions (harmonic = linear on planar disks), refactorization with a reused symbolic
//! analysis, and error paths.
mod support_dec;

use conformal::dec::laplace::{cotan_laplacian, cotan_weights, mass_lumped, LaplacianAssembler};
use conformal::linalg::{
    dirichlet_solve, dirichlet_solve_many, dirichlet_solve_masked, matvec, neumann_solve, residual_norm,
    DirichletSolver, LinalgError, SolverKind, SparseCholesky, SparseLu, Triplets,
};
use conformal::metric::EdgeLengths;
use conformal::{HalfEdgeMesh, VertexId};
use faer::sparse::SparseColMat;
use nalgebra::{DMatrix, DVector};
use rand::Rng;
use support_dec::*;

fn dense(a: &SparseColMat<usize, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a.as_ref().get(i, j).copied().unwrap_or(0.0))
}

fn max_rel_diff(x: &[f64], y: &[f64]) -> f64 {
    let s = y.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    x.iter().zip(y).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / s
}

fn metric(m: &TestMesh, he: &HalfEdgeMesh) -> EdgeLengths {
    EdgeLengths::from_positions(he, &m.positions).unwrap()
}

/// `L + M` of a mesh: symmetric positive definite.
fn screened(m: &TestMesh, scale_mass: f64) -> (HalfEdgeMesh, SparseColMat<usize, f64>) {
    let he = m.he();
    let l = metric(m, &he);
    let w = cotan_weights(&he, &l).unwrap();
    let mass: Vec<f64> = mass_lumped(&he, &l).unwrap().iter().map(|x| x * scale_mass).collect();
    let a = LaplacianAssembler::new(&he).assemble_shifted(&w, Some(&mass)).unwrap();
    (he, a)
}

#[test]
fn triplets_sum_duplicates_keep_zeros_and_validate() {
    let mut t = Triplets::new(3, 4);
    t.push(2, 1, 1.0);
    t.push(0, 1, 2.0);
    t.push(2, 1, 3.0);
    t.push(1, 3, 0.0); // explicit zero stays in the pattern
    t.push(0, 0, -1.0);
    let a = t.to_csc().unwrap();
    assert_eq!(a.symbolic().col_ptr(), &[0, 1, 3, 3, 4]);
    assert_eq!(a.symbolic().row_idx(), &[0, 0, 2, 1]);
    assert_eq!(a.val(), &[-1.0, 2.0, 4.0, 0.0]);
    // push order does not change the result for exactly representable sums
    let mut t2 = t.clone();
    t2.entries.reverse();
    let b = t2.to_csc().unwrap();
    assert_eq!(a.val(), b.val());
    assert_eq!(a.symbolic().row_idx(), b.symbolic().row_idx());
    // errors name the entry
    let mut bad = Triplets::new(2, 2);
    bad.push(0, 0, 1.0);
    bad.push(2, 1, 1.0);
    let e = bad.to_csc().unwrap_err();
    assert!(matches!(e, LinalgError::Dimension(_)) && e.to_string().contains("triplet 1 at (2, 1)"), "{e}");
    let mut nan = Triplets::new(2, 2);
    nan.push(1, 1, f64::NAN);
    assert!(matches!(nan.to_csc(), Err(LinalgError::NonFinite(_))));
    // matvec against dense
    let x = [1.0, -2.0, 0.5, 3.0];
    let y = matvec(&a, &x).unwrap();
    let yd = dense(&a) * DVector::from_column_slice(&x);
    assert_eq!(y, yd.as_slice());
    assert!(matvec(&a, &x[..3]).is_err());
    assert_eq!(residual_norm(&a, &x, &y).unwrap(), 0.0);
}

#[test]
fn cholesky_solves_spd_laplacian_plus_mass_and_refactors() {
    let mut m = icosphere(3);
    jitter_radial(&mut m, 0.2, 1);
    let (he, a) = screened(&m, 1.0);
    let n = he.n_vertices();
    let mut chol = SparseCholesky::analyze(&a).unwrap();
    assert!(!chol.is_factored());
    assert!(chol.solve(&vec![1.0; n]).is_err(), "solve before factor must fail");
    chol.factor(&a).unwrap();
    let mut r = rng(5);
    let b: Vec<f64> = (0..n).map(|_| r.random::<f64>() - 0.5).collect();
    let s = chol.solve(&b).unwrap();
    assert!(s.residual < 1e-12, "residual {}", s.residual);
    assert!((residual_norm(&a, &s.x, &b).unwrap() - s.residual).abs() < 1e-13);
    // a different metric on the same connectivity: same pattern, different values
    let mut m2 = icosphere(3);
    jitter_radial(&mut m2, 0.3, 2);
    let (_, a2) = screened(&m2, 3.0);
    chol.factor(&a2).unwrap();
    assert_eq!(chol.n_factorizations(), 2);
    let s2 = chol.solve(&b).unwrap();
    assert!(s2.residual < 1e-12);
    assert!(residual_norm(&a2, &s2.x, &b).unwrap() < 1e-12);
    assert!(max_rel_diff(&s.x, &s2.x) > 1e-3, "refactorization must change the solution");
    // several right-hand sides at once agree with single solves
    let b2: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let many = chol.solve_many(&[b.clone(), b2.clone()]).unwrap();
    assert!(max_rel_diff(&many[0].x, &s2.x) < 1e-14);
    assert!(max_rel_diff(&many[1].x, &chol.solve(&b2).unwrap().x) < 1e-14);
}

#[test]
fn cholesky_matches_dense_solve_after_refactoring() {
    let m = icosphere(1);
    let (_, a) = screened(&m, 1.0);
    let mut mj = icosphere(1);
    jitter_radial(&mut mj, 0.25, 3);
    let (_, a2) = screened(&mj, 0.5);
    let n = a.nrows();
    let mut r = rng(6);
    let b: Vec<f64> = (0..n).map(|_| r.random::<f64>()).collect();
    let mut chol = SparseCholesky::new(&a).unwrap();
    for mat in [&a, &a2, &a] {
        chol.factor(mat).unwrap();
        let x = chol.solve(&b).unwrap().x;
        let xd = dense(mat).cholesky().expect("dense SPD").solve(&DVector::from_column_slice(&b));
        assert!(max_rel_diff(&x, xd.as_slice()) < 1e-12, "sparse vs dense Cholesky");
    }
    assert_eq!(chol.n_factorizations(), 4);
}

/// The by-value refactorization (`factor_values`, for a matrix symmetric by construction,
/// values in the analyzed pattern's storage order) gives the factor of `factor` on the same
/// matrix: solutions equal bit for bit, on two different value sets of one pattern. Its
/// guards: a wrong number of values, a non-finite value and an indefinite matrix are typed
/// errors; `has_pattern` tells the analyzed pattern from another. Planted: one diagonal value
/// moved by 1e-9 relative changes the solution's bits (the comparison sees a wrong value).
#[test]
fn cholesky_factor_values_matches_factor_bit_for_bit() {
    let mut m = icosphere(3);
    jitter_radial(&mut m, 0.2, 11);
    let (_, a) = screened(&m, 1.0);
    let mut m2 = icosphere(3);
    jitter_radial(&mut m2, 0.3, 12);
    let (_, a2) = screened(&m2, 2.5);
    let n = a.nrows();
    let mut r = rng(13);
    let b: Vec<f64> = (0..n).map(|_| r.random::<f64>() - 0.5).collect();
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
    let (cp, ri) = (a.symbolic().col_ptr().to_vec(), a.symbolic().row_idx().to_vec());
    let mut by_matrix = SparseCholesky::analyze(&a).unwrap();
    let mut by_values = SparseCholesky::analyze(&a).unwrap();
    assert!(by_values.has_pattern(&cp, &ri));
    for mat in [&a2, &a] {
        assert!(mat.symbolic().col_ptr() == cp.as_slice() && mat.symbolic().row_idx() == ri.as_slice());
        by_matrix.factor(mat).unwrap();
        by_values.factor_values(mat.val().to_vec()).unwrap();
        let (x, y) = (by_matrix.solve(&b).unwrap(), by_values.solve(&b).unwrap());
        assert!(y.residual < 1e-12, "residual {}", y.residual);
        assert_eq!(bits(&x.x), bits(&y.x), "factor_values differs from factor");
    }
    assert_eq!(by_values.n_factorizations(), 2);
    // planted: a one-entry change is seen by the same comparison
    let mut planted = a.val().to_vec();
    let d0 = (cp[0]..cp[1]).find(|&p| ri[p] == 0).unwrap();
    planted[d0] *= 1.0 + 1e-9;
    by_values.factor_values(planted).unwrap();
    assert_ne!(bits(&by_values.solve(&b).unwrap().x), bits(&by_matrix.solve(&b).unwrap().x));
    // guards
    assert!(matches!(by_values.factor_values(vec![1.0; 3]), Err(LinalgError::PatternMismatch(_))));
    assert!(!by_values.is_factored());
    let mut nan = a.val().to_vec();
    nan[d0] = f64::NAN;
    assert!(matches!(by_values.factor_values(nan), Err(LinalgError::NonFinite(_))));
    let neg: Vec<f64> = a.val().iter().map(|v| -v).collect();
    assert!(matches!(by_values.factor_values(neg), Err(LinalgError::NotPositiveDefinite(_))));
    assert!(by_values.solve(&b).is_err(), "a failed factorization must not be used");
    let other = icosphere(2);
    let (_, a3) = screened(&other, 1.0);
    assert!(!by_values.has_pattern(a3.symbolic().col_ptr(), a3.symbolic().row_idx()));
}

#[test]
fn cholesky_errors() {
    let m = icosphere(1);
    let he = m.he();
    let l = metric(&m, &he);
    let w = cotan_weights(&he, &l).unwrap();
    let asm = LaplacianAssembler::new(&he);
    // indefinite: L − 10 I
    let shift = vec![-10.0; he.n_vertices()];
    let ind = asm.assemble_shifted(&w, Some(&shift)).unwrap();
    let e = SparseCholesky::new(&ind).unwrap_err();
    assert!(matches!(e, LinalgError::NotPositiveDefinite(_)), "{e}");
    // pattern mismatch on refactor
    let a = asm.assemble_shifted(&w, Some(&vec![1.0; he.n_vertices()])).unwrap();
    let mut chol = SparseCholesky::new(&a).unwrap();
    let mut t = Triplets::new(he.n_vertices(), he.n_vertices());
    for i in 0..he.n_vertices() {
        t.push(i, i, 1.0);
    }
    let diag = t.to_csc().unwrap();
    assert!(matches!(chol.factor(&diag), Err(LinalgError::PatternMismatch(_))));
    assert!(!chol.is_factored());
    // non-symmetric values
    let mut t = Triplets::new(2, 2);
    t.push(0, 0, 2.0);
    t.push(1, 0, 1.0);
    t.push(0, 1, 0.5);
    t.push(1, 1, 2.0);
    let ns = t.to_csc().unwrap();
    assert!(matches!(SparseCholesky::new(&ns), Err(LinalgError::NotSymmetric(_))));
    // bad right-hand sides
    chol.factor(&a).unwrap();
    assert!(matches!(chol.solve(&[1.0]), Err(LinalgError::Dimension(_))));
    let mut nanb = vec![0.0; he.n_vertices()];
    nanb[4] = f64::NAN;
    assert!(matches!(chol.solve(&nanb), Err(LinalgError::NonFinite(_))));
}

/// Mean-value weights of a planar mesh (Floater): `w_ij = (tan(α/2) + tan(β/2)) / |x_i − x_j|`
/// with α, β the angles at `i` next to edge `ij`. Not symmetric; reproduces linear functions.
fn mean_value_matrix(m: &TestMesh, he: &HalfEdgeMesh) -> SparseColMat<usize, f64> {
    let n = he.n_vertices();
    let mut t = Triplets::new(n, n);
    let p = |v: usize| m.positions[v];
    let len = |a: usize, b: usize| ((p(a)[0] - p(b)[0]).powi(2) + (p(a)[1] - p(b)[1]).powi(2)).sqrt();
    for tri in &m.triangles {
        for k in 0..3 {
            let (i, j, l) = (tri[k] as usize, tri[(k + 1) % 3] as usize, tri[(k + 2) % 3] as usize);
            // angle at i in this face, between edges ij and il
            let (u, v) = ([p(j)[0] - p(i)[0], p(j)[1] - p(i)[1]], [p(l)[0] - p(i)[0], p(l)[1] - p(i)[1]]);
            let ang = (u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1]);
            let th = (ang / 2.0).tan();
            for (jj, d) in [(j, len(i, j)), (l, len(i, l))] {
                t.push(i, jj, -th / d);
                t.push(i, i, th / d);
            }
        }
    }
    t.to_csc().unwrap()
}

#[test]
fn lu_solves_nonsymmetric_systems() {
    let m = grid_disk(7, 0.3, 8);
    assert_planar_ccw(&m);
    let he = m.he();
    let mut a = mean_value_matrix(&m, &he);
    // make it nonsingular: add a positive diagonal
    let (cp, ri) = (a.symbolic().col_ptr().to_vec(), a.symbolic().row_idx().to_vec());
    {
        let v = a.val_mut();
        for j in 0..cp.len() - 1 {
            for p in cp[j]..cp[j + 1] {
                if ri[p] == j {
                    v[p] += 0.1;
                }
            }
        }
    }
    let n = a.nrows();
    let mut r = rng(9);
    let b: Vec<f64> = (0..n).map(|_| r.random::<f64>()).collect();
    let lu = SparseLu::new(&a).unwrap();
    let s = lu.solve(&b).unwrap();
    assert!(s.residual < 1e-12, "{}", s.residual);
    let xd = dense(&a).lu().solve(&DVector::from_column_slice(&b)).unwrap();
    assert!(max_rel_diff(&s.x, xd.as_slice()) < 1e-11);
    // refactor with new values on the same pattern (symbolic analysis reused)
    let mut lu = lu;
    let mut a2 = a.clone();
    for v in a2.val_mut() {
        *v *= 1.0 + 0.5 * r.random::<f64>();
    }
    lu.refactor(&a2).unwrap();
    let s2 = lu.solve(&b).unwrap();
    let xd2 = dense(&a2).lu().solve(&DVector::from_column_slice(&b)).unwrap();
    assert!(s2.residual < 1e-12 && max_rel_diff(&s2.x, xd2.as_slice()) < 1e-11);
    assert!(max_rel_diff(&s2.x, &s.x) > 1e-6);
    // structurally singular: an empty column
    let mut t = Triplets::new(3, 3);
    t.push(0, 0, 1.0);
    t.push(1, 1, 1.0);
    t.push(2, 1, 1.0);
    let sing = t.to_csc().unwrap();
    match SparseLu::new(&sing) {
        Err(e) => assert!(matches!(e, LinalgError::Singular(_) | LinalgError::Solver(_)), "{e}"),
        Ok(lu) => assert!(lu.solve(&[1.0, 1.0, 1.0]).is_err(), "singular solve must not return NaN"),
    }
}

fn boundary_of(he: &HalfEdgeMesh) -> Vec<usize> {
    (0..he.n_vertices()).filter(|&v| he.is_boundary_vertex(VertexId::from_idx(v))).collect()
}

#[test]
fn dirichlet_reproduces_linear_harmonic_functions() {
    let m = grid_disk(20, 0.3, 10);
    assert_planar_ccw(&m);
    let he = m.he();
    let lap = cotan_laplacian(&he, &metric(&m, &he)).unwrap();
    let bnd = boundary_of(&he);
    let f = |p: [f64; 3]| 0.3 + 2.0 * p[0] - 1.5 * p[1];
    let fixed: Vec<(usize, f64)> = bnd.iter().map(|&v| (v, f(m.positions[v]))).collect();
    let s = dirichlet_solve(&lap, &fixed, None).unwrap();
    assert!(s.residual < 1e-12);
    for v in 0..he.n_vertices() {
        assert!((s.x[v] - f(m.positions[v])).abs() < 1e-10, "vertex {v}");
    }
    // mask form agrees
    let mut mask = vec![false; he.n_vertices()];
    let mut vals = vec![0.0; he.n_vertices()];
    for &(v, x) in &fixed {
        mask[v] = true;
        vals[v] = x;
    }
    let s2 = dirichlet_solve_masked(&lap, &mask, &vals, None).unwrap();
    assert!(max_rel_diff(&s.x, &s2.x) < 1e-14);
    // u and v of a UV map share one factorization
    let u: Vec<f64> = bnd.iter().map(|&v| m.positions[v][0]).collect();
    let w: Vec<f64> = bnd.iter().map(|&v| m.positions[v][1]).collect();
    let uv = dirichlet_solve_many(&lap, &bnd, &[u, w], None).unwrap();
    let solver = DirichletSolver::new(&lap, &bnd).unwrap();
    assert_eq!(solver.kind(), SolverKind::Cholesky);
    for (c, sol) in uv.iter().enumerate() {
        for v in 0..he.n_vertices() {
            assert!((sol.x[v] - m.positions[v][c]).abs() < 1e-10);
        }
    }
    // Poisson with a right-hand side: L x = L g reproduces g for any g with the same boundary
    let mut r = rng(3);
    let g: Vec<f64> = (0..he.n_vertices()).map(|_| r.random::<f64>()).collect();
    let lg = matvec(&lap, &g).unwrap();
    let gb: Vec<f64> = bnd.iter().map(|&v| g[v]).collect();
    let sp = solver.solve(&gb, Some(&lg)).unwrap();
    assert!(max_rel_diff(&sp.x, &g) < 1e-10);
    // errors: repeated or out-of-range fixed unknowns, no fixed vertex (singular)
    assert!(matches!(DirichletSolver::new(&lap, &[0, 0]), Err(LinalgError::InvalidIndex(_))));
    assert!(matches!(DirichletSolver::new(&lap, &[he.n_vertices()]), Err(LinalgError::InvalidIndex(_))));
    assert!(solver.solve(&[1.0], None).is_err());
}

#[test]
fn dirichlet_with_lu_for_mean_value_weights() {
    let m = grid_disk(12, 0.3, 12);
    assert_planar_ccw(&m);
    let he = m.he();
    let a = mean_value_matrix(&m, &he);
    let bnd = boundary_of(&he);
    let solver = DirichletSolver::new(&a, &bnd).unwrap();
    assert_eq!(solver.kind(), SolverKind::Lu);
    let vals: Vec<Vec<f64>> = (0..2).map(|c| bnd.iter().map(|&v| m.positions[v][c]).collect()).collect();
    let sols = solver.solve_many(&vals, None).unwrap();
    for (c, s) in sols.iter().enumerate() {
        assert!(s.residual < 1e-12);
        for v in 0..he.n_vertices() {
            assert!((s.x[v] - m.positions[v][c]).abs() < 1e-10, "mean-value weights reproduce linear functions");
        }
    }
}

#[test]
fn neumann_solves_compatible_systems_gauge_fixed() {
    let mut m = icosphere(2);
    jitter_radial(&mut m, 0.2, 13);
    let he = m.he();
    let lap = cotan_laplacian(&he, &metric(&m, &he)).unwrap();
    let n = he.n_vertices();
    let mut r = rng(14);
    let f0: Vec<f64> = (0..n).map(|_| r.random::<f64>()).collect();
    let b = matvec(&lap, &f0).unwrap();
    let s = neumann_solve(&lap, &b).unwrap();
    assert_eq!(s.n_components, 1);
    assert!(s.compatibility < 1e-14, "{}", s.compatibility);
    assert!(s.residual < 1e-12, "{}", s.residual);
    let mean0 = f0.iter().sum::<f64>() / n as f64;
    let expected: Vec<f64> = f0.iter().map(|x| x - mean0).collect();
    assert!(max_rel_diff(&s.x, &expected) < 1e-10);
    assert!(s.x.iter().sum::<f64>().abs() < 1e-12);
    // incompatible right-hand side
    let mut e0 = vec![0.0; n];
    e0[0] = 1.0;
    assert!(matches!(neumann_solve(&lap, &e0), Err(LinalgError::Incompatible(_))));
    // not a Laplacian: L + M has no constant kernel
    let (_, screened_a) = screened(&m, 1.0);
    assert!(matches!(neumann_solve(&screened_a, &b), Err(LinalgError::Incompatible(_))));
}

#[test]
fn neumann_gauges_each_component() {
    let m = disjoint_union(&icosphere(1), &octasphere(2), [4.0, 0.0, 0.0]);
    let he = m.he();
    assert_eq!(he.n_components(), 2);
    let lap = cotan_laplacian(&he, &metric(&m, &he)).unwrap();
    let n = he.n_vertices();
    let f0: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin() + if i < 42 { 5.0 } else { -3.0 }).collect();
    let b = matvec(&lap, &f0).unwrap();
    let s = neumann_solve(&lap, &b).unwrap();
    assert_eq!(s.n_components, 2);
    assert!(s.residual < 1e-12);
    for range in [0..42, 42..n] {
        let m0 = f0[range.clone()].iter().sum::<f64>() / range.len() as f64;
        assert!(s.x[range.clone()].iter().sum::<f64>().abs() < 1e-11);
        for i in range {
            assert!((s.x[i] - (f0[i] - m0)).abs() < 1e-9, "vertex {i}");
        }
    }
    // compatible overall but not per component: rejected
    let mut bad = vec![0.0; n];
    bad[0] = 1.0;
    bad[n - 1] = -1.0;
    assert!(matches!(neumann_solve(&lap, &bad), Err(LinalgError::Incompatible(_))));
}

#[test]
fn lu_numerically_singular_is_an_error_not_nan() {
    let mut t = Triplets::new(3, 3);
    for (i, j, v) in [(0, 0, 1.0), (0, 1, 1.0), (1, 0, 1.0), (1, 1, 1.0), (2, 2, 2.0), (2, 0, 1.0)] {
        t.push(i, j, v);
    }
    let a = t.to_csc().unwrap();
    match SparseLu::new(&a) {
        Err(e) => assert!(matches!(e, LinalgError::Singular(_) | LinalgError::Solver(_)), "{e}"),
        Ok(lu) => {
            let r = lu.solve(&[1.0, 2.0, 3.0]);
            assert!(r.is_err(), "singular system returned {r:?}");
        }
    }
}

#[test]
fn dirichlet_and_neumann_refactor_with_the_same_pattern() {
    // same connectivity, two different planar embeddings
    let (m1, m2) = (grid_disk(15, 0.3, 31), grid_disk(15, 0.3, 32));
    assert_planar_ccw(&m1);
    assert_planar_ccw(&m2);
    let he = m1.he();
    let (l1, l2) = (cotan_laplacian(&he, &metric(&m1, &he)).unwrap(), cotan_laplacian(&he, &metric(&m2, &he)).unwrap());
    let bnd = boundary_of(&he);
    let mut solver = DirichletSolver::new(&l1, &bnd).unwrap();
    for (m, l) in [(&m1, &l1), (&m2, &l2), (&m1, &l1)] {
        solver.refactor(l).unwrap();
        let vals: Vec<f64> = bnd.iter().map(|&v| m.positions[v][0]).collect();
        let s = solver.solve(&vals, None).unwrap();
        for v in 0..he.n_vertices() {
            assert!((s.x[v] - m.positions[v][0]).abs() < 1e-10);
        }
    }
    let other = cotan_laplacian(&icosphere(1).he(), &metric(&icosphere(1), &icosphere(1).he())).unwrap();
    assert!(matches!(solver.refactor(&other), Err(LinalgError::PatternMismatch(_))));

    // Neumann: two metrics on one closed connectivity
    let (mut s1, mut s2) = (icosphere(2), icosphere(2));
    jitter_radial(&mut s1, 0.2, 33);
    jitter_radial(&mut s2, 0.3, 34);
    let hs = s1.he();
    let (a1, a2) = (cotan_laplacian(&hs, &metric(&s1, &hs)).unwrap(), cotan_laplacian(&hs, &metric(&s2, &hs)).unwrap());
    let n = hs.n_vertices();
    let f0: Vec<f64> = (0..n).map(|i| (1.3 * i as f64).cos()).collect();
    let mean0 = f0.iter().sum::<f64>() / n as f64;
    let mut ns = conformal::linalg::NeumannSolver::new(&a1).unwrap();
    for a in [&a1, &a2] {
        ns.refactor(a).unwrap();
        let s = ns.solve(&matvec(a, &f0).unwrap()).unwrap();
        assert!(s.residual < 1e-12);
        for i in 0..n {
            assert!((s.x[i] - (f0[i] - mean0)).abs() < 1e-9);
        }
    }
}

/// §3.4: a closed 1-form τ is made harmonic as ω = τ + dg with δω = 0, i.e. L g = −d0ᵀ⋆τ
/// (a compatible Neumann problem); ω depends only on the cohomology class of τ.
#[test]
fn harmonic_one_form_in_a_cohomology_class() {
    use conformal::dec::laplace::codifferential;
    use conformal::dec::operators::{apply_d0, apply_d1};
    use conformal::EdgeId;
    let (m, par) = torus(20, 12, 1.0, 0.4);
    let he = m.he();
    let l = metric(&m, &he);
    let w = cotan_weights(&he, &l).unwrap();
    let lap = cotan_laplacian(&he, &l).unwrap();
    let pi = std::f64::consts::PI;
    let wrap = |x: f64| x - 2.0 * pi * (x / (2.0 * pi)).round();
    let dtheta: Vec<f64> = (0..he.n_edges())
        .map(|e| {
            let [a, b] = he.edge_vertices(EdgeId::from_idx(e));
            wrap(par[b.idx()][0] - par[a.idx()][0])
        })
        .collect();
    let solver = conformal::linalg::NeumannSolver::new(&lap).unwrap();
    let mut harmonic = Vec::new();
    for seed in [1u64, 2] {
        let mut r = rng(seed);
        let g0: Vec<f64> = (0..he.n_vertices()).map(|_| r.random::<f64>()).collect();
        let dg0 = apply_d0(&he, &g0).unwrap();
        let tau: Vec<f64> = dtheta.iter().zip(&dg0).map(|(a, b)| a + b).collect();
        let div = codifferential(&he, &w, &tau, None).unwrap();
        let rhs: Vec<f64> = div.iter().map(|x| -x).collect();
        let s = solver.solve(&rhs).unwrap();
        assert!(s.compatibility < 1e-13, "d0ᵀ⋆τ always sums to zero: {}", s.compatibility);
        let dg = apply_d0(&he, &s.x).unwrap();
        let omega: Vec<f64> = tau.iter().zip(&dg).map(|(a, b)| a + b).collect();
        // closed and co-closed
        assert!(apply_d1(&he, &omega).unwrap().iter().all(|x| x.abs() < 1e-12));
        let d = codifferential(&he, &w, &omega, None).unwrap();
        let scale: f64 = w.iter().map(|x| x.abs()).sum::<f64>() / he.n_edges() as f64;
        assert!(d.iter().all(|x| x.abs() < 1e-11 * scale), "δω ≠ 0");
        // energy is minimal in the class
        let e = |f: &[f64]| f.iter().zip(&w).map(|(x, w)| w * x * x).sum::<f64>();
        assert!(e(&omega) <= e(&tau) + 1e-12 && e(&omega) <= e(&dtheta) + 1e-12);
        harmonic.push(omega);
    }
    assert!(max_rel_diff(&harmonic[0], &harmonic[1]) < 1e-9, "harmonic representative depends on the exact part");
}
