//! `conformal demo [--out DIR]`: runs on built-in meshes (no input needed) and writes a
//! Markdown report with pictures into a folder. Each section is one capability.
use clap::Args;
use conformal::mesh::generate;
use conformal::mesh::halfedge::HalfEdgeMesh;
use conformal::mesh::Mesh;
use conformal::metric::{angles, curvature, lengths::EdgeLengths};
use conformal::render;
use conformal::topology::{cut, tree_cotree};
use std::fmt::Write as _;
use std::path::Path;

/// Arguments of `conformal demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Output folder (created if missing).
    #[arg(long, short, default_value = "demo-out")]
    pub out: std::path::PathBuf,
}

/// Every check the demo's algorithms ran, by case: the demo runs each algorithm leniently
/// (`CheckPolicy::Lenient`) so that one failure does not hide the others, then applies the
/// verdict itself: exit 3 and one stderr line per failed check when any check failed.
#[derive(Default)]
struct Verdict {
    /// `(case, report)` of every algorithm run.
    cases: Vec<(String, conformal::Report)>,
    /// Section-level comparisons against analytic values that failed (`what: detail`).
    failed_comparisons: Vec<String>,
}

impl Verdict {
    fn record(&mut self, case: &str, report: &conformal::Report) {
        log::info!("demo: {case} done ({} cases)", self.cases.len() + 1);
        self.cases.push((case.to_string(), report.clone()));
    }
    /// A comparison of the demo itself (computed vs analytic): passes when `ok`.
    fn compare(&mut self, ok: bool, what: String) -> bool {
        if !ok {
            self.failed_comparisons.push(what);
        }
        ok
    }
    fn failed_lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (case, r) in &self.cases {
            for c in r.failed_checks() {
                let mut c = c.clone();
                c.detail = format!("{case}: {}", c.detail);
                out.push(conformal::report::failed_check_line(&c));
            }
        }
        out.extend(self.failed_comparisons.iter().map(|w| format!("check demo_comparison: {w}")));
        out
    }
    fn n_checks(&self) -> usize {
        self.cases.iter().map(|(_, r)| r.all_checks().len()).sum()
    }
    /// 0 when every check passed, else 3 (the failed checks printed on stderr).
    fn exit_code(&self) -> i32 {
        let lines = self.failed_lines();
        for l in &lines {
            eprintln!("{l}");
        }
        if lines.is_empty() {
            0
        } else {
            3
        }
    }
    fn json(&self) -> serde_json::Value {
        let cases: Vec<serde_json::Value> = self
            .cases
            .iter()
            .map(|(case, r)| serde_json::json!({"case": case, "algorithm": r.algorithm, "checks": r.all_checks(), "measurements": r.measurements}))
            .collect();
        serde_json::json!({
            "all_checks_passed": self.failed_lines().is_empty(),
            "n_checks": self.n_checks(),
            "failed": self.failed_lines(),
            "cases": cases,
        })
    }
}

fn lenient() -> conformal::report::CheckPolicy {
    conformal::report::CheckPolicy::Lenient
}

/// Run the demo; returns the exit code or a one-line error.
pub fn run(args: DemoArgs) -> Result<i32, String> {
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let mut md = String::new();
    let _ = writeln!(md, "# conformal demo\n");
    let _ = writeln!(
        md,
        "Built-in meshes only; every number below was computed by this run and checked by the \
         `verify` crate where a check applies.\n"
    );
    let mut v = Verdict::default();
    topology_section(&args.out, &mut md, &mut v)?;
    harmonic_section(&args.out, &mut md, &mut v)?;
    holomorphic_section(&args.out, &mut md, &mut v)?;
    ricci_section(&args.out, &mut md, &mut v)?;
    pants_section(&args.out, &mut md, &mut v)?;
    registration_section(&args.out, &mut md, &mut v)?;
    spectrum_section(&mut md, &mut v)?;
    colon_section(&args.out, &mut md, &mut v)?;
    let failed = v.failed_lines();
    let _ = writeln!(md, "## Verdict
");
    let _ = writeln!(md, "{} checks from `verify` over {} algorithm runs; failed: {}.
", v.n_checks(), v.cases.len(), failed.len());
    for f in &failed {
        let _ = writeln!(md, "* {f}");
    }
    let path = args.out.join("report.md");
    std::fs::write(&path, md).map_err(|e| format!("{}: {e}", path.display()))?;
    let jpath = args.out.join("checks.json");
    let json = serde_json::to_string_pretty(&v.json()).map_err(|e| e.to_string())?;
    std::fs::write(&jpath, json).map_err(|e| format!("{}: {e}", jpath.display()))?;
    super::progress::clear();
    println!("wrote {} and {}", path.display(), jpath.display());
    let code = v.exit_code();
    if code != 0 {
        eprintln!("demo: {} checks did not pass; they are listed in {}", failed.len(), path.display());
    }
    Ok(code)
}

/// The built-in meshes shown in the topology section.
fn builtin_meshes() -> Result<Vec<(&'static str, Mesh)>, String> {
    let e = |x: generate::GenerateError| x.to_string();
    Ok(vec![
        ("icosphere(3)", generate::icosphere(3).map_err(e)?),
        ("torus(1, 0.4, 48, 24)", generate::torus(1.0, 0.4, 48, 24).map_err(e)?),
        ("genus_surface(2, 8)", generate::genus_surface(2, 8).map_err(e)?),
        ("genus_surface(3, 8)", generate::genus_surface(3, 8).map_err(e)?),
        ("disk(12)", generate::disk(12).map_err(e)?),
        ("annulus(0.4, 1, 8, 48)", generate::annulus(0.4, 1.0, 8, 48).map_err(e)?),
        ("disk_with_holes(3, 8)", generate::disk_with_holes(3, 8).map_err(e)?),
        ("open_cylinder(1, 2, 32, 16)", generate::open_cylinder(1.0, 2.0, 32, 16).map_err(e)?),
    ])
}

fn file_stem(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect::<String>().trim_matches('_').to_string()
}

/// Topology and curvature: χ, genus, boundaries, Gauss–Bonnet, tree–cotree generators and
/// the fundamental domain of every built-in mesh; curvature pictures.
fn topology_section(out: &Path, md: &mut String, v: &mut Verdict) -> Result<bool, String> {
    let _ = writeln!(md, "## Topology and curvature\n");
    let _ = writeln!(
        md,
        "Angle-deficit curvature (Def. 3.7) from the induced edge lengths; Gauss–Bonnet residual \
         |ΣK − 2πχ| (Thm 3.8); 2g tree–cotree generators (§3.1); slicing along the cut graph must \
         give a disk (χ = 1, one boundary loop).\n"
    );
    let _ = writeln!(md, "| mesh | V | E | F | χ | genus | boundary loops | GB residual | generators | fundamental domain χ / loops | picture |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    let mut ok = true;
    for (name, mesh) in builtin_meshes()? {
        let he = HalfEdgeMesh::new(&mesh).map_err(|e| format!("{name}: {e}"))?;
        let l = EdgeLengths::from_positions(&he, mesh.positions()).map_err(|e| format!("{name}: {e}"))?;
        let ang = angles::corner_angles(&he, &l).map_err(|e| format!("{name}: {e}"))?;
        let k = curvature::vertex_curvature(&he, &ang).map_err(|e| format!("{name}: {e}"))?;
        let gb = curvature::gauss_bonnet_residual(&he, &k).map_err(|e| format!("{name}: {e}"))?;
        let tol = 1e-9 * (he.n_vertices() + he.n_faces()) as f64;
        ok &= v.compare(gb <= tol, format!("{name}: Gauss-Bonnet residual {gb:e} > {tol:e}"));
        let gens = tree_cotree::generators(&he, l.as_slice(), None).map_err(|e| format!("{name}: {e}"))?;
        let genus = he.genus();
        ok &= v.compare(
            Some(gens.genus_loops.len()) == genus.map(|g| 2 * g),
            format!("{name}: {} generators for genus {genus:?}", gens.genus_loops.len()),
        );
        let (fd_chi, fd_loops) = if gens.genus_loops.is_empty() && he.boundary_loops().len() <= 1 {
            (he.euler_characteristic(), he.boundary_loops().len())
        } else {
            let s = cut::fundamental_domain(&he, l.as_slice()).map_err(|e| format!("{name}: {e}"))?;
            ok &= v.compare(
                s.mesh.euler_characteristic() == 1 && s.mesh.boundary_loops().len() == 1,
                format!("{name}: fundamental domain is not a disk"),
            );
            (s.mesh.euler_characteristic(), s.mesh.boundary_loops().len())
        };
        // picture: faces coloured by the mean curvature density of their corners
        let face_k: Vec<f64> = he
            .triangles()
            .iter()
            .map(|t| t.iter().map(|&v| k[v as usize]).sum::<f64>() / 3.0)
            .collect();
        let lim = face_k.iter().fold(0.0f64, |a, &b| a.max(b.abs())).max(1e-12);
        let colors = render::face_colors(&face_k, Some((-lim, lim)));
        let png = format!("topology_{}.png", file_stem(name));
        let cv = render::png::draw_surface(mesh.triangles(), mesh.positions(), &colors, 0.6, 0.5, 360);
        cv.write_png(&out.join(&png)).map_err(|e| format!("{png}: {e}"))?;
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {} | {} | {} | {} | {gb:.2e} | {} | {fd_chi} / {fd_loops} | ![]({png}) |",
            he.n_vertices(),
            he.n_edges(),
            he.n_faces(),
            he.euler_characteristic(),
            genus.map(|g| g.to_string()).unwrap_or_else(|| "–".into()),
            he.boundary_loops().len(),
            gens.genus_loops.len(),
        );
    }
    let _ = writeln!(md, "\nAll topology checks passed: **{ok}**.\n");
    Ok(ok)
}

/// Holomorphic 1-forms and genus-0 maps against their analytic values: the flat torus of a
/// torus of revolution, the module of a planar annulus and of a cylinder, a slit map.
fn holomorphic_section(out: &Path, md: &mut String, v: &mut Verdict) -> Result<bool, String> {
    use conformal::maps::holomorphic::{torus_map, HolomorphicParams};
    use conformal::maps::slit::{annulus_map_with, rectangle_map_with, slit_map_with, SlitParams};
    let _ = writeln!(md, "## Holomorphic 1-forms, annuli and slit maps (§3.4, §6.4.2)\n");
    let _ = writeln!(md, "| surface | quantity | computed | analytic | relative error | flips | picture |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    let mut ok = true;
    let e = |x: generate::GenerateError| x.to_string();
    let prep = |m: &Mesh| -> Result<(HalfEdgeMesh, EdgeLengths), String> {
        let he = HalfEdgeMesh::new(m).map_err(|e| e.to_string())?;
        let l = EdgeLengths::from_positions(&he, m.positions()).map_err(|e| e.to_string())?;
        Ok((he, l))
    };
    let flips = |rep: &conformal::Report| -> String {
        rep.checks
            .iter()
            .find(|c| c.name.contains("flip"))
            .map(|c| format!("{}", c.value))
            .unwrap_or_else(|| "–".into())
    };
    // torus of revolution R = 3, r = 1: reduced τ = i·√(R²−r²)/r
    let (big_r, r) = (3.0f64, 1.0f64);
    let torus = generate::torus(big_r, r, 120, 40).map_err(e)?;
    let (he, l) = prep(&torus)?;
    let (t, rep) = torus_map(&he, &l, &HolomorphicParams { policy: lenient(), ..Default::default() }).map_err(|e| format!("torus: {e}"))?;
    v.record("torus R=3, r=1", &rep);
    let want = (big_r * big_r - r * r).sqrt() / r;
    let err = ((t.tau[0]).powi(2) + (t.tau[1] - want).powi(2)).sqrt() / want;
    ok &= v.compare(err < 1e-3, format!("torus R=3, r=1: relative tau error {err:e} > 1e-3")) && rep.all_passed();
    let colors = vec![[120u8, 170, 220]; t.sliced.triangles.len()];
    let (cv, _) = render::png::draw_layout(&t.sliced.triangles, &t.uv, &colors, Some([40, 40, 40]), 480);
    cv.write_png(&out.join("torus_flat.png")).map_err(|e| e.to_string())?;
    let _ = writeln!(
        md,
        "| torus R=3, r=1 ({} V) | τ (reduced) | {:.6} + {:.6}i | {want:.6}i | {err:.1e} | {} | ![](torus_flat.png) |",
        he.n_vertices(),
        t.tau[0],
        t.tau[1],
        flips(&rep)
    );
    // planar annulus r = 0.4 .. 1: module ln(R/r)/2π
    let ann = generate::annulus(0.4, 1.0, 30, 160).map_err(e)?;
    let (he, l) = prep(&ann)?;
    let slit_params = SlitParams { policy: lenient(), ..Default::default() };
    let (a, rep) = annulus_map_with(&he, &l, &slit_params).map_err(|e| format!("annulus: {e}"))?;
    v.record("planar annulus", &rep);
    let want = (1.0f64 / 0.4).ln() / std::f64::consts::TAU;
    let got = a.module.unwrap_or(f64::NAN);
    let err = (got - want).abs() / want;
    ok &= v.compare(err < 1e-3, format!("planar annulus: relative module error {err:e} > 1e-3")) && rep.all_passed();
    let colors = vec![[230u8, 180, 120]; a.triangles.len()];
    let (cv, _) = render::png::draw_layout(&a.triangles, &a.uv, &colors, Some([40, 40, 40]), 480);
    cv.write_png(&out.join("annulus.png")).map_err(|e| e.to_string())?;
    let _ = writeln!(md, "| planar annulus r = 0.4, R = 1 | module | {got:.6} | {want:.6} | {err:.1e} | {} | ![](annulus.png) |", flips(&rep));
    // open cylinder radius 1, height 2: module h/2πr
    let cyl = generate::open_cylinder(1.0, 2.0, 120, 40).map_err(e)?;
    let (he, l) = prep(&cyl)?;
    let (q, rep) = rectangle_map_with(&he, &l, &slit_params).map_err(|e| format!("cylinder: {e}"))?;
    v.record("cylinder", &rep);
    let want = 2.0 / std::f64::consts::TAU;
    let got = q.module.unwrap_or(f64::NAN);
    let err = (got - want).abs() / want;
    ok &= v.compare(err < 1e-3, format!("cylinder: relative module error {err:e} > 1e-3")) && rep.all_passed();
    let colors = vec![[150u8, 210, 150]; q.triangles.len()];
    let (cv, _) = render::png::draw_layout(&q.triangles, &q.uv, &colors, Some([40, 40, 40]), 480);
    cv.write_png(&out.join("cylinder_rectangle.png")).map_err(|e| e.to_string())?;
    let _ = writeln!(md, "| cylinder r=1, h=2 | module | {got:.6} | {want:.6} | {err:.1e} | {} | ![](cylinder_rectangle.png) |", flips(&rep));
    // circular slit map of a rectangle with 3 holes
    let holes = generate::disk_with_holes(3, 12).map_err(e)?;
    let (he, l) = prep(&holes)?;
    let (s, rep) = slit_map_with(&he, &l, &slit_params).map_err(|e| format!("slit: {e}"))?;
    v.record("rectangle with 3 holes (slit map)", &rep);
    let spread = s.boundaries.iter().map(|b| b.radius_spread).fold(0.0f64, f64::max);
    ok &= v.compare(spread < 1e-8, format!("slit map: boundary radius spread {spread:e} > 1e-8")) && rep.all_passed();
    let colors = vec![[200u8, 160, 220]; s.triangles.len()];
    let (mut cv, view) = render::png::draw_layout(&s.triangles, &s.uv, &colors, Some([120, 120, 120]), 480);
    // the boundary images (outer circle, inner circle, slits) in red
    for i in 0..he.boundary_loops().len() {
        let lv = he.boundary_loop_vertices(i);
        for k in 0..lv.len() {
            let (a, b) = (s.uv[lv[k].idx()], s.uv[lv[(k + 1) % lv.len()].idx()]);
            cv.line(view.px(a), view.px(b), [220, 30, 30]);
        }
    }
    cv.write_png(&out.join("slit_map.png")).map_err(|e| e.to_string())?;
    let _ = writeln!(
        md,
        "| rectangle with 3 holes | max radius spread of a boundary image | {spread:.1e} | 0 | – | {} | ![](slit_map.png) |",
        flips(&rep)
    );
    let _ = writeln!(md, "\nAll holomorphic-map checks passed: **{ok}**.\n");
    Ok(ok)
}

/// Harmonic maps: a curved disk to the unit disk (Eq. 4.8), an ellipsoid to the sphere
/// (§3.3), a planar rectangle as a quadrilateral (module and reciprocity).
fn harmonic_section(out: &Path, md: &mut String, v: &mut Verdict) -> Result<bool, String> {
    use conformal::maps::harmonic::{disk_harmonic_map, DiskMapOptions};
    use conformal::maps::quadrilateral::{quadrilateral_map, QuadOptions};
    use conformal::maps::spherical::{spherical_conformal_map, SphereOptions};
    let _ = writeln!(md, "## Harmonic maps (Eq. 4.8, §3.3)\n");
    let mut ok = true;
    let e = |x: generate::GenerateError| x.to_string();
    // a paraboloid cap z = 0.6(1 − r²) over the built-in disk
    let disk = generate::disk(20).map_err(e)?;
    let (pos, tri, _) = disk.clone().into_parts();
    let cap: Vec<[f64; 3]> = pos.iter().map(|p| [p[0], p[1], 0.6 * (1.0 - p[0] * p[0] - p[1] * p[1])]).collect();
    let cap = Mesh::new(cap, tri).map_err(|e| e.to_string())?;
    let he = HalfEdgeMesh::new(&cap).map_err(|e| e.to_string())?;
    let l = EdgeLengths::from_positions(&he, cap.positions()).map_err(|e| e.to_string())?;
    let (dm, rep) = disk_harmonic_map(&he, &l, &DiskMapOptions { policy: lenient(), ..Default::default() }).map_err(|e| format!("disk map: {e}"))?;
    v.record("paraboloid cap -> disk", &rep);
    let q = &dm.quality;
    ok &= rep.all_passed();
    let fb = verify::cauchy_riemann::beltrami(he.triangles(), cap.positions(), &dm.uv);
    let mu: Vec<f64> = fb.faces.iter().map(|f| f.as_ref().map(|x| x.abs_mu).unwrap_or(f64::NAN)).collect();
    let colors = render::face_colors(&mu, None);
    let (cv, _) = render::png::draw_layout(he.triangles(), &dm.uv, &colors, Some([60, 60, 60]), 480);
    cv.write_png(&out.join("disk_map.png")).map_err(|e| e.to_string())?;
    let _ = writeln!(
        md,
        "* **Paraboloid cap → unit disk** ({} V, {:?} weights, fallback used: {}): flipped faces {}, zero-area {}, \
         max |μ| {:.3}, mean |μ| {:.4} (colour: |μ| per face, dark = low). ![](disk_map.png)",
        he.n_vertices(),
        dm.weights,
        dm.fell_back,
        q.flipped_faces,
        q.zero_area_faces,
        q.max_beltrami,
        q.mean_beltrami
    );
    // an ellipsoid (icosphere scaled 1.6 × 1 × 0.7) to the unit sphere
    let ico = generate::icosphere(3).map_err(e)?;
    let (pos, tri, _) = ico.into_parts();
    let ell: Vec<[f64; 3]> = pos.iter().map(|p| [1.6 * p[0], p[1], 0.7 * p[2]]).collect();
    let ell = Mesh::new(ell, tri).map_err(|e| e.to_string())?;
    let he = HalfEdgeMesh::new(&ell).map_err(|e| e.to_string())?;
    let l = EdgeLengths::from_positions(&he, ell.positions()).map_err(|e| e.to_string())?;
    let (sm, rep) = spherical_conformal_map(&he, &l, &SphereOptions { policy: lenient(), ..Default::default() }).map_err(|e| format!("sphere map: {e}"))?;
    v.record("ellipsoid -> sphere", &rep);
    let q = &sm.quality;
    ok &= rep.all_passed();
    let colors = vec![[230u8, 200, 120]; he.n_faces()];
    let cv = render::png::draw_surface(he.triangles(), &sm.points, &colors, 0.4, 0.3, 400);
    cv.write_png(&out.join("sphere_map.png")).map_err(|e| e.to_string())?;
    let _ = writeln!(
        md,
        "* **Ellipsoid 1.6 × 1 × 0.7 → unit sphere** ({} V, method {}): flipped faces {} (exact orient3d), \
         mean angle distortion {:.4}, harmonic energy {:.4} (4π = {:.4}). ![](sphere_map.png)",
        he.n_vertices(),
        sm.method,
        q.flipped_faces,
        q.mean_angle_distortion,
        q.harmonic_energy,
        4.0 * std::f64::consts::PI
    );
    // the rectangle [0, 2] × [0, 1] as a quadrilateral: module 1/2 (height/width with the
    // first side along the long edge), and M·M̃ = 1
    let (nx, ny) = (40usize, 20usize);
    let mut pos = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            pos.push([2.0 * i as f64 / nx as f64, j as f64 / ny as f64, 0.0]);
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut tri = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            tri.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tri.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let rect = Mesh::new(pos, tri).map_err(|e| e.to_string())?;
    let he = HalfEdgeMesh::new(&rect).map_err(|e| e.to_string())?;
    let l = EdgeLengths::from_positions(&he, rect.positions()).map_err(|e| e.to_string())?;
    let corners = [
        conformal::VertexId(id(0, 0)),
        conformal::VertexId(id(nx, 0)),
        conformal::VertexId(id(nx, ny)),
        conformal::VertexId(id(0, ny)),
    ];
    let (qm, rep) = quadrilateral_map(&he, &l, corners, &QuadOptions { policy: lenient(), ..Default::default() }).map_err(|e| format!("quad: {e}"))?;
    v.record("rectangle 2 x 1 as a quadrilateral", &rep);
    let err = (qm.module - 0.5).abs() / 0.5;
    ok &= v.compare(err < 1e-3, format!("quadrilateral: relative module error {err:e} > 1e-3")) && rep.all_passed();
    let _ = writeln!(
        md,
        "* **Rectangle 2 × 1 as a quadrilateral**: module {:.6} (analytic 0.5, relative error {err:.1e}), \
         M(Q)·M(Q̃) = {:.6} (a-posteriori error {:.1e}).",
        qm.module, qm.reciprocal_product, qm.reciprocity_error
    );
    let _ = writeln!(md, "\nAll harmonic-map checks passed: **{ok}**.\n");
    Ok(ok)
}

/// Discrete Ricci flow and uniformization (§3.5, Alg. 2): a genus-2 and a genus-3 surface to
/// H² with their Fuchsian groups and Poincaré-disk tilings, a torus to E² (τ cross-checked
/// against the holomorphic 1-form), an ellipsoid to S².
/// `genus_surface(2, 8)` bent by a smooth asymmetric map (the pants and registration sections).
fn bent_genus2() -> Result<Mesh, String> {
    let sym = generate::genus_surface(2, 8).map_err(|e| e.to_string())?;
    let ext = sym.positions().iter().fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()).max(p[2].abs()));
    let bent: Vec<[f64; 3]> = sym
        .positions()
        .iter()
        .map(|p| {
            let (x, y) = (p[0] / ext, p[1] / ext);
            [p[0] + 0.12 * ext * y * y, p[1] + 0.10 * ext * (1.7 * x).sin(), p[2] + 0.15 * ext * x * (y + 0.3)]
        })
        .collect();
    Mesh::new(bent, sym.triangles().to_vec()).map_err(|e| e.to_string())
}

/// Pants decomposition and right-angled hexagons of a genus-2 surface (dissertation §4.4.3–4.4.4,
/// Alg. 4): 2 pants, 3 cutting geodesics, 4 hexagons, 4 hexagon meshes.
fn pants_section(out: &Path, md: &mut String, v: &mut Verdict) -> Result<bool, String> {
    use conformal::registration::pants::{decompose, word_text, PantsDecomposition, PantsParams};
    use conformal::registration::PantsError;
    use conformal::ricci::uniformize::{uniformize, UniformizeParams};
    let _ = writeln!(md, "## Pants decomposition and right-angled hexagons (§4.4.3–4.4.4, Alg. 4)\n");
    // bent asymmetrically (as in the registration section): on the exactly symmetric built-in
    // surface the seams pass within rounding of mesh vertices (README, Known limitations)
    let name = "genus_surface(2, 8), bent";
    let mesh = bent_genus2().map_err(|e| format!("{name}: {e}"))?;
    let he = HalfEdgeMesh::new(&mesh).map_err(|e| format!("{name}: {e}"))?;
    let l = EdgeLengths::from_positions(&he, mesh.positions()).map_err(|e| format!("{name}: {e}"))?;
    let uni = uniformize(&he, &l, &UniformizeParams { policy: lenient(), ..Default::default() })
        .map_err(|e| format!("{name}: {e}"))?;
    let pp = PantsParams { policy: lenient(), ..Default::default() };
    let d = match decompose(&uni, Some(mesh.positions()), &pp) {
        Ok(d) => d,
        Err(PantsError::CheckFailed(f)) => {
            f.into_result::<PantsDecomposition>().ok_or_else(|| format!("{name}: check failure without a result"))?
        }
        Err(e) => return Err(format!("{name}: {e}")),
    };
    v.record(&format!("{name}: pants decomposition"), &d.report);
    let curves: Vec<String> = d.curves.iter().map(|c| format!("{} ({:.4})", word_text(&c.word), c.length)).collect();
    let n_hex: usize = d.pants.iter().map(|p| p.hexagons.hexagons.len()).sum();
    let cv = super::pants::picture(&he, mesh.positions(), &d, 400);
    let png = out.join("pants_genus2.png");
    cv.write_png(&png).map_err(|e| format!("{}: {e}", png.display()))?;
    let ok = d.report.all_passed();
    let _ = writeln!(
        md,
        "{name}: {} pants, {} cutting geodesics (word (hyperbolic length): {}), {} hexagons; checks {}.\n\n\
         ![pants](pants_genus2.png)\n",
        d.pants.len(),
        d.curves.len(),
        curves.join(", "),
        n_hex,
        if ok { "pass" } else { "FAIL" }
    );
    Ok(ok)
}

/// Surface registration (ch. 4): the hyperbolic harmonic map of a genus-2 surface onto its
/// moved midpoint subdivision (the isometry: each image is compared with its true point), and
/// the landmarked pair — `face.off` (or the built-in `disk(14)` when the shared meshes are not
/// there) bent and stretched with 3 landmark curves displaced on the target — with both
/// methods side by side: the hyperbolic map (certified, 0 flips) and the Euclidean baseline
/// (§4.4.6, its folds counted and drawn red).
fn registration_section(out: &Path, md: &mut String, v: &mut Verdict) -> Result<bool, String> {
    use super::register_picture::{picture, run_method, source_checker, Row};
    use conformal::registration::synthetic::{landmarked_pair, PairParams};
    use conformal::registration::{Method, RegisterParams};
    let _ = writeln!(md, "## Surface registration (ch. 4: Alg. 3, 8, §4.4.5–4.4.6)\n");
    let write = |cv: conformal::render::png::Canvas, file: &str| -> Result<(), String> {
        let png = out.join(file);
        cv.write_png(&png).map_err(|e| format!("{}: {e}", png.display()))
    };
    // hyperbolic: genus_surface(2, 8) onto its midpoint subdivision, rotated, scaled, moved
    let name = "genus_surface(2, 8)";
    // the built-in surface is exactly symmetric, and an isometry onto a moved copy is then
    // unique only up to its symmetries: a smooth asymmetric bend picks one out
    let src = bent_genus2()?;
    let fine = generate::midpoint_subdivide(&src).map_err(|e| e.to_string())?;
    let (c, s) = (0.7f64.cos(), 0.7f64.sin());
    let moved: Vec<[f64; 3]> = fine.positions().iter().map(|p| [2.5 * (c * p[0] - s * p[1]) + 1.0, 2.5 * (s * p[0] + c * p[1]) - 2.0, 2.5 * p[2] + 3.0]).collect();
    let tgt = Mesh::new(moved, fine.triangles().to_vec()).map_err(|e| e.to_string())?;
    let (r, _) = run_method(&src, &tgt, &RegisterParams::default(), Method::Hyperbolic).map_err(|e| format!("{name}: {e}"))?;
    v.record(&format!("{name} onto its moved midpoint subdivision: hyperbolic harmonic map"), &r.report);
    // the true image of source vertex i is target vertex i (the subdivision keeps them first)
    let image = r.map.image_positions(tgt.positions(), tgt.triangles());
    let (lo, hi) = tgt.positions().iter().fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(mut lo, mut hi), p| {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
        (lo, hi)
    });
    let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
    let worst = image
        .iter()
        .zip(tgt.positions())
        .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt())
        .fold(0.0, f64::max)
        / diag;
    let iso_ok = v.compare(worst < 0.01, format!("{name}: worst image {:.3} % of the diagonal from its true point (bound 1 %)", 100.0 * worst));
    let (colors, _) = source_checker(&src);
    let row = Row::of(&src, &tgt, &r, None);
    let marks_ok = v.compare(row.n_marked() == r.flipped_faces, format!("{name}: {} faces drawn red, {} flipped faces certified", row.n_marked(), r.flipped_faces));
    write(picture(&src, &colors, std::slice::from_ref(&row), 400), "registration_hyperbolic.png")?;
    let hyp_ok = r.report.all_passed() && iso_ok && marks_ok;
    let _ = writeln!(
        md,
        "{name}, bent asymmetrically ({} vertices), onto its midpoint subdivision ({} vertices), rotated, scaled 2.5× and moved: \
         the hyperbolic harmonic map in {} Newton sweeps (energy {}), {} flipped faces, bijective: {}, every \
         image within {:.3} % of the bounding-box diagonal of its true point; checks {}. Left: the source with a 3D \
         checkerboard of its positions; right: the target textured through the map.\n\n\
         ![hyperbolic registration](registration_hyperbolic.png)\n",
        src.n_vertices(),
        tgt.n_vertices(),
        r.sweeps,
        r.energy.iter().map(|e| format!("{e:.6}")).collect::<Vec<_>>().join(" → "),
        r.flipped_faces,
        r.bijective,
        100.0 * worst,
        if hyp_ok { "pass" } else { "FAIL" }
    );
    // the landmarked pair, both methods
    let face = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/meshes/face.off"));
    let (base, base_name) = match conformal::mesh::io::read(face) {
        Ok(m) => (m, "face.off"),
        Err(_) => (generate::disk(14).map_err(|e| e.to_string())?, "disk(14) (face.off not found)"),
    };
    let disp = 0.5;
    let pair = landmarked_pair(&base, &PairParams { displacement: disp, ..Default::default() }).map_err(|e| format!("landmarked pair: {e}"))?;
    let params = RegisterParams { landmarks_src: pair.landmarks_src.clone(), landmarks_tgt: pair.landmarks_tgt.clone(), ..Default::default() };
    let mut ok = hyp_ok;
    let mut rows = Vec::new();
    for method in [Method::Hyperbolic, Method::Euclidean] {
        let case = format!("{base_name} bent and stretched, 3 landmark curves displaced by {disp} rad: {} map", method.name());
        let (r, disks) = run_method(&pair.source, &pair.target, &params, method).map_err(|e| format!("{case}: {e}"))?;
        v.record(&case, &r.report);
        ok &= r.report.all_passed();
        let row = Row::of(&pair.source, &pair.target, &r, disks.as_ref());
        if method == Method::Euclidean {
            // the same chart as its count: exactly its flipped faces are red
            ok &= v.compare(row.n_marked() == r.flipped_faces, format!("{case}: {} faces drawn red, {} flipped faces", row.n_marked(), r.flipped_faces));
        }
        rows.push((row, r));
    }
    let (h, e) = (&rows[0].1, &rows[1].1);
    ok &= v.compare(h.flipped_faces == 0 && h.bijective, format!("landmarked pair: the hyperbolic map has {} flips, bijective {}", h.flipped_faces, h.bijective));
    let (colors, checker) = source_checker(&pair.source);
    let drawn: Vec<Row> = rows.iter().map(|(row, _)| row.clone()).collect();
    write(picture(&pair.source, &colors, &drawn, 400), "registration_landmarked.png")?;
    let _ = writeln!(
        md,
        "Landmarked pair: {base_name} ({} vertices) onto its bend + stretch, 3 landmark curves displaced by {disp} rad on the \
         target (`registration::synthetic::landmarked_pair`). **Hyperbolic** (Alg. 3, 8 with landmarks): {} flipped faces, \
         bijective: {}, landmark mismatch {:.1e}, {} sweeps; drawn red: {} faces whose piecewise-linear image is not positively \
         oriented in 3D (`render::registration::image_flips`), {} of them boundary ears outside the certificate (trimmed before \
         the hyperbolic metric; their vertices keep the Euclidean image). **Euclidean baseline** (§4.4.6): {} flipped faces (flipped area \
         {:.3} %), bijective: {}, landmark mismatch {:.1e}. Checks {}. Rows: hyperbolic (top), Euclidean (bottom); left the \
         source with a checkerboard of its {checker} coordinates, right the target textured through the map, flipped faces \
         red.\n\n![landmarked registration, both methods](registration_landmarked.png)\n",
        pair.source.n_vertices(),
        h.flipped_faces,
        h.bijective,
        h.landmark_mismatch,
        h.sweeps,
        rows[0].0.n_marked(),
        rows[0].0.n_marked_outside(),
        e.flipped_faces,
        100.0 * e.flipped_area_ratio,
        e.bijective,
        e.landmark_mismatch,
        if ok { "pass" } else { "FAIL" }
    );
    Ok(ok)
}

/// Laplace–Beltrami spectrum of the round sphere (Def. 6.2): λ ≈ l(l+1) with multiplicity 2l+1.
fn spectrum_section(md: &mut String, v: &mut Verdict) -> Result<bool, String> {
    use conformal::diffusion::spectrum::{lbo_spectrum, SpectrumParams};
    let _ = writeln!(md, "## Laplace–Beltrami spectrum (Def. 6.2)\n");
    let mesh = generate::icosphere(3).map_err(|e| e.to_string())?;
    let he = HalfEdgeMesh::new(&mesh).map_err(|e| e.to_string())?;
    let l = EdgeLengths::from_positions(&he, mesh.positions()).map_err(|e| e.to_string())?;
    let sp = lbo_spectrum(&he, &l, &SpectrumParams { k: 16, policy: lenient(), ..Default::default() })
        .map_err(|e| format!("icosphere(3) spectrum: {e}"))?;
    v.record("icosphere(3): 16 smallest eigenpairs (lumped mass)", &sp.report);
    let vals: Vec<String> = sp.eigenvalues.iter().map(|x| if x.abs() < 5e-4 { "0".to_string() } else { format!("{x:.3}") }).collect();
    let _ = writeln!(
        md,
        "icosphere(3), {} vertices, cotangent Laplacian with lumped mass: the 16 smallest eigenvalues \
         {} (the round sphere: 0, 2 ×3, 6 ×5, 12 ×7).\n",
        mesh.positions().len(),
        vals.join(", ")
    );
    Ok(sp.report.all_passed())
}

/// Colon flattening with the heat-diffusion metric (dissertation ch. 6, Alg. 9, §6.5.3): a
/// synthetic colon with tiny handles; HDD metric, handle detection from the curvature of the
/// boundary-basis flattening, removal, and the rectangle map of the cleaned cylinder.
fn colon_section(out: &Path, md: &mut String, v: &mut Verdict) -> Result<bool, String> {
    use conformal::diffusion::colon::{synthetic_colon, ColonParams};
    use conformal::diffusion::handles::{colon_pipeline, HandleParams};
    use conformal::diffusion::hdd_metric::HddParams;
    let _ = writeln!(md, "## Colon flattening with the heat-diffusion metric (ch. 6, Alg. 9, §6.5.3)\n");
    let colon = synthetic_colon(&ColonParams { handles: 5, seed: 7, ..Default::default() }).map_err(|e| e.to_string())?;
    let hp = HandleParams { policy: lenient(), ..Default::default() };
    let hdd = HddParams { policy: lenient(), ..Default::default() };
    let (pl, rep) = colon_pipeline(&colon.mesh, Some(&hdd), &hp).map_err(|e| format!("colon: {e}"))?;
    v.record("synthetic colon (5 handles): HDD metric, handle detection and removal, rectangle map", &rep);
    let colors = render::colon::relief_colors(pl.removal.mesh.positions(), pl.removal.mesh.triangles(), &pl.filled_faces, 3);
    let (cv, _) = render::png::draw_layout(&pl.rectangle.triangles, &pl.rectangle.uv, &colors, None, 900);
    let png = out.join("colon_flattened.png");
    cv.write_png(&png).map_err(|e| format!("{}: {e}", png.display()))?;
    let ok = rep.all_passed();
    let _ = writeln!(
        md,
        "Synthetic colon, {} vertices, {} inserted handles (genus {}): {} handle regions detected; after removal \
         genus {}; the cleaned cylinder flattened to a rectangle, shaded from the 3D normals, filled handle \
         regions in red; checks {}.\n\n![colon](colon_flattened.png)\n",
        colon.mesh.positions().len(),
        colon.handles.len(),
        pl.removal.genus_before,
        pl.detection.regions.len(),
        pl.removal.genus_after,
        if ok { "pass" } else { "FAIL" }
    );
    Ok(ok)
}

fn ricci_section(out: &Path, md: &mut String, v: &mut Verdict) -> Result<bool, String> {
    use conformal::maps::period_matrix::{period_matrix, PeriodMatrixParams};
    use conformal::render::cover::cover_pictures;
    use conformal::ricci::cover::{universal_cover, CoverParams};
    use conformal::ricci::uniformize::{uniformize, UniformizeParams};
    let _ = writeln!(md, "## Ricci flow and uniformization (§3.5, Alg. 2, §3.1)\n");
    let _ = writeln!(
        md,
        "Newton's method on the Ricci energy (inversive-distance circle packing, certified line search); \
         residuals are the max curvature error after each Newton step.\n"
    );
    let _ = writeln!(md, "| surface | geometry | Newton residuals | total area (expected) | group | picture |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    let mut ok = true;
    let e = |x: generate::GenerateError| x.to_string();
    let ellipsoid = {
        let (pos, tri, _) = generate::icosphere(3).map_err(e)?.into_parts();
        Mesh::new(pos.iter().map(|p| [1.6 * p[0], p[1], 0.7 * p[2]]).collect(), tri).map_err(|e| e.to_string())?
    };
    let cases: Vec<(&str, Mesh)> = vec![
        ("genus_surface(2, 8)", generate::genus_surface(2, 8).map_err(e)?),
        ("genus_surface(3, 8)", generate::genus_surface(3, 8).map_err(e)?),
        ("torus(3, 1, 90, 30)", generate::torus(3.0, 1.0, 90, 30).map_err(e)?),
        ("ellipsoid 1.6 × 1 × 0.7", ellipsoid),
    ];
    for (name, mesh) in cases {
        let he = HalfEdgeMesh::new(&mesh).map_err(|e| format!("{name}: {e}"))?;
        let l = EdgeLengths::from_positions(&he, mesh.positions()).map_err(|e| format!("{name}: {e}"))?;
        let uni = uniformize(&he, &l, &UniformizeParams { policy: lenient(), ..Default::default() }).map_err(|e| format!("{name}: {e}"))?;
        v.record(&format!("{name}: uniformize (flow, layout, deck group)"), &uni.report);
        let res: Vec<String> = uni.ricci.report.residuals.iter().map(|r| format!("{r:.0e}")).collect();
        let g = uni.genus;
        let expected = match g {
            0 => 4.0 * std::f64::consts::PI,
            1 => f64::NAN,
            _ => 4.0 * std::f64::consts::PI * (g as f64 - 1.0),
        };
        if g != 1 {
            let gap = (uni.ricci.total_area - expected).abs();
            ok &= v.compare(gap < 1e-8, format!("{name}: total area {} vs {expected} (gap {gap:e} > 1e-8)", uni.ricci.total_area));
        }
        ok &= uni.report.all_passed();
        let png = format!("ricci_{}.png", file_stem(name));
        let group = match &uni.sphere {
            Some(sph) => {
                let colors = vec![[170u8, 200, 235]; he.n_faces()];
                let cv = render::tiling::sphere_png(he.triangles(), &sph.positions, &colors, 420);
                cv.write_png(&out.join(&png)).map_err(|e| e.to_string())?;
                format!("sphere layout consistency {:.1e}", sph.layout_consistency)
            }
            None => {
                let (Some(lay), Some(grp)) = (uni.layout.as_ref(), uni.group.as_ref()) else {
                    return Err(format!("{name}: uniformize returned no layout or deck group"));
                };
                let tiles = universal_cover(lay, grp, &CoverParams::default());
                let pics = cover_pictures(lay, grp, &tiles, 520);
                pics.png.write_png(&out.join(&png)).map_err(|e| e.to_string())?;
                if let Some(svg) = &pics.svg {
                    let svg_name = png.replace(".png", ".svg");
                    std::fs::write(out.join(&svg_name), svg).map_err(|e| e.to_string())?;
                }
                if g == 1 {
                    let tau = grp.tau.unwrap_or([f64::NAN; 2]);
                    // cross-check against the holomorphic 1-form (quadratic elements) of the
                    // same mesh: two discretizations of the same τ, their gap is shown here and
                    // gated on the corpus by tests/uniformization_cross.rs
                    let (pm, prep) = period_matrix(&he, &l, &PeriodMatrixParams { policy: lenient(), ..Default::default() }).map_err(|e| format!("{name}: {e}"))?;
                    v.record(&format!("{name}: period matrix"), &prep);
                    let th = pm.tau.unwrap_or([f64::NAN; 2]);
                    let d = ((tau[0] - th[0]).powi(2) + (tau[1] - th[1]).powi(2)).sqrt();
                    format!("τ = {:.5} + {:.5}i (holomorphic 1-form, P2: {:.5} + {:.5}i, |Δ| = {d:.1e})", tau[0], tau[1], th[0], th[1])
                } else {
                    let tr: Vec<String> = grp.generators.iter().map(|gg| format!("{:.3}", gg.trace.abs())).collect();
                    format!(
                        "{} generators, \\|tr\\| = {}, all hyperbolic; relation residual {:.1e}",
                        grp.generators.len(),
                        tr.join(", "),
                        grp.relation_residual
                    )
                }
            }
        };
        let _ = writeln!(
            md,
            "| {name} ({} V) | {:?} | {} | {:.10} ({}) | {group} | ![]({png}) |",
            he.n_vertices(),
            uni.geometry,
            res.join(" → "),
            uni.ricci.total_area,
            if expected.is_nan() { "scale of the input".to_string() } else { format!("{expected:.10}") }
        );
    }
    let _ = writeln!(md, "\nAll Ricci-flow checks passed: **{ok}** (failed checks, if any, are listed in the verdict below).\n");
    Ok(ok)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The planted defect for the demo's verdict: one failed check anywhere among the recorded
    /// reports (nested stages included) makes the exit code 3 and names the check and case.
    #[test]
    fn a_failed_check_in_any_case_exits_3() {
        let mut ok = conformal::Report::new("ok");
        ok.push_check(verify::Check::at_most("fine", 0.0, 1.0, ""));
        let mut v = Verdict::default();
        v.record("a", &ok);
        assert_eq!(v.exit_code(), 0);
        let mut bad = conformal::Report::new("outer");
        let mut stage = conformal::Report::new("inner");
        stage.push_check(verify::Check::at_most("layout_consistency", 2.0, 1.0, "planted"));
        bad.push_stage(stage);
        v.record("b", &bad);
        let lines = v.failed_lines();
        assert_eq!(lines.len(), 1);
        assert!(lines[0].starts_with("check layout_consistency: value 2e0 > tolerance 1e0 (b: planted"), "{}", lines[0]);
        assert_eq!(v.exit_code(), 3);
        let mut w = Verdict::default();
        w.compare(false, "tau off".into());
        assert_eq!(w.exit_code(), 3);
    }
}
