//! Boundary conditions, normalisations and solve residuals of conformal and harmonic maps,
//! on plain data (points, vertex lists, weight triplets). They re-derive what an algorithm
//! promises about its output: the disk map puts the boundary on the unit circle, the
//! rectangle map puts each side on a line, the annulus and slit maps put every boundary on a
//! circle `|w| = const`, the sphere map is centred (`Σ A_i φ_i = 0`, §3.3), and a harmonic
//! map satisfies `Σ_j w_ij (f_j − f_i) = 0` at every free vertex (Eq. 4.8).
//!
//! Malformed input (an index out of range, a non-finite value) gives a failing check naming
//! the element, never a panic.
use crate::check::Check;
use crate::flips::{flip_report, ExpectedOrientation};
use crate::gauss_bonnet::heron_area;
use crate::{failed, finite_or_unbounded, neumaier_sum, worse};

fn point<const N: usize>(points: &[[f64; N]], v: u32) -> Option<[f64; N]> {
    points.get(v as usize).copied().filter(|p| p.iter().all(|x| x.is_finite()))
}

/// `max_{v ∈ vertices} | |p_v − center| − radius |` against `tolerance` (units of the map).
pub fn on_circle(name: &str, points: &[[f64; 2]], vertices: &[u32], center: [f64; 2], radius: f64, tolerance: f64) -> Check {
    let (mut worst, mut at) = (0.0f64, None);
    for &v in vertices {
        let Some(p) = point(points, v) else {
            return failed(name, tolerance, format!("vertex {v}: missing or non-finite point"));
        };
        let d = ((p[0] - center[0]).hypot(p[1] - center[1]) - radius).abs();
        if worse(d, worst) || at.is_none() {
            worst = d;
            at = Some(v);
        }
    }
    Check::at_most(
        name,
        finite_or_unbounded(worst),
        tolerance,
        format!("max ||p - c| - r| over {} vertices (c = {center:?}, r = {radius}), worst vertex {at:?}", vertices.len()),
    )
}

/// `max_{v ∈ vertices} |p_v[axis] − value|` (a side of a rectangle on the line
/// `x = value` (`axis = 0`) or `y = value` (`axis = 1`)), against `tolerance`.
pub fn on_line(name: &str, points: &[[f64; 2]], vertices: &[u32], axis: usize, value: f64, tolerance: f64) -> Check {
    if axis > 1 {
        return failed(name, tolerance, format!("axis {axis} is not 0 or 1"));
    }
    let (mut worst, mut at) = (0.0f64, None);
    for &v in vertices {
        let Some(p) = point(points, v) else {
            return failed(name, tolerance, format!("vertex {v}: missing or non-finite point"));
        };
        let d = (p[axis] - value).abs();
        if worse(d, worst) || at.is_none() {
            worst = d;
            at = Some(v);
        }
    }
    let coord = if axis == 0 { "x" } else { "y" };
    Check::at_most(
        name,
        finite_or_unbounded(worst),
        tolerance,
        format!("max |{coord} - {value}| over {} vertices, worst vertex {at:?}", vertices.len()),
    )
}

/// Every loop on a circle about the origin: `max_loops (max |w| − min |w|) / mean |w|`
/// (dimensionless) against `tolerance`. The loops are vertex lists.
pub fn radius_spread(name: &str, points: &[[f64; 2]], loops: &[Vec<u32>], tolerance: f64) -> Check {
    let (mut worst, mut at) = (0.0f64, None);
    for (k, lp) in loops.iter().enumerate() {
        if lp.is_empty() {
            return failed(name, tolerance, format!("loop {k} is empty"));
        }
        let mut r = Vec::with_capacity(lp.len());
        for &v in lp {
            let Some(p) = point(points, v) else {
                return failed(name, tolerance, format!("loop {k}, vertex {v}: missing or non-finite point"));
            };
            r.push(p[0].hypot(p[1]));
        }
        let mean = neumaier_sum(r.iter().copied()) / r.len() as f64;
        let (lo, hi) = r.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let s = (hi - lo) / mean;
        if worse(s, worst) || at.is_none() {
            worst = s;
            at = Some(k);
        }
    }
    Check::at_most(
        name,
        finite_or_unbounded(worst),
        tolerance,
        format!("max over {} loops of (max |w| - min |w|)/mean |w|, worst loop {at:?}", loops.len()),
    )
}

/// `mass_center`: `|Σ_i A_i φ_i| / Σ_i A_i` with the barycentric vertex areas
/// `A_i = ⅓ Σ_{f ∋ i} A_f` of the source (Heron areas of `face_lengths`), the §3.3
/// normalisation `∫_S φ ds = 0` of a map `φ` to the sphere, against `tolerance`.
pub fn mass_center(triangles: &[[u32; 3]], face_lengths: &[[f64; 3]], points: &[[f64; 3]], tolerance: f64) -> Check {
    let name = "mass_center";
    if triangles.len() != face_lengths.len() {
        return failed(name, tolerance, format!("{} face lengths for {} triangles", face_lengths.len(), triangles.len()));
    }
    let mut area = vec![0.0f64; points.len()];
    for (f, (t, l)) in triangles.iter().zip(face_lengths).enumerate() {
        let Some(a) = heron_area(*l) else {
            return failed(name, tolerance, format!("face {f}: side lengths {l:?} are not a triangle"));
        };
        for &v in t {
            match area.get_mut(v as usize) {
                Some(x) => *x += a / 3.0,
                None => return failed(name, tolerance, format!("face {f}: vertex {v} out of range ({} points)", points.len())),
            }
        }
    }
    let total = neumaier_sum(area.iter().copied());
    let mut c = [0.0f64; 3];
    for (i, (p, a)) in points.iter().zip(&area).enumerate() {
        if *a == 0.0 {
            continue;
        }
        if !p.iter().all(|x| x.is_finite()) {
            return failed(name, tolerance, format!("point {i} is not finite"));
        }
        for k in 0..3 {
            c[k] += a * p[k];
        }
    }
    let value = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt() / total;
    Check::at_most(
        name,
        finite_or_unbounded(value),
        tolerance,
        format!("|sum A_i phi_i| / sum A_i, mass centre ({:.3e}, {:.3e}, {:.3e})", c[0] / total, c[1] / total, c[2] / total),
    )
}

/// `max_ij |M_ij − δ_ij|` of a square matrix against `tolerance`.
pub fn identity_error(name: &str, m: &[Vec<f64>], tolerance: f64) -> Check {
    let n = m.len();
    let mut worst = 0.0f64;
    let mut at = (0, 0);
    for (i, row) in m.iter().enumerate() {
        if row.len() != n {
            return failed(name, tolerance, format!("row {i} has {} entries, the matrix is {n} x {n}", row.len()));
        }
        for (j, x) in row.iter().enumerate() {
            let d = (x - if i == j { 1.0 } else { 0.0 }).abs();
            if worse(d, worst) {
                worst = d;
                at = (i, j);
            }
        }
    }
    Check::at_most(name, finite_or_unbounded(worst), tolerance, format!("max |M - I| over a {n} x {n} matrix at {at:?}"))
}

/// The residual of a discrete harmonic (Dirichlet or mixed Dirichlet/Neumann) problem
/// (Eq. 4.8): with the directed weights `(i, j, w_ij)` (row `i`; any weights, symmetric or
/// not) the value is `max_{free i} |Σ_j w_ij (f_j − f_i)| / max_i Σ_j |w_ij (f_j − f_i)|`,
/// relative to the largest row scale, for every function of `values` (one value per vertex;
/// `fixed[i]` marks the Dirichlet vertices, every other vertex is free). 0 when there is no
/// free vertex or every `f` is constant.
pub fn dirichlet_residual(name: &str, weights: &[(u32, u32, f64)], values: &[Vec<f64>], fixed: &[bool], tolerance: f64) -> Check {
    let n = fixed.len();
    let mut worst = 0.0f64;
    let mut at = None;
    for (c, f) in values.iter().enumerate() {
        if f.len() != n {
            return failed(name, tolerance, format!("function {c} has {} values for {n} vertices", f.len()));
        }
        if let Some(v) = f.iter().position(|x| !x.is_finite()) {
            return failed(name, tolerance, format!("function {c}: value at vertex {v} is {}", f[v]));
        }
        let (mut r, mut s) = (vec![0.0f64; n], vec![0.0f64; n]);
        for (k, &(i, j, w)) in weights.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            if i >= n || j >= n || !w.is_finite() {
                return failed(name, tolerance, format!("weight {k} ({i}, {j}, {w}) is out of range or not finite"));
            }
            let t = w * (f[j] - f[i]);
            r[i] += t;
            s[i] += t.abs();
        }
        let scale = s.iter().fold(0.0f64, |m, x| m.max(*x));
        if scale == 0.0 {
            continue;
        }
        for i in (0..n).filter(|&i| !fixed[i]) {
            let d = r[i].abs() / scale;
            if worse(d, worst) {
                worst = d;
                at = Some((c, i));
            }
        }
    }
    Check::at_most(
        name,
        finite_or_unbounded(worst),
        tolerance,
        format!(
            "max |sum_j w_ij (f_j - f_i)| at free vertices / largest row scale, {} functions, worst (function, vertex) {at:?}",
            values.len()
        ),
    )
}

/// `flips` of a planar map (exact, [`crate::flips::flip_report`], counter-clockwise
/// reference) where the zero-area faces listed in `allowed_zero_area` do not count (e.g. the
/// "ears" of a rectangle map: faces with all three corners on one straight side, which no
/// straight-sided map avoids). Value: flipped + invalid + other zero-area faces; tolerance 0.
pub fn flips_allowing(triangles: &[[u32; 3]], uv: &[[f64; 2]], allowed_zero_area: &[usize]) -> Check {
    let fr = flip_report(triangles, uv, ExpectedOrientation::CounterClockwise);
    let mut allowed = vec![false; triangles.len()];
    for &f in allowed_zero_area {
        if let Some(a) = allowed.get_mut(f) {
            *a = true;
        }
    }
    let other_zero = fr.zero_area_faces.iter().filter(|&&f| !allowed[f]).count();
    let bad = fr.flipped + fr.invalid + other_zero;
    let mut c = fr.check();
    c.value = bad as f64;
    c.pass = bad == 0;
    c.tolerance = 0.0;
    c.detail.push_str(&format!(
        "; {} zero-area faces allowed (all corners on one straight side)",
        fr.zero_area - other_zero
    ));
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_line_spread_and_malformed_input() {
        let p = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.5, 0.0]];
        assert!(on_circle("c", &p, &[0, 1, 2], [0.0, 0.0], 1.0, 1e-15).pass);
        let c = on_circle("c", &p, &[0, 1, 3], [0.0, 0.0], 1.0, 1e-12);
        assert!(!c.pass && (c.value - 0.5).abs() < 1e-15 && c.detail.contains("Some(3)"), "{c:?}");
        assert!(!on_circle("c", &p, &[7], [0.0, 0.0], 1.0, 1.0).pass);
        assert!(on_line("l", &p, &[0, 2, 3], 1, 0.0, 0.0).pass && !on_line("l", &p, &[1], 1, 0.0, 0.5).pass);
        assert!(radius_spread("s", &p, &[vec![0, 1, 2], vec![3]], 1e-15).pass);
        assert!(!radius_spread("s", &p, &[vec![0, 3]], 1e-3).pass);
    }

    #[test]
    fn mass_center_of_an_octahedron_and_of_a_moved_one() {
        let p = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
        let t = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4], [1, 0, 5], [2, 1, 5], [3, 2, 5], [0, 3, 5]];
        let l = [[2f64.sqrt(); 3]; 8];
        assert!(mass_center(&t, &l, &p, 1e-15).pass);
        let mut q = p;
        q[5] = [0.0, 0.0, 1.0];
        let c = mass_center(&t, &l, &q, 1e-3);
        assert!(!c.pass && (c.value - 1.0 / 3.0).abs() < 1e-12, "{c:?}");
        assert!(!mass_center(&[[0, 1, 9]], &[[1.0; 3]], &p, 1.0).pass);
    }

    #[test]
    fn residual_identity_and_ears() {
        // path 0 - 1 - 2 with unit weights: f = (0, 1, 2) is harmonic at 1, (0, 2, 2) is not
        let w = [(0, 1, 1.0), (1, 0, 1.0), (1, 2, 1.0), (2, 1, 1.0)];
        let fixed = [true, false, true];
        assert!(dirichlet_residual("r", &w, &[vec![0.0, 1.0, 2.0]], &fixed, 1e-15).pass);
        let c = dirichlet_residual("r", &w, &[vec![0.0, 2.0, 2.0]], &fixed, 1e-3);
        assert!(!c.pass && (c.value - 1.0).abs() < 1e-15, "{c:?}");
        assert!(!dirichlet_residual("r", &[(0, 5, 1.0)], &[vec![0.0; 3]], &fixed, 1.0).pass);
        assert!(identity_error("i", &[vec![1.0, 0.0], vec![0.0, 1.0]], 0.0).pass);
        assert!(!identity_error("i", &[vec![1.0, 1e-6], vec![0.0, 1.0]], 1e-9).pass);
        assert!(!identity_error("i", &[vec![1.0, 0.0]], 1.0).pass, "not square");
        let uv = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]];
        let tris = [[0, 1, 2], [0, 1, 3]];
        assert!(flips_allowing(&tris, &uv, &[0]).pass);
        assert!(!flips_allowing(&tris, &uv, &[]).pass);
    }
}
