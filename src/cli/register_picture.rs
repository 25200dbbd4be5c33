//! The registration pictures of `conformal register --png / --compare` and of the demo: what
//! each row shows (the checker of the source's own parameterisation, the images, the flip
//! marks) is chosen here; the drawing is [`conformal::render::registration`].
//!
//! * **Source checkerboard**: the source's disk harmonic map coordinates
//!   (`maps::harmonic::disk_harmonic_map`, 12 cells across) when the source is a topological
//!   disk and the map is computed, else a 3D checkerboard of its positions (cubes of 1/12 of
//!   its bounding-box diagonal, [`checker_colors_3d`]).
//! * **Flip marks**: the Euclidean method's own disk images when it hands them back (exact
//!   orientation in the target's disk chart: the same faces as its `flipped_faces`), else the
//!   orientation of each image triangle in the planes of the target faces holding its corners'
//!   images ([`image_flips`], exact signs on projected coordinates). That is the orientation
//!   of the piecewise-linear MAP in 3D, not the hyperbolic certificate (geodesic triangles in
//!   the target's hyperbolic charts), so the two can differ: the row counts the red faces
//!   that lie outside the hyperbolic certificate (the boundary ears the landmarked pipeline
//!   trims, `topology::landmark_cut::trim_boundary_ears`; their vertices are placed by
//!   `registration::ears` so that this same piecewise-linear rule orients them, checked by
//!   `registration_ear_faces_oriented`, so the count is 0 when that check passes) apart, and
//!   the label states both numbers when they differ.
use conformal::maps::harmonic::{disk_harmonic_map, exact_orientation, DiskMapOptions};
use conformal::mesh::Mesh;
use conformal::metric::EdgeLengths;
use conformal::registration::euclidean::{register_euclidean_with_disks, DiskImages};
use conformal::registration::{register, Method, RegisterError, RegisterParams, Registration};
use conformal::render::registration::{checker_colors, checker_colors_3d, comparison_picture, image_flips, PictureRow};
use conformal::render::png::Canvas;
use conformal::render::Rgb;
use conformal::report::CheckPolicy;
use conformal::topology::landmark_cut::trim_boundary_ears;
use conformal::HalfEdgeMesh;

/// Checker cells across the source parameterisation.
pub const CELLS: usize = 12;

/// Per-face checker colours of the source and the parameterisation they come from
/// (`"disk"` or `"3d"`), module doc.
pub fn source_checker(src: &Mesh) -> (Vec<Rgb>, &'static str) {
    let disk = HalfEdgeMesh::new(src).ok().and_then(|he| {
        let l = EdgeLengths::from_positions(&he, src.positions()).ok()?;
        disk_harmonic_map(&he, &l, &DiskMapOptions { policy: CheckPolicy::Lenient, ..Default::default() }).ok()
    });
    match disk {
        Some((d, _)) if d.uv.len() == src.n_vertices() && d.uv.iter().all(|p| p[0].is_finite() && p[1].is_finite()) => {
            (checker_colors(src.triangles(), &d.uv, CELLS), "disk")
        }
        _ => (checker_colors_3d(src.triangles(), src.positions(), CELLS), "3d"),
    }
}

/// Per source face: marked flipped in the picture (module doc). `disks`: the Euclidean
/// method's disk images, when it gave them.
pub fn flip_marks(src: &Mesh, tgt: &Mesh, reg: &Registration, image: &[[f64; 3]], disks: Option<&DiskImages>) -> Vec<bool> {
    match disks {
        Some(d) => {
            let mut mark = vec![false; src.n_faces()];
            let (flipped, zero) = exact_orientation(src.triangles(), &d.source_uv);
            for f in flipped.iter().chain(&zero) {
                mark[f.idx()] = true;
            }
            mark
        }
        None => image_flips(src.triangles(), &reg.map.target_face, image, tgt.positions(), tgt.triangles()),
    }
}

/// Run one method (lenient: a failed check still gives its registration); the Euclidean
/// method also hands back its disk images.
pub fn run_method(src: &Mesh, tgt: &Mesh, params: &RegisterParams, method: Method) -> Result<(Registration, Option<DiskImages>), RegisterError> {
    let p = RegisterParams { method, policy: CheckPolicy::Lenient, ..params.clone() };
    let r = match method {
        Method::Euclidean => register_euclidean_with_disks(src, tgt, &p).map(|(r, d)| (r, Some(d))),
        Method::Hyperbolic => register(src, tgt, &p).map(|r| (r, None)),
    };
    match r {
        Err(RegisterError::CheckFailed(f)) => match f.into_result::<Registration>() {
            Some(reg) => Ok((reg, None)),
            None => Err(RegisterError::Unsupported { method: method.name(), detail: "a failed check without its registration".into() }),
        },
        other => other,
    }
}

/// One drawn row: the images, the marks, the label, and the figures the label states.
#[derive(Debug, Clone)]
pub struct Row {
    /// `"hyperbolic"` / `"euclidean"`.
    pub method: &'static str,
    /// Per source vertex its image on the target (empty when the method failed).
    pub image: Vec<[f64; 3]>,
    /// Per source face: marked red.
    pub marked: Vec<bool>,
    /// The method's certified / counted flips (`Registration::flipped_faces`), `None` on an error.
    pub flipped_faces: Option<usize>,
    /// The method's flipped-area ratio.
    pub flipped_area_ratio: Option<f64>,
    /// Per source face: outside the method's certificate (the hyperbolic method's trimmed
    /// boundary ears; empty when none).
    pub outside: Vec<bool>,
    /// The method's error, when it gave no map.
    pub error: Option<String>,
}

impl Row {
    /// A row from a method's outcome.
    pub fn new(src: &Mesh, tgt: &Mesh, method: Method, outcome: &Result<(Registration, Option<DiskImages>), RegisterError>) -> Row {
        match outcome {
            Ok((reg, disks)) => Row::of(src, tgt, reg, disks.as_ref()),
            Err(e) => Row {
                method: method.name(),
                image: Vec::new(),
                marked: Vec::new(),
                flipped_faces: None,
                flipped_area_ratio: None,
                outside: Vec::new(),
                error: Some(e.to_string()),
            },
        }
    }

    /// A row from a registration (and the Euclidean method's disk images).
    pub fn of(src: &Mesh, tgt: &Mesh, reg: &Registration, disks: Option<&DiskImages>) -> Row {
        let image = reg.map.image_positions(tgt.positions(), tgt.triangles());
        let marked = flip_marks(src, tgt, reg, &image, disks);
        let mut outside = Vec::new();
        if reg.method == Method::Hyperbolic {
            if let Ok(t) = trim_boundary_ears(src) {
                outside = vec![false; src.n_faces()];
                for f in &t.removed_faces {
                    if let Some(o) = outside.get_mut(f.idx()) {
                        *o = true;
                    }
                }
            }
        }
        Row {
            outside,
            method: reg.method.name(),
            image,
            marked,
            flipped_faces: Some(reg.flipped_faces),
            flipped_area_ratio: Some(reg.flipped_area_ratio),
            error: None,
        }
    }

    /// Faces drawn red.
    pub fn n_marked(&self) -> usize {
        self.marked.iter().filter(|&&m| m).count()
    }

    /// Faces drawn red that lie outside the method's certificate.
    pub fn n_marked_outside(&self) -> usize {
        self.marked.iter().zip(&self.outside).filter(|(&m, &o)| m && o).count()
    }

    /// The label written on the row.
    pub fn label(&self) -> String {
        match (self.flipped_faces, self.flipped_area_ratio, &self.error) {
            (Some(n), Some(a), _) => {
                let (m, o) = (self.n_marked(), self.n_marked_outside());
                let drawn = match (m == n, o) {
                    (true, _) => String::new(),
                    (false, 0) => format!(", {m} red"),
                    (false, o) => format!(", {m} red ({o} of them ears)"),
                };
                format!("{}: {n} flipped faces ({:.3} % of the area){drawn}", self.method, 100.0 * a)
            }
            (_, _, Some(e)) => {
                let e: String = e.chars().filter(|c| c.is_ascii()).take(60).collect();
                format!("{}: no map ({e})", self.method)
            }
            _ => self.method.to_string(),
        }
    }

    /// What the report says about the row.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "method": self.method,
            "flipped_faces": self.flipped_faces,
            "flipped_area_ratio": self.flipped_area_ratio,
            "marked_faces": self.n_marked(),
            "marked_outside_certificate": self.n_marked_outside(),
            "error": self.error,
        })
    }
}

/// The picture of the rows (one per method) over the same source.
pub fn picture(src: &Mesh, colors: &[Rgb], rows: &[Row], size: usize) -> Canvas {
    let pr: Vec<PictureRow> = rows.iter().map(|r| PictureRow { label: r.label(), image: &r.image, flipped: &r.marked }).collect();
    comparison_picture(src.triangles(), src.positions(), colors, &pr, size)
}
