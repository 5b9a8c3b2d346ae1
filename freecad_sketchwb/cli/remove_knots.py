"""``sketchwb remove-knots``: knot removal on a curve file (thesis 2.6).

::

    sketchwb remove-knots CURVE.json (--count N | --tol T) [--method auto|standard|optimal|lsq|rebuild]
                          [--continuity C0|C1] [--degree 3..7|keep] [--allow-more-poles]
                          [--max-seconds S] [--progress] -o OUT.json [--json]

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

``--method rebuild`` (with ``--tol`` only) drops the knots instead: the fewest
poles on equal knot spans, of degree ``--degree`` (3 to 7, default 3, or
``keep`` for the input's), whose least-squares (or minimax) refit keeps the end
points (C0) or end tangents (C1) and is within ``T``, certified two-sided
(:func:`sketchwb_core.rebuild.rebuild_to_tolerance`); at most the input's pole
count unless ``--allow-more-poles``.  Its ``--json`` adds ``degree``,
``parametrization`` and ``fewer_deviation`` (the deviation with one pole fewer,
above ``T``; ``null`` when none is possible).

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


def _degree(text: str) -> int | str:
    """``--degree``: ``keep`` or a whole number (its range is checked by the rebuild)."""
    if text.strip().lower() == "keep":
        return "keep"
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--degree takes 3 to 7 or keep, got {text!r}") from None


def _run(args: argparse.Namespace) -> int:
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.knot_removal import remove_knots
    from sketchwb_core.points_io import read_curve, write_curve

    if args.tol is not None:
        positive_number(args.tol, "--tol", "distance")
    rebuild = str(args.method).strip().lower() == "rebuild"
    if rebuild and args.tol is None:
        raise CurveError("--method rebuild takes --tol T, not --count")
    if not rebuild and (args.degree is not None or args.allow_more_poles):
        raise CurveError("--degree and --allow-more-poles apply to --method rebuild only")
    curve = read_curve(args.curve)
    if rebuild:
        return _run_rebuild(args, curve, write_curve)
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


def _run_rebuild(args: argparse.Namespace, curve, write_curve) -> int:
    from sketchwb_core.rebuild import rebuild_to_tolerance

    progress = progress_printer(args, "remove-knots")
    try:
        with warnings_as_lines():
            res = rebuild_to_tolerance(curve, args.tol, degree=3 if args.degree is None else args.degree,
                                       continuity=args.continuity, allow_more_poles=args.allow_more_poles,
                                       max_seconds=args.max_seconds, progress=progress)
    finally:
        if progress is not None:
            end_progress(args)
    write_curve(res.curve, args.output)
    summary = {
        "poles_before": curve.n_poles,
        "poles_after": res.n_poles,
        "max_deviation": res.deviation,
        "method": "rebuild",
        "degree": res.degree,
        "parametrization": res.parametrization,
        "fewer_deviation": res.fewer_deviation,
        "tries": len(res.tries),
        "stopped": res.stopped or None,
        "output": str(args.output),
    }
    report(
        args,
        summary,
        f"rebuilt at degree {res.degree} ({curve.n_poles} -> {res.n_poles} poles, by {res.parametrization}); "
        f"max deviation {res.deviation:.4g}; written to {args.output}" + (f" ({res.stopped})" if res.stopped else ""),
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
        "lsq (least-squares refit), or rebuild (with --tol: the fewest poles on equal knot spans)",
    )
    p.add_argument("--continuity", default="C0", help="C0 (end points kept, default) or C1 (also end tangents)")
    p.add_argument("--degree", type=_degree, default=None, metavar="D",
                   help="--method rebuild: the degree, 3 to 7 (default 3), or keep (the input's)")
    p.add_argument("--allow-more-poles", action="store_true",
                   help="--method rebuild: search beyond the input's pole count")
    p.add_argument("-o", "--output", type=output_file("-o/--output"), required=True, help="curve JSON to write")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    add_budget_options(p)
    p.set_defaults(func=_run)
