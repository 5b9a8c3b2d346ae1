"""``sketchwb fit``: least-squares fit of pen samples with a uniform cubic B-spline (thesis 4.5).

::

    sketchwb fit POINTS [--level J] [--filter [STRENGTH]] -o CURVE.json [--json]

``POINTS`` is a CSV file (``x,y[,z][,t]``), JSON (``{"points": [[x, y], ...]}``)
or the first stroke of a JSON lines file.  The curve interpolates the end points
and has ``2**J + 3`` poles; by default ``J`` is the largest level with
``2**J <= N/4`` (:func:`sketchwb_core.fitting.fit_stroke`).  ``--filter``
applies the tremor filter (:func:`sketchwb_core.smoothing.tremor_filter`), with
the strength in levels or, without a value, chosen from the stroke.  ``--json``
prints ``{"points", "dropped_duplicates", "level", "poles", "rms_residual",
"max_residual", "regularised", "output"}``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from sketchwb_core.bspline import CurveError

from .common import output_file, report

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
    fit = fit_stroke(stroke.xy, level=args.level)
    curve, level = fit.curve, float(fit.level)
    if args.filter is not None:
        strength = None if args.filter == "auto" else _strength(args.filter)
        curve, level = tremor_filter(fit, strength)
    write_curve(curve, args.output)
    summary = {
        "points": int(stroke.xy.shape[0]),
        "dropped_duplicates": fit.dropped_duplicates,
        "level": level,
        "poles": curve.n_poles,
        "rms_residual": fit.rms,
        "max_residual": fit.max_residual,
        "regularised": fit.regularised,
        "output": str(args.output),
    }
    report(args, summary, f"fitted {summary['points']} points: {curve.n_poles} poles (level {level:g}), "
           f"rms residual {fit.rms:.3g}, written to {args.output}")
    return 0


def register(subparsers: Any) -> None:
    """Add the ``fit`` sub-command."""
    p = subparsers.add_parser("fit", help="fit points (CSV, JSON, JSON lines) with a uniform cubic B-spline")
    p.add_argument("points", type=Path)
    p.add_argument("--level", type=int, default=None,
                   help="level j: 2**j + 3 poles, from 0 to the finest well-posed level (at least two distinct "
                        "points a span; default: from the point count)")
    p.add_argument(
        "--filter",
        nargs="?",
        const="auto",
        default=None,
        metavar="STRENGTH",
        help="apply the tremor filter (strength in levels; default: chosen from the stroke)",
    )
    p.add_argument("-o", "--output", type=output_file("-o/--output"), required=True,
                   help="curve JSON to write (a regular file or a new name in a writable folder)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=_run)
