//! Genus-0 surfaces with boundaries: annulus (Eq. 6.17 with exp), rectangle (without exp),
//! circular slit map (Eq. 6.16), dissertation §6.4.2, Alg. 9, §6.5.1.
use conformal::maps::slit::*;
use conformal::maps::MapError;
use conformal::mesh::generate;
use conformal::metric::EdgeLengths;
use conformal::{HalfEdgeMesh, Mesh, Report};
use std::f64::consts::PI;

fn setup(m: &Mesh) -> (HalfEdgeMesh, EdgeLengths) {
    let he = HalfEdgeMesh::new(m).unwrap();
    let l = EdgeLengths::from_positions(&he, m.positions()).unwrap();
    (he, l)
}

fn check<'a>(rep: &'a Report, name: &str) -> &'a conformal::report::Check {
    rep.checks.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no check {name} in {:?}", rep.checks))
}

fn failed(rep: &Report) -> Vec<&conformal::report::Check> {
    rep.checks.iter().filter(|c| !c.pass).collect()
}

/// Relative module error of the annulus `r_in ≤ |x| ≤ 1` meshed with `nr × na`, and the
/// largest distance of the map from a rotation of the identity (the exact conformal map of a
/// round annulus onto `r_in ≤ |w| ≤ 1`).
fn annulus_errors(nr: usize, na: usize) -> (f64, f64, f64) {
    let r_in = 0.4;
    let m = generate::annulus(r_in, 1.0, nr, na).unwrap();
    let (he, l) = setup(&m);
    let (map, rep) = annulus_map(&he, &l, None).unwrap();
    assert!(rep.all_passed(), "{:#?}", failed(&rep));
    assert!(map.sliced.is_none() && map.uv.len() == he.n_vertices());
    let exact = (1.0 / r_in).ln() / (2.0 * PI);
    let module = map.module.unwrap();
    // outer boundary (the longer one) on the unit circle, inner circle of radius exp(−2π·module)
    let outer = &map.boundaries[map.outer];
    let inner = &map.boundaries[map.inner_circle];
    assert!((outer.radius - 1.0).abs() < 1e-12 && outer.radius_spread < 1e-12);
    assert!((inner.radius - (-2.0 * PI * module).exp()).abs() < 1e-12);
    // w ≈ e^{iθ} z: θ from one vertex, then compare everywhere
    let p = m.positions();
    let (z0, w0) = (p[0], map.uv[0]);
    let th = w0[1].atan2(w0[0]) - z0[1].atan2(z0[0]);
    let (c, s) = (th.cos(), th.sin());
    let dist = p
        .iter()
        .zip(&map.uv)
        .map(|(z, w)| (w[0] - (c * z[0] - s * z[1])).hypot(w[1] - (s * z[0] + c * z[1])))
        .fold(0.0, f64::max);
    (((module - exact) / exact).abs(), dist, mesh_size(&he, &l))
}

/// `h = mean side / √area` (verify's mesh size, halves under midpoint refinement).
fn mesh_size(he: &HalfEdgeMesh, l: &EdgeLengths) -> f64 {
    let fl = conformal::maps::harmonic::face_lengths(he, l);
    verify::cauchy_riemann::beltrami_lengths(he.triangles(), &fl, &vec![[0.0, 0.0]; he.n_vertices()]).mesh_size
}

/// The convergence order `ln(e_c/e_f) / ln(h_c/h_f)` between two resolutions.
fn order(e_c: f64, e_f: f64, h_c: f64, h_f: f64) -> f64 {
    (e_c / e_f).ln() / (h_c / h_f).ln()
}

#[test]
fn annulus_module_matches_ln_ratio_and_converges() {
    // 34 circles × 300 = 10200 vertices, then 48 × 424 = 20352
    let (coarse, dc, hc) = annulus_errors(33, 300);
    let (fine, df, hf) = annulus_errors(47, 424);
    let p = order(coarse, fine, hc, hf);
    println!("annulus module relative error {coarse:e} (h {hc:e}), {fine:e} (h {hf:e}), order {p:.3}");
    // README: "Annulus: module within 1.2e-4 of ln(R/r)/2π" at 10k vertices, O(h²)
    assert!(coarse <= 2.0 * 1.2e-4, "module relative error {coarse:e} at 10k vertices");
    assert!(p >= 1.8, "measured order {p} < 1.8 ({coarse:e} -> {fine:e})");
    // planted defect: a first-order error term (0.01 h) on top brings the order below 1.8
    assert!(order(coarse + 0.01 * hc, fine + 0.01 * hf, hc, hf) < 1.8);
    assert!(dc < 2e-3 && df < dc, "distance to the exact map: {dc:e}, {df:e}");
}

fn cylinder_errors(na: usize, nu: usize) -> (f64, f64, f64) {
    let (r, h) = (1.0, 2.0);
    let m = generate::open_cylinder(r, h, na, nu).unwrap();
    let (he, l) = setup(&m);
    let (map, rep) = rectangle_map(&he, &l, None).unwrap();
    assert!(rep.all_passed(), "{:#?}", failed(&rep));
    let sliced = map.sliced.as_ref().unwrap();
    assert_eq!(map.uv.len(), sliced.to_original.len());
    let module = map.module.unwrap();
    let exact = h / (2.0 * PI * r);
    // the two copies of every cut vertex differ by the period (2π, 0)
    for &[hh, t] in &sliced.cut_sides {
        let (a, b) = (sliced.mesh.tail(hh), sliced.mesh.head(t));
        let d = [map.uv[a.idx()][0] - map.uv[b.idx()][0], map.uv[a.idx()][1] - map.uv[b.idx()][1]];
        assert!((d[0].abs() - 2.0 * PI).abs() < 1e-9 && d[1].abs() < 1e-12, "{d:?}");
    }
    // v = 0 on the outer boundary, v = height on the other; the exact map is v = |z − z_outer|/r
    let p = m.positions();
    let z_outer = p[he.boundary_loop_vertices(map.outer)[0].idx()][2];
    let dist = sliced
        .to_original
        .iter()
        .zip(&map.uv)
        .map(|(o, uv)| (uv[1] - (p[o.idx()][2] - z_outer).abs() / r).abs())
        .fold(0.0, f64::max);
    (((module - exact) / exact).abs(), dist, mesh_size(&he, &l))
}

#[test]
fn cylinder_rectangle_module_matches_h_over_2pi_r_and_converges() {
    // 150 × 61 = 9150 vertices, then 212 × 86 = 18232
    let (coarse, dc, hc) = cylinder_errors(150, 60);
    let (fine, df, hf) = cylinder_errors(212, 85);
    let p = order(coarse, fine, hc, hf);
    println!("cylinder module relative error {coarse:e} (h {hc:e}), {fine:e} (h {hf:e}), order {p:.3}");
    // README: "Cylinder: module within 1e-4 of h/2πr" at 9k vertices, O(h²)
    assert!(coarse <= 2.0 * 1e-4, "module relative error {coarse:e} at 9k vertices");
    assert!(p >= 1.8, "measured order {p} < 1.8 ({coarse:e} -> {fine:e})");
    assert!(dc < 2e-3 && df < dc, "height error: {dc:e}, {df:e}");
}

fn mobius(z: [f64; 2], a: [f64; 2]) -> [f64; 2] {
    // (z − a)/(1 − ā z)
    let num = [z[0] - a[0], z[1] - a[1]];
    let den = [1.0 - (a[0] * z[0] + a[1] * z[1]), -(a[0] * z[1] - a[1] * z[0])];
    let d = den[0] * den[0] + den[1] * den[1];
    [(num[0] * den[0] + num[1] * den[1]) / d, (num[1] * den[0] - num[0] * den[1]) / d]
}

fn moved(m: &Mesh, f: impl Fn([f64; 2]) -> [f64; 2]) -> Mesh {
    let pos = m.positions().iter().map(|p| {
        let w = f([p[0], p[1]]);
        [w[0], w[1], 0.0]
    });
    Mesh::new(pos.collect(), m.triangles().to_vec()).unwrap()
}

#[test]
fn module_is_invariant_under_mobius_maps() {
    // the eccentric annulus between the unit circle and the Möbius image of |z| = 0.4 has
    // the same module ln(1/0.4)/2π
    let m = generate::annulus(0.4, 1.0, 33, 300).unwrap();
    let mm = moved(&m, |z| mobius(z, [0.3, 0.1]));
    let (he, l) = setup(&mm);
    let (map, rep) = annulus_map(&he, &l, None).unwrap();
    assert!(rep.all_passed(), "{:#?}", failed(&rep));
    let exact = (1.0f64 / 0.4).ln() / (2.0 * PI);
    let err = (map.module.unwrap() - exact).abs() / exact;
    assert!(err < 1e-3, "{err:e}");
    // any metric plugs in: a constant rescaling of the lengths leaves the module unchanged
    let scaled = EdgeLengths::new(&he, l.as_slice().iter().map(|x| 7.25 * x).collect()).unwrap();
    let (map2, _) = annulus_map(&he, &scaled, None).unwrap();
    assert!((map2.module.unwrap() - map.module.unwrap()).abs() < 1e-12);
}

#[test]
fn genus_zero_basis_conjugate_periods_are_fluxes() {
    let m = generate::disk_with_holes(3, 8).unwrap();
    let (he, l) = setup(&m);
    let (b, rep) = genus_zero_basis(&he, &l, None).unwrap();
    assert!(rep.all_passed(), "{:#?}", failed(&rep));
    assert_eq!(b.inner.len(), 3);
    let n = b.inner.len();
    let w = conformal::dec::laplace::cotan_weights(&he, &l).unwrap();
    for k in 0..n {
        // independent flux: Σ_{v ∈ γ_i} (L f_k)_v, the discrete normal derivative of f_k
        let lf = conformal::dec::laplace::apply_laplacian(&he, &w, &b.harmonic_functions[k]).unwrap();
        for i in 0..n {
            let flux: f64 = he.boundary_loop_vertices(b.inner[i]).iter().map(|v| lf[v.idx()]).sum();
            let lp = &he.boundary_loops()[b.inner[i]];
            let period = conformal::maps::periods::loop_period(&he, &b.conjugate[k], lp).unwrap();
            assert!((period - flux).abs() < 1e-9 * (1.0 + flux.abs()), "k {k} i {i}: {period} vs {flux}");
            assert!((b.conjugate_coefficients[k][i] - b.energy[i][k]).abs() < 1e-8);
        }
        // the Dirichlet data of Eq. 6.12
        for (j, _) in he.boundary_loops().iter().enumerate() {
            let want = if j == b.inner[k] { 1.0 } else { 0.0 };
            for v in he.boundary_loop_vertices(j) {
                assert_eq!(b.harmonic_functions[k][v.idx()], want);
            }
        }
    }
}

fn slit_case(k: usize, res: usize) -> (PlanarMap, Report, HalfEdgeMesh) {
    let m = generate::disk_with_holes(k, res).unwrap();
    let (he, l) = setup(&m);
    let (map, rep) = slit_map(&he, &l, None).unwrap();
    (map, rep, he)
}

fn assert_slit_domain(map: &PlanarMap, rep: &Report, he: &HalfEdgeMesh, k: usize) {
    // outer boundary on the unit circle, every inner boundary at constant |w|
    for b in &map.boundaries {
        assert!(b.radius_spread <= 1e-9 * b.radius, "{b:?}");
    }
    let outer = &map.boundaries[map.outer];
    assert!((outer.radius - 1.0).abs() < 1e-12 && (outer.winding - 1.0).abs() < 1e-9);
    let inner = &map.boundaries[map.inner_circle];
    assert_eq!(inner.role, BoundaryRole::InnerCircle);
    assert!((inner.winding + 1.0).abs() < 1e-9 && inner.radius < 1.0);
    // the inner circle is traversed monotonically (a simple circle, clockwise)
    let lp = &he.boundary_loops()[map.inner_circle];
    assert!(lp.iter().all(|&h| conformal::dec::operators::halfedge_form(he, &map.form_im, h) < 0.0));
    let slits: Vec<&BoundaryImage> = map.boundaries.iter().filter(|b| b.role == BoundaryRole::Slit).collect();
    assert_eq!(slits.len(), k - 1);
    for s in &slits {
        // zero winding: the image goes out and back along an arc of the circle |w| = radius
        assert!(s.winding.abs() < 1e-9, "{s:?}");
        assert!(s.angular_extent > 0.0 && s.angular_extent < PI, "{s:?}");
        assert!(s.radius > inner.radius && s.radius < 1.0, "{s:?}");
    }
    // slits do not overlap each other
    for (i, a) in slits.iter().enumerate() {
        for b in &slits[i + 1..] {
            if (a.radius - b.radius).abs() < 1e-6 {
                let d = (b.angle_start - a.angle_start).rem_euclid(2.0 * PI);
                assert!(d > a.angular_extent && 2.0 * PI - d > b.angular_extent, "{a:?} overlaps {b:?}");
            }
        }
    }
    assert!(check(rep, "outer_boundary_on_unit_circle").pass);
    assert!(check(rep, "boundary_radius_spread").pass);
    assert_eq!(check(rep, "layout_flips_away_from_slits").value, 0.0);
    assert!(check(rep, "layout_flips_at_slit_tips").pass);
    for c in &rep.checks {
        if c.name.contains("period") || c.name.ends_with("closedness") || c.name.ends_with("harmonicity") {
            assert!(c.pass, "{c:?}");
        }
    }
    // the triangles tile the annulus r ≤ |w| ≤ 1 (slits have no area): total area
    let area: f64 = map
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| map.uv[v as usize]);
            0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
        })
        .sum();
    let want = PI * (1.0 - inner.radius * inner.radius);
    assert!(((area - want) / want).abs() < 1e-2, "area {area} vs {want}");
}

#[test]
fn slit_map_two_holes_gives_concentric_slit() {
    let (map, rep, he) = slit_case(2, 20);
    assert_slit_domain(&map, &rep, &he, 2);
    assert!(map.module.is_none());
}

#[test]
fn slit_map_three_holes_gives_concentric_slits() {
    let (map, rep, he) = slit_case(3, 20);
    assert_slit_domain(&map, &rep, &he, 3);
}

#[test]
fn slit_radii_are_conformal_invariants() {
    // the same domain moved by a similarity and a Möbius map of the disk has the same slit
    // map up to rotation: inner radius, slit radius and slit opening agree
    let m = generate::disk_with_holes(2, 24).unwrap();
    let (he, l) = setup(&m);
    let (a, _) = slit_map(&he, &l, None).unwrap();
    let mm = moved(&m, |z| mobius([(z[0] - 1.0) / 1.3, (z[1] - 0.5) / 1.3], [0.2, -0.15]));
    let (he2, l2) = setup(&mm);
    let (b, rep) = slit_map_with(&he2, &l2, &SlitParams { outer: Some(a.outer), inner_circle: Some(a.inner_circle), ..Default::default() }).unwrap();
    assert_slit_domain(&b, &rep, &he2, 2);
    let worst = a.boundaries.iter().zip(&b.boundaries).map(|(x, y)| (x.radius - y.radius).abs()).fold(0.0, f64::max);
    println!("slit radii: largest difference {worst:e}");
    // README: "slit radii agree to 3.4e-6"
    assert!(worst <= 2.0 * 3.4e-6, "slit radii differ by {worst:e}");
    for (x, y) in a.boundaries.iter().zip(&b.boundaries) {
        assert_eq!(x.role, y.role);
        if x.role == BoundaryRole::Slit {
            assert!((x.angular_extent - y.angular_extent).abs() < 1e-4, "{x:?} vs {y:?}");
        }
    }
}

#[test]
fn wrong_inputs_are_typed_errors() {
    let m = generate::disk_with_holes(2, 4).unwrap();
    let (he, l) = setup(&m);
    assert!(matches!(annulus_map(&he, &l, None), Err(MapError::WrongTopology { .. })));
    assert!(matches!(rectangle_map(&he, &l, None), Err(MapError::WrongTopology { .. })));
    assert!(matches!(slit_map(&he, &l, Some(7)), Err(MapError::InvalidParameter(_))));
    let p = SlitParams { outer: Some(0), inner_circle: Some(0), ..Default::default() };
    assert!(matches!(slit_map_with(&he, &l, &p), Err(MapError::InvalidParameter(_))));
    let m = generate::torus(2.0, 0.5, 12, 8).unwrap();
    let (he, l) = setup(&m);
    assert!(matches!(slit_map(&he, &l, None), Err(MapError::WrongTopology { .. })));
    let m = generate::disk(4).unwrap();
    let (he, l) = setup(&m);
    assert!(matches!(genus_zero_basis(&he, &l, None), Err(MapError::WrongTopology { .. })));
}

#[test]
fn two_boundaries_slit_map_is_the_annulus_map() {
    let m = generate::annulus(0.5, 1.0, 8, 60).unwrap();
    let (he, l) = setup(&m);
    let (a, _) = annulus_map(&he, &l, Some(1)).unwrap();
    let (s, _) = slit_map(&he, &l, Some(1)).unwrap();
    assert_eq!(a.outer, 1);
    for (x, y) in a.uv.iter().zip(&s.uv) {
        assert!((x[0] - y[0]).abs() < 1e-12 && (x[1] - y[1]).abs() < 1e-12);
    }
}
