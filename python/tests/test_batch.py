"""conformal.batch on a LocalCluster of 2 workers: identical outputs to the serial loop,
summary table, failures recorded, resume."""
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import conformal
from conformal import batch
from conftest import grid_disk, mesh_path

pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def cohort(tmp_path_factory):
    d = tmp_path_factory.mktemp("cohort")
    for k in range(8):
        V, F = grid_disk(14 + 2 * k, bump=0.1 + 0.05 * k, seed=k)
        conformal.write(d / f"disk{k}.obj", V, F)
    shutil.copy(mesh_path("face.off"), d / "face.off")
    shutil.copy(mesh_path("torus.off"), d / "torus.off")  # not a disk: an error row
    return d


def outputs(out):
    return {p.name: p.read_bytes() for p in sorted(Path(out).glob("*.obj"))}


def test_dask_batch_matches_serial_and_resumes(cohort, tmp_path):
    serial = tmp_path / "serial"
    dask_out = tmp_path / "dask"
    rows_s = batch.run(cohort, serial, scheduler="serial")
    rows_d = batch.run(cohort, dask_out, n_workers=2, threads_per_worker=1)
    assert len(rows_d) == 10
    # identical outputs, byte for byte
    os_, od = outputs(serial), outputs(dask_out)
    assert len(od) == 9 and os_.keys() == od.keys()
    for k in od:
        assert od[k] == os_[k], k
    # the summary table
    by = {Path(r["mesh"]).name: r for r in rows_d}
    assert by["torus.off"]["status"] == "error" and "Error" in by["torus.off"]["error"]
    assert all(by[f"disk{k}.obj"]["status"] == "ok" for k in range(8))
    assert by["face.off"]["all_checks_passed"] is True
    assert all(r["seconds"] > 0 and r["cpu_seconds"] > 0 for r in rows_d)
    csv = (dask_out / "summary.csv").read_text().splitlines()
    assert csv[0].startswith("mesh,status,all_checks_passed") and len(csv) == 11
    assert json.loads((dask_out / "summary.json").read_text()) == json.loads(json.dumps(rows_d))
    rep = json.loads((dask_out / "disk3.json").read_text())
    assert rep["all_checks_passed"] and rep["batch"]["complete"]
    # the UV in the output is the map of a direct call
    V, F = conformal.read(cohort / "disk3.obj")
    uv, _ = conformal.flatten(V, F, lenient=True)
    vt = np.array([list(map(float, l.split()[1:3])) for l in open(dask_out / "disk3.obj") if l.startswith("vt ")])
    assert vt.tobytes() == uv.tobytes()

    # resume: delete one report and corrupt another; only those two are recomputed
    (dask_out / "disk1.json").unlink()
    (dask_out / "disk2.json").write_text("{ truncated")
    before = (dask_out / "disk5.obj").stat().st_mtime_ns
    rows_r = batch.run(cohort, dask_out, scheduler="serial")
    by = {Path(r["mesh"]).name: r for r in rows_r}
    assert not by["disk1.obj"]["resumed"] and not by["disk2.obj"]["resumed"]
    assert by["disk5.obj"]["resumed"] and by["torus.off"]["resumed"]
    assert (dask_out / "disk5.obj").stat().st_mtime_ns == before
    assert outputs(dask_out) == os_
    # retry_errors recomputes the failed mesh only
    rows_e = batch.run(cohort, dask_out, scheduler="serial", retry_errors=True)
    assert {Path(r["mesh"]).name for r in rows_e if not r["resumed"]} == {"torus.off"}


def test_checks_failed_rows_and_uniformize(tmp_path):
    d = tmp_path / "in"
    d.mkdir()
    shutil.copy(mesh_path("bunny.obj"), d / "bunny.obj")
    shutil.copy(mesh_path("torus.off"), d / "torus.off")
    rows = batch.run(d, tmp_path / "flat", scheduler="serial", options={"method": "disk", "allow_flips": True})
    by = {Path(r["mesh"]).name: r for r in rows}
    assert by["bunny.obj"]["status"] == "checks_failed" and "flips" in by["bunny.obj"]["failed_checks"]
    assert Path(by["bunny.obj"]["output"]).is_file()  # written for inspection
    rows = batch.run([d / "torus.off"], tmp_path / "uni", task="uniformize", scheduler="serial")
    assert rows[0]["status"] == "ok"
    rows = batch.run([d / "torus.off"], tmp_path / "reg", task="register", template=str(d / "torus.off"), scheduler="serial")
    # the registration methods are placeholders this round: a typed error row, not a crash
    assert rows[0]["status"] in ("ok", "checks_failed") or "RegistrationError" in rows[0]["error"]
