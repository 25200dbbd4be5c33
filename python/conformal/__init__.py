"""conformal: computational conformal geometry with certified predicates and invariant checks.

NumPy in, NumPy and report dicts out::

    import conformal
    V, F = conformal.read("face.off")           # V (n, 3) float64, F (m, 3) int64
    uv, report = conformal.flatten(V, F, method="disk")
    report["all_checks_passed"]                  # True, or CheckFailed was raised
    conformal.info(V, F)["genus"]

Arrays: ``V`` any real (n, 3) array (converted to contiguous float64), ``F`` any integer
(m, 3) array (converted to int64; float, bool or complex arrays are refused). NaN/inf
coordinates, wrong shapes and out-of-range indices raise :class:`InputError` naming the
element. Every computation releases the GIL.

Every algorithm returns its result and its report (the same fields as the CLI's JSON report:
``checks``, ``measurements``, ``notes``, ``timings``, ``all_checks_passed``, ``lenient``); a
failed check raises :class:`CheckFailed` (``.report``, ``.result``) unless ``lenient=True``.
"""
import numpy as _np

from . import _native
from ._errors import (
    CheckFailed,
    Error,
    HyperbolicError,
    InputError,
    IoError,
    LinalgError,
    MapError,
    MeshError,
    MetricError,
    RicciError,
    TopologyError,
    UniformizeError,
    VerifyError,
    WalksError,
    RegistrationError,
    DiffusionError,
)

__version__ = _native.__version__

__all__ = [
    "read", "write", "info", "validate", "repair", "flatten", "uniformize", "verify",
    "locate", "harmonic_measure", "render", "area_distortion", "spectrum", "hdd", "handles",
    "colon", "pants", "register", "Error", "CheckFailed", "InputError", "IoError",
    "MeshError", "TopologyError", "MetricError", "LinalgError", "MapError", "RicciError",
    "UniformizeError", "HyperbolicError", "WalksError", "VerifyError", "RegistrationError", "DiffusionError",
]


def _vertices(V, name="V", cols=(3,)):
    a = _np.asarray(V)
    if a.dtype.kind not in "fiu" :
        raise InputError(f"{name} must be a real array (float or integer), got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] not in cols:
        want = " or ".join(f"(n, {c})" for c in cols)
        raise InputError(f"{name} must have shape {want}, got {a.shape}")
    return _np.ascontiguousarray(a, dtype=_np.float64)


def _faces(F):
    a = _np.asarray(F)
    if a.dtype.kind not in "iu":
        raise InputError(f"F must be an integer array (int32/int64, as libigl and trimesh give), got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"F must have shape (m, 3) (triangles), got {a.shape}")
    if a.dtype == _np.uint64 and a.size and a.max() > _np.iinfo(_np.int64).max:
        raise InputError(f"F has an index {a.max()} beyond int64")
    return _np.ascontiguousarray(a, dtype=_np.int64)


def _index(x, name):
    """A non-negative integer id (vertex, boundary loop), else InputError."""
    try:
        i = _np.asarray(x)
        if i.ndim != 0 or i.dtype.kind not in "iu" and not (i.dtype.kind == "f" and float(i) == int(i)):
            raise TypeError
        i = int(i)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name}: {x!r} is not an integer id") from None
    if i < 0 or i >= 2**32:
        raise InputError(f"{name}: {i} is not a valid id (ids are 0-based and fit in 32 bits)")
    return i


def read(path):
    """Read a mesh file (.obj, .off, .ply) -> ``(V (n, 3) float64, F (m, 3) int64)``."""
    return _native.read(str(path))


def write(path, V, F, uv=None):
    """Write a mesh file; OBJ/PLY store ``uv`` (n, 2) when given."""
    return _native.write(str(path), _vertices(V), _faces(F), None if uv is None else _vertices(uv, "uv", (2,)))


def info(V, F):
    """Counts, topology and problems: the fields of ``conformal info --json`` (``genus`` is
    None unless the mesh is a connected orientable manifold)."""
    return _native.info(_vertices(V), _faces(F))


def validate(V, F):
    """Every validation problem as ``{kind, element, detail}``; an empty list means valid."""
    return _native.validate(_vertices(V), _faces(F))


def repair(V, F, weld=False, split_pinches=False, keep_largest=False):
    """The explicit repairs of ``conformal info --repair`` -> ``(V2, F2, report)``."""
    return _native.repair(_vertices(V), _faces(F), weld, split_pinches, keep_largest)


def flatten(V, F, method="disk", weights="cotangent", allow_flips=False, max_abs_mu=0.9,
            corners=None, outer=None, repair=False, lenient=False):
    """Conformal map onto a disk, rectangle, annulus, slit domain, flat torus or sphere, as
    ``conformal flatten --method METHOD`` (bit-identical) -> ``(uv, report)``.

    ``uv``: (n, 2) planar coordinates; (n, 3) unit-sphere points for ``method="sphere"``;
    for the sliced layouts (``torus``, ``rect`` on a cylinder) per vertex of
    ``report["sliced"]["V"]``. Raises :class:`CheckFailed` when a check fails (unless
    ``lenient``)."""
    if corners is not None:
        corners = [_index(c, "corners") for c in corners]
        if len(corners) != 4:
            raise InputError(f"corners needs 4 boundary vertex ids, got {len(corners)}")
    if outer is not None:
        outer = _index(outer, "outer")
    return _native.flatten(_vertices(V), _faces(F), str(method), str(weights), bool(allow_flips),
                           float(max_abs_mu), corners, outer, bool(repair), bool(lenient))


def uniformize(V, F, model="inversive", tolerance=1e-11, lenient=False):
    """Discrete Ricci flow uniformization (``conformal uniformize``) -> ``(result, report)``."""
    return _native.uniformize(_vertices(V), _faces(F), str(model), float(tolerance), bool(lenient))


def verify(V, F, uv, lenient=False):
    """The independent checks of ``conformal verify`` on any program's map ``uv`` ((n, 2)
    planar or (n, 3) on the unit sphere) -> report. Raises :class:`CheckFailed` when a check
    fails (folded faces, boundary self-intersections, ...) unless ``lenient``."""
    return _native.verify(_vertices(V), _faces(F), _vertices(uv, "uv", (2, 3)), bool(lenient))


def locate(V, F, hits, method="mle", sources=1, weights="uniform", lenient=False):
    """Locate random-walk source(s) from first boundary hits ``{vertex: count}``
    (``conformal locate``) -> ``(sources (k, 3), report)``."""
    pairs = hits.items() if isinstance(hits, dict) else hits
    merged = {}
    for v, c in pairs:
        v, c = _index(v, "hits vertex"), int(c)
        if c < 0:
            raise InputError(f"hits: count {c} of vertex {v} is negative")
        merged[v] = merged.get(v, 0) + c
    hits = merged
    return _native.locate(_vertices(V), _faces(F), hits, str(method), int(sources), str(weights), bool(lenient))


def harmonic_measure(V, F, vertex, weights="uniform", lenient=False):
    """Exit distribution on the boundary of a walk from interior ``vertex`` ->
    ``(omega, report)`` (``report["boundary"]`` lists the boundary vertices)."""
    return _native.harmonic_measure(_vertices(V), _faces(F), _index(vertex, "vertex"), str(weights), bool(lenient))


def render(path, F, uv, values=None, size=800, edges=None):
    """Write a PNG of the planar layout ``uv`` (n, 2) of faces ``F`` with the library's
    renderer; faces coloured by ``values`` (one per face) or uniformly."""
    v = None if values is None else [float(x) for x in _np.asarray(values, dtype=float).ravel()]
    return _native.render(str(path), _faces(F), _vertices(uv, "uv", (2,)), v, int(size), edges)


def area_distortion(V, F, uv):
    """Per-face ``ln(normalised image area / normalised source area)`` of a map ``uv`` (n, 2)
    or (n, 3): 0 where the map preserves relative area (a measurement for pictures, not a
    check; the checks are in the reports)."""
    V, F, P = _vertices(V), _faces(F), _vertices(uv, "uv", (2, 3))
    if P.shape[1] == 2:
        P = _np.c_[P, _np.zeros(len(P))]

    def areas(X):
        return 0.5 * _np.linalg.norm(_np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]]), axis=1)

    a, b = areas(V), areas(P)
    with _np.errstate(divide="ignore", invalid="ignore"):
        return _np.log((b / b.sum()) / (a / a.sum()))


def spectrum(V, F, k=50, mass="lumped", tol=1e-10, seed=None, lenient=False):
    """The ``k`` smallest Laplace-Beltrami eigenpairs ``L phi = lambda M phi`` (Def. 6.2), as
    ``conformal spectrum`` (bit-identical) -> ``((eigenvalues (k,), eigenvectors (n, k)), report)``.

    ``mass``: ``"lumped"`` (barycentric), ``"consistent"`` (P1) or ``"none"`` (M = I). Column
    ``j`` of ``eigenvectors`` belongs to ``eigenvalues[j]`` (ascending, M-orthonormal, signs
    arbitrary). The report has the CLI's ``--json`` fields (``residuals``, ``iterations``,
    ``timings``, ``report`` with the checks)."""
    seed = None if seed is None else _count(seed, "seed", 0)
    return _native.spectrum(_vertices(V), _faces(F), _count(k, "k"), str(mass), float(tol), seed, bool(lenient))


def hdd(V, F, t=8.0, k=50, mass="none", repair=True, lenient=False):
    """The heat-diffusion metric (Eq. 6.10) of ``conformal hdd`` (bit-identical to its
    ``--metric-out``) -> ``((lengths (E,), edges (E, 2)), report)``: one length per edge
    ``edges[e] = (v0, v1)``. ``mass="none"``: the chapter's convention (``t`` in edge units);
    ``"lumped"``: mass-normalised. ``repair=False``: faces failing the triangle inequality
    fail the check instead of being repaired."""
    return _native.hdd(_vertices(V), _faces(F), float(t), _count(k, "k"), str(mass), bool(repair), bool(lenient))


def handles(V, F, metric="hdd", t=8.0, k=50, remove=False, lenient=False):
    """Handle detection (sec. 6.5.3, ``conformal handles``) on a surface with two boundary
    loops -> ``(result, report)``. ``result["regions"]``: one dict per handle with
    ``vertices`` and ``faces`` (int64 index arrays), ``centroid``, ``size``, ``genus``,
    ``curvature``, ``singular_vertices``; ``result["unresolved"]``: vertex arrays. With
    ``remove=True`` also the cleaned cylinder: ``V``, ``F`` (its sliced surface), ``uv``
    (its rectangle map, as ``handles --remove -o`` writes it) and ``filled_faces``."""
    return _native.handles(_vertices(V), _faces(F), str(metric), float(t), _count(k, "k"), bool(remove), bool(lenient))


def colon(handles=0, seed=1, faces=None, polyps=3, span=2, lenient=False):
    """A synthetic colon (``conformal colon``): a bent tube with folds, ``polyps`` polyps and
    ``handles`` tiny handles, deterministic by ``seed`` -> ``((V, F), report)``; the report
    lists the handle and polyp sites and the exact genus / boundary checks."""
    return _native.colon(_count(handles, "handles", 0), int(seed), None if faces is None else _count(faces, "faces"),
                         _count(polyps, "polyps", 0), _count(span, "span"), bool(lenient))


def pants(V, F, lenient=False):
    """Pants decomposition of a closed surface of genus >= 2 along simple closed geodesics of
    its hyperbolic metric, each pants cut into two right-angled hexagons (``conformal pants``)
    -> ``(result, report)``. ``result``: the refined mesh ``V``, ``F``, ``face_pants`` (pants
    per refined face) and ``curves`` (one (p, 3) polyline per cutting geodesic)."""
    return _native.pants(_vertices(V), _faces(F), bool(lenient))


def _landmark_text(marks, name):
    """Landmarks as landmark-file text: a path (``os.PathLike``) to a landmark file, the text
    itself (``str``), or a list whose items are a sequence of vertex ids (an open curve,
    ``slit``) or a dict ``{"vertices": [...], "kind": "slit" | "loop", "name": ...}``."""
    import os

    if marks is None:
        return ""
    if isinstance(marks, os.PathLike):
        with open(marks, encoding="utf-8") as fh:
            return fh.read()
    if isinstance(marks, str):
        return marks
    lines = []
    for i, m in enumerate(marks):
        kind, label = "slit", None
        if isinstance(m, dict):
            kind, label, m = m.get("kind", "slit"), m.get("name"), m.get("vertices", ())
        if kind not in ("slit", "loop"):
            raise InputError(f"{name}[{i}]: kind {kind!r} is neither 'slit' nor 'loop'")
        ids = [str(_index(x, f"{name}[{i}]")) for x in _np.asarray(m).ravel()]
        head = [f"name={label}"] if label is not None else []
        lines.append(" ".join(head + [kind] + ids))
    return "\n".join(lines) + ("\n" if lines else "")


def register(V_src, F_src, V_tgt, F_tgt, landmarks_src=None, landmarks_tgt=None, method="hyperbolic",
             loops_src=None, loops_tgt=None, tolerance=1e-9, max_sweeps=200, lenient=False):
    """Landmark-constrained registration of the source onto the target surface (ch. 4,
    Alg. 3; ``conformal.registration.register``) -> ``(map, report)``.

    ``method``: ``"hyperbolic"`` (harmonic map of the hyperbolic metrics) or ``"euclidean"``
    (the baseline). Landmarks (paired by name, else by order): a list whose items are a sequence
    of vertex ids (an open curve) or a dict ``{"vertices": [...], "kind": "slit" | "loop",
    "name": ...}``, landmark-file text (``str``), or a ``pathlib.Path`` to a landmark file; the
    library's parser reads them (errors name the line).
    ``map``: ``target_face`` (int64 per source vertex), ``barycentric`` (n, 3) weights of that
    face's corners, ``cross_ratio`` (n, 2) for the hyperbolic method. The report: checks,
    measurements, ``energy``, ``sweeps``, ``flipped_faces``, ``bijective``, ... Different
    topologies, bad or unpaired landmarks raise :class:`RegistrationError`."""
    return _native.register(_vertices(V_src, "V_src"), _faces(F_src), _vertices(V_tgt, "V_tgt"), _faces(F_tgt),
                            _landmark_text(landmarks_src, "landmarks_src"), _landmark_text(landmarks_tgt, "landmarks_tgt"),
                            _landmark_text(loops_src, "loops_src"), _landmark_text(loops_tgt, "loops_tgt"),
                            str(method), float(tolerance), _count(max_sweeps, "max_sweeps", 0), bool(lenient))


def _count(x, name, least=1):
    """A non-negative integer parameter (at least ``least``), else InputError."""
    try:
        i = _np.asarray(x)
        if i.ndim != 0 or i.dtype.kind not in "iu":
            raise TypeError
        i = int(i)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name}: {x!r} is not an integer") from None
    if i < least or i >= 2**63:
        raise InputError(f"{name}: {i} must be at least {least}")
    return i


def _pending(name):
    def f(*args, **kwargs):
        raise NotImplementedError(
            f"conformal.{name} is not in the library yet; it gets a binding in python/src/lib.rs "
            f"(and a wrapper here) when it lands")
    f.__name__ = name
    f._pending = True
    f.__doc__ = f"Hook for the coming `{name}` capability (raises NotImplementedError until it lands)."
    return f


# Hooks for the capabilities being built in parallel: each becomes a real function here.
for _name in _native.PENDING:
    if not hasattr(_native, _name):
        globals()[_name] = _pending(_name)
globals().pop("_name", None)
