"""The same bits from Python as from the `conformal` CLI, and round trips with trimesh/libigl."""
import json
import subprocess

import numpy as np
import pytest

import conformal
from conftest import cli_binary, mesh_path


def read_obj_vt(path):
    """The `vt` lines of an OBJ written by the CLI (`{:?}` floats round-trip exactly)."""
    vt = [list(map(float, l.split()[1:3])) for l in open(path) if l.startswith("vt ")]
    return np.array(vt, dtype=np.float64)


@pytest.mark.parametrize("method", ["disk", "rect"])
def test_flatten_bit_identical_to_cli(tmp_path, face, method):
    out = tmp_path / "out.obj"
    subprocess.run([cli_binary(), "flatten", str(mesh_path("face.off")), "--method", method, "-o", str(out)], check=True, capture_output=True)
    cli_uv = read_obj_vt(out)
    V, F = face
    uv, _ = conformal.flatten(V, F, method=method)
    assert cli_uv.shape == uv.shape
    assert cli_uv.tobytes() == uv.tobytes(), f"max diff {np.abs(cli_uv - uv).max()}"


def test_planted_difference_is_detected(tmp_path, face):
    # the comparison above is sensitive to one ulp
    V, F = face
    uv, _ = conformal.flatten(V, F)
    bad = uv.copy()
    bad[17, 0] = np.nextafter(bad[17, 0], 2.0)
    assert bad.tobytes() != uv.tobytes()


def test_write_read_round_trip(tmp_path, face):
    V, F = face
    uv, _ = conformal.flatten(V, F)
    p = tmp_path / "m.obj"
    conformal.write(p, V, F, uv)
    V2, F2 = conformal.read(p)
    assert V2.tobytes() == V.tobytes() and (F2 == F).all()
    assert read_obj_vt(p).tobytes() == uv.tobytes()


def test_trimesh_round_trip(face):
    trimesh = pytest.importorskip("trimesh")
    m = trimesh.load(str(mesh_path("face.off")), process=False)
    V, F = conformal.read(mesh_path("face.off"))
    assert np.array_equal(np.asarray(m.vertices), V) and np.array_equal(np.asarray(m.faces), F)
    uv, rep = conformal.flatten(m.vertices, m.faces)  # trimesh's TrackedArray, int64
    uv0, _ = conformal.flatten(V, F)
    assert uv.tobytes() == uv0.tobytes()
    assert conformal.info(m.vertices, m.faces)["genus"] == 0
    # back into trimesh: a planar mesh with the same faces and the same (positive) orientation
    flat = trimesh.Trimesh(np.c_[uv, np.zeros(len(uv))], F, process=False)
    assert (flat.face_normals[:, 2] > 0).all()
    assert abs(flat.area - np.pi) < 0.05  # the unit disk, up to the polygonal boundary


def test_libigl_round_trip(face):
    igl = pytest.importorskip("igl")
    V, F = conformal.read(mesh_path("face.off"))
    Vi, Fi = igl.read_triangle_mesh(str(mesh_path("face.off")))[:2]
    assert np.array_equal(Vi, V) and np.array_equal(Fi, F)
    uv, rep = conformal.flatten(Vi, Fi.astype(np.int32))
    uv0, _ = conformal.flatten(V, F)
    assert uv.tobytes() == uv0.tobytes()
    # libigl's boundary loop is our boundary, and the map sends it onto the unit circle
    bnd = igl.boundary_loop(Fi)
    assert np.allclose(np.hypot(uv[bnd, 0], uv[bnd, 1]), 1.0, atol=1e-12)
    # libigl's own harmonic map with the same boundary values agrees (same cotangent Laplacian
    # up to solver rounding): a cross-check between two implementations
    uvi = igl.harmonic(Vi, Fi, bnd, uv[bnd], 1)
    assert np.abs(uvi - uv).max() < 1e-8
    # and our verify accepts libigl's map
    assert conformal.verify(Vi, Fi, uvi)["all_checks_passed"]


def _checks(rep):
    out = []

    def walk(x):
        if isinstance(x, dict):
            if {"name", "value", "tolerance", "pass"} <= x.keys():
                out.append((x["name"], x["value"], x["tolerance"], x["pass"]))
            for v in x.values():
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)

    walk(rep)
    return out


@pytest.mark.parametrize("kind", ["uv", "sphere"])
def test_verify_in_memory_equals_cli_verify(tmp_path, kind):
    # conformal.verify runs the CLI's checks on the arrays (no files): the same checks,
    # values and measurements as `conformal verify MESH MAP --json` on the same map
    name = "face.off" if kind == "uv" else "sphere.off"
    V, F = conformal.read(mesh_path(name))
    uv, _ = conformal.flatten(V, F, method="disk" if kind == "uv" else "sphere")
    m = tmp_path / "map.obj"
    if kind == "uv":
        conformal.write(m, V, F, uv)
        args = []
    else:
        conformal.write(m, uv, F)
        args = ["--positions"]
    out = subprocess.run([cli_binary(), "verify", str(mesh_path(name)), str(m), "--json", *args], capture_output=True, text=True, check=True)
    cli = json.loads(out.stdout)
    py = conformal.verify(V, F, uv)
    assert _checks(py) == _checks(cli) and len(_checks(py)) >= 3
    for key in ("kind", "measurements", "histograms", "flipped_faces", "zero_area_faces", "all_checks_passed"):
        assert py[key] == cli[key], key
    assert py["map"] == "uv" and py["mesh"] == "V"
