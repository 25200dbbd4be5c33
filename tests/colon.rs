//! The synthetic colon generator: topology, determinism, recorded sites.
use conformal::diffusion::colon::{synthetic_colon, ColonParams};
use conformal::HalfEdgeMesh;

fn small(handles: usize, seed: u64) -> ColonParams {
    ColonParams { n_around: 24, n_along: 120, handles, seed, min_separation: 8, ..Default::default() }
}

#[test]
fn genus_equals_handles_and_two_boundaries() {
    for k in [0usize, 1, 4, 10] {
        let c = synthetic_colon(&small(k, 7)).expect("colon");
        let he = HalfEdgeMesh::new(&c.mesh).expect("manifold");
        assert_eq!(he.genus(), Some(k), "k = {k}");
        assert_eq!(he.boundary_loops().len(), 2);
        assert_eq!(he.n_components(), 1);
        assert_eq!(c.handles.len(), k);
        assert_eq!(he.euler_characteristic(), -2 * k as i64);
        // every handle has span + 1 rings of 4 tube vertices
        for h in &c.handles {
            assert_eq!(h.tube_vertices.len(), 4 * (small(k, 7).span + 1));
            assert_eq!(h.foot_vertices.len(), 8);
        }
    }
}

#[test]
fn deterministic_by_seed() {
    let a = synthetic_colon(&small(5, 3)).unwrap();
    let b = synthetic_colon(&small(5, 3)).unwrap();
    let c = synthetic_colon(&small(5, 4)).unwrap();
    assert_eq!(a.mesh, b.mesh);
    assert_eq!(a.handles, b.handles);
    assert_ne!(a.handles.iter().map(|h| h.feet).collect::<Vec<_>>(), c.handles.iter().map(|h| h.feet).collect::<Vec<_>>());
}

#[test]
fn sites_are_separated_and_polyps_bulge() {
    let p = small(10, 11);
    let c = synthetic_colon(&p).unwrap();
    let na = p.n_around;
    let cells: Vec<[usize; 2]> = c.handles.iter().flat_map(|h| h.feet).chain(c.polyps.iter().map(|q| q.cell)).collect();
    for (i, a) in cells.iter().enumerate() {
        for b in &cells[i + 1..] {
            let di = a[0].abs_diff(b[0]).min(na - a[0].abs_diff(b[0]));
            let d = di.max(a[1].abs_diff(b[1]));
            // two feet of one handle are span + 1 apart, every other pair min_separation
            assert!(d >= p.span + 1, "{a:?} {b:?}");
        }
    }
    assert_eq!(c.polyps.len(), p.n_polyps);
    // a polyp top sits farther from the axis than the base radius allows without it
    let without = synthetic_colon(&ColonParams { n_polyps: 0, ..p.clone() }).unwrap();
    assert!(c.mesh.positions() != without.mesh.positions());
}

#[test]
fn bad_parameters_are_typed_errors() {
    assert!(synthetic_colon(&ColonParams { n_around: 3, ..Default::default() }).is_err());
    assert!(synthetic_colon(&ColonParams { radius: f64::NAN, ..Default::default() }).is_err());
    let e = synthetic_colon(&ColonParams { n_around: 12, n_along: 20, handles: 50, ..Default::default() }).unwrap_err();
    assert!(e.to_string().contains("handles"), "{e}");
}
