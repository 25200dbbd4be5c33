#!/usr/bin/env python3
"""Writes the hand-made seeds fuzz/corpus/register/seed-* of the `register` target (input
layout: fuzz/register_check.rs): the generated landmarked pairs that reach the landmarked
hyperbolic path (`registration::landmarked`), and the refusals around them (unpaired, out of
range, crossing, permuted names), on the pair and on the small built-in meshes. Run from fuzz/.
`cargo fuzz cmin` (scripts/fuzz.sh) keeps the seeds that add coverage under SHA-1 names."""
import os, random

random.seed(12)

def put(name, data):
    d = os.path.join("corpus", "register")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "seed-" + name), "wb") as f:
        f.write(bytes(data))

def curve_bytes(n=40):
    return [random.randrange(256) for _ in range(n)]

# [source mesh, target mesh, flags, jitter, n_curves, curve bytes...]
# mesh 7 and 7: the generated pair of disk(8) with 1 + n % 3 curves; jitter = bend (low 4 bits),
# stretch (bits 4-5), displacement (bits 6-7, x 0.2 rad)
put("pair-2-curves", [7, 7, 0, 8, 1])
put("pair-3-curves", [7, 7, 0, 8, 2])
put("pair-3-curves-displaced", [7, 7, 0, 8 + 16 + 128, 2])
put("pair-2-curves-flat", [7, 7, 0, 0, 1])
put("pair-1-curve", [7, 7, 0, 8, 0])
put("pair-unpaired", [7, 7, 1, 8, 2])
put("pair-out-of-range", [7, 7, 2, 8, 2])
put("pair-permuted-names", [7, 7, 16, 8, 2])
put("pair-byte-curves-crossing", [7, 7, 8 | 4, 8, 2] + curve_bytes())
put("pair-byte-curves", [7, 7, 8, 8, 3] + curve_bytes())
put("disk6-curves", [6, 6, 0, 5, 2] + curve_bytes())
put("disk6-crossing", [6, 6, 4, 5, 3] + curve_bytes())
put("disk6-out-of-range-named", [6, 6, 2 | 16, 5, 2] + curve_bytes())
put("sphere-sphere", [5, 5, 0, 0, 0])
put("disk-sphere", [2, 5, 0, 0, 1] + curve_bytes())
put("annulus-annulus", [3, 3, 0, 0, 1] + curve_bytes())
