//! The flattened colon (dissertation Fig. 53–55): the rectangle shaded from the 3D normals,
//! so folds and polyps show as relief, with marked faces (the removed handle regions) tinted.
use super::Rgb;

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        [0.0, 0.0, 0.0]
    }
}

/// Per-face colours: Lambert-like relief shading `dot(n_f, n̄)` of each face normal `n_f`
/// against its smoothed neighbourhood normal `n̄` (vertex normals averaged over
/// `smoothing` rings), so the shading shows the bumps (polyps, folds) and not the tube's
/// curvature; faces with `marked[f]` are tinted red. `triangles`/`positions` are the 3D mesh.
pub fn relief_colors(positions: &[[f64; 3]], triangles: &[[u32; 3]], marked: &[bool], smoothing: usize) -> Vec<Rgb> {
    let nv = positions.len();
    let fnorm: Vec<[f64; 3]> = triangles
        .iter()
        .map(|t| {
            let p = t.map(|i| positions[i as usize]);
            let a = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
            let b = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
            unit([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
        })
        .collect();
    let mut vn = vec![[0.0; 3]; nv];
    for (t, n) in triangles.iter().zip(&fnorm) {
        for &v in t {
            for k in 0..3 {
                vn[v as usize][k] += n[k];
            }
        }
    }
    for _ in 0..smoothing {
        let mut next = vec![[0.0; 3]; nv];
        for t in triangles {
            let s = [0, 1, 2].map(|k| vn[t[0] as usize][k] + vn[t[1] as usize][k] + vn[t[2] as usize][k]);
            for &v in t {
                for k in 0..3 {
                    next[v as usize][k] += s[k];
                }
            }
        }
        vn = next.into_iter().map(unit).collect();
    }
    triangles
        .iter()
        .zip(&fnorm)
        .enumerate()
        .map(|(f, (t, n))| {
            let m = unit([0, 1, 2].map(|k| vn[t[0] as usize][k] + vn[t[1] as usize][k] + vn[t[2] as usize][k]));
            let d = (n[0] * m[0] + n[1] * m[1] + n[2] * m[2]).clamp(0.0, 1.0);
            let s = 0.2 + 0.8 * d.powi(8);
            if marked.get(f).copied().unwrap_or(false) {
                [(255.0 * s.max(0.6)) as u8, (60.0 * s) as u8, (60.0 * s) as u8]
            } else {
                [(235.0 * s) as u8, (190.0 * s) as u8, (170.0 * s) as u8]
            }
        })
        .collect()
}
