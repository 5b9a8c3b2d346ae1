"""Info: poles, knots, degree and deviation from the source, as text for the report view.

For a sketchwb result (Smooth, Fit) the deviation is the one its last
recompute measured: Hausdorff distance from the source curve (Smooth), largest
point-to-curve distance of the fitted points (Fit).  For any other edge it is
the deviation of its conversion to a B-spline (0 when exact, see
:mod:`freecad_sketchwb.part_bridge`).  Nothing in the document changes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["curve_info", "format_curve", "describe", "print_info", "MAX_ROWS"]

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


def _result_curve(obj):
    from .. import part_bridge as pb

    edges = obj.Shape.Edges
    if len(edges) != 1:
        from core.bspline import CurveError

        raise CurveError(f"{obj.Label} has {len(edges)} edges; recompute it")
    return pb.convert_edge(edges[0]).curve


def _describe_one(obj, subs: tuple[str, ...], max_rows: int) -> list[str]:
    from .base import links_text
    from .sources import resolve_curve

    proxy = getattr(obj, "Proxy", None)
    kind = getattr(proxy, "Type", "") or ""
    if kind.startswith("Sketchwb::") and all(s.startswith("Edge") for s in subs):
        curve = _result_curve(obj)
        lines = [f"sketchwb info: {obj.Label} ({kind.split('::')[1]} of {links_text(obj.Source) if obj.Source else 'points'})"]
        lines += format_curve(curve, max_rows)
        if kind == "Sketchwb::Smooth":
            lines.append(
                f"  deviation from the source: {float(obj.Deviation):.6g} mm (Hausdorff), level {obj.Level:g} "
                f"of finest {obj.FinestLevel}, continuity {obj.Continuity}; source {obj.SourcePoles} poles, "
                f"{obj.SourceConversion}, refit deviation {float(obj.RefitDeviation):.3g} mm"
            )
        elif kind == "Sketchwb::Fit":
            lines.append(
                f"  deviation from the source points: max {float(obj.MaxResidual):.6g} mm, "
                f"rms {float(obj.RmsResidual):.6g} mm over {obj.PointCount} points, level {obj.FitLevel:g}"
                + (" (tremor filter on)" if obj.TremorFilter else "")
            )
        return lines
    res = resolve_curve([(obj, subs)], what="Info")
    lines = [f"sketchwb info: {res.description}"]
    lines += format_curve(res.curve, max_rows)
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
    for obj, subs in normalise_links(source):
        if subs:
            for s in subs:
                blocks.append("\n".join(_describe_one(obj, (s,), max_rows)))
        else:
            blocks.append("\n".join(_describe_one(obj, (), max_rows)))
    return "\n".join(blocks) + "\n"


def print_info(source: Any, max_rows: int = MAX_ROWS) -> str:
    """:func:`describe` printed to the report view (FreeCAD console); returns the text."""
    import FreeCAD

    text = describe(source, max_rows)
    FreeCAD.Console.PrintMessage(text)
    return text
