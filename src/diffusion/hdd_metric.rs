//! The heat-diffusion metric (dissertation §6.4.1, Eq. 6.10): per edge `(p, q)`
//!
//! `d_t(p, q)² = Σ_{i ≥ 1} e^{−2λ_i t} (φ_i(p) − φ_i(q))²`,
//!
//! the distance of the heat kernels `K_t(p, ·)` and `K_t(q, ·)` in `L²`, truncated to the `k`
//! smallest eigenpairs `(λ_i, φ_i)` (`i = 0` is the constant mode and drops out). At time `t`
//! the features smaller than `~√t` (tiny handles, noise) are filtered out: the edges of a
//! tiny handle become tiny, its conformal effect vanishes (Fig. 50–51).
//!
//! Conventions ([`HddConvention`]): **`Plain`** (the chapter's, default): the cotangent
//! Laplacian without mass (Def. 6.2), `φ_i` Euclidean-orthonormal, `t` in "edge units" (`t = 8`
//! diffuses over a few edges on any mesh); **`MassNormalized`**: `L φ = λ M φ` with the lumped
//! mass, `φ_i` `M`-orthonormal, `t` in units of area (the continuum heat kernel).
//!
//! **Triangle inequality and repair.** The truncated sum is a pseudo-metric on vertices but
//! the three edges of a face need not form a triangle. Every face is decided exactly
//! ([`crate::exact::euclidean_triangle_inequality`]); a failing face `a ≥ b + c` (`a` its
//! longest edge) is repaired by raising each shorter edge to at least `(1 + 10⁻⁶)·a/2` —
//! after which the face is strict, and the raised edges never exceed `a` — repeated over the
//! faces until none fails (raising an edge can break a neighbour). Lengths that are zero or
//! below `10⁻⁹ ×` the median are first raised to that floor. The repaired faces are counted
//! in the report and listed in [`HddMetric::repaired_faces`]; the final lengths are checked by
//! `verify::triangle_inequality` (exact, tolerance 0).
//!
//! **Quality.** Per face `q = 2r/R = 8(s−a)(s−b)(s−c)/(abc)` (1 equilateral, "good" > 0.6;
//! the text writes the ratio upside down), as a histogram in the report.
use super::HddError;
use crate::exact::euclidean_triangle_inequality;
use crate::metric::EdgeLengths;
use crate::report::{CheckPolicy, Report};
use crate::{EdgeId, FaceId, HalfEdgeMesh};

/// Which eigenproblem the metric is built on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HddConvention {
    /// The chapter's: cotangent Laplacian without mass, `t` in edge units.
    #[default]
    Plain,
    /// `L φ = λ M φ` with the lumped mass, `t` in area units.
    MassNormalized,
}

/// Parameters of the heat-diffusion metric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HddParams {
    /// Diffusion time `t` (default 8, the chapter's).
    pub t: f64,
    /// Number of eigenpairs `k` (default 50).
    pub k: usize,
    /// The convention (default [`HddConvention::Plain`]).
    pub convention: HddConvention,
    /// Repair faces failing the triangle inequality (default true); without it such faces
    /// fail the `triangle_inequality` check.
    pub repair: bool,
    /// Verdict policy.
    pub policy: CheckPolicy,
}

impl Default for HddParams {
    fn default() -> Self {
        HddParams { t: 8.0, k: 50, convention: HddConvention::Plain, repair: true, policy: CheckPolicy::Gate }
    }
}

/// Number of bins of [`HddMetric::quality_histogram`] (width 0.1 on `[0, 1]`).
pub const QUALITY_BINS: usize = 10;

/// The heat-diffusion metric and its diagnostics.
#[derive(Debug, Clone)]
pub struct HddMetric {
    /// The final (repaired) edge lengths.
    pub lengths: EdgeLengths,
    /// The raw lengths of Eq. 6.10, before the floor and the repair.
    pub raw: Vec<f64>,
    /// Faces touched by the repair (ascending).
    pub repaired_faces: Vec<u32>,
    /// Repair sweeps performed.
    pub repair_sweeps: usize,
    /// Per-face quality `2r/R` of the final lengths.
    pub quality: Vec<f64>,
    /// Face counts per quality bin `[0.1 i, 0.1 (i + 1))` (the last includes 1).
    pub quality_histogram: [usize; QUALITY_BINS],
    /// Fraction of faces with quality > 0.6.
    pub good_fraction: f64,
    /// Diffusion time used.
    pub t: f64,
    /// Eigenpairs used.
    pub k: usize,
    /// The eigenvalues used (ascending).
    pub eigenvalues: Vec<f64>,
}

/// Eq. 6.10 on every edge from eigen data (`eigenvectors[i][v]`, ascending `eigenvalues`):
/// the raw lengths, index `i = 0` skipped. Errors on mismatched sizes, non-finite data or a
/// negative/non-finite `t`.
pub fn hdd_edge_lengths(mesh: &HalfEdgeMesh, eigenvalues: &[f64], eigenvectors: &[Vec<f64>], t: f64) -> Result<Vec<f64>, HddError> {
    if !(t.is_finite() && t >= 0.0) {
        return Err(HddError::InvalidParameter(format!("diffusion time t = {t} must be finite and >= 0")));
    }
    if eigenvalues.len() != eigenvectors.len() || eigenvalues.is_empty() {
        return Err(HddError::InvalidParameter(format!(
            "{} eigenvalues for {} eigenvectors",
            eigenvalues.len(),
            eigenvectors.len()
        )));
    }
    let nv = mesh.n_vertices();
    for (i, (l, v)) in eigenvalues.iter().zip(eigenvectors).enumerate() {
        if !l.is_finite() {
            return Err(HddError::InvalidParameter(format!("eigenvalue {i} = {l} is not finite")));
        }
        if v.len() != nv {
            return Err(HddError::InvalidParameter(format!("eigenvector {i} has {} entries for {nv} vertices", v.len())));
        }
        if let Some(j) = v.iter().position(|x| !x.is_finite()) {
            return Err(HddError::InvalidParameter(format!("eigenvector {i} is not finite at vertex {j}")));
        }
    }
    let w: Vec<f64> = eigenvalues.iter().map(|l| (-2.0 * l * t).exp()).collect();
    Ok((0..mesh.n_edges())
        .map(|e| {
            let [p, q] = mesh.edge_vertices(EdgeId::from_idx(e));
            let mut s = 0.0;
            for i in 1..eigenvalues.len() {
                let d = eigenvectors[i][p.idx()] - eigenvectors[i][q.idx()];
                s += w[i] * d * d;
            }
            s.sqrt()
        })
        .collect())
}

/// Quality `2r/R = 8(s−a)(s−b)(s−c)/(abc)` of a triangle (0 for a degenerate or invalid one).
pub fn triangle_quality(l: [f64; 3]) -> f64 {
    let [a, b, c] = l;
    let s = 0.5 * (a + b + c);
    let q = 8.0 * (s - a) * (s - b) * (s - c) / (a * b * c);
    if q.is_finite() && q > 0.0 {
        q.min(1.0)
    } else {
        0.0
    }
}

/// Raise every length that is not finite or below `10⁻⁹ ×` the median positive length to
/// that floor (zero-length edges of the truncated sum: two vertices no low mode tells
/// apart); returns how many were raised.
pub fn floor_lengths(lengths: &mut [f64]) -> usize {
    let mut sorted: Vec<f64> = lengths.iter().copied().filter(|x| x.is_finite() && *x > 0.0).collect();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(1.0);
    let floor = 1e-9 * median;
    let mut n = 0;
    for l in lengths.iter_mut() {
        if !(l.is_finite() && *l >= floor) {
            *l = floor;
            n += 1;
        }
    }
    n
}

/// Repair `lengths` in place (module docs): returns the repaired faces and the sweeps;
/// `Err` names the first face still failing after `max_sweeps`.
pub fn repair_triangle_inequality(mesh: &HalfEdgeMesh, lengths: &mut [f64], max_sweeps: usize) -> (Vec<u32>, usize, bool) {
    floor_lengths(lengths);
    let nf = mesh.n_faces();
    let mut repaired = vec![false; nf];
    let mut sweeps = 0;
    let mut ok = false;
    while sweeps < max_sweeps {
        sweeps += 1;
        let mut changed = false;
        for f in 0..nf {
            let es = mesh.face_edges(FaceId::from_idx(f));
            let l = [lengths[es[0].idx()], lengths[es[1].idx()], lengths[es[2].idx()]];
            if euclidean_triangle_inequality(l[0], l[1], l[2]) {
                continue;
            }
            let a = l[0].max(l[1]).max(l[2]);
            let half = 0.5 * a * (1.0 + 1e-6);
            let longest = (0..3).find(|&k| l[k] == a).unwrap_or(0);
            for k in 0..3 {
                if k != longest && lengths[es[k].idx()] < half {
                    lengths[es[k].idx()] = half;
                }
            }
            repaired[f] = true;
            changed = true;
        }
        if !changed {
            ok = true;
            break;
        }
    }
    ((0..nf as u32).filter(|&f| repaired[f as usize]).collect(), sweeps, ok)
}

/// The heat-diffusion metric from eigen data (Eq. 6.10) with the triangle-inequality
/// repair and the quality histogram (module docs). Report: the exact
/// `triangle_inequality` check (tolerance 0) on the final lengths; measurements
/// `repaired_faces`, `repair_sweeps`, `quality_good_fraction`, `quality_bin_*`,
/// `quality_min`, `length_median`, `t`, `k`. Under `Gate` a failed check is
/// [`HddError::CheckFailed`] carrying the [`HddMetric`].
pub fn hdd_metric_from_eigen(
    mesh: &HalfEdgeMesh,
    eigenvalues: &[f64],
    eigenvectors: &[Vec<f64>],
    params: &HddParams,
) -> Result<(HddMetric, Report), HddError> {
    let mut report = Report::new("hdd_metric");
    let raw = report.timed("formula", || hdd_edge_lengths(mesh, eigenvalues, eigenvectors, params.t))?;
    let mut l = raw.clone();
    let (repaired_faces, sweeps, _ok) = if params.repair {
        report.timed("repair", || repair_triangle_inequality(mesh, &mut l, 100))
    } else {
        floor_lengths(&mut l);
        (Vec::new(), 0, true)
    };
    let fl: Vec<[f64; 3]> = (0..mesh.n_faces())
        .map(|f| {
            let es = mesh.face_edges(FaceId::from_idx(f));
            [l[es[0].idx()], l[es[1].idx()], l[es[2].idx()]]
        })
        .collect();
    let ti = verify::triangle_inequality::triangle_inequality(&fl, verify::triangle_inequality::Geometry::Euclidean);
    let mut c = ti.check().because(
        "exact (sums of f64 lengths decided exactly): the flattening needs every face to be a non-degenerate Euclidean triangle",
    );
    c.detail = format!("heat-diffusion metric after {} repaired faces: {}", repaired_faces.len(), c.detail);
    report.push_check(c);
    let quality: Vec<f64> = fl.iter().map(|&x| triangle_quality(x)).collect();
    let mut hist = [0usize; QUALITY_BINS];
    for &q in &quality {
        hist[((q * QUALITY_BINS as f64) as usize).min(QUALITY_BINS - 1)] += 1;
    }
    let nf = quality.len().max(1) as f64;
    let good = quality.iter().filter(|&&q| q > 0.6).count() as f64 / nf;
    report.measure("repaired_faces", repaired_faces.len() as f64, "faces whose lengths the triangle-inequality repair raised");
    report.measure("repair_sweeps", sweeps as f64, "sweeps over the faces until none failed");
    report.measure("quality_good_fraction", good, "fraction of faces with 2r/R > 0.6");
    report.measure("quality_min", quality.iter().copied().fold(f64::INFINITY, f64::min), "smallest 2r/R");
    for (i, h) in hist.iter().enumerate() {
        report.measure(&format!("quality_bin_{i}"), *h as f64, format!("faces with 2r/R in [{:.1}, {:.1})", i as f64 / 10.0, (i + 1) as f64 / 10.0));
    }
    let mut s = l.clone();
    s.sort_by(f64::total_cmp);
    report.measure("length_median", s.get(s.len() / 2).copied().unwrap_or(0.0), "median edge length of the metric");
    report.measure("t", params.t, "diffusion time");
    report.measure("k", eigenvalues.len() as f64, "eigenpairs used (index 0 skipped)");
    report.lenient = params.policy == CheckPolicy::Lenient;
    let lengths = EdgeLengths::new_unchecked(mesh, l)?;
    let m = HddMetric {
        lengths,
        raw,
        repaired_faces,
        repair_sweeps: sweeps,
        quality,
        quality_histogram: hist,
        good_fraction: good,
        t: params.t,
        k: eigenvalues.len(),
        eigenvalues: eigenvalues.to_vec(),
    };
    let m = report.gate(m, params.policy).map_err(HddError::CheckFailed)?;
    Ok((m, report))
}

/// Write per-edge lengths in the format `conformal verify --metric` and `conformal flatten
/// --metric` read: `#` comment lines, a header `edge v0 v1 length`, then one
/// `e<TAB>v0<TAB>v1<TAB>length` line per edge (`{:.17e}`, round-trips exactly).
pub fn write_metric_tsv(path: &std::path::Path, mesh: &HalfEdgeMesh, lengths: &[f64], comment: &str) -> std::io::Result<()> {
    use std::io::Write;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    for line in comment.lines() {
        writeln!(w, "# {line}")?;
    }
    writeln!(w, "edge\tv0\tv1\tlength")?;
    for (e, l) in lengths.iter().enumerate() {
        let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
        writeln!(w, "{e}\t{}\t{}\t{l:.17e}", a.0, b.0)?;
    }
    w.flush()
}

/// One edge line of a per-edge length file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricRow {
    /// 1-based line number in the file.
    pub line: usize,
    /// The edge's vertices as written.
    pub v0: u32,
    /// Second vertex.
    pub v1: u32,
    /// The length as written (finite; its sign is for the reader to judge).
    pub length: f64,
}

/// The one lexical rule of per-edge length files (the format of [`write_metric_tsv`]), shared
/// by [`read_metric_tsv`] and `conformal verify --metric`: `#` starts a comment, blank lines
/// are skipped, the first non-comment line is a header when a token of it is not a number
/// (a one-column header is refused as the per-vertex conformal factor `conformal uniformize
/// --metric` writes), every other line is `edge v0 v1 length` or `v0 v1 length` with
/// non-negative integer vertex ids and a finite length; at least one edge line. Errors:
/// `(line, message)`. Mesh membership, duplicates and positivity are the callers' rules.
pub fn parse_metric_rows(text: &str) -> Result<Vec<MetricRow>, (usize, String)> {
    let mut out = Vec::new();
    let mut header = false;
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if !header && out.is_empty() && f.iter().any(|x| x.parse::<f64>().is_err()) {
            header = true;
            if f.len() == 1 {
                return Err((ln, format!(
                    "line {ln}: header {line:?} has one column; this looks like the per-vertex conformal factor that `conformal uniformize --metric` writes; per-edge lengths are needed (`edge v0 v1 length`, e.g. the OUT.lengths.tsv written beside a layout or `conformal hdd --metric-out`)"
                )));
            }
            continue;
        }
        let (a, b, l) = match f.len() {
            4 => (f[1], f[2], f[3]),
            3 => (f[0], f[1], f[2]),
            n => return Err((ln, format!("line {ln}: {n} columns, expected `edge v0 v1 length` (or `v0 v1 length`)"))),
        };
        let v = |s: &str| s.parse::<u32>().map_err(|_| (ln, format!("line {ln}: vertex id {s:?} is not a non-negative integer")));
        let (v0, v1) = (v(a)?, v(b)?);
        let length: f64 = l.parse().map_err(|_| (ln, format!("line {ln}: length {l:?} is not a number")))?;
        if !length.is_finite() {
            return Err((ln, format!("line {ln}: edge {v0}-{v1} has a non-finite length {length}")));
        }
        out.push(MetricRow { line: ln, v0, v1, length });
    }
    if out.is_empty() {
        return Err((0, "no edge lines".into()));
    }
    Ok(out)
}

/// Read a per-edge length file ([`parse_metric_rows`]: the format of [`write_metric_tsv`];
/// three columns `v0 v1 length` are accepted too) onto `mesh`'s edges. Errors name the line:
/// an unknown edge, a duplicate, a missing edge, a non-finite or non-positive length.
pub fn read_metric_tsv(path: &std::path::Path, mesh: &HalfEdgeMesh) -> Result<EdgeLengths, HddError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| HddError::InvalidParameter(format!("{file}: {e}")))?;
    let text = String::from_utf8_lossy(&bytes);
    let bad = |m: String| HddError::InvalidParameter(format!("{file}: {m}"));
    let rows = parse_metric_rows(&text).map_err(|(_, m)| bad(m))?;
    let mut index = std::collections::HashMap::with_capacity(mesh.n_edges());
    for e in 0..mesh.n_edges() {
        let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
        index.insert((a.0.min(b.0), a.0.max(b.0)), e);
    }
    let mut out = vec![f64::NAN; mesh.n_edges()];
    for r in rows {
        let (ln, a, b, len) = (r.line, r.v0, r.v1, r.length);
        if len <= 0.0 {
            return Err(bad(format!("line {ln}: edge {a}-{b} has length {len} (finite and positive required)")));
        }
        let e = *index.get(&(a.min(b), a.max(b))).ok_or_else(|| bad(format!("line {ln}: {a}-{b} is not an edge of the mesh")))?;
        if !out[e].is_nan() {
            return Err(bad(format!("line {ln}: edge {a}-{b} is listed twice")));
        }
        out[e] = len;
    }
    if let Some(e) = out.iter().position(|x| x.is_nan()) {
        let [a, b] = mesh.edge_vertices(EdgeId::from_idx(e));
        return Err(bad(format!("edge {}-{} has no length", a.0, b.0)));
    }
    Ok(EdgeLengths::new(mesh, out)?)
}

/// The heat-diffusion metric of `mesh` with the source metric `lengths` (Eq. 6.10): the
/// `params.k` smallest eigenpairs of the cotangent Laplacian ([`super::spectrum::lbo_spectrum`],
/// mass `None` for [`HddConvention::Plain`], lumped for [`HddConvention::MassNormalized`]),
/// then [`hdd_metric_from_eigen`]. The spectrum's report is a stage of the returned report
/// (its checks gate too: a failure anywhere is [`HddError::CheckFailed`] carrying the
/// [`HddMetric`]).
pub fn hdd_metric(mesh: &HalfEdgeMesh, lengths: &EdgeLengths, params: &HddParams) -> Result<(HddMetric, Report), HddError> {
    if params.k < 2 {
        return Err(HddError::InvalidParameter(format!("k = {} eigenpairs: at least 2 needed (index 0 is skipped)", params.k)));
    }
    let sp = super::spectrum::SpectrumParams {
        k: params.k.min(mesh.n_vertices()),
        mass: match params.convention {
            HddConvention::Plain => super::spectrum::MassMatrix::None,
            HddConvention::MassNormalized => super::spectrum::MassMatrix::Lumped,
        },
        // lenient inside: the spectrum's checks are a stage of this report and gate with it,
        // so a failure carries the metric (written for inspection by the CLI)
        policy: CheckPolicy::Lenient,
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let spec = super::spectrum::lbo_spectrum(mesh, lengths, &sp).map_err(|e| match e {
        super::spectrum::SpectrumError::CheckFailed(f) => HddError::CheckFailed(f),
        e => HddError::Spectrum(e.to_string()),
    })?;
    let t_spec = t0.elapsed().as_secs_f64();
    let (m, mut report) = hdd_metric_from_eigen(mesh, &spec.eigenvalues, &spec.eigenvectors, &HddParams { policy: CheckPolicy::Lenient, ..*params })?;
    report.time("spectrum", t_spec);
    report.push_stage(spec.report);
    report.lenient = params.policy == CheckPolicy::Lenient;
    let m = report.gate(m, params.policy).map_err(HddError::CheckFailed)?;
    Ok((m, report))
}
