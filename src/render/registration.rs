//! Pictures of a registration (issue 12): the source with a checkerboard of its own
//! coordinates beside the target textured through the map (every source triangle drawn at the
//! images of its corners on the target, with the same checkerboard), flipped faces in red; and
//! the area-distortion histograms of one or more methods.
use super::png::{Canvas, View};
use super::Rgb;

/// Colour of a flipped (or zero-area) face.
pub const FLIPPED: Rgb = [220, 30, 30];

/// Per-face checkerboard colours from per-vertex coordinates `uv` (the face's centroid;
/// `cells` squares across the coordinates' bounding box).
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
                return [128, 128, 128];
            }
            let (i, j) = (((x - lo[0]) / cell).floor() as i64, ((y - lo[1]) / cell).floor() as i64);
            if (i + j).rem_euclid(2) == 0 {
                [245, 200, 90]
            } else {
                [60, 90, 160]
            }
        })
        .collect()
}

/// The source (left) and the target textured through the map (right), both seen along the
/// same view direction (the target's least principal axis is not computed: both are drawn in
/// their own coordinates, fitted to their panel). `image` holds the source vertices' images
/// on the target (`SurfaceMap::image_positions`); `flipped[f]` marks source face `f` red in
/// both panels.
pub fn registration_picture(
    source_triangles: &[[u32; 3]],
    source_positions: &[[f64; 3]],
    image: &[[f64; 3]],
    colors: &[Rgb],
    flipped: &[bool],
    size: usize,
) -> Canvas {
    let mut cv = Canvas::new(2 * size, size, [255, 255, 255]);
    let col: Vec<Rgb> = colors.iter().enumerate().map(|(f, &c)| if flipped.get(f).copied().unwrap_or(false) { FLIPPED } else { c }).collect();
    paint_surface(&mut cv, 0, size, source_triangles, source_positions, &col);
    paint_surface(&mut cv, size, size, source_triangles, image, &col);
    cv
}

/// Draw a surface orthographically (along −z, two-sided Lambert shading) into the square
/// panel of side `size` starting at pixel column `x0`.
fn paint_surface(cv: &mut Canvas, x0: usize, size: usize, triangles: &[[u32; 3]], positions: &[[f64; 3]], colors: &[Rgb]) {
    let pts: Vec<[f64; 2]> = positions.iter().map(|p| [p[0], p[1]]).collect();
    let finite: Vec<[f64; 2]> = pts.iter().copied().filter(|p| p[0].is_finite() && p[1].is_finite()).collect();
    if finite.is_empty() {
        return;
    }
    let view = View::fit_points(&finite, size, size, 10.0);
    for (f, t) in triangles.iter().enumerate() {
        let (Some(a), Some(b), Some(c)) = (positions.get(t[0] as usize), positions.get(t[1] as usize), positions.get(t[2] as usize)) else {
            continue;
        };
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
        let px = |p: &[f64; 3]| {
            let q = view.px([p[0], p[1]]);
            [q[0] + x0 as f64, q[1]]
        };
        cv.fill_triangle([px(a), px(b), px(c)], [-a[2], -b[2], -c[2]], c3);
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
