//! The seam walks of [`super`]: the Klein chord developed across the pants mesh face by face,
//! exit sides and vertex crossings decided by exact orientation.
use super::*;

pub(super) fn to_origin(z: C64, w: C64) -> C64 {
    (w - z) / (C64::ONE - z.conj() * w)
}

pub(super) fn from_origin(z: C64, u: C64) -> C64 {
    (u + z) / (C64::ONE + z.conj() * u)
}

/// Lengths of a face rotated so that corner `k` comes first.
pub(super) fn rotated(l: [f64; 3], k: usize) -> [f64; 3] {
    [l[k % 3], l[(k + 1) % 3], l[(k + 2) % 3]]
}

/// The third corner of a triangle with lengths `l` (opposite corner k, corners 0, 1, 2
/// counter-clockwise) given its corners 0 and 1.
pub(super) fn place_third(z0: C64, z1: C64, l: [f64; 3]) -> Result<C64, String> {
    let a0 = match angles_from_lengths(Geometry::Hyperbolic, l) {
        Ok(ang) => ang[0],
        // a sliver whose triangle inequality fails by rounding (a cut within 1e-12 of a
        // vertex): the half-angle formula clamped, a flat angle 0 or π
        Err(_) => flat_angle(l).ok_or_else(|| format!("face lengths {l:?} violate the triangle inequality beyond rounding"))?,
    };
    let d = to_origin(z0, z1);
    if !(d.abs() > 0.0) {
        return Err("coincident corners".into());
    }
    let u = C64::from_polar((0.5 * l[1]).tanh(), d.arg() + a0);
    Ok(from_origin(z0, u))
}

/// The angle at corner 0 of a sliver whose triangle inequality fails by at most 1e-12
/// (absolute, as `verify::pants::triangle_area` allows): 0 (opposite side the shortest) or π
/// (opposite side the longest).
pub(super) fn flat_angle(l: [f64; 3]) -> Option<f64> {
    let s = l[0] + l[1] + l[2];
    let excess = [l[0] - l[1] - l[2], l[1] - l[0] - l[2], l[2] - l[0] - l[1]];
    let k = (0..3).max_by(|&a, &b| excess[a].total_cmp(&excess[b]))?;
    if !(s.is_finite() && s > 0.0) || excess[k] > 1e-12 {
        return None;
    }
    Some(if k == 0 { std::f64::consts::PI } else { 0.0 })
}

/// A face laid out from its lengths: corner 0 at the origin, corner 1 on the positive real axis.
pub(super) fn local_layout(l: [f64; 3]) -> Result<[C64; 3], String> {
    let z0 = C64::ZERO;
    let z1 = C64::new((0.5 * l[2]).tanh(), 0.0);
    Ok([z0, z1, place_third(z0, z1, l)?])
}

/// The disk automorphism taking a face's local layout (`local_layout`) onto its corners `z`.
pub(super) fn local_to_frame(z: &[C64; 3]) -> impl Fn(C64) -> C64 {
    let (z0, z1) = (z[0], z[1]);
    let rot = to_origin(z0, z1).unit();
    move |w: C64| from_origin(z0, rot * w)
}

/// Klein-model ideal end points of the chord through interior points `p → q`
/// ([`crate::registration::geodesics::chord_ends`]) as coordinate pairs.
pub(super) fn chord_ends(p: [f64; 2], q: [f64; 2]) -> Option<([f64; 2], [f64; 2])> {
    crate::registration::geodesics::chord_ends(p, q).map(|(a, b)| ([a.re, a.im], [b.re, b.im]))
}

pub(super) fn sign_left(s: Sign) -> bool {
    s != Sign::Negative
}

/// The neighbour of `face` (corners `z` in the walk's frame) across its side `k`, developed
/// from its lengths: its face, the twin side, its corners; `None` at the pants boundary.
pub(super) fn develop_neighbour(mesh: &HalfEdgeMesh, lengths: &[[f64; 3]], face: usize, z0: &[C64; 3], k: usize) -> Result<Option<(usize, usize, [C64; 3])>, String> {
    let h = HalfedgeId::from_idx(3 * face + k);
    let t = mesh.twin(h);
    let Some(g) = mesh.face(t) else { return Ok(None) };
    let g = g.idx();
    let kt = t.idx() - 3 * g;
    let mut z = [C64::ZERO; 3];
    z[kt] = z0[(k + 1) % 3];
    z[(kt + 1) % 3] = z0[k];
    z[(kt + 2) % 3] = place_third(z[kt], z[(kt + 1) % 3], rotated(lengths[g], kt)).map_err(|e| format!("pants face {g}: {e}"))?;
    Ok(Some((g, kt, z)))
}

/// A walk along the Klein chord `a → b` (ideal end points, hexagon frame) across the pants
/// mesh, developing each entered face from its lengths.
pub(super) struct Walk<'m> {
    pub(super) mesh: &'m HalfEdgeMesh,
    pub(super) lengths: &'m [[f64; 3]],
    pub(super) face: usize,
    pub(super) z: [C64; 3],
    pub(super) k: [[f64; 2]; 3],
    pub(super) left: [bool; 3],
    pub(super) a: [f64; 2],
    pub(super) b: [f64; 2],
}

impl<'m> Walk<'m> {
    pub(super) fn start(mesh: &'m HalfEdgeMesh, lengths: &'m [[f64; 3]], face: usize, z: [C64; 3], a: [f64; 2], b: [f64; 2]) -> Walk<'m> {
        let k = z.map(klein);
        let left = [0, 1, 2].map(|i| sign_left(orient2d(a, b, k[i])));
        Walk { mesh, lengths, face, z, k, left, a, b }
    }

    /// The side `k` (right corner `k` → left corner `k + 1`) the chord leaves through.
    pub(super) fn exit_side(&self) -> Option<usize> {
        (0..3).find(|&k| !self.left[k] && self.left[(k + 1) % 3])
    }

    /// Is the Klein point `q` in the current face (exact orientation, closed)?
    pub(super) fn contains(&self, q: [f64; 2]) -> bool {
        (0..3).all(|i| orient2d(self.k[i], self.k[(i + 1) % 3], q) != Sign::Negative)
    }

    /// The neighbour across side `k` developed (its face, the twin side, its corners), `None`
    /// at the pants boundary.
    pub(super) fn neighbour(&self, k: usize) -> Result<Option<(usize, usize, [C64; 3])>, String> {
        develop_neighbour(self.mesh, self.lengths, self.face, &self.z, k)
    }

    /// Cross side `k`; `Ok(false)` at the pants boundary (the walk stays).
    pub(super) fn cross(&mut self, k: usize) -> Result<bool, String> {
        let Some((g, kt, z)) = self.neighbour(k)? else { return Ok(false) };
        let mut left = [true; 3];
        left[kt] = true;
        left[(kt + 1) % 3] = false;
        let kk = z.map(klein);
        left[(kt + 2) % 3] = sign_left(orient2d(self.a, self.b, kk[(kt + 2) % 3]));
        self.face = g;
        self.z = z;
        self.k = kk;
        self.left = left;
        Ok(true)
    }

}

/// Where a pants vertex lies relative to a seam's chord ([`SeamWalk`]).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum St {
    Right,
    Left,
    /// On the chord: exactly (exact orientation zero) or within the snap tolerance.
    On,
}

/// How the chord leaves the current face.
#[derive(Clone, Copy, Debug)]
pub(super) enum Exit {
    /// Through the inside of side `k` (corner `k` right of the chord, corner `k + 1` left).
    Side(usize),
    /// Through corner `c` (a vertex on the chord).
    Corner(usize),
    /// Out of the pants at the vertex: a boundary side (face, side) at it.
    Foot(usize, usize),
}

/// A seam walk along the Klein chord `a → b` (ideal end points, hexagon frame): as [`Walk`],
/// with each pants vertex classified once (right, left, or ON the chord: exact orientation
/// zero, or within [`SEAM_SNAP_TOLERANCE`] `×` the Klein size of the face where it is first
/// met), so that a seam through a vertex, or along an edge, crosses AT the vertices and
/// never cuts a sliver.
pub(super) struct SeamWalk<'m> {
    pub(super) mesh: &'m HalfEdgeMesh,
    pub(super) lengths: &'m [[f64; 3]],
    pub(super) tris: &'m [[u32; 3]],
    pub(super) a: [f64; 2],
    pub(super) b: [f64; 2],
    pub(super) tol: f64,
    pub(super) cache: HashMap<u32, St>,
    /// Largest distance of a vertex classified ON the chord, relative to its face's size.
    pub(super) max_on: f64,
    pub(super) face: usize,
    pub(super) z: [C64; 3],
    pub(super) k: [[f64; 2]; 3],
    pub(super) st: [St; 3],
}

impl<'m> SeamWalk<'m> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(mesh: &'m HalfEdgeMesh, lengths: &'m [[f64; 3]], tris: &'m [[u32; 3]], a: [f64; 2], b: [f64; 2], tol: f64, face: usize, z: [C64; 3]) -> SeamWalk<'m> {
        let mut w = SeamWalk { mesh, lengths, tris, a, b, tol, cache: HashMap::new(), max_on: 0.0, face, z, k: [[0.0; 2]; 3], st: [St::Left; 3] };
        w.set_face(face, z);
        w
    }

    /// Move to face `g` with corners `z`; its corners classified (once per vertex).
    pub(super) fn set_face(&mut self, g: usize, z: [C64; 3]) {
        self.face = g;
        self.z = z;
        self.k = z.map(klein);
        let k = self.k;
        let side = |i: usize, j: usize| ((k[i][0] - k[j][0]).powi(2) + (k[i][1] - k[j][1]).powi(2)).sqrt();
        let h = side(0, 1).max(side(1, 2)).max(side(2, 0));
        let n = ((self.b[0] - self.a[0]).powi(2) + (self.b[1] - self.a[1]).powi(2)).sqrt();
        for i in 0..3 {
            let v = self.tris[g][i];
            let st = match self.cache.get(&v) {
                Some(&s) => s,
                None => {
                    let o = orient2d(self.a, self.b, k[i]);
                    let d = orient_value(self.a, self.b, k[i]).abs() / n;
                    let s = if o == Sign::Zero || d <= self.tol * h {
                        self.max_on = self.max_on.max(if o == Sign::Zero { 0.0 } else { d / h });
                        St::On
                    } else if o == Sign::Positive {
                        St::Left
                    } else {
                        St::Right
                    };
                    self.cache.insert(v, s);
                    s
                }
            };
            self.st[i] = st;
        }
    }

    /// How far `q` lies ahead of `p` along the chord (Klein, unnormalised).
    pub(super) fn ahead(&self, p: [f64; 2], q: [f64; 2]) -> f64 {
        (q[0] - p[0]) * (self.b[0] - self.a[0]) + (q[1] - p[1]) * (self.b[1] - self.a[1])
    }

    /// The exit of the current face entered at Klein point `q`: the side from a right to a
    /// left corner (a line leaves a counter-clockwise triangle through it), else the nearest
    /// corner ON the chord ahead of `q`.
    pub(super) fn face_exit(&self, q: [f64; 2]) -> Option<Exit> {
        if let Some(k) = (0..3).find(|&k| self.st[k] == St::Right && self.st[(k + 1) % 3] == St::Left) {
            return Some(Exit::Side(k));
        }
        (0..3)
            .filter(|&c| self.st[c] == St::On && self.ahead(q, self.k[c]) > 0.0)
            .min_by(|&x, &y| self.ahead(q, self.k[x]).total_cmp(&self.ahead(q, self.k[y])))
            .map(Exit::Corner)
    }

    /// The hyperbolic fraction along side `k` where the chord crosses it.
    pub(super) fn fraction(&self, k: usize) -> f64 {
        let (ka, kb) = (self.k[k], self.k[(k + 1) % 3]);
        let (oa, ob) = (orient_value(self.a, self.b, ka), orient_value(self.a, self.b, kb));
        let t = if oa != ob { (oa / (oa - ob)).clamp(0.0, 1.0) } else { 0.5 };
        let x = [ka[0] + t * (kb[0] - ka[0]), ka[1] + t * (kb[1] - ka[1])];
        let p = kpoint_to_poincare(x);
        let (pa, pb) = (self.z[k], self.z[(k + 1) % 3]);
        let d = distance(pa, pb);
        if !(d > 0.0) {
            return t;
        }
        (distance(pa, p) / d).clamp(0.0, 1.0)
    }

    /// The neighbour across side `k` developed (its face, the twin side, its corners), `None`
    /// at the pants boundary.
    pub(super) fn neighbour(&self, k: usize) -> Result<Option<(usize, usize, [C64; 3])>, String> {
        develop_neighbour(self.mesh, self.lengths, self.face, &self.z, k)
    }

    /// The walk reached corner `c` of its face (vertex `v`, ON the chord): turn around `v`
    /// through its one-ring (faces developed across the sides at `v`) to the face the chord
    /// goes on into — counter-clockwise around `v` the ring vertices go from right of the
    /// chord to left of it where the chord leaves `v` forward: a face whose corner after `v`
    /// is right and the next left (exit through the side opposite `v`), or a ring vertex ON
    /// the chord ahead of `v` (the seam runs along that edge). The walk moves to that face;
    /// at an open ring (a boundary vertex) where none qualifies, the chord leaves the pants
    /// at `v`: `Exit::Foot` with a boundary side at `v`.
    pub(super) fn pivot(&mut self, c0: usize, visit: &mut dyn FnMut(usize, [C64; 3])) -> Result<Exit, String> {
        let (f0, z0) = (self.face, self.z);
        let kv = self.k[c0];
        let check = |w: &SeamWalk, c: usize| -> Option<Exit> {
            let (i, j) = ((c + 1) % 3, (c + 2) % 3);
            if w.st[i] == St::Right && w.st[j] == St::Left {
                return Some(Exit::Side(i));
            }
            [i, j].into_iter().find(|&x| w.st[x] == St::On && w.ahead(kv, w.k[x]) > 0.0).map(Exit::Corner)
        };
        if let Some(e) = check(self, c0) {
            return Ok(e);
        }
        let mut foot = None;
        for dir in 0..2 {
            if dir == 1 {
                self.set_face(f0, z0);
            }
            let mut c = c0;
            for _ in 0..MAX_RING {
                // clockwise: across the side v -> corner c+1 (v is the head of the twin); back:
                // across corner c+2 -> v (v the tail)
                let k = if dir == 0 { c } else { (c + 2) % 3 };
                let Some((g, kt, z)) = self.neighbour(k)? else {
                    foot = Some(Exit::Foot(self.face, k));
                    break;
                };
                if g == f0 {
                    return Err(format!("the chord leaves no face of the one-ring of a vertex of pants face {f0} (corner {c0})"));
                }
                self.set_face(g, z);
                visit(g, z);
                c = if dir == 0 { (kt + 1) % 3 } else { kt };
                if let Some(e) = check(self, c) {
                    return Ok(e);
                }
            }
        }
        self.set_face(f0, z0);
        foot.ok_or_else(|| format!("the one-ring of a vertex of pants face {f0} has more than {MAX_RING} faces"))
    }
}

