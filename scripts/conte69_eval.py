#!/usr/bin/env python3
"""Distance of a `conformal register` map of the conte69 pair to the reference correspondence.

Usage: conte69_eval.py SOURCE.off TARGET.off MAP.tsv

The pair of `conte69_pair.py` shares its vertex numbering (fs_LR), so the reference image of
source vertex i is target vertex i. Prints the median and 95th percentile (and max) of
|image(i) - target(i)| in mm and relative to the target's bounding-box diagonal, as JSON.
"""
import json, sys
import numpy as np


def read_off(path):
    with open(path) as f:
        tok = f.read().split()
    assert tok[0] == "OFF"
    nv, nf = int(tok[1]), int(tok[2])
    p = np.array(tok[4:4 + 3 * nv], dtype=float).reshape(nv, 3)
    t = np.array(tok[4 + 3 * nv:4 + 3 * nv + 4 * nf], dtype=np.int64).reshape(nf, 4)[:, 1:]
    return p, t


def main():
    _, tp = None, None
    sp, _ = read_off(sys.argv[1])
    tp, tt = read_off(sys.argv[2])
    m = np.loadtxt(sys.argv[3], skiprows=1)
    face = m[:, 1].astype(np.int64)
    b = m[:, 2:5]
    img = (tp[tt[face]] * b[:, :, None]).sum(axis=1)
    d = np.linalg.norm(img - tp[: len(img)], axis=1)
    diag = float(np.linalg.norm(tp.max(axis=0) - tp.min(axis=0)))
    print(json.dumps({"median_mm": float(np.median(d)), "p95_mm": float(np.percentile(d, 95)), "max_mm": float(d.max()),
                      "median_rel": float(np.median(d)) / diag, "p95_rel": float(np.percentile(d, 95)) / diag, "diag_mm": diag}))


if __name__ == "__main__":
    main()
