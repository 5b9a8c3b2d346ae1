"""``sketchwb optimal-knots``: L1-best linear splines with free knots (thesis 2.2-2.5).

::

    sketchwb optimal-knots --function "x**3 + x**2" --interval 0 1 --knots N
                           [--method auto|ks|hamideh|nonconvex] [--start-knots U1 ... UN]
                           [--max-iter K] [--xtol X] [--max-seconds S] [--progress]
                           [--json] [--plot FILE.png]
    sketchwb optimal-knots --curve "t*cos(t)" "t*sin(t)" --interval 0 2*pi --knots N ...
    sketchwb optimal-knots --bspline CURVE.json --knots N [-o OUT.json] ...

``N`` is the number of interior knots, ``1 <= N <= 1000000`` and within the
memory estimate of :func:`sketchwb_core.optimal_knots.check_size` (refused up
front otherwise, with the estimate and the limits).  Formulas use the safe
expression language of :mod:`sketchwb_core.expr` (``x`` for functions, ``t``
for curves); the interval ends may be constant formulas (``2*pi``), finite,
``A < B``.  A function or coordinate that is not finite or unbounded on the
interval (``tan(x)`` across ``pi/2``) is refused, naming where.  ``--xtol X``
is a relative knot move in ``[0, 0.5]``; ``--max-iter K`` a whole number
``>= 1`` (Newton steps or sweeps for functions, residual evaluations for
curves and B-splines).

``--max-seconds S`` (``S > 0``, default 120) bounds the time: no step is
started that would end past it, the best knots so far are reported with
``"stopped"`` saying so (``converged`` is then false) and a ``sketchwb:
warning:`` line; a size whose least work is estimated above ``S`` is refused
up front.  ``--progress`` reports the iterations on standard error (the
default when it is a terminal).

``--json`` prints ``{"knots": [all knots, ends included], "values": [...],
"l1_error": ..., "iterations": ..., "converged": ..., "method": ...,
"resnorm": ..., "stopped": null or why}``; for a function also
``"asymptotic_l1_error"``, the limit :math:`(\\int |f''|^{1/3})^3 / (32 n^2)`.
``--bspline`` approximates a cubic B-spline curve through its second
derivative (2.5) and writes the new curve with ``-o``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Optional

from sketchwb_core.bspline import CurveError

from .common import add_budget_options, end_progress, progress_printer, report, warnings_as_lines
from .common import output_file, plot_file, save_figure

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


def _check_numbers(args: argparse.Namespace) -> None:
    """The ranges of ``--xtol`` and ``--max-iter``, checked before any work."""
    from sketchwb_core.checks import real_number, whole_number

    if args.xtol is not None:
        args.xtol = real_number(args.xtol, "--xtol", minimum=0.0, maximum=0.5)
    if args.max_iter is not None:
        args.max_iter = whole_number(args.max_iter, "--max-iter", minimum=1)


def _run(args: argparse.Namespace) -> int:
    _check_numbers(args)
    progress = progress_printer(args, "optimal-knots")
    try:
        with warnings_as_lines():
            return _compute(args, progress)
    finally:
        if progress is not None:
            end_progress(args)


def _compute(args: argparse.Namespace, progress: Any) -> int:
    from sketchwb_core.expr import parse_expression

    n, start = _knot_args(args)
    budget = {"max_seconds": args.max_seconds, "progress": progress}
    if args.bspline is not None:
        return _run_bspline(args, n, start, budget)
    if args.output is not None:
        raise CurveError("-o/--output is for --bspline (the new curve); use --json for the knots")
    a, b = _interval(args, True)
    if args.function is not None:
        from sketchwb_core.l1_linear import asymptotic_l1_error
        from sketchwb_core.optimal_knots import optimal_knots

        f = parse_expression(args.function, "x")
        df, d2f = f.derivative(), f.derivative(2)
        res = optimal_knots(
            f, a, b, n, method=args.method, knots=start, df=df, d2f=d2f, xtol=args.xtol, max_iter=args.max_iter,
            **budget,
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
        res = curve_knots(comps, a, b, n, knots=start, derivs=[c.derivative() for c in comps], **kw, **budget)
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
    if res.stopped:
        lines.append(f"stopped: {res.stopped} (the best knots so far)")
    report(args, summary, "\n".join(lines))
    return 0


def _run_bspline(args: argparse.Namespace, n: Optional[int], start: Optional[list[float]], budget: dict) -> int:
    from sketchwb_core.optimal_knots import optimal_cubic
    from sketchwb_core.points_io import read_curve, write_curve

    if args.method not in ("auto", None):
        raise CurveError("--method applies to --function; B-spline curves use least squares on C'' (2.4.1)")
    curve = read_curve(args.bspline)
    if args.interval is not None:
        a, b = _interval(args, False)
        if (a, b) != curve.domain:
            raise CurveError(f"--interval {a:g} {b:g} differs from the curve's domain {curve.domain}; leave it out")
    kw: dict[str, Any] = {} if args.xtol is None else {"xtol": args.xtol}
    if args.max_iter is not None:
        kw["max_nfev"] = args.max_iter
    fit = optimal_cubic(curve, n, knots=start, **kw, **budget)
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
        + (f"; written to {args.output}" if args.output else "")
        + (f"\nstopped: {fit.stopped} (the best knots so far)" if fit.stopped else ""),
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
    try:
        save_figure(fig, path, dpi=120)
    finally:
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
    try:
        save_figure(fig, path, dpi=120)
    finally:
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
    p.add_argument("--interval", nargs=2, metavar=("A", "B"),
                   help="the interval, finite with A < B (numbers or constants: 2*pi)")
    p.add_argument("--knots", type=int, metavar="N",
                   help="number of interior knots (1 <= N <= 1000000, and within the memory estimate)")
    p.add_argument("--start-knots", nargs="+", metavar="U", help="interior start knots (default: uniform)")
    p.add_argument(
        "--method", default="auto", choices=("auto", "ks", "hamideh", "nonconvex"),
        help="for --function: ks (Newton on 2.2.4), hamideh (2.2.6), nonconvex (2.3); default %(default)s",
    )
    p.add_argument(
        "--max-iter", type=int, default=None,
        help="iteration limit, >= 1 (functions: Newton steps or sweeps; curves and B-splines: residual "
        "evaluations)",
    )
    p.add_argument("--xtol", type=float, default=None,
                   help="stop when no knot moves more than XTOL*(b-a), 0 <= XTOL <= 0.5")
    p.add_argument("-o", "--output", type=output_file("-o/--output"), default=None,
                   help="with --bspline: the new curve (JSON)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", type=plot_file("--plot"), default=None, metavar="FILE.png",
                   help="draw the result (.png, .svg or .pdf)")
    add_budget_options(p)
    p.set_defaults(func=_run)
