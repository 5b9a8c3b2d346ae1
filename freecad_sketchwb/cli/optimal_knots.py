"""``sketchwb optimal-knots``: L1-best linear splines with free knots (thesis 2.2-2.5).

::

    sketchwb optimal-knots --function "x**3 + x**2" --interval 0 1 --knots N
                           [--method auto|ks|hamideh|nonconvex] [--start-knots U1 ... UN]
                           [--max-iter K] [--xtol X] [--json] [--plot FILE.png]
    sketchwb optimal-knots --curve "t*cos(t)" "t*sin(t)" --interval 0 2*pi --knots N ...
    sketchwb optimal-knots --bspline CURVE.json --knots N [-o OUT.json] ...

``N`` is the number of interior knots.  Formulas use the safe expression
language of :mod:`sketchwb_core.expr` (``x`` for functions, ``t`` for curves); the
interval ends may be constant formulas (``2*pi``).  ``--json`` prints
``{"knots": [all knots, ends included], "values": [...], "l1_error": ...,
"iterations": ..., "converged": ..., "method": ..., "resnorm": ...}``; for a
function also ``"asymptotic_l1_error"``, the limit
:math:`(\\int |f''|^{1/3})^3 / (32 n^2)`.  ``--bspline`` approximates a cubic
B-spline curve through its second derivative (2.5) and writes the new curve
with ``-o``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Optional

from sketchwb_core.bspline import CurveError

from .common import report

__all__ = ["register"]


def _number(text: str, what: str) -> float:
    from sketchwb_core.expr import parse_expression

    expr = parse_expression(text, "x")
    if not expr.is_constant:
        raise CurveError(f"{what} must be a number or a constant formula, got {text!r}")
    return float(expr(0.0))


def _interval(args: argparse.Namespace, required: bool) -> Optional[tuple[float, float]]:
    if args.interval is None:
        if required:
            raise CurveError("--interval A B is required with --function and --curve")
        return None
    a, b = (_number(t, "--interval") for t in args.interval)
    from sketchwb_core.real_function import check_interval

    return check_interval(a, b)


def _knot_args(args: argparse.Namespace) -> tuple[Optional[int], Optional[list[float]]]:
    if args.knots is None and args.start_knots is None:
        raise CurveError("give the number of interior knots with --knots N (or start knots with --start-knots)")
    start = None if args.start_knots is None else [_number(t, "--start-knots") for t in args.start_knots]
    return args.knots, start


def _run(args: argparse.Namespace) -> int:
    from sketchwb_core.expr import parse_expression

    n, start = _knot_args(args)
    if args.bspline is not None:
        return _run_bspline(args, n, start)
    if args.output is not None:
        raise CurveError("-o/--output is for --bspline (the new curve); use --json for the knots")
    a, b = _interval(args, True)
    if args.function is not None:
        from sketchwb_core.l1_linear import asymptotic_l1_error
        from sketchwb_core.optimal_knots import optimal_knots

        f = parse_expression(args.function, "x")
        df, d2f = f.derivative(), f.derivative(2)
        res = optimal_knots(
            f, a, b, n, method=args.method, knots=start, df=df, d2f=d2f, xtol=args.xtol, max_iter=args.max_iter
        )
        summary = res.to_dict()
        try:
            summary["asymptotic_l1_error"] = asymptotic_l1_error(f, a, b, res.knots.size - 1, d2f=d2f)
        except CurveError:
            summary["asymptotic_l1_error"] = None
        title = f"f(x) = {args.function}"
        funcs: Any = f
    else:
        from sketchwb_core.optimal_knots import curve_knots

        if args.method not in ("auto", None):
            raise CurveError("--method applies to --function; curves use least squares (2.4.1)")
        if not 1 <= len(args.curve) <= 3:
            raise CurveError(f"--curve takes 2 (or 3) coordinate formulas in t, got {len(args.curve)}")
        comps = [parse_expression(c, "t") for c in args.curve]
        kw: dict[str, Any] = {} if args.xtol is None else {"xtol": args.xtol}
        if args.max_iter is not None:
            kw["max_nfev"] = args.max_iter
        res = curve_knots(comps, a, b, n, knots=start, derivs=[c.derivative() for c in comps], **kw)
        summary = res.to_dict()
        title = "C(t) = (" + ", ".join(args.curve) + ")"
        funcs = comps
    if args.plot is not None:
        _plot(args.plot, funcs, res, title)
        summary["plot"] = str(args.plot)
    state = "converged" if res.converged else "NOT converged"
    lines = [
        f"{res.method}: {res.n_interior} interior knots, {res.iterations} iterations ({state})",
        "knots: " + " ".join(f"{k:.10g}" for k in res.knots),
        f"L1 error: {res.l1_error:.6g}" + (f"  (resnorm {res.resnorm:.3g})" if res.values.ndim == 2 else ""),
    ]
    if res.note:
        lines.append(f"note: {res.note}")
    report(args, summary, "\n".join(lines))
    return 0


def _run_bspline(args: argparse.Namespace, n: Optional[int], start: Optional[list[float]]) -> int:
    from sketchwb_core.optimal_knots import optimal_cubic
    from sketchwb_core.points_io import read_curve, write_curve

    if args.method not in ("auto", None):
        raise CurveError("--method applies to --function; B-spline curves use least squares on C'' (2.4.1)")
    if args.max_iter is not None:
        raise CurveError("--max-iter applies to --function and --curve")
    curve = read_curve(args.bspline)
    if args.interval is not None:
        a, b = _interval(args, False)
        if (a, b) != curve.domain:
            raise CurveError(f"--interval {a:g} {b:g} differs from the curve's domain {curve.domain}; leave it out")
    kw = {} if args.xtol is None else {"xtol": args.xtol}
    fit = optimal_cubic(curve, n, knots=start, **kw)
    summary = fit.to_dict()
    if args.output is not None:
        write_curve(fit.curve, args.output)
        summary["output"] = str(args.output)
    if args.plot is not None:
        _plot_bspline(args.plot, curve, fit)
        summary["plot"] = str(args.plot)
    report(
        args,
        summary,
        f"cubic with {fit.knots.size - 2} optimal interior knots: L1 distance {fit.l1_error:.6g} "
        f"(bound (b-a)^2/8 ||C''-S''|| = {fit.bound:.4g})"
        + (f"; written to {args.output}" if args.output else ""),
    )
    return 0


def _figure():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _plot(path: Path, funcs: Any, res: Any, title: str) -> None:
    import numpy as np

    plt = _figure()
    a, b = res.knots[0], res.knots[-1]
    x = np.linspace(a, b, 1000)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if res.values.ndim == 1:
        ax.plot(x, funcs(x), "k-", lw=1.2, label="f(x)")
        ax.plot(res.knots, res.values, "r.-", lw=1.0, label="L1-best linear spline")
        for k in res.knots[1:-1]:
            ax.axvline(k, color="0.8", lw=0.6, zorder=0)
    else:
        pts = np.column_stack([c(x) for c in funcs])
        ax.plot(pts[:, 0], pts[:, 1], "k-", lw=1.2, label="C(t)")
        ax.plot(res.values[:, 0], res.values[:, 1], "r.-", lw=1.0, label="linear spline")
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{title}: {res.n_interior} knots, L1 error {res.l1_error:.3g}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _plot_bspline(path: Path, curve: Any, fit: Any) -> None:
    import numpy as np

    plt = _figure()
    a, b = curve.domain
    t = np.linspace(a, b, 1000)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    p, q = curve(t), fit.curve(t)
    ax.plot(p[:, 0], p[:, 1], "k-", lw=1.2, label="input cubic")
    ax.plot(q[:, 0], q[:, 1], "r--", lw=1.0, label="optimal-knot cubic")
    kp = fit.curve(fit.knots)
    ax.plot(kp[:, 0], kp[:, 1], "r.", ms=6)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{fit.knots.size - 2} interior knots, L1 distance {fit.l1_error:.3g}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def register(subparsers: Any) -> None:
    """Add the ``optimal-knots`` sub-command."""
    p = subparsers.add_parser(
        "optimal-knots",
        help="L1-best linear spline with free knots of a function, plane curve or cubic B-spline",
        description=(
            "Optimal knots (thesis 2.2-2.5): the L1-best continuous linear spline with N free interior "
            "knots of f(x) (Kioustelidis-Spyropoulos / Hamideh / inflection rule), of a plane curve "
            "(least squares 2.4.1), or of C'' of a cubic B-spline, integrated twice."
        ),
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--function", metavar="EXPR", help="f(x), e.g. \"x**3 + x**2\"")
    src.add_argument("--curve", nargs="+", metavar="EXPR", help="coordinates in t, e.g. \"t*cos(t)\" \"t*sin(t)\"")
    src.add_argument("--bspline", type=Path, metavar="CURVE.json", help="a cubic B-spline curve file")
    p.add_argument("--interval", nargs=2, metavar=("A", "B"), help="the interval (numbers or constants: 2*pi)")
    p.add_argument("--knots", type=int, metavar="N", help="number of interior knots (N >= 1)")
    p.add_argument("--start-knots", nargs="+", metavar="U", help="interior start knots (default: uniform)")
    p.add_argument(
        "--method", default="auto", choices=("auto", "ks", "hamideh", "nonconvex"),
        help="for --function: ks (Newton on 2.2.4), hamideh (2.2.6), nonconvex (2.3); default %(default)s",
    )
    p.add_argument(
        "--max-iter", type=int, default=None,
        help="iteration limit (functions: Newton steps or sweeps; curves: residual evaluations)",
    )
    p.add_argument("--xtol", type=float, default=None, help="stop when no knot moves more than XTOL*(b-a)")
    p.add_argument("-o", "--output", type=Path, default=None, help="with --bspline: the new curve (JSON)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png", help="draw the result")
    p.set_defaults(func=_run)
