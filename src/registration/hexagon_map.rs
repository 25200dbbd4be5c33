//! The initial map of Alg. 6 (dissertation §4.4.4, issue 12 Deliver 2) for one hexagon: a
//! source hexagon mesh ([`super::seams::HexagonMesh`]) onto a target convex polygon (the Klein
//! image of the corresponding target hexagon).
//!
//! **Dirichlet data.** The boundary loop of the source mesh (counter-clockwise) is cut at its
//! six corners; the arc from corner `i` to the next corner along the loop goes onto the
//! target segment between their images, proportionally to hyperbolic arc length (the sum of
//! the source's boundary side lengths). A seam shared by the two hexagon meshes of a pants has
//! the same vertices and side lengths in both, so both sides get the same parameterisation.
//! The fraction is placed by hyperbolic length along the target side
//! ([`klein_geodesic_point`]), not linearly in Klein coordinates: the two hexagons of a pants
//! (and the two pants along a cutting curve) live in target frames an isometry apart, which
//! keeps hyperbolic fractions and moves Klein-linear ones.
//!
//! **Interior.** The discrete harmonic map with **uniform (Tutte) weights** `w_ij = 1`: every
//! interior vertex is the average of its neighbours, `L_II x_I = −L_IB x_B` (`L` the graph
//! Laplacian), solved for both coordinates with `crate::linalg::SparseCholesky` (`L_II` is
//! symmetric positive definite on a connected disk). Positive weights and a convex boundary
//! polygon make the map an embedding (Tutte; Floater 2003, "One-to-one piecewise linear
//! mappings over triangulations") provided no interior edge joins two boundary vertices on one
//! side; uniform weights are chosen over cotangent weights because those can be negative on
//! obtuse triangles (the centroid fans of split faces have many), which voids the theorem, and
//! over mean-value weights because they need no angles and are exactly positive.
//!
//! **Check.** Every image triangle is strictly counter-clockwise, decided by exact
//! orientation in `verify` (`hexagon_map_flips`, a count, tolerance 0); the mean-value residual
//! is a measurement.
use super::seams::HexagonMesh;
use crate::report::{Check, CheckFailure, CheckPolicy, Report};
use std::collections::HashMap;
use thiserror::Error;

/// Why a hexagon map failed.
#[derive(Debug, Error)]
pub enum HexagonMapError {
    /// A gating check failed (the report and the map travel with it).
    #[error(transparent)]
    CheckFailed(Box<CheckFailure>),
    /// The source mesh or the target polygon is unusable (names the element).
    #[error("hexagon map: {0}")]
    BadInput(String),
    /// The linear solve failed.
    #[error("hexagon map: {0}")]
    Solve(String),
}

/// The interior weights of [`hexagon_map`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum HexagonWeights {
    /// `w_ij = 1` (Tutte; symmetric, Cholesky).
    #[default]
    Uniform,
    /// Floater's mean-value weights of the source's own Klein layout,
    /// `w_ij = (tan(α/2) + tan(β/2)) / |k_i − k_j|` (`α`, `β` the Klein-layout angles at `i`
    /// beside edge `ij`): positive for every non-degenerate counter-clockwise layout (so the
    /// embedding theorem holds), and with linear precision: a source hexagon mapped onto its own
    /// Klein hexagon is the identity of the layout (an isometric pair starts at the isometry).
    /// Not symmetric: sparse LU.
    MeanValue,
}

/// Parameters of [`hexagon_map`].
#[derive(Debug, Clone, Copy, Default)]
pub struct HexagonMapParams {
    /// What a failed check does.
    pub policy: CheckPolicy,
    /// Interior weights (default uniform).
    pub weights: HexagonWeights,
    /// Test hook (a planted defect): the boundary arc starting at this corner label gets the
    /// parameterisation `t ↦ t²` instead of arc length, so a seam shared with the other hexagon
    /// mesh of its pants is parameterised differently on its two sides. `None` (default).
    #[doc(hidden)]
    pub warp_arc: Option<usize>,
}

/// The image of every source vertex in the target polygon.
#[derive(Debug, Clone)]
pub struct HexagonMap {
    /// Image per source vertex (target Klein coordinates).
    pub image: Vec<[f64; 2]>,
    /// Checks, measurements, timings.
    pub report: Report,
}

/// Map `source` onto the convex polygon `target` (`target[i]` the image of
/// `source.corners[i]`; see the module doc).
pub fn hexagon_map(source: &HexagonMesh, target: &[[f64; 2]; 6], params: &HexagonMapParams) -> Result<HexagonMap, HexagonMapError> {
    let t0 = std::time::Instant::now();
    let bad = HexagonMapError::BadInput;
    let tris = &source.triangles;
    let nv = source.poincare.len();
    if tris.is_empty() || source.face_lengths.len() != tris.len() {
        return Err(bad(format!("{} faces, {} face lengths", tris.len(), source.face_lengths.len())));
    }
    if let Some(f) = tris.iter().position(|t| t.iter().any(|&v| v as usize >= nv)) {
        return Err(bad(format!("face {f} names a vertex out of range ({nv} vertices)")));
    }
    if let Some(i) = target.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
        return Err(bad(format!("target vertex {i} is not finite")));
    }
    let (lp, seg, nbrs) = boundary_loop(source)?;
    let label: HashMap<u32, usize> = source.corners.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let mut fixed: Vec<Option<[f64; 2]>> = vec![None; nv];
    let n = lp.len();
    let starts: Vec<usize> = (0..n).filter(|&i| label.contains_key(&lp[i])).collect();
    if starts.len() != 6 {
        return Err(bad(format!("{} of the six corners lie on the boundary loop", starts.len())));
    }
    for (s, &i0) in starts.iter().enumerate() {
        let i1 = starts[(s + 1) % 6];
        let (pa, pb) = (target[label[&lp[i0]]], target[label[&lp[i1]]]);
        let m = (i1 + n - i0) % n;
        let m = if m == 0 { n } else { m };
        let total: f64 = (0..m).map(|k| seg[(i0 + k) % n]).sum();
        if !(total > 0.0) {
            return Err(bad(format!("boundary arc from corner {} has length {total}", label[&lp[i0]])));
        }
        let mut acc = 0.0;
        let warp = params.warp_arc == Some(label[&lp[i0]]);
        for k in 0..m {
            let t = if warp { (acc / total).powi(2) } else { acc / total };
            fixed[lp[(i0 + k) % n] as usize] = Some(klein_geodesic_point(pa, pb, t));
            acc += seg[(i0 + k) % n];
        }
    }
    // interior weights: per vertex (neighbour, weight)
    let wts: Vec<Vec<(u32, f64)>> = match params.weights {
        HexagonWeights::Uniform => nbrs.iter().map(|ns| ns.iter().map(|&w| (w, 1.0)).collect()).collect(),
        HexagonWeights::MeanValue => mean_value_weights(source)?,
    };
    let interior: Vec<usize> = (0..nv).filter(|&v| fixed[v].is_none()).collect();
    let index: HashMap<usize, usize> = interior.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let ni = interior.len();
    let mut image: Vec<[f64; 2]> = fixed.iter().map(|x| x.unwrap_or([0.0, 0.0])).collect();
    if ni > 0 {
        let mut trip = Vec::new();
        let mut rhs = vec![0.0; 2 * ni];
        for (i, &v) in interior.iter().enumerate() {
            trip.push(faer::sparse::Triplet::new(i, i, wts[v].iter().map(|x| x.1).sum::<f64>()));
            for &(w, k) in &wts[v] {
                match index.get(&(w as usize)) {
                    Some(&j) => trip.push(faer::sparse::Triplet::new(i, j, -k)),
                    None => {
                        let p = fixed[w as usize].unwrap_or([0.0, 0.0]);
                        rhs[i] += k * p[0];
                        rhs[ni + i] += k * p[1];
                    }
                }
            }
        }
        let a = faer::sparse::SparseColMat::<usize, f64>::try_new_from_triplets(ni, ni, &trip).map_err(|e| HexagonMapError::Solve(format!("assembly: {e:?}")))?;
        match params.weights {
            HexagonWeights::Uniform => {
                let chol = crate::linalg::SparseCholesky::new(&a).map_err(|e| HexagonMapError::Solve(e.to_string()))?;
                chol.solve_block_in_place(&mut rhs, 2).map_err(|e| HexagonMapError::Solve(e.to_string()))?;
            }
            HexagonWeights::MeanValue => {
                let lu = crate::linalg::SparseLu::new(&a).map_err(|e| HexagonMapError::Solve(e.to_string()))?;
                let sol = lu.solve_many(&[rhs[..ni].to_vec(), rhs[ni..].to_vec()]).map_err(|e| HexagonMapError::Solve(e.to_string()))?;
                rhs[..ni].copy_from_slice(&sol[0].x);
                rhs[ni..].copy_from_slice(&sol[1].x);
            }
        }
        for (i, &v) in interior.iter().enumerate() {
            image[v] = [rhs[i], rhs[ni + i]];
        }
    }
    let mut report = Report::new("hexagon_map");
    report.lenient = params.policy == CheckPolicy::Lenient;
    let residual = interior
        .iter()
        .map(|&v| {
            let k: f64 = wts[v].iter().map(|x| x.1).sum();
            let (sx, sy) = wts[v].iter().fold((0.0, 0.0), |s, &(w, c)| (s.0 + c * image[w as usize][0], s.1 + c * image[w as usize][1]));
            ((image[v][0] - sx / k).powi(2) + (image[v][1] - sy / k).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    report.measure("mean_value_residual", residual, format!("max |x_v - weighted mean of its neighbours| over interior vertices (target units; {:?} weights)", params.weights));
    report.measure("interior_vertices", ni as f64, "vertices solved for");
    let flips = verify::pants::non_positive_triangles(tris, &image);
    report.push_check(
        Check::at_most("hexagon_map_flips", flips as f64, 0.0, format!("{flips} of {} image triangles not strictly counter-clockwise (exact orientation)", tris.len()))
            .because("positive (Tutte) weights and a convex target polygon give an embedding (Tutte, Floater): no flipped triangle, a count"),
    );
    report.time("total", t0.elapsed().as_secs_f64());
    let out = HexagonMap { image, report };
    out.report.clone().gate(out, params.policy).map_err(HexagonMapError::CheckFailed)
}

/// The point at the fraction `t` of the **hyperbolic** length of the geodesic from `a` to `b`
/// (Klein model; on the straight chord between them): in the hyperboloid model
/// `(sinh((1 − t)d) X + sinh(t d) Y) / sinh d`, `d` the distance. Invariant under isometries,
/// so a side mapped from two hexagon frames (an isometry apart) lands on the same points.
fn klein_geodesic_point(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    let lift = |p: [f64; 2]| {
        let w = 1.0 / (1.0 - p[0] * p[0] - p[1] * p[1]).max(f64::MIN_POSITIVE).sqrt();
        [w, w * p[0], w * p[1]]
    };
    let (x, y) = (lift(a), lift(b));
    let cosh_d = (x[0] * y[0] - x[1] * y[1] - x[2] * y[2]).max(1.0);
    let d = cosh_d.acosh();
    if !(d > 1e-300) || t <= 0.0 {
        return if t <= 0.0 || !(d > 1e-300) { [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])] } else { b };
    }
    let (sa, sb) = (((1.0 - t) * d).sinh() / d.sinh(), (t * d).sinh() / d.sinh());
    let z = [0, 1, 2].map(|k| sa * x[k] + sb * y[k]);
    [z[1] / z[0], z[2] / z[0]]
}

/// The boundary loop of a hexagon mesh, counter-clockwise from `corners[0]` (vertices, and per
/// step the side length), and the vertex neighbours.
#[allow(clippy::type_complexity)]
fn boundary_loop(source: &HexagonMesh) -> Result<(Vec<u32>, Vec<f64>, Vec<Vec<u32>>), HexagonMapError> {
    let bad = HexagonMapError::BadInput;
    let tris = &source.triangles;
    let nv = source.poincare.len();
    if let Some(f) = tris.iter().position(|t| t.iter().any(|&v| v as usize >= nv)) {
        return Err(bad(format!("face {f} names a vertex out of range ({nv} vertices)")));
    }
    if source.face_lengths.len() != tris.len() {
        return Err(bad(format!("{} faces, {} face lengths", tris.len(), source.face_lengths.len())));
    }
    // boundary sides (in one face), counter-clockwise successor and length
    let mut count: HashMap<(u32, u32), usize> = HashMap::new();
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let mut succ: HashMap<u32, (u32, f64)> = HashMap::new();
    let mut nbrs: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for (t, l) in tris.iter().zip(&source.face_lengths) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if count[&(a.min(b), a.max(b))] == 1 && succ.insert(a, (b, l[(k + 2) % 3])).is_some() {
                return Err(bad(format!("vertex {a} starts two boundary sides (not a disk)")));
            }
            if !nbrs[a as usize].contains(&b) {
                nbrs[a as usize].push(b);
            }
            if !nbrs[b as usize].contains(&a) {
                nbrs[b as usize].push(a);
            }
        }
    }
    let c0 = source.corners[0];
    let mut lp = vec![c0];
    let mut seg = Vec::new();
    loop {
        let v = lp[lp.len() - 1];
        let &(w, l) = succ.get(&v).ok_or_else(|| bad(format!("corner vertex {v} is not on a closed boundary loop")))?;
        seg.push(l);
        if w == c0 {
            break;
        }
        if lp.len() > succ.len() {
            return Err(bad("the boundary loop does not close".into()));
        }
        lp.push(w);
    }
    Ok((lp, seg, nbrs))
}

/// The corner labels (indices into `source.corners`) in the order the counter-clockwise
/// boundary loop meets them, starting at label 0. A target polygon for [`hexagon_map`] must be
/// strictly convex and counter-clockwise in this order.
pub fn corner_cycle(source: &HexagonMesh) -> Result<[usize; 6], HexagonMapError> {
    let (lp, _, _) = boundary_loop(source)?;
    let label: HashMap<u32, usize> = source.corners.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let seen: Vec<usize> = lp.iter().filter_map(|v| label.get(v).copied()).collect();
    if seen.len() != 6 {
        return Err(HexagonMapError::BadInput(format!("{} of the six corners lie on the boundary loop", seen.len())));
    }
    Ok([seen[0], seen[1], seen[2], seen[3], seen[4], seen[5]])
}

/// Per vertex of a hexagon mesh, the side of the hexagon it lies on, in `H₁`'s labelling (side
/// `k` joins corners `k` and `k + 1`: odd sides are seams, even ones halves of pants
/// boundaries); corners get the seam they end (odd), interior vertices `None`.
pub fn vertex_sides(source: &HexagonMesh) -> Result<Vec<Option<usize>>, HexagonMapError> {
    let (lp, _, _) = boundary_loop(source)?;
    let label: HashMap<u32, usize> = source.corners.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let mut out = vec![None; source.poincare.len()];
    let n = lp.len();
    let starts: Vec<usize> = (0..n).filter(|&i| label.contains_key(&lp[i])).collect();
    if starts.len() != 6 {
        return Err(HexagonMapError::BadInput(format!("{} of the six corners lie on the boundary loop", starts.len())));
    }
    for (s, &i0) in starts.iter().enumerate() {
        let i1 = starts[(s + 1) % 6];
        let (a, b) = (label[&lp[i0]], label[&lp[i1]]);
        let side = if (a + 1) % 6 == b { a } else { b };
        let m = (i1 + n - i0) % n;
        for k in 0..if m == 0 { n } else { m } {
            let v = lp[(i0 + k) % n] as usize;
            out[v] = if k == 0 { Some(if a % 2 == 1 { a } else { (a + 5) % 6 }) } else { Some(side) };
        }
    }
    Ok(out)
}

/// Floater's mean-value weights of the source's Klein layout (see [`HexagonWeights::MeanValue`]);
/// `BadInput` naming the face when a layout angle is not in `(0, π)`.
fn mean_value_weights(source: &HexagonMesh) -> Result<Vec<Vec<(u32, f64)>>, HexagonMapError> {
    let k = &source.klein;
    let mut w: Vec<HashMap<u32, f64>> = vec![HashMap::new(); k.len()];
    for (f, t) in source.triangles.iter().enumerate() {
        for c in 0..3 {
            let (a, b, d) = (t[c] as usize, t[(c + 1) % 3] as usize, t[(c + 2) % 3] as usize);
            let u = [k[b][0] - k[a][0], k[b][1] - k[a][1]];
            let v = [k[d][0] - k[a][0], k[d][1] - k[a][1]];
            let (lu, lv) = (u[0].hypot(u[1]), v[0].hypot(v[1]));
            let theta = (u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1]);
            if !(theta > 0.0 && theta < std::f64::consts::PI && lu > 0.0 && lv > 0.0) {
                return Err(HexagonMapError::BadInput(format!("face {f}: Klein layout angle {theta} at vertex {a} (mean-value weights need a counter-clockwise layout)")));
            }
            let h = (0.5 * theta).tan();
            *w[a].entry(b as u32).or_insert(0.0) += h / lu;
            *w[a].entry(d as u32).or_insert(0.0) += h / lv;
        }
    }
    Ok(w.into_iter()
        .map(|m| {
            let mut v: Vec<(u32, f64)> = m.into_iter().collect();
            v.sort_by_key(|x| x.0);
            v
        })
        .collect())
}
