"""``sketchwb smooth``: a curve smoothed at a real (fractional) level (thesis 4.5, 4.7).

::

    sketchwb smooth CURVE.json --level L [--continuity none|C0|C1|C2] [--allow-more-poles] -o OUT.json [--json]

Any B-spline curve is taken: one that is not cubic on uniform knots with
``2**n + 3`` poles is first refitted onto such a curve, and that deviation is
reported as ``refit_deviation`` (:func:`sketchwb_core.smoothing.smooth`).  The
output lies on the knots of level ``ceil(L)`` and has no more poles than the
input: the finest level is capped (:func:`sketchwb_core.smoothing.pole_cap`),
negative levels count down from the cap, and a finer level is refused unless
``--allow-more-poles`` is given.  ``--json`` prints
``{"poles_in", "poles_out", "level", "finest_level", "continuity",
"refit_deviation", "max_deviation", "output"}``, ``max_deviation`` being the
two-sided distance between input and output.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import number_arg, output_file, report

__all__ = ["register"]


def _run(args: argparse.Namespace) -> int:
    from sketchwb_core.points_io import read_curve, write_curve
    from sketchwb_core.smoothing import smooth

    src = read_curve(args.curve)
    res = smooth(src, args.level, args.continuity, allow_more_poles=args.allow_more_poles)
    write_curve(res.curve, args.output)
    summary = res.summary(src)
    summary["output"] = str(args.output)
    note = f" (input refitted first, deviation {res.refit_deviation:.3g})" if res.refit_deviation > 0 else ""
    report(args, summary, f"smoothed at level {res.level:g} with {res.continuity}: {src.n_poles} -> "
           f"{res.curve.n_poles} poles, max deviation {res.deviation:.4g}{note}; written to {args.output}")
    return 0


def register(subparsers: Any) -> None:
    """Add the ``smooth`` sub-command."""
    p = subparsers.add_parser("smooth", help="smooth a curve at a real (fractional) level")
    p.add_argument("curve", type=Path, help="curve JSON")
    p.add_argument("--level", type=number_arg("--level"), required=True,
                   help="real level L (finite); output on the knots of level ceil(L)")
    p.add_argument("--continuity", default="none", help="none, C0, C1 or C2 (default: %(default)s)")
    p.add_argument("--allow-more-poles", action="store_true",
                   help="allow levels whose curve has more poles than the input (the refit's finer levels)")
    p.add_argument("-o", "--output", type=output_file("-o/--output"), required=True,
                   help="curve JSON to write (a regular file or a new name in a writable folder)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=_run)
