//! Pictures of a finite portion of the universal cover ([`crate::ricci::cover`]): the
//! Poincaré disk with the tiles (H²), the flat tiling (E²), the sphere (S²). The algorithms
//! return data (layout, deck group, tiles); this module draws it.
use crate::hyperbolic::cosine_law::Geometry;
use crate::render::png::Canvas;
use crate::render::tiling;
use crate::render::Rgb;
use crate::ricci::cover::{domain_center, CoverTile};
use crate::ricci::fuchsian::{apply2, to_c, DeckGroup, Mobius};
use crate::ricci::layout::Layout;

/// Pictures of the universal cover: PNG canvas and SVG text.
#[derive(Debug, Clone)]
pub struct CoverPictures {
    /// The raster picture (`size × size`).
    pub png: Canvas,
    /// The vector picture (tiles as filled boundary polygons), `None` for S².
    pub svg: Option<String>,
}

/// Draw the cover: H² — the Poincaré disk with the unit circle, every tile filled with its
/// own colour (the domain in the first colour, its boundary outlined) and the axes of the
/// generators (lifts of the closed geodesics of the generator loops), everything moved by
/// the disk automorphism taking [`domain_center`] to the origin so that the domain sits in
/// the middle; E² — the flat tiling; S² — the sphere with the faces coloured by placement
/// order.
pub fn cover_pictures(layout: &Layout, group: &DeckGroup, tiles: &[CoverTile], size: usize) -> CoverPictures {
    let tri = layout.triangles();
    let boundary = layout.boundary_vertices();
    match layout.geometry {
        Geometry::Spherical => {
            let nf = tri.len().max(1);
            let mut rank = vec![0usize; tri.len()];
            for (i, f) in layout.face_order.iter().enumerate() {
                if let Some(r) = rank.get_mut(f.idx()) {
                    *r = i;
                }
            }
            let colors: Vec<Rgb> = rank.iter().map(|&r| crate::render::colormap(r as f64 / nf as f64)).collect();
            CoverPictures { png: tiling::sphere_png(tri, &layout.sphere, &colors, size), svg: None }
        }
        g => {
            let t = if g == Geometry::Hyperbolic {
                Mobius::disk_automorphism(0.0, to_c(domain_center(layout))).unwrap_or(Mobius::IDENTITY)
            } else {
                Mobius::IDENTITY
            };
            let coords: Vec<Vec<[f64; 2]>> =
                tiles.iter().map(|x| x.coords.iter().map(|&z| apply2(&t, z)).collect()).collect();
            let curves: Vec<Vec<[f64; 2]>> = if g == Geometry::Hyperbolic {
                group
                    .generators
                    .iter()
                    .filter_map(|x| x.axis)
                    .map(|a| tiling::hyperbolic_line(apply2(&t, a.repelling), apply2(&t, a.attracting), 256))
                    .collect()
            } else {
                vec![]
            };
            let pic = tiling::TilingPicture { triangles: tri, tiles: &coords, boundary: &boundary, curves: &curves };
            if g == Geometry::Hyperbolic {
                CoverPictures { png: tiling::disk_tiling_png(&pic, size), svg: Some(tiling::disk_tiling_svg(&pic)) }
            } else {
                CoverPictures { png: tiling::plane_tiling_png(&pic, size), svg: Some(tiling::plane_tiling_svg(&pic)) }
            }
        }
    }
}
