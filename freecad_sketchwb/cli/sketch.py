"""``sketchwb sketch``: a pen stroke as a constrained sketch (lines, arcs, circles, free curves).

::

    sketchwb sketch POINTS [--json]
    sketchwb sketch --jsonl STROKES.jsonl

``POINTS`` are pen samples (CSV, JSON, JSON lines: the first stroke; pen
times, when the file has them, feed the corner finder's speed cue), run through
:func:`sketchwb_core.stroke_sketch.sketch_stroke`.  ``--json`` prints::

    {"primitives": [{"type": "line", "start": [x, y], "end": [x, y]},
                    {"type": "arc", "center": [x, y], "radius": r, "start_angle": a0, "end_angle": a1,
                     "ccw": true, "start": [x, y], "end": [x, y], "mid": [x, y]},
                    {"type": "circle", "center": [x, y], "radius": r},
                    {"type": "bspline", "degree": 3, "knots": [...], "poles": [[x, y], ...], "closed": false}],
     "constraints": [{"type": "coincident", "first": 0, "first_vertex": "end", "second": 1,
                      "second_vertex": "start"},
                     {"type": "horizontal", "first": 0}, ...]}

in the stroke's own coordinates (angles in radians from +x towards +y; on a
screen stroke, y growing downwards, ``ccw`` arcs look clockwise).  Without
``--json`` one line sums the sketch up.  ``--jsonl`` sketches every stroke
of a JSON lines file (one ``{"points": [[x, y, t], ...], ...}`` a line, the
format of ``../shared/data/strokes``) and prints one such object a line, in
order, each with ``"line"`` (its line number in the file) and, where the
object names the stroke, ``"id"``; a line that cannot be read or a stroke that
cannot be sketched prints ``{"line": N, "id": ..., "error": "..."}`` in its
place and the run goes on.  A summary goes to standard error; the exit status
is 0 if every stroke was sketched, 2 if any line failed.

The tolerances of the recognition and of the constraints (angles in degrees,
relative lengths) are options; their defaults are those of
:func:`sketchwb_core.stroke_sketch.sketch_stroke`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from sketchwb_core.bspline import CurveError

from .common import number_arg, report

__all__ = ["register"]

#: Options passed to ``sketch_stroke``: (flag, keyword, help).
TOLERANCE_OPTIONS = (
    ("--tol-rel", "tol_rel", "fitting tolerance: at least this fraction of the stroke's diagonal"),
    ("--tol-sigma", "tol_sigma", "fitting tolerance: at least this many times the stroke's noise"),
    ("--tangent-deg", "tangent_deg", "a join turning less than this (degrees) is tangent"),
    ("--hv-deg", "hv_deg", "a line within this many degrees of an axis is horizontal / vertical"),
    ("--parallel-deg", "parallel_deg", "lines within this many degrees of parallel are parallel"),
    ("--perpendicular-deg", "perpendicular_deg", "lines within this many degrees of a right angle are perpendicular"),
    ("--radius-rel", "radius_rel", "radii within this fraction of the larger are equal"),
    ("--center-rel", "center_rel", "centres within this fraction of the larger radius are concentric"),
)


def _options(args: argparse.Namespace) -> dict:
    return {key: getattr(args, key) for _, key, _ in TOLERANCE_OPTIONS if getattr(args, key) is not None}


def _sketch(xy: Any, t: Any, options: dict):
    from sketchwb_core.stroke_sketch import sketch_stroke

    if xy.shape[1] != 2:
        raise CurveError(f"a sketch takes plane points [x, y] or [x, y, t]; got {xy.shape[1]} coordinates")
    return sketch_stroke(xy, t, **options)


def _summary(sk) -> str:
    kinds = ", ".join(f"{n} {k}{'s' if n != 1 else ''}" for k, n in sk.counts().items())
    cons: dict[str, int] = {}
    for c in sk.constraints:
        cons[c.type] = cons.get(c.type, 0) + 1
    text = ", ".join(f"{n} {k}" for k, n in cons.items()) or "none"
    return (f"{kinds}{' (closed)' if sk.closed else ''}; constraints: {text}; "
            f"tolerance {sk.tolerance:.3g}" + ("" if sk.within_tolerance else " (exceeded after adjustment)"))


def _run(args: argparse.Namespace) -> int:
    if (args.input is None) == (args.jsonl is None):
        raise CurveError("give either a points file, or --jsonl STROKES.jsonl (not both)")
    options = _options(args)
    if args.jsonl is not None:
        return _run_jsonl(args, options)
    from sketchwb_core.points_io import read_points

    stroke = read_points(args.input)
    sk = _sketch(stroke.xy, stroke.t, options)
    report(args, sk.to_dict(), _summary(sk))
    return 0


def _run_jsonl(args: argparse.Namespace, options: dict) -> int:
    from .stroke_lines import run_stroke_lines

    return run_stroke_lines(args.jsonl, lambda stroke: _sketch(stroke.xy, stroke.t, options).to_dict(), "sketch")


def register(subparsers: Any) -> None:
    """Add the ``sketch`` sub-command."""
    p = subparsers.add_parser(
        "sketch",
        help="turn a pen stroke into lines, arcs, circles and free curves with constraints",
        description="Recognise a pen stroke as sketch primitives (lines, arcs, circles, B-splines) and infer "
                    "the constraints a designer would draw (coincident, tangent, horizontal, vertical, "
                    "parallel, perpendicular, equal, concentric).",
    )
    p.add_argument("input", nargs="?", type=Path, default=None, metavar="POINTS",
                   help="points (CSV, JSON, JSON lines: the first stroke)")
    p.add_argument("--jsonl", type=Path, default=None, metavar="STROKES.jsonl",
                   help="sketch every stroke of a JSON lines file: one JSON object a line out, with its file "
                        "line number and id; a bad line gives {\"line\": N, \"error\": ...} and the run goes on; "
                        "exit status 0 if every line worked, 2 if any failed")
    p.add_argument("--json", action="store_true", help="print the sketch as JSON")
    for flag, key, text in TOLERANCE_OPTIONS:
        p.add_argument(flag, dest=key, type=number_arg(flag), default=None, metavar="X", help=text)
    p.set_defaults(func=_run)
