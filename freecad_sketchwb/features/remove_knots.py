"""Remove knots: a curve with fewer poles, by count or within a tolerance (thesis 2.6).

``make_remove_knots(source, count=N | tolerance=T, method=..., continuity=...)``
creates a ``Part::FeaturePython`` whose ``Shape`` is
:func:`sketchwb_core.knot_removal.remove_knots` of the source curve (joined into one
B-spline by :mod:`.sources`):

* by count - ``Count`` knot copies removed, one pole each, every step the
  candidate with the smallest deviation;
* by tolerance - as many as keep the two-sided distance between the source and
  the result at most ``Tolerance`` (greedy; see the core module);

``Method``: ``standard`` (Tiller's local removal), ``lsq`` (the L2-best curve
on the reduced knots, always fitted to the original), ``optimal`` (the
thesis's removal on :math:`C''` with the knots re-placed), ``auto`` (every
available step, the best one kept), ``rebuild`` (tolerance mode only: the
source's knots dropped, the fewest poles on equal knot spans of degree
``Degree`` - 3 to 7, or ``keep`` for the source's - whose refit is within
``Tolerance``; :func:`sketchwb_core.rebuild.rebuild_to_tolerance`, at most the
source's pole count).  ``Continuity``: the ends keep their
points (C0) or also their tangents (C1).  The result's ``MaxDeviation`` is the
core's certified two-sided distance (never below the true one), ``RemovedCount``
the poles removed.  The property editor shows the amount of the object's mode
only (``Count`` or ``Tolerance``; the other one is hidden), and ``Degree``
only with the method ``rebuild``.  Documents saved before ``rebuild`` existed
get it among their ``Method`` choices (and ``Degree``) when they open.
:func:`run_removal` keeps its last results (keyed by the curve, bit for bit,
and the settings), so the panel's computation is the one OK commits.

References
----------
L. Chieppa, thesis (2009), 2.6; W. Tiller, CAD 24 (1992) 445-453.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

from .base import INPUT_GROUP, RESULT_GROUP, FeatureProxy
from .base import add_enum_property, add_property, link_value, new_feature, normalise_links, set_hidden

__all__ = ["make_remove_knots", "RemoveKnotsFeature", "run_removal", "curve_fingerprint", "clear_cache",
           "CACHE_STATS", "MODES", "METHODS", "CONTINUITIES", "DEGREES", "DEFAULT_DEGREE", "RebuildRemoval"]

MODES = ("count", "tolerance")
METHODS = ("auto", "standard", "lsq", "optimal", "rebuild")
CONTINUITIES = ("C0", "C1")
#: ``Degree`` of the method ``rebuild``: ``keep`` (the source's) or 3 to 7.
DEGREES = ("3", "4", "5", "6", "7", "keep")
DEFAULT_DEGREE = "3"


@dataclass(frozen=True)
class RebuildRemoval:
    """A rebuild (:class:`sketchwb_core.rebuild.RebuildResult`) read like a knot removal.

    Attributes
    ----------
    curve : BSplineCurve
        The rebuilt curve.
    poles_before, poles_after : int
        Poles of the source and of the rebuild.
    max_deviation : float
        The rebuild's certified two-sided distance to the source.
    method : str
        ``rebuild d<degree> <parametrization>``.
    rebuild : RebuildResult
        The core's whole answer.
    """

    curve: Any
    poles_before: int
    poles_after: int
    max_deviation: float
    method: str
    rebuild: Any


def _degree(value: Any):
    from sketchwb_core.bspline import CurveError

    text = str(value).strip().lower()
    if text in ("keep", "none"):
        return "keep"
    if text in DEGREES:
        return int(text)
    raise CurveError(f"degree must be one of {', '.join(DEGREES)}; got {value!r}")


def _choice(value: Any, choices: tuple, what: str) -> str:
    from sketchwb_core.bspline import CurveError

    for c in choices:
        if str(value).strip().lower() == c.lower():
            return c
    raise CurveError(f"{what} must be one of {', '.join(choices)}; got {value!r}")


#: Removals kept (the panel's last results, so that OK and the recompute after it reuse them).
CACHE_SIZE = 8
#: ``runs``: core computations made; ``hits``: answers taken from the cache.
CACHE_STATS = {"runs": 0, "hits": 0}
_CACHE: "OrderedDict[tuple, Any]" = OrderedDict()
_LOCK = threading.Lock()


def curve_fingerprint(curve) -> str:
    """A digest of the curve's degree, knots, poles and weights (bit for bit)."""
    import numpy as np

    h = hashlib.sha1()
    h.update(f"{curve.degree}|{curve.poles.shape}|{curve.weights is not None}".encode())
    for a in (curve.knots, curve.poles) + ((curve.weights,) if curve.weights is not None else ()):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return h.hexdigest()


def clear_cache() -> None:
    with _LOCK:
        _CACHE.clear()


def run_removal(curve, mode: str, count: int, tolerance: float, method: str, continuity: str,
                degree: Any = DEFAULT_DEGREE):
    """:func:`sketchwb_core.knot_removal.remove_knots` with the feature's settings; the
    :class:`~sketchwb_core.knot_removal.KnotRemovalResult`.  ``method="rebuild"``
    (``mode="tolerance"`` only): :func:`sketchwb_core.rebuild.rebuild_to_tolerance`
    of degree ``degree`` (3 to 7 or ``"keep"``; unused by the other methods) as a
    :class:`RebuildRemoval`.

    The removal is a function of the curve (bit for bit) and the settings, so
    the last :data:`CACHE_SIZE` results are kept and returned again for the
    same inputs: the task panel computes the result once (in its worker
    thread), and OK, ``make_remove_knots``' check and the recompute after it
    take that one instead of running the removal twice more.
    """
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.checks import real_number, whole_number
    from sketchwb_core.knot_removal import remove_knots

    mode = _choice(mode, MODES, "mode")
    method = _choice(method, METHODS, "method")
    continuity = _choice(continuity, CONTINUITIES, "continuity")
    if mode == "count":
        amount = whole_number(count, "count", minimum=0)
    else:
        amount = real_number(tolerance, "tolerance")
        if not amount > 0:
            raise CurveError(f"the tolerance must be a distance > 0, got {tolerance!r}")
    if method == "rebuild":
        if mode != "tolerance":
            raise CurveError("the method rebuild works by tolerance only: set the mode to tolerance")
        deg = _degree(degree)
    else:
        deg = None
    key = (curve_fingerprint(curve), mode, amount, method, continuity, deg)
    with _LOCK:
        hit = _CACHE.get(key)
        if hit is not None:
            _CACHE.move_to_end(key)
            CACHE_STATS["hits"] += 1
            return hit
    if method == "rebuild":
        res = _rebuild(curve, amount, deg, continuity)
    elif mode == "count":
        res = remove_knots(curve, count=amount, method=method, continuity=continuity)
    else:
        res = remove_knots(curve, tol=amount, method=method, continuity=continuity)
    with _LOCK:
        CACHE_STATS["runs"] += 1
        _CACHE[key] = res
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    return res


def _rebuild(curve, tol: float, degree: Any, continuity: str) -> RebuildRemoval:
    from sketchwb_core.rebuild import rebuild_to_tolerance

    r = rebuild_to_tolerance(curve, tol, degree=degree, continuity=continuity)
    return RebuildRemoval(curve=r.curve, poles_before=int(curve.n_poles), poles_after=int(r.n_poles),
                          max_deviation=float(r.deviation), method=f"rebuild d{r.degree} {r.parametrization}",
                          rebuild=r)


def make_remove_knots(source: Any, count: int | None = None, tolerance: float | None = None,
                      method: str = "auto", continuity: str = "C0", doc=None, name: str = "RemoveKnots",
                      degree: Any = DEFAULT_DEGREE):
    """Create a Remove knots object (not recomputed; call ``doc.recompute()``).

    Parameters
    ----------
    source
        A document object, ``(obj, "Edge1")``, ``(obj, [...])`` or a list of these.
    count : int, optional
        Knot copies to remove; or
    tolerance : float, optional
        Largest distance (mm) the curve may move.  Exactly one of the two.
    method : {"auto", "standard", "lsq", "optimal", "rebuild"}
        ``rebuild`` takes a tolerance only.
    continuity : {"C0", "C1"}
    degree : {3, 4, 5, 6, 7, "keep"}
        The degree of a rebuild (unused by the other methods).

    Raises
    ------
    CurveError
        Bad source or settings (checked by running the removal once);
        nothing is added then.
    """
    from sketchwb_core.bspline import CurveError

    from .sources import resolve_curve

    if (count is None) == (tolerance is None):
        raise CurveError("give exactly one of count (knots to remove) and tolerance (a distance)")
    links = normalise_links(source)
    curve = resolve_curve(links, what="Remove knots").curve
    mode = "count" if count is not None else "tolerance"
    method = _choice(method, METHODS, "method")
    continuity = _choice(continuity, CONTINUITIES, "continuity")
    deg = str(_degree(degree))
    run_removal(curve, mode, 0 if count is None else count, 0.0 if tolerance is None else tolerance,
                method, continuity, deg)  # validates everything before the object exists
    obj = new_feature(doc, name, RemoveKnotsFeature)
    obj.Source = link_value(links)
    obj.Mode = mode
    if count is not None:
        obj.Count = int(count)
    else:
        obj.Tolerance = float(tolerance)
    obj.Method = method
    obj.Continuity = continuity
    obj.Degree = deg
    return obj


class RemoveKnotsFeature(FeatureProxy):
    """Proxy of a Remove knots object (path kept stable: saved documents name it)."""

    TYPE = "Sketchwb::RemoveKnots"
    VIEW_PROVIDER = "freecad_sketchwb.gui.view_providers_more.ViewProviderRemoveKnots"

    def setup_properties(self, obj) -> None:
        add_property(obj, "App::PropertyLinkSubList", "Source", INPUT_GROUP,
                     "Edges meeting end to end, or a wire: the curve to simplify")
        add_enum_property(obj, "Mode", "Remove Count knots, or as many as Tolerance allows", MODES, "tolerance")
        add_property(obj, "App::PropertyIntegerConstraint", "Count", INPUT_GROUP, "Knot copies to remove (Mode count)",
                     (1, 0, 2**31 - 1, 1))
        add_property(obj, "App::PropertyLength", "Tolerance", INPUT_GROUP,
                     "Largest distance the curve may move (Mode tolerance)", 0.1)
        add_enum_property(obj, "Method", "Removal step: auto (best of all), standard (Tiller), lsq (least squares), "
                          "optimal (thesis 2.6); rebuild: the fewest poles on equal knot spans (Mode tolerance)",
                          METHODS, "auto")
        if tuple(obj.getEnumerationsOfProperty("Method")) != METHODS:  # saved before rebuild
            kept = obj.Method
            obj.Method = list(METHODS)
            obj.Method = kept
        add_enum_property(obj, "Degree", "Method rebuild: the degree of the result, 3 to 7, or keep (the source's)",
                          DEGREES, DEFAULT_DEGREE)
        add_enum_property(obj, "Continuity", "The ends keep their points (C0) or also their tangents (C1)",
                          CONTINUITIES, "C0")
        add_property(obj, "App::PropertyInteger", "PolesBefore", RESULT_GROUP, "Poles of the source curve",
                     read_only=True)
        add_property(obj, "App::PropertyInteger", "PolesAfter", RESULT_GROUP, "Poles of the result",
                     read_only=True)
        add_property(obj, "App::PropertyInteger", "RemovedCount", RESULT_GROUP, "Poles removed (PolesBefore - PolesAfter)",
                     read_only=True)
        add_property(obj, "App::PropertyLength", "MaxDeviation", RESULT_GROUP,
                     "Two-sided distance between the source and the result (certified upper bound)",
                     read_only=True)
        add_property(obj, "App::PropertyString", "UsedMethod", RESULT_GROUP,
                     "Which step made the final curve (+moved: knots moved)", read_only=True)
        add_property(obj, "App::PropertyString", "SourceConversion", RESULT_GROUP,
                     "How the source edges became one B-spline", read_only=True)
        self.show_mode(obj)

    def show_mode(self, obj) -> None:
        """Show the amount of the current mode (``Count`` or ``Tolerance``), hide the other;
        ``Degree`` only with the method ``rebuild``."""
        if "Mode" in obj.PropertiesList:
            set_hidden(obj, "Count", obj.Mode != "count")
            set_hidden(obj, "Tolerance", obj.Mode != "tolerance")
        if "Method" in obj.PropertiesList:
            set_hidden(obj, "Degree", obj.Method != "rebuild")

    def property_changed(self, obj, prop: str) -> None:
        if prop in ("Mode", "Method"):
            self.show_mode(obj)

    def restored(self, obj) -> None:
        self.show_mode(obj)

    def execute(self, obj) -> None:
        from ..fcbridge import curves as pb
        from .sources import resolve_curve

        src = resolve_curve(obj.Source, what="Remove knots")
        res = run_removal(src.curve, obj.Mode, obj.Count, float(obj.Tolerance), obj.Method, obj.Continuity,
                          getattr(obj, "Degree", DEFAULT_DEGREE))
        self.store(obj, pb.to_edge(res.curve), PolesBefore=int(res.poles_before),
                   PolesAfter=int(res.poles_after), RemovedCount=int(res.poles_before - res.poles_after),
                   MaxDeviation=float(res.max_deviation), UsedMethod=str(res.method),
                   SourceConversion=src.conversion.describe())
