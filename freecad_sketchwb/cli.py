"""The ``sketchwb`` command line.

Commands::

    sketchwb demo [-o DIR]
    sketchwb fit POINTS [--level J] [--filter [STRENGTH]] -o CURVE.json [--json]
    sketchwb smooth CURVE --level L [--continuity none|C0|C1|C2] -o OUT.json [--json]

Errors in the input are reported in one line (``sketchwb: error: ...``) with
exit status 2; no output file is written then.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Sequence

from core.bspline import CurveError

__all__ = ["main", "build_parser", "COMMAND_MODULES"]

#: Modules that add more commands: each defines ``register(subparsers)``, which
#: adds its sub-parser and sets ``func`` (an ``args -> exit status`` function).
#: They must import nothing heavy (OCP, matplotlib) at module level.  A module
#: that is not there (yet) is left out.
COMMAND_MODULES = (
    "freecad_sketchwb.cmd_segment",
    "freecad_sketchwb.cmd_optimal_knots",
    "freecad_sketchwb.cmd_remove_knots",
    "freecad_sketchwb.cmd_batch",
)


def _cmd_demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    run_demo(args.output)
    return 0


def _cmd_fit(args: argparse.Namespace) -> int:
    from core.fitting import fit_stroke
    from core.points_io import read_points, write_curve
    from core.smoothing import tremor_filter

    stroke = read_points(args.points)
    fit = fit_stroke(stroke.xy, level=args.level)
    curve, level = fit.curve, float(fit.level)
    if args.filter is not None:
        strength = None if args.filter == "auto" else _real(args.filter, "--filter")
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
    _report(args, summary, f"fitted {summary['points']} points: {curve.n_poles} poles (level {level:g}), "
            f"rms residual {fit.rms:.3g}, written to {args.output}")
    return 0


def _cmd_smooth(args: argparse.Namespace) -> int:
    from core.points_io import read_curve, write_curve
    from core.smoothing import smooth

    src = read_curve(args.curve)
    res = smooth(src, args.level, args.continuity)
    write_curve(res.curve, args.output)
    summary = res.summary(src)
    summary["output"] = str(args.output)
    note = f" (input refitted first, deviation {res.refit_deviation:.3g})" if res.refit_deviation > 0 else ""
    _report(args, summary, f"smoothed at level {res.level:g} with {res.continuity}: {src.n_poles} -> "
            f"{res.curve.n_poles} poles, max deviation {res.deviation:.4g}{note}; written to {args.output}")
    return 0


def number_arg(option: str):
    """An argparse ``type``: a float, or a usage error naming ``option``."""

    def parse(text: str) -> float:
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} takes a number, got {text!r}") from None

    return parse


def _real(text: str, what: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise CurveError(f"{what} takes a number or 'auto', got {text!r}") from None


def _report(args: argparse.Namespace, summary: dict, line: str) -> None:
    if args.json:
        print(json.dumps(summary))
    else:
        print(line)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sketchwb",
        description="Turn rough curves into clean CAD curves (multiresolution fitting and smoothing).",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    d = sub.add_parser("demo", help="run the main job on a bundled synthetic car profile")
    d.add_argument("-o", "--output", default="sketchwb-demo", help="output folder (default: %(default)s)")
    d.set_defaults(func=_cmd_demo)

    f = sub.add_parser("fit", help="fit points (CSV, JSON, JSON lines) with a uniform cubic B-spline")
    f.add_argument("points", type=Path)
    f.add_argument("--level", type=int, default=None, help="level j: 2**j + 3 poles (default: from the point count)")
    f.add_argument(
        "--filter",
        nargs="?",
        const="auto",
        default=None,
        metavar="STRENGTH",
        help="apply the tremor filter (strength in levels; default: chosen from the stroke)",
    )
    f.add_argument("-o", "--output", type=Path, required=True, help="curve JSON to write")
    f.add_argument("--json", action="store_true", help="print a JSON summary")
    f.set_defaults(func=_cmd_fit)

    s = sub.add_parser("smooth", help="smooth a curve at a real (fractional) level")
    s.add_argument("curve", type=Path, help="curve JSON")
    s.add_argument("--level", type=float, required=True, help="real level L; output on the knots of level ceil(L)")
    s.add_argument("--continuity", default="none", help="none, C0, C1 or C2 (default: %(default)s)")
    s.add_argument("-o", "--output", type=Path, required=True, help="curve JSON to write")
    s.add_argument("--json", action="store_true", help="print a JSON summary")
    s.set_defaults(func=_cmd_smooth)

    import importlib

    for name in COMMAND_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as err:
            if err.name == name:
                continue
            raise
        mod.register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CurveError as err:
        print(f"sketchwb: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # pragma: no cover
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
