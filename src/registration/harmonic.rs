//! The hyperbolic registration (dissertation ch. 4, Alg. 3 and 8, Eq. 4.10–4.11, §4.4.5):
//! the equivariant harmonic map between the hyperbolic metrics of two closed surfaces of the
//! same genus ≥ 2, in the homotopy class fixed by an initial correspondence, certified free of
//! flips and bijective.
//!
//! # Pipeline ([`register_hyperbolic`])
//! 1. **Uniformize** both surfaces (Ricci flow to curvature −1, layout of a fundamental domain
//!    in the Poincaré disk, deck group; [`crate::ricci::uniformize`]).
//! 2. **Correspondence of homotopy classes** ([`super::correspondence`]): the documented
//!    nearest-point correspondence `φ` after normalisation (centroid, RMS radius, principal
//!    axes, the proper axis-sign choice of least ICP residual); every source edge `(v, w)`
//!    becomes a shortest target path `φ(v) → φ(w)` with holonomy `K_vw` (deck elements of the
//!    target's domain copies). This is the isomorphism `ρ: Γ_src → Γ_tgt` edge by edge (in the
//!    gauge where the lift of `v` starts at the representative copy of `φ(v)`). It is
//!    **checked**: every source face's product `K_01 K_12 K_20` must be the identity (else
//!    [`RegisterError::Correspondence`] naming the face), and `ρ` of the source's tree–cotree
//!    generators (products of `K` along the generator loops) must satisfy the source's surface
//!    relation (`registration_relation` check).
//! 3. **The equivariant harmonic map** on the universal cover: per source vertex a point
//!    `f(v)` of the target's Poincaré disk minimising (Eq. 4.10)
//!    `E(f) = ½ Σ_edges k_vw ρ²(f(v), K_vw f(w))`
//!    with the dissertation's cotangent weights `k_vw = cot θ + cot θ'` of the **source's
//!    hyperbolic** corner angles (Def. 3.6 / §4.4.4 convention, no ½). Negative weights (an
//!    obtuse corner pair; 268 of 2304 edges on eight.off) are **kept**: clamping them (tried)
//!    breaks the weights' linear precision and moved the isometry's images by 1.2 % of the
//!    bounding-box diagonal instead of 0.26 %. They are counted in the report
//!    (`negative_weights`).
//!    Alg. 8 (each image to the weighted geodesic mass centre of its neighbours, Eq. 4.11)
//!    is a Jacobi-type iteration whose sweep count grows with the mesh. Here every sweep is a
//!    **Riemannian Newton step** of the same fixed point: in the chart `T_v` sending `f(v)` to
//!    0, the residual `r_v = Σ_w k_vw log_{f(v)}(K_vw f(w))` (the mean-value defect) and the
//!    Hessian of each edge term `½ k ρ²(x, y)` (`x = δ_v`, `y = P_vw δ_w`):
//!    `|x − y|² + (ρ coth ρ − 1)((n·x)² + (n·y)²) − 2 (ρ/sinh ρ − 1)(n·x)(n·y)`, `n` the unit
//!    normal of the geodesic (Jacobi fields in curvature −1), with `P_vw` the unit complex
//!    number of the parallel transport from `K_vw f(w)` to `f(v)` along their geodesic (the
//!    argument of the derivative of the chart transition `T_v ∘ K_vw ∘ T_w⁻¹` at 0). The
//!    Gauss–Newton part alone (the connection Laplacian `|x − y|²`, tried first) converged
//!    in 13 sweeps with clamped weights and not in 200 with the true ones: its lowest modes are
//!    set by the curvature terms it leaves out. The `2n × 2n` real symmetric system is solved
//!    by conjugate gradients preconditioned with the sparse Cholesky factor of its
//!    complex-linear part (`newton::pcg`, [`crate::linalg::HermitianCholesky`]: the blocks are
//!    complex multiplications up to O(ρ²) curvature terms; symbolic analysis once, numeric
//!    factorization per sweep); where that part does not factor or the iterations do not
//!    converge, with faer's real sparse Cholesky ([`crate::linalg::SparseCholesky`]; a matrix
//!    that does not factor gets a Levenberg shift, counted in the report). The update `f(v) ← exp_{f(v)}(t δ_v)` takes the largest
//!    `t ∈ {1, ½, ¼, …}` with `E` not increasing (so the energy is monotone by construction,
//!    and checked). The sweeps stop when the largest geodesic displacement is below
//!    `params.tolerance`.
//! 4. **Map representation** (§4.4.5): each `f(v)` is located in the target's fundamental
//!    domain ([`super::geodesics::locate`]): target face, barycentric weights in the Klein
//!    model of the face's chart (geodesic triangles are straight there) and the cross ratio of
//!    the image with the face's three corners (chart independent).
//! 5. **Evaluation** (§4.5) by the independent [`verify::registration`]: exact flip count and
//!    flipped-area ratio, the bijectivity certificate (no flip, every vertex's image one-ring
//!    winding exactly once, signed image area = target area), the mean-value residual at every
//!    vertex, area and angle distortion (measurements).
//!
//! The Newton core (energy, Hessian, constraints, line search, per-sweep record) lives in
//! [`super::newton`], shared with the landmarked pipeline ([`super::landmarked`]).
//!
//! # Paired loops, and what is not supported yet
//! User-given paired loops (`params.loops_src/loops_tgt`, closed vertex paths) do **not**
//! replace the transfer yet: they *check* it — each source loop's transferred class must be
//! conjugate in `Γ_tgt` to its target loop's class (equal `|trace|`, relative 1e-6, a necessary
//! condition), else [`RegisterError::Correspondence`] naming the loop. Surfaces with boundary
//! and landmarks go to [`super::landmarked`] (cut along the landmarks, sliding boundary,
//! fixed landmark points), which shares this module's Newton core ([`Slide`] constraints).
use super::correspondence::{face_relations, halfedge_transfer, initial_correspondence, transfer_edges, TargetCover, TransferredEdges};
use super::geodesics::{locate, matrix_distance, word_holonomy_of, Charts};
use super::map::SurfaceMap;
use super::register::{Method, RegisterError, RegisterParams, Registration};
use crate::exact::{orient2d, Sign};
use crate::hyperbolic::poincare::to_klein;
use crate::hyperbolic::{cross_ratio::cross_ratio_c64, Mobius, C64};
use crate::metric::EdgeLengths;
use crate::report::{Check, Report};
use crate::ricci::uniformize::{uniformize, Uniformization, UniformizeParams};
use crate::{FaceId, HalfEdgeMesh, Mesh};
use std::f64::consts::PI;
use std::time::Instant;

/// Tolerance of the per-face correspondence relation `K_01 K_12 K_20 = I` (Frobenius
/// distance to ±I). The deck group is discrete: a non-trivial element of a closed hyperbolic
/// surface's group is O(1) away from ±I (at least `2 sinh(systole/4)` in trace terms), while
/// the rounding of the path products measured 3e-11 (eight → its subdivision) and 9e-8
/// (eight → eight.nf7k): 1e-4 separates the two by orders of magnitude either way.
pub const FACE_RELATION_TOLERANCE: f64 = 1e-4;

pub(super) use super::newton::*;

/// Visibility walk from `face` (chart identity) to the face containing the cover point `p`:
/// cross the first side whose line has `p` strictly on its outer side (exact orientation in
/// the Klein model of the current chart). `None` after `max_steps` (a walk may cycle on a
/// non-Delaunay triangulation; the caller falls back to [`locate`]).
fn walk_locate(charts: &Charts, face: usize, p: C64, max_steps: usize) -> Option<(usize, Mobius)> {
    let mesh = charts.mesh();
    let (mut f, mut t) = (face, Mobius::IDENTITY);
    for _ in 0..max_steps {
        let q = to_klein(t.inverse().apply_c64(p));
        let kq = [q.re, q.im];
        // the sides with the point strictly outside; an interior side first (surfaces with
        // boundary: the cover is convex, bounded by lifts of the boundary geodesics, so a point
        // strictly beyond a boundary side only is there by rounding)
        let outside = |k: usize| orient2d(charts.klein(f, k), charts.klein(f, (k + 1) % 3), kq) == Sign::Negative;
        let interior = |k: usize| mesh.face(mesh.twin(mesh.face_halfedge(FaceId(f as u32), k))).is_some();
        match (0..3).find(|&k| outside(k) && interior(k)) {
            None => return Some((f, t)),
            Some(k) => {
                let h = mesh.face_halfedge(FaceId(f as u32), k);
                let Some(g) = mesh.face(mesh.twin(h)) else {
                    return Some((f, t));
                };
                t = charts.cross(&t, h);
                f = g.idx();
            }
        }
    }
    None
}

/// How [`locate_image`] found its face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum LocateRoute {
    /// Visibility walk from the initial face (≤ 200 steps).
    Walk,
    /// Reduced by side pairings towards the domain, then a visibility walk.
    Reduced,
    /// The straight-chord walk of [`locate`] from the start face.
    Chord,
}

/// A face and chart of the target's cover containing the cover point `p`: a visibility walk
/// from `start` (chart identity) if given; else (or when it does not end within 200 steps) the
/// point is reduced towards the domain by side pairings and walked from the start face;
/// last, the chord walk of [`locate`].
pub(super) fn locate_image(charts: &Charts, start: Option<usize>, p: C64, max_steps: usize) -> Result<((usize, Mobius), LocateRoute), String> {
    if let Some(x) = start.and_then(|f| walk_locate(charts, f, p, 200)) {
        return Ok((x, LocateRoute::Walk));
    }
    let (q, t) = reduce_by_pairings(charts, p);
    if let Some((f, c)) = walk_locate(charts, charts.start_face(), q, max_steps.min(100_000)) {
        return Ok(((f, t.inverse().compose(&c)), LocateRoute::Reduced));
    }
    locate(charts, p, max_steps).map(|x| (x, LocateRoute::Chord))
}

/// `(T p, T)` for the product `T` of side pairings (and inverses) of the charts' group that
/// greedily decreases `|p|` (Poincaré), at most 10 000 factors: a cover point in a far copy of
/// the domain brought near its first face, where [`walk_locate`] starts.
fn reduce_by_pairings(charts: &Charts, p: C64) -> (C64, Mobius) {
    let maps: Vec<Mobius> = charts.group.pairings.iter().flat_map(|sp| [sp.map, sp.map.inverse()]).collect();
    let (mut q, mut t) = (p, Mobius::IDENTITY);
    for _ in 0..10_000 {
        let best = maps
            .iter()
            .map(|m| (m, m.apply_c64(q)))
            .filter(|(_, z)| z.re.is_finite() && z.im.is_finite())
            .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        match best {
            Some((m, z)) if z.abs() < q.abs() * (1.0 - 1e-12) => {
                q = z;
                t = m.compose(&t);
            }
            _ => break,
        }
    }
    (q, t)
}

/// Per vertex the 3D angle-defect curvature over a third of the incident area, scaled by
/// `total area / 4π` (dimensionless, invariant under similarity).
pub(super) fn normalised_curvature(mesh: &Mesh) -> Vec<f64> {
    let p = mesh.positions();
    let mut defect = vec![2.0 * PI; p.len()];
    let mut area = vec![0.0f64; p.len()];
    let mut total = 0.0;
    for t in mesh.triangles() {
        let q = t.map(|v| p[v as usize]);
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let cr = |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
        let n = cr(sub(q[1], q[0]), sub(q[2], q[0]));
        let a = 0.5 * dot(n, n).sqrt();
        total += a;
        for k in 0..3 {
            let (u, w) = (sub(q[(k + 1) % 3], q[k]), sub(q[(k + 2) % 3], q[k]));
            let c = cr(u, w);
            defect[t[k] as usize] -= dot(c, c).sqrt().atan2(dot(u, w));
            area[t[k] as usize] += a / 3.0;
        }
    }
    defect.iter().zip(&area).map(|(&k, &a)| if a > 0.0 { k / a * total / (4.0 * PI) } else { 0.0 }).collect()
}

/// Klein-model barycentric weights of `q` in the triangle `k0 k1 k2`, clamped to `[0, 1]` and
/// renormalised (the point was located inside by exact orientation, so only rounding is lost).
pub(super) fn barycentric(k: [C64; 3], q: C64) -> [f64; 3] {
    let area = |a: C64, b: C64, c: C64| (b - a).cross(c - a);
    let tot = area(k[0], k[1], k[2]);
    let mut w = [area(q, k[1], k[2]) / tot, area(k[0], q, k[2]) / tot, area(k[0], k[1], q) / tot];
    for x in w.iter_mut() {
        *x = if x.is_finite() { x.clamp(0.0, 1.0) } else { 1.0 / 3.0 };
    }
    let s = w[0] + w[1] + w[2];
    if s > 0.0 {
        w.iter_mut().for_each(|x| *x /= s);
    }
    w
}

/// The hyperbolic registration of `source` onto `target` (see the module doc): closed
/// surfaces of the same genus ≥ 2, no landmarks. Errors: different topology
/// ([`RegisterError::TopologyMismatch`]), classes that do not correspond
/// ([`RegisterError::Correspondence`], naming the face), unsupported inputs, a failed stage,
/// and a failed gating check ([`RegisterError::CheckFailed`] with the report and the
/// [`Registration`]).
pub fn register_hyperbolic(source: &Mesh, target: &Mesh, params: &RegisterParams) -> Result<Registration, RegisterError> {
    let mut report = Report::new("register_hyperbolic");
    let t_all = Instant::now();
    // the two connectivities and topologies side by side (errors: the source's first)
    let connect = |m: &Mesh| HalfEdgeMesh::new(m).map(|h| {
        let t = topology(&h);
        (h, t)
    });
    let (hs, ht) = rayon::join(|| connect(source), || connect(target));
    let (hs, ts) = hs.map_err(|e| RegisterError::stage("source connectivity", e))?;
    let (ht, tt) = ht.map_err(|e| RegisterError::stage("target connectivity", e))?;
    if ts != tt {
        return Err(RegisterError::TopologyMismatch(format!(
            "source: {} component(s), {} boundary loop(s), genus {:?}; target: {} component(s), {} boundary loop(s), genus {:?}",
            ts.0, ts.1, ts.2, tt.0, tt.1, tt.2
        )));
    }
    if ts.1 != 0 || !params.landmarks_src.is_empty() || !params.landmarks_tgt.is_empty() {
        // surfaces with boundary or landmarks: cut along the landmarks, sliding boundary
        return super::landmarked::register_landmarked_on(source, target, (&hs, &ht), params);
    }
    let unsupported = |d: String| RegisterError::Unsupported { method: "hyperbolic", detail: d };
    if ts.0 != 1 || ts.1 != 0 || ts.2.unwrap_or(0) < 2 {
        return Err(unsupported(format!(
            "needs closed connected surfaces of genus ≥ 2 (got {} component(s), {} boundary loop(s), genus {:?}); surfaces with boundary are not supported yet",
            ts.0, ts.1, ts.2
        )));
    }
    if !params.landmarks_src.is_empty() || !params.landmarks_tgt.is_empty() {
        return Err(unsupported("landmarks are not supported yet by the hyperbolic method (closed surfaces without landmarks only)".into()));
    }
    if params.loops_src.len() != params.loops_tgt.len() {
        return Err(RegisterError::Correspondence(format!(
            "{} source loops and {} target loops: paired loops must come in pairs",
            params.loops_src.len(),
            params.loops_tgt.len()
        )));
    }
    if !(params.tolerance > 0.0 && params.tolerance.is_finite()) {
        return Err(unsupported(format!("tolerance {} must be finite and positive", params.tolerance)));
    }
    log::info!("register: uniformizing both surfaces side by side ({} + {} vertices)", source.n_vertices(), target.n_vertices());
    // 1. uniformize. The two uniformizations are independent: run them side by side. The
    // source arm also does the work that needs only the source (the positions-only initial
    // correspondence, the source's charts and generator products, its hyperbolic faces and
    // weights, the symbolic analysis of the diffusion matrix, whose pattern is the source's
    // edge graph), the target arm the target's face areas: the target is usually the larger
    // mesh, so this fills the source arm's wait. Each arm computes exactly what the serial
    // order did, so the results are bit-identical with any number of threads.
    // the flows' Newton matrices near the solution by conjugate gradients on the last
    // factorization (36k pair: 3 numeric factorizations per flow instead of 5; the map, the
    // diffusion and every check read the metric at its tolerance, not below)
    let up = UniformizeParams { policy: params.policy, stale_factor_solves: true, ..UniformizeParams::default() };
    let uni = |m: &HalfEdgeMesh, pos: &[[f64; 3]], stage: &'static str| -> Result<Uniformization, RegisterError> {
        let l0 = EdgeLengths::from_positions(m, pos).map_err(|e| RegisterError::stage(stage, e))?;
        uniformize(m, &l0, &up).map_err(|e| RegisterError::stage(stage, e))
    };
    let ((src_side, ts_s, tsp_s), (tgt_side, tt_s)) = rayon::join(
        || {
            let t0 = Instant::now();
            let us = uni(&hs, source.positions(), "uniformize source");
            let t_u = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let side = us.and_then(|us| source_side(&hs, source.positions(), target.positions(), us));
            (side, t_u, t1.elapsed().as_secs_f64())
        },
        || {
            let t0 = Instant::now();
            let side = uni(&ht, target.positions(), "uniformize target").and_then(|ut| {
                let (_, tareas) = hyperbolic_faces(&ht, &ut.ricci.lengths).map_err(|d| unsupported(format!("target hyperbolic metric: {d}")))?;
                Ok((ut, tareas))
            });
            (side, t0.elapsed().as_secs_f64())
        },
    );
    report.time("uniformize_source", ts_s);
    report.time("uniformize_target", tt_s);
    report.time("source_preparation", tsp_s);
    let (src_side, (ut, tareas)) = (src_side?, tgt_side?);
    let SourceSide { uni: us, init, generator_products, angles, areas, kw, analysis, pattern } = src_side;
    let (Some(lt), Some(gt)) = (&ut.layout, &ut.group) else {
        return Err(unsupported("the target uniformization has no layout / deck group".into()));
    };
    let (Some(ls), Some(gs)) = (&us.layout, &us.group) else {
        return Err(unsupported("the source uniformization has no layout / deck group".into()));
    };
    // 2. correspondence
    log::info!("register: correspondence and target atlas");
    let t0 = Instant::now();
    let charts = Charts::new(lt, gt).map_err(|e| RegisterError::stage("target charts", e))?;
    let cover = TargetCover::new(&charts).map_err(|d| RegisterError::Correspondence(format!("target cover: {d}")))?;
    let tr = checked_transfer(&hs, &init.target_vertex, &cover, &mut report)?;
    // user-given paired loops: each source loop's transferred class must be conjugate to its
    // target loop's class in Γ_tgt (equal |trace|: a necessary condition)
    let mut loop_gap = 0.0f64;
    for (i, (ls_i, lt_i)) in params.loops_src.iter().zip(&params.loops_tgt).enumerate() {
        let steps = |mesh: &HalfEdgeMesh, lp: &[crate::VertexId], side: &str| -> Result<Vec<crate::HalfedgeId>, RegisterError> {
            if lp.len() < 3 {
                return Err(RegisterError::Correspondence(format!("{side} loop {i}: {} vertices is not a loop", lp.len())));
            }
            (0..lp.len())
                .map(|j| {
                    let (a, b) = (lp[j], lp[(j + 1) % lp.len()]);
                    if a.idx() >= mesh.n_vertices() || b.idx() >= mesh.n_vertices() {
                        return Err(RegisterError::Correspondence(format!("{side} loop {i}: vertex out of range")));
                    }
                    mesh.outgoing(a).find(|&h| mesh.head(h) == b).ok_or_else(|| {
                        RegisterError::Correspondence(format!("{side} loop {i}: vertices {} and {} are not joined by an edge", a.idx(), b.idx()))
                    })
                })
                .collect()
        };
        let hs_i = steps(&hs, &ls_i.vertices, "source")?;
        let ht_i = steps(&ht, &lt_i.vertices, "target")?;
        let rho_i = hs_i.iter().fold(Mobius::IDENTITY, |m, &h| m.compose(&halfedge_transfer(&hs, &tr, h)));
        let tgt_i = ht_i.iter().fold(Mobius::IDENTITY, |m, &h| m.compose(&cover.halfedge_holonomy(h)));
        let (a, b) = (rho_i.trace().abs(), tgt_i.trace().abs());
        let gap = (a - b).abs() / a.max(b).max(2.0);
        loop_gap = loop_gap.max(gap);
        if !(gap <= 1e-6) {
            return Err(RegisterError::Correspondence(format!(
                "paired loop {i}: the source loop's transferred class (|trace| {a:.9}) is not conjugate to the target loop's (|trace| {b:.9}); the initial correspondence does not carry it there"
            )));
        }
    }
    if !params.loops_src.is_empty() {
        report.measure(
            "paired_loop_trace_gap",
            loop_gap,
            "max relative |trace| difference between each source loop's transferred class and its paired target loop's class (refused above 1e-6)",
        );
    }
    report.measure(
        "initial_residual",
        init.residual,
        format!("RMS nearest-point residual after normalisation (RMS radius 1), sign choice {} of {:?}", init.choice, init.residuals),
    );
    report.measure("target_pairing_mismatch", cover.pairing_mismatch, "max |pos(a_f) − P(h) pos(a_g)| over the target's cut corners");
    // ρ on the source's tree–cotree generators, and the source relation
    let mut rho = Vec::new();
    let mut conv = 0.0f64;
    for (k, lp) in ls.generators.genus_loops.iter().enumerate() {
        let m = lp.iter().fold(Mobius::IDENTITY, |m, &h| m.compose(&halfedge_transfer(&hs, &tr, h)));
        if let (Some(g), Some(ms)) = (gs.generators.get(k), generator_products.get(k)) {
            conv = conv.max(matrix_distance(ms, &g.map));
        }
        rho.push(m);
    }
    report.measure(
        "source_generator_convention",
        conv,
        "max |Π H(h) along generator loop k − D_k| on the source (the product convention of the transfer reproduces the deck generators)",
    );
    // the product's rounding scales with the entries of its factors: the condition
    // Π_letters ‖ρ(g)‖_F (‖I‖_F = √2 per letter for the identity)
    let fro = |m: &Mobius| m.entries().iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let letters: Vec<Mobius> = gs
        .relation_word
        .iter()
        .map(|&l| {
            let k = l.unsigned_abs() as usize;
            let g = rho.get(k.wrapping_sub(1)).copied().unwrap_or(Mobius::IDENTITY);
            if l > 0 {
                g
            } else {
                g.inverse()
            }
        })
        .collect();
    // the rounding of the product is bounded by ε Σ_i ‖prefix_i‖‖suffix_i‖: its scale is
    // max_i ‖prefix_i‖·‖suffix_i‖ (normalised so that the identity word has condition 1)
    let mut condition = 1.0f64;
    for i in 0..=letters.len() {
        let pre = letters[..i].iter().fold(Mobius::IDENTITY, |a, b| a.compose(b));
        let suf = letters[i..].iter().fold(Mobius::IDENTITY, |a, b| a.compose(b));
        condition = condition.max(fro(&pre) * fro(&suf) / 2.0);
    }
    let relation_abs = word_holonomy_of(&rho, &gs.relation_word).map(|m| matrix_distance(&m, &Mobius::IDENTITY)).unwrap_or(f64::MAX);
    let relation = relation_abs / condition;
    report.measure(
        "registration_relation_condition",
        condition,
        "max over the split points of the relation word of ‖prefix‖_F‖suffix‖_F/2 (the scale of the product's rounding)",
    );
    report.push_check(
        Check::at_most("registration_relation", relation, 1e-9, format!("|ρ(relation word {:?}) − I| = {relation_abs:.3e} relative to the condition {condition:.3e}, with ρ(generator k) = Π K along its loop", gs.relation_word))
            .because("ρ must be a homomorphism of the surface groups; the group is discrete, so the product is the identity up to rounding (relative to the factors' size) or a non-trivial element O(1) away; the layout promises 1e-9"),
    );
    for (k, (m, g)) in rho.iter().zip(&gs.generators).enumerate() {
        let lt_k = crate::ricci::fuchsian::translation_length(m);
        report.measure(
            &format!("rho_translation_length_{k}"),
            lt_k,
            format!("translation length of ρ(generator {k}); the source generator's: {:.6}", g.translation_length),
        );
    }
    report.time("correspondence", t0.elapsed().as_secs_f64());
    // the Newton start: the nearest-point map above, or Alg. 6's glued hexagon map
    let (tr, hex_f0) = match params.initial {
        super::register::Initial::NearestPoint => (tr, None),
        initial => {
            let t0 = Instant::now();
            let defect = match initial {
                super::register::Initial::HexagonsPlanted(d) => Some(d),
                _ => None,
            };
            let input = super::initial_hexagons::HexagonStartInput { source: &hs, source_positions: source.positions(), source_uni: &us, target_positions: target.positions(), target_uni: &ut, cover: &cover, rho: &rho, policy: params.policy, defect };
            let h = super::initial_hexagons::hexagon_start(&input)?;
            report.push_stage(h.report);
            report.time("initial_hexagons", t0.elapsed().as_secs_f64());
            (h.transfer, Some(h.f0))
        }
    };
    report.note(format!("initial map: {}", params.initial.name()));
    // 3. weights (computed in the source arm) and the initial map
    let t0 = Instant::now();
    let mean_w = kw.iter().map(|x| x.abs()).sum::<f64>() / kw.len().max(1) as f64;
    let floor = 1e-3 * mean_w;
    let negative = kw.iter().filter(|&&x| x < 0.0).count();
    let small = kw.iter().filter(|&&x| x < floor).count();
    let min_w = kw.iter().copied().fold(f64::INFINITY, f64::min);
    report.measure("negative_weights", negative as f64, format!("source edges with a negative cot weight, kept as they are (Eq. 4.10; the Newton matrix is shifted if it does not factor); {small} below 1e-3 × the mean |weight| ({floor:.3e}); smallest weight {min_w:.3e}"));
    let edges = energy_edges(&hs, &tr, &kw);
    let f0: Vec<C64> = hex_f0.unwrap_or_else(|| init.target_vertex.iter().map(|&u| cover.rep_position(u)).collect());
    report.time("initial", t0.elapsed().as_secs_f64());
    // 4. diffusion
    log::info!("register: harmonic map diffusion (Alg. 8)");
    let t0 = Instant::now();
    let d = diffuse_prepared(&hs, &tr, &edges, f0, params.tolerance, params.max_sweeps, &[], Some(analysis), pattern)?;
    report.time("diffusion", t0.elapsed().as_secs_f64());
    d.push_timings(&mut report);
    report.iterations = d.sweeps;
    report.residuals = d.displacement.clone();
    diffusion_checks(&mut report, &d, params.tolerance);
    // 5. locate
    log::info!("register: locating the images, certificates");
    let t0 = Instant::now();
    let mut target_face = Vec::with_capacity(d.f.len());
    let mut bary = Vec::with_capacity(d.f.len());
    let mut crs = Vec::with_capacity(d.f.len());
    let max_steps = 4 * ht.n_faces() + 100;
    // per target vertex a face with its representative copy as a corner (chart identity)
    let mut rep_face = vec![usize::MAX; ht.n_vertices()];
    for (f, tri) in lt.sliced.triangles.iter().enumerate() {
        for &s in tri {
            let u = lt.sliced.to_original[s as usize].idx();
            if cover.rep[u] == s && rep_face[u] == usize::MAX {
                rep_face[u] = f;
            }
        }
    }
    let (mut reduced, mut fallbacks) = (0usize, 0usize);
    for (v, &p) in d.f.iter().enumerate() {
        let start = rep_face.get(init.target_vertex[v] as usize).copied().filter(|&f| f != usize::MAX);
        let ((face, chart), route) = locate_image(&charts, start, p, max_steps).map_err(|e| RegisterError::Stage {
            stage: "locate",
            source: Box::new(crate::Error::Register(unsupported(format!("source vertex {v}: {e}")))),
        })?;
        match route {
            LocateRoute::Walk => {}
            LocateRoute::Reduced => reduced += 1,
            LocateRoute::Chord => fallbacks += 1,
        }
        let z = chart.inverse().apply_c64(p);
        let corners = [charts.poincare(face, 0), charts.poincare(face, 1), charts.poincare(face, 2)];
        let kq = to_klein(z);
        let kc = corners.map(to_klein);
        target_face.push(face as u32);
        bary.push(barycentric(kc, kq));
        crs.push(cross_ratio_c64(z, corners[0], corners[1], corners[2]));
    }
    report.measure(
        "locate_reduced",
        reduced as f64,
        "images in a far copy of the domain, brought near it by side pairings before the visibility walk (the walk from their initial face did not end within 200 steps)",
    );
    report.measure(
        "locate_fallbacks",
        fallbacks as f64,
        "images located by the chord walk from the start face because neither visibility walk ended",
    );
    report.time("locate", t0.elapsed().as_secs_f64());
    // 6. evaluation (verify)
    let t0 = Instant::now();
    let ev = evaluate_map(&hs, &tr, &d.f, &kw, &areas, &angles, tareas.iter().sum(), false)?;
    push_evaluation(
        &mut report,
        &ev,
        params.tolerance,
        false,
        "at a Gauss–Newton fixed point |r_v|/Σk ≤ |δ_v| + max_w|δ_w| ≤ 2 × the last displacement (< tolerance); ×2 margin, floor 1e-11 for the f64 resolution of the disk coordinates",
    );
    report.push_check(verify::registration::landmark_check(&[], 0.0));
    // curvature-map difference between corresponding points (3D embeddings)
    let (ks, kt) = rayon::join(|| normalised_curvature(source), || normalised_curvature(target));
    let ttri = target.triangles();
    let mut dk: Vec<f64> = (0..hs.n_vertices())
        .map(|v| {
            let (t, b) = (ttri[target_face[v] as usize], bary[v]);
            let k_img = b[0] * kt[t[0] as usize] + b[1] * kt[t[1] as usize] + b[2] * kt[t[2] as usize];
            (ks[v] - k_img).abs()
        })
        .collect();
    dk.sort_by(f64::total_cmp);
    let mean_dk = dk.iter().sum::<f64>() / dk.len().max(1) as f64;
    report.measure(
        "curvature_difference_mean",
        mean_dk,
        "mean |K̂_src(v) − K̂_tgt(f(v))|, K̂ = angle defect / (incident area / 3) × total area / 4π (3D embeddings, barycentric interpolation on the target)",
    );
    report.measure("curvature_difference_p95", dk.get((dk.len().saturating_sub(1) * 95) / 100).copied().unwrap_or(0.0), "95 % quantile of the same");
    report.time("verify", t0.elapsed().as_secs_f64());
    report.time("total", t_all.elapsed().as_secs_f64());
    let mut ru = us.report.clone();
    ru.algorithm = format!("{} (source)", ru.algorithm);
    report.push_stage(ru);
    let mut rt = ut.report.clone();
    rt.algorithm = format!("{} (target)", rt.algorithm);
    report.push_stage(rt);
    let bijective = ev.bijective();
    let reg = Registration {
        map: SurfaceMap { target_face, barycentric: bary, cross_ratio: Some(crs) },
        method: Method::Hyperbolic,
        energy: d.energy,
        sweeps: d.sweeps,
        flipped_faces: ev.flipped_faces,
        flipped_area_ratio: ev.flipped_area_ratio,
        landmark_mismatch: 0.0,
        bijective,
        report: report.clone(),
    };
    report.gate(reg, params.policy).map_err(RegisterError::CheckFailed)
}

/// What the closed pipeline computes from the source alone, in the source arm of the
/// uniformizations' join ([`register_hyperbolic`]).
struct SourceSide {
    uni: Uniformization,
    init: super::correspondence::InitialCorrespondence,
    /// Per tree–cotree genus loop of the source, the product of its cover's half-edge
    /// holonomies (to compare with the source's deck generators).
    generator_products: Vec<Mobius>,
    angles: Vec<[f64; 3]>,
    areas: Vec<f64>,
    kw: Vec<f64>,
    /// The symbolic analysis of the diffusion's Newton matrix (pattern: the source's edges;
    /// of its complex-linear part, the preconditioner of the diffusion's solves).
    analysis: super::newton::NewtonAnalysis,
    /// That matrix's compressed pattern with its value positions (the diffusion fills its
    /// first matrix into it).
    pattern: Option<super::newton::NewtonPattern>,
}

fn source_side(hs: &HalfEdgeMesh, src_pos: &[[f64; 3]], tgt_pos: &[[f64; 3]], us: Uniformization) -> Result<SourceSide, RegisterError> {
    let unsupported = |d: String| RegisterError::Unsupported { method: "hyperbolic", detail: d };
    // the symbolic analysis is the job a thread done with the target's uniformization steals
    let (rest, analysis) = rayon::join(
        || -> Result<_, RegisterError> {
            let init = initial_correspondence(src_pos, tgt_pos).ok_or_else(|| unsupported("degenerate meshes (fewer than 4 vertices or zero extent)".into()))?;
            let (Some(ls), Some(gs)) = (&us.layout, &us.group) else {
                return Err(unsupported("the source uniformization has no layout / deck group".into()));
            };
            let src_charts = Charts::new(ls, gs).map_err(|e| RegisterError::stage("source charts", e))?;
            let src_cover = TargetCover::new(&src_charts).map_err(|d| RegisterError::Correspondence(format!("source cover: {d}")))?;
            let generator_products: Vec<Mobius> =
                ls.generators.genus_loops.iter().map(|lp| lp.iter().fold(Mobius::IDENTITY, |m, &h| m.compose(&src_cover.halfedge_holonomy(h)))).collect();
            let (angles, areas) = hyperbolic_faces(hs, &us.ricci.lengths).map_err(|d| unsupported(format!("source hyperbolic metric: {d}")))?;
            let kw = cot_weights(hs, &angles);
            Ok((init, generator_products, angles, areas, kw))
        },
        || newton_analysis_with_pattern(hs, &[]),
    );
    let (init, generator_products, angles, areas, kw) = rest?;
    let (analysis, pattern) = analysis?;
    Ok(SourceSide { uni: us, init, generator_products, angles, areas, kw, analysis, pattern })
}

/// The edge-by-edge transfer of the homotopy classes through the vertex correspondence `phi`
/// ([`transfer_edges`]), checked: every source face's product `K_01 K_12 K_20` must be the
/// identity within [`FACE_RELATION_TOLERANCE`] (else [`RegisterError::Correspondence`] naming
/// the face); the worst is measured in `report`.
pub(super) fn checked_transfer(hs: &HalfEdgeMesh, phi: &[u32], cover: &TargetCover, report: &mut Report) -> Result<TransferredEdges, RegisterError> {
    let tr = transfer_edges(hs, phi, cover, 20_000).map_err(RegisterError::Correspondence)?;
    let rel = face_relations(hs, &tr);
    let (mut worst, mut worst_f) = (0.0f64, 0usize);
    for (f, &r) in rel.iter().enumerate() {
        if !(r <= worst) {
            worst = r;
            worst_f = f;
        }
    }
    report.measure("correspondence_face_relation", worst, format!("max over source faces of |K_01 K_12 K_20 − I| (face {worst_f})"));
    if !(worst <= FACE_RELATION_TOLERANCE) {
        return Err(RegisterError::Correspondence(format!(
            "source face {worst_f}: the transferred edge classes do not close up (|K_01 K_12 K_20 − I| = {worst:.3e} > {FACE_RELATION_TOLERANCE:.0e}); the initial correspondence does not induce a homomorphism of the surface groups"
        )));
    }
    Ok(tr)
}

/// The §4.5 evaluation (`verify::registration::evaluate`) of the diffused map `f` of source
/// `hs` (edge classes `tr`, cot weights `kw` per edge, hyperbolic face areas and angles) onto a
/// target of hyperbolic area `target_area`; `with_boundary`: the source's boundary vertices are
/// marked (half-turn test instead of winding 1 there). Shared by the closed and the landmarked
/// pipelines.
#[allow(clippy::too_many_arguments)]
pub(super) fn evaluate_map(
    hs: &HalfEdgeMesh,
    tr: &TransferredEdges,
    f: &[C64],
    kw: &[f64],
    areas: &[f64],
    angles: &[[f64; 3]],
    target_area: f64,
    with_boundary: bool,
) -> Result<verify::registration::RegistrationEvaluation, RegisterError> {
    let lifts: Vec<[[[f64; 2]; 3]; 3]> = {
        use rayon::prelude::*;
        (0..hs.n_faces()).into_par_iter().map(|t| [0, 1, 2].map(|k| face_lift(hs, tr, f, t, k).map(|z| [z.re, z.im]))).collect()
    };
    let weights: Vec<[f64; 3]> = (0..hs.n_faces())
        .map(|face| {
            let e = hs.face_edges(FaceId(face as u32));
            // side opposite corner k is edge e[k+1]; each face carries half of the edge weight
            [0, 1, 2].map(|k| 0.5 * kw[e[(k + 1) % 3].idx()])
        })
        .collect();
    let boundary: Vec<bool> =
        if with_boundary { (0..hs.n_vertices()).map(|v| hs.is_boundary_vertex(crate::VertexId::from_idx(v))).collect() } else { Vec::new() };
    verify::registration::evaluate(&verify::registration::RegistrationInput {
        triangles: hs.triangles(),
        n_vertices: hs.n_vertices(),
        lifts: &lifts,
        weights: &weights,
        source_areas: areas,
        source_angles: angles,
        target_area,
        boundary: &boundary,
    })
    .map_err(|e| RegisterError::Unsupported { method: "hyperbolic", detail: format!("evaluation input: {e}") })
}

/// The §4.5 evaluation of a located map into `report` (shared by the closed and the
/// landmarked pipelines): the certificate's gating checks (exact flips, windings, with
/// `boundary` the boundary half-turns, degree, the mean-value residual at tolerance
/// `4·max(tolerance, 1e-11)` for the reason `mv_reason`) and the distortion measurements.
pub(super) fn push_evaluation(report: &mut Report, ev: &verify::registration::RegistrationEvaluation, tolerance: f64, boundary: bool, mv_reason: &str) {
    report.push_check(ev.flip_check());
    report.push_check(ev.winding_check());
    if boundary {
        report.push_check(ev.boundary_half_turn_check());
    }
    report.push_check(ev.degree_check());
    report.push_check(ev.mean_value_check(4.0 * tolerance.max(1e-11), mv_reason));
    let q = ev.log_area_quantiles();
    report.measure("log_area_ratio_p05", q[0], "5 % quantile of log(image area / source area), areas normalised to equal totals");
    report.measure("log_area_ratio_median", q[1], "median of log(image area / source area)");
    report.measure("log_area_ratio_p95", q[2], "95 % quantile of log(image area / source area)");
    report.note(format!("log area ratio histogram over [-1, 1] in 10 bins: {:?}", ev.log_area_histogram(10, 1.0)));
    report.measure("angle_distortion_mean", ev.angle_distortion_mean, "mean |image angle − source angle| (hyperbolic, radians)");
    report.measure("angle_distortion_max", ev.angle_distortion_max, "max |image angle − source angle| (hyperbolic, radians)");
    report.measure("flipped_area_ratio", ev.flipped_area_ratio, "source area of flipped faces / total source area");
    report.measure("degree_ratio", ev.degree_ratio, "signed image area / target area");
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point of a face moved into a far copy of the domain by a product of side pairings is
    /// located back in that face with the same position in its chart, by the reduced route
    /// (no start face given). The 144k-vertex `genus_surface(2, 168)` pair of the bench failed
    /// at one image before this route existed.
    #[test]
    fn far_copies_are_reduced_then_located() {
        let mesh = crate::mesh::generate::genus_surface(2, 8).unwrap();
        let he = HalfEdgeMesh::new(&mesh).unwrap();
        let l = EdgeLengths::from_positions(&he, mesh.positions()).unwrap();
        let u = uniformize(&he, &l, &UniformizeParams::default()).unwrap();
        let (lay, group) = (u.layout.as_ref().unwrap(), u.group.as_ref().unwrap());
        let charts = Charts::new(lay, group).unwrap();
        let f = charts.start_face() + 7;
        let c = [charts.poincare(f, 0), charts.poincare(f, 1), charts.poincare(f, 2)];
        let centroid = C64::new((c[0].re + c[1].re + c[2].re) / 3.0, (c[0].im + c[1].im + c[2].im) / 3.0);
        let far_map = [0usize, 1, 0, 2, 3, 2, 1, 0]
            .iter()
            .fold(Mobius::IDENTITY, |t, &i| group.pairings[i % group.pairings.len()].map.compose(&t));
        let far = far_map.apply_c64(centroid);
        assert!(far.abs() > 0.99, "the test point should be far out: |p| = {}", far.abs());
        let ((face, chart), route) = locate_image(&charts, None, far, 4 * he.n_faces() + 100).unwrap();
        assert_eq!(route, LocateRoute::Reduced);
        let z = chart.inverse().apply_c64(far);
        assert_eq!(face, f, "located in face {face}, expected {f}");
        // the far point is stored in f64 within δ = 1 − |p| of the unit circle: its position
        // carries a relative error ~ε/δ once carried back, so compare at 1e4·ε/δ
        let delta = 1.0 - far.abs();
        let tol = 1e4 * f64::EPSILON / delta;
        assert!((z - centroid).abs() < tol, "chart position {z} vs {centroid} (δ {delta:e}, tolerance {tol:e})");
    }
}
