//! Line plots (no text: the caller documents axes and colours beside the PNG).
use super::png::{Canvas, View};
use super::Rgb;
use std::path::Path;

/// One series: points `(x, y)` and a colour.
#[derive(Debug, Clone)]
pub struct Series {
    /// Data points (non-finite or non-positive-on-a-log-axis points are skipped).
    pub points: Vec<[f64; 2]>,
    /// Line colour.
    pub color: Rgb,
}

/// Draw the series on a `width × height` canvas with a frame and grid lines at the decades
/// (log axes) or at 10 equal steps (linear axes), markers at every point; write a PNG.
pub fn line_plot(series: &[Series], log_x: bool, log_y: bool, width: usize, height: usize, path: &Path) -> std::io::Result<()> {
    plot_canvas(series, log_x, log_y, width, height).0.write_png(path)
}

/// [`line_plot`] with text (8×8 bitmap font, ASCII): `title` at the top, `x_label` and
/// `y_label` with the axis ranges (`log` marked) at the bottom and top left.
pub fn line_plot_labeled(series: &[Series], log_x: bool, log_y: bool, width: usize, height: usize, x_label: &str, y_label: &str, title: &str, path: &Path) -> std::io::Result<()> {
    let (mut canvas, lo, hi) = plot_canvas(series, log_x, log_y, width, height);
    let range = |k: usize, is_log: bool| {
        if is_log { format!("[1e{} .. 1e{}] log", lo[k], hi[k]) } else { format!("[{:.3} .. {:.3}]", lo[k], hi[k]) }
    };
    let black = [0, 0, 0];
    text(&mut canvas, 4, 2, title, black);
    text(&mut canvas, 4, 14, &format!("y: {y_label} {}", range(1, log_y)), black);
    text(&mut canvas, 4, height.saturating_sub(10), &format!("x: {x_label} {}", range(0, log_x)), black);
    canvas.write_png(path)
}

/// Draw ASCII `s` with its top-left corner at pixel `(x, y)` (8×8 glyphs, others as `?`).
pub fn text(canvas: &mut Canvas, x: usize, y: usize, s: &str, c: super::Rgb) {
    for (i, ch) in s.chars().enumerate() {
        let code = if (ch as u32) < 128 { ch as usize } else { b'?' as usize };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    let p = [(x + 8 * i + col) as f64, (y + row) as f64];
                    canvas.line(p, p, c);
                }
            }
        }
    }
}

/// The canvas of a line plot and the axis ranges drawn (log10 for log axes).
fn plot_canvas(series: &[Series], log_x: bool, log_y: bool, width: usize, height: usize) -> (Canvas, [f64; 2], [f64; 2]) {
    let tx = |x: f64| if log_x { x.log10() } else { x };
    let ty = |y: f64| if log_y { y.log10() } else { y };
    let pts: Vec<Vec<[f64; 2]>> = series
        .iter()
        .map(|s| s.points.iter().filter(|p| (!log_x || p[0] > 0.0) && (!log_y || p[1] > 0.0)).map(|p| [tx(p[0]), ty(p[1])]).filter(|p| p[0].is_finite() && p[1].is_finite()).collect())
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts.iter().flatten() {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if !lo[0].is_finite() {
        lo = [0.0, 0.0];
        hi = [1.0, 1.0];
    }
    for k in 0..2 {
        let is_log = if k == 0 { log_x } else { log_y };
        if is_log {
            lo[k] = lo[k].floor();
            hi[k] = hi[k].ceil().max(lo[k] + 1.0);
        } else if hi[k] <= lo[k] {
            hi[k] = lo[k] + 1.0;
        }
    }
    // stretch to the canvas (independent axis scales)
    let mut canvas = Canvas::new(width, height, [255, 255, 255]);
    let view = View::fit([0.0, 0.0], [1.0, 1.0], width.min(height), width.min(height), 30.0);
    let sx = width as f64 / width.min(height) as f64;
    let to_px = |p: [f64; 2]| {
        let u = [(p[0] - lo[0]) / (hi[0] - lo[0]), (p[1] - lo[1]) / (hi[1] - lo[1])];
        let q = view.px(u);
        [q[0] * sx, q[1] * height as f64 / width.min(height) as f64]
    };
    let grey = [210, 210, 210];
    for k in 0..2 {
        let is_log = if k == 0 { log_x } else { log_y };
        let steps: Vec<f64> = if is_log { ((lo[k] as i64)..=(hi[k] as i64)).map(|e| e as f64).collect() } else { (0..=10).map(|i| lo[k] + (hi[k] - lo[k]) * i as f64 / 10.0).collect() };
        for s in steps {
            let (a, b) = if k == 0 { ([s, lo[1]], [s, hi[1]]) } else { ([lo[0], s], [hi[0], s]) };
            canvas.line(to_px(a), to_px(b), grey);
        }
    }
    let black = [0, 0, 0];
    let c = [[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]];
    for i in 0..4 {
        canvas.line(to_px(c[i]), to_px(c[(i + 1) % 4]), black);
    }
    for (s, p) in series.iter().zip(&pts) {
        for w in p.windows(2) {
            canvas.line(to_px(w[0]), to_px(w[1]), s.color);
        }
        for q in p {
            canvas.circle(to_px(*q), 3.0, s.color);
        }
    }
    (canvas, lo, hi)
}

/// A picture of one exit distribution on a network (xy projection, as Fig. 44): faces (TM) in
/// light grey or edges (UDG), each boundary node a disk coloured by its exit probability
/// (colour map scaled to the largest), the source a black ring. `omega` in boundary order.
pub fn exit_distribution(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    edges: &[[u32; 2]],
    boundary: &[usize],
    omega: &[f64],
    source: [f64; 3],
    size: usize,
    path: &Path,
) -> std::io::Result<()> {
    let mut canvas = Canvas::new(size, size, [255, 255, 255]);
    exit_panel(&mut canvas, 0.0, size, positions, faces, edges, boundary, omega, source);
    canvas.write_png(path)
}

/// Fig. 44 both halves: the exit distribution on the domain (left, xy projection) and the same
/// distribution on the domain's conformal disk (right: `disk` = the image of every node, the
/// same faces; `disk_source` the source's image), one `2·size × size` PNG, each half titled;
/// the colour of a boundary node is the same on both sides (scaled to the largest ω).
#[allow(clippy::too_many_arguments)]
pub fn exit_distribution_pair(
    positions: &[[f64; 3]],
    disk: &[[f64; 3]],
    faces: &[[u32; 3]],
    boundary: &[usize],
    omega: &[f64],
    source: [f64; 3],
    disk_source: [f64; 3],
    size: usize,
    path: &Path,
) -> std::io::Result<()> {
    let mut canvas = Canvas::new(2 * size, size, [255, 255, 255]);
    // the mesh edges, so that the map's distortion shows
    let mut edges: Vec<[u32; 2]> = faces.iter().flat_map(|t| (0..3).map(move |k| [t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])])).collect();
    edges.sort_unstable();
    edges.dedup();
    exit_panel(&mut canvas, 0.0, size, positions, faces, &edges, boundary, omega, source);
    exit_panel(&mut canvas, size as f64, size, disk, faces, &edges, boundary, omega, disk_source);
    let black = [0, 0, 0];
    text(&mut canvas, 8, 6, "exit distribution on the domain", black);
    text(&mut canvas, size + 8, 6, "on its conformal disk", black);
    canvas.line([size as f64, 0.0], [size as f64, size as f64 - 1.0], [120, 120, 120]);
    canvas.write_png(path)
}

/// One exit-distribution panel drawn `dx` pixels from the left of `canvas`.
#[allow(clippy::too_many_arguments)]
fn exit_panel(
    canvas: &mut Canvas,
    dx: f64,
    size: usize,
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    edges: &[[u32; 2]],
    boundary: &[usize],
    omega: &[f64],
    source: [f64; 3],
) {
    let pts: Vec<[f64; 2]> = positions.iter().map(|p| [p[0], p[1]]).collect();
    let view = View::fit_points(&pts, size, size, 20.0);
    let px = |p: [f64; 2]| {
        let q = view.px(p);
        [q[0] + dx, q[1]]
    };
    for t in faces {
        let p = t.map(|v| px(pts[v as usize]));
        canvas.fill_triangle(p, [0.0; 3], [225, 225, 225]);
    }
    let edge_colour = if faces.is_empty() { [215, 215, 215] } else { [190, 190, 190] };
    for e in edges {
        canvas.line(px(pts[e[0] as usize]), px(pts[e[1] as usize]), edge_colour);
    }
    let max = omega.iter().cloned().fold(0.0f64, f64::max).max(1e-300);
    for (k, &b) in boundary.iter().enumerate() {
        let c = super::colormap(omega.get(k).copied().unwrap_or(0.0) / max);
        let q = px(pts[b]);
        for r in 1..=4 {
            canvas.circle(q, r as f64, c);
        }
    }
    let s = px([source[0], source[1]]);
    for r in 4..=6 {
        canvas.circle(s, r as f64, [0, 0, 0]);
    }
}
