#!/usr/bin/env python3
"""Writes the hand-made seeds fuzz/corpus/{flatten,verify}/seed-* of the `flatten` and
`verify` targets (input layouts: fuzz/flatten_check.rs, fuzz/verify_check.rs and
fuzz/fuzz_input.rs). Run from fuzz/. `cargo fuzz cmin` (scripts/fuzz.sh) keeps the seeds that add
coverage under SHA-1 names, beside the files the fuzzer found."""
import os, random

random.seed(7)

def put(target, name, data):
    d = os.path.join("corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "seed-" + name), "wb") as f:
        f.write(bytes(data))

def noise(n):
    return [random.randrange(256) for _ in range(n)]

# surface: 3 size bytes, mode, extra, 7 defect bytes (collapse face, collapse exponent, flat
# face, flat t (2 bytes), special vertex, special kind, scale), then perturbations
def surface(mode, extra=0, sizes=(1, 1, 128), defects=(3, 5, 7, 0, 128, 2, 1, 4)):
    return list(sizes) + [mode, extra] + list(defects) + noise(600)

METHODS = ["disk", "sphere", "torus", "rectquad", "rectcyl", "annulus", "slit"]
for m, name in enumerate(METHODS):
    put("flatten", f"{name}-clean", [m, 16 + m, 0, 0] + surface(0, sizes=(2, 2, 100)))
    put("flatten", f"{name}-noisy", [m, 17, 0, 0] + surface(2))
    put("flatten", f"{name}-rough-nofallback", [m, 18, 4, 0] + surface(3))
    put("flatten", f"{name}-needle", [m, 19, 1, 0] + surface(4 + 1, defects=(9, 12, 0, 0, 0, 0, 0, 0)))
    put("flatten", f"{name}-collapsed", [m, 20, 2, 0] + surface(4, defects=(2, 16, 0, 0, 0, 0, 0, 0)))
    put("flatten", f"{name}-flat-face", [m, 21, 0, 0] + surface(8, defects=(0, 0, 5, 128, 128, 0, 0, 0)))
    put("flatten", f"{name}-duplicate", [m, 22, 0, 0] + surface(16 + 1))
    put("flatten", f"{name}-huge", [m, 23, 0, 0] + surface(32, defects=(0, 0, 0, 0, 0, 0, 0, 7)))
    put("flatten", f"{name}-tiny", [m, 24, 0, 0] + surface(32, defects=(0, 0, 0, 0, 0, 0, 0, 0)))
    put("flatten", f"{name}-nan", [m, 25, 0, 0] + surface(64, extra=0x80))
    put("flatten", f"{name}-lengths", [m, 26, 0, 0] + surface(128 + 1, extra=2))
    put("flatten", f"{name}-validated", [m, 27, 8, 2] + surface(16 + 2, extra=0x80))
    put("flatten", f"{name}-wrong-topology", [m, m + 1, 0, 0] + surface(0))
put("flatten", "rectquad-picked-corners", [3, 16, 64, 0] + surface(1))
put("flatten", "rectquad-unordered-corners", [3, 16, 64, 1] + surface(1))
put("flatten", "slit-outer-2", [6, 16, 0, 2 + 8] + surface(1))
put("flatten", "sphere-noflow", [1, 16, 32, 0] + surface(2, sizes=(3, 0, 0)))
put("flatten", "empty", [])

# verify: shape, connectivity defect, map mode, lengths mode, surface, then map/lengths bytes
for s in range(6):
    for conn in range(8):
        put("verify", f"shape{s}-conn{conn}", [s, conn, conn % 4, conn % 4 + 4 * (conn % 3)] + surface(conn % 3))
    put("verify", f"shape{s}-arbitrary-uv", [s, 0, 3 + 16, 3] + surface(1))
    put("verify", f"shape{s}-similarity", [s, 0, 1, 0] + surface(0))
    put("verify", f"shape{s}-sphere-points", [s, 0, 32, 1] + surface(2))
    put("verify", f"shape{s}-degenerate", [s, 0, 0, 8] + surface(4 + 8 + 64, defects=(1, 16, 2, 0, 0, 3, 0, 0)))
put("verify", "empty", [])
