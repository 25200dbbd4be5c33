//! Cutting a surface open along landmark curves (dissertation §4.4.1, topology optimization)
//! and the hyperbolic metric of the cut surface (§4.4.2: for χ < 0, the metric of curvature −1
//! with geodesic boundaries, through [`crate::ricci::uniformize`]).
//!
//! # The cut
//!
//! [`cut_along_landmarks`] slices the mesh ([`crate::topology::cut::slice`]) along every edge of
//! every landmark (validated with [`validate_landmarks`]: simple, vertex-disjoint, interior).
//! Faces keep their ids and corner order, so interior half-edge `3f + k` of the cut mesh is
//! interior half-edge `3f + k` of the original. Then:
//!
//! * a **loop** of `m` vertices becomes **two boundary loops** of `m` edges each: every curve
//!   vertex gets a left and a right copy (V + m, E + m, χ unchanged);
//! * a **slit** of `n + 1` vertices becomes **one boundary loop** of `2n` edges around it: its
//!   `n − 1` inner vertices get two copies, its two ends one (V + n − 1, E + n, χ − 1);
//! * slits and loops never touch the existing boundary (the reader rejects it), so the
//!   original boundary loops come through unchanged.
//!
//! *Sides.* The curve runs `v0 → v1 → …` (file order). Its **left** side is made of the faces
//! to the left of the half-edges `v_i → v_{i+1}`, its **right** side of the faces to the left of
//! `v_{i+1} → v_i`. [`LandmarkSides::left`]`[i]` is the cut mesh's interior half-edge
//! `v_i' → v_{i+1}'` (the original half-edge `v_i → v_{i+1}`, same id) and
//! [`LandmarkSides::right`]`[i]` the interior half-edge `v_{i+1}'' → v_i''`; gluing `left[i]` to
//! `right[i]` (tail to head) undoes the cut. As boundary loops (surface on the left, the
//! convention of [`HalfEdgeMesh::boundary_loops`]) the left side runs along the curve's
//! direction and the right side against it; each [`CutBoundary`] lists its half-edges in loop
//! order from the copy of `v0`, with the side and curve edge of each.
//!
//! *Separating loops.* When loops separate the surface (cut open it has several components:
//! e.g. one loop on a sphere, or a loop around a handle of a genus-2 surface), the cut is still
//! returned whole, with [`LandmarkCut::components`] > 1 and [`LandmarkSides::separating`] set on
//! every loop whose two sides lie in different components (also noted in the report).
//! [`LandmarkCut::pieces`] splits it into one mesh per component, each with its maps to the cut
//! and the original mesh; [`hyperbolic_metric`] refuses a disconnected cut with
//! [`LandmarkCutError::Disconnected`] (naming the separating lines) — run
//! [`hyperbolic_metric_of_piece`] on each piece instead. Nothing is dropped silently.
//!
//! The cut's report gates its topology (exact: tolerance 0), recomputed by the independent
//! `verify` crate where it can be: χ and the number of boundary edges, the number of boundary
//! loops, each landmark side being exactly one boundary loop, and the vertex map.
use super::cut::{slice, Sliced};
use super::landmarks::{validate_landmarks, Landmark, LandmarkError, LandmarkKind};
use super::TopologyError;
use crate::metric::EdgeLengths;
use crate::report::{Check, CheckPolicy, Report};
use crate::ricci::uniformize::{uniformize, Uniformization, UniformizeError, UniformizeParams};
use crate::{EdgeId, FaceId, HalfEdgeMesh, HalfedgeId, Mesh, VertexId};
use std::f64::consts::PI;
use thiserror::Error;

/// Which side of a landmark curve (oriented `v0 → v1 → …`) a cut boundary half-edge is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Side {
    /// The faces to the left of `v_i → v_{i+1}`; the boundary runs along the curve.
    Left,
    /// The faces to the right; the boundary runs against the curve.
    Right,
}

/// One boundary loop of the cut mesh created by a landmark.
#[derive(Debug, Clone, PartialEq)]
pub struct CutBoundary {
    /// Index into the cut mesh's [`HalfEdgeMesh::boundary_loops`].
    pub loop_index: usize,
    /// Its interior half-edges in loop order (surface on the left), from the copy of `v0`.
    pub halfedges: Vec<HalfedgeId>,
    /// The side of the curve of each half-edge (a loop's boundary is all `Left` or all
    /// `Right`; a slit's runs `Left` along the curve, then `Right` back).
    pub sides: Vec<Side>,
    /// The curve edge `i` (`v_i → v_{i+1}`) of each half-edge.
    pub segments: Vec<usize>,
    /// Connected component of the cut mesh it bounds.
    pub component: usize,
}

/// What the cut made of one landmark.
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkSides {
    /// Index of the landmark in the input slice.
    pub landmark: usize,
    /// Its name.
    pub name: Option<String>,
    /// Its kind.
    pub kind: LandmarkKind,
    /// Its line in the landmark file.
    pub line: usize,
    /// Per curve edge `i`: the cut mesh's interior half-edge `v_i' → v_{i+1}'` on the left side.
    pub left: Vec<HalfedgeId>,
    /// Per curve edge `i`: the cut mesh's interior half-edge `v_{i+1}'' → v_i''` on the right
    /// side; glued to `left[i]` in the original surface.
    pub right: Vec<HalfedgeId>,
    /// Per curve vertex: its copy on the left side (cut-mesh vertex id).
    pub left_vertices: Vec<VertexId>,
    /// Per curve vertex: its copy on the right side (equal to the left copy at a slit's ends).
    pub right_vertices: Vec<VertexId>,
    /// The boundary loops it became: `[left, right]` for a loop, one for a slit.
    pub boundaries: Vec<CutBoundary>,
    /// A loop whose two sides lie in different components of the cut mesh.
    pub separating: bool,
}

/// A surface cut open along landmarks (see the module doc).
#[derive(Debug, Clone)]
pub struct LandmarkCut {
    /// The triangles of the cut mesh (face `f` is original face `f`, same corner order).
    pub triangles: Vec<[u32; 3]>,
    /// Connectivity of the cut mesh.
    pub mesh: HalfEdgeMesh,
    /// For each cut-mesh vertex, the original vertex it is a copy of.
    pub to_original: Vec<VertexId>,
    /// For each cut-mesh edge, the original edge it is (a side of).
    pub edge_to_original: Vec<EdgeId>,
    /// Per landmark (input order), its sides and boundary loops.
    pub landmarks: Vec<LandmarkSides>,
    /// The cut mesh's boundary loops (indices into `mesh.boundary_loops()`) that were boundary
    /// loops of the original mesh.
    pub original_boundaries: Vec<usize>,
    /// Connected components of the cut mesh (1 unless loops separate the surface).
    pub components: usize,
    /// Euler characteristic of the cut mesh (χ − number of slits).
    pub euler_characteristic: i64,
    /// Vertices of the original mesh.
    pub original_vertices: usize,
    /// Edges of the original mesh (a metric passed to [`hyperbolic_metric`] has one entry each).
    pub original_edges: usize,
    /// The topology checks and notes.
    pub report: Report,
}

/// Parameters of [`cut_along_landmarks_with`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LandmarkCutParams {
    /// What a failed check does (default: gate).
    pub policy: CheckPolicy,
}

/// Why cutting along landmarks or computing the metric of the cut failed.
#[derive(Debug, Error)]
pub enum LandmarkCutError {
    /// The landmarks are not valid on this mesh (names the line).
    #[error(transparent)]
    Landmark(#[from] LandmarkError),
    /// Slicing failed (names the element).
    #[error(transparent)]
    Topology(#[from] TopologyError),
    /// A check failed: the report and the result ([`LandmarkCut`], or for
    /// [`hyperbolic_metric`] the `(Uniformization, Report)` pair).
    #[error(transparent)]
    CheckFailed(Box<crate::report::CheckFailure>),
    /// The cut surface has several components (separating loops); see the module doc.
    #[error("the cut surface has {components} components (separated by the loops of lines {separating_lines:?}); compute the metric of each piece (LandmarkCut::pieces)")]
    Disconnected {
        /// Number of components.
        components: usize,
        /// Lines of the separating loops.
        separating_lines: Vec<usize>,
    },
    /// The cut surface is not hyperbolic (χ ≥ 0 or no boundary).
    #[error("the cut surface has chi = {chi} and {boundaries} boundary loops; a hyperbolic metric with geodesic boundary needs chi < 0 and a boundary")]
    NotHyperbolic {
        /// Euler characteristic.
        chi: i64,
        /// Boundary loops.
        boundaries: usize,
    },
    /// A boundary vertex of the surface to uniformize lies in a single face (an "ear"): its
    /// one corner angle would have to be π for a geodesic boundary, so no hyperbolic metric
    /// with geodesic boundary exists on this triangulation. Trim the ears first
    /// ([`trim_boundary_ears`]), or (for a vertex made by the cut) choose a landmark that does
    /// not turn around a single face.
    #[error("boundary vertex {vertex} (of the surface to uniformize; {count} such vertices) lies in a single face, so its boundary cannot be geodesic; trim boundary ears first (trim_boundary_ears)")]
    BoundaryEar {
        /// The first such vertex (id in the mesh passed to the flow).
        vertex: usize,
        /// How many there are.
        count: usize,
    },
    /// The metric array does not fit the original mesh.
    #[error(transparent)]
    Metric(#[from] crate::metric::MetricError),
    /// Uniformization failed (a typed error, or its own failed check).
    #[error(transparent)]
    Uniformize(#[from] UniformizeError),
}

impl LandmarkCut {
    /// Per-vertex data of the original mesh pulled back to the cut mesh.
    pub fn pull_back<T: Clone>(&self, data: &[T]) -> Result<Vec<T>, TopologyError> {
        pull(self.to_original.iter().map(|v| v.idx()), data, "per-vertex")
    }
    /// Per-edge data of the original mesh (e.g. edge lengths) pulled back to the cut mesh.
    pub fn pull_back_edges<T: Clone>(&self, data: &[T]) -> Result<Vec<T>, TopologyError> {
        pull(self.edge_to_original.iter().map(|e| e.idx()), data, "per-edge")
    }
    /// The original metric on the cut mesh.
    pub fn lengths(&self, original: &EdgeLengths) -> Result<EdgeLengths, LandmarkCutError> {
        let l = self.pull_back_edges(original.as_slice())?;
        Ok(EdgeLengths::new_unchecked(&self.mesh, l)?)
    }
    /// The cut mesh with each vertex copy at its original's position.
    pub fn to_mesh(&self, positions: &[[f64; 3]]) -> Result<Mesh, TopologyError> {
        Ok(Mesh::new(self.pull_back(positions)?, self.triangles.clone())?)
    }
    /// The cut mesh split into its connected components (one piece when no loop separates),
    /// in order of their smallest face id.
    pub fn pieces(&self) -> Result<Vec<CutPiece>, TopologyError> {
        let nc = self.mesh.n_components();
        let mut faces: Vec<Vec<FaceId>> = vec![Vec::new(); nc];
        for f in 0..self.mesh.n_faces() {
            let f = FaceId::from_idx(f);
            faces[self.mesh.face_component(f)].push(f);
        }
        faces.sort_by_key(|fs| fs.first().map(|f| f.0).unwrap_or(u32::MAX));
        let mut out = Vec::with_capacity(nc);
        for fs in faces.into_iter().filter(|fs| !fs.is_empty()) {
            let mut local = vec![u32::MAX; self.mesh.n_vertices()];
            let mut to_cut = Vec::new();
            let mut triangles = Vec::with_capacity(fs.len());
            for &f in &fs {
                let t = self.triangles[f.idx()];
                let mut lt = [0u32; 3];
                for k in 0..3 {
                    let v = t[k] as usize;
                    if local[v] == u32::MAX {
                        local[v] = to_cut.len() as u32;
                        to_cut.push(VertexId::from_idx(v));
                    }
                    lt[k] = local[v];
                }
                triangles.push(lt);
            }
            let mesh = HalfEdgeMesh::from_triangles(to_cut.len(), &triangles)?;
            let edge_to_cut: Vec<EdgeId> = (0..mesh.n_edges())
                .map(|e| {
                    let h = mesh.edge_halfedge(EdgeId::from_idx(e));
                    let (f, k) = (h.idx() / 3, h.idx() % 3);
                    self.mesh.edge(HalfedgeId::from_idx(3 * fs[f].idx() + k))
                })
                .collect();
            let to_original = to_cut.iter().map(|v| self.to_original[v.idx()]).collect();
            let edge_to_original = edge_to_cut.iter().map(|e| self.edge_to_original[e.idx()]).collect();
            out.push(CutPiece { triangles, mesh, to_cut, to_original, faces: fs, edge_to_cut, edge_to_original });
        }
        Ok(out)
    }
}

fn pull<T: Clone>(map: impl ExactSizeIterator<Item = usize>, data: &[T], what: &str) -> Result<Vec<T>, TopologyError> {
    let mut out = Vec::with_capacity(map.len());
    for i in map {
        out.push(data.get(i).cloned().ok_or(TopologyError::Mismatch(format!(
            "{what} array has {} entries but element {i} is referenced",
            data.len()
        )))?);
    }
    Ok(out)
}

/// One connected component of a [`LandmarkCut`] as a mesh of its own.
#[derive(Debug, Clone)]
pub struct CutPiece {
    /// Its triangles (piece vertex ids; piece face `i` is cut/original face `faces[i]`, same
    /// corner order).
    pub triangles: Vec<[u32; 3]>,
    /// Its connectivity.
    pub mesh: HalfEdgeMesh,
    /// Piece vertex → cut-mesh vertex.
    pub to_cut: Vec<VertexId>,
    /// Piece vertex → original vertex.
    pub to_original: Vec<VertexId>,
    /// Piece face → cut-mesh (= original) face.
    pub faces: Vec<FaceId>,
    /// Piece edge → cut-mesh edge.
    pub edge_to_cut: Vec<EdgeId>,
    /// Piece edge → original edge.
    pub edge_to_original: Vec<EdgeId>,
}

impl CutPiece {
    /// The original metric on this piece.
    pub fn lengths(&self, original: &EdgeLengths) -> Result<EdgeLengths, LandmarkCutError> {
        let l = pull(self.edge_to_original.iter().map(|e| e.idx()), original.as_slice(), "per-edge")?;
        Ok(EdgeLengths::new_unchecked(&self.mesh, l)?)
    }
}

/// [`cut_along_landmarks_with`] with the default (gating) policy.
pub fn cut_along_landmarks(mesh: &HalfEdgeMesh, landmarks: &[Landmark]) -> Result<LandmarkCut, LandmarkCutError> {
    cut_along_landmarks_with(mesh, landmarks, &LandmarkCutParams::default())
}

/// Cut `mesh` open along `landmarks` (see the module doc). The landmarks are validated first
/// ([`LandmarkCutError::Landmark`] names the line); the cut's topology checks gate the result
/// ([`LandmarkCutError::CheckFailed`] carries the [`LandmarkCut`]).
pub fn cut_along_landmarks_with(
    mesh: &HalfEdgeMesh,
    landmarks: &[Landmark],
    params: &LandmarkCutParams,
) -> Result<LandmarkCut, LandmarkCutError> {
    validate_landmarks(landmarks, mesh)?;
    let mut curve_halfedges = Vec::with_capacity(landmarks.len());
    let mut edges = Vec::new();
    for lm in landmarks {
        let hs = lm.halfedges(mesh)?;
        edges.extend(hs.iter().map(|&h| mesh.edge(h)));
        curve_halfedges.push(hs);
    }
    edges.sort_unstable();
    edges.dedup();
    let Sliced { triangles, to_original, mesh: cut_mesh, edge_to_original, report: slice_report, .. } = slice(mesh, &edges)?;
    let mut sides_out = Vec::with_capacity(landmarks.len());
    for (i, (lm, hs)) in landmarks.iter().zip(&curve_halfedges).enumerate() {
        let m = hs.len();
        let left: Vec<HalfedgeId> = hs.clone();
        let right: Vec<HalfedgeId> = hs.iter().map(|&h| mesh.twin(h)).collect();
        let nvert = lm.vertices.len();
        let mut left_vertices = Vec::with_capacity(nvert);
        let mut right_vertices = Vec::with_capacity(nvert);
        for p in 0..nvert {
            // the copy of v_p on each side: tail of the curve edge leaving it, else (a slit's
            // last vertex) head of the one arriving
            if p < m {
                left_vertices.push(cut_mesh.tail(left[p]));
                right_vertices.push(cut_mesh.head(right[p]));
            } else {
                left_vertices.push(cut_mesh.head(left[p - 1]));
                right_vertices.push(cut_mesh.tail(right[p - 1]));
            }
        }
        let mut chains: Vec<Vec<(HalfedgeId, Side, usize)>> = Vec::new();
        match lm.kind {
            LandmarkKind::Loop => {
                chains.push((0..m).map(|s| (left[s], Side::Left, s)).collect());
                chains.push((0..m).rev().map(|s| (right[s], Side::Right, s)).collect());
            }
            LandmarkKind::Slit => {
                let mut c: Vec<_> = (0..m).map(|s| (left[s], Side::Left, s)).collect();
                c.extend((0..m).rev().map(|s| (right[s], Side::Right, s)));
                chains.push(c);
            }
        }
        let boundaries: Vec<CutBoundary> = chains
            .into_iter()
            .map(|c| {
                let first = c[0].0;
                CutBoundary {
                    loop_index: usize::MAX,
                    halfedges: c.iter().map(|x| x.0).collect(),
                    sides: c.iter().map(|x| x.1).collect(),
                    segments: c.iter().map(|x| x.2).collect(),
                    component: cut_mesh.face(first).map(|f| cut_mesh.face_component(f)).unwrap_or(usize::MAX),
                }
            })
            .collect();
        let separating = lm.kind == LandmarkKind::Loop && boundaries[0].component != boundaries[1].component;
        sides_out.push(LandmarkSides {
            landmark: i,
            name: lm.name.clone(),
            kind: lm.kind,
            line: lm.line,
            left,
            right,
            left_vertices,
            right_vertices,
            boundaries,
            separating,
        });
    }
    // boundary-loop membership of the cut mesh's interior boundary half-edges
    let loops = cut_mesh.boundary_loops();
    let mut member = vec![(usize::MAX, usize::MAX); cut_mesh.n_interior_halfedges()];
    for (li, lp) in loops.iter().enumerate() {
        for (pos, &h) in lp.iter().enumerate() {
            if let Some(x) = member.get_mut(h.idx()) {
                *x = (li, pos);
            }
        }
    }
    let mut claimed = vec![false; loops.len()];
    for s in sides_out.iter_mut() {
        for b in s.boundaries.iter_mut() {
            if let Some(li) = loop_of(&member, loops, &b.halfedges) {
                b.loop_index = li;
                claimed[li] = true;
            }
        }
    }
    let original_boundaries: Vec<usize> = (0..loops.len()).filter(|&li| !claimed[li]).collect();
    let n_slits = landmarks.iter().filter(|l| l.kind == LandmarkKind::Slit).count();
    let n_loops = landmarks.len() - n_slits;
    let curve_edges: usize = curve_halfedges.iter().map(Vec::len).sum();
    let mut report = Report::new("cut_along_landmarks");
    report.notes.extend(slice_report.notes);
    let components = cut_mesh.n_components();
    report.measure("components", components as f64, "connected components of the cut surface");
    let ears: Vec<usize> = (0..cut_mesh.n_vertices())
        .filter(|&v| {
            let v = VertexId::from_idx(v);
            cut_mesh.is_boundary_vertex(v) && cut_mesh.outgoing(v).count() == 1
        })
        .collect();
    if let Some(&v) = ears.first() {
        report.note(format!(
            "{} boundary vertices of the cut lie in a single face (e.g. cut vertex {v}, original {}): no geodesic boundary exists there (hyperbolic_metric refuses; trim_boundary_ears, or a landmark that does not turn around one face)",
            ears.len(),
            to_original.get(v).map(|x| x.idx()).unwrap_or(v)
        ));
    }
    let separating: Vec<usize> = sides_out.iter().filter(|s| s.separating).map(|s| s.line).collect();
    if components > 1 {
        report.note(format!(
            "the cut surface has {components} components; separating loops on lines {separating:?} (LandmarkCut::pieces splits it)"
        ));
    }
    report.note(format!(
        "{} landmarks ({n_loops} loops, {n_slits} slits, {curve_edges} edges): chi {} -> {}, {} -> {} boundary loops",
        landmarks.len(),
        mesh.euler_characteristic(),
        cut_mesh.euler_characteristic(),
        mesh.boundary_loops().len(),
        loops.len()
    ));
    report.lenient = params.policy == CheckPolicy::Lenient;
    let euler_characteristic = cut_mesh.euler_characteristic();
    let mut cut = LandmarkCut {
        triangles,
        mesh: cut_mesh,
        to_original,
        edge_to_original,
        landmarks: sides_out,
        original_boundaries,
        components,
        euler_characteristic,
        original_vertices: mesh.n_vertices(),
        original_edges: mesh.n_edges(),
        report,
    };
    let checks = cut_checks(mesh, landmarks, &cut);
    cut.report.checks.extend(checks);
    cut.report.clone().gate(cut, params.policy).map_err(LandmarkCutError::CheckFailed)
}

/// Re-check a cut (e.g. one modified by a later stage) against the original mesh and its
/// landmarks: its report's checks are replaced by [`cut_checks`] and the verdict is applied
/// as in [`cut_along_landmarks_with`] (a failure is [`LandmarkCutError::CheckFailed`]
/// carrying the cut).
pub fn verify_cut(
    mesh: &HalfEdgeMesh,
    landmarks: &[Landmark],
    mut cut: LandmarkCut,
    policy: CheckPolicy,
) -> Result<LandmarkCut, LandmarkCutError> {
    cut.report.checks = cut_checks(mesh, landmarks, &cut);
    cut.report.lenient = policy == CheckPolicy::Lenient;
    cut.report.clone().gate(cut, policy).map_err(LandmarkCutError::CheckFailed)
}


/// The index of the boundary loop that `chain` is exactly (same half-edges, cyclically in
/// order), if any.
fn loop_of(member: &[(usize, usize)], loops: &[Vec<HalfedgeId>], chain: &[HalfedgeId]) -> Option<usize> {
    let &(li, p0) = member.get(chain.first()?.idx())?;
    let ok = li != usize::MAX
        && loops[li].len() == chain.len()
        && chain.iter().enumerate().all(|(k, h)| member.get(h.idx()).copied() == Some((li, (p0 + k) % chain.len())));
    ok.then_some(li)
}

/// The topology checks of a cut (all exact, tolerance 0; χ and boundary edges recomputed by
/// `verify` from the triangles): `landmark_cut_euler_characteristic` (χ − number of slits),
/// `landmark_cut_boundary_edges` (original + 2 per curve edge), `landmark_cut_boundary_loops`
/// (original + 2 per loop + 1 per slit), `landmark_cut_sides_are_loops` (each
/// [`CutBoundary`] is exactly the boundary loop it names, in order) and
/// `landmark_cut_vertex_map` (every face corner maps to its original vertex; curve vertices
/// have distinct left and right copies except at a slit's ends). [`cut_along_landmarks`] runs
/// them; they are public so a modified cut can be re-checked.
pub fn cut_checks(mesh: &HalfEdgeMesh, landmarks: &[Landmark], cut: &LandmarkCut) -> Vec<Check> {
    let mut out = Vec::new();
    let loops = cut.mesh.boundary_loops();
    let mut member = vec![(usize::MAX, usize::MAX); cut.mesh.n_interior_halfedges()];
    for (li, lp) in loops.iter().enumerate() {
        for (pos, &h) in lp.iter().enumerate() {
            if let Some(x) = member.get_mut(h.idx()) {
                *x = (li, pos);
            }
        }
    }
    let mut bad_sides = Vec::new();
    for s in &cut.landmarks {
        for (bi, b) in s.boundaries.iter().enumerate() {
            if loop_of(&member, loops, &b.halfedges) != Some(b.loop_index) {
                bad_sides.push(format!("line {} boundary {bi}", s.line));
            }
        }
    }
    if cut.landmarks.len() != landmarks.len() {
        bad_sides.push(format!("{} landmark sides for {} landmarks", cut.landmarks.len(), landmarks.len()));
    }
    let n_slits = landmarks.iter().filter(|l| l.kind == LandmarkKind::Slit).count();
    let n_loops = landmarks.len() - n_slits;
    let curve_edges: usize = landmarks.iter().map(Landmark::n_edges).sum();
    let triangles = &cut.triangles;
    let to_original = &cut.to_original;
    let sides_out = &cut.landmarks;
    // ---- checks (exact topology; χ and the boundary edges counted by `verify` from the
    // triangles, without `mesh_summary`'s defect analysis: both meshes are built
    // connectivities, so every face is valid and the two counts agree)
    let so = verify::lengths::euler_counts(mesh.triangles());
    let sc = verify::lengths::euler_counts(triangles);
    let want_chi = so.euler_characteristic - n_slits as i64;
    out.push(
        Check::at_most(
            "landmark_cut_euler_characteristic",
            (sc.euler_characteristic - want_chi).unsigned_abs() as f64,
            0.0,
            format!("cut chi {} (verify), original chi {} minus {n_slits} slits = {want_chi}", sc.euler_characteristic, so.euler_characteristic),
        )
        .because("topology is exact: cutting a loop adds as many vertices as edges, a slit of n edges adds n - 1 vertices and n edges"),
    );
    let want_be = so.boundary_edges + 2 * curve_edges;
    out.push(
        Check::at_most(
            "landmark_cut_boundary_edges",
            (sc.boundary_edges as i64 - want_be as i64).unsigned_abs() as f64,
            0.0,
            format!("cut has {} boundary edges (verify), original {} + 2 x {curve_edges} curve edges = {want_be}", sc.boundary_edges, so.boundary_edges),
        )
        .because("topology is exact: every curve edge opens into two boundary edges and no other edge changes"),
    );
    let want_b = mesh.boundary_loops().len() + 2 * n_loops + n_slits;
    out.push(
        Check::at_most(
            "landmark_cut_boundary_loops",
            (loops.len() as i64 - want_b as i64).unsigned_abs() as f64,
            0.0,
            format!("{} boundary loops, expected {} original + 2 x {n_loops} loops + {n_slits} slits = {want_b}", loops.len(), mesh.boundary_loops().len()),
        )
        .because("topology is exact: a loop becomes two boundary loops, a slit one, the original boundary is untouched"),
    );
    out.push(
        Check::at_most(
            "landmark_cut_sides_are_loops",
            bad_sides.len() as f64,
            0.0,
            if bad_sides.is_empty() {
                "every landmark side is exactly one boundary loop, in order".to_string()
            } else {
                format!("not a boundary loop: {}", bad_sides.join(", "))
            },
        )
        .because("topology is exact: each side of a cut curve must be one whole boundary loop or the gluing data is wrong"),
    );
    // the vertex map: every face corner maps back to its original vertex; copies differ where
    // the curve opened and coincide only at a slit's ends
    let mut bad_map = triangles.len().abs_diff(mesh.n_faces());
    let mut first_bad = (bad_map > 0).then(|| format!("{} faces for {} original faces", triangles.len(), mesh.n_faces()));
    for (f, t) in triangles.iter().enumerate() {
        let Some(ot) = mesh.triangles().get(f) else {
            bad_map += 1;
            continue;
        };
        for k in 0..3 {
            if to_original.get(t[k] as usize).map(|v| v.0) != Some(ot[k]) {
                bad_map += 1;
                first_bad.get_or_insert(format!("face {f} corner {k}"));
            }
        }
    }
    for (s, lm) in sides_out.iter().zip(landmarks) {
        let n = lm.vertices.len();
        for p in 0..n {
            let (Some(&l), Some(&r)) = (s.left_vertices.get(p), s.right_vertices.get(p)) else {
                bad_map += 1;
                first_bad.get_or_insert(format!("line {} vertex position {p} has no copy", lm.line));
                continue;
            };
            let end = lm.kind == LandmarkKind::Slit && (p == 0 || p + 1 == n);
            let maps_back = to_original.get(l.idx()) == Some(&lm.vertices[p]) && to_original.get(r.idx()) == Some(&lm.vertices[p]);
            if !maps_back || (l == r) != end {
                bad_map += 1;
                first_bad.get_or_insert(format!("line {} vertex position {p}", lm.line));
            }
        }
    }
    out.push(
        Check::at_most(
            "landmark_cut_vertex_map",
            bad_map as f64,
            0.0,
            match &first_bad {
                None => "every corner maps to its original vertex; curve vertices split into left and right copies (one at slit ends)".into(),
                Some(w) => format!("{bad_map} wrong entries, first at {w}"),
            },
        )
        .because("the map new -> original is exact bookkeeping: one wrong entry breaks pull-backs and gluing"),
    );
    out
}

// ---------------------------------------------------------------------------------------------
// the hyperbolic metric of the cut surface

/// Parameters of [`hyperbolic_metric`]. The default runs the flow only
/// (`uniformize.with_layout = false`); with `with_layout = true` uniformize also lays out the
/// fundamental domain in the Poincaré disk and builds its deck group, whose checks are gated
/// with the rest (tested on an icosphere with 3 slits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HyperbolicMetricParams {
    /// Passed to [`uniformize`] (its own policy is overridden to lenient: its checks are
    /// gated below together with this wrapper's, by `policy`).
    pub uniformize: UniformizeParams,
    /// What a failed check does (default: gate).
    pub policy: CheckPolicy,
}

impl Default for HyperbolicMetricParams {
    fn default() -> Self {
        HyperbolicMetricParams { uniformize: UniformizeParams { with_layout: false, ..Default::default() }, policy: CheckPolicy::Gate }
    }
}

/// The hyperbolic metric (curvature −1, interior vertex curvature 0, geodesic boundary) of a
/// connected cut surface with χ < 0 (§4.4.2, Thm. 4.6), from the original metric `lengths`
/// (of the *original* mesh), through [`uniformize`]. Returns the uniformization (whose metric
/// lives on [`LandmarkCut::mesh`]) and a report whose stage `uniformize` is uniformize's own
/// and whose checks are this wrapper's, recomputed by `verify` from the final edge lengths:
///
/// * `hyperbolic_interior_curvature`: `max |K_v|` over interior vertices (target 0);
/// * `hyperbolic_boundary_geodesic_curvature`: `max |k_g(v)| = |π − Σθ|` over boundary
///   vertices (target 0: geodesic boundary);
/// * `hyperbolic_area`: `|Area − (−2πχ)|` (Gauss–Bonnet with K = 0, k_g = 0, Thm. 3.8).
///
/// [`uniformize`]'s flow gates one `curvature_error` over interior and boundary vertices
/// together and reports the area only as a number; the split checks and the area check are
/// added here. A disconnected cut is [`LandmarkCutError::Disconnected`] (see the module doc).
pub fn hyperbolic_metric(
    cut: &LandmarkCut,
    lengths: &EdgeLengths,
    params: &HyperbolicMetricParams,
) -> Result<(Uniformization, Report), LandmarkCutError> {
    if cut.components != 1 {
        return Err(LandmarkCutError::Disconnected {
            components: cut.components,
            separating_lines: cut.landmarks.iter().filter(|s| s.separating).map(|s| s.line).collect(),
        });
    }
    if lengths.len() != cut.original_edges {
        return Err(LandmarkCutError::Topology(TopologyError::LengthCount { expected: cut.original_edges, got: lengths.len() }));
    }
    let l = cut.lengths(lengths)?;
    hyperbolic_metric_on(&cut.mesh, &l, params)
}

/// The checks of [`hyperbolic_metric`] on a metric `lengths` of `mesh` (curvature −1),
/// recomputed by `verify` (angles, curvature, area, χ from the triangles), with the flow's
/// stopping tolerance `flow_tol`: `hyperbolic_interior_curvature`,
/// `hyperbolic_boundary_geodesic_curvature`, `hyperbolic_area`. Also returns the area.
/// Public so that a metric from elsewhere (or a perturbed one) can be checked.
pub fn hyperbolic_checks(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, flow_tol: f64) -> (Vec<Check>, f64) {
    hyperbolic_checks_with(mesh, lengths, flow_tol, None)
}

/// [`hyperbolic_checks`], with `verify`'s Gauss–Bonnet evaluation of exactly these lengths on
/// these triangles (curvature −1, tolerance `1e-10 + 1e-13·F`) when the caller has it
/// (the flow's final checks: [`crate::ricci::flow::RicciResult`] keeps it with what it was
/// computed on); `None` computes it.
fn hyperbolic_checks_with(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    flow_tol: f64,
    known: Option<&verify::gauss_bonnet::GaussBonnetReport>,
) -> (Vec<Check>, f64) {
    let mut out = Vec::new();
    if lengths.check_mesh(mesh).is_err() {
        let c = |n: &str| Check::at_most(n, verify::UNBOUNDED, 0.0, "the metric does not fit the mesh").because("no metric, no check");
        return (vec![c("hyperbolic_interior_curvature"), c("hyperbolic_boundary_geodesic_curvature"), c("hyperbolic_area")], f64::NAN);
    }
    let computed;
    let gb = match known {
        Some(gb) => gb,
        None => {
            let face_lengths: Vec<[f64; 3]> = (0..mesh.n_faces()).map(|f| lengths.face_lengths(mesh, FaceId::from_idx(f))).collect();
            computed = verify::gauss_bonnet::gauss_bonnet(mesh.triangles(), &face_lengths, -1.0, 1e-10 + 1e-13 * mesh.n_faces() as f64);
            &computed
        }
    };
    let tol = flow_tol + 1e-13;
    // χ = V − E + F as `verify` counts it from the triangles (the Gauss–Bonnet pass already
    // built their edges; `mesh_summary`'s full manifold analysis gives the same χ for the
    // connected meshes this is called on, at several times the cost)
    let chi = gb.euler_characteristic;
    let (mut worst_i, mut worst_b) = ((0.0f64, None), (0.0f64, None));
    let mut non_finite = None;
    for (v, (&k, &b)) in gb.curvature.iter().zip(&gb.is_boundary).enumerate() {
        if !k.is_finite() {
            non_finite.get_or_insert(v);
            continue;
        }
        let w = if b { &mut worst_b } else { &mut worst_i };
        if k.abs() > w.0 || w.1.is_none() {
            *w = (k.abs(), Some(v));
        }
    }
    let valid = gb.input_error.is_none() && gb.invalid_faces.is_empty() && non_finite.is_none();
    let why_invalid = || match (&gb.input_error, gb.invalid_faces.first(), non_finite) {
        (Some(e), _, _) => e.clone(),
        (None, Some(f), _) => format!("face {f} has no valid hyperbolic angles"),
        (None, None, Some(v)) => format!("vertex {v}: curvature not finite"),
        _ => String::new(),
    };
    let at = |w: (f64, Option<usize>)| match w.1 {
        Some(v) => format!("worst vertex {v}: {:.3e}", w.0),
        None => "no such vertex".into(),
    };
    out.push(
        Check::at_most(
            "hyperbolic_interior_curvature",
            if valid { worst_i.0 } else { verify::UNBOUNDED },
            tol,
            if valid { at(worst_i) } else { why_invalid() },
        )
        .because("interior vertices are flat in the hyperbolic metric: the flow's stopping tolerance plus 1e-13 for an independent f64 evaluation of the angles"),
    );
    out.push(
        Check::at_most(
            "hyperbolic_boundary_geodesic_curvature",
            if valid { worst_b.0 } else { verify::UNBOUNDED },
            tol,
            if valid { at(worst_b) } else { why_invalid() },
        )
        .because("geodesic boundary, k_g = pi - sum of angles = 0: the flow's stopping tolerance plus 1e-13 for an independent f64 evaluation"),
    );
    let want = -2.0 * PI * chi as f64;
    let area = gb.area.unwrap_or(f64::NAN);
    let area_tol = 1e-10 + tol * mesh.n_vertices() as f64 + 1e-13 * mesh.n_faces() as f64;
    out.push(
        Check::at_most(
            "hyperbolic_area",
            if valid && area.is_finite() { (area - want).abs() } else { verify::UNBOUNDED },
            area_tol,
            format!("area {area:.12} (verify), -2*pi*chi = {want:.12} (chi {chi})"),
        )
        .because("Gauss-Bonnet: area = sum K - 2*pi*chi, so the area error is at most the sum of |K| (V x the curvature tolerance) plus F angle roundings (1e-13 each) and 1e-10"),
    );
    (out, area)
}

/// A mesh with its boundary ears trimmed (see [`trim_boundary_ears`]).
#[derive(Debug, Clone)]
pub struct TrimmedEars {
    /// The trimmed mesh (vertices renumbered in original order, faces in original order).
    pub mesh: Mesh,
    /// Trimmed vertex → original vertex.
    pub to_original: Vec<VertexId>,
    /// Trimmed face → original face.
    pub faces: Vec<FaceId>,
    /// Original faces removed, in removal order.
    pub removed_faces: Vec<FaceId>,
}

impl TrimmedEars {
    /// Landmarks given in the original mesh's vertex ids, renumbered for the trimmed mesh.
    /// Trimming removes boundary vertices only, so valid (interior) landmarks always map; a
    /// removed vertex is [`LandmarkError::OnBoundary`] naming the landmark's line.
    pub fn landmarks_to_trimmed(&self, landmarks: &[Landmark]) -> Result<Vec<Landmark>, LandmarkError> {
        let n = self.to_original.iter().map(|v| v.idx() + 1).max().unwrap_or(0);
        let mut inv = vec![u32::MAX; n];
        for (i, v) in self.to_original.iter().enumerate() {
            inv[v.idx()] = i as u32;
        }
        landmarks
            .iter()
            .map(|lm| {
                let vertices = lm
                    .vertices
                    .iter()
                    .map(|v| match inv.get(v.idx()) {
                        Some(&i) if i != u32::MAX => Ok(VertexId(i)),
                        _ => Err(LandmarkError::OnBoundary { line: lm.line, vertex: v.idx() }),
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(Landmark { vertices, ..lm.clone() })
            })
            .collect()
    }
}

/// Remove the boundary "ears" of a mesh: repeatedly, every triangle with a vertex that lies
/// in no other triangle (a boundary vertex of valence 2). Such a vertex cannot have geodesic
/// curvature 0 (its single corner angle would have to be π), so [`hyperbolic_metric`] refuses
/// it ([`LandmarkCutError::BoundaryEar`]). Removing an ear `(v, a, b)` drops `v` and makes `ab`
/// a boundary edge: the topology is unchanged (the fans of `a` and `b` stay contiguous) unless
/// the ear is a whole component, which is then dropped too. Fails with
/// [`TopologyError::Unsupported`] when nothing is left, or when the result cannot be built
/// (names the element).
pub fn trim_boundary_ears(mesh: &Mesh) -> Result<TrimmedEars, TopologyError> {
    let tris = mesh.triangles();
    let nv = mesh.n_vertices();
    let mut alive = vec![true; tris.len()];
    // incident faces of each vertex in face order (out-of-range indices left out: the
    // connectivity built at the end names them); `count` the alive ones
    let incident = crate::mesh::buckets::Buckets::new(
        nv,
        tris.iter().enumerate().flat_map(|(f, t)| t.iter().filter(|&&v| (v as usize) < nv).map(move |&v| (v as usize, f as u32))),
    );
    let mut count: Vec<u32> = (0..nv).map(|v| incident.of(v).len() as u32).collect();
    let mut removed = Vec::new();
    let mut stack: Vec<usize> = (0..tris.len()).filter(|&f| tris[f].iter().any(|&v| count.get(v as usize) == Some(&1))).collect();
    while let Some(f) = stack.pop() {
        if !alive[f] || !tris[f].iter().any(|&v| count.get(v as usize) == Some(&1)) {
            continue;
        }
        alive[f] = false;
        removed.push(FaceId::from_idx(f));
        for &v in &tris[f] {
            let Some(c) = count.get_mut(v as usize) else { continue };
            *c -= 1;
            if *c == 1 {
                // its last face may have become an ear
                if let Some(&g) = incident.of(v as usize).iter().find(|&&g| alive[g as usize]) {
                    stack.push(g as usize);
                }
            }
        }
    }
    let faces: Vec<FaceId> = (0..tris.len()).filter(|&f| alive[f]).map(FaceId::from_idx).collect();
    if faces.is_empty() {
        return Err(TopologyError::Unsupported("trimming boundary ears left no face".into()));
    }
    let mut local = vec![u32::MAX; nv];
    let mut to_original = Vec::new();
    for f in &faces {
        for &v in &tris[f.idx()] {
            if local[v as usize] == u32::MAX {
                to_original.push(VertexId(v));
            }
            local[v as usize] = 0;
        }
    }
    to_original.sort();
    for (i, v) in to_original.iter().enumerate() {
        local[v.idx()] = i as u32;
    }
    let positions: Vec<[f64; 3]> = to_original.iter().map(|v| mesh.positions()[v.idx()]).collect();
    let triangles: Vec<[u32; 3]> = faces.iter().map(|f| tris[f.idx()].map(|v| local[v as usize])).collect();
    Ok(TrimmedEars { mesh: Mesh::new(positions, triangles)?, to_original, faces, removed_faces: removed })
}

/// [`hyperbolic_metric`] for one piece of a cut separated by loops.
pub fn hyperbolic_metric_of_piece(
    piece: &CutPiece,
    lengths: &EdgeLengths,
    params: &HyperbolicMetricParams,
) -> Result<(Uniformization, Report), LandmarkCutError> {
    let l = piece.lengths(lengths)?;
    hyperbolic_metric_on(&piece.mesh, &l, params)
}

/// The hyperbolic metric with geodesic boundary of any connected mesh with boundary and
/// χ < 0, with the checks of [`hyperbolic_metric`]; `lengths` are the mesh's own.
pub fn hyperbolic_metric_on(
    mesh: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    params: &HyperbolicMetricParams,
) -> Result<(Uniformization, Report), LandmarkCutError> {
    lengths.check_mesh(mesh)?;
    let chi = mesh.euler_characteristic();
    let nb = mesh.boundary_loops().len();
    if mesh.n_components() != 1 {
        return Err(LandmarkCutError::Disconnected { components: mesh.n_components(), separating_lines: Vec::new() });
    }
    if chi >= 0 || nb == 0 {
        return Err(LandmarkCutError::NotHyperbolic { chi, boundaries: nb });
    }
    let ears: Vec<usize> = (0..mesh.n_vertices())
        .filter(|&v| {
            let v = VertexId::from_idx(v);
            mesh.is_boundary_vertex(v) && mesh.outgoing(v).count() == 1
        })
        .collect();
    if let Some(&vertex) = ears.first() {
        return Err(LandmarkCutError::BoundaryEar { vertex, count: ears.len() });
    }
    let up = UniformizeParams { policy: CheckPolicy::Lenient, ..params.uniformize };
    let t = std::time::Instant::now();
    let mut u = uniformize(mesh, lengths, &up)?;
    let secs = t.elapsed().as_secs_f64();
    u.report.lenient = false;
    let mut out = verify_hyperbolic_metric(mesh, u, params.uniformize.tol, CheckPolicy::Lenient)?;
    out.1.time("uniformize", secs);
    out.1.lenient = params.policy == CheckPolicy::Lenient;
    out.1.clone().gate(out, params.policy).map_err(LandmarkCutError::CheckFailed)
}

/// The report of [`hyperbolic_metric`] for a uniformization `u` of `mesh` (flow stopping
/// tolerance `flow_tol`): [`hyperbolic_checks`] on `u.ricci.lengths`, the area and boundary
/// count as measurements, `u.report` as the nested stage; then the verdict by `policy` (a
/// failure is [`LandmarkCutError::CheckFailed`] carrying `(u, report)`). Public so that a
/// metric modified later can be re-checked the same way.
pub fn verify_hyperbolic_metric(
    mesh: &HalfEdgeMesh,
    u: Uniformization,
    flow_tol: f64,
    policy: CheckPolicy,
) -> Result<(Uniformization, Report), LandmarkCutError> {
    let mut report = Report::new("landmark_hyperbolic_metric");
    // the flow's final checks evaluated the same metric with the same `verify` call: reused
    // when it is bit for bit this metric on this mesh
    let known = u.ricci.verified_gauss_bonnet(mesh, crate::hyperbolic::cosine_law::Geometry::Hyperbolic);
    let (checks, area) = hyperbolic_checks_with(mesh, &u.ricci.lengths, flow_tol, known);
    report.checks.extend(checks);
    report.measure("area", area, "hyperbolic area of the cut surface");
    report.measure("boundary_loops", mesh.boundary_loops().len() as f64, "boundary loops of the cut surface");
    report.push_stage(u.report.clone());
    report.lenient = policy == CheckPolicy::Lenient;
    let out = (u, report.clone());
    report.gate(out, policy).map_err(LandmarkCutError::CheckFailed)
}
