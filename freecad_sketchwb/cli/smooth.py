"""``sketchwb smooth``: a curve smoothed at a real level or to a tolerance (thesis 4.5, 4.7).

::

    sketchwb smooth CURVE.json (--level L | --tol T) [--continuity none|C0|C1|C2|G1|G2]
                    [--match NEIGHBOUR.json]... [--open] [--allow-more-poles] -o OUT.json [--json]

Any B-spline curve is taken: one that is not cubic on uniform knots with
``2**n + 3`` poles is first refitted onto such a curve, and that deviation is
reported as ``refit_deviation``.  Exactly one of:

* ``--level L``: the curve at the real level ``L``
  (:func:`sketchwb_core.smoothing.smooth`), on the knots of level ``ceil(L)``;
  negative levels count down from the finest; continuity ``none`` by default;
* ``--tol T``: the fewest poles, and on them the smoothest level, whose
  two-sided (Hausdorff, certified) distance from the input is at most ``T``
  (:func:`sketchwb_core.smoothing.smooth_to_tolerance`); continuity ``C0`` by
  default (the end points are always kept).

``--continuity`` takes ``C1``/``C2`` (end derivatives kept) or ``G1``/``G2``
(end tangent direction, and curvature, kept; the tangent length free:
:mod:`sketchwb_core.end_conditions`).  ``--match NEIGHBOUR.json`` (up to two)
makes the end that the neighbour curve meets take the neighbour's point,
tangent and curvature (:func:`sketchwb_core.end_conditions.match_end`).  The
output has no more poles than the input unless ``--allow-more-poles``.
With ``--tol``, a closed input whose seam is smooth (no corner where its
ends meet) is smoothed as a periodic curve, C2 at the seam
(:func:`sketchwb_core.periodic_smoothing.smooth_within`; ``4 * 2**j``
periodic poles, ``"periodic": true`` and ``"continuity": "periodic C2"`` in
the summary, written exactly in clamped form with the seam as its end
knots); ``--open`` smooths it with ends instead, as ``--level`` always does.
``--json`` prints ``{"mode", "poles_in", "poles_out", "level",
"finest_level", "continuity", "tolerance", "matched", "refit_deviation",
"max_deviation", "output"}``, ``max_deviation`` being the certified two-sided
distance between input and output, ``matched`` the ends matched
(``"start"``, ``"end"``).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import number_arg, output_file, positive_number, report

__all__ = ["register"]


def _mode(args: argparse.Namespace) -> str:
    from sketchwb_core.bspline import CurveError

    if (args.level is None) == (args.tol is None):
        raise CurveError("smooth takes exactly one of --level L and --tol T"
                         + (" (not both)" if args.level is not None else ""))
    if args.tol is not None:
        positive_number(args.tol, "--tol", "distance")
        return "tolerance"
    return "level"


def _run(args: argparse.Namespace) -> int:
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.end_conditions import match_targets
    from sketchwb_core.multires import parse_continuity
    from sketchwb_core.points_io import read_curve, write_curve
    from sketchwb_core.periodic_smoothing import smooth_within
    from sketchwb_core.smoothing import smooth

    mode = _mode(args)
    cont = parse_continuity(args.continuity or ("C0" if mode == "tolerance" else "none"))
    neighbours = list(args.match or [])
    if len(neighbours) > 2:
        raise CurveError(f"--match is given at most twice (a curve has two ends), got {len(neighbours)}")
    if neighbours and cont == "none":
        raise CurveError("--match needs end conditions: --continuity C0, C1, C2, G1 or G2")
    src = read_curve(args.curve)
    match = match_targets(src, [read_curve(p) for p in neighbours]) if neighbours else (None, None)
    if mode == "tolerance":
        res = smooth_within(src, args.tol, cont, match=match, allow_more_poles=args.allow_more_poles,
                            closed="open" if args.open else "auto")
    else:
        res = smooth(src, args.level, cont, allow_more_poles=args.allow_more_poles, match=match)
    periodic = res.continuity == "periodic"
    write_curve(res.clamped if periodic else res.curve, args.output)
    summary = {"mode": mode, **res.summary(src)}
    summary["tolerance"] = args.tol
    summary["matched"] = [side for side, t in zip(("start", "end"), match) if t is not None]
    summary["output"] = str(args.output)
    note = f" (input refitted first, deviation {res.refit_deviation:.3g})" if res.refit_deviation > 0 else ""
    level = res.level if isinstance(res.level, str) else f"{res.level:g}"
    how = f"within {args.tol:g}, " if mode == "tolerance" else ""
    ends = f", matched at the {' and '.join(summary['matched'])}" if summary["matched"] else ""
    kept = "a periodic curve (closed, C2 at the seam)" if periodic else res.continuity
    report(args, summary, f"smoothed {how}at level {level} with {kept}{ends}: {src.n_poles} -> "
           f"{res.curve.n_poles} poles, max deviation {res.deviation:.4g}{note}; written to {args.output}")
    return 0


def register(subparsers: Any) -> None:
    """Add the ``smooth`` sub-command."""
    p = subparsers.add_parser("smooth", help="smooth a curve at a real (fractional) level or to a tolerance")
    p.add_argument("curve", type=Path, help="curve JSON")
    p.add_argument("--level", type=number_arg("--level"), default=None,
                   help="real level L (finite); output on the knots of level ceil(L)")
    p.add_argument("--tol", type=number_arg("--tol"), default=None,
                   help="largest two-sided distance T > 0 from the input: the fewest poles within it")
    p.add_argument("--continuity", default=None,
                   help="none, C0, C1, C2, G1 or G2 (default: none with --level, C0 with --tol)")
    p.add_argument("--match", type=Path, action="append", metavar="NEIGHBOUR.json",
                   help="a neighbour curve meeting one end: that end takes its point, tangent and curvature "
                        "(at most twice)")
    p.add_argument("--open", action="store_true",
                   help="with --tol: smooth a closed curve with ends at its seam (default: periodic where the "
                        "seam is smooth)")
    p.add_argument("--allow-more-poles", action="store_true",
                   help="allow levels whose curve has more poles than the input (the refit's finer levels)")
    p.add_argument("-o", "--output", type=output_file("-o/--output"), required=True,
                   help="curve JSON to write (a regular file or a new name in a writable folder)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=_run)
