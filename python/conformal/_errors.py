"""Exception classes of the conformal package (raised by the native module by name).

``Error`` is the base of everything the library raises; each library module's error enum
maps to one subclass carrying the library's message (which names the vertex, face or edge).
``CheckFailed`` is a failed invariant check: ``.report`` is the full report (a dict, with
``all_checks_passed == False``) and ``.result`` what the algorithm computed (for inspection).
"""


class Error(Exception):
    """Any error of the conformal library."""

    report = None
    result = None


class InputError(Error, ValueError):
    """Bad input arrays or arguments (shape, dtype, NaN/inf, index out of range, unknown name)."""


class IoError(Error, OSError):
    """A mesh file could not be read or written (conformal::mesh::io::IoError)."""


class MeshError(Error):
    """An invalid mesh for the operation (conformal::MeshError; names the element)."""


class TopologyError(Error):
    """A topological precondition failed (wrong genus, boundary count, ...)."""


class MetricError(Error):
    """Edge lengths that do not form a valid metric (triangle inequality, degenerate face)."""


class LinalgError(Error):
    """A linear solve failed."""


class MapError(Error):
    """A harmonic / holomorphic / slit / spherical map failed (conformal::maps::MapError)."""


class RicciError(Error):
    """The discrete Ricci flow failed (non-admissible target, no convergence)."""


class UniformizeError(Error):
    """Uniformization, its layout or deck group failed."""


class HyperbolicError(Error):
    """A hyperbolic-geometry operation (Moebius map, Poincare disk, mass center) failed."""


class WalksError(Error):
    """A random-walk network, harmonic measure or localization failed."""


class RegistrationError(Error):
    """A pants decomposition (geodesic cutting curves, hexagons) failed (conformal::registration)."""


class DiffusionError(Error):
    """A Laplace-Beltrami spectrum or heat-diffusion computation failed (conformal::diffusion)."""


class VerifyError(Error):
    """The inputs of ``verify`` are inconsistent (``conformal verify`` exit 1)."""


class CheckFailed(Error):
    """An invariant check failed. ``.report``: the report dict; ``.result``: the result."""

    def __init__(self, message, report=None, result=None):
        super().__init__(message)
        if report is not None:
            self.report = report
        if result is not None:
            self.result = result
