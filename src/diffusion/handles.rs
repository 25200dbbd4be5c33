//! Handle detection and removal (dissertation §6.5.3): the flattened result of a surface
//! with handles, flattened with the boundary basis only ([`super::flatten`]), has curvature
//! exactly at the handles; the curved vertices, grouped into connected regions, locate the
//! handles; deleting each region and filling its hole with a disk leaves a cylinder.
//!
//! **Curvature of the flattened result.** The flattening is a closed 1-form `η` per edge;
//! around an interior vertex `v` the planar images of its faces are the triangles
//! `(0, η(h_k), η(h_{k+1}))` spanned by consecutive outgoing half-edges. Their signed angles at
//! `v` add up to `2π·w_v`, `w_v` the winding number of the polygon `η(h_0), η(h_1), …` around
//! the origin, an integer decided **exactly** by crossing counting with `exact::orient2d`
//! (no tolerance): the curvature is `K_v = 2π(1 − w_v)`. A vertex is *singular* when
//! `w_v ≠ 1` or when the winding is undecidable (a zero vector, the origin on a polygon
//! side): a zero of the form. On a genus-0 cylinder the holomorphic form has none; each
//! handle carries total curvature `−4π` (Gauss–Bonnet: `Σ K = 2π(χ + F₋)`, `F₋` the flipped
//! planar faces — a check).
//!
//! **Regions.** Singular vertices within `link_rings` edge rings of each other form one
//! cluster; each cluster's region (its incident faces) grows ring by ring until, as a
//! surface of its own, it has one boundary loop and genus ≥ 1 (it contains a handle) —
//! at most `max_rings` rings, never reaching the mesh boundary. Overlapping regions are
//! merged. A cluster that never contains a handle is curvature noise (a false positive:
//! the `unresolved_clusters` check fails).
//!
//! **Removal.** The faces of each region are deleted and the hole (one loop) is filled with
//! a fan around a new vertex at the loop's centroid: genus drops by the region's genus.
use super::flatten::{flatten_with_metric, FlattenMethod, FlattenParams, Flattening};
use super::HddError;
use crate::dec::operators::halfedge_form;
use crate::exact::{det2_sign, orient::orient2d, Sign};
use crate::mesh::Mesh;
use crate::metric::EdgeLengths;
use crate::report::{Check, CheckPolicy, Report};
use crate::{FaceId, HalfEdgeMesh, VertexId};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::f64::consts::PI;

/// The curvature of the planar images of a closed 1-form `η = (re, im)`.
#[derive(Debug, Clone)]
pub struct FormCurvature {
    /// Exact winding number `w_v` per interior vertex (`None`: boundary vertex or undecidable).
    pub winding: Vec<Option<i64>>,
    /// Sum of the signed planar angles at each vertex (floating point; `2π w_v` inside).
    pub angle_sum: Vec<f64>,
    /// Curvature per vertex: `2π(1 − w_v)` inside (exact integer times 2π), `π − θ_v` on the
    /// boundary (floating point).
    pub curvature: Vec<f64>,
    /// Singular interior vertices (`w_v ≠ 1` or undecidable), ascending.
    pub singular: Vec<u32>,
    /// Interior vertices whose winding is undecidable (zero edge vector, origin on a side).
    pub undecided: Vec<u32>,
    /// Faces whose planar image is clockwise or degenerate (exact sign).
    pub flipped_faces: Vec<u32>,
}

fn edge_vec(mesh: &HalfEdgeMesh, re: &[f64], im: &[f64], h: crate::HalfedgeId) -> [f64; 2] {
    [halfedge_form(mesh, re, h), halfedge_form(mesh, im, h)]
}

fn signed_angle(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] * b[1] - a[1] * b[0]).atan2(a[0] * b[0] + a[1] * b[1])
}

/// Exact winding number of the closed polygon `pts` around the origin; `None` when the origin
/// lies on the polygon.
pub fn winding_number(pts: &[[f64; 2]]) -> Option<i64> {
    let o = [0.0, 0.0];
    let mut w = 0i64;
    let n = pts.len();
    for k in 0..n {
        let p = pts[k];
        let q = pts[(k + 1) % n];
        if p == o {
            return None;
        }
        let s = orient2d(p, q, o);
        if s == Sign::Zero {
            // the origin is on the line through p, q: on the segment iff between them
            let between = (p[0].min(q[0]) <= 0.0 && 0.0 <= p[0].max(q[0])) && (p[1].min(q[1]) <= 0.0 && 0.0 <= p[1].max(q[1]));
            if between {
                return None;
            }
            continue;
        }
        if p[1] <= 0.0 && q[1] > 0.0 && s == Sign::Positive {
            w += 1;
        } else if q[1] <= 0.0 && p[1] > 0.0 && s == Sign::Negative {
            w -= 1;
        }
    }
    Some(w)
}

/// The curvature of the flattened faces of the closed form `(re, im)` (see the module docs).
pub fn form_curvature(mesh: &HalfEdgeMesh, re: &[f64], im: &[f64]) -> FormCurvature {
    let nv = mesh.n_vertices();
    let mut winding = vec![None; nv];
    let mut angle_sum = vec![0.0; nv];
    let mut curvature = vec![0.0; nv];
    let mut singular = Vec::new();
    let mut undecided = Vec::new();
    for v in 0..nv {
        let vid = VertexId::from_idx(v);
        let hs: Vec<_> = mesh.outgoing(vid).collect();
        let mut sum = 0.0;
        for &h in &hs {
            if mesh.face(h).is_some() {
                let prev = mesh.prev(h);
                let a = edge_vec(mesh, re, im, h);
                let b = edge_vec(mesh, re, im, prev);
                sum += signed_angle(a, [-b[0], -b[1]]);
            }
        }
        angle_sum[v] = sum;
        if mesh.is_boundary_vertex(vid) {
            curvature[v] = PI - sum;
            continue;
        }
        let pts: Vec<[f64; 2]> = hs.iter().map(|&h| edge_vec(mesh, re, im, h)).collect();
        let w = winding_number(&pts);
        winding[v] = w;
        match w {
            Some(w) => {
                curvature[v] = 2.0 * PI * (1 - w) as f64;
                if w != 1 {
                    singular.push(v as u32);
                }
            }
            None => {
                curvature[v] = 2.0 * PI - sum;
                singular.push(v as u32);
                undecided.push(v as u32);
            }
        }
    }
    let mut flipped_faces = Vec::new();
    for f in 0..mesh.n_faces() {
        let h0 = mesh.face_halfedge(FaceId::from_idx(f), 0);
        let a = edge_vec(mesh, re, im, h0);
        let b = edge_vec(mesh, re, im, mesh.next(h0));
        if det2_sign(a[0], b[1], a[1], b[0]) != Sign::Positive {
            flipped_faces.push(f as u32);
        }
    }
    FormCurvature { winding, angle_sum, curvature, singular, undecided, flipped_faces }
}

/// One detected handle region.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HandleRegion {
    /// Vertices of the region's faces, ascending.
    pub vertices: Vec<u32>,
    /// Faces of the region, ascending.
    pub faces: Vec<u32>,
    /// Centroid of the region's vertices (3D positions).
    pub centroid: [f64; 3],
    /// Number of faces.
    pub size: usize,
    /// The singular vertices (curvature) inside.
    pub singular_vertices: Vec<u32>,
    /// Total curvature of the singular vertices (`−4π` per handle without flips).
    pub curvature: f64,
    /// Genus of the region as a surface of its own (the handles it contains).
    pub genus: usize,
    /// Edge rings grown around the singular vertices.
    pub rings: usize,
}

/// Parameters of [`detect_handles`].
#[derive(Debug, Clone, PartialEq)]
pub struct HandleParams {
    /// Singular vertices at most this many edge rings apart are one cluster.
    pub link_rings: usize,
    /// Largest number of face rings a region may grow to contain a handle.
    pub max_rings: usize,
    /// Verdict policy.
    pub policy: CheckPolicy,
}

impl Default for HandleParams {
    fn default() -> Self {
        HandleParams { link_rings: 3, max_rings: 16, policy: CheckPolicy::Gate }
    }
}

/// The result of [`detect_handles`].
#[derive(Debug, Clone)]
pub struct HandleDetection {
    /// Genus of the input.
    pub genus: usize,
    /// One region per handle (ordered by smallest vertex id).
    pub regions: Vec<HandleRegion>,
    /// Clusters of singular vertices that did not grow into a handle within `max_rings`.
    pub unresolved: Vec<Vec<u32>>,
    /// The curvature of the flattened result.
    pub curvature: FormCurvature,
    /// The flattening the curvature comes from.
    pub flattening: Flattening,
}

struct Dsu(Vec<usize>);
impl Dsu {
    fn find(&mut self, x: usize) -> usize {
        let mut r = x;
        while self.0[r] != r {
            r = self.0[r];
        }
        let mut y = x;
        while self.0[y] != r {
            let n = self.0[y];
            self.0[y] = r;
            y = n;
        }
        r
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.0[ra.max(rb)] = ra.min(rb);
        }
    }
}

/// Topology of a set of faces as a surface of its own: `(genus, boundary loops)`; `None`
/// when the faces do not form a manifold (a pinched vertex) or a connected one.
fn region_topology(mesh: &HalfEdgeMesh, faces: &BTreeSet<u32>) -> Option<(usize, usize)> {
    let mut idx: BTreeMap<u32, u32> = BTreeMap::new();
    let mut tris = Vec::with_capacity(faces.len());
    for &f in faces {
        let t = mesh.triangles()[f as usize];
        let mut nt = [0u32; 3];
        for k in 0..3 {
            let n = idx.len() as u32;
            nt[k] = *idx.entry(t[k]).or_insert(n);
        }
        tris.push(nt);
    }
    let sub = HalfEdgeMesh::from_triangles(idx.len(), &tris).ok()?;
    if sub.n_components() != 1 {
        return None;
    }
    Some((sub.genus()?, sub.boundary_loops().len()))
}

fn faces_of_vertices(mesh: &HalfEdgeMesh, vs: &BTreeSet<u32>) -> BTreeSet<u32> {
    let mut out = BTreeSet::new();
    for &v in vs {
        for h in mesh.outgoing(VertexId(v)) {
            if let Some(f) = mesh.face(h) {
                out.insert(f.0);
            }
        }
    }
    out
}

/// Grow a region from `seeds` until it contains a handle (genus ≥ 1, one boundary loop);
/// `None` if it reaches the mesh boundary or `max_rings`.
fn grow_region(mesh: &HalfEdgeMesh, seeds: &BTreeSet<u32>, max_rings: usize) -> Option<(BTreeSet<u32>, usize, usize)> {
    let mut vs = seeds.clone();
    for ring in 0..=max_rings {
        if vs.iter().any(|&v| mesh.is_boundary_vertex(VertexId(v))) {
            return None;
        }
        let faces = faces_of_vertices(mesh, &vs);
        if let Some((g, b)) = region_topology(mesh, &faces) {
            if g >= 1 && b == 1 {
                return Some((faces, g, ring));
            }
        }
        // next ring: every vertex of the current faces
        let mut next = vs.clone();
        for &f in &faces {
            next.extend(mesh.triangles()[f as usize]);
        }
        vs = next;
    }
    None
}

/// Detect the handles of `mesh` (two boundary loops, any genus): flatten with `lengths`
/// through the boundary basis ([`flatten_with_metric`], rectangle), compute the exact
/// curvature of the flattened faces ([`form_curvature`]) and grow one region per cluster of
/// singular vertices (module docs). `positions` give the reported centroids.
///
/// Checks: `gauss_bonnet_flattened` (`|Σ K − 2π(χ + F₋)|`, tolerance `1e-6·V`: exact
/// integers inside, rounding of the boundary angle sums), `winding_vs_angle_sum` (interior
/// vertices whose float angle sum is not `2π w_v` within 1e-6: 0), `unresolved_clusters` (0:
/// every curved place holds a handle), `regions_genus_total` (`Σ genus(region) = genus`:
/// every handle found). The flattening's own report is a stage.
pub fn detect_handles(
    mesh: &HalfEdgeMesh,
    positions: &[[f64; 3]],
    lengths: &EdgeLengths,
    params: &HandleParams,
) -> Result<(HandleDetection, Report), HddError> {
    if positions.len() != mesh.n_vertices() {
        return Err(HddError::InvalidParameter(format!(
            "{} positions for {} vertices",
            positions.len(),
            mesh.n_vertices()
        )));
    }
    let mut report = Report::new("detect_handles");
    // lenient inside: the flattening's checks gate as a stage of this report
    let fp = FlattenParams { method: FlattenMethod::Rectangle, policy: CheckPolicy::Lenient, ..Default::default() };
    let (flat, fr) = report.timed("flatten", || flatten_with_metric(mesh, lengths, &fp))?;
    report.push_stage(fr);
    let curv = report.timed("curvature", || form_curvature(mesh, &flat.form_re, &flat.form_im));
    let genus = flat.genus;
    // Gauss–Bonnet of the flattened faces
    let chi = mesh.euler_characteristic();
    let fneg = curv.flipped_faces.len() as f64;
    let total: f64 = curv.curvature.iter().sum();
    let gb = (total - 2.0 * PI * (chi as f64 + fneg)).abs();
    report.push_check(
        Check::at_most(
            "gauss_bonnet_flattened",
            gb,
            1e-6 * mesh.n_vertices() as f64,
            format!("Σ K = {total:.9}, 2π(χ + F₋) with χ = {chi}, F₋ = {fneg}"),
        )
        .because(
            "signed planar angles of a face sum to ±π, so Σ K = 2πχ + 2πF₋ identically; interior K are exact \
             integers × 2π, boundary angle sums carry rounding (1e-15 each): 1e-6 per vertex flags a wrong winding",
        ),
    );
    let mismatch = (0..mesh.n_vertices())
        .filter(|&v| curv.winding[v].is_some_and(|w| (curv.angle_sum[v] - 2.0 * PI * w as f64).abs() > 1e-6))
        .count();
    report.push_check(
        Check::at_most(
            "winding_vs_angle_sum",
            mismatch as f64,
            0.0,
            format!("{mismatch} interior vertices whose floating angle sum is not 2π × their exact winding"),
        )
        .because("the exact crossing count and the floating angle sum measure the same integer; any mismatch is a bug"),
    );
    // clusters of singular vertices
    let sing = &curv.singular;
    let pos_of: BTreeMap<u32, usize> = sing.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let mut dsu = Dsu((0..sing.len()).collect());
    for (i, &s) in sing.iter().enumerate() {
        let mut dist: BTreeMap<u32, usize> = BTreeMap::new();
        dist.insert(s, 0);
        let mut q = VecDeque::from([s]);
        while let Some(v) = q.pop_front() {
            let d = dist[&v];
            if let Some(&j) = pos_of.get(&v) {
                dsu.union(i, j);
            }
            if d == params.link_rings {
                continue;
            }
            for u in mesh.neighbors(VertexId(v)) {
                if let std::collections::btree_map::Entry::Vacant(e) = dist.entry(u.0) {
                    e.insert(d + 1);
                    q.push_back(u.0);
                }
            }
        }
    }
    let mut clusters: BTreeMap<usize, BTreeSet<u32>> = BTreeMap::new();
    for (i, &s) in sing.iter().enumerate() {
        let r = dsu.find(i);
        clusters.entry(r).or_default().insert(s);
    }
    let mut work: Vec<BTreeSet<u32>> = clusters.into_values().collect();
    // grow, merging overlapping regions until stable
    let (regions, unresolved) = report.timed("regions", || loop {
        let mut grown: Vec<(BTreeSet<u32>, Option<(BTreeSet<u32>, usize, usize)>)> =
            work.iter().map(|c| (c.clone(), grow_region(mesh, c, params.max_rings))).collect();
        let mut owner: BTreeMap<u32, usize> = BTreeMap::new();
        let mut merge: Option<(usize, usize)> = None;
        'o: for (i, (_, g)) in grown.iter().enumerate() {
            if let Some((faces, _, _)) = g {
                for &f in faces {
                    if let Some(&j) = owner.get(&f) {
                        merge = Some((j, i));
                        break 'o;
                    }
                    owner.insert(f, i);
                }
            }
        }
        match merge {
            Some((a, b)) => {
                let cb = grown.swap_remove(b).0;
                let _ = grown;
                work[a].extend(cb);
                work.swap_remove(b);
            }
            None => {
                let mut regions = Vec::new();
                let mut unresolved = Vec::new();
                for (c, g) in grown {
                    match g {
                        Some((faces, genus, rings)) => {
                            let mut vs = BTreeSet::new();
                            for &f in &faces {
                                vs.extend(mesh.triangles()[f as usize]);
                            }
                            let n = vs.len() as f64;
                            let mut cen = [0.0; 3];
                            for &v in &vs {
                                for k in 0..3 {
                                    cen[k] += positions[v as usize][k] / n;
                                }
                            }
                            let sv: Vec<u32> = c.into_iter().collect();
                            let k: f64 = sv.iter().map(|&v| curv.curvature[v as usize]).sum();
                            regions.push(HandleRegion {
                                size: faces.len(),
                                vertices: vs.into_iter().collect(),
                                faces: faces.into_iter().collect(),
                                centroid: cen,
                                singular_vertices: sv,
                                curvature: k,
                                genus,
                                rings,
                            });
                        }
                        None => unresolved.push(c.into_iter().collect()),
                    }
                }
                regions.sort_by_key(|r: &HandleRegion| r.vertices.first().copied());
                break (regions, unresolved);
            }
        }
    });
    let found: usize = regions.iter().map(|r| r.genus).sum();
    report.push_check(
        Check::at_most(
            "unresolved_clusters",
            unresolved.len() as f64,
            0.0,
            format!(
                "{} clusters of singular vertices hold no handle within {} rings (sizes {:?})",
                unresolved.len(),
                params.max_rings,
                unresolved.iter().map(|c: &Vec<u32>| c.len()).collect::<Vec<_>>()
            ),
        )
        .because("the boundary-basis form is holomorphic away from the handles and a cylinder's has no zeros: curvature elsewhere is a false detection"),
    );
    report.push_check(
        Check::at_most(
            "regions_genus_total",
            (found as f64 - genus as f64).abs(),
            0.0,
            format!("the {} regions hold {found} handles; the surface has genus {genus}", regions.len()),
        )
        .because("Poincaré–Hopf: every handle carries index −2 of the form, so every handle must be inside a region: exact counts"),
    );
    report.measure("handles_detected", regions.len() as f64, "regions");
    report.measure("singular_vertices", sing.len() as f64, "interior vertices with winding != 1 or undecided");
    report.measure("undecided_vertices", curv.undecided.len() as f64, "zero form vector or origin on a polygon side");
    report.measure("flipped_planar_faces", fneg, "faces whose flattened image is clockwise or degenerate");
    report.measure("genus", genus as f64, "input genus");
    report.lenient = params.policy == CheckPolicy::Lenient;
    let det = HandleDetection { genus, regions, unresolved, curvature: curv, flattening: flat };
    let det = report.gate(det, params.policy).map_err(HddError::CheckFailed)?;
    Ok((det, report))
}

/// The result of [`remove_handles`].
#[derive(Debug, Clone)]
pub struct Removal {
    /// The cleaned mesh (regions deleted, holes filled by fans).
    pub mesh: Mesh,
    /// Old vertex id → new vertex id (`None`: deleted).
    pub vertex_map: Vec<Option<u32>>,
    /// The new fan-centre vertex of each region (new ids).
    pub fill_vertices: Vec<u32>,
    /// Faces of the fills (new face ids).
    pub fill_faces: Vec<u32>,
    /// Genus before and after.
    pub genus_before: usize,
    /// Genus after removal.
    pub genus_after: usize,
    /// Boundary loops after removal.
    pub boundaries_after: usize,
}

/// Delete every region's faces and fill each hole with a fan around a new vertex at its
/// loop's centroid (module docs). Errors: a region whose hole is not one loop, or a result
/// that is not a manifold.
pub fn remove_handles(mesh: &Mesh, regions: &[HandleRegion]) -> Result<Removal, HddError> {
    let he = HalfEdgeMesh::new(mesh)?;
    let genus_before = he.genus().unwrap_or(0);
    let nf = mesh.n_faces();
    let mut del = vec![false; nf];
    for r in regions {
        for &f in &r.faces {
            if let Some(d) = del.get_mut(f as usize) {
                *d = true;
            } else {
                return Err(HddError::InvalidParameter(format!("region face {f} out of range ({nf} faces)")));
            }
        }
    }
    let mut pos: Vec<[f64; 3]> = mesh.positions().to_vec();
    let mut tris: Vec<[u32; 3]> =
        mesh.triangles().iter().zip(&del).filter(|(_, &d)| !d).map(|(t, _)| *t).collect();
    let mut fill_vertices = Vec::new();
    let mut fill_faces_old = Vec::new();
    for (ri, r) in regions.iter().enumerate() {
        let set: BTreeSet<u32> = r.faces.iter().copied().collect();
        // the region's boundary half-edges (faces inside, twin face outside)
        let mut next_of: BTreeMap<u32, u32> = BTreeMap::new();
        for &f in &set {
            for k in 0..3 {
                let h = he.face_halfedge(FaceId(f), k);
                let t = he.twin(h);
                let outside = he.face(t).is_none_or(|g| !set.contains(&g.0));
                if outside {
                    // the hole boundary runs along h (interior faces removed)
                    if next_of.insert(he.tail(h).0, he.head(h).0).is_some() {
                        return Err(HddError::InvalidParameter(format!("region {ri}: pinched hole at vertex {}", he.tail(h).0)));
                    }
                }
            }
        }
        let start = *next_of.keys().next().ok_or_else(|| HddError::InvalidParameter(format!("region {ri} has no boundary")))?;
        let mut lp = vec![start];
        let mut v = next_of[&start];
        while v != start {
            lp.push(v);
            v = *next_of.get(&v).ok_or_else(|| HddError::InvalidParameter(format!("region {ri}: open hole boundary")))?;
            if lp.len() > next_of.len() {
                return Err(HddError::InvalidParameter(format!("region {ri}: hole boundary does not close")));
            }
        }
        if lp.len() != next_of.len() {
            return Err(HddError::InvalidParameter(format!(
                "region {ri}: the hole has {} boundary edges but one loop has {}: not one loop",
                next_of.len(),
                lp.len()
            )));
        }
        let n = lp.len() as f64;
        let mut c = [0.0; 3];
        for &v in &lp {
            for k in 0..3 {
                c[k] += pos[v as usize][k] / n;
            }
        }
        let cv = pos.len() as u32;
        pos.push(c);
        fill_vertices.push(cv);
        for k in 0..lp.len() {
            fill_faces_old.push(tris.len() as u32);
            tris.push([lp[k], lp[(k + 1) % lp.len()], cv]);
        }
    }
    // drop unreferenced vertices
    let mut used = vec![false; pos.len()];
    for t in &tris {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut map = vec![None; pos.len()];
    let mut npos = Vec::new();
    for (i, p) in pos.iter().enumerate() {
        if used[i] {
            map[i] = Some(npos.len() as u32);
            npos.push(*p);
        }
    }
    let ntris: Vec<[u32; 3]> =
        tris.iter().map(|t| t.map(|v| map[v as usize].unwrap_or(0))).collect();
    let out = Mesh::new(npos, ntris)?;
    let ho = HalfEdgeMesh::new(&out)?;
    let genus_after = ho.genus().unwrap_or(0);
    let fill_vertices = fill_vertices.iter().filter_map(|&v| map[v as usize]).collect();
    Ok(Removal {
        vertex_map: map[..mesh.n_vertices()].to_vec(),
        mesh: out,
        fill_vertices,
        fill_faces: fill_faces_old,
        genus_before,
        genus_after,
        boundaries_after: ho.boundary_loops().len(),
    })
}

/// Cut `mesh` along the closed vertex loop `ring` (consecutive vertices joined by edges,
/// e.g. a meridian of a handle): the loop's vertices are duplicated for the faces on one
/// side, giving two new boundary loops; every edge keeps its place, so a per-edge metric
/// carries over through [`CutMesh::edge_source`]. Errors: fewer than 3 vertices, a missing
/// edge, a loop through a boundary vertex.
pub fn cut_along_loop(mesh: &Mesh, ring: &[u32]) -> Result<CutMesh, HddError> {
    let he = HalfEdgeMesh::new(mesh)?;
    let n = ring.len();
    if n < 3 {
        return Err(HddError::InvalidParameter(format!("a cut loop needs at least 3 vertices, got {n}")));
    }
    let find = |a: u32, b: u32| he.outgoing(VertexId(a)).find(|&h| he.head(h).0 == b);
    let mut tris = mesh.triangles().to_vec();
    let mut pos = mesh.positions().to_vec();
    for k in 0..n {
        let (prev, v, next) = (ring[(k + n - 1) % n], ring[k], ring[(k + 1) % n]);
        if he.is_boundary_vertex(VertexId(v)) {
            return Err(HddError::InvalidParameter(format!("cut loop vertex {v} is on the boundary")));
        }
        let mut h = find(v, next).ok_or_else(|| HddError::InvalidParameter(format!("{v}-{next} is not an edge")))?;
        find(v, prev).ok_or_else(|| HddError::InvalidParameter(format!("{v}-{prev} is not an edge")))?;
        let copy = pos.len() as u32;
        pos.push(pos[v as usize]);
        let mut steps = 0;
        while he.head(h).0 != prev {
            let f = he.face(h).ok_or_else(|| HddError::InvalidParameter(format!("vertex {v}: boundary inside the cut")))?;
            for x in tris[f.idx()].iter_mut() {
                if *x == v {
                    *x = copy;
                }
            }
            h = he.twin(he.prev(h));
            steps += 1;
            if steps > he.valence(VertexId(v)) {
                return Err(HddError::InvalidParameter(format!("vertex {v}: the loop does not separate its fan")));
            }
        }
    }
    let out = Mesh::new(pos, tris)?;
    let ho = HalfEdgeMesh::new(&out)?;
    // edge correspondence by (sorted) original vertex pairs
    let orig = |v: u32| if (v as usize) < mesh.n_vertices() { v } else { ring[(v as usize) - mesh.n_vertices()] };
    let mut index = std::collections::HashMap::new();
    for e in 0..he.n_edges() {
        let [a, b] = he.edge_vertices(crate::EdgeId::from_idx(e));
        index.insert((a.0.min(b.0), a.0.max(b.0)), e as u32);
    }
    let mut edge_source = Vec::with_capacity(ho.n_edges());
    for e in 0..ho.n_edges() {
        let [a, b] = ho.edge_vertices(crate::EdgeId::from_idx(e));
        let (a, b) = (orig(a.0), orig(b.0));
        edge_source.push(
            *index.get(&(a.min(b), a.max(b))).ok_or_else(|| HddError::InvalidParameter(format!("cut edge {a}-{b} has no source")))?,
        );
    }
    Ok(CutMesh { mesh: out, edge_source })
}

/// A mesh cut along a loop ([`cut_along_loop`]).
#[derive(Debug, Clone)]
pub struct CutMesh {
    /// The cut mesh (the loop's vertices duplicated).
    pub mesh: Mesh,
    /// For each edge of the cut mesh, the edge of the original it came from.
    pub edge_source: Vec<u32>,
}

/// The whole chapter-6 pipeline on one surface with two boundaries (what the demo and
/// `conformal handles --remove` run): the metric (`hdd`: Eq. 6.10 with `hdd_params`, else
/// the Euclidean lengths of `mesh`), detection ([`detect_handles`]), removal
/// ([`remove_handles`]) and the rectangle map of the cleaned cylinder with its Euclidean
/// metric ([`crate::maps::slit::rectangle_map_with`], which checks 0 flips). Every stage's
/// report is a stage of the returned one; `policy` applies to all.
#[derive(Debug, Clone)]
pub struct ColonPipeline {
    /// The detection (regions, curvature, the boundary-basis flattening).
    pub detection: HandleDetection,
    /// The removal.
    pub removal: Removal,
    /// The rectangle map of the cleaned mesh (uv on its sliced surface).
    pub rectangle: crate::maps::slit::PlanarMap,
    /// Per face of the cleaned mesh: `true` for the faces filling a removed handle.
    pub filled_faces: Vec<bool>,
}

/// Run [`ColonPipeline`] (see its docs). `hdd = None` uses the Euclidean metric.
pub fn colon_pipeline(
    mesh: &Mesh,
    hdd: Option<&super::hdd_metric::HddParams>,
    params: &HandleParams,
) -> Result<(ColonPipeline, Report), HddError> {
    let mut report = Report::new("colon_pipeline");
    // every stage runs lenient and gates once here, so a failure carries the whole pipeline
    let inner = HandleParams { policy: CheckPolicy::Lenient, ..params.clone() };
    let he = HalfEdgeMesh::new(mesh)?;
    let eu = EdgeLengths::from_positions(&he, mesh.positions())?;
    let lengths = match hdd {
        Some(p) => {
            let p = super::hdd_metric::HddParams { policy: CheckPolicy::Lenient, ..*p };
            let (m, r) = report.timed("metric", || super::hdd_metric::hdd_metric(&he, &eu, &p))?;
            report.push_stage(r);
            m.lengths
        }
        None => eu,
    };
    let (det, r) = report.timed("detect", || detect_handles(&he, mesh.positions(), &lengths, &inner))?;
    report.push_stage(r);
    let removal = report.timed("remove", || remove_handles(mesh, &det.regions))?;
    report.measure("genus_before", removal.genus_before as f64, "input genus");
    report.measure("genus_after", removal.genus_after as f64, "genus after removing the regions");
    report.push_check(
        Check::at_most(
            "genus_after_removal",
            removal.genus_after as f64,
            0.0,
            format!("genus {} → {}, {} boundary loops", removal.genus_before, removal.genus_after, removal.boundaries_after),
        )
        .because("every handle was inside a region and each region's hole is filled by a disk: exact counts"),
    );
    let he2 = HalfEdgeMesh::new(&removal.mesh)?;
    let l2 = EdgeLengths::from_positions(&he2, removal.mesh.positions())?;
    let sp = crate::maps::slit::SlitParams { policy: CheckPolicy::Lenient, ..Default::default() };
    let (rect, r) = match report.timed("flatten_cleaned", || crate::maps::slit::rectangle_map_with(&he2, &l2, &sp)) {
        Ok(x) => x,
        Err(crate::maps::MapError::CheckFailed(f)) => return Err(HddError::CheckFailed(f)),
        Err(e) => return Err(e.into()),
    };
    report.push_stage(r);
    let mut filled_faces = vec![false; removal.mesh.n_faces()];
    for &f in &removal.fill_faces {
        if let Some(x) = filled_faces.get_mut(f as usize) {
            *x = true;
        }
    }
    report.lenient = params.policy == CheckPolicy::Lenient;
    let out = ColonPipeline { detection: det, removal, rectangle: rect, filled_faces };
    let out = report.gate(out, params.policy).map_err(HddError::CheckFailed)?;
    Ok((out, report))
}

/// The result of a step whose checks failed, taken out of the failure (the report says which
/// check failed); any other error stays an error.
fn taken<T: Clone + 'static>(r: Result<(T, Report), HddError>) -> Result<(T, Report), HddError> {
    match r {
        Ok(x) => Ok(x),
        Err(e) => match e.check_failure().and_then(|f| f.result::<T>().map(|t| (t.clone(), f.report.clone()))) {
            Some(x) => Ok(x),
            None => Err(e),
        },
    }
}

/// Handle detection with its metric, what `conformal handles MESH [--metric hdd|euclidean]`
/// (without `--remove`) and Python's `conformal.handles(..., remove=False)` run: the
/// heat-diffusion metric of the Euclidean lengths (`hdd = Some`, Eq. 6.10) or the Euclidean
/// lengths themselves (`None`), then [`detect_handles`]. The report `handles` holds the
/// metric's report (if any) and the detection's as stages, each run under its own policy;
/// the whole gates once under `params.policy` ([`HddError::CheckFailed`] carries the
/// detection).
pub fn detect_handles_with_metric(
    mesh: &HalfEdgeMesh,
    positions: &[[f64; 3]],
    hdd: Option<&super::hdd_metric::HddParams>,
    params: &HandleParams,
) -> Result<(HandleDetection, Report), HddError> {
    let eu = EdgeLengths::from_positions(mesh, positions)?;
    let mut report = Report::new("handles");
    let lengths = match hdd {
        Some(p) => {
            let (m, r) = taken(super::hdd_metric::hdd_metric(mesh, &eu, p))?;
            report.push_stage(r);
            m.lengths
        }
        None => eu,
    };
    let (det, r) = taken(detect_handles(mesh, positions, &lengths, params))?;
    report.push_stage(r);
    let det = report.gate(det, params.policy).map_err(HddError::CheckFailed)?;
    Ok((det, report))
}
