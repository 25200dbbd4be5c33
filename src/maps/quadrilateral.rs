//! Conformal maps of quadrilaterals (disks with four marked boundary vertices) onto
//! rectangles, and their conformal module.
//!
//! With the corners `c0, c1, c2, c3` in boundary order (counter-clockwise, surface on the
//! left) the sides are `S0 = c0→c1` (bottom), `S1 = c1→c2` (right), `S2 = c2→c3` (top) and
//! `S3 = c3→c0` (left). The conformal map onto `[0, 1] × [0, M]` has coordinates
//!
//! * `x = u`: harmonic, `u = 0` on `S3`, `u = 1` on `S1`, natural (Neumann) condition on
//!   `S0, S2` — Eq. 4.8 at every other vertex;
//! * `y = M v`: harmonic, `v = 0` on `S0`, `v = 1` on `S2`, Neumann on `S1, S3`.
//!
//! The conformal module is `M(Q) = height/width = ∫|∇u|²` and the swapped quadrilateral `Q̃`
//! (roles of the side pairs exchanged) has `M(Q̃) = ∫|∇v|² = 1/M(Q)`. With cotangent weights
//! the discrete energies `M_h = uᵀLu` and `M̃_h = vᵀLv` are exact Dirichlet energies of
//! piecewise-linear functions, so by Dirichlet's principle both are **upper bounds** of the
//! true values on the polyhedral surface: `1/M̃_h ≤ M ≤ M_h`, and `M_h·M̃_h − 1 ≥ 0` is an
//! a-posteriori error estimate (the reciprocal identity `M(Q)·M(Q̃) = 1`). The map's height is
//! the geometric mean `√(M_h/M̃_h)`.
use super::harmonic::{check_disk, conformality_check, exact_orientation, planar_measurements, planar_quality};
use super::harmonic::{residual_check, Attempt, PlanarQuality, FLIPS_REASON, FOLD_TEST_REASON};
use super::weights::{laplacian, WeightKind};
use super::MapError;
use crate::linalg::{matvec, DirichletSolver};
use crate::metric::EdgeLengths;
use crate::report::{CheckPolicy, Report};
use crate::{FaceId, HalfEdgeMesh, VertexId};
use serde::{Deserialize, Serialize};

/// Parameters of [`quadrilateral_map`].
#[derive(Debug, Clone, PartialEq)]
pub struct QuadOptions {
    /// Weights of the map (default: cotangent). The module is always measured with an energy
    /// Laplacian: these weights if [`WeightKind::is_energy`], else cotangent.
    pub weights: WeightKind,
    /// Weights tried in order when the map folds (default `[IntrinsicDelaunay, MeanValue]`);
    /// after them, the interior is re-solved with mean-value weights and the boundary fixed on
    /// the rectangle (an embedding by Floater's theorem, the rectangle being convex).
    pub fallback: Vec<WeightKind>,
    /// Kept for compatibility: `true` is the same as `policy: CheckPolicy::Lenient`.
    pub allow_flips: bool,
    /// The verdict policy ([`crate::report`]): `Gate` (default) turns a failed check into
    /// [`MapError::CheckFailed`] carrying the [`QuadMap`]; `Lenient` returns `Ok`.
    pub policy: CheckPolicy,
}

impl Default for QuadOptions {
    fn default() -> Self {
        QuadOptions {
            weights: WeightKind::Cotangent,
            fallback: vec![WeightKind::IntrinsicDelaunay, WeightKind::MeanValue],
            allow_flips: false,
            policy: CheckPolicy::Gate,
        }
    }
}

/// A quadrilateral mapped onto a rectangle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuadMap {
    /// One point per vertex in `[0, 1] × [0, height]`.
    pub uv: Vec<[f64; 2]>,
    /// The corners `c0..c3` (mapped to `(0,0), (1,0), (1,h), (0,h)`).
    pub corners: [VertexId; 4],
    /// `M(Q) = height/width`, measured as the Dirichlet energy `∫|∇u|²` (an upper bound).
    pub module: f64,
    /// `M(Q̃) = ∫|∇v|²` of the swapped quadrilateral (≈ 1/M; an upper bound of 1/M).
    pub module_swapped: f64,
    /// `M(Q)·M(Q̃)`, 1 in the continuum; ≥ 1 with energy weights.
    pub reciprocal_product: f64,
    /// `|M(Q)·M(Q̃) − 1|`: the a-posteriori error estimate.
    pub reciprocity_error: f64,
    /// `[1/M(Q̃), M(Q)]`, which brackets the true module with energy weights.
    pub module_bounds: [f64; 2],
    /// The rectangle's height (width 1): `√(M(Q)/M(Q̃))`.
    pub height: f64,
    /// Weights used for the module.
    pub module_weights: WeightKind,
    /// Weights of the returned map.
    pub weights: WeightKind,
    /// True when the map is a fallback.
    pub fell_back: bool,
    /// Every attempt at the map.
    pub attempts: Vec<Attempt>,
    /// Quality of the returned map.
    pub quality: PlanarQuality,
    /// Zero-area faces that have all three corners on one side (unavoidable in any map with
    /// straight sides; counted in `quality.zero_area_faces`).
    pub side_ears: Vec<FaceId>,
}

/// A boundary loop from `c0`: its vertices, the length of each edge `k → k+1`, and the loop
/// positions of the four corners.
type CornerLoop = (Vec<VertexId>, Vec<f64>, [usize; 4]);

/// A candidate map: uv, its quality, the weights, and the side ears (its checks are made
/// once, for the chosen map).
struct Chosen {
    uv: Vec<[f64; 2]>,
    quality: PlanarQuality,
    kind: WeightKind,
    ears: Vec<FaceId>,
}

impl Chosen {
    fn acceptable(&self) -> bool {
        self.quality.flipped_faces == 0 && self.quality.zero_area_faces == self.ears.len()
    }
}

/// The boundary loop of a disk starting at `c0`, and the positions of `c1, c2, c3` in it;
/// errors unless the corners are distinct boundary vertices in counter-clockwise order.
fn loop_from(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    corners: [VertexId; 4],
) -> Result<CornerLoop, MapError> {
    check_disk(mesh)?;
    let hs = &mesh.boundary_loops()[0];
    let verts: Vec<VertexId> = hs.iter().map(|&h| mesh.tail(h)).collect();
    let n = verts.len();
    let mut pos = [0usize; 4];
    for (k, c) in corners.iter().enumerate() {
        pos[k] = verts.iter().position(|v| v == c).ok_or_else(|| {
            MapError::InvalidParameter(format!("corner {k} (vertex {c}) is not a boundary vertex"))
        })?;
    }
    let rel: Vec<usize> = pos.iter().map(|&p| (p + n - pos[0]) % n).collect();
    for k in 1..4 {
        if rel[k] <= rel[k - 1] {
            return Err(MapError::InvalidParameter(format!(
                "corners must be distinct and follow the boundary counter-clockwise (surface on the left): \
                 corner {k} (vertex {}) comes too early",
                corners[k]
            )));
        }
    }
    let lp: Vec<VertexId> = (0..n).map(|i| verts[(pos[0] + i) % n]).collect();
    let bl: Vec<f64> = (0..n).map(|i| lengths.get(mesh.edge(hs[(pos[0] + i) % n]))).collect();
    Ok((lp, bl, [0, rel[1], rel[2], rel[3]]))
}

/// Default corners: the boundary vertices nearest to arc lengths `0, L/4, L/2, 3L/4` from
/// the first vertex of the boundary loop (counter-clockwise). Needs ≥ 4 boundary vertices.
pub fn quarter_corners(mesh: &HalfEdgeMesh, lengths: &EdgeLengths) -> Result<[VertexId; 4], MapError> {
    check_disk(mesh)?;
    lengths.check_mesh(mesh)?;
    let hs = &mesh.boundary_loops()[0];
    let n = hs.len();
    if n < 4 {
        return Err(MapError::InvalidParameter(format!("a quadrilateral needs 4 boundary vertices, the boundary has {n}")));
    }
    let mut s = Vec::with_capacity(n);
    let mut acc = 0.0;
    for &h in hs {
        s.push(acc);
        acc += lengths.get(mesh.edge(h));
    }
    let mut idx = [0usize; 4];
    for k in 1..4 {
        let target = acc * k as f64 / 4.0;
        let mut best = idx[k - 1] + 1;
        for i in (idx[k - 1] + 1)..=(n - (4 - k)) {
            if (s[i] - target).abs() < (s[best] - target).abs() {
                best = i;
            }
        }
        idx[k] = best;
    }
    Ok(idx.map(|i| mesh.tail(hs[i])))
}

/// Solve the two mixed problems (u: 0 on S3, 1 on S1; v: 0 on S0, 1 on S2) for a Laplacian.
fn mixed_solves(
    lap: &faer::sparse::SparseColMat<usize, f64>,
    lp: &[VertexId],
    at: [usize; 4],
) -> Result<(Vec<f64>, Vec<f64>, f64), MapError> {
    let n = lp.len();
    let side = |a: usize, b: usize| -> Vec<usize> {
        // loop positions a..=b (b may be n, meaning position 0 again)
        (a..=b).map(|i| lp[i % n].idx()).collect()
    };
    let (s0, s1, s2, s3) = (side(at[0], at[1]), side(at[1], at[2]), side(at[2], at[3]), side(at[3], n));
    let solve = |zero: &[usize], one: &[usize]| -> Result<(Vec<f64>, f64), MapError> {
        let mut fixed = zero.to_vec();
        fixed.extend_from_slice(one);
        let vals: Vec<f64> = zero.iter().map(|_| 0.0).chain(one.iter().map(|_| 1.0)).collect();
        let s = DirichletSolver::new(lap, &fixed)?.solve(&vals, None)?;
        Ok((s.x, s.residual))
    };
    let (u, ru) = solve(&s3, &s1)?;
    let (v, rv) = solve(&s0, &s2)?;
    Ok((u, v, ru.max(rv)))
}

fn energy(lap: &faer::sparse::SparseColMat<usize, f64>, f: &[f64]) -> Result<f64, MapError> {
    let lf = matvec(lap, f)?;
    Ok(f.iter().zip(&lf).map(|(a, b)| a * b).sum())
}

/// Faces whose three corners lie on one side of the quadrilateral.
fn side_ears(mesh: &HalfEdgeMesh, lp: &[VertexId], at: [usize; 4], faces: &[FaceId]) -> Vec<FaceId> {
    let n = lp.len();
    let mut side_of = vec![Vec::<u8>::new(); mesh.n_vertices()];
    for (k, (a, b)) in [(at[0], at[1]), (at[1], at[2]), (at[2], at[3]), (at[3], n)].into_iter().enumerate() {
        for i in a..=b {
            side_of[lp[i % n].idx()].push(k as u8);
        }
    }
    faces
        .iter()
        .copied()
        .filter(|&f| {
            let vs = mesh.face_vertices(f);
            (0u8..4).any(|k| vs.iter().all(|v| side_of[v.idx()].contains(&k)))
        })
        .collect()
}

/// The conformal map of a quadrilateral (a disk with four marked boundary vertices, in
/// counter-clockwise order) onto the rectangle `[0, 1] × [0, h]`, with its conformal module
/// `M = height/width` and the reciprocal identity `M(Q)·M(Q̃) = 1` as a-posteriori error
/// estimate (module documentation). Each coordinate solves Eq. 4.8 with mixed
/// Dirichlet/Neumann boundary conditions.
///
/// Folded maps are replaced by the fallback weights and then by a mean-value map with the
/// boundary fixed on the rectangle; zero-area faces with all corners on one side ("ears")
/// cannot be avoided by any map with straight sides and are reported, not refused.
///
/// Report checks (all from `verify`): `solve_residual` (Eq. 4.8 at the free vertices of
/// both mixed problems), `rectangle_sides` (each side on its line), `flips` (exact, ears
/// allowed), `beltrami_max_abs_mu` (fold test, ears excluded) and the conformality check
/// `beltrami_mean_abs_mu ≤ 4h` ([`super::harmonic::CONFORMALITY_CONSTANT`]; a mean-value
/// fallback is not conformal and may fail it). Measurements: `module`, `module_swapped`,
/// `module_reciprocity` (`|M·M̃ − 1|`, the a-posteriori error), angle distortion, `|μ|`.
/// A failed check is [`MapError::CheckFailed`] carrying the [`QuadMap`] unless lenient.
pub fn quadrilateral_map(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    corners: [VertexId; 4],
    opts: &QuadOptions,
) -> Result<(QuadMap, Report), MapError> {
    lengths.check_mesh(mesh)?;
    let (lp, blen, at) = loop_from(mesh, lengths, corners)?;
    let mut report = Report::new("quadrilateral_map");
    let module_kind = if opts.weights.is_energy() { opts.weights } else { WeightKind::Cotangent };
    let lap_e = laplacian(mesh, lengths, module_kind)?;
    let (u, v, res_e) = mixed_solves(&lap_e.matrix, &lp, at)?;
    let m = energy(&lap_e.matrix, &u)?;
    let mt = energy(&lap_e.matrix, &v)?;
    if !(m > 0.0 && mt > 0.0 && m.is_finite() && mt.is_finite()) {
        return Err(MapError::Solver(format!("degenerate module: M = {m}, M~ = {mt}")));
    }
    let height = (m / mt).sqrt();
    let product = m * mt;
    report.residuals.push(res_e);
    let mut attempts = Vec::new();
    let mut chosen: Option<Chosen> = None;
    let kinds: Vec<WeightKind> = std::iter::once(opts.weights).chain(opts.fallback.iter().copied()).collect();
    let mut first_boundary: Option<Vec<[f64; 2]>> = None;
    for (i, &kind) in kinds.iter().enumerate() {
        if i > 0 && kinds[..i].contains(&kind) {
            continue;
        }
        let (uu, vv, res, neg) = if kind == module_kind {
            (u.clone(), v.clone(), res_e, lap_e.negative_weights)
        } else {
            let lap = laplacian(mesh, lengths, kind)?;
            let (a, b, r) = mixed_solves(&lap.matrix, &lp, at)?;
            (a, b, r, lap.negative_weights)
        };
        let uv: Vec<[f64; 2]> = uu.iter().zip(&vv).map(|(&x, &y)| [x, height * y]).collect();
        if first_boundary.is_none() {
            first_boundary = Some(lp.iter().map(|b| uv[b.idx()]).collect());
        }
        let (q, _) = planar_quality(mesh, lengths, &uv)?;
        let (_, zero) = exact_orientation(mesh.triangles(), &uv);
        let ears = side_ears(mesh, &lp, at, &zero);
        attempts.push(Attempt {
            weights: kind,
            flipped_faces: q.flipped_faces,
            zero_area_faces: q.zero_area_faces,
            max_beltrami: q.max_beltrami,
            mean_beltrami: q.mean_beltrami,
            negative_weights: neg,
            residual: res,
        });
        report.residuals.push(res);
        let acceptable = q.flipped_faces == 0 && q.zero_area_faces == ears.len();
        if !acceptable {
            report.note(format!(
                "{kind} weights ({neg} negative): {} flipped and {} zero-area faces",
                q.flipped_faces, q.zero_area_faces
            ));
        }
        chosen = Some(Chosen { uv, quality: q, kind, ears });
        if acceptable {
            break;
        }
    }
    if !chosen.as_ref().is_some_and(Chosen::acceptable) {
        // last resort: boundary fixed on the rectangle, interior by mean-value weights
        let nb = lp.len();
        let mut bpts = first_boundary.unwrap_or_default();
        // each side: the free coordinate must increase along the side, else arc length
        let sides = [(at[0], at[1]), (at[1], at[2]), (at[2], at[3]), (at[3], nb)];
        let corner_pts = [[0.0, 0.0], [1.0, 0.0], [1.0, height], [0.0, height]];
        for (k, &(a, b)) in sides.iter().enumerate() {
            let (p, q) = (corner_pts[k], corner_pts[(k + 1) % 4]);
            let t: Vec<f64> = (a..=b)
                .map(|i| {
                    let x = bpts[i % nb];
                    let d = [q[0] - p[0], q[1] - p[1]];
                    ((x[0] - p[0]) * d[0] + (x[1] - p[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1])
                })
                .collect();
            let monotone = t.windows(2).all(|w| w[1] > w[0]) && t.first() == Some(&0.0) && t.last() == Some(&1.0);
            let t: Vec<f64> = if monotone {
                t
            } else {
                let mut acc = vec![0.0];
                for i in a..b {
                    let last = *acc.last().unwrap_or(&0.0);
                    acc.push(last + blen[i % nb]);
                }
                let tot = *acc.last().unwrap_or(&1.0);
                acc.iter().map(|x| x / tot).collect()
            };
            for (j, i) in (a..=b).enumerate() {
                bpts[i % nb] = [p[0] + t[j] * (q[0] - p[0]), p[1] + t[j] * (q[1] - p[1])];
            }
        }
        let lap = laplacian(mesh, lengths, WeightKind::MeanValue)?;
        let idx: Vec<usize> = lp.iter().map(|v| v.idx()).collect();
        let solver = DirichletSolver::new(&lap.matrix, &idx)?;
        let xs: Vec<f64> = bpts.iter().map(|p| p[0]).collect();
        let ys: Vec<f64> = bpts.iter().map(|p| p[1]).collect();
        let sols = solver.solve_many(&[xs, ys], None)?;
        let uv: Vec<[f64; 2]> = sols[0].x.iter().zip(&sols[1].x).map(|(&x, &y)| [x, y]).collect();
        let res = sols.iter().map(|s| s.residual).fold(0.0, f64::max);
        let (q, _) = planar_quality(mesh, lengths, &uv)?;
        let (_, zero) = exact_orientation(mesh.triangles(), &uv);
        let ears = side_ears(mesh, &lp, at, &zero);
        report.note(format!(
            "fell back to mean-value weights with the boundary fixed on the rectangle: {} flipped, {} zero-area faces",
            q.flipped_faces, q.zero_area_faces
        ));
        attempts.push(Attempt {
            weights: WeightKind::MeanValue,
            flipped_faces: q.flipped_faces,
            zero_area_faces: q.zero_area_faces,
            max_beltrami: q.max_beltrami,
            mean_beltrami: q.mean_beltrami,
            negative_weights: 0,
            residual: res,
        });
        report.residuals.push(res);
        chosen = Some(Chosen { uv, quality: q, kind: WeightKind::MeanValue, ears });
    }
    let Some(Chosen { uv, quality, kind, ears }) = chosen else {
        return Err(MapError::InvalidParameter("no weights to try".into()));
    };
    let fell_back = attempts.len() > 1;
    if fell_back {
        let a0 = &attempts[0];
        report.note(format!(
            "map fell back from {} to {kind} weights: max |mu| {:.4} -> {:.4}, mean |mu| {:.4} -> {:.4}",
            a0.weights, a0.max_beltrami, quality.max_beltrami, a0.mean_beltrami, quality.mean_beltrami
        ));
    }
    if !ears.is_empty() {
        report.note(format!(
            "{} zero-area faces have all three corners on one side of the rectangle (first face {}); \
             no map with straight sides can avoid them",
            ears.len(),
            ears[0]
        ));
    }
    let nb = lp.len();
    let side = |a: usize, b: usize| -> Vec<u32> { (a..=b).map(|i| lp[i % nb].0).collect() };
    let (s0, s1, s2, s3) = (side(at[0], at[1]), side(at[1], at[2]), side(at[2], at[3]), side(at[3], nb));
    let mut fixed_u = vec![false; mesh.n_vertices()];
    let mut fixed_v = vec![false; mesh.n_vertices()];
    for &i in s1.iter().chain(&s3) {
        fixed_u[i as usize] = true;
    }
    for &i in s0.iter().chain(&s2) {
        fixed_v[i as usize] = true;
    }
    let cu = residual_check(&lap_e.matrix, std::slice::from_ref(&u), &fixed_u, &format!("u with {module_kind} weights"));
    let cv = residual_check(&lap_e.matrix, std::slice::from_ref(&v), &fixed_v, &format!("v with {module_kind} weights"));
    report.push_check(if cv.value > cu.value || !cv.pass { cv } else { cu });
    let sides = [
        verify::maps::on_line("rectangle_sides", &uv, &s0, 1, 0.0, 1e-12),
        verify::maps::on_line("rectangle_sides", &uv, &s1, 0, 1.0, 1e-12),
        verify::maps::on_line("rectangle_sides", &uv, &s2, 1, height, 1e-12 * height.max(1.0)),
        verify::maps::on_line("rectangle_sides", &uv, &s3, 0, 0.0, 1e-12),
    ];
    let worst_side = sides.iter().position(|c| !c.pass).unwrap_or_else(|| {
        (0..4).fold(0, |b, k| if sides[k].value > sides[b].value { k } else { b })
    });
    let mut sc = sides[worst_side].clone();
    sc.detail = format!("side S{worst_side} (worst of the four): {}", sc.detail);
    report.push_check(sc.because("the sides are Dirichlet data 0, 1 (x) and 0, h (y): exact up to rounding of h*1"));
    let ear_ids: Vec<usize> = ears.iter().map(|f| f.idx()).collect();
    report.push_check(verify::maps::flips_allowing(mesh.triangles(), &uv, &ear_ids).because(FLIPS_REASON));
    let mut is_ear = vec![false; mesh.n_faces()];
    for &f in &ear_ids {
        is_ear[f] = true;
    }
    let fl = super::harmonic::face_lengths(mesh, lengths);
    let keep: Vec<usize> = (0..mesh.n_faces()).filter(|&f| !is_ear[f]).collect();
    let tris: Vec<[u32; 3]> = keep.iter().map(|&f| mesh.triangles()[f]).collect();
    let kfl: Vec<[f64; 3]> = keep.iter().map(|&f| fl[f]).collect();
    let b = verify::cauchy_riemann::beltrami_lengths(&tris, &kfl, &uv);
    let mut fold = b.check(1.0 - 1e-12).because(FOLD_TEST_REASON);
    fold.detail.push_str(&format!("; {} side ears excluded", ears.len()));
    report.push_check(fold);
    report.push_check(conformality_check(&b));
    report.push_check(super::harmonic::p95_check(&b));
    report.measure("module", m, "M(Q) = integral |grad u|^2 = height/width (Dirichlet upper bound)");
    report.measure("module_swapped", mt, "M(Q~) = integral |grad v|^2 (upper bound of 1/M(Q))");
    report.measure(
        "module_reciprocity",
        (product - 1.0).abs(),
        format!("|M(Q) M(Q~) - 1| (a-posteriori error estimate); module bracket [{:.10}, {m:.10}]", 1.0 / mt),
    );
    planar_measurements(&mut report, &quality);
    report.iterations = attempts.len();
    let policy = if opts.allow_flips { CheckPolicy::Lenient } else { opts.policy };
    report.lenient = policy == CheckPolicy::Lenient;
    let result = QuadMap {
            uv,
            corners,
            module: m,
            module_swapped: mt,
            reciprocal_product: product,
            reciprocity_error: (product - 1.0).abs(),
            module_bounds: [1.0 / mt, m],
            height,
            module_weights: module_kind,
            weights: kind,
            fell_back,
            attempts,
            quality,
            side_ears: ears,
        };
    let result = report.gate(result, policy).map_err(MapError::CheckFailed)?;
    Ok((result, report))
}
