//! Pictures from plain data (triangles, 2D/3D coordinates, per-face values), so every
//! algorithm gets them the same way: flattenings coloured by distortion, Poincaré-disk
//! tilings, sphere views. PNG through the `png` crate, SVG as plain text.
pub mod plot;
pub mod png;
pub mod svg;
pub mod tiling;
pub mod cover;
pub mod hexagons;
pub mod pants;
pub mod colon;
pub mod registration;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// A perceptually ordered colour map (a compact viridis-like ramp) for `t` in [0, 1];
/// values outside are clamped and NaN maps to grey.
pub fn colormap(t: f64) -> Rgb {
    if !t.is_finite() {
        return [128, 128, 128];
    }
    const STOPS: [[f64; 3]; 6] = [
        [68.0, 1.0, 84.0],
        [65.0, 68.0, 135.0],
        [42.0, 120.0, 142.0],
        [34.0, 168.0, 132.0],
        [122.0, 209.0, 81.0],
        [253.0, 231.0, 37.0],
    ];
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let s = t - i as f64;
    let mut c = [0u8; 3];
    for k in 0..3 {
        c[k] = (STOPS[i][k] * (1.0 - s) + STOPS[i + 1][k] * s).round() as u8;
    }
    c
}

/// Map per-face values to colours, normalised by the given range (or the values' own
/// finite min/max when `range` is `None`).
pub fn face_colors(values: &[f64], range: Option<(f64, f64)>) -> Vec<Rgb> {
    let (lo, hi) = range.unwrap_or_else(|| {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for &v in values.iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if lo > hi {
            (0.0, 1.0)
        } else {
            (lo, hi)
        }
    });
    let span = if hi > lo { hi - lo } else { 1.0 };
    values.iter().map(|&v| colormap((v - lo) / span)).collect()
}
