//! The single-valued flattening of a two-boundary surface **with handles** (a colon with
//! topological noise) under a given metric: dissertation Alg. 9 with the boundary basis only
//! (the handles are not cut, §6.5.3), laid out on the complement of the handle regions.
//!
//! **Why it is single-valued there.** The boundary-basis form `η = λ(ω + i C h)` of
//! [`super::flatten::flatten_with_metric`] is closed. Each handle region of
//! [`super::handles::detect_handles`] is a surface of genus ≥ 1 with *one* boundary loop, so
//! `∮_{∂R} η = Σ_{f ∈ R} dη(f) = 0` (Stokes). The complement `M \ ∪R` is genus 0 with the two
//! boundaries of the surface plus one hole per region: its only non-zero period is the
//! cylinder's `Im ∮_{γ_0} η = 2π`. Slicing the complement along one path `P` from `γ_0` to
//! `γ_1` that avoids the regions (as `maps::slit` slices the cylinder) leaves a disk with
//! holes on which every loop has period 0, so `z = ∫ η` is path independent: the rectangle
//! `uv = (Im z, −Re z)` (Eq. 6.16–6.17 without exp), width `2π`, height `2π/C`
//! (`module = height/width = 1/C`), or with exp the annulus `w = exp(z)` (`slit` with two
//! boundaries is the annulus: there is no slit boundary). `Re z = λ f` is exact (the
//! Dirichlet solution); `Im z` is integrated breadth-first from a copy of `P`'s outer end.
//!
//! **Faces inside the handle regions** are placed per face: each region face gets its own
//! three output vertices, its own image (the edge vectors of `η`, `Re` from `λ f` at its
//! corners), translated so that one corner sits where that vertex was already laid out (the
//! complement first, then breadth-first into the region). Those images do not close up
//! around the handle (that is the curvature that marks it); they are reported apart
//! ([`HandleLayout::region_of_face`]) and their flips are a measurement, not a check.
//!
//! Checks (all from `verify` or exact counts): `layout_closure_outside_handles` (the
//! integrated `z` reproduces `η` on every complement edge), `cut_translation_error` (the two
//! copies of each path vertex differ by the period: `(w, 0)` in the rectangle),
//! `boundaries_on_lines` / `boundaries_on_circles`, `flips_outside_handles` (exact
//! orientation, `verify::flips`, 0). Measurements: the module, the number of handle regions,
//! the curvature per region, the flips inside the regions, `|μ|` outside them.
use super::flatten::{FlattenMethod, FlattenParams, Flattening};
use super::handles::{detect_handles, HandleParams, HandleRegion};
use super::HddError;
use crate::dec::operators::halfedge_form;
use crate::metric::EdgeLengths;
use crate::report::{Check, CheckPolicy, Report};
use crate::{EdgeId, FaceId, HalfEdgeMesh, VertexId};
use std::collections::VecDeque;
use std::f64::consts::PI;

/// The layout of a surface with handles ([`flatten_with_handles`]).
#[derive(Debug, Clone)]
pub struct HandleLayout {
    /// `Rectangle`, `Annulus` or `Slit` (= annulus with two boundaries).
    pub method: FlattenMethod,
    /// Genus of the input.
    pub genus: usize,
    /// `1/C = height/width` of the rectangle (`ln(1/r)/2π` of the annulus).
    pub module: f64,
    /// Width of the rectangle (the period `2π`).
    pub width: f64,
    /// Height of the rectangle `2π·module` (annulus: `r = exp(−height)`).
    pub height: f64,
    /// The handle regions the layout leaves out of the single-valued part.
    pub regions: Vec<HandleRegion>,
    /// Output triangles, one per input face (face `f` is input face `f`), indexing `uv`.
    pub triangles: Vec<[u32; 3]>,
    /// One point per output vertex (rectangle `(u, v)` or annulus `w`).
    pub uv: Vec<[f64; 2]>,
    /// The input vertex of each output vertex.
    pub to_original: Vec<u32>,
    /// Per face: the region it belongs to (`None`: laid out single-valued).
    pub region_of_face: Vec<Option<u32>>,
    /// The slice path, input vertices from the outer boundary to the inner one.
    pub cut_path: Vec<u32>,
    /// Largest `|z(b) − z(a) − η(ab)|` over the complement edges.
    pub closure_residual: f64,
    /// Complement faces whose image is clockwise or degenerate (exact; input face ids).
    pub flips_outside: Vec<u32>,
    /// Region faces whose own image is clockwise or degenerate (input face ids).
    pub flips_inside: Vec<u32>,
    /// The boundary-basis form and its module.
    pub flattening: Flattening,
}

const CLOSURE_REASON: &str = "on the complement of the handle regions, sliced from boundary to boundary, every loop \
     has period 0 (each region has one boundary loop and dη = 0 on its faces), so the integral is path independent: \
     only rounding and dη ≈ 1e-15 per face accumulate; 1e-8 (units: width 2π) flags a wrong cochain or a period \
     left in (a handle whose cycle has a non-zero period outside the regions)";

/// Flatten a genus > 0 surface with exactly two boundary loops with the metric `lengths`:
/// detect the handle regions ([`detect_handles`], positions for their centroids), then lay
/// out the boundary-basis form on their complement ([`layout_outside_regions`]). Every stage
/// runs lenient and the whole report gates once under `params.policy`.
pub fn flatten_with_handles(
    mesh: &HalfEdgeMesh,
    positions: &[[f64; 3]],
    lengths: &EdgeLengths,
    params: &FlattenParams,
    handle_params: &HandleParams,
) -> Result<(HandleLayout, Report), HddError> {
    let mut report = Report::new(&format!("flatten_{}_with_handles", params.method.name()));
    let hp = HandleParams { policy: CheckPolicy::Lenient, ..handle_params.clone() };
    let (det, dr) = report.timed("detect_handles", || detect_handles(mesh, positions, lengths, &hp))?;
    report.push_stage(dr);
    let lp = FlattenParams { policy: CheckPolicy::Lenient, ..params.clone() };
    let (lay, lr) = report.timed("layout", || layout_outside_regions(mesh, lengths, &det.flattening, &det.regions, &lp))?;
    report.push_stage(lr);
    report.measure("module", lay.module, "1/C = height/width of the rectangle (boundary basis, handles not cut)");
    report.measure("genus", lay.genus as f64, "input genus; the handles show as curvature inside their regions");
    report.lenient = params.policy == CheckPolicy::Lenient;
    let lay = report.gate(lay, params.policy).map_err(HddError::CheckFailed)?;
    Ok((lay, report))
}

/// The shortest (in edges) path from the outer boundary to the inner one through interior
/// vertices that touch no region face; `None` when the regions separate the boundaries.
fn slice_path(mesh: &HalfEdgeMesh, outer: usize, inner: usize, in_region_v: &[bool]) -> Option<Vec<u32>> {
    let nv = mesh.n_vertices();
    let mut loop_of = vec![usize::MAX; nv];
    for i in [outer, inner] {
        for v in mesh.boundary_loop_vertices(i) {
            loop_of[v.idx()] = i;
        }
    }
    let mut prev = vec![u32::MAX; nv];
    let mut seen = vec![false; nv];
    let mut q = VecDeque::new();
    for v in mesh.boundary_loop_vertices(outer) {
        if !in_region_v[v.idx()] && !seen[v.idx()] {
            seen[v.idx()] = true;
            q.push_back(v.0);
        }
    }
    while let Some(a) = q.pop_front() {
        for b in mesh.neighbors(VertexId(a)) {
            let bi = b.idx();
            if seen[bi] || in_region_v[bi] {
                continue;
            }
            if loop_of[bi] == inner {
                let mut path = vec![b.0, a];
                let mut x = a;
                while prev[x as usize] != u32::MAX {
                    x = prev[x as usize];
                    path.push(x);
                }
                path.reverse();
                return Some(path);
            }
            if mesh.is_boundary_vertex(b) {
                continue;
            }
            seen[bi] = true;
            prev[bi] = a;
            q.push_back(b.0);
        }
    }
    None
}

fn edge_between(mesh: &HalfEdgeMesh, a: u32, b: u32) -> Option<EdgeId> {
    mesh.outgoing(VertexId(a)).find(|&h| mesh.head(h).0 == b).map(|h| mesh.edge(h))
}

/// Lay out the closed form of `flat` (a boundary-basis flattening of a surface with two
/// boundary loops) on the complement of `regions` (module docs): slice along a path between
/// the boundaries avoiding the regions, integrate, place the region faces per face. With an
/// empty `regions` on a surface with handles the layout runs across the handles: where the
/// handle periods of `η` vanish (those of `h` are the intersection numbers of its dual path
/// with the handle cycles) it is single-valued but folds at the zeros of `η`
/// (`flips_outside_handles` fails); a period left in fails `layout_closure_outside_handles`.
/// Gates under `params.policy`.
pub fn layout_outside_regions(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    flat: &Flattening,
    regions: &[HandleRegion],
    params: &FlattenParams,
) -> Result<(HandleLayout, Report), HddError> {
    let mut report = Report::new(&format!("layout_{}_outside_handles", params.method.name()));
    let nv = mesh.n_vertices();
    let nf = mesh.n_faces();
    if mesh.boundary_loops().len() != 2 || flat.form_im.len() != mesh.n_edges() || flat.height.len() != nv {
        return Err(HddError::InvalidParameter(format!(
            "layout_outside_regions needs the boundary-basis form of this mesh with 2 boundary loops ({} loops, {} form values for {} edges)",
            mesh.boundary_loops().len(),
            flat.form_im.len(),
            mesh.n_edges()
        )));
    }
    let module = flat.module.ok_or_else(|| HddError::InvalidParameter("the flattening has no module".into()))?;
    let outer = flat.outer;
    let inner = 1 - outer;
    let t0 = std::time::Instant::now();
    let mut region_of_face: Vec<Option<u32>> = vec![None; nf];
    for (ri, r) in regions.iter().enumerate() {
        for &f in &r.faces {
            match region_of_face.get_mut(f as usize) {
                Some(x) => *x = Some(ri as u32),
                None => return Err(HddError::InvalidParameter(format!("region {ri}: face {f} out of range ({nf} faces)"))),
            }
        }
    }
    let mut in_region_v = vec![false; nv];
    let mut cut: Vec<EdgeId> = Vec::new();
    for f in (0..nf).filter(|&f| region_of_face[f].is_some()) {
        for k in 0..3 {
            let h = mesh.face_halfedge(FaceId::from_idx(f), k);
            in_region_v[mesh.tail(h).idx()] = true;
            cut.push(mesh.edge(h));
        }
    }
    let path = slice_path(mesh, outer, inner, &in_region_v).ok_or_else(|| HddError::WrongTopology {
        expected: "handle regions that leave a path between the two boundaries".into(),
        found: format!("{} regions separating the boundaries", regions.len()),
    })?;
    for w in path.windows(2) {
        cut.push(edge_between(mesh, w[0], w[1]).ok_or_else(|| HddError::InvalidParameter(format!("{}-{} is not an edge", w[0], w[1])))?);
    }
    let sliced = crate::topology::cut::slice(mesh, &cut).map_err(|e| HddError::InvalidParameter(format!("slicing: {e}")))?;
    report.time("slice", t0.elapsed().as_secs_f64());
    let t0 = std::time::Instant::now();
    let ns = sliced.to_original.len();
    let im = &flat.form_im;
    // z = x + i y: x = λ f exact per vertex, y integrated on the complement
    let x_of = |s: usize| flat.height[sliced.to_original[s].idx()];
    let mut adj: Vec<Vec<(u32, f64)>> = vec![Vec::new(); ns];
    for f in (0..nf).filter(|&f| region_of_face[f].is_none()) {
        let t = sliced.triangles[f];
        for k in 0..3 {
            let val = halfedge_form(mesh, im, mesh.face_halfedge(FaceId::from_idx(f), k));
            let (a, b) = (t[k], t[(k + 1) % 3]);
            adj[a as usize].push((b, val));
            adj[b as usize].push((a, -val));
        }
    }
    let start = path[0];
    let root = (0..ns).find(|&s| sliced.to_original[s].0 == start && !adj[s].is_empty()).ok_or_else(|| {
        HddError::InvalidParameter(format!("slice path start {start} has no copy in the complement"))
    })?;
    let mut y = vec![f64::NAN; ns];
    y[root] = 0.0;
    let mut q = VecDeque::from([root as u32]);
    while let Some(a) = q.pop_front() {
        for &(b, val) in &adj[a as usize] {
            if y[b as usize].is_nan() {
                y[b as usize] = y[a as usize] + val;
                q.push_back(b);
            }
        }
    }
    let unreached = (0..ns).filter(|&s| !adj[s].is_empty() && y[s].is_nan()).count();
    if unreached > 0 {
        return Err(HddError::WrongTopology {
            expected: "a connected complement of the handle regions".into(),
            found: format!("{unreached} complement vertices not connected to the outer boundary"),
        });
    }
    // shift so that the path's outer end sits at u = 0 and u = w
    let copies: Vec<usize> = (0..ns).filter(|&s| sliced.to_original[s].0 == start && !adj[s].is_empty()).collect();
    let ymin = copies.iter().map(|&s| y[s]).fold(f64::INFINITY, f64::min);
    for v in y.iter_mut().filter(|v| !v.is_nan()) {
        *v -= ymin;
    }
    let mut closure = 0.0f64;
    for (a, nb) in adj.iter().enumerate() {
        for &(b, val) in nb {
            closure = closure.max((y[b as usize] - y[a] - val).abs());
        }
    }
    // region faces: per face, anchored at a corner already laid out
    let mut anchor: Vec<f64> = vec![f64::NAN; nv];
    for s in 0..ns {
        let o = sliced.to_original[s].idx();
        if !y[s].is_nan() && anchor[o].is_nan() {
            anchor[o] = y[s];
        }
    }
    let mut pending: Vec<usize> = (0..nf).filter(|&f| region_of_face[f].is_some()).collect();
    while !pending.is_empty() {
        let mut rest = Vec::new();
        for &f in &pending {
            let t = sliced.triangles[f];
            let o = mesh.triangles()[f];
            match (0..3).find(|&k| !anchor[o[k] as usize].is_nan()) {
                Some(k) => {
                    let mut yy = anchor[o[k] as usize];
                    for j in 0..3 {
                        let c = (k + j) % 3;
                        y[t[c] as usize] = yy;
                        if anchor[o[c] as usize].is_nan() {
                            anchor[o[c] as usize] = yy;
                        }
                        yy += halfedge_form(mesh, im, mesh.face_halfedge(FaceId::from_idx(f), c));
                    }
                }
                None => rest.push(f),
            }
        }
        if rest.len() == pending.len() {
            return Err(HddError::InvalidParameter(format!("{} region faces are not connected to the layout", rest.len())));
        }
        pending = rest;
    }
    report.time("integrate", t0.elapsed().as_secs_f64());
    let width = 2.0 * PI;
    let height = width * module;
    let uv: Vec<[f64; 2]> = (0..ns)
        .map(|s| {
            let (xx, yy) = (x_of(s), y[s]);
            match params.method {
                FlattenMethod::Rectangle => [yy, -xx],
                _ => [xx.exp() * yy.cos(), xx.exp() * yy.sin()],
            }
        })
        .collect();
    let t_checks = std::time::Instant::now();
    report.push_check(
        Check::at_most(
            "layout_closure_outside_handles",
            closure,
            1e-8,
            format!(
                "max |z(b) − z(a) − η(ab)| over the edges of the {} faces outside {} handle regions",
                region_of_face.iter().filter(|r| r.is_none()).count(),
                regions.len()
            ),
        )
        .because(CLOSURE_REASON),
    );
    // the two copies of each path vertex (interior of the path and its ends)
    let mut trans = 0.0f64;
    for &p in &path {
        let ys: Vec<f64> = (0..ns).filter(|&s| sliced.to_original[s].0 == p && !adj[s].is_empty()).map(|s| y[s]).collect();
        let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let err = if ys.len() == 2 { ((hi - lo) - width).abs() } else { f64::INFINITY };
        trans = trans.max(err);
    }
    report.push_check(
        Check::at_most(
            "cut_translation_error",
            trans,
            1e-8,
            format!("the two copies of each of the {} slice-path vertices differ by the period w = 2π in u", path.len()),
        )
        .because("the sides of the sliced complement are glued by the cylinder period Im ∮ η = 2π (Eq. 6.16): same accumulation as the closure"),
    );
    let mut line = 0.0f64;
    for i in [outer, inner] {
        let want = if i == outer { 0.0 } else { height };
        for v in mesh.boundary_loop_vertices(i) {
            for s in (0..ns).filter(|&s| sliced.to_original[s] == v && !adj[s].is_empty()) {
                let err = match params.method {
                    FlattenMethod::Rectangle => (uv[s][1] - want).abs(),
                    _ => ((uv[s][0].powi(2) + uv[s][1].powi(2)).sqrt() - (-want).exp()).abs(),
                };
                line = line.max(err);
            }
        }
    }
    let (lname, ldetail) = match params.method {
        FlattenMethod::Rectangle => ("boundaries_on_lines", format!("outer boundary on v = 0, inner on v = h = {height:.9}")),
        _ => ("boundaries_on_circles", format!("outer boundary on |w| = 1, inner on |w| = r = {:.9}", (-height).exp())),
    };
    report.push_check(
        Check::at_most(lname, line, 1e-9 * height.max(1.0), ldetail)
            .because("Re z = λ f with f the Dirichlet solution, exactly 0 and 1 on the two boundaries: only rounding"),
    );
    let comp: Vec<usize> = (0..nf).filter(|&f| region_of_face[f].is_none()).collect();
    let reg: Vec<usize> = (0..nf).filter(|&f| region_of_face[f].is_some()).collect();
    let tri_of = |fs: &[usize]| -> Vec<[u32; 3]> { fs.iter().map(|&f| sliced.triangles[f]).collect() };
    let ct = tri_of(&comp);
    let fr = verify::flips::flip_report(&ct, &uv, verify::flips::ExpectedOrientation::CounterClockwise);
    let bad = |fr: &verify::flips::FlipReport, ids: &[usize]| -> Vec<u32> {
        let mut v: Vec<u32> =
            fr.flipped_faces.iter().chain(&fr.zero_area_faces).chain(&fr.invalid_faces).map(|&i| ids[i] as u32).collect();
        v.sort_unstable();
        v
    };
    let flips_outside = bad(&fr, &comp);
    let mut c = fr.check();
    c.name = "flips_outside_handles".into();
    c.detail = format!("faces outside the handle regions: {}", c.detail);
    report.push_check(c.because(
        "the boundary-basis form is holomorphic away from the handles (its zeros are inside the regions): a flipped face \
         outside them is a wrong form, a wrong slice or a region that missed a handle; exact orientation (verify::flips)",
    ));
    let rfr = verify::flips::flip_report(&tri_of(&reg), &uv, verify::flips::ExpectedOrientation::CounterClockwise);
    let flips_inside = bad(&rfr, &reg);
    report.measure("flips_inside_handles", flips_inside.len() as f64, "region faces whose own image is clockwise or degenerate");
    report.measure("handle_regions", regions.len() as f64, "regions left out of the single-valued layout");
    report.measure("faces_outside_handles", comp.len() as f64, "faces laid out single-valued");
    report.measure("faces_inside_handles", reg.len() as f64, "faces placed per face");
    report.measure("closure_residual", closure, "max edge residual of the integrated layout outside the regions");
    report.measure("module", module, "1/C = height/width");
    for (i, r) in regions.iter().enumerate() {
        report.measure(&format!("handle_{i}_curvature"), r.curvature, "total curvature of the region's singular vertices (−4π per handle)");
    }
    let fl = crate::maps::periods::face_lengths(mesh, lengths);
    let cfl: Vec<[f64; 3]> = comp.iter().map(|&f| fl[f]).collect();
    let b = verify::cauchy_riemann::beltrami_lengths(&ct, &cfl, &uv);
    report.measure("beltrami_max_abs_mu_outside_handles", b.max_abs_mu, "max |mu| of the faces outside the regions");
    report.measure("beltrami_area_weighted_abs_mu_outside_handles", b.area_weighted_mean_abs_mu, "source-area-weighted mean |mu| outside the regions");
    report.time("checks", t_checks.elapsed().as_secs_f64());
    report.note(format!(
        "genus {}: {} handle regions ({} faces) placed per face; the complement sliced along a {}-vertex path from boundary {outer} to {inner}",
        flat.genus,
        regions.len(),
        reg.len(),
        path.len()
    ));
    report.lenient = params.policy == CheckPolicy::Lenient;
    let lay = HandleLayout {
        method: params.method,
        genus: flat.genus,
        module,
        width,
        height,
        regions: regions.to_vec(),
        triangles: sliced.triangles.clone(),
        uv,
        to_original: sliced.to_original.iter().map(|v| v.0).collect(),
        region_of_face,
        cut_path: path,
        closure_residual: closure,
        flips_outside,
        flips_inside,
        flattening: flat.clone(),
    };
    let lay = report.gate(lay, params.policy).map_err(HddError::CheckFailed)?;
    Ok((lay, report))
}

/// The faces of `lay` outside the handle regions as a mesh of their own (vertices renumbered,
/// the metric carried over edge by edge), with their layout points: what
/// [`crate::maps::harmonic::planar_quality`] measures for a written layout. Returns
/// `(mesh, lengths, uv, face ids of the input)`.
pub fn complement_mesh(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    lay: &HandleLayout,
) -> Result<(HalfEdgeMesh, EdgeLengths, Vec<[f64; 2]>, Vec<u32>), HddError> {
    let mut new_id = vec![u32::MAX; lay.uv.len()];
    let mut uv = Vec::new();
    let mut orig = Vec::new();
    let mut tris = Vec::new();
    let mut faces = Vec::new();
    for (f, t) in lay.triangles.iter().enumerate() {
        if lay.region_of_face[f].is_some() {
            continue;
        }
        let mut nt = [0u32; 3];
        for k in 0..3 {
            let s = t[k] as usize;
            if new_id[s] == u32::MAX {
                new_id[s] = uv.len() as u32;
                uv.push(lay.uv[s]);
                orig.push(lay.to_original[s]);
            }
            nt[k] = new_id[s];
        }
        tris.push(nt);
        faces.push(f as u32);
    }
    let sub = HalfEdgeMesh::from_triangles(uv.len(), &tris)?;
    let mut l = Vec::with_capacity(sub.n_edges());
    for e in 0..sub.n_edges() {
        let [a, b] = sub.edge_vertices(EdgeId::from_idx(e));
        let (a, b) = (orig[a.idx()], orig[b.idx()]);
        let oe = edge_between(mesh, a, b).ok_or_else(|| HddError::InvalidParameter(format!("{a}-{b} is not an edge of the input")))?;
        l.push(lengths.get(oe));
    }
    let sl = EdgeLengths::new_unchecked(&sub, l)?;
    Ok((sub, sl, uv, faces))
}
