//! A map between two triangle meshes (§4.4.5): each source vertex ↦ (target face, barycentric
//! weights of that face's three vertices, optionally the complex cross ratio with them), and its
//! `MAP.tsv` file.
//!
//! The representation does not depend on any chart of the target: barycentric weights refer to
//! the target face's vertices in the target file's order, and the cross ratio
//! `[p, z_0, z_1, z_2]` of the image with the face's corners is invariant under the Möbius
//! transitions of the target's hyperbolic atlas.
//!
//! File format (`MAP.tsv`, the contract of `conformal register -o`): one header line
//! `source_vertex\ttarget_face\tb0\tb1\tb2` (followed by `\tcr_re\tcr_im` when cross ratios
//! are written), then one line per source vertex in order:
//! `source_vertex<TAB>target_face<TAB>b0<TAB>b1<TAB>b2[<TAB>cr_re<TAB>cr_im]`.
use crate::hyperbolic::C64;
use std::fmt::Write as _;
use thiserror::Error;

/// Why a `MAP.tsv` text was rejected (names the line, 1-based).
#[derive(Debug, Error, PartialEq)]
pub enum MapFileError {
    /// The file is empty or its first line is not the header.
    #[error("map file line 1: expected the header `source_vertex\\ttarget_face\\tb0\\tb1\\tb2`, found {found:?}")]
    Header {
        /// What was found.
        found: String,
    },
    /// A line does not have 5 (or 7) fields, a field does not parse, or a value is not finite.
    #[error("map file line {line}: {detail}")]
    Line {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        detail: String,
    },
    /// A source vertex is missing, repeated or out of order, or a target face is out of range.
    #[error("map file line {line}: {detail}")]
    Index {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        detail: String,
    },
    /// The file has a different number of source vertices than expected.
    #[error("map file: {found} source vertices, the source mesh has {expected}")]
    Count {
        /// Lines read.
        found: usize,
        /// Expected.
        expected: usize,
    },
}

/// Per source vertex: the target face containing its image and the image's barycentric
/// weights there (summing to 1, each in [0, 1] up to rounding); optionally the cross ratio.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceMap {
    /// Target face id per source vertex.
    pub target_face: Vec<u32>,
    /// Barycentric weights of the target face's three vertices (target file order).
    pub barycentric: Vec<[f64; 3]>,
    /// The complex cross ratio of the image with the target face's three vertices in one
    /// hyperbolic chart (`None` for a Euclidean map).
    pub cross_ratio: Option<Vec<C64>>,
}

impl SurfaceMap {
    /// Number of source vertices.
    pub fn len(&self) -> usize {
        self.target_face.len()
    }

    /// Whether the map has no vertex.
    pub fn is_empty(&self) -> bool {
        self.target_face.is_empty()
    }

    /// The image of every source vertex in the target's 3D embedding (barycentric
    /// interpolation of the target face's corner positions).
    pub fn image_positions(&self, target_positions: &[[f64; 3]], target_triangles: &[[u32; 3]]) -> Vec<[f64; 3]> {
        self.target_face
            .iter()
            .zip(&self.barycentric)
            .map(|(&f, b)| {
                let t = target_triangles[f as usize];
                let mut p = [0.0; 3];
                for (k, &v) in t.iter().enumerate() {
                    for (pd, q) in p.iter_mut().zip(target_positions[v as usize]) {
                        *pd += b[k] * q;
                    }
                }
                p
            })
            .collect()
    }

    /// The `MAP.tsv` text (see the module doc); numbers in Rust's shortest round-trip form.
    pub fn to_tsv(&self) -> String {
        let mut s = String::with_capacity(64 * self.len() + 64);
        s.push_str("source_vertex\ttarget_face\tb0\tb1\tb2");
        if self.cross_ratio.is_some() {
            s.push_str("\tcr_re\tcr_im");
        }
        s.push('\n');
        for (v, (&f, b)) in self.target_face.iter().zip(&self.barycentric).enumerate() {
            let _ = write!(s, "{v}\t{f}\t{:?}\t{:?}\t{:?}", b[0], b[1], b[2]);
            if let Some(cr) = &self.cross_ratio {
                let _ = write!(s, "\t{:?}\t{:?}", cr[v].re, cr[v].im);
            }
            s.push('\n');
        }
        s
    }

    /// Parse a `MAP.tsv` text for a source mesh of `n_source` vertices and a target of
    /// `n_target_faces` faces. Every index is range-checked, every number must be finite.
    pub fn from_tsv(text: &str, n_source: usize, n_target_faces: usize) -> Result<SurfaceMap, MapFileError> {
        let mut lines = text.lines();
        let header = lines.next().unwrap_or("");
        let with_cr = match header.trim_end() {
            "source_vertex\ttarget_face\tb0\tb1\tb2" => false,
            "source_vertex\ttarget_face\tb0\tb1\tb2\tcr_re\tcr_im" => true,
            other => return Err(MapFileError::Header { found: other.chars().take(80).collect() }),
        };
        let mut target_face = Vec::new();
        let mut barycentric = Vec::new();
        let mut cross: Vec<C64> = Vec::new();
        for (i, raw) in lines.enumerate() {
            let line = i + 2;
            let raw = raw.trim_end();
            if raw.is_empty() {
                continue;
            }
            let fields: Vec<&str> = raw.split('\t').collect();
            let want = if with_cr { 7 } else { 5 };
            if fields.len() != want {
                return Err(MapFileError::Line { line, detail: format!("{} fields, expected {want}", fields.len()) });
            }
            let v: usize = fields[0]
                .parse()
                .map_err(|_| MapFileError::Line { line, detail: format!("source vertex {:?} is not an index", fields[0]) })?;
            if v != target_face.len() {
                return Err(MapFileError::Index { line, detail: format!("source vertex {v}, expected {}", target_face.len()) });
            }
            if v >= n_source {
                return Err(MapFileError::Index { line, detail: format!("source vertex {v} out of range (the source has {n_source})") });
            }
            let f: usize = fields[1]
                .parse()
                .map_err(|_| MapFileError::Line { line, detail: format!("target face {:?} is not an index", fields[1]) })?;
            if f >= n_target_faces {
                return Err(MapFileError::Index { line, detail: format!("target face {f} out of range (the target has {n_target_faces})") });
            }
            let mut nums = [0.0f64; 5];
            for (k, x) in fields[2..].iter().enumerate() {
                let val: f64 = x
                    .parse()
                    .map_err(|_| MapFileError::Line { line, detail: format!("field {} {:?} is not a number", k + 3, x) })?;
                if !val.is_finite() {
                    return Err(MapFileError::Line { line, detail: format!("field {} is not finite", k + 3) });
                }
                nums[k] = val;
            }
            target_face.push(f as u32);
            barycentric.push([nums[0], nums[1], nums[2]]);
            if with_cr {
                cross.push(C64::new(nums[3], nums[4]));
            }
        }
        if target_face.len() != n_source {
            return Err(MapFileError::Count { found: target_face.len(), expected: n_source });
        }
        Ok(SurfaceMap { target_face, barycentric, cross_ratio: with_cr.then_some(cross) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> SurfaceMap {
        SurfaceMap {
            target_face: vec![0, 1],
            barycentric: vec![[0.25, 0.25, 0.5], [1.0, 0.0, 0.0]],
            cross_ratio: Some(vec![C64::new(0.5, -1.0), C64::new(1e-300, 3.0)]),
        }
    }

    #[test]
    fn tsv_round_trip_is_bit_exact() {
        let m = sample();
        assert_eq!(SurfaceMap::from_tsv(&m.to_tsv(), 2, 2).unwrap(), m);
        let e = SurfaceMap { cross_ratio: None, ..m };
        assert_eq!(SurfaceMap::from_tsv(&e.to_tsv(), 2, 2).unwrap(), e);
    }

    #[test]
    fn bad_files_name_the_line() {
        let t = sample().to_tsv();
        assert!(matches!(SurfaceMap::from_tsv(&t, 2, 1), Err(MapFileError::Index { line: 3, .. })));
        assert!(matches!(SurfaceMap::from_tsv(&t, 3, 2), Err(MapFileError::Count { found: 2, expected: 3 })));
        assert!(matches!(SurfaceMap::from_tsv("x\n", 0, 0), Err(MapFileError::Header { .. })));
        let nan = t.replace("0.25\t0.25", "NaN\t0.25");
        assert!(matches!(SurfaceMap::from_tsv(&nan, 2, 2), Err(MapFileError::Line { line: 2, .. })));
        let swapped = "source_vertex\ttarget_face\tb0\tb1\tb2\n1\t0\t1\t0\t0\n";
        assert!(matches!(SurfaceMap::from_tsv(swapped, 2, 2), Err(MapFileError::Index { line: 2, .. })));
    }

    #[test]
    fn image_positions_interpolate_the_corners() {
        let m = SurfaceMap { target_face: vec![0], barycentric: vec![[0.5, 0.25, 0.25]], cross_ratio: None };
        let p = m.image_positions(&[[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 8.0, 0.0]], &[[0, 1, 2]]);
        assert_eq!(p, vec![[1.0, 2.0, 0.0]]);
    }
}
