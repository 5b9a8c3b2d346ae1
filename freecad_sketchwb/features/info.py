"""Info: poles, knots, degree, fairness and deviation from the source, as text for the report view.

For a sketchwb result the deviation is the one its last recompute measured:
Hausdorff distance from the source curve (Smooth), largest point-to-curve
distance of the fitted points (Fit), the certified two-sided distance
(Remove knots, with its mode, method and the step used), the largest distance
at equal parameters of the smoothed segment (Smooth segment; its neighbours
are unchanged).  A result with several edges (Segment, Smooth segment)
describes the selected edge (every edge when the whole object is selected):
its own poles and knots, and where it comes from (a Segment edge is the source
on its parameter range, exactly; the split parameters and the proposal are
listed).  For any other edge it is
the deviation of its conversion to a B-spline (0 when exact, see
:mod:`freecad_sketchwb.fcbridge.curves`).

Every curve also gets its fairness numbers
(:func:`sketchwb_core.fairness.fairness_report`, thesis ch. 5): curvature and
radius minimum and maximum, the number of curvature extrema and of inflections
(torsion sign changes for a space curve), the largest curvature jump at an
interior knot.  A selection of several edges ends with the gaps at the joins of
their chain (in selection order, each edge turned to start where the previous
one ends): G0 distance (mm), G1 angle (degrees), G2 difference of the
curvature vectors (relative to the larger curvature, and in 1/mm).  A Curvature
comb object (:mod:`.comb`) prints the numbers it computed.  Nothing in the
document changes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["curve_info", "format_curve", "fairness_lines", "join_lines", "describe", "print_info", "MAX_ROWS"]

#: Poles and knots listed in full up to this count; longer lists show both ends.
MAX_ROWS = 24


def curve_info(curve) -> dict:
    """Facts of a core curve as plain Python values."""
    knots, mults = curve.unique_knots()
    a, b = curve.domain
    closed = bool(np.linalg.norm(curve(a) - curve(b)) <= 1e-9 * max(1.0, float(np.ptp(curve.poles, axis=0).max())))
    return {
        "degree": int(curve.degree),
        "poles": curve.poles.tolist(),
        "weights": None if curve.weights is None else curve.weights.tolist(),
        "rational": bool(curve.is_rational),
        "knots": knots.tolist(),
        "multiplicities": [int(m) for m in mults],
        "domain": [a, b],
        "closed": closed,
    }


def _rows(items: list[str], max_rows: int) -> list[str]:
    if len(items) <= max_rows:
        return items
    h = max_rows // 2
    return items[:h] + [f"... ({len(items) - 2 * h} more) ..."] + items[-h:]


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def format_curve(curve, max_rows: int = MAX_ROWS) -> list[str]:
    """Report lines: degree, counts, knots with multiplicities, poles (and weights)."""
    info = curve_info(curve)
    lines = [
        f"  degree {info['degree']}, {curve.n_poles} poles, {len(info['knots'])} distinct knots, "
        f"{'rational' if info['rational'] else 'non-rational'}, {'closed' if info['closed'] else 'open'}, "
        f"parameter range [{_fmt(info['domain'][0])}, {_fmt(info['domain'][1])}]",
        "  knots (multiplicity):",
    ]
    lines += ["    " + s for s in _rows([f"{_fmt(k)} ({m})" for k, m in zip(info["knots"], info["multiplicities"])],
                                        max_rows)]
    lines.append("  poles" + (" (weight)" if info["weights"] is not None else "") + ":")
    w = info["weights"]
    pole_rows = [
        f"{i:5d}: (" + ", ".join(_fmt(c) for c in p) + ")" + (f"  w={_fmt(w[i])}" if w is not None else "")
        for i, p in enumerate(info["poles"])
    ]
    lines += ["    " + s for s in _rows(pole_rows, max_rows)]
    return lines


def _num(x: float | None, unit: str = "", infinite: str = "infinite") -> str:
    if x is None or not np.isfinite(x):
        return infinite
    return f"{float(x):.6g}{unit}"


def fairness_lines(curve) -> list[str]:
    """Report lines of :func:`sketchwb_core.fairness.fairness_report` of one curve."""
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.fairness import fairness_report

    try:
        r = fairness_report(curve)
    except CurveError as err:
        return [f"  fairness: not measured ({err})"]
    turns = (f"inflections {r.curvature_sign_changes}" if r.curvature_sign_changes is not None
             else f"torsion sign changes {r.torsion_sign_changes}")
    j = r.max_knot_jump
    jump = ("no interior knots" if j is None else
            f"largest curvature jump at a knot {_num(j.absolute)} /mm (relative {j.relative:.3g}) at u = {_g(j.u)}")
    return [
        f"  curvature {_num(r.curvature_min.curvature)} .. {_num(r.curvature_max.curvature)} /mm, "
        f"radius {_num(r.radius_min)} .. {_num(r.radius_max)} mm",
        f"  fairness: curvature extrema {r.curvature_extrema}, {turns}, {jump}",
    ]


def join_lines(curves: list) -> list[str]:
    """The G0 / G1 / G2 gaps at the joins of ``curves`` taken as a chain, in their order."""
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.fairness import fairness_report

    head = f"sketchwb info: joins of the {len(curves)} selected edges (in selection order)"
    try:
        r = fairness_report(curves)
    except CurveError as err:
        return [head, f"  not measured ({err})"]
    lines = [head + (", closed" if r.closed else "")]
    for g in r.joins:
        where = ", ".join(_g(v) for v in g.point)
        lines.append(f"  join {g.first + 1}-{g.second + 1} at ({where}): G0 {_num(g.g0)} mm, "
                     f"G1 {g.g1_degrees:.6g} deg, G2 {_num(g.g2_relative)} relative ({_num(g.g2_absolute)} /mm)")
    return lines


def _comb_lines(obj) -> list[str]:
    """A Curvature comb object: its numbers, as its last recompute found them."""
    from .base import links_text

    infl = "" if obj.Inflections < 0 else f", {obj.Inflections} inflections"
    return [
        f"sketchwb info: {obj.Label} (curvature comb of {links_text(obj.Source)}), {obj.TeethCount} teeth, "
        f"scale {obj.ScaleUsed:.6g} mm^2 (automatic {obj.AutomaticScale:.6g})",
        f"  curvature {_num(obj.CurvatureMin)} .. {_num(obj.CurvatureMax)} /mm, radius "
        f"{_num(obj.RadiusMin)} .. {_num(obj.RadiusMax)} mm",
        f"  {obj.CurvatureExtrema} curvature extrema{infl}, largest curvature jump at a knot "
        f"{obj.LargestJump:.6g} /mm (relative {obj.LargestRelativeJump:.3g})",
    ]


def _edge_number(sub: str) -> int | None:
    return int(sub[4:]) if sub.startswith("Edge") and sub[4:].isdigit() else None


def _result_edges(obj, subs: tuple[str, ...]) -> list[tuple[int, Any]]:
    """``[(index, edge)]``: the selected edges of a result (all without sub-names)."""
    from sketchwb_core.bspline import CurveError

    edges = list(obj.Shape.Edges) if not obj.Shape.isNull() else []
    if not edges:
        raise CurveError(f"{obj.Label} has no edges; recompute it")
    if not subs:
        return list(enumerate(edges))
    out = []
    for s in subs:
        k = _edge_number(s)
        if k is None or not 1 <= k <= len(edges):
            raise CurveError(f"{obj.Label}.{s} is not one of its {len(edges)} edges")
        out.append((k - 1, edges[k - 1]))
    return out


def _g(x: float) -> str:
    return f"{float(x):.6g}"


def _settings_lines(obj, kind: str) -> list[str]:
    """The sketchwb properties that made the result (inputs and what the recompute found)."""
    if kind == "Sketchwb::Segment":
        acc = ", ".join(_g(u) for u in obj.AcceptedParameters) or "none"
        prop = ", ".join(_g(u) for u in obj.ProposedParameters) or "none"
        from .segment import SegmentFeature

        value = SegmentFeature.threshold_of(obj)
        thr = ("the method's default" if value is None
               else f"{_g(value)} degrees" if obj.Method == "multiscale" else _g(value))
        return [
            f"  split parameters (source curve): {acc}; {obj.SegmentCount} segments",
            f"  proposal: method {obj.Method}, threshold {thr}: {prop}"
            + ("; followed on every recompute" if obj.FollowProposal else "; the accepted list is the user's"),
            f"  source: {obj.SourceConversion}",
        ]
    if kind == "Sketchwb::SmoothSegment":
        return [
            f"  smoothed segment: Edge{obj.SegmentIndex + 1} of {obj.SegmentCount}, level {_g(obj.Level)} of finest "
            f"{obj.FinestLevel}, joins {obj.Continuity}, {obj.PoleCount} poles",
            f"  deviation from the original segment: {_g(float(obj.Deviation))} mm (largest distance at equal "
            f"parameters); its uniform refit deviated {float(obj.RefitDeviation):.3g} mm",
        ]
    if kind == "Sketchwb::RemoveKnots":
        amount = f"count {obj.Count}" if obj.Mode == "count" else f"tolerance {_g(float(obj.Tolerance))} mm"
        return [
            f"  removal by {amount}, method {obj.Method} (step used: {obj.UsedMethod}), ends {obj.Continuity}; "
            f"poles {obj.PolesBefore} -> {obj.PolesAfter}",
            f"  deviation from the source: {_g(float(obj.MaxDeviation))} mm (MaxDeviation: two-sided, "
            f"certified upper bound); source {obj.SourceConversion}",
        ]
    if kind == "Sketchwb::Smooth":
        return [
            f"  deviation from the source: {float(obj.Deviation):.6g} mm (Hausdorff), level {obj.Level:g} "
            f"of finest {obj.FinestLevel}, continuity {obj.Continuity}; source {obj.SourcePoles} poles, "
            f"{obj.SourceConversion}, refit deviation {float(obj.RefitDeviation):.3g} mm"
        ]
    if kind == "Sketchwb::Fit":
        return [
            f"  deviation from the source points: max {float(obj.MaxResidual):.6g} mm, "
            f"rms {float(obj.RmsResidual):.6g} mm over {obj.PointCount} points, level {obj.FitLevel:g}"
            + (" (tremor filter on)" if obj.TremorFilter else "")
        ]
    return []


def _edge_lines(obj, kind: str, k: int, edge) -> list[str]:
    """What the object knows about its edge ``k``: where it comes from, its deviation."""
    if kind == "Sketchwb::Segment":
        return [f"  deviation from the source: 0 (this edge is the source curve on [{_g(edge.FirstParameter)}, "
                f"{_g(edge.LastParameter)}], cut exactly by knot insertion)"]
    if kind == "Sketchwb::SmoothSegment":
        if k == obj.SegmentIndex:
            return [f"  the smoothed segment: deviation {_g(float(obj.Deviation))} mm from the original "
                    f"(level {_g(obj.Level)}, joins {obj.Continuity})"]
        return ["  a neighbour of the smoothed segment, unchanged: deviation 0 from the source chain"]
    return []


def _describe_result(obj, subs: tuple[str, ...], kind: str, max_rows: int) -> list[str]:
    from ..fcbridge import curves as pb
    from .base import links_text

    source = links_text(obj.Source) if getattr(obj, "Source", None) else "points"
    picked = _result_edges(obj, subs)
    n = len(obj.Shape.Edges)
    lines = [f"sketchwb info: {obj.Label} ({kind.split('::')[1]} of {source})"
             + (f", {n} edges" if n > 1 else "")]
    lines += _settings_lines(obj, kind)
    for k, edge in picked:
        if n > 1:
            lines.append(f"  Edge{k + 1} of {n}:")
        curve = pb.convert_edge(edge).curve
        lines += format_curve(curve, max_rows)
        lines += fairness_lines(curve)
        lines += _edge_lines(obj, kind, k, edge)
    return lines


def _describe_one(obj, subs: tuple[str, ...], max_rows: int) -> list[str]:
    from .sources import resolve_curve

    proxy = getattr(obj, "Proxy", None)
    kind = getattr(proxy, "Type", "") or ""
    if kind == "Sketchwb::Comb":
        return _comb_lines(obj)
    if kind.startswith("Sketchwb::") and all(s.startswith("Edge") for s in subs):
        return _describe_result(obj, subs, kind, max_rows)
    res = resolve_curve([(obj, subs)], what="Info")
    lines = [f"sketchwb info: {res.description}"]
    lines += format_curve(res.curve, max_rows)
    lines += fairness_lines(res.curve)
    conv = res.conversion
    if conv.exact:
        lines.append(f"  deviation from the source: 0 (the {conv.kind} is converted exactly)")
    else:
        lines.append(f"  deviation from the source: {conv.deviation:.3g} mm ({conv.describe()})")
    return lines


def describe(source: Any, max_rows: int = MAX_ROWS) -> str:
    """The report text for a selection: one block per selected edge (whole
    objects as one chain)."""
    from .base import normalise_links

    blocks = []
    links = normalise_links(source)
    for obj, subs in links:
        if subs:
            for s in subs:
                blocks.append("\n".join(_describe_one(obj, (s,), max_rows)))
        else:
            blocks.append("\n".join(_describe_one(obj, (), max_rows)))
    curves = _chain_curves(links)
    if len(curves) > 1:
        blocks.append("\n".join(join_lines(curves)))
    return "\n".join(blocks) + "\n"


def _chain_curves(links) -> list:
    """The selected edges as 3-D curves, in order (whole objects: all their edges; combs left out)."""
    from sketchwb_core.bspline import CurveError

    from ..fcbridge import curves as pb
    from .sources import _edges

    picked = [(o, s) for o, s in links if getattr(getattr(o, "Proxy", None), "Type", "") != "Sketchwb::Comb"]
    try:
        return [pb.convert_edge(e, dim=3).curve for e in _edges(picked, "Info")]
    except CurveError:
        return []


def print_info(source: Any, max_rows: int = MAX_ROWS) -> str:
    """:func:`describe` printed to the report view (FreeCAD console); returns the text."""
    import FreeCAD

    text = describe(source, max_rows)
    FreeCAD.Console.PrintMessage(text)
    return text
