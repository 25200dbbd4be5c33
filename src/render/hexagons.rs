//! Picture of a pants decomposition: the surface coloured by pants with the cutting geodesics
//! (left), the right-angled hexagons in the Poincaré disk (middle, sides drawn as geodesic
//! arcs) and in the Klein model (right, straight polygons). Plain data in.
use super::png::{Canvas, View};
use super::{colormap, Rgb};

/// One hexagon to draw: Poincaré and Klein vertices and the index of its pants (colour).
#[derive(Debug, Clone, Copy)]
pub struct HexagonPicture {
    /// Poincaré-disk vertices.
    pub poincare: [[f64; 2]; 6],
    /// Klein-model vertices.
    pub klein: [[f64; 2]; 6],
    /// Pants index (selects the colour).
    pub pants: usize,
}

/// Colour of pants `p` of `n`.
pub fn pants_color(p: usize, n: usize) -> Rgb {
    colormap(if n <= 1 { 0.5 } else { 0.1 + 0.8 * p as f64 / (n - 1) as f64 })
}

fn cmul(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]]
}
fn cdiv(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let d = b[0] * b[0] + b[1] * b[1];
    [(a[0] * b[0] + a[1] * b[1]) / d, (a[1] * b[0] - a[0] * b[1]) / d]
}
/// Point at fraction `s` of the Poincaré geodesic segment `z → w`.
fn geodesic_point(z: [f64; 2], w: [f64; 2], s: f64) -> [f64; 2] {
    let zc = [z[0], -z[1]];
    let one = [1.0, 0.0];
    let u = cdiv([w[0] - z[0], w[1] - z[1]], [one[0] - cmul(zc, w)[0], -cmul(zc, w)[1]]);
    let r = (u[0] * u[0] + u[1] * u[1]).sqrt();
    if !(r > 0.0 && r < 1.0) {
        return z;
    }
    let t = (s * r.atanh()).tanh() / r;
    let v = [u[0] * t, u[1] * t];
    let num = [v[0] + z[0], v[1] + z[1]];
    let zv = cmul(zc, v);
    cdiv(num, [1.0 + zv[0], zv[1]])
}

/// Draw the picture (`3·size × size` pixels). `face_pants` gives each triangle's pants,
/// `curves` the cutting geodesics as closed 3D polylines.
pub fn pants_picture(
    triangles: &[[u32; 3]],
    positions: &[[f64; 3]],
    face_pants: &[usize],
    n_pants: usize,
    curves: &[Vec<[f64; 3]>],
    hexagons: &[HexagonPicture],
    size: usize,
) -> Canvas {
    let mut cv = Canvas::new(3 * size, size, [255, 255, 255]);
    // left: the surface, orthographic view after a fixed rotation
    let rot = surface_view;
    let r: Vec<[f64; 3]> = positions.iter().map(|&p| rot(p)).collect();
    let pts: Vec<[f64; 2]> = r.iter().map(|p| [p[0], p[1]]).collect();
    if !pts.is_empty() {
        let view = View::fit_points(&pts, size, size, 10.0);
        for (f, t) in triangles.iter().enumerate() {
            let (Some(a), Some(b), Some(c)) = (r.get(t[0] as usize), r.get(t[1] as usize), r.get(t[2] as usize)) else { continue };
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if !(nn > 0.0) || n[2] <= 0.0 {
                continue;
            }
            let shade = 0.35 + 0.65 * (n[2] / nn);
            let base = pants_color(face_pants.get(f).copied().unwrap_or(0), n_pants);
            let col = base.map(|x| (x as f64 * shade) as u8);
            let p = [view.px([a[0], a[1]]), view.px([b[0], b[1]]), view.px([c[0], c[1]])];
            cv.fill_triangle(p, [-a[2], -b[2], -c[2]], col);
        }
        for cu in curves {
            for w in cu.windows(2) {
                let (a, b) = (rot(w[0]), rot(w[1]));
                cv.line(view.px([a[0], a[1]]), view.px([b[0], b[1]]), [200, 20, 20]);
            }
        }
    }
    // middle and right: the disks
    for (panel, klein) in [(1usize, false), (2usize, true)] {
        let view = View::fit([-1.0, -1.0], [1.0, 1.0], size, size, 10.0);
        let off = (panel * size) as f64;
        let px = |z: [f64; 2]| -> [f64; 2] {
            let p = view.px(z);
            [p[0] + off, p[1]]
        };
        unit_circle(&mut cv, &px);
        for h in hexagons {
            let col = pants_color(h.pants, n_pants);
            for k in 0..6 {
                let (a, b) = if klein { (h.klein[k], h.klein[(k + 1) % 6]) } else { (h.poincare[k], h.poincare[(k + 1) % 6]) };
                if klein {
                    cv.line(px(a), px(b), col);
                } else {
                    let m = 24;
                    for j in 0..m {
                        let p = geodesic_point(a, b, j as f64 / m as f64);
                        let q = geodesic_point(a, b, (j + 1) as f64 / m as f64);
                        cv.line(px(p), px(q), col);
                    }
                }
            }
        }
    }
    cv
}

/// The unit circle (the boundary of the Poincaré / Klein disk) in black, through the pixel map `px`.
pub(crate) fn unit_circle(cv: &mut Canvas, px: &dyn Fn([f64; 2]) -> [f64; 2]) {
    let n = 256;
    for i in 0..n {
        let (a0, a1) = (i as f64 * std::f64::consts::TAU / n as f64, (i + 1) as f64 * std::f64::consts::TAU / n as f64);
        cv.line(px([a0.cos(), a0.sin()]), px([a1.cos(), a1.sin()]), [0, 0, 0]);
    }
}

/// The fixed orthographic view of the surface panels (yaw 0.5, pitch 0.6 rad): a point
/// rotated so that its first two coordinates are the picture plane.
pub(super) fn surface_view(p: [f64; 3]) -> [f64; 3] {
    let (sy, cy) = 0.5f64.sin_cos();
    let (sp, cp) = 0.6f64.sin_cos();
    let x = cy * p[0] + sy * p[2];
    let z = -sy * p[0] + cy * p[2];
    [x, cp * p[1] - sp * z, sp * p[1] + cp * z]
}
