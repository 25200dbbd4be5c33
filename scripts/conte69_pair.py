#!/usr/bin/env python3
"""Write a real cortical registration pair from the `brainspace` wheel (numpy only).

Usage: conte69_pair.py WHEEL OUTDIR

Reads, straight from the wheel (a zip): `brainspace/datasets/surfaces/conte69_32k_{lh,rh}.gii`
(GIfTI: XML with base64 / gzip-base64 data arrays, parsed here) and
`conte69_32k_lh_mask.csv` (1 = cortex, 0 = medial wall).

Writes into OUTDIR:
* `lh.off`: the left hemisphere with the medial wall removed (the faces whose three vertices
  are cortex, the largest connected piece; unused vertices dropped and renumbered).
* `rh_mirrored.off`: the right hemisphere, x-mirrored (x -> -x, triangles reversed to keep the
  orientation), restricted to the SAME vertices and faces. In fs_LR 32k the left sphere and the
  x-mirrored right sphere coincide vertex by vertex, so the vertex index of the two files is
  the reference correspondence (HCP's fs_LR); the left mask is used for both (documented
  simplification: the right's own mask differs by a few vertices).
* `landmarks_{5,10,20}.txt`: K landmark curves (slits of about 8 vertices, shortest edge
  paths in lh lengths, end points spread by farthest-point sampling, at least 3 rings from the
  boundary and from each other). The same vertex ids are valid on both files (same faces), so
  one file serves as --landmarks-src and --landmarks-tgt.
"""
import base64, gzip, heapq, os, sys, zipfile, zlib
import xml.etree.ElementTree as ET
import numpy as np

DT = {"NIFTI_TYPE_FLOAT32": np.float32, "NIFTI_TYPE_INT32": np.int32, "NIFTI_TYPE_UINT8": np.uint8}


def read_gifti(data):
    root = ET.fromstring(data)
    out = []
    for da in root.iter("DataArray"):
        enc = da.get("Encoding")
        dims = [int(da.get("Dim%d" % i)) for i in range(int(da.get("Dimensionality")))]
        raw = base64.b64decode("".join(da.find("Data").text.split()))
        if enc == "GZipBase64Binary":
            raw = zlib.decompress(raw)
        elif enc != "Base64Binary":
            raise ValueError("unsupported GIfTI encoding %s" % enc)
        dt = np.dtype(DT[da.get("DataType")])
        dt = dt.newbyteorder(">" if da.get("Endian") == "BigEndian" else "<")
        a = np.frombuffer(raw, dtype=dt).astype(dt.newbyteorder("="))
        order = "F" if da.get("ArrayIndexingOrder") == "ColumnMajorOrder" else "C"
        out.append((da.get("Intent"), a.reshape(dims, order=order)))
    pts = next(a for i, a in out if i == "NIFTI_INTENT_POINTSET").astype(np.float64)
    tri = next(a for i, a in out if i == "NIFTI_INTENT_TRIANGLE").astype(np.int64)
    return pts, tri


def write_off(path, pts, tri):
    with open(path, "w") as f:
        f.write("OFF\n%d %d 0\n" % (len(pts), len(tri)))
        for p in pts:
            f.write("%.9g %.9g %.9g\n" % tuple(p))
        for t in tri:
            f.write("3 %d %d %d\n" % tuple(t))


def largest_component(tri, n):
    parent = np.arange(n)

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b, c in tri:
        for u, v in ((a, b), (b, c)):
            ru, rv = find(u), find(v)
            if ru != rv:
                parent[ru] = rv
    roots = np.array([find(t[0]) for t in tri])
    vals, counts = np.unique(roots, return_counts=True)
    return tri[roots == vals[np.argmax(counts)]]


def adjacency(tri, n):
    adj = [set() for _ in range(n)]
    for a, b, c in tri:
        adj[a].update((b, c)); adj[b].update((a, c)); adj[c].update((a, b))
    return [sorted(s) for s in adj]


def boundary_vertices(tri):
    from collections import Counter
    e = Counter()
    for a, b, c in tri:
        for u, v in ((a, b), (b, c), (c, a)):
            e[(min(u, v), max(u, v))] += 1
    bv = set()
    for (u, v), k in e.items():
        if k == 1:
            bv.update((u, v))
    return bv


def rings_from(adj, seeds, n):
    d = np.full(n, 10**9)
    q = list(seeds)
    for s in q:
        d[s] = 0
    i = 0
    while i < len(q):
        v = q[i]; i += 1
        for w in adj[v]:
            if d[w] > d[v] + 1:
                d[w] = d[v] + 1
                q.append(w)
    return d


def dijkstra(adj, pts, a, b, blocked):
    dist = {a: 0.0}
    prev = {}
    h = [(0.0, a)]
    while h:
        d, v = heapq.heappop(h)
        if v == b:
            break
        if d > dist.get(v, 1e300):
            continue
        for w in adj[v]:
            if blocked[w]:
                continue
            nd = d + float(np.linalg.norm(pts[v] - pts[w]))
            if nd < dist.get(w, 1e300):
                dist[w] = nd; prev[w] = v
                heapq.heappush(h, (nd, w))
    if b not in dist:
        return None
    path = [b]
    while path[-1] != a:
        path.append(prev[path[-1]])
    return path[::-1]


def landmarks(pts, tri, k, seed_step=8):
    n = len(pts)
    adj = adjacency(tri, n)
    bnd = boundary_vertices(tri)
    far = rings_from(adj, bnd, n)
    blocked = far < 4
    # farthest-point sampling of curve start points among vertices far from the boundary
    cand = np.where(~blocked)[0]
    starts = [int(cand[np.argmax(far[cand])])]
    dmin = np.linalg.norm(pts - pts[starts[0]], axis=1)
    while len(starts) < k:
        c = cand[np.argmax(dmin[cand])]
        starts.append(int(c))
        dmin = np.minimum(dmin, np.linalg.norm(pts - pts[c], axis=1))
    curves = []
    for s in starts:
        # end point: the vertex `seed_step` rings away along a deterministic direction
        r = rings_from(adj, [s], n)
        ring = [v for v in np.where(r == seed_step)[0] if not blocked[v]]
        if not ring:
            continue
        e = min(ring, key=lambda v: (pts[v][1], v))
        path = dijkstra(adj, pts, s, int(e), blocked)
        if path is None or len(path) < 3 or any(blocked[v] for v in path):
            continue
        curves.append(path)
        near = rings_from(adj, path, n) < 3
        blocked |= near
    return curves


def main():
    whl, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    z = zipfile.ZipFile(whl)
    base = "brainspace/datasets/surfaces/"
    lp, lt = read_gifti(z.read(base + "conte69_32k_lh.gii"))
    rp, rt = read_gifti(z.read(base + "conte69_32k_rh.gii"))
    mask = np.loadtxt(z.open(base + "conte69_32k_lh_mask.csv")).astype(bool)
    canon = lambda t: {tuple(np.roll(x, -int(np.argmin(x)))) for x in t}
    same = canon(lt) == canon(rt[:, [0, 2, 1]])
    keep = lt[mask[lt].all(axis=1)]
    keep = largest_component(keep, len(lp))
    used = np.unique(keep)
    remap = -np.ones(len(lp), dtype=np.int64)
    remap[used] = np.arange(len(used))
    tri = remap[keep]
    lpos = lp[used]
    rpos = rp[used] * np.array([-1.0, 1.0, 1.0])
    write_off(os.path.join(out, "lh.off"), lpos, tri)
    # the right hemisphere's triangles are the left's with reversed orientation; mirroring x
    # reverses it back, so the mirrored right surface takes the left's triangles as they are
    write_off(os.path.join(out, "rh_mirrored.off"), rpos, tri)
    np.savetxt(os.path.join(out, "vertex_ids.txt"), used, fmt="%d")
    for k in (5, 10, 20):
        cs = landmarks(lpos, tri, k)
        with open(os.path.join(out, "landmarks_%d.txt" % k), "w") as f:
            for i, c in enumerate(cs):
                f.write("name=c%d slit %s\n" % (i, " ".join(map(str, c))))
        print("landmarks_%d.txt: %d curves" % (k, len(cs)))
    print("lh: %d vertices, %d faces; rh triangles = lh triangles reversed: %s" % (len(lpos), len(tri), same))


if __name__ == "__main__":
    main()
