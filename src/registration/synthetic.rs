//! Landmarked registration pairs with a known answer (deterministic): a disk surface (the
//! project uses `face.off`) and a smooth non-rigid deformation of it — a bend and an
//! anisotropic stretch, same connectivity, so **the vertex index is the ground-truth
//! correspondence** — with landmark curves on both in the landmark file format
//! ([`crate::topology::landmarks`]).
//!
//! * [`landmarked_pair`] with `displacement = 0`: the target's curves are the source's (same
//!   vertex ids), so the true map sends every landmark onto its partner.
//! * `displacement > 0` (the harder variant): on the target, each curve is moved along the
//!   surface — its end points rotated about the disk centre by `±displacement` radians
//!   (alternating signs, so neighbouring curves are pulled apart in opposite directions) in the
//!   target's own disk map, and re-traced as a shortest edge path. The landmark-constrained
//!   Euclidean map must then drag the regions between the curves across each other, and it
//!   folds (the dissertation's point, §4.4.6 and Fig. 24).
//!
//! Curves are shortest edge paths (Dijkstra in 3D lengths) between two interior vertices
//! nearest to chosen points of the surface's disk harmonic map (radius ~0.5, at three
//! asymmetric angles so that no rotation of the disk permutes them), avoiding the boundary and
//! every earlier curve (vertex-disjoint, never touching the boundary, simple by construction).
use crate::maps::harmonic::{disk_harmonic_map, DiskMapOptions};
use crate::metric::EdgeLengths;
use crate::report::CheckPolicy;
use crate::topology::landmarks::{format_landmarks, validate_landmarks, Landmark, LandmarkKind};
use crate::{HalfEdgeMesh, Mesh, VertexId};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use thiserror::Error;

/// Why a pair could not be generated.
#[derive(Debug, Error)]
pub enum SyntheticError {
    /// The base mesh is not a topological disk, or a library step failed.
    #[error("landmarked pair: {0}")]
    Input(String),
    /// No interior path joins two chosen end points without touching an earlier curve.
    #[error("landmarked pair: curve {curve}: no interior path from vertex {from} to vertex {to} avoiding the boundary and the other curves")]
    NoPath {
        /// Index of the curve.
        curve: usize,
        /// Start vertex.
        from: usize,
        /// End vertex.
        to: usize,
    },
}

/// Parameters of [`landmarked_pair`].
#[derive(Debug, Clone, PartialEq)]
pub struct PairParams {
    /// Bend: the surface is wrapped around a cylinder whose axis is parallel to the second
    /// principal direction; the total bending angle across the first direction, radians.
    pub bend: f64,
    /// Anisotropic stretch factors along the first and second principal directions (the
    /// third is scaled by their geometric mean's inverse, a volume-like normalisation).
    pub stretch: [f64; 2],
    /// Number of landmark curves (1 ..= 3).
    pub curves: usize,
    /// Rotation (radians) of the target curves' end points about the disk centre, alternating
    /// in sign; 0 = the ground-truth landmarks.
    pub displacement: f64,
}

impl Default for PairParams {
    fn default() -> Self {
        PairParams { bend: 1.2, stretch: [1.35, 0.8], curves: 3, displacement: 0.0 }
    }
}

/// A generated pair: meshes with the same connectivity (vertex index = true correspondence)
/// and paired landmark curves (same order, named `c0`, `c1`, …).
#[derive(Debug, Clone)]
pub struct LandmarkedPair {
    /// The base surface.
    pub source: Mesh,
    /// Its deformation.
    pub target: Mesh,
    /// Curves on the source.
    pub landmarks_src: Vec<Landmark>,
    /// Curves on the target (the same vertex paths unless `displacement > 0`).
    pub landmarks_tgt: Vec<Landmark>,
}

impl LandmarkedPair {
    /// The two landmark files' texts (source, target).
    pub fn landmark_texts(&self) -> Result<(String, String), SyntheticError> {
        let f = |l: &[Landmark]| format_landmarks(l).map_err(|e| SyntheticError::Input(e.to_string()));
        Ok((f(&self.landmarks_src)?, f(&self.landmarks_tgt)?))
    }

    /// Write `source.off`, `target.off`, `landmarks_src.txt`, `landmarks_tgt.txt` into `dir`.
    pub fn write(&self, dir: &std::path::Path) -> Result<(), SyntheticError> {
        let io = |e: &dyn std::fmt::Display| SyntheticError::Input(format!("{}: {e}", dir.display()));
        std::fs::create_dir_all(dir).map_err(|e| io(&e))?;
        crate::mesh::io::write(&dir.join("source.off"), &self.source, None).map_err(|e| io(&e))?;
        crate::mesh::io::write(&dir.join("target.off"), &self.target, None).map_err(|e| io(&e))?;
        let (a, b) = self.landmark_texts()?;
        std::fs::write(dir.join("landmarks_src.txt"), a).map_err(|e| io(&e))?;
        std::fs::write(dir.join("landmarks_tgt.txt"), b).map_err(|e| io(&e))?;
        Ok(())
    }
}

/// The bend + anisotropic stretch of [`PairParams`] applied to `positions` (a smooth map of
/// ℝ³, so the deformed mesh is an embedded surface when the bend is below π).
pub fn deform(positions: &[[f64; 3]], bend: f64, stretch: [f64; 2]) -> Vec<[f64; 3]> {
    let n = positions.len().max(1) as f64;
    let mut c = [0.0; 3];
    for p in positions {
        for k in 0..3 {
            c[k] += p[k] / n;
        }
    }
    // principal frame of the point cloud (covariance eigenvectors by Jacobi sweeps)
    let mut a = [[0.0f64; 3]; 3];
    for p in positions {
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += d[i] * d[j] / n;
            }
        }
    }
    let (vals, vecs) = jacobi3(a);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| vals[j].total_cmp(&vals[i]));
    let axis = |k: usize| [vecs[0][order[k]], vecs[1][order[k]], vecs[2][order[k]]];
    let (e0, e1, e2) = (axis(0), axis(1), axis(2));
    let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let half_width = positions.iter().map(|p| dot([p[0] - c[0], p[1] - c[1], p[2] - c[2]], e0).abs()).fold(0.0, f64::max).max(1e-300);
    let s2 = 1.0 / (stretch[0] * stretch[1]).sqrt();
    positions
        .iter()
        .map(|p| {
            let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
            let (x, y, z) = (dot(d, e0) * stretch[0], dot(d, e1) * stretch[1], dot(d, e2) * s2);
            // wrap x around a cylinder of radius r (axis along e1): total angle `bend`
            let (x2, z2) = if bend.abs() > 1e-12 {
                let r = half_width * stretch[0] / (0.5 * bend);
                let phi = x / r;
                ((r - z) * phi.sin(), r - (r - z) * phi.cos())
            } else {
                (x, z)
            };
            [0, 1, 2].map(|k| c[k] + x2 * e0[k] + y * e1[k] + z2 * e2[k])
        })
        .collect()
}

/// Eigen-decomposition of a symmetric 3×3 matrix (cyclic Jacobi): eigenvalues and the
/// eigenvectors as columns.
fn jacobi3(mut a: [[f64; 3]; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off < 1e-300 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let (cs, sn) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = cs * akp - sn * akq;
                a[k][q] = sn * akp + cs * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = cs * apk - sn * aqk;
                a[q][k] = sn * apk + cs * aqk;
            }
            for k in 0..3 {
                let (vkp, vkq) = (v[k][p], v[k][q]);
                v[k][p] = cs * vkp - sn * vkq;
                v[k][q] = sn * vkp + cs * vkq;
            }
        }
    }
    ([a[0][0], a[1][1], a[2][2]], v)
}

/// End points of curve `k` in the disk: radius, angle of the first end, angular extent.
const CURVES: [(f64, f64, f64); 3] = [(0.5, 0.3, 0.55), (0.45, 2.3, 0.45), (0.55, 4.1, 0.65)];

fn nearest_interior(he: &HalfEdgeMesh, uv: &[[f64; 2]], p: [f64; 2], taken: &[bool]) -> Option<usize> {
    (0..uv.len())
        .filter(|&v| !taken[v] && !he.is_boundary_vertex(VertexId::from_idx(v)))
        .min_by(|&a, &b| {
            let d = |v: usize| (uv[v][0] - p[0]).powi(2) + (uv[v][1] - p[1]).powi(2);
            d(a).total_cmp(&d(b)).then(a.cmp(&b))
        })
}

#[derive(PartialEq)]
struct Item(f64, usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Shortest edge path `from → to` through interior vertices not in `blocked`.
fn shortest_path(he: &HalfEdgeMesh, lengths: &EdgeLengths, from: usize, to: usize, blocked: &[bool]) -> Option<Vec<usize>> {
    let n = he.n_vertices();
    let mut dist = vec![f64::INFINITY; n];
    let mut prev = vec![usize::MAX; n];
    let mut heap = BinaryHeap::new();
    dist[from] = 0.0;
    heap.push(Item(0.0, from));
    while let Some(Item(d, v)) = heap.pop() {
        if d > dist[v] {
            continue;
        }
        if v == to {
            break;
        }
        for h in he.outgoing(VertexId::from_idx(v)) {
            let w = he.head(h).idx();
            if blocked[w] || he.is_boundary_vertex(VertexId::from_idx(w)) {
                continue;
            }
            let nd = d + lengths.get(he.edge(h));
            if nd < dist[w] {
                dist[w] = nd;
                prev[w] = v;
                heap.push(Item(nd, w));
            }
        }
    }
    if !dist[to].is_finite() {
        return None;
    }
    let mut path = vec![to];
    while *path.last()? != from {
        path.push(prev[*path.last()?]);
    }
    path.reverse();
    Some(path)
}

/// Trace `count` curves in the disk map `uv` of `he`, curve `k` with its angles shifted by
/// `shift(k)`; a curve blocks its vertices and their neighbours for the later ones.
fn trace_curves(
    he: &HalfEdgeMesh,
    lengths: &EdgeLengths,
    uv: &[[f64; 2]],
    count: usize,
    shift: impl Fn(usize) -> f64,
) -> Result<Vec<Landmark>, SyntheticError> {
    let mut blocked = vec![false; he.n_vertices()];
    let mut out = Vec::new();
    for (k, &(r, a0, da)) in CURVES.iter().take(count).enumerate() {
        let a = a0 + shift(k);
        let p = [r * a.cos(), r * a.sin()];
        let q = [r * (a + da).cos(), r * (a + da).sin()];
        let from = nearest_interior(he, uv, p, &blocked).ok_or_else(|| SyntheticError::Input("no free interior vertex".into()))?;
        let to = nearest_interior(he, uv, q, &blocked).ok_or_else(|| SyntheticError::Input("no free interior vertex".into()))?;
        let path = shortest_path(he, lengths, from, to, &blocked).ok_or(SyntheticError::NoPath { curve: k, from, to })?;
        if path.len() < 3 {
            return Err(SyntheticError::NoPath { curve: k, from, to });
        }
        for &v in &path {
            blocked[v] = true;
            for w in he.neighbors(VertexId::from_idx(v)) {
                blocked[w.idx()] = true;
            }
        }
        out.push(Landmark {
            name: Some(format!("c{k}")),
            kind: LandmarkKind::Slit,
            vertices: path.into_iter().map(VertexId::from_idx).collect(),
            line: k + 1,
        });
    }
    Ok(out)
}

/// A landmarked pair from the disk `base` (see the module doc). Deterministic.
pub fn landmarked_pair(base: &Mesh, params: &PairParams) -> Result<LandmarkedPair, SyntheticError> {
    let inp = |e: &dyn std::fmt::Display| SyntheticError::Input(e.to_string());
    if !(1..=3).contains(&params.curves) {
        return Err(SyntheticError::Input(format!("{} curves requested; 1 to 3 are generated", params.curves)));
    }
    if !(params.bend.is_finite() && params.bend.abs() < 3.0 && params.stretch.iter().all(|s| s.is_finite() && *s > 0.0) && params.displacement.is_finite()) {
        return Err(SyntheticError::Input(format!("invalid deformation parameters {params:?}")));
    }
    let he = HalfEdgeMesh::new(base).map_err(|e| inp(&e))?;
    let lengths = EdgeLengths::from_positions(&he, base.positions()).map_err(|e| inp(&e))?;
    let opts = DiskMapOptions { policy: CheckPolicy::Gate, ..Default::default() };
    let (dm, _) = disk_harmonic_map(&he, &lengths, &opts).map_err(|e| inp(&e))?;
    let landmarks_src = trace_curves(&he, &lengths, &dm.uv, params.curves, |_| 0.0)?;
    let target = Mesh::new(deform(base.positions(), params.bend, params.stretch), base.triangles().to_vec()).map_err(|e| inp(&e))?;
    let landmarks_tgt = if params.displacement == 0.0 {
        landmarks_src.clone()
    } else {
        let het = HalfEdgeMesh::new(&target).map_err(|e| inp(&e))?;
        let lt = EdgeLengths::from_positions(&het, target.positions()).map_err(|e| inp(&e))?;
        let (dt, _) = disk_harmonic_map(&het, &lt, &opts).map_err(|e| inp(&e))?;
        let d = params.displacement;
        let l = trace_curves(&het, &lt, &dt.uv, params.curves, |k| if k % 2 == 0 { d } else { -d })?;
        validate_landmarks(&l, &het).map_err(|e| inp(&e))?;
        l
    };
    validate_landmarks(&landmarks_src, &he).map_err(|e| inp(&e))?;
    Ok(LandmarkedPair { source: base.clone(), target, landmarks_src, landmarks_tgt })
}
