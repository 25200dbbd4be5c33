"""The Python API: arrays in and out, info/validate/repair, errors, checks, GIL."""
import json
import subprocess
import threading
import time

import numpy as np
import pytest

import conformal
from conftest import cli_binary, grid_disk, mesh_path


def test_read_shapes_and_dtypes(face):
    V, F = face
    assert V.shape == (1180, 3) and V.dtype == np.float64
    assert F.shape == (2000, 3) and F.dtype == np.int64
    assert F.min() == 0 and F.max() == 1179


def test_info_matches_cli_json(face):
    V, F = face
    py = conformal.info(V, F)
    out = subprocess.run([cli_binary(), "info", "--json", str(mesh_path("face.off"))], capture_output=True, text=True, check=True)
    cli = json.loads(out.stdout)
    for k in ("file", "format"):
        cli.pop(k)
    assert py == cli
    assert py["genus"] == 0 and py["boundary_loops"] == 1 and py["euler_characteristic"] == 1


def test_info_genus_of_torus():
    V, F = conformal.read(mesh_path("torus.off"))
    i = conformal.info(V, F)
    assert i["genus"] == 1 and i["euler_characteristic"] == 0 and i["valid"]


def test_validate_and_repair_on_a_dirty_mesh():
    V, F = conformal.read(mesh_path("cow.obj"))
    problems = conformal.validate(V, F)
    assert problems, "cow.obj has a pinch vertex"
    assert any(p["kind"] == "nonmanifold_vertex" or "vertex" in json.dumps(p["element"]) for p in problems)
    assert conformal.info(V, F)["genus"] is None
    V2, F2, rep = conformal.repair(V, F, split_pinches=True)
    # the split copy of vertex 253 keeps its position: only that duplicate remains
    left = rep["repaired"]["problems"]
    assert [p["kind"] for p in left] == ["duplicate_vertex"] and "vertex 253" in left[0]["detail"]
    assert rep["repaired"]["genus"] == 0 and rep["repaired"]["manifold"]
    assert len(rep["original_vertex"]) == len(V2) == len(V) + 1
    assert rep["original_vertex"][-1] == 253
    assert conformal.validate(V2, F2) == left


def test_flatten_disk_report_and_invariants(face):
    V, F = face
    uv, report = conformal.flatten(V, F, method="disk")
    assert uv.shape == (len(V), 2) and uv.dtype == np.float64
    assert report["all_checks_passed"] is True and report["lenient"] is False
    assert report["flipped_faces"] == 0
    assert {"checks", "measurements", "notes"} <= report.keys()
    assert all(c["pass"] for c in report["checks"]) and report["checks"]
    # boundary on the unit circle, everything inside
    r = np.hypot(uv[:, 0], uv[:, 1])
    assert r.max() <= 1 + 1e-12
    # the independent checks agree (verify is the CLI's `verify` code)
    v = conformal.verify(V, F, uv)
    assert v["all_checks_passed"] and v["flipped_faces"] == 0


def test_flatten_other_methods():
    V, F = conformal.read(mesh_path("torus.off"))
    uv, rep = conformal.flatten(V, F, method="torus")
    s = rep["sliced"]
    assert uv.shape == (len(s["V"]), 2) and s["F"].shape[1] == 3 and len(s["to_original"]) == len(s["V"])
    assert rep["all_checks_passed"] and "tau" in rep
    V, F = conformal.read(mesh_path("sphere.off"))
    pts, rep = conformal.flatten(V, F, method="sphere")
    assert pts.shape == (len(V), 3)
    assert np.abs(np.linalg.norm(pts, axis=1) - 1).max() < 1e-9
    assert rep["all_checks_passed"]


def test_uniformize_torus_flat():
    V, F = conformal.read(mesh_path("torus.off"))
    res, rep = conformal.uniformize(V, F)
    assert rep["genus"] == 1 and rep["geometry"] == "euclidean"
    assert rep["all_checks_passed"]
    assert res["uv"].shape == (len(res["V"]), 2) and len(res["u"]) == len(V)


def test_failed_check_raises_and_lenient_returns():
    # planted defect: a flow tolerance far too loose leaves a metric that is not flat enough
    # to lay out isometrically, so the layout / deck-group checks fail (as in the CLI tests)
    V, F = conformal.read(mesh_path("torus.off"))
    with pytest.raises(conformal.CheckFailed) as e:
        conformal.uniformize(V, F, tolerance=1e-2)
    rep = e.value.report
    assert isinstance(rep, dict) and rep["all_checks_passed"] is False
    assert "check " in str(e.value)
    assert isinstance(e.value, conformal.Error)
    res, rep2 = conformal.uniformize(V, F, tolerance=1e-2, lenient=True)
    assert rep2["all_checks_passed"] is False and rep2["lenient"] is True
    assert "uv" in res


def test_folded_map_raises_checkfailed_with_result():
    # bunny.obj's cotangent map folds (133 flipped faces, the CLI's --allow-flips example)
    V, F = conformal.read(mesh_path("bunny.obj"))
    with pytest.raises(conformal.CheckFailed) as e:
        conformal.flatten(V, F, method="disk", allow_flips=True)
    uv, rep = e.value.result
    assert rep["flipped_faces"] > 0 and rep["all_checks_passed"] is False
    assert any(c["name"] == "flips" and not c["pass"] for c in e.value.report["checks"])
    # the independent verify sees the same folds
    with pytest.raises(conformal.CheckFailed):
        conformal.verify(V, F, uv)
    v = conformal.verify(V, F, uv, lenient=True)
    assert v["flipped_faces"] == rep["flipped_faces"] and not v["all_checks_passed"]
    # with the default fallback the map is a valid embedding
    uv2, rep2 = conformal.flatten(V, F, method="disk")
    assert rep2["all_checks_passed"] and rep2["fell_back"]


def test_typed_errors():
    V, F = conformal.read(mesh_path("torus.off"))
    with pytest.raises(conformal.Error) as e:
        conformal.flatten(V, F, method="disk")  # a closed surface is not a disk
    assert not isinstance(e.value, conformal.CheckFailed)
    assert type(e.value) is not conformal.Error and str(e.value)
    with pytest.raises(conformal.IoError):
        conformal.read("/nonexistent/mesh.off")
    with pytest.raises(conformal.InputError):
        conformal.flatten(V, F, method="no-such-method")
    Vc, Fc = conformal.read(mesh_path("cow.obj"))
    with pytest.raises(conformal.MeshError, match="vertex 253"):
        conformal.flatten(Vc, Fc)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda V, F: (V[:, :2], F), "shape"),
        (lambda V, F: (V, F[:, :2]), "shape"),
        (lambda V, F: (np.where(np.arange(len(V))[:, None] == 7, np.nan, V), F), "vertex 7"),
        (lambda V, F: (np.where(np.arange(len(V))[:, None] == 3, np.inf, V), F), "vertex 3"),
        (lambda V, F: (V, np.where(np.arange(len(F))[:, None] == 5, len(V), F)), "face 5"),
        (lambda V, F: (V, np.where(np.arange(len(F))[:, None] == 9, -1, F)), "face 9"),
        (lambda V, F: (V, F.astype(np.float64)), "integer"),
        (lambda V, F: (V.astype(complex), F), "real"),
        (lambda V, F: (V.ravel(), F), "shape"),
    ],
)
def test_bad_arrays_raise_clear_errors(face, make, match):
    V, F = face
    Vb, Fb = make(V.copy(), F.copy())
    for fn in (conformal.info, conformal.flatten, conformal.validate):
        with pytest.raises(conformal.InputError, match=match):
            fn(Vb, Fb)


def test_noncontiguous_and_other_dtypes_accepted(face):
    V, F = face
    uv, _ = conformal.flatten(V, F)
    Vnc = np.asfortranarray(V)
    Fnc = np.ascontiguousarray(F[:, ::-1])[:, ::-1]  # a negative-stride view
    assert not Fnc.flags["C_CONTIGUOUS"]
    uv2, _ = conformal.flatten(Vnc, Fnc.astype(np.int32))
    assert uv2.tobytes() == uv.tobytes()
    big = np.zeros((len(V), 6))
    big[:, ::2] = V
    uv3, _ = conformal.flatten(big[:, ::2], F.astype(np.uint32))
    assert uv3.tobytes() == uv.tobytes()


def test_gil_released_during_flatten():
    V, F = grid_disk(120)
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=ticker)
    t0 = time.perf_counter()
    t.start()
    conformal.flatten(V, F)
    t1 = time.perf_counter()
    stop.set()
    t.join()
    inside = [x for x in ticks if t0 < x < t1]
    # a held GIL would freeze the ticker for the whole call
    assert t1 - t0 > 0.05
    assert len(inside) >= 10, (len(inside), t1 - t0)


def test_locate_and_harmonic_measure():
    V, F = grid_disk(12, bump=0.0)
    info = conformal.info(V, F)
    assert info["boundary_loops"] == 1
    src = 6 * 13 + 6  # the centre vertex
    omega, rep = conformal.harmonic_measure(V, F, src)
    assert rep["all_checks_passed"]
    assert abs(omega.sum() - 1) < 1e-9 and omega.min() >= 0
    b = rep["boundary"]
    hits = {int(v): int(round(1000 * w)) for v, w in zip(b, omega)}
    s, rep = conformal.locate(V, F, hits)
    assert s.shape == (1, 3)
    assert np.linalg.norm(s[0, :2] - V[src, :2]) < 0.1
    with pytest.raises(conformal.InputError, match="not a boundary vertex"):
        conformal.locate(V, F, {src: 5})


def test_verify_detects_a_planted_fold(face):
    V, F = face
    uv, _ = conformal.flatten(V, F)
    assert conformal.verify(V, F, uv)["all_checks_passed"]
    bad = uv.copy()
    k = int(np.argmin(np.hypot(uv[:, 0] - 0.3, uv[:, 1])))  # an interior vertex near (0.3, 0)
    bad[k] = [-0.3, 0.0]  # moved across the disk: its fan folds over
    with pytest.raises(conformal.CheckFailed) as e:
        conformal.verify(V, F, bad)
    rep = e.value.report
    assert rep["flipped_faces"] > 0 and rep["all_checks_passed"] is False
    assert any(c["name"] == "flipped_faces" and not c["pass"] for c in rep["checks"])


def test_render_png(face, tmp_path):
    V, F = face
    uv, _ = conformal.flatten(V, F)
    d = conformal.area_distortion(V, F, uv)
    assert d.shape == (len(F),) and np.isfinite(d).all()
    # a conformal map of a nearly flat patch is close to area preserving on average
    assert abs(np.median(d)) < 1.0
    p = tmp_path / "x.png"
    conformal.render(p, F, uv, values=d, size=64)
    b = p.read_bytes()
    assert b[:8] == b"\x89PNG\r\n\x1a\n" and int.from_bytes(b[16:20], "big") == 64
    with pytest.raises(conformal.InputError, match="faces"):
        conformal.render(p, F, uv, values=d[:-1])


def test_bad_ids_raise_input_error(face):
    V, F = face
    with pytest.raises(conformal.InputError, match="corners"):
        conformal.flatten(V, F, method="rect", corners=[0, 1, -2, 3])
    with pytest.raises(conformal.InputError, match="corners"):
        conformal.flatten(V, F, method="rect", corners=[0, 1, 2])
    with pytest.raises(conformal.InputError, match="does not exist"):
        conformal.flatten(V, F, method="rect", corners=[0, 1, 2, 10**6])
    with pytest.raises(conformal.InputError, match="vertex"):
        conformal.harmonic_measure(V, F, -1)
    with pytest.raises(conformal.InputError, match="negative"):
        conformal.locate(V, F, {0: -3})
