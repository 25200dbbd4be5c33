//! `SparseCholesky::analyze_with_ordering` and `linalg::amd_ordering` (the registration's
//! Newton matrix is ordered by AMD of its vertex graph, each vertex's two unknowns together):
//! a given ordering solves the system as AMD's does, and a bad one is a typed error.
use conformal::linalg::{amd_ordering, SparseCholesky, Triplets};
use faer::sparse::SparseColMat;

/// A grid graph (`k × k` vertices, 4-neighbours plus one diagonal per cell) and its 2×2 blow-up
/// `[[d, s], [s, d]] ⊗` at each vertex with off-diagonal blocks of both signs: symmetric
/// positive definite (diagonally dominant).
fn pair(k: usize) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let n = k * k;
    let mut ends = Vec::new();
    for i in 0..k {
        for j in 0..k {
            let v = i * k + j;
            if j + 1 < k {
                ends.push((v, v + 1));
            }
            if i + 1 < k {
                ends.push((v, v + k));
            }
            if i + 1 < k && j + 1 < k {
                ends.push((v, v + k + 1));
            }
        }
    }
    let mut g = Triplets::with_capacity(n, n, n + 2 * ends.len());
    let mut t = Triplets::with_capacity(2 * n, 2 * n, 4 * n + 8 * ends.len());
    let mut diag = vec![0.1; n];
    for (e, &(v, w)) in ends.iter().enumerate() {
        g.push(v, w, 1.0);
        g.push(w, v, 1.0);
        let b = [-(1.0 + 0.01 * (e % 13) as f64), 0.2 * ((e % 5) as f64 - 2.0) / 2.0, -0.1, -0.7];
        for (r, c, x) in [(0, 0, b[0]), (0, 1, b[1]), (1, 0, b[2]), (1, 1, b[3])] {
            t.push(2 * v + r, 2 * w + c, x);
            t.push(2 * w + c, 2 * v + r, x);
        }
        let m = b.iter().map(|x| x.abs()).sum::<f64>();
        diag[v] += m;
        diag[w] += m;
    }
    for v in 0..n {
        g.push(v, v, 1.0);
        t.push(2 * v, 2 * v, diag[v]);
        t.push(2 * v, 2 * v + 1, 0.05);
        t.push(2 * v + 1, 2 * v, 0.05);
        t.push(2 * v + 1, 2 * v + 1, diag[v]);
    }
    (g.to_csc().expect("graph"), t.to_csc().expect("matrix"))
}

/// The blown-up vertex ordering solves like AMD of the full matrix (relative difference below
/// 1e-12, both residuals below 1e-13); `amd_ordering` returns a permutation and its inverse.
/// Planted: an ordering whose inverse has two entries swapped, and one of the wrong length,
/// are typed errors, not panics.
#[test]
fn blown_up_vertex_ordering_solves_like_amd_and_bad_orderings_are_errors() {
    let (g, a) = pair(40);
    let n = g.nrows();
    let (p, pinv) = amd_ordering(&g).expect("amd");
    let mut seen = vec![false; n];
    for (i, &v) in p.iter().enumerate() {
        assert!(v < n && !seen[v] && pinv[v] == i, "not a permutation at {i}");
        seen[v] = true;
    }
    let fwd: Vec<usize> = p.iter().flat_map(|&v| [2 * v, 2 * v + 1]).collect();
    let inv: Vec<usize> = pinv.iter().flat_map(|&i| [2 * i, 2 * i + 1]).collect();
    let b: Vec<f64> = (0..2 * n).map(|i| ((i * 31) % 17) as f64 - 8.0).collect();
    let mut c = SparseCholesky::analyze_with_ordering(&a, Default::default(), &fwd, &inv).expect("analyze");
    c.factor(&a).expect("factor");
    let x = c.solve(&b).expect("solve");
    let mut d = SparseCholesky::analyze(&a).expect("analyze");
    d.factor(&a).expect("factor");
    let y = d.solve(&b).expect("solve");
    assert!(x.residual < 1e-13 && y.residual < 1e-13, "residuals {:e} {:e}", x.residual, y.residual);
    let scale = y.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let dev = x.x.iter().zip(&y.x).fold(0.0f64, |m, (u, v)| m.max((u - v).abs())) / scale;
    assert!(dev < 1e-12, "given ordering vs AMD: relative difference {dev:e}");
    // planted: a broken inverse, a short ordering
    let mut bad = inv.clone();
    bad.swap(0, 3);
    assert!(SparseCholesky::analyze_with_ordering(&a, Default::default(), &fwd, &bad).is_err());
    assert!(SparseCholesky::analyze_with_ordering(&a, Default::default(), &fwd[1..], &inv[1..]).is_err());
}
