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
    "locate", "harmonic_measure", "render", "area_distortion", "Error", "CheckFailed", "InputError", "IoError",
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
del _name
