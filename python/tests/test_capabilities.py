"""spectrum, hdd, handles, colon, pants, locate and register: the same bits from Python as
from the `conformal` CLI on the same input, typed errors, failed checks raising."""
import json
import subprocess

import numpy as np
import pytest

import conformal
from conftest import cli_binary, grid_disk, mesh_path


def cli(*args, ok=(0,)):
    out = subprocess.run([cli_binary(), *map(str, args)], capture_output=True, text=True)
    assert out.returncode in ok, out.stderr
    return out


def checks_in(x, out=None):
    """Every check object anywhere in a report (as `cli::verdict::checks_in`): (name, value, pass)."""
    out = [] if out is None else out
    if isinstance(x, dict):
        if {"name", "value", "tolerance", "pass"} <= x.keys():
            out.append((x["name"], x["value"], x["pass"]))
        for v in x.values():
            checks_in(v, out)
    elif isinstance(x, list):
        for v in x:
            checks_in(v, out)
    return out


def read_obj(path):
    """`v` and `f` lines of an OBJ written by the library (shortest round-trip floats)."""
    V, F, vt = [], [], []
    for line in open(path):
        t = line.split()
        if not t:
            continue
        if t[0] == "v":
            V.append([float(x) for x in t[1:4]])
        elif t[0] == "vt":
            vt.append([float(x) for x in t[1:3]])
        elif t[0] == "f":
            F.append([int(x.split("/")[0]) - 1 for x in t[1:4]])
    return np.array(V), np.array(F, dtype=np.int64), np.array(vt)


def same_bits(a, b):
    a, b = np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def test_checks_in_and_same_bits_catch_planted_differences():
    # the comparisons below would notice one flipped check and one ulp
    rep = {"checks": [{"name": "a", "value": 1.0, "tolerance": 2.0, "pass": True}], "stages": [{"checks": [{"name": "b", "value": 3.0, "tolerance": 2.0, "pass": False}]}]}
    assert checks_in(rep) == [("a", 1.0, True), ("b", 3.0, False)]
    x = np.linspace(0, 1, 7)
    y = x.copy()
    y[3] = np.nextafter(y[3], 2.0)
    assert same_bits(x, x.copy()) and not same_bits(x, y)


# ---------------------------------------------------------------- spectrum


def test_spectrum_bit_identical_to_cli(tmp_path):
    p = mesh_path("sphere.off")
    out = cli("spectrum", p, "-k", 12, "--json", "-o", tmp_path / "eig.npy")
    c = json.loads(out.stdout)
    rows = np.load(tmp_path / "eig.npy")
    V, F = conformal.read(p)
    (lam, phi), rep = conformal.spectrum(V, F, k=12)
    assert lam.shape == (12,) and phi.shape == (len(V), 12)
    assert same_bits(lam, c["eigenvalues"]) and same_bits(lam, rows[0])
    assert same_bits(phi, rows[1:])
    assert rep["residuals"] == c["residuals"] and rep["iterations"] == c["iterations"]
    assert checks_in(rep) == checks_in(c) and rep["all_checks_passed"] and c["all_checks_passed"]
    # the pairs: closed sphere -> lambda_0 = 0 (constant eigenvector), M-orthonormal columns
    assert abs(lam[0]) < 1e-10 and np.ptp(phi[:, 0]) < 1e-8
    assert np.all(np.diff(lam) >= 0)


def test_spectrum_loose_solver_fails_its_check_like_the_cli(tmp_path):
    # planted defect: a Lanczos tolerance far too loose leaves residuals the gate refuses
    p = mesh_path("sphere.off")
    V, F = conformal.read(p)
    with pytest.raises(conformal.CheckFailed, match="eigen_residual_max") as e:
        conformal.spectrum(V, F, k=10, tol=1e-3)
    rep = e.value.report
    assert rep["all_checks_passed"] is False and rep["lenient"] is False
    lam, phi = e.value.result
    assert lam.shape == (10,) and phi.shape == (len(V), 10)
    (lam2, _), rep2 = conformal.spectrum(V, F, k=10, tol=1e-3, lenient=True)
    assert rep2["all_checks_passed"] is False and rep2["lenient"] is True and same_bits(lam, lam2)
    out = cli("spectrum", p, "-k", 10, "--tol", "1e-3", "--json", ok=(3,))
    c = json.loads(out.stdout)
    assert checks_in(c) == checks_in(rep) and [x for x in checks_in(c) if not x[2]]


def test_spectrum_mass_options_and_errors(face):
    V, F = face
    (l1, _), r1 = conformal.spectrum(V, F, k=4, mass="none")
    (l2, _), r2 = conformal.spectrum(V, F, k=4, mass="consistent")
    assert r1["mass"] == "none" and r2["mass"] == "consistent" and not np.array_equal(l1, l2)
    with pytest.raises(conformal.InputError, match="unknown mass"):
        conformal.spectrum(V, F, k=4, mass="diagonal")
    with pytest.raises(conformal.InputError, match="k"):
        conformal.spectrum(V, F, k=0)


# ---------------------------------------------------------------- hdd


def read_metric_tsv(path):
    rows = [l.split("\t") for l in open(path) if not l.startswith("#") and not l.startswith("edge")]
    return np.array([[int(r[1]), int(r[2])] for r in rows]), np.array([float(r[3]) for r in rows])


def test_hdd_bit_identical_to_cli(tmp_path):
    p = mesh_path("face.off")
    out = cli("hdd", p, "-k", 20, "--metric-out", tmp_path / "m.tsv", "--json")
    c = json.loads(out.stdout)
    edges_c, lengths_c = read_metric_tsv(tmp_path / "m.tsv")
    V, F = conformal.read(p)
    (lengths, edges), rep = conformal.hdd(V, F, k=20)
    assert np.array_equal(edges, edges_c) and same_bits(lengths, lengths_c)
    for key in ("eigenvalues", "quality_histogram", "good_fraction", "repaired_faces", "k", "t", "mass", "vertices", "faces"):
        assert rep[key] == c[key], key
    assert checks_in(rep) == checks_in(c)
    assert rep["all_checks_passed"] and np.all(lengths > 0)
    # every edge of F once
    und = {tuple(sorted(e)) for f in F for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}
    assert {tuple(sorted(e)) for e in edges.tolist()} == und and len(edges) == len(und)


def test_hdd_verified_by_verify_metric_cli(tmp_path):
    # the metric from Python is accepted by the CLI's independent verify --metric
    V, F = conformal.read(mesh_path("face.off"))
    (lengths, edges), _ = conformal.hdd(V, F, k=20)
    m = tmp_path / "m.tsv"
    m.write_text("edge\tv0\tv1\tlength\n" + "".join(f"{e}\t{a}\t{b}\t{l!r}\n" for e, ((a, b), l) in enumerate(zip(edges.tolist(), lengths.tolist()))))
    cli("verify", mesh_path("face.off"), "--metric", m)
    # planted defect: one edge far too long breaks a triangle inequality, the CLI refuses it
    bad = lengths.copy()
    bad[0] = 1e3 * lengths.max()
    m.write_text("edge\tv0\tv1\tlength\n" + "".join(f"{e}\t{a}\t{b}\t{l!r}\n" for e, ((a, b), l) in enumerate(zip(edges.tolist(), bad.tolist()))))
    assert cli("verify", mesh_path("face.off"), "--metric", m, ok=(1, 3)).returncode in (1, 3)


# ---------------------------------------------------------------- colon and handles


@pytest.fixture(scope="module")
def colon_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("colon")
    out = cli("colon", "--handles", 2, "--faces", 4000, "--seed", 3, "-o", d / "c.obj", "--json")
    return d, json.loads(out.stdout)


def test_colon_bit_identical_to_cli(colon_files):
    d, c = colon_files
    (V, F), rep = conformal.colon(handles=2, faces=4000, seed=3)
    Vc, Fc, _ = read_obj(d / "c.obj")
    assert same_bits(V, Vc) and np.array_equal(F, Fc)
    for key in ("vertices", "faces", "genus", "boundaries", "handles", "polyps", "checks", "all_checks_passed"):
        assert rep[key] == c[key], key
    # and the independent count agrees: genus 2 with two boundary loops
    i = conformal.info(V, F)
    assert i["boundary_loops"] == 2 and i["euler_characteristic"] == 2 - 2 * 2 - 2 and rep["genus"] == 2


def test_handles_bit_identical_to_cli(colon_files):
    d, _ = colon_files
    c = json.loads(cli("handles", d / "c.obj", "-k", 20, "--json").stdout)
    V, F, _ = read_obj(d / "c.obj")
    res, rep = conformal.handles(V, F, k=20)
    regions = res["regions"]
    assert len(regions) == len(c["handles"]) == 2
    for r, h in zip(regions, c["handles"]):
        assert r["vertices"].dtype == np.int64 and r["faces"].dtype == np.int64
        assert r["vertices"].tolist() == h["vertices"] and r["faces"].tolist() == h["faces"]
        assert r["curvature"] == h["curvature"] and r["centroid"] == h["centroid"] and r["genus"] == h["genus"] == 1
    assert [u.tolist() for u in res["unresolved"]] == c["unresolved"]
    assert checks_in(rep) == checks_in(c) and rep["all_checks_passed"]
    # each detected region sits at an inserted handle site (the generator's ground truth)
    sites = np.array([h["centroid"] for h in conformal.colon(handles=2, faces=4000, seed=3)[1]["handles"]])
    for r in regions:
        assert np.linalg.norm(sites - np.array(r["centroid"]), axis=1).min() < 0.5 * np.ptp(V, axis=0).max() / 10


def test_handles_remove_bit_identical_to_cli(colon_files, tmp_path):
    d, _ = colon_files
    c = json.loads(cli("handles", d / "c.obj", "-k", 20, "--remove", "-o", tmp_path / "clean.obj", "--json").stdout)
    Vc, Fc, uvc = read_obj(tmp_path / "clean.obj")
    V, F, _ = read_obj(d / "c.obj")
    res, rep = conformal.handles(V, F, k=20, remove=True)
    assert same_bits(res["V"], Vc) and np.array_equal(res["F"], Fc) and same_bits(res["uv"], uvc)
    assert rep["genus_after"] == c["genus_after"] == 0 and rep["module"] == c["module"]
    assert checks_in(rep) == checks_in(c)


def test_handles_errors(face):
    V, F = face
    with pytest.raises(conformal.InputError, match="unknown metric"):
        conformal.handles(V, F, metric="geodesic")
    # one boundary loop: not a tube; a typed library error, not a crash
    with pytest.raises(conformal.Error):
        conformal.handles(V, F, metric="euclidean")


# ---------------------------------------------------------------- pants


def test_pants_bit_identical_to_cli(tmp_path):
    p = mesh_path("eight.off")
    cli("pants", p, "--report", tmp_path / "r.json", "-o", tmp_path / "refined.obj")
    c = json.loads((tmp_path / "r.json").read_text())
    V, F = conformal.read(p)
    res, rep = conformal.pants(V, F)
    assert rep["genus"] == 2 and len(rep["pants"]) == 2 and len(rep["cutting_curves"]) == 3
    for key in ("pants", "cutting_curves", "hexagons", "refined_vertices", "refined_faces", "checks", "measurements"):
        assert rep[key] == c[key], key
    assert checks_in(rep) == checks_in(c) and rep["all_checks_passed"]
    Vr, Fr, _ = read_obj(tmp_path / "refined.obj")
    # the OBJ groups faces by pants: compare as sets of (triangle, pants)
    assert same_bits(res["V"], Vr)
    groups = sorted(zip(map(tuple, res["F"].tolist()), res["face_pants"].tolist()), key=lambda x: x[1])
    assert [g[0] for g in groups] == list(map(tuple, Fr.tolist()))
    assert len(res["curves"]) == 3 and all(cv.shape[1] == 3 for cv in res["curves"])


def test_pants_wrong_topology_raises(face):
    V, F = face
    with pytest.raises(conformal.Error):
        conformal.pants(V, F)


# ---------------------------------------------------------------- locate


def test_locate_bit_identical_to_cli(tmp_path):
    V, F = grid_disk(12, bump=0.0)
    mesh = tmp_path / "disk.obj"
    conformal.write(mesh, V, F)
    src = 6 * 13 + 4
    omega, hm = conformal.harmonic_measure(V, F, src)
    hits = {int(v): int(round(997 * w)) for v, w in zip(hm["boundary"], omega) if round(997 * w) > 0}
    (tmp_path / "hits.tsv").write_text("".join(f"{v}\t{c}\n" for v, c in hits.items()))
    for method in ("mle", "integrate"):
        c = json.loads(cli("locate", mesh, "--hits", tmp_path / "hits.tsv", "--method", method, "--json").stdout)
        s, rep = conformal.locate(V, F, hits, method=method)
        assert same_bits(s, c["sources"]), method
        for key in ("n_messages", "log_likelihood", "crb_rms", "method", "weights"):
            assert rep[key] == c[key], (method, key)
        assert checks_in(rep) == checks_in(c)
        assert np.linalg.norm(s[0, :2] - V[src, :2]) < 0.15


# ---------------------------------------------------------------- register


def test_register_topology_mismatch_raises(face):
    V, F = face
    Vs, Fs = conformal.read(mesh_path("sphere.off"))
    with pytest.raises(conformal.RegistrationError, match="topology"):
        conformal.register(V, F, Vs, Fs, method="euclidean")
    with pytest.raises(conformal.RegistrationError, match="topology"):
        conformal.register(Vs, Fs, V, F)


def test_register_bad_landmarks_raise(face):
    V, F = face
    a, b = int(F[0, 0]), int(F[0, 1])  # an edge
    far = int(np.argmax(np.linalg.norm(V - V[a], axis=1)))  # not adjacent to a
    with pytest.raises(conformal.RegistrationError, match="line 1"):
        conformal.register(V, F, V, F, landmarks_src=[[a, 99999]], landmarks_tgt=[[a, b]])
    with pytest.raises(conformal.RegistrationError):
        conformal.register(V, F, V, F, landmarks_src=[[a, far]], landmarks_tgt=[[a, b]])
    with pytest.raises(conformal.RegistrationError):  # unpaired: 1 vs 0 landmarks
        conformal.register(V, F, V, F, landmarks_src=[[a, b]], landmarks_tgt=[])
    with pytest.raises(conformal.RegistrationError):  # a bad landmark file text
        conformal.register(V, F, V, F, landmarks_src="slat 1 2\n", landmarks_tgt="slit 1 2\n")
    with pytest.raises(conformal.InputError, match="unknown method"):
        conformal.register(V, F, V, F, method="affine")
    with pytest.raises(conformal.InputError):
        conformal.register(V, F, V, F, landmarks_src=[{"vertices": [a, b], "kind": "curve"}])


def test_register_landmark_forms_reach_the_library(face, tmp_path):
    # the same landmarks as a list, dicts, text and a file give the same outcome (here the
    # placeholder methods' Unsupported; the real methods land this round)
    V, F = face
    a, b = int(F[0, 0]), int(F[0, 1])
    (tmp_path / "l.txt").write_text(f"name=m slit {a} {b}\n")
    forms = [[[a, b]], [{"vertices": np.array([a, b]), "name": "m"}], f"name=m slit {a} {b}\n", tmp_path / "l.txt"]
    outcomes = set()
    for form in forms:
        try:
            m, rep = conformal.register(V, F, V, F, landmarks_src=form, landmarks_tgt=form, method="euclidean", lenient=True)
            outcomes.add(("ok", m["target_face"].shape == (len(V),)))
        except conformal.RegistrationError as e:
            outcomes.add(("error", type(e).__name__))
    assert len(outcomes) == 1, outcomes


def test_no_capability_is_pending():
    assert list(conformal._native.PENDING) == []
    for name in ("spectrum", "hdd", "handles", "colon", "pants", "register", "locate", "harmonic_measure"):
        assert not getattr(getattr(conformal, name), "_pending", False), name


@pytest.mark.parametrize("name", ["spectrum", "hdd", "pants"])
def test_gil_released(name):
    import threading
    import time

    # Inputs large enough that the call lasts well past the 0.02 s guard below on a fast machine
    # (kitten 10k vertices ~0.2 s, eight.nf7k ~0.12 s on the CI machine): face.off and eight.off
    # took 0.017-0.05 s, and a CI run failed the guard without anything being wrong with the GIL.
    if name == "pants":
        V, F = conformal.read(mesh_path("eight.nf7k.off"))
        call = lambda: conformal.pants(V, F)
    else:
        V, F = conformal.read(mesh_path("kitten.nf20k.off"))
        call = (lambda: conformal.spectrum(V, F, k=40)) if name == "spectrum" else (lambda: conformal.hdd(V, F, k=40))
    ticks, stop = [], threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=ticker)
    t.start()
    t0 = time.perf_counter()
    call()
    t1 = time.perf_counter()
    stop.set()
    t.join()
    inside = [x for x in ticks if t0 < x < t1]
    # a held GIL would freeze the ticker for the whole call
    assert t1 - t0 > 0.02, t1 - t0
    assert len(inside) >= max(3, 0.1 * (t1 - t0) / 0.0011), (len(inside), t1 - t0)


@pytest.mark.parametrize("call, cls, match", [
    (lambda V, F: conformal.hdd(V, F, t=float("nan")), conformal.DiffusionError, "diffusion time"),
    (lambda V, F: conformal.hdd(V, F, t=-1.0), conformal.DiffusionError, "diffusion time"),
    (lambda V, F: conformal.hdd(V, F, mass="x"), conformal.InputError, "unknown mass"),
    (lambda V, F: conformal.spectrum(V, F, k=3, tol=float("nan")), conformal.DiffusionError, "tol"),
    (lambda V, F: conformal.spectrum(V, F, k=3, seed=-1), conformal.InputError, "seed"),
    (lambda V, F: conformal.colon(faces=10), conformal.DiffusionError, "too short"),
    (lambda V, F: conformal.colon(handles=-1), conformal.InputError, "handles"),
    (lambda V, F: conformal.pants(V, F), conformal.RegistrationError, r"hyperbolic surfaces \(chi = 2 - 2g - b < 0\) only"),
    (lambda V, F: conformal.handles(V, F, k=0), conformal.InputError, "k"),
    (lambda V, F: conformal.register(V, F, V, F, tolerance=0), conformal.InputError, "tolerance"),
    (lambda V, F: conformal.spectrum(V, F[:, :2], k=3), conformal.InputError, "shape"),
    (lambda V, F: conformal.hdd(np.where(np.arange(len(V))[:, None] == 5, np.nan, V), F), conformal.InputError, "V\\[5\\]"),
    (lambda V, F: conformal.pants(V, np.where(F == 7, len(V) + 3, F)), conformal.InputError, "refers to vertex"),
])
def test_bad_parameters_raise_typed_errors(face, call, cls, match):
    V, F = face
    with pytest.raises(cls, match=match):
        call(V, F)


def _read_map_tsv(path):
    rows = [l.rstrip("\n").split("\t") for l in open(path)][1:]
    face = np.array([int(r[1]) for r in rows], dtype=np.int64)
    bary = np.array([[float(x) for x in r[2:5]] for r in rows], dtype=np.float64)
    return face, bary


@pytest.mark.parametrize("method", ["hyperbolic", "euclidean"])
def test_register_bit_identical_to_cli(tmp_path, method):
    # hyperbolic: eight.off onto a rotated, scaled, moved copy of itself (genus 2, the isometry);
    # euclidean: face.off onto a sheared copy (a disk, no landmarks)
    name = "eight.off" if method == "hyperbolic" else "face.off"
    V, F = conformal.read(mesh_path(name))
    c, s = np.cos(0.6), np.sin(0.6)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    Vt = 1.7 * V @ R.T + np.array([0.5, -1.0, 2.0])
    if method == "euclidean":
        Vt[:, 0] += 0.2 * Vt[:, 1]
    tgt = tmp_path / "target.obj"
    conformal.write(tgt, Vt, F)
    Vt, Ft = conformal.read(tgt)
    m, rep = conformal.register(V, F, Vt, Ft, method=method)
    assert rep["all_checks_passed"] and rep["flipped_faces"] == 0 and rep["bijective"]
    out = tmp_path / "map.tsv"
    subprocess.run([cli_binary(), "register", str(mesh_path(name)), str(tgt), "--method", method, "-o", str(out)],
                   check=True, capture_output=True)
    face, bary = _read_map_tsv(out)
    assert np.array_equal(face, m["target_face"])
    assert bary.tobytes() == np.ascontiguousarray(m["barycentric"]).tobytes()
    if method == "hyperbolic":
        # the same surface: every vertex's image is (nearly) itself
        img = (m["barycentric"][:, :, None] * Vt[Ft[m["target_face"]]]).sum(axis=1)
        diag = np.linalg.norm(Vt.max(axis=0) - Vt.min(axis=0))
        assert np.abs(img - Vt).max() < 0.01 * diag
