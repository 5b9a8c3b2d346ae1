"""Periodic curves between sketchwb's core and FreeCAD's Part.

* :func:`to_periodic_geometry` / :func:`to_periodic_edge` - a core
  :class:`~sketchwb_core.periodic.PeriodicCurve` (``m`` poles, uniform on
  ``[0, 1)``) as a periodic ``Part.BSplineCurve``: degree 3, the knots
  ``0, 1/m, ..., 1`` all of multiplicity 1, the same poles (OpenCASCADE's
  periodic convention is the core's: on ``[i/m, (i+1)/m)`` the poles
  ``i .. i + 3`` modulo ``m`` act).  Exact; OCC reports it ``C2`` and
  ``isPeriodic()``; its edge is closed and has no seam vertex of its own.
* :func:`from_periodic_geometry` - back: a periodic uniform cubic
  ``Part.BSplineCurve`` (any parameter range, equal or no weights) as a
  :class:`~sketchwb_core.periodic.PeriodicCurve`, exactly.
* :func:`closed_source` - the core curve of a closed edge or chain of edges,
  and how its seam looks (:func:`~sketchwb_core.periodic_smoothing.seam_info`):
  one edge on a full periodic uniform cubic exactly as a ``PeriodicCurve``;
  anything else through :func:`~.curves.convert_edges` as a clamped curve
  whose end meets its start.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

import Part

from sketchwb_core.bspline import CurveError
from sketchwb_core.periodic import PeriodicCurve
from sketchwb_core.periodic_smoothing import ClosedCurve, SeamInfo, seam_info

from . import curves as pb

__all__ = [
    "to_periodic_geometry",
    "to_periodic_edge",
    "from_periodic_geometry",
    "is_uniform_periodic_cubic",
    "closed_source",
    "UNIFORM_KNOT_REL_TOL",
]

#: Knot spans equal within this fraction of the period count as uniform.
UNIFORM_KNOT_REL_TOL = 1e-12


def to_periodic_geometry(curve: PeriodicCurve) -> "Part.BSplineCurve":
    """The periodic curve as a periodic ``Part.BSplineCurve`` on ``[0, 1]`` (exact; module doc)."""
    if not isinstance(curve, PeriodicCurve):
        raise CurveError(f"expected a PeriodicCurve, got {type(curve).__name__}")
    m = curve.n_poles
    bs = Part.BSplineCurve()
    try:
        bs.buildFromPolesMultsKnots(
            pb.vector_list(curve.periodic_poles), [1] * (m + 1), [float(k) for k in curve.periodic_knots], True, 3
        )
    except Part.OCCError as err:
        raise CurveError(f"OpenCASCADE refused the periodic B-spline ({curve!r}): {err}") from err
    return bs


def to_periodic_edge(curve: PeriodicCurve) -> "Part.Edge":
    """A closed edge on :func:`to_periodic_geometry` over its whole period."""
    return to_periodic_geometry(curve).toShape()


def is_uniform_periodic_cubic(bs: "Part.BSplineCurve") -> bool:
    """True for a periodic, non-rational (or equal-weight) cubic with equal knot spans, all multiplicities 1."""
    if not bs.isPeriodic() or bs.Degree != 3:
        return False
    if any(int(m) != 1 for m in bs.getMultiplicities()):
        return False
    k = np.asarray(bs.getKnots(), dtype=float)
    spans = np.diff(k)
    if k.size < 5 or np.ptp(spans) > UNIFORM_KNOT_REL_TOL * (k[-1] - k[0]):
        return False
    if bs.isRational():
        w = np.asarray(bs.getWeights(), dtype=float)
        if np.ptp(w) > 0:
            return False
    return bs.NbPoles == k.size - 1


def from_periodic_geometry(bs: "Part.BSplineCurve", dim: int | None = None) -> PeriodicCurve:
    """A periodic uniform cubic ``Part.BSplineCurve`` as a :class:`PeriodicCurve` (exact).

    Parameters
    ----------
    bs : Part.BSplineCurve
        Periodic, degree 3, equal knot spans of multiplicity 1, any parameter
        range (mapped onto ``[0, 1)``), no weights or equal ones.  Not modified.
    dim : {None, 2, 3}
        As :func:`~.curves.from_geometry`: ``2`` for poles in the XY plane,
        ``3``, or ``None`` (2 when every ``z`` is exactly 0).

    Raises
    ------
    CurveError
        For any other curve (convert it with :func:`~.curves.from_geometry`
        and refit it with :func:`sketchwb_core.periodic_smoothing.refit_closed`).
    """
    if not is_uniform_periodic_cubic(bs):
        raise CurveError(
            "not a uniform periodic cubic B-spline (periodic, degree 3, equal knot spans, no weights); "
            "convert it as a closed clamped curve and refit it"
        )
    return PeriodicCurve(pb.pole_array(bs, dim))


def _whole_periodic_edge(edge: "Part.Edge") -> "Part.BSplineCurve | None":
    c = edge.Curve
    if not isinstance(c, Part.BSplineCurve) or not is_uniform_periodic_cubic(c):
        return None
    a, b = edge.ParameterRange
    f, l = c.FirstParameter, c.LastParameter
    if abs((b - a) - (l - f)) > UNIFORM_KNOT_REL_TOL * (l - f) * 8:
        return None
    if abs(a - f) > UNIFORM_KNOT_REL_TOL * (l - f) * 8:
        return None  # a period starting elsewhere: the same closed curve, other poles first; convert it
    return c


def closed_source(
    edges: Iterable["Part.Edge"], tolerance: float | None = None, dim: int | None = None
) -> tuple[ClosedCurve, SeamInfo]:
    """The core curve of a closed edge or chain, and its seam (module doc).

    Parameters
    ----------
    edges : iterable of Part.Edge
        One closed edge, or edges forming one closed chain (any order and direction).
    tolerance, dim
        As :func:`~.curves.convert_edges`.

    Returns
    -------
    (PeriodicCurve or BSplineCurve, SeamInfo)
        ``SeamInfo.smooth`` says whether to smooth it periodically
        (:func:`sketchwb_core.periodic_smoothing.smooth_closed`).

    Raises
    ------
    CurveError
        When the edges do not form one chain, or the chain is not closed.
    """
    edges = list(edges)
    if len(edges) == 1:
        c = _whole_periodic_edge(edges[0])
        if c is not None:
            pc = from_periodic_geometry(c, dim)
            return pc, seam_info(pc)
    curve = pb.convert_edges(edges, tolerance, dim).curve
    info = seam_info(curve)
    if not info.closed:
        raise CurveError(
            f"the edges do not form a closed curve: the end is {info.gap:.3g} mm from the start "
            f"(more than {info.tolerance:.3g} mm)"
        )
    return curve, info
