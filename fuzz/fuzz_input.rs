//! Input decoding and report validation shared by the `flatten` and `verify` fuzz targets
//! (`fuzz/flatten_check.rs`, `fuzz/verify_check.rs`), and through them by
//! `tests/fuzz_corpus.rs`, which replays the corpus under plain `cargo test`.
//!
//! [`decode_surface`] turns bytes into a small mesh (7 to 48 vertices) built from
//! `mesh::generate` — a disk, a sphere, a torus, an open cylinder, a planar annulus or a disk
//! with holes — whose vertices are nudged and which may carry defects: a vertex collapsed
//! towards a neighbour (needles down to exactly coincident points), a vertex moved onto the
//! line of the opposite edge (zero or near-zero area), an exact duplicate position, a NaN or
//! infinite coordinate, a global scale of 10^±8 … 10^±300, and perturbed edge lengths that
//! may violate the triangle inequality.
//!
//! [`report_ok`] is the finiteness contract of every returned report: no NaN or infinity
//! anywhere; `f64::MAX` (verify's JSON-safe `UNBOUNDED`) only as the value of a failing
//! check; a passing check has a finite tolerance and a value within it.
#![allow(dead_code)]

use conformal::mesh::validate::{validated_allowing, ProblemKind};
use conformal::mesh::{generate, Mesh};
use conformal::metric::EdgeLengths;
use conformal::report::{Check, Report};
use conformal::HalfEdgeMesh;

/// A byte reader that yields zeros once the input is exhausted.
pub struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    /// Read `data` from the start.
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data, pos: 0 }
    }
    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    /// A value in `[−1, 1]`.
    pub fn unit(&mut self) -> f64 {
        let v = u16::from_le_bytes([self.u8(), self.u8()]);
        v as f64 / 32767.5 - 1.0
    }
    /// A value in `[0, 1]`.
    pub fn fraction(&mut self) -> f64 {
        self.u8() as f64 / 255.0
    }
    /// An index below `n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        self.u8() as usize % n.max(1)
    }
}

/// The built-in surfaces the inputs start from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// `generate::disk(1..=3)`: 7, 19 or 37 vertices, one boundary.
    Disk,
    /// `generate::icosphere(0 or 1)`: 12 or 42 vertices, closed genus 0.
    Sphere,
    /// `generate::torus` with 3–8 × 3–6 vertices, closed genus 1.
    Torus,
    /// `generate::open_cylinder` with 3–10 × 2–4 vertices, two boundaries (in E³).
    Cylinder,
    /// `generate::annulus` with 3–12 × 2–4 vertices, two boundaries (planar).
    Annulus,
    /// `generate::disk_with_holes(2 or 3, 2)`: 29 or 42 vertices, 3 or 4 boundaries (planar).
    Holes,
}

impl Shape {
    /// Every shape.
    pub const ALL: [Shape; 6] = [Shape::Disk, Shape::Sphere, Shape::Torus, Shape::Cylinder, Shape::Annulus, Shape::Holes];
}

/// The unperturbed mesh of a shape, sized by the next input bytes.
pub fn base_mesh(shape: Shape, b: &mut Bytes) -> Option<Mesh> {
    let (s1, s2, s3) = (b.u8() as usize, b.u8() as usize, b.fraction());
    match shape {
        Shape::Disk => generate::disk(1 + s1 % 3).ok(),
        Shape::Sphere => generate::icosphere(if s1 % 4 == 3 { 1 } else { 0 }).ok(),
        Shape::Torus => generate::torus(1.0, 0.15 + 0.7 * s3, 3 + s1 % 6, 3 + s2 % 4).ok(),
        Shape::Cylinder => generate::open_cylinder(0.3 + s3, 0.2 + 2.0 * s3 * s3, 3 + s1 % 8, 1 + s2 % 3).ok(),
        Shape::Annulus => generate::annulus(0.1 + 0.8 * s3, 1.0, 1 + s2 % 3, 3 + s1 % 10).ok(),
        Shape::Holes => generate::disk_with_holes(2 + s1 % 2, 2).ok(),
    }
}

/// A decoded input surface: the (perturbed) mesh, and per-edge length factors to apply to its
/// induced metric (`None`: the induced metric).
pub struct Surface {
    /// What it was made from.
    pub shape: Shape,
    /// Perturbed positions, the base mesh's triangles.
    pub mesh: Mesh,
    /// Length factors, consumed in edge order (cycled).
    pub length_factors: Option<Vec<f64>>,
    /// Build the half-edge mesh as `conformal flatten` does (`validated_allowing` with
    /// duplicate positions allowed) rather than by `HalfEdgeMesh::new` alone (which accepts
    /// zero-area faces).
    pub validated: bool,
}

/// Bytes → a small perturbed, possibly degenerate surface of the given shape (layout: three
/// size bytes, a mode byte, seven defect-parameter bytes, then the perturbations; see the
/// module doc). `None` only if the shape cannot be generated.
pub fn decode_surface(b: &mut Bytes, shape: Shape) -> Option<Surface> {
    let base = base_mesh(shape, b)?;
    let mode = b.u8();
    let extra = b.u8();
    let (collapse_face, collapse_exp, flat_face, flat_t, special_vertex, special_kind, scale_byte) =
        (b.u8(), b.u8(), b.u8(), b.unit(), b.u8(), b.u8(), b.u8());
    let amplitude = [0.0, 1e-3, 0.05, 0.25][(mode & 3) as usize];
    let mut pos = base.positions().to_vec();
    let tris = base.triangles().to_vec();
    let (nv, nf) = (pos.len(), tris.len());
    if amplitude > 0.0 {
        for p in pos.iter_mut() {
            for c in p.iter_mut() {
                *c += amplitude * b.unit();
            }
        }
    }
    if mode & 4 != 0 && nf > 0 {
        // a vertex collapsed towards a neighbour by 10^-k (k = 16: exactly onto it)
        let t = tris[collapse_face as usize % nf];
        let (a, c) = (t[0] as usize, t[1] as usize);
        let k = collapse_exp % 17;
        let s = if k == 16 { 0.0 } else { 10f64.powi(-(k as i32)) };
        let q = pos[c];
        for i in 0..3 {
            pos[a][i] = q[i] + s * (pos[a][i] - q[i]);
        }
    }
    if mode & 8 != 0 && nf > 0 {
        // a vertex moved onto the line through the opposite edge (a cap or a flat face)
        let t = tris[flat_face as usize % nf];
        let (a, p, q) = (t[2] as usize, pos[t[0] as usize], pos[t[1] as usize]);
        let s = 0.5 + flat_t;
        for i in 0..3 {
            pos[a][i] = p[i] + s * (q[i] - p[i]);
        }
    }
    if mode & 16 != 0 && nv > 1 {
        // an exact duplicate position (allowed by `conformal flatten`)
        let a = special_vertex as usize % nv;
        let c = (a + 1 + scale_byte as usize % (nv - 1)) % nv;
        pos[a] = pos[c];
    }
    if mode & 32 != 0 {
        let s = [1e-300, 1e-150, 1e-20, 1e-8, 1e8, 1e20, 1e150, 1e300][(scale_byte & 7) as usize];
        for p in pos.iter_mut() {
            for c in p.iter_mut() {
                *c *= s;
            }
        }
    }
    if mode & 64 != 0 && nv > 0 {
        // one non-finite or extreme coordinate
        let v = special_vertex as usize % nv;
        let value = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e-300, 5e-324][special_kind as usize % 6];
        pos[v][(special_kind / 6) as usize % 3] = value;
    }
    let length_factors = if mode & 128 != 0 {
        let amp = [0.01, 0.2, 0.9, 3.0][(extra & 3) as usize];
        let n = 8 + (extra >> 2) as usize % 24;
        Some((0..n).map(|_| (1.0 + amp * b.unit()).max(0.0)).collect())
    } else {
        None
    };
    let mesh = Mesh::new(pos, tris).ok()?;
    Some(Surface { shape, mesh, length_factors, validated: extra & 0x80 != 0 })
}

impl Surface {
    /// The half-edge mesh and metric the algorithms take, or `None` when the library refuses
    /// the input (with a typed error whose message is not empty).
    pub fn input(&self) -> Option<(HalfEdgeMesh, EdgeLengths)> {
        let he = if self.validated {
            match validated_allowing(self.mesh.clone(), &[ProblemKind::DuplicateVertex]) {
                Ok((_, he)) => he,
                Err(e) => {
                    assert!(!e.to_string().is_empty(), "empty validation error");
                    return None;
                }
            }
        } else {
            match HalfEdgeMesh::new(&self.mesh) {
                Ok(he) => he,
                Err(e) => {
                    assert!(!e.to_string().is_empty(), "empty half-edge error");
                    return None;
                }
            }
        };
        let l = match EdgeLengths::from_positions(&he, self.mesh.positions()) {
            Ok(l) => l,
            Err(e) => {
                assert!(!e.to_string().is_empty(), "empty metric error");
                return None;
            }
        };
        let l = match &self.length_factors {
            None => l,
            Some(f) => {
                let v: Vec<f64> = l.as_slice().iter().enumerate().map(|(i, x)| x * f[i % f.len()]).collect();
                match EdgeLengths::new_unchecked(&he, v) {
                    Ok(l) => l,
                    Err(e) => {
                        assert!(!e.to_string().is_empty(), "empty metric error");
                        return None;
                    }
                }
            }
        };
        Some((he, l))
    }
}

/// How one input ended (the fuzz targets ignore it; the corpus replay tallies it).
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The input decoded to nothing the algorithm could be called on.
    Skipped,
    /// `Ok`, every check passed.
    Passed,
    /// `Ok` although these checks failed: only for a lenient run (`allow_flips`); with
    /// `CONFORMAL_FUZZ_STRICT=1` it is a finding too.
    OkWithFailedChecks(Vec<String>),
    /// A typed error (the variant name).
    Error(String),
}

/// `CONFORMAL_FUZZ_STRICT=1`: an `Ok` whose report has a failing check is a finding.
pub fn strict() -> bool {
    static STRICT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *STRICT.get_or_init(|| std::env::var("CONFORMAL_FUZZ_STRICT").map(|v| v == "1").unwrap_or(false))
}

/// The contract of one check: a name; a value that is not NaN nor infinite (`f64::MAX`, the
/// `UNBOUNDED` marker, only when failing); a finite tolerance; `pass` only when the value is
/// within a real (finite, not `f64::MAX`) tolerance.
pub fn check_ok(c: &Check) {
    assert!(!c.name.is_empty(), "check without a name: {c:?}");
    assert!(!c.value.is_nan(), "check {}: NaN value ({})", c.name, c.detail);
    assert!(c.value.is_finite(), "check {}: infinite value {} ({})", c.name, c.value, c.detail);
    if c.value == f64::MAX {
        assert!(!c.pass, "check {}: UNBOUNDED value passes", c.name);
    }
    assert!(c.tolerance.is_finite(), "check {}: tolerance {} is not finite", c.name, c.tolerance);
    if c.pass {
        assert!(c.tolerance < f64::MAX, "check {}: passes with an f64::MAX tolerance", c.name);
        assert!(c.value <= c.tolerance, "check {}: passes with value {} > tolerance {}", c.name, c.value, c.tolerance);
    }
}

/// The finiteness contract of a report (nested stages included): every check per
/// [`check_ok`], residuals, measurements and timings finite.
pub fn report_ok(r: &Report) {
    for c in &r.checks {
        check_ok(c);
    }
    for (i, x) in r.residuals.iter().enumerate() {
        assert!(x.is_finite(), "{}: residual {i} is {x}", r.algorithm);
    }
    for m in &r.measurements {
        assert!(m.value.is_finite(), "{}: measurement {} is {}", r.algorithm, m.name, m.value);
    }
    for t in &r.timings {
        assert!(t.seconds.is_finite() && t.seconds >= 0.0, "{}: timing {} is {}", r.algorithm, t.stage, t.seconds);
    }
    for s in &r.stages {
        report_ok(s);
    }
}

/// The outcome of an `Ok` with this report: `Passed`, or — only for a run that asked to be
/// lenient (`report.lenient`) — the failing checks. A non-lenient `Ok` with a failed check
/// breaks the verdict policy (every algorithm gates its checks) and is a finding.
pub fn ok_outcome(r: &Report) -> Outcome {
    report_ok(r);
    let failed: Vec<String> = r.failed_checks().iter().map(|c| conformal::report::failed_check_line(c)).collect();
    if failed.is_empty() {
        return Outcome::Passed;
    }
    assert!(r.lenient, "{}: Ok with failed checks from a run that was not lenient: {failed:?}", r.algorithm);
    assert!(!strict(), "{}: Ok with failed checks: {failed:?}", r.algorithm);
    Outcome::OkWithFailedChecks(failed)
}

thread_local! {
    static ENFORCE_KNOWN: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// A finding of the `verify` campaign: `verify::gauss_bonnet::gauss_bonnet` failed valid
/// Euclidean metrics whose side lengths span more than ~2^1000 within one face (a needle with
/// sides 1e308 and 1e-12: after rescaling the longest side to 1 the short one was subnormal or
/// zero and the corner angles collapsed to 0/0). Fixed for E² (the half-angle tangents are
/// evaluated as mantissa × 2^exponent, and `Pow2Scale` no longer uses a negative `powi`, which
/// is 0 below 2^-1023); the property is enforced there. Still tolerated for λ ≠ 0 (H², S²), not
/// seen failing. Reproducer: `fuzz/regressions/verify/known-gauss-bonnet-extreme-ratio`,
/// replayed by `gauss_bonnet_extreme_ratio_stays_fixed`.
pub const KNOWN_GAUSS_BONNET_EXTREME_RATIO: &str =
    "known failure (verify/src/gauss_bonnet.rs): a valid H2/S2 metric with side ratios beyond ~2^1000 in one face fails Gauss-Bonnet";

/// A property that a known, reported finding (`issue`) breaks: a panic only inside
/// [`enforce_known`] or under [`strict`], so that campaigns keep exploring past it.
pub fn known(issue: &str, holds: bool, detail: impl FnOnce() -> String) {
    if !holds && (ENFORCE_KNOWN.with(|e| e.get()) || strict()) {
        panic!("{issue}: {}", detail());
    }
}

/// Run `f` with the known findings' properties enforced (see [`known`]).
pub fn enforce_known<T>(f: impl FnOnce() -> T) -> T {
    ENFORCE_KNOWN.with(|e| e.set(true));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    ENFORCE_KNOWN.with(|e| e.set(false));
    r.unwrap_or_else(|p| std::panic::resume_unwind(p))
}

/// Every point finite.
pub fn finite_points<const N: usize>(what: &str, pts: &[[f64; N]]) {
    for (i, p) in pts.iter().enumerate() {
        assert!(p.iter().all(|x| x.is_finite()), "{what}: point {i} is {p:?}");
    }
}
