//! Shared by the registration tests: reading a shared mesh and the rigid motion + scale that
//! makes a "second pose" of it.
#![allow(dead_code)]
use conformal::Mesh;

pub fn read(p: &str) -> Mesh {
    conformal::mesh::io::read(std::path::Path::new(p)).expect("mesh")
}

/// Rotation about (1, 2, 3) by 0.7 rad, scale 2.5, translation (3, −1, 7).
pub fn moved(m: &Mesh) -> Mesh {
    let a = [1.0f64, 2.0, 3.0];
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let u = [a[0] / n, a[1] / n, a[2] / n];
    let (c, s) = (0.7f64.cos(), 0.7f64.sin());
    let rot = |p: [f64; 3]| -> [f64; 3] {
        let d = u[0] * p[0] + u[1] * p[1] + u[2] * p[2];
        let x = [u[1] * p[2] - u[2] * p[1], u[2] * p[0] - u[0] * p[2], u[0] * p[1] - u[1] * p[0]];
        [0, 1, 2].map(|k| p[k] * c + x[k] * s + u[k] * d * (1.0 - c))
    };
    let t = [3.0, -1.0, 7.0];
    let pos = m
        .positions()
        .iter()
        .map(|&p| {
            let r = rot(p);
            [0, 1, 2].map(|k| 2.5 * r[k] + t[k])
        })
        .collect();
    Mesh::new(pos, m.triangles().to_vec()).expect("mesh")
}

/// (median, 95th percentile) distance of each source vertex's image from its true partner
/// (same index), over the target's bounding-box diagonal.
pub fn truth_error(pair: &conformal::registration::synthetic::LandmarkedPair, r: &conformal::registration::Registration) -> (f64, f64) {
    let (tp, tt) = (pair.target.positions(), pair.target.triangles());
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in tp {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
    let mut e: Vec<f64> = (0..tp.len())
        .map(|v| {
            let (t, b) = (tt[r.map.target_face[v] as usize], r.map.barycentric[v]);
            let q: Vec<f64> = (0..3).map(|i| b[0] * tp[t[0] as usize][i] + b[1] * tp[t[1] as usize][i] + b[2] * tp[t[2] as usize][i]).collect();
            ((q[0] - tp[v][0]).powi(2) + (q[1] - tp[v][1]).powi(2) + (q[2] - tp[v][2]).powi(2)).sqrt() / diag
        })
        .collect();
    e.sort_by(f64::total_cmp);
    (e[e.len() / 2], e[(e.len() - 1) * 95 / 100])
}

/// The unit disk `generate::disk(24)` (1801 vertices) with 20 slits of 4 vertices on five
/// rings (rings 5, 9, 13, 17, 21 carry 2, 3, 4, 5, 6 slits), cut open along them, and the cut
/// surface's Euclidean lengths.
pub fn slit_disk_cut() -> (conformal::topology::landmark_cut::LandmarkCut, conformal::metric::EdgeLengths) {
    use conformal::topology::landmarks::{Landmark, LandmarkKind};
    use conformal::VertexId;
    let m = conformal::mesh::generate::disk(24).unwrap();
    let h = conformal::HalfEdgeMesh::new(&m).unwrap();
    let mut lms = vec![];
    for (ri, &(k, c)) in [(5usize, 2usize), (9, 3), (13, 4), (17, 5), (21, 6)].iter().enumerate() {
        let (n, start) = (6 * k, 1 + 3 * k * (k - 1));
        for i in 0..c {
            let j0 = (i * n / c + ri * n / 7) % n;
            let vertices: Vec<VertexId> = (0..4).map(|t| VertexId::from_idx(start + (j0 + t) % n)).collect();
            lms.push(Landmark { name: None, kind: LandmarkKind::Slit, vertices, line: lms.len() + 1 });
        }
    }
    let cut = conformal::topology::landmark_cut::cut_along_landmarks(&h, &lms).unwrap();
    let l0 = conformal::metric::EdgeLengths::from_positions(&h, m.positions()).unwrap();
    let l = cut.lengths(&l0).unwrap();
    (cut, l)
}
