#!/usr/bin/env python3
"""scipy baseline for `conformal spectrum` (issue 14): builds the same pencil L phi = lambda M phi
independently of the Rust code (own OFF/OBJ reader, own cotangent Laplacian and barycentric
lumped mass from the vertex positions) and solves it with ARPACK through
scipy.sparse.linalg.eigsh in shift-invert mode (sigma below the spectrum, SuperLU factor).

  spectrum_scipy.py eig MESH [--k 50] [--mass lumped|none] [--tol 1e-10] [--sigma S] [--repeat R]
      prints JSON {"n", "k", "eigenvalues", "seconds" (best of R eigsh calls, assembly excluded),
      "sigma", "tol"}
  spectrum_scipy.py gifti2off IN.gii OUT.off
      converts a GIFTI surface (e.g. brainspace's conte69_32k_lh.gii) into an OFF file

L is positive semi-definite with L_ij = -(cot a_ij + cot b_ij)/2, L_ii = -sum_j L_ij (the
library's sign); lumped M_ii = one third of the areas of the faces at vertex i. The default
shift is the library's default: sigma = 0.03 * tr(L) / tr(M) / n, and eigsh is called with
sigma = -sigma (ARPACK mode 3 on (L + sigma M)^-1 M); tol is ARPACK's relative Ritz-value
tolerance, the same criterion as the library's `tol`.
"""
import argparse
import base64
import gzip
import json
import sys
import time
import xml.etree.ElementTree as ET
import zlib

import numpy as np


def read_mesh(path):
    if path.lower().endswith(".off"):
        return read_off(path)
    if path.lower().endswith(".obj"):
        return read_obj(path)
    raise SystemExit(f"{path}: only .off and .obj are read here")


def read_off(path):
    toks = []
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if line:
                toks.extend(line.split())
    if not toks[0].upper().endswith("OFF"):
        raise SystemExit(f"{path}: not an OFF file")
    i = 1
    nv, nf = int(toks[i]), int(toks[i + 1])
    i += 3
    v = np.array(toks[i:i + 3 * nv], dtype=float).reshape(nv, 3)
    i += 3 * nv
    faces = []
    for _ in range(nf):
        c = int(toks[i])
        idx = [int(t) for t in toks[i + 1:i + 1 + c]]
        i += 1 + c
        for k in range(1, c - 1):
            faces.append((idx[0], idx[k], idx[k + 1]))
    return v, np.array(faces, dtype=np.int64)


def read_obj(path):
    v, faces = [], []
    with open(path) as f:
        for line in f:
            p = line.split()
            if not p:
                continue
            if p[0] == "v":
                v.append([float(x) for x in p[1:4]])
            elif p[0] == "f":
                idx = [int(t.split("/")[0]) for t in p[1:]]
                idx = [i - 1 if i > 0 else len(v) + i for i in idx]
                for k in range(1, len(idx) - 1):
                    faces.append((idx[0], idx[k], idx[k + 1]))
    return np.array(v, dtype=float), np.array(faces, dtype=np.int64)


def pencil(v, f, mass):
    import scipy.sparse as sp

    n = len(v)
    L = sp.csr_matrix((n, n))
    rows, cols, vals = [], [], []
    area = np.zeros(len(f))
    for k in range(3):
        i, j, o = f[:, (k + 1) % 3], f[:, (k + 2) % 3], f[:, k]
        a = v[i] - v[o]
        b = v[j] - v[o]
        cross = np.linalg.norm(np.cross(a, b), axis=1)
        cot = np.einsum("ij,ij->i", a, b) / cross
        w = 0.5 * cot
        rows += [i, j, i, j]
        cols += [j, i, i, j]
        vals += [-w, -w, w, w]
        if k == 0:
            area = 0.5 * cross
    L = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    if mass == "lumped":
        m = np.zeros(n)
        for k in range(3):
            np.add.at(m, f[:, k], area / 3.0)
        M = sp.diags(m).tocsc()
    elif mass == "none":
        M = sp.identity(n, format="csc")
    else:
        raise SystemExit(f"mass {mass}: only lumped and none here")
    return L, M


def cmd_eig(a):
    import scipy.sparse.linalg as sla

    v, f = read_mesh(a.mesh)
    used = np.unique(f)
    if len(used) != len(v):
        raise SystemExit(f"{a.mesh}: {len(v) - len(used)} unreferenced vertices; not supported here")
    L, M = pencil(v, f, a.mass)
    n = L.shape[0]
    sigma = a.sigma
    if sigma is None:
        sigma = 0.03 * L.diagonal().sum() / M.diagonal().sum() / n
    best = None
    for _ in range(a.repeat):
        t = time.perf_counter()
        w, _vec = sla.eigsh(L, k=a.k, M=M, sigma=-sigma, which="LM", tol=a.tol)
        dt = time.perf_counter() - t
        best = dt if best is None else min(best, dt)
    w = np.sort(w)
    print(json.dumps({"n": n, "k": a.k, "eigenvalues": w.tolist(), "seconds": best, "sigma": sigma, "tol": a.tol}))


def cmd_gifti2off(a):
    root = ET.parse(a.gii).getroot()
    arrays = {}
    for da in root.iter("DataArray"):
        intent = da.get("Intent")
        enc = da.get("Encoding")
        dtype = {"NIFTI_TYPE_FLOAT32": "<f4", "NIFTI_TYPE_INT32": "<i4"}[da.get("DataType")]
        if da.get("Endian", "LittleEndian") != "LittleEndian":
            dtype = dtype.replace("<", ">")
        text = da.find("Data").text.strip()
        raw = base64.b64decode(text)
        if enc == "GZipBase64Binary":
            raw = zlib.decompress(raw)
        elif enc != "Base64Binary":
            raise SystemExit(f"{a.gii}: encoding {enc} not supported")
        dims = [int(da.get(f"Dim{i}")) for i in range(int(da.get("Dimensionality")))]
        arrays[intent] = np.frombuffer(raw, dtype=dtype).reshape(dims)
    v = arrays["NIFTI_INTENT_POINTSET"].astype(float)
    t = arrays["NIFTI_INTENT_TRIANGLE"].astype(np.int64)
    with open(a.off, "w") as out:
        out.write(f"OFF\n{len(v)} {len(t)} 0\n")
        for p in v:
            out.write(f"{p[0]:.9g} {p[1]:.9g} {p[2]:.9g}\n")
        for tri in t:
            out.write(f"3 {tri[0]} {tri[1]} {tri[2]}\n")
    print(json.dumps({"vertices": len(v), "faces": len(t), "off": a.off}))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("eig")
    e.add_argument("mesh")
    e.add_argument("--k", type=int, default=50)
    e.add_argument("--mass", default="lumped")
    e.add_argument("--tol", type=float, default=1e-10)
    e.add_argument("--sigma", type=float, default=None)
    e.add_argument("--repeat", type=int, default=1)
    g = sub.add_parser("gifti2off")
    g.add_argument("gii")
    g.add_argument("off")
    a = p.parse_args()
    {"eig": cmd_eig, "gifti2off": cmd_gifti2off}[a.cmd](a)


if __name__ == "__main__":
    main()
