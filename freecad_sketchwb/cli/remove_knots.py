"""``sketchwb remove-knots``: knot removal on a curve file (thesis 2.6).

::

    sketchwb remove-knots CURVE.json (--count N | --tol T) [--method auto|standard|optimal|lsq]
                          [--continuity C0|C1] [--max-seconds S] [--progress] -o OUT.json [--json]

``--count N`` removes ``N`` knot copies (one pole each; ``0 <= N <=`` the
curve's interior knot copies), the best one at every step; ``--tol T`` (a
distance ``> 0``) removes as many as keep the two-sided distance between the
input and the output at most ``T``.  ``--json`` prints
``{"poles_before", "poles_after", "max_deviation", "method", "stopped", ...}``,
where ``max_deviation`` is a certified upper bound of the two-sided distance
between the curves and ``method`` says how the output was made (``standard``,
``lsq``, ``optimal``, ``+moved`` when knots were moved by count).  The curve may have any knot
range and any (non-uniform, multiple) knots; rational curves take the
standard method only.

``--max-seconds S`` (``S > 0``, default 120) bounds the time: when it runs out
the best curve so far (fewer removals) is measured, written and reported, with
``stopped`` saying so and a ``sketchwb: warning:`` line; otherwise ``stopped``
is ``null``.  ``--progress`` reports each removal on standard error (the
default when it is a terminal).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import (
    add_budget_options,
    count_arg,
    end_progress,
    number_arg,
    output_file,
    positive_number,
    progress_printer,
    report,
    warnings_as_lines,
)

__all__ = ["register"]


def _run(args: argparse.Namespace) -> int:
    from sketchwb_core.knot_removal import remove_knots
    from sketchwb_core.points_io import read_curve, write_curve

    if args.tol is not None:
        positive_number(args.tol, "--tol", "distance")
    curve = read_curve(args.curve)
    progress = progress_printer(args, "remove-knots")
    try:
        with warnings_as_lines():
            res = remove_knots(curve, count=args.count, tol=args.tol, method=args.method,
                               continuity=args.continuity, max_seconds=args.max_seconds, progress=progress)
    finally:
        if progress is not None:
            end_progress(args)
    write_curve(res.curve, args.output)
    summary = res.summary()
    summary["output"] = str(args.output)
    report(
        args,
        summary,
        f"removed {res.poles_before - res.poles_after} knots ({res.poles_before} -> {res.poles_after} poles) "
        f"by {res.method}; max deviation {res.max_deviation:.4g}; written to {args.output}"
        + (f" ({res.stopped})" if res.stopped else ""),
    )
    return 0


def register(subparsers: Any) -> None:
    """Add the ``remove-knots`` sub-command."""
    p = subparsers.add_parser(
        "remove-knots",
        help="remove knots from a B-spline curve: a number of them, or down to a distance tolerance",
        description="Remove knots from a B-spline curve (thesis 2.6): --count N knot copies, or as many as "
        "keep the two-sided distance between input and output within --tol.",
    )
    p.add_argument("curve", type=Path, help="curve JSON")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--count", type=count_arg("--count"),
                   help="number of knots (poles) to remove, 0 to the curve's interior knot copies")
    g.add_argument("--tol", type=number_arg("--tol"),
                   help="distance tolerance between the input and the output (> 0)")
    p.add_argument(
        "--method",
        default="auto",
        help="auto (default: best of every available step), standard (Tiller), optimal (thesis 2.6), "
        "or lsq (least-squares refit)",
    )
    p.add_argument("--continuity", default="C0", help="C0 (end points kept, default) or C1 (also end tangents)")
    p.add_argument("-o", "--output", type=output_file("-o/--output"), required=True, help="curve JSON to write")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    add_budget_options(p)
    p.set_defaults(func=_run)
