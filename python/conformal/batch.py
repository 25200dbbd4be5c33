"""Cohort runs on Dask: map flatten / uniformize / register over many meshes.

    from conformal import batch
    rows = batch.run("meshes/", "out/", task="flatten", options={"method": "disk"})
    # out/<name>.obj (the map), out/<name>.json (its report), out/summary.csv, out/summary.json

* ``meshes``: a folder (every ``.obj``, ``.off``, ``.ply`` in it, sorted by name) or a list of
  paths. Output names are the file stems, which must therefore be distinct.
* ``scheduler``: ``None`` starts a ``dask.distributed.LocalCluster`` of ``n_workers`` processes
  with ``threads_per_worker`` threads each (default 2 x 1); a string is the address of a
  running scheduler (``"tcp://host:8786"``); a ``distributed.Client`` is used as it is;
  ``"serial"`` runs the same per-mesh function in this process, one mesh after the other
  (the baseline the outputs are compared with).
* ``task``: ``"flatten"`` (``conformal.flatten(V, F, **options)``), ``"uniformize"``,
  ``"register"`` (``conformal.register(V, F, TV, TF, **options)`` against ``template``; the
  output is the source mesh with its vertices moved to their images on the template), or any picklable callable
  ``task(V, F, **options) -> (V_out, F_out, uv_or_None, report_dict)``.
* Each mesh runs leniently: a failed check does not stop the cohort. Its outputs are written
  for inspection and the summary says ``checks_failed`` and which checks; an error (unreadable
  or invalid mesh, wrong topology, ...) is ``error`` with its exception class and message.
* Resume: a mesh whose report ``<name>.json`` exists, parses, records ``batch.complete`` and
  whose output exists is skipped (its row comes from the report). The report is written last
  and atomically (temporary file + rename), so an interrupted mesh is recomputed.
  ``retry_errors=True`` recomputes meshes whose recorded status is ``error``.
* The summary table (``summary.csv`` and ``summary.json`` in ``out``): ``mesh``, ``status``
  (``ok``, ``checks_failed``, ``error``), ``all_checks_passed``, ``failed_checks``,
  ``seconds`` (the per-mesh wall time, read + map + write), ``cpu_seconds`` (CPU time of the
  thread that ran it: the library computes on the calling thread), ``error``, ``output``,
  ``report``, ``resumed``.

Compute threads: the library uses rayon; set ``RAYON_NUM_THREADS`` (``compute_threads``
does it for the LocalCluster's workers, which inherit it) so that ``n_workers`` processes do
not oversubscribe the cores.
"""
import csv
import json
import os
import time
from pathlib import Path

MESH_SUFFIXES = (".obj", ".off", ".ply")
SUMMARY_FIELDS = ["mesh", "status", "all_checks_passed", "failed_checks", "seconds", "cpu_seconds", "error", "output", "report", "resumed"]


def list_meshes(meshes):
    """The mesh paths of a folder (sorted) or of a list."""
    if isinstance(meshes, (str, os.PathLike)) and Path(meshes).is_dir():
        return sorted(str(p) for p in Path(meshes).iterdir() if p.suffix.lower() in MESH_SUFFIXES)
    if isinstance(meshes, (str, os.PathLike)):
        return [str(meshes)]
    return [str(p) for p in meshes]


def _failed_checks(report):
    out = []

    def walk(x):
        if isinstance(x, dict):
            if {"name", "value", "tolerance"} <= x.keys() and x.get("pass") is False:
                out.append(x["name"])
            for v in x.values():
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)

    walk(report)
    return out


def _jsonable(x):
    """Drop NumPy arrays from a report (they go to the mesh output)."""
    import numpy as np

    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items() if not isinstance(v, np.ndarray)}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


def _flatten_task(V, F, **options):
    import conformal

    uv, report = conformal.flatten(V, F, lenient=True, **options)
    sliced = report.get("sliced")
    if sliced is not None:
        return sliced["V"], sliced["F"], uv, report
    if uv.shape[1] == 3:  # sphere: the points are the output positions
        return uv, F, None, report
    return V, F, uv, report


def _uniformize_task(V, F, **options):
    import conformal

    res, report = conformal.uniformize(V, F, lenient=True, **options)
    if "sphere" in res:
        return res["sphere"], F, res["plane"], report
    return res["V"], res["F"], res["uv"], report


def _register_task(V, F, template=None, **options):
    import conformal

    if template is None:
        raise ValueError("task 'register' needs template=PATH")
    TV, TF = conformal.read(template)
    out, report = conformal.register(V, F, TV, TF, lenient=True, **options)
    # the output: the source mesh with each vertex at its image on the template (barycentric
    # interpolation of the template face's corners)
    corners = TV[TF[out["target_face"]]]  # (n, 3 corners, 3 coordinates)
    image = (out["barycentric"][:, :, None] * corners).sum(axis=1)
    return image, F, None, report


TASKS = {"flatten": _flatten_task, "uniformize": _uniformize_task, "register": _register_task}


def _atomic_write_text(path, text):
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def process_one(path, out_dir, task="flatten", options=None, template=None):
    """Run ``task`` on one mesh file, write ``<stem>.obj`` and ``<stem>.json`` into
    ``out_dir``; return the summary row. Never raises for a per-mesh failure."""
    import conformal

    options = dict(options or {})
    if template is not None:
        options["template"] = template
    fn = TASKS[task] if isinstance(task, str) else task
    stem = Path(path).stem
    out_path = str(Path(out_dir) / f"{stem}.obj")
    rep_path = str(Path(out_dir) / f"{stem}.json")
    row = {"mesh": str(path), "output": out_path, "report": rep_path, "resumed": False, "error": "", "failed_checks": ""}
    t0, c0 = time.perf_counter(), time.thread_time()
    try:
        V, F = conformal.read(path)
        Vo, Fo, uv, report = fn(V, F, **options)
        tmp = str(Path(out_dir) / f".{stem}.tmp-{os.getpid()}.obj")
        conformal.write(tmp, Vo, Fo, uv)
        os.replace(tmp, out_path)
        report = _jsonable(report)
        failed = _failed_checks(report)
        row.update(status="ok" if not failed else "checks_failed", all_checks_passed=not failed, failed_checks=";".join(failed))
    except Exception as e:  # recorded per mesh, the cohort goes on
        report = {}
        row.update(status="error", all_checks_passed=False, error=f"{type(e).__name__}: {e}", output="")
    row["seconds"] = time.perf_counter() - t0
    row["cpu_seconds"] = time.thread_time() - c0
    report["batch"] = {k: row[k] for k in SUMMARY_FIELDS if k not in ("resumed",)}
    report["batch"]["task"] = task if isinstance(task, str) else getattr(task, "__name__", "callable")
    report["batch"]["complete"] = True
    _atomic_write_text(rep_path, json.dumps(report, indent=1, allow_nan=True) + "\n")
    return row


def _resumable(path, out_dir, retry_errors):
    stem = Path(path).stem
    rep_path = Path(out_dir) / f"{stem}.json"
    try:
        rep = json.loads(rep_path.read_text())
        b = rep["batch"]
        if not b.get("complete") or b.get("mesh") != str(path):
            return None
        if b["status"] == "error":
            return None if retry_errors else dict(b, resumed=True)
        if not (Path(out_dir) / f"{stem}.obj").is_file():
            return None
        return dict(b, resumed=True)
    except (OSError, ValueError, KeyError, TypeError):
        return None


def write_summary(rows, out_dir):
    """``summary.csv`` and ``summary.json`` in ``out_dir``."""
    rows = sorted(rows, key=lambda r: r["mesh"])
    _atomic_write_text(str(Path(out_dir) / "summary.json"), json.dumps(rows, indent=1) + "\n")
    tmp = str(Path(out_dir) / f".summary.csv.tmp-{os.getpid()}")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=SUMMARY_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    os.replace(tmp, str(Path(out_dir) / "summary.csv"))
    return rows


def run(meshes, out_dir, task="flatten", options=None, scheduler=None, n_workers=2, threads_per_worker=1,
        compute_threads=1, template=None, resume=True, retry_errors=False):
    """Map ``task`` over ``meshes`` (see the module doc) and return the summary rows (sorted
    by mesh path), also written to ``out_dir/summary.{csv,json}``."""
    paths = list_meshes(meshes)
    stems = [Path(p).stem for p in paths]
    if len(set(stems)) != len(stems):
        dup = sorted({s for s in stems if stems.count(s) > 1})
        raise ValueError(f"meshes with the same file stem would overwrite each other's outputs: {dup}")
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    done, todo = [], []
    for p in paths:
        r = _resumable(p, out_dir, retry_errors) if resume else None
        (done if r is not None else todo).append(r if r is not None else p)
    if compute_threads is not None:
        os.environ.setdefault("RAYON_NUM_THREADS", str(compute_threads))
    rows = list(done)
    if todo and scheduler == "serial":
        rows += [process_one(p, str(out_dir), task, options, template) for p in todo]
    elif todo:
        rows += _run_dask(todo, str(out_dir), task, options, template, scheduler, n_workers, threads_per_worker)
    return write_summary(rows, out_dir)


def _run_dask(todo, out_dir, task, options, template, scheduler, n_workers, threads_per_worker):
    from dask.distributed import Client, LocalCluster, as_completed

    own_cluster = own_client = None
    if scheduler is None:
        import dask

        # the workers' environment: one compute thread each (inherited RAYON_NUM_THREADS), and
        # no MALLOC_TRIM_THRESHOLD_=65536 (distributed's default), which costs the library's
        # large per-mesh allocations ~10 % CPU
        env = dict(dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {})
        env.pop("MALLOC_TRIM_THRESHOLD_", None)
        if os.environ.get("RAYON_NUM_THREADS"):
            env["RAYON_NUM_THREADS"] = os.environ["RAYON_NUM_THREADS"]
        with dask.config.set({"distributed.nanny.pre-spawn-environ": env}):
            own_cluster = LocalCluster(n_workers=n_workers, threads_per_worker=threads_per_worker, processes=True,
                                       dashboard_address=None)
        client = own_client = Client(own_cluster)
    elif isinstance(scheduler, str):
        client = own_client = Client(scheduler)
    else:
        client = scheduler
    try:
        futures = client.map(process_one, todo, out_dir=out_dir, task=task, options=options, template=template, pure=False)
        return [f.result() for f in as_completed(futures)]
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
