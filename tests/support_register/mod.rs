//! Shared by the registration tests: reading a shared mesh and the rigid motion + scale that
//! makes a "second pose" of it.
#![allow(dead_code)]
use conformal::Mesh;

pub fn read(p: &str) -> Mesh {
    conformal::mesh::io::read(std::path::Path::new(p)).expect("mesh")
}

/// Rotation about (1, 2, 3) by 0.7 rad, scale 2.5, translation (3, −1, 7).
pub fn moved(m: &Mesh) -> Mesh {
    let a = [1.0f64, 2.0, 3.0];
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let u = [a[0] / n, a[1] / n, a[2] / n];
    let (c, s) = (0.7f64.cos(), 0.7f64.sin());
    let rot = |p: [f64; 3]| -> [f64; 3] {
        let d = u[0] * p[0] + u[1] * p[1] + u[2] * p[2];
        let x = [u[1] * p[2] - u[2] * p[1], u[2] * p[0] - u[0] * p[2], u[0] * p[1] - u[1] * p[0]];
        [0, 1, 2].map(|k| p[k] * c + x[k] * s + u[k] * d * (1.0 - c))
    };
    let t = [3.0, -1.0, 7.0];
    let pos = m
        .positions()
        .iter()
        .map(|&p| {
            let r = rot(p);
            [0, 1, 2].map(|k| 2.5 * r[k] + t[k])
        })
        .collect();
    Mesh::new(pos, m.triangles().to_vec()).expect("mesh")
}
