"""``sketchwb fit``: least-squares fit of pen samples with a uniform cubic B-spline (thesis 4.5).

::

    sketchwb fit POINTS [--level J | --tol T] [--degree D] [--filter [STRENGTH]] [--closed] -o CURVE.json [--json]

``POINTS`` is a CSV file (``x,y[,z][,t]``), JSON (``{"points": [[x, y], ...]}``)
or the first stroke of a JSON lines file.  The curve interpolates the end points
and has ``2**J + 3`` poles; by default ``J`` is the largest level with
``2**J <= N/4`` (:func:`sketchwb_core.fitting.fit_stroke`).  ``--tol T`` takes
the coarsest level whose two-sided deviation from the points' polyline is at
most ``T`` (certified; :func:`sketchwb_core.fit_tolerance.fit_to_tolerance`):
no level with fewer poles is within it.  ``--degree D`` (3 to 7, default 3)
fits ``2**J + D`` poles of degree ``D`` on the same uniform knots; the tremor
filter works on the cubic only.  ``--filter``
applies the tremor filter (:func:`sketchwb_core.smoothing.tremor_filter`), with
the strength in levels or, without a value, chosen from the stroke.  ``--json``
prints ``{"points", "dropped_duplicates", "level", "degree", "poles",
"rms_residual", "max_residual", "regularised", "output"}`` and, with ``--tol``,
also ``"tolerance"``, ``"max_deviation"`` (the certified two-sided deviation)
and ``"coarser_deviation"`` (that of the level below, or null on level 0).

``--closed`` fits the samples as a closed stroke: a periodic cubic with
``4 * 2**J`` poles, C2 everywhere, the seam included
(:func:`sketchwb_core.periodic_fitting.fit_closed`; ``--tol``: the coarsest
such level on which every sample lies within ``T``, and ``"max_deviation"``
is then the certified two-sided distance from the closed polygon).  The file
holds that curve exactly in clamped form (the seam as its end knots,
``4 * 2**J + 3`` poles); ``"poles"`` counts the periodic poles and
``"closed"`` is true.  A closed fit is cubic and takes no ``--filter``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from sketchwb_core.bspline import CurveError

from .common import count_arg, number_arg, output_file, report

__all__ = ["register"]


def _strength(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise CurveError(f"--filter takes a number or 'auto', got {text!r}") from None


def _run(args: argparse.Namespace) -> int:
    from sketchwb_core.fitting import fit_stroke
    from sketchwb_core.points_io import read_points, write_curve
    from sketchwb_core.smoothing import tremor_filter

    stroke = read_points(args.points)
    if args.closed:
        return _run_closed(args, stroke)
    if args.degree != 3 and args.filter is not None:
        raise CurveError(f"the tremor filter smooths the cubic fit; --filter cannot be used with --degree {args.degree}")
    tol = None
    if args.tol is not None:
        from sketchwb_core.fit_tolerance import fit_to_tolerance

        tol = fit_to_tolerance(stroke.xy, args.tol, args.degree)
        fit = tol.fit
    else:
        fit = fit_stroke(stroke.xy, level=args.level, degree=args.degree)
    curve, level = fit.curve, float(fit.level)
    if args.filter is not None:
        strength = None if args.filter == "auto" else _strength(args.filter)
        curve, level = tremor_filter(fit, strength)
    write_curve(curve, args.output)
    summary = {
        "points": int(stroke.xy.shape[0]),
        "dropped_duplicates": fit.dropped_duplicates,
        "level": level,
        "degree": curve.degree,
        "poles": curve.n_poles,
        "rms_residual": fit.rms,
        "max_residual": fit.max_residual,
        "regularised": fit.regularised,
        "output": str(args.output),
    }
    line = f"fitted {summary['points']} points: {curve.n_poles} poles (level {level:g}), rms residual {fit.rms:.3g}"
    if tol is not None:
        summary.update(tolerance=tol.tolerance, max_deviation=tol.deviation, coarser_deviation=tol.coarser_deviation)
        line += f", deviation {tol.deviation:.3g} <= {tol.tolerance:.3g}"
    report(args, summary, f"{line}, written to {args.output}")
    return 0


def _run_closed(args: argparse.Namespace, stroke) -> int:
    from sketchwb_core.periodic_fitting import closed_fit_deviation, fit_closed
    from sketchwb_core.points_io import write_curve

    if args.degree != 3:
        raise CurveError(f"a closed fit is a periodic cubic; --closed cannot be used with --degree {args.degree}")
    if args.filter is not None:
        raise CurveError("the tremor filter smooths open fits; --closed cannot be used with --filter")
    fit = fit_closed(stroke.xy, level=args.level, tol=args.tol)
    write_curve(fit.curve.to_clamped(), args.output)
    summary = {
        "points": int(fit.points.shape[0]),
        "closed": True,
        "level": fit.level,
        "degree": 3,
        "poles": fit.curve.n_poles,
        "rms_residual": fit.rms,
        "max_residual": fit.max_residual,
        "regularised": fit.regularised,
        "output": str(args.output),
    }
    line = (f"fitted {summary['points']} points as a closed curve: {fit.curve.n_poles} periodic poles "
            f"(level {fit.level}), rms residual {fit.rms:.3g}")
    if args.tol is not None:
        dev = closed_fit_deviation(fit)
        summary.update(tolerance=float(args.tol), max_deviation=dev)
        line += f", largest residual {fit.max_residual:.3g} <= {args.tol:.3g} (two-sided {dev:.3g})"
    report(args, summary, f"{line}, written to {args.output}")
    return 0


def register(subparsers: Any) -> None:
    """Add the ``fit`` sub-command."""
    p = subparsers.add_parser("fit", help="fit points (CSV, JSON, JSON lines) with a uniform cubic B-spline")
    p.add_argument("points", type=Path)
    size = p.add_mutually_exclusive_group()
    size.add_argument("--level", type=int, default=None,
                      help="level j: 2**j + 3 poles, from 0 to the finest well-posed level (at least two distinct "
                           "points a span; default: from the point count)")
    size.add_argument("--tol", type=number_arg("--tol"), default=None, metavar="T",
                      help="the fewest poles whose certified two-sided deviation from the points is at most T")
    p.add_argument("--degree", type=count_arg("--degree", 3), default=3, metavar="D",
                   help="degree of the fit, 3 (default) to 7: 2**j + D poles")
    p.add_argument(
        "--filter",
        nargs="?",
        const="auto",
        default=None,
        metavar="STRENGTH",
        help="apply the tremor filter (strength in levels; default: chosen from the stroke)",
    )
    p.add_argument("--closed", action="store_true",
                   help="fit a closed stroke: a periodic cubic (4 * 2**j poles), C2 at the seam")
    p.add_argument("-o", "--output", type=output_file("-o/--output"), required=True,
                   help="curve JSON to write (a regular file or a new name in a writable folder)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=_run)
