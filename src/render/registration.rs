//! Pictures of a registration (issue 12): the source with a checkerboard of its own
//! coordinates ([`checker_colors`] of a 2D parameterisation, [`checker_colors_3d`] of its 3D
//! positions) beside the target textured through the map (every source triangle drawn at the
//! images of its corners on the target, with the same checkerboard), flipped faces in red
//! ([`registration_picture`]; [`comparison_picture`] stacks one such row per method, each
//! labelled); the per-face flip marks of a map without a chart of its own ([`image_flips`]);
//! and the area-distortion histograms of one or more methods.
use super::png::{Canvas, View};
use super::Rgb;

/// Colour of a flipped (or zero-area) face.
pub const FLIPPED: Rgb = [220, 30, 30];

/// The two checkerboard colours (light, dark).
pub const CHECKER: [Rgb; 2] = [[245, 200, 90], [60, 90, 160]];

/// Colour of a face whose checker cell is undefined (non-finite coordinates).
const UNDEFINED: Rgb = [128, 128, 128];

/// Per-face checkerboard colours from per-vertex coordinates `uv` (the face's centroid;
/// `cells` squares across the larger side of the coordinates' bounding box).
pub fn checker_colors(triangles: &[[u32; 3]], uv: &[[f64; 2]], cells: usize) -> Vec<Rgb> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in uv.iter().filter(|p| p[0].is_finite() && p[1].is_finite()) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let size = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-300);
    let cell = size / cells.max(1) as f64;
    triangles
        .iter()
        .map(|t| {
            let g = |k: usize| t.iter().map(|&v| uv.get(v as usize).map_or(f64::NAN, |p| p[k])).sum::<f64>() / 3.0;
            let (x, y) = (g(0), g(1));
            if !(x.is_finite() && y.is_finite()) {
                return UNDEFINED;
            }
            let (i, j) = (((x - lo[0]) / cell).floor() as i64, ((y - lo[1]) / cell).floor() as i64);
            CHECKER[(i + j).rem_euclid(2) as usize]
        })
        .collect()
}

/// Per-face colours of a 3D checkerboard of the source's own positions: cubes of side
/// `diagonal / cells` (the bounding-box diagonal), the colour of the cube holding the face's
/// centroid (`(i + j + k) mod 2`). The source parameterisation of closed surfaces (no disk
/// coordinates).
pub fn checker_colors_3d(triangles: &[[u32; 3]], positions: &[[f64; 3]], cells: usize) -> Vec<Rgb> {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in positions.iter().filter(|p| p.iter().all(|x| x.is_finite())) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diag = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt().max(1e-300);
    let cell = diag / cells.max(1) as f64;
    triangles
        .iter()
        .map(|t| {
            let g = |k: usize| t.iter().map(|&v| positions.get(v as usize).map_or(f64::NAN, |p| p[k])).sum::<f64>() / 3.0;
            let c = [g(0), g(1), g(2)];
            if !c.iter().all(|x| x.is_finite()) {
                return UNDEFINED;
            }
            let s: i64 = (0..3).map(|k| ((c[k] - lo[k]) / cell).floor() as i64).sum();
            CHECKER[s.rem_euclid(2) as usize]
        })
        .collect()
}

/// Which source faces the picture marks as flipped when the method gives no chart of its own
/// (the hyperbolic method reports its certified count, not a per-face list): the image
/// triangle `image[t[0]], image[t[1]], image[t[2]]` is projected on the plane of each target
/// face holding one of its corners' images (`target_face[v]`, the MAP's face; an orthonormal
/// frame in which that target face is positively oriented) and its orientation there is
/// decided exactly ([`crate::exact::orient2d`]; the projection is an f64 construction). A face
/// is marked when it is not positively oriented in at least two of its three corners' frames
/// (a degenerate target face or an index out of range counts as not positive). On a flat
/// target this is exactly the orientation of the image in the plane.
pub fn image_flips(
    source_triangles: &[[u32; 3]],
    target_face: &[u32],
    image: &[[f64; 3]],
    target_positions: &[[f64; 3]],
    target_triangles: &[[u32; 3]],
) -> Vec<bool> {
    source_triangles
        .iter()
        .map(|t| {
            let p: Option<Vec<[f64; 3]>> = t.iter().map(|&v| image.get(v as usize).copied()).collect();
            let Some(p) = p else { return true };
            // a corner without a target face: an id no face has, which the rule counts as not positive
            let faces = t.map(|v| target_face.get(v as usize).copied().unwrap_or(u32::MAX));
            !crate::registration::ears::pl_face_positive([p[0], p[1], p[2]], faces, target_positions, target_triangles)
        })
        .collect()
}

/// One row of a registration picture: a label (method, flip count) and the source vertices'
/// images on the target (`SurfaceMap::image_positions`), `flipped[f]` marking source face `f`.
#[derive(Debug, Clone)]
pub struct PictureRow<'a> {
    /// Written at the row's top left (ASCII; empty: none).
    pub label: String,
    /// Per source vertex, its image on the target (empty: the method gave no map; the right
    /// panel stays blank).
    pub image: &'a [[f64; 3]],
    /// Per source face: drawn red in both panels (missing entries: not flipped).
    pub flipped: &'a [bool],
}

/// The source (left) and the target textured through the map (right): every source face
/// drawn with its checker colour `colors[f]` at the images of its corners on the target, so
/// the right panel is the target carrying the source's checkerboard. Each is seen
/// orthographically along its own least principal axis ([`view_frame`]: a surface in any pose
/// is seen face on), fitted to its square panel of side `size`; `flipped[f]` marks source face `f` red in both panels, drawn over the others
/// so that a fold hidden under other image triangles still shows. `2·size × size` pixels.
pub fn registration_picture(
    source_triangles: &[[u32; 3]],
    source_positions: &[[f64; 3]],
    image: &[[f64; 3]],
    colors: &[Rgb],
    flipped: &[bool],
    size: usize,
) -> Canvas {
    comparison_picture(source_triangles, source_positions, colors, &[PictureRow { label: String::new(), image, flipped }], size)
}

/// [`registration_picture`] for several maps of the same source (e.g. both methods): one row
/// per map (source left, target textured through that map right), the row's label written
/// at its top left. `2·size × rows·size` pixels.
pub fn comparison_picture(source_triangles: &[[u32; 3]], source_positions: &[[f64; 3]], colors: &[Rgb], rows: &[PictureRow], size: usize) -> Canvas {
    let mut cv = Canvas::new(2 * size, size * rows.len().max(1), [255, 255, 255]);
    for (r, row) in rows.iter().enumerate() {
        let y0 = r * size;
        let marked = |f: usize| row.flipped.get(f).copied().unwrap_or(false);
        paint_surface(&mut cv, [0, y0], size, source_triangles, source_positions, colors, &marked);
        if !row.image.is_empty() {
            paint_surface(&mut cv, [size, y0], size, source_triangles, row.image, colors, &marked);
        }
        if r > 0 {
            cv.line([0.0, y0 as f64], [2.0 * size as f64, y0 as f64], [160, 160, 160]);
        }
        if !row.label.is_empty() {
            super::plot::text(&mut cv, 6, y0 + 6, &row.label, [0, 0, 0]);
        }
    }
    cv
}

/// The view of a panel: a rotation `[e1, e2, e3]` (right-handed) with `e3` the least
/// principal axis of the finite points (the direction the surface is thinnest along, so a
/// surface in any pose is seen face on), signed towards +z (+y, then +x, when it is normal to
/// z), and `e1` world x
/// projected off `e3` (world y when x is nearly parallel to it). A flat surface in the xy
/// plane is seen exactly as before: along −z with x right and y up.
pub fn view_frame(points: &[[f64; 3]]) -> [[f64; 3]; 3] {
    let finite: Vec<&[f64; 3]> = points.iter().filter(|p| p.iter().all(|x| x.is_finite())).collect();
    let n = finite.len().max(1) as f64;
    let mut c = [0.0; 3];
    for p in &finite {
        for k in 0..3 {
            c[k] += p[k] / n;
        }
    }
    let mut a = [[0.0; 3]; 3];
    for p in &finite {
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += d[i] * d[j] / n;
            }
        }
    }
    let e3 = least_eigenvector(a);
    let e3 = if !e3.iter().all(|x| x.is_finite()) || e3.iter().all(|x| *x == 0.0) { [0.0, 0.0, 1.0] } else { e3 };
    let first = e3.iter().copied().rev().find(|x| x.abs() > 1e-12).unwrap_or(1.0);
    let e3 = if first < 0.0 { e3.map(|x| -x) } else { e3 };
    let off = |v: [f64; 3]| {
        let t = v[0] * e3[0] + v[1] * e3[1] + v[2] * e3[2];
        [v[0] - t * e3[0], v[1] - t * e3[1], v[2] - t * e3[2]]
    };
    let len = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let x = off([1.0, 0.0, 0.0]);
    let e1 = if len(x) > 0.1 { x } else { off([0.0, 1.0, 0.0]) };
    let l = len(e1);
    let e1 = [e1[0] / l, e1[1] / l, e1[2] / l];
    let e2 = [e3[1] * e1[2] - e3[2] * e1[1], e3[2] * e1[0] - e3[0] * e1[2], e3[0] * e1[1] - e3[1] * e1[0]];
    [e1, e2, e3]
}

/// Unit eigenvector of the smallest eigenvalue of a symmetric 3 × 3 matrix (nalgebra's
/// symmetric eigensolver: deterministic).
fn least_eigenvector(a: [[f64; 3]; 3]) -> [f64; 3] {
    let m = nalgebra::Matrix3::from_fn(|i, j| a[i][j]);
    let e = nalgebra::SymmetricEigen::new(m);
    let k = (0..3).min_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j])).unwrap_or(2);
    let v = e.eigenvectors.column(k);
    [v[0], v[1], v[2]]
}

/// Draw a surface orthographically (along −`e3` of its [`view_frame`], two-sided Lambert
/// shading) into the square panel of side `size` with top-left pixel `origin`; faces with
/// `marked(f)` red, drawn last in front of everything.
fn paint_surface(
    cv: &mut Canvas,
    origin: [usize; 2],
    size: usize,
    triangles: &[[u32; 3]],
    positions: &[[f64; 3]],
    colors: &[Rgb],
    marked: &dyn Fn(usize) -> bool,
) {
    let frame = view_frame(positions);
    let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let positions: Vec<[f64; 3]> = positions.iter().map(|p| [dot(p, &frame[0]), dot(p, &frame[1]), dot(p, &frame[2])]).collect();
    let positions = &positions[..];
    let pts: Vec<[f64; 2]> = positions.iter().map(|p| [p[0], p[1]]).collect();
    let finite: Vec<[f64; 2]> = pts.iter().copied().filter(|p| p[0].is_finite() && p[1].is_finite()).collect();
    if finite.is_empty() {
        return;
    }
    let view = View::fit_points(&finite, size, size, 10.0);
    let px = |p: &[f64; 3]| {
        let q = view.px([p[0], p[1]]);
        [q[0] + origin[0] as f64, q[1] + origin[1] as f64]
    };
    let corners = |t: &[u32; 3]| -> Option<[[f64; 3]; 3]> {
        Some([*positions.get(t[0] as usize)?, *positions.get(t[1] as usize)?, *positions.get(t[2] as usize)?])
    };
    let mut front = Vec::new();
    for (f, t) in triangles.iter().enumerate() {
        let Some([a, b, c]) = corners(t) else { continue };
        if marked(f) {
            front.push([a, b, c]);
            continue;
        }
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if nn == 0.0 || !nn.is_finite() {
            continue;
        }
        let shade = 0.35 + 0.65 * (n[2] / nn).abs();
        let base = colors.get(f).copied().unwrap_or([200, 200, 200]);
        let c3 = base.map(|x| (x as f64 * shade) as u8);
        cv.fill_triangle([px(&a), px(&b), px(&c)], [-a[2], -b[2], -c[2]], c3);
    }
    // flipped faces over everything (unshaded, so the red is exact), their outline too so a
    // sliver or a zero-area image still shows
    for [a, b, c] in front {
        cv.fill_triangle([px(&a), px(&b), px(&c)], [-1e300; 3], FLIPPED);
        for (p, q) in [(a, b), (b, c), (c, a)] {
            cv.line(px(&p), px(&q), FLIPPED);
        }
    }
}

/// Colours of the histogram series, in order (first method orange, second blue, …).
pub const SERIES: [Rgb; 3] = [[230, 120, 20], [40, 90, 200], [40, 160, 60]];

/// The area-distortion histograms (`ln` image/source area per face, source-area weighted
/// quantiles in the report) of one or more maps, as outlined bars on a common axis; the
/// labels name each series and its colour.
pub fn distortion_histograms(series: &[(&str, &verify::distortion::AreaDistortion)], width: usize, height: usize) -> Canvas {
    let mut cv = Canvas::new(width, height, [255, 255, 255]);
    // the axis spans the 5-95 % range widened by twice its width on each side (clipped to the
    // data), so a few degenerate image triangles do not squash the histogram
    let lo = series.iter().map(|s| s.1.min.max(s.1.p05 - 2.0 * (s.1.p95 - s.1.p05))).fold(f64::INFINITY, f64::min);
    let hi = series.iter().map(|s| s.1.max.min(s.1.p95 + 2.0 * (s.1.p95 - s.1.p05))).fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return cv;
    }
    let (lo, hi) = if hi > lo { (lo, hi) } else { (lo - 1.0, hi + 1.0) };
    let peak = series
        .iter()
        .map(|s| s.1.counts.iter().copied().max().unwrap_or(0) as f64 / s.1.n_faces.max(1) as f64)
        .fold(0.0, f64::max)
        .max(1e-300);
    let (mx, my) = (40.0, 30.0);
    let (w, h) = (width as f64 - 2.0 * mx, height as f64 - 2.0 * my);
    let x = |v: f64| mx + (v - lo) / (hi - lo) * w;
    let y = |frac: f64| height as f64 - my - frac / peak * h;
    cv.line([mx, height as f64 - my], [mx + w, height as f64 - my], [0, 0, 0]);
    if lo < 0.0 && hi > 0.0 {
        cv.line([x(0.0), height as f64 - my], [x(0.0), my], [150, 150, 150]);
    }
    for (k, (name, d)) in series.iter().enumerate() {
        let c = SERIES[k % SERIES.len()];
        let n = d.n_faces.max(1) as f64;
        for (b, &count) in d.counts.iter().enumerate() {
            if d.bin_edges[b + 1] < lo || d.bin_edges[b] > hi {
                continue;
            }
            let (x0, x1) = (x(d.bin_edges[b].max(lo)), x(d.bin_edges[b + 1].min(hi)));
            let yt = y(count as f64 / n);
            let yb = height as f64 - my;
            cv.line([x0, yb], [x0, yt], c);
            cv.line([x0, yt], [x1, yt], c);
            cv.line([x1, yt], [x1, yb], c);
        }
        super::plot::text(&mut cv, mx as usize + 4, 6 + 12 * k, name, c);
    }
    super::plot::text(&mut cv, mx as usize, height - 20, &format!("ln area ratio {lo:.2} .. {hi:.2}"), [0, 0, 0]);
    cv
}
