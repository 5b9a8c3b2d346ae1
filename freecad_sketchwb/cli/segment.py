"""``sketchwb segment``: feature points of a curve or a stroke (thesis 4.6).

::

    sketchwb segment CURVE_OR_POINTS [--method multiscale|thesis] [--angle DEG | --threshold TR] [--json] [--plot FILE.png]
    sketchwb segment --jsonl STROKES.jsonl [--method ...] [--angle DEG | --threshold TR]

``CURVE_OR_POINTS`` is a curve JSON (segmented as given: it should be the
filtered curve) or pen samples (CSV, JSON, JSON lines: the first stroke), which
are fitted and filtered first (:func:`sketchwb_core.segmentation.segment_stroke`; pen
times, when the file has them, feed the speed cue).  ``--json`` prints::

    {"method": ..., "params": [...], "points": [[x, y], ...], "threshold": ...,
     "baseline_level": ..., "curvature_changes": ...}

``params`` exclude the two ends.  ``--jsonl`` segments every stroke of a JSON
lines file (one ``{"points": [[x, y, t], ...], ...}`` a line, the format of
``../shared/data/strokes``; ``[x, y]`` rows without times work too) and prints
one such object a line, in order, each with ``"line"`` (its line number in the
file) and, where the object names the stroke, ``"id"`` (its ``"id"``, else its
``subject/speed/class/rep`` values joined by ``/``). Every line is checked on
its own (:func:`sketchwb_core.points_io.read_stroke_lines`): bad JSON, no
``points``, ragged or empty rows, values that are not finite numbers, or a
stroke that cannot be segmented print ``{"line": N, "id": ..., "error": "..."}``
in its place and the run goes on with the next line; blank lines are skipped,
and a line over 64 MiB ends the run (a device such as ``/dev/zero`` is refused
before it is read). A summary ``N strokes, M errors`` goes to standard error;
the exit status is 0 if every stroke was segmented, 2 if any line failed (the
summary then names those lines).

``--angle`` overrides the multiscale method's corner angle, in degrees (0 to
180, default 40), the unit of the workbench's Segment panel and its
``CornerAngle`` property (the JSON's ``threshold`` is the core's value, that
angle as a fraction of a half turn); ``--threshold`` overrides the thesis
method's ``tr`` on the normalised distance graph (0..1).  Each refuses the
other method.  ``--plot`` draws the curve, its
baseline and the points beside the normalised distance graph with the
threshold line (thesis figures 4.10, 4.11), and for the multiscale method also
its strength graph.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from sketchwb_core.bspline import CurveError

from .common import number_arg, report
from .common import plot_file, save_figure

__all__ = ["register", "stroke_id"]


#: The largest corner angle, degrees (a full reversal of the pen).
MAX_ANGLE = 180.0


def core_threshold(method: str, angle: float | None, threshold: float | None) -> float | None:
    """The core's threshold from ``--angle`` (multiscale, degrees) or ``--threshold`` (thesis, ``tr``)."""
    if angle is not None:
        if method == "thesis":
            raise CurveError("--angle is the multiscale corner angle; the thesis method takes --threshold TR (0..1)")
        if not 0.0 <= angle <= MAX_ANGLE:
            raise CurveError(f"--angle is a corner angle in degrees, 0 to {MAX_ANGLE:g}; got {angle:g}")
        return angle / 180.0
    if threshold is not None and method != "thesis":
        raise CurveError("the multiscale method takes --angle DEG (the corner angle in degrees, default 40); "
                         "--threshold is the thesis method's tr")
    return threshold


def _segment_file(path: Path, method: str, threshold: float | None):
    from sketchwb_core.bspline import BSplineCurve
    from sketchwb_core.points_io import load_curve_or_points
    from sketchwb_core.segmentation import segment, segment_stroke

    obj = load_curve_or_points(path)
    if isinstance(obj, BSplineCurve):
        return segment(obj, method, threshold)
    if obj.xy.shape[1] != 2:
        raise CurveError(f"{path}: segmentation takes plane points (x, y); this file has {obj.xy.shape[1]} coordinates")
    return segment_stroke(obj.xy, obj.t, method, threshold)


def _run(args: argparse.Namespace) -> int:
    if (args.input is None) == (args.jsonl is None):
        raise CurveError("give either a curve or points file, or --jsonl STROKES.jsonl (not both)")
    if args.jsonl is not None:
        if args.plot is not None:
            raise CurveError("--plot draws one curve or stroke; it does not take --jsonl")
        return _run_jsonl(args)
    seg = _segment_file(args.input, args.method, core_threshold(args.method, args.angle, args.threshold))
    if args.plot is not None:
        plot_segmentation(seg, args.plot)
    where = ", ".join(f"{p:.4g}" for p in seg.params) or "none"
    report(
        args,
        seg.to_dict(),
        f"{len(seg.params)} feature points at t = {where} (method {seg.method}, {_shown(seg)}; "
        f"baseline level {seg.baseline_level}, {seg.curvature_changes} curvature changes)"
        + (f"; plot written to {args.plot}" if args.plot is not None else ""),
    )
    return 0


def _run_jsonl(args: argparse.Namespace) -> int:
    from sketchwb_core.segmentation import segment_stroke

    from .stroke_lines import run_stroke_lines

    threshold = core_threshold(args.method, args.angle, args.threshold)

    def one(stroke) -> dict:
        if stroke.xy.shape[1] != 2:
            raise CurveError(f"segmentation takes plane points [x, y] or [x, y, t]; got {stroke.xy.shape[1]} coordinates")
        return segment_stroke(stroke.xy, stroke.t, args.method, threshold).to_dict()

    return run_stroke_lines(args.jsonl, one, "segment")


def _shown(seg) -> str:
    """The threshold in the unit the user gives it: degrees (multiscale) or ``tr`` (thesis)."""
    if seg.method == "thesis":
        return f"threshold {seg.threshold:.3g}"
    return f"corner angle {180.0 * seg.threshold:.3g} degrees"


def plot_segmentation(seg, path: Path) -> None:
    """Draw ``seg`` as the thesis's figures 4.10 and 4.11 into a PNG file."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from sketchwb_core.multires import Multiresolution

    mr = Multiresolution.of_curve(seg.curve).multires
    u = seg.graph_params
    X = seg.curve(u)
    B = mr.curve(seg.baseline_level, "C0")(u) if mr.finest > 0 else X
    rows = 2 if seg.strength is not None else 1
    fig = plt.figure(figsize=(11, 4.2 * rows))
    ax = fig.add_subplot(1, 2, 1)
    ax.plot(X[:, 0], X[:, 1], "k-", lw=1.2, label="curve")
    ax.plot(B[:, 0], B[:, 1], "r-", lw=1.0, label=f"baseline (level {seg.baseline_level}, C0)")
    if len(seg.params):
        ax.plot(seg.points[:, 0], seg.points[:, 1], "o", color="tab:green", ms=7, label="feature points")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{len(seg.params)} feature points ({seg.method})")
    ax.legend(loc="best", fontsize=8)
    g = fig.add_subplot(rows, 2, 2)
    g.plot(u, seg.graph, "b-", lw=1.0)
    g.axhline(seg.graph_threshold, color="r", lw=1.0)
    g.set_ylim(-0.02, 1.05)
    g.set_xlabel("t")
    g.set_title(f"normalised distance to the baseline, threshold {seg.graph_threshold:.2f}")
    if seg.method == "thesis" and len(seg.params):
        g.plot(seg.params, np.interp(seg.params, u, seg.graph), "o", color="tab:green")
    if seg.strength is not None:
        h = fig.add_subplot(rows, 2, 4)
        h.plot(u, seg.strength, "b-", lw=1.0)
        h.axhline(seg.threshold, color="r", lw=1.0)
        if len(seg.params):
            h.plot(seg.params, np.interp(seg.params, u, seg.strength), "o", color="tab:green")
        h.set_ylim(-0.02, 1.05)
        h.set_xlabel("t")
        h.set_title(f"turning excess / 180 degrees (multiscale), threshold {seg.threshold:.3f}")
    fig.tight_layout()
    try:
        save_figure(fig, path, dpi=100)
    finally:
        plt.close(fig)


def register(subparsers: Any) -> None:
    """Add the ``segment`` sub-command."""
    p = subparsers.add_parser(
        "segment",
        help="propose feature points on a curve or a stroke (multi-level segmentation)",
        description="Propose segmentation (feature) points of a curve or a pen stroke (thesis 4.6).",
    )
    p.add_argument("input", nargs="?", type=Path, default=None, metavar="CURVE_OR_POINTS",
                   help="curve JSON, or points (CSV, JSON, JSON lines)")
    p.add_argument("--jsonl", type=Path, default=None, metavar="STROKES.jsonl",
                   help="segment every stroke of a JSON lines file: one JSON object a line out, with its "
                        "file line number and id; a bad line gives {\"line\": N, \"error\": ...} and the "
                        "run goes on; exit status 0 if every line worked, 2 if any failed")
    p.add_argument("--method", default="multiscale", choices=["multiscale", "thesis"],
                   help="multiscale (default) or thesis (the rule of thesis 4.6)")
    p.add_argument("--angle", type=number_arg("--angle"), default=None, metavar="DEG",
                   help="multiscale: the corner angle in degrees, 0 to 180 (default 40)")
    p.add_argument("--threshold", type=number_arg("--threshold"), default=None, metavar="TR",
                   help="thesis: the threshold tr on the normalised distance graph, 0..1")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", type=plot_file("--plot"), default=None, metavar="FILE.png",
                   help="draw the curve, baseline, points and the distance graph")
    p.set_defaults(func=_run)
