"""Measurements of the Python layer (run: `python python/bench/bench.py [--quick]`).

1. Python call overhead (wall and thread CPU time) of `conformal.flatten` on a ~100k-vertex disk against the Rust side
   of the same call (`conformal._native._flatten_rust_seconds`: validation, metric, map and
   report timed inside Rust, no NumPy conversion, no dict), interleaved in the same process.
2. `conformal.batch` over 8 disks: LocalCluster of 2 worker processes x 1 thread against the
   same per-mesh function run serially in this process; one compute thread everywhere
   (RAYON_NUM_THREADS=1, set before the library starts its pool; faer factorizations are
   sequential). Outputs compared byte for byte.

Prints one JSON object with the figures. `--quick`: small sizes (a smoke run);
`--overhead-only`: part 1 alone; `--batch-n=N`: the batch meshes are (N+1)^2-vertex disks (default 250: 63k vertices each).
"""
import os

os.environ.setdefault("RAYON_NUM_THREADS", "1")

import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import conformal
from conformal import batch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from conftest import grid_disk  # noqa: E402


def cpu_share(seconds=1.0):
    """Fraction of a core a busy loop gets here now (1.0 on an idle machine)."""
    t, c = time.perf_counter(), time.thread_time()
    while time.perf_counter() - t < seconds:
        pass
    return (time.thread_time() - c) / (time.perf_counter() - t)


def overhead(n, repeats):
    V, F = grid_disk(n, bump=0.3, seed=1)
    conformal.flatten(V, F)  # warm up (page faults, allocator)
    py, rs, pyc, rsc, pairs, pairs_cpu = [], [], [], [], [], []

    def python_call():
        t, c = time.perf_counter(), time.thread_time()
        out = conformal.flatten(V, F)
        w, cpu = time.perf_counter() - t, time.thread_time() - c
        del out
        return w, cpu

    def rust_call():
        return conformal._native._flatten_rust_seconds(V, F, "disk", 1)[0]

    for r in range(repeats):
        # alternate the order of the pair so that a drift of the machine's load favours neither
        if r % 2 == 0:
            (w, c), (rw, rc) = python_call(), rust_call()
        else:
            (rw, rc), (w, c) = rust_call(), python_call()
        py.append(w)
        pyc.append(c)
        rs.append(rw)
        rsc.append(rc)
        pairs.append(w / rw - 1)
        pairs_cpu.append(c / rc - 1)
    uv, rep = conformal.flatten(V, F)
    assert rep["all_checks_passed"]
    # where the Python-side time goes: the binding path timed phase by phase inside Rust,
    # plus the Python wrapper's own array checks (np.asarray / ascontiguousarray / dtype)
    phases = {}
    for _ in range(repeats):
        (_, _), ph = conformal._native._flatten_phases(V, F, "disk")
        for k, v in ph.items():
            phases.setdefault(k, []).append(v)
        t = time.perf_counter()
        conformal._vertices(V), conformal._faces(F)
        phases.setdefault("python_wrapper_checks", []).append(time.perf_counter() - t)
    # the same with Fortran-ordered arrays passed to the native function directly: the row-by-row
    # conversion (the code path every call took before the contiguous fast path)
    Vf, Ff = np.asfortranarray(V), np.asfortranarray(F)
    for _ in range(max(3, repeats // 2)):
        (_, _), ph = conformal._native._flatten_phases(Vf, Ff, "disk")
        phases.setdefault("convert_inputs_row_by_row", []).append(ph["convert_inputs"])
    phase_median = {k: statistics.median(v) for k, v in phases.items()}
    compute = phase_median["compute"]
    return {
        "vertices": len(V),
        "faces": len(F),
        "repeats": repeats,
        "python_seconds_median": statistics.median(py),
        "rust_seconds_median": statistics.median(rs),
        "python_seconds_min": min(py),
        "rust_seconds_min": min(rs),
        "overhead_median": statistics.median(py) / statistics.median(rs) - 1,
        "overhead_min": min(py) / min(rs) - 1,
        # the median over the alternating pairs of (python / rust - 1)
        "overhead_pair_median": statistics.median(pairs),
        "overhead_pairs": pairs,
        # CPU time of the calling thread (where the library computes): insensitive to the
        # other processes sharing the cores
        "python_cpu_seconds_median": statistics.median(pyc),
        "rust_cpu_seconds_median": statistics.median(rsc),
        "overhead_cpu_median": statistics.median(pyc) / statistics.median(rsc) - 1,
        "overhead_cpu_min": min(pyc) / min(rsc) - 1,
        "overhead_cpu_pair_median": statistics.median(pairs_cpu),
        "phase_seconds_median": phase_median,
        # the binding's own work (everything but the library call) relative to the library call
        "binding_work_over_compute": sum(v for k, v in phase_median.items() if k not in ("compute", "convert_inputs_row_by_row")) / compute,
        "binding_work_over_compute_row_by_row": (sum(v for k, v in phase_median.items() if k not in ("compute", "convert_inputs")) ) / compute,
        "python_cpu_seconds": pyc,
        "rust_cpu_seconds": rsc,
        "python_seconds": py,
        "rust_seconds": rs,
    }


def cohort_bench(n, count):
    tmp = Path(tempfile.mkdtemp(prefix="conformal-bench-"))
    try:
        src = tmp / "in"
        src.mkdir()
        for k in range(count):
            V, F = grid_disk(n, bump=0.2 + 0.02 * k, seed=k)
            conformal.write(src / f"disk{k}.obj", V, F)
        t = time.perf_counter()
        rows_s = batch.run(src, tmp / "serial", scheduler="serial")
        serial = time.perf_counter() - t
        t = time.perf_counter()
        rows_d = batch.run(src, tmp / "dask", n_workers=2, threads_per_worker=1)
        dask_total = time.perf_counter() - t
        cpu_serial = sum(r["cpu_seconds"] for r in rows_s)
        # the same with the cluster already running (start-up excluded)
        from dask.distributed import Client, LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, Client(cl) as c:
            c.run(lambda: __import__("conformal"))
            t = time.perf_counter()
            batch.run(src, tmp / "dask2", scheduler=c)
            dask_warm = time.perf_counter() - t
        same = all((tmp / "serial" / f"disk{k}.obj").read_bytes() == (tmp / d / f"disk{k}.obj").read_bytes()
                   for k in range(count) for d in ("dask", "dask2"))
        return {
            "meshes": count,
            "vertices_each": (n + 1) ** 2,
            "serial_seconds": serial,
            "dask_seconds_with_cluster_start": dask_total,
            "dask_seconds_running_cluster": dask_warm,
            "ratio_with_cluster_start": dask_total / serial,
            "ratio_running_cluster": dask_warm / serial,
            "identical_outputs": same,
            "all_ok": all(r["status"] == "ok" for r in rows_s + rows_d),
            "per_mesh_seconds_serial": [r["seconds"] for r in rows_s],
            "per_mesh_cpu_seconds_serial": [r["cpu_seconds"] for r in rows_s],
            "per_mesh_seconds_dask": [r["seconds"] for r in rows_d],
            "per_mesh_cpu_seconds_dask": [r["cpu_seconds"] for r in rows_d],
            # CPU this process actually got during the serial loop (1.0 = a whole core)
            "serial_cpu_share": cpu_serial / serial,
        }
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main():
    quick = "--quick" in sys.argv
    batch_n = int(next((a.split("=")[1] for a in sys.argv if a.startswith("--batch-n=")), "250"))
    out = {
        "cpu_count": os.cpu_count(),
        "loadavg_before": os.getloadavg(),
        "RAYON_NUM_THREADS": os.environ.get("RAYON_NUM_THREADS"),
        "cpu_share_busy_loop": cpu_share(),
        "overhead": overhead(100 if quick else 316, 3 if quick else 11),
    }
    if "--overhead-only" not in sys.argv:
        out["batch"] = cohort_bench(60 if quick else batch_n, 8)
    out["loadavg_after"] = os.getloadavg()
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
