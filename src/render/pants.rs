//! Picture of a pants decomposition cut into hexagon meshes (issue 11 Deliver 5): the surface
//! coloured by hexagon with the cutting geodesics (red) and the seams (blue) drawn (left),
//! and the hexagon meshes laid out in the Poincaré disk (middle) and the Klein model (right),
//! faces filled in their hexagon's colour with their edges darkened. Plain data in.
use super::png::{Canvas, View};
use super::{colormap, Rgb};

/// One hexagon mesh to draw.
#[derive(Debug, Clone, Copy)]
pub struct HexagonMeshPicture<'a> {
    /// Triangles over this mesh's vertices.
    pub triangles: &'a [[u32; 3]],
    /// 3D positions (may be empty: the surface panel then skips it).
    pub positions: &'a [[f64; 3]],
    /// Poincaré-disk layout per vertex.
    pub poincare: &'a [[f64; 2]],
    /// Klein-model layout per vertex.
    pub klein: &'a [[f64; 2]],
}

/// Colour of hexagon `h` of `n`.
pub fn hexagon_color(h: usize, n: usize) -> Rgb {
    colormap(if n <= 1 { 0.5 } else { 0.05 + 0.9 * h as f64 / (n - 1) as f64 })
}

/// Draw the picture (`3·size × size` pixels): `meshes` in order (hexagon `i` gets colour `i`),
/// `curves` the cutting geodesics and `seams` the seams as 3D polylines.
pub fn hexagon_meshes_picture(meshes: &[HexagonMeshPicture], curves: &[Vec<[f64; 3]>], seams: &[Vec<[f64; 3]>], size: usize) -> Canvas {
    let mut cv = Canvas::new(3 * size, size, [255, 255, 255]);
    let n = meshes.len();
    let rot = super::hexagons::surface_view;
    let all: Vec<[f64; 2]> = meshes.iter().flat_map(|m| m.positions.iter().map(|&p| rot(p)).map(|r| [r[0], r[1]])).collect();
    if !all.is_empty() {
        let view = View::fit_points(&all, size, size, 10.0);
        for (i, m) in meshes.iter().enumerate() {
            let r: Vec<[f64; 3]> = m.positions.iter().map(|&p| rot(p)).collect();
            for t in m.triangles {
                let (Some(a), Some(b), Some(c)) = (r.get(t[0] as usize), r.get(t[1] as usize), r.get(t[2] as usize)) else { continue };
                let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                let nz = u[0] * v[1] - u[1] * v[0];
                let nn = ((u[1] * v[2] - u[2] * v[1]).powi(2) + (u[2] * v[0] - u[0] * v[2]).powi(2) + nz * nz).sqrt();
                if !(nn > 0.0) || nz <= 0.0 {
                    continue;
                }
                let shade = 0.35 + 0.65 * (nz / nn);
                let col = hexagon_color(i, n).map(|x| (x as f64 * shade) as u8);
                cv.fill_triangle([view.px([a[0], a[1]]), view.px([b[0], b[1]]), view.px([c[0], c[1]])], [-a[2], -b[2], -c[2]], col);
            }
        }
        for (lines, col) in [(curves, [200u8, 20, 20]), (seams, [20u8, 40, 220])] {
            for cu in lines {
                for w in cu.windows(2) {
                    let (a, b) = (rot(w[0]), rot(w[1]));
                    cv.line(view.px([a[0], a[1]]), view.px([b[0], b[1]]), col);
                }
            }
        }
    }
    for (panel, klein) in [(1usize, false), (2usize, true)] {
        let view = View::fit([-1.0, -1.0], [1.0, 1.0], size, size, 10.0);
        let off = (panel * size) as f64;
        let px = |z: [f64; 2]| -> [f64; 2] {
            let p = view.px(z);
            [p[0] + off, p[1]]
        };
        super::hexagons::unit_circle(&mut cv, &px);
        for (i, m) in meshes.iter().enumerate() {
            let pts = if klein { m.klein } else { m.poincare };
            let col = hexagon_color(i, n);
            let dark = col.map(|x| (x as f64 * 0.6) as u8);
            for t in m.triangles {
                let (Some(&a), Some(&b), Some(&c)) = (pts.get(t[0] as usize), pts.get(t[1] as usize), pts.get(t[2] as usize)) else { continue };
                cv.fill_triangle([px(a), px(b), px(c)], [0.0, 0.0, 0.0], col);
                cv.line(px(a), px(b), dark);
                cv.line(px(b), px(c), dark);
                cv.line(px(c), px(a), dark);
            }
        }
    }
    cv
}
