"""Chapter 3 of the thesis, reproduced: optimal knots for its test functions.

Run from the checkout::

    .venv/bin/python benchmarks/report_optimal_knots.py              # full report, ~1-2 minutes
    .venv/bin/python benchmarks/report_optimal_knots.py --quick      # smoke run, under 30 s
    .venv/bin/python benchmarks/report_optimal_knots.py -o DIR       # figures to DIR

Prints tables (stdout) and writes PNG figures (to ``-o``, default
``./optimal-knots-report``):

* Tables 3.1 / 3.2: x^3 + x^2 on [0, 1], two interior knots, from the uniform
  start [0, 1/3, 2/3, 1] and from [0, 0.35, 0.7, 1]: every Newton step of the
  Kioustelidis-Spyropoulos system (2.2.4) and the first Hamideh steps (2.2.6).
* Table 3.3: the not convex x^4 - x^2 - 1 on [0, 1] by the inflection rule
  (2.3), from [0, 1/3, 2/3, 1] and from [0, 0.2, 0.5, 1].
* Table 3.4: the spiral r = theta, theta in [0, 2 pi]: residual norm of
  (2.4.1) as the knots grow.
* Table 3.5: interior knots needed for an L1 error of 1e-4, per test function,
  beside uniform knots (with their own L1-best values).
* Asymptotics: error / ((int |f''|^(1/3))^3 / (32 n^2)) -> 1, and the gain
  over uniform knots; Newton vs Hamideh iteration counts.
* Rotation invariance (figures 3.6-3.8): knots of the curve and of its
  rotation by pi/2 about a point, and the values.
* Cubic B-splines (2.5): an interpolating cubic of the spiral approximated
  with N optimal knots; distance, and the bound (b - a)^2/8 ||C'' - S''||.

The thesis's numbers were lost in the PDF extraction, so the tables give ours
only.  Nothing here is asserted.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
for p in (str(ROOT), str(HERE)):
    if p not in sys.path:
        sys.path.insert(0, p)

from _timing import print_table  # noqa: E402

from sketchwb_core.bspline import BSplineCurve  # noqa: E402
from sketchwb_core.l1_error import best_values, quarter_lines  # noqa: E402
from sketchwb_core.l1_linear import asymptotic_l1_error, hamideh_knots, ks_knots, nonconvex_knots  # noqa: E402
from sketchwb_core.optimal_knots import curve_knots, curve_l1_error, integrate_twice, optimal_cubic, optimal_knots  # noqa: E402

TOL_35 = 1e-4


def cubic(x):
    return x**3 + x**2


def d2_cubic(x):
    return 6 * x + 2


def quartic(x):
    return x**4 - x**2 - 1


def d2_quartic(x):
    return 12 * x**2 - 2


def cos3(x):
    return np.cos(x) ** 3


def d2_cos3(x):
    c, s = np.cos(x), np.sin(x)
    return 6 * c * s**2 - 3 * c**3


SPIRAL = [lambda t: t * np.cos(t), lambda t: t * np.sin(t)]
SPIRAL_D = [lambda t: np.cos(t) - t * np.sin(t), lambda t: np.sin(t) + t * np.cos(t)]
FUNCTIONS = [
    ("x^3 + x^2", cubic, d2_cubic, 0.0, 1.0),
    ("cosh(x)", np.cosh, np.cosh, -3.0, 3.0),
    ("x^4 - x^2 - 1", quartic, d2_quartic, 0.0, 1.0),
    ("cos^3(x)", cos3, d2_cos3, 0.0, math.pi),
]


def g(x: float) -> str:
    return f"{x:.6g}"


def e(x: float) -> str:
    return f"{x:.3e}"


# ------------------------------------------------------------------ tables
def table_convergence(title: str, start: list[float], hamideh_rows: int) -> None:
    k = ks_knots(cubic, 0.0, 1.0, knots=start)
    h = hamideh_knots(cubic, 0.0, 1.0, knots=start)
    rows = []
    for it, (u, err, step) in enumerate(zip(k.history_knots, k.history_error, k.history_step)):
        rows.append(["ks", it, g(u[1]), g(u[2]), "-" if it == 0 else e(step), e(err)])
    picks = list(range(min(hamideh_rows, h.iterations + 1)))
    if h.iterations not in picks:
        picks.append(h.iterations)
    for it in picks:
        u = h.history_knots[it]
        rows.append(["hamideh", it, g(u[1]), g(u[2]), "-" if it == 0 else e(h.history_step[it]), e(h.history_error[it])])
    print_table(
        title,
        ["method", "iter", "u1", "u2", "toll (max move)", "E(u) (lines)"],
        rows,
        [
            f"ks: {k.iterations} Newton steps, hamideh: {h.iterations} sweeps to a move below 1e-12;"
            f" final L1 error {e(k.l1_error)} (both)",
            "E(u): L1 error of the best (quarter-point) line on each piece; it equals the spline's error at the end",
        ],
    )


def table_nonconvex() -> None:
    rows = []
    for label, start in (("(a) uniform", None), ("(b) [0, .2, .5, 1]", [0.2, 0.5])):
        r = nonconvex_knots(quartic, 0.0, 1.0, 2, knots=start, d2f=d2_quartic, accelerate=False)
        fast = nonconvex_knots(quartic, 0.0, 1.0, 2, knots=start, d2f=d2_quartic)
        picks = sorted(set(list(range(min(6, r.iterations + 1))) + [r.iterations]))
        for it in picks:
            u = r.history_knots[it]
            rows.append([label if it == 0 else "", it, g(u[1]), g(u[2]), "-" if it == 0 else e(r.history_step[it])])
        u0 = np.linspace(0, 1, 4) if start is None else np.r_[0.0, start, 1.0]
        _, e0 = best_values(quartic, u0)
        rows.append(["", "L1", "", "", f"{e(r.l1_error)} (start knots: {e(e0)})"])
        rows.append(["", "accel.", g(fast.knots[1]), g(fast.knots[2]), f"{fast.iterations} sweeps with Newton"])
    print_table(
        "Table 3.3 - not convex x^4 - x^2 - 1 on [0, 1], 2 interior knots, inflection rule (2.3)",
        ["start", "iter", "u1", "u2", "toll"],
        rows,
        [
            f"inflection point 1/sqrt(6) = {1 / math.sqrt(6):.6g}; the values are the L1-best ones on the final knots",
            "sweeps of the thesis's rule; 'accel.': the same fixed point with Newton steps once the rules settle",
        ],
    )


def table_spiral(ns: list[int]) -> None:
    rows = []
    for n in ns:
        r = curve_knots(SPIRAL, 0.0, 2 * math.pi, n, derivs=SPIRAL_D)
        rows.append([n, e(r.resnorm), e(r.l1_error), r.iterations])
    print_table(
        "Table 3.4 - spiral r = theta, theta in [0, 2 pi]: residual of (2.4.1) at the optimum",
        ["interior knots", "resnorm", "L1 error int |C - S|", "evaluations"],
        rows,
        ["resnorm = sum of squared jumps of both coordinates (MATLAB lsqnonlin's resnorm)"],
    )


def needed_knots(err_of, tol: float, guess: int, cap: int) -> tuple[int, float]:
    """Smallest N with err_of(N) <= tol, by doubling from a guess and bisection
    (errors are taken as decreasing in N, which holds for these cases)."""
    cache: dict[int, float] = {}

    def err(n: int) -> float:
        if n not in cache:
            cache[n] = err_of(n)
        return cache[n]

    hi = max(1, guess)
    while hi < cap and err(hi) > tol:
        hi = min(cap, 2 * hi)
    lo = max(1, hi // 2) - 1  # err(lo) > tol assumed (lo = 0: none)
    while lo >= 1 and err(lo) <= tol:
        hi, lo = lo, max(1, lo // 2) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if err(mid) <= tol:
            hi = mid
        else:
            lo = mid
    return hi, err(hi)


def asymptotic_guess(f, d2f, a, b, tol):
    n = math.sqrt(asymptotic_l1_error(f, a, b, 1, d2f=d2f) / tol)
    return max(1, int(n) - 1)


def table_35(quick: bool) -> None:
    rows = []
    for name, f, d2f, a, b in FUNCTIONS:
        guess = asymptotic_guess(f, d2f, a, b, TOL_35)

        def opt(n, f=f, d2f=d2f, a=a, b=b):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return optimal_knots(f, a, b, n, d2f=d2f).l1_error

        n_opt, e_opt = needed_knots(opt, TOL_35, guess, 2000)
        if quick:
            n_uni, e_uni = "-", math.nan
        else:
            n_uni, e_uni = needed_knots(
                lambda n, f=f, a=a, b=b: best_values(f, np.linspace(a, b, n + 2))[1], TOL_35, n_opt, 4000
            )
        rows.append([name, n_opt, e(e_opt), n_uni, "-" if quick else e(e_uni)])

    def sp(n):
        return curve_knots(SPIRAL, 0.0, 2 * math.pi, n, derivs=SPIRAL_D).l1_error

    # error ~ C / n^2: extrapolate from 40 knots for the first guess
    guess = max(1, int(41 * math.sqrt(sp(40) / TOL_35)) - 2)
    n_s, e_s = needed_knots(sp, TOL_35, guess, 4000)
    if quick:
        rows.append(["spiral r = theta", n_s, e(e_s), "-", "-"])
    else:
        def sp_uni(n):
            u = np.linspace(0.0, 2 * math.pi, n + 2)
            v = np.stack([quarter_lines(c, u).joined_values() for c in SPIRAL], axis=-1)
            return curve_l1_error(SPIRAL, u, v)

        n_su, e_su = needed_knots(sp_uni, TOL_35, n_s, 4000)
        rows.append(["spiral r = theta", n_s, e(e_s), n_su, e(e_su)])
    print_table(
        "Table 3.5 - interior knots needed for an L1 error of 1e-4",
        ["function", "optimal knots", "error", "uniform knots", "error (uniform)"],
        rows,
        [
            "uniform: the L1-best values on uniform knots (functions); for the spiral the mean of the quarter-point lines",
            "auto method: ks for the convex ones, the inflection rule for x^4 - x^2 - 1 and cos^3",
        ],
    )


def table_asymptotics(ns: list[int]) -> None:
    rows = []
    for name, f, d2f, a, b in FUNCTIONS[:2]:
        for n in ns:
            r = ks_knots(f, a, b, n)
            asym = asymptotic_l1_error(f, a, b, n + 1, d2f=d2f)
            _, e_uni = best_values(f, np.linspace(a, b, n + 2))
            rows.append([name if n == ns[0] else "", n, e(r.l1_error), e(asym), f"{r.l1_error / asym:.6f}", f"{e_uni / r.l1_error:.4f}"])
    print_table(
        "Asymptotics - error vs (int |f''|^(1/3))^3 / (32 n^2), n = N + 1 pieces",
        ["function", "N", "optimal error", "asymptotic", "ratio", "uniform / optimal"],
        rows,
        ["uniform: the L1-best continuous spline on uniform knots (convex optimisation over the values)"],
    )


def table_iterations(ns: list[int]) -> None:
    rows = []
    for n in ns:
        t0 = time.perf_counter()
        k = ks_knots(cubic, 0.0, 1.0, n)
        t1 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            h = hamideh_knots(cubic, 0.0, 1.0, n, record_error=False)
        t2 = time.perf_counter()
        rows.append([n, k.iterations, f"{(t1 - t0) * 1e3:.1f} ms", h.iterations, f"{(t2 - t1) * 1e3:.0f} ms",
                     e(float(np.max(np.abs(k.knots - h.knots)))), "yes" if h.converged else "no"])
    print_table(
        "Newton (ks) vs Hamideh: x^3 + x^2, uniform start, stop at a knot move below 1e-12",
        ["N", "ks steps", "ks time", "hamideh sweeps", "hamideh time", "max knot diff", "hamideh converged"],
        rows,
        ["Hamideh is a Jacobi iteration (2.2.9): linear convergence, slower as N grows (limit 20000 sweeps)"],
    )


def rotation_cases():
    return [
        ("3.6 convex x^3 + x^2", [lambda x: x, cubic], 0.0, 1.0, 4),
        ("3.7 not convex x^4 - x^2 - 1", [lambda x: x, quartic], 0.0, 1.0, 5),
        ("3.8 spiral", SPIRAL, 0.0, 2 * math.pi, 8),
    ]


def rotate(funcs, theta, centre):
    c, s = math.cos(theta), math.sin(theta)
    fx, fy = funcs
    return [
        lambda t: centre[0] + c * (fx(t) - centre[0]) - s * (fy(t) - centre[1]),
        lambda t: centre[1] + s * (fx(t) - centre[0]) + c * (fy(t) - centre[1]),
    ]


def rot_points(p, theta, centre):
    c, s = math.cos(theta), math.sin(theta)
    return (np.asarray(p) - centre) @ np.array([[c, -s], [s, c]]).T + centre


def table_rotation(outdir: Path | None):
    rows = []
    results = []
    for name, funcs, a, b, n in rotation_cases():
        centre = np.array([funcs[0](np.array(a)), funcs[1](np.array(a))], dtype=float)  # the curve's start
        r = curve_knots(funcs, a, b, n)
        q = curve_knots(rotate(funcs, math.pi / 2, centre), a, b, n)
        dk = float(np.max(np.abs(q.knots - r.knots)))
        dv = float(np.max(np.abs(q.values - rot_points(r.values, math.pi / 2, centre))))
        rows.append([name, n, e(dk), e(dv), e(r.l1_error), e(q.l1_error)])
        results.append((name, funcs, a, b, centre, r, q))
    print_table(
        "Rotation invariance (figures 3.6-3.8): rotation by pi/2 about the curve's start point",
        ["curve", "knots", "max knot diff", "max value diff", "L1 error", "L1 error (rotated)"],
        rows,
        ["functions are taken as graphs (x, f(x)); knots and values by the plane-curve method (2.4.1)"],
    )
    return results


def table_cubic(ns: list[int]) -> None:
    from scipy.interpolate import make_interp_spline

    tt = np.linspace(0, 2 * math.pi, 33)
    spl = make_interp_spline(tt, np.column_stack([tt * np.cos(tt), tt * np.sin(tt)]), k=3)
    C = BSplineCurve(3, spl.t, spl.c)
    a, b = C.domain
    D2 = C.derivative(2)
    rows = []
    for n in ns:
        fit = optimal_cubic(C, n)
        u = np.linspace(a, b, n + 2)
        comps = [lambda t, k=k: D2(t)[..., k] for k in range(2)]
        vals = np.stack([quarter_lines(c, u).joined_values() for c in comps], axis=-1)
        S = integrate_twice(u, vals, C(a), C(b))
        t = np.linspace(a, b, 20001)
        d = np.linalg.norm(C(t) - S(t), axis=1)
        uni = float(np.sum((d[1:] + d[:-1]) / 2 * np.diff(t)))
        rows.append([n, e(fit.l1_error), e(fit.bound), f"{fit.l1_error / fit.bound:.3f}", e(uni)])
    print_table(
        "Cubic B-splines (2.5): interpolating cubic of the spiral (30 spans) with N optimal knots",
        ["N", "int |C - S|", "bound (b-a)^2/8 int |C''-S''|", "error / bound", "same on uniform knots"],
        rows,
        ["S'' = optimal linear spline of C'' (2.4.1), integrated twice with S(a) = C(a), S(b) = C(b)"],
    )


# ------------------------------------------------------------------ figures
def figures(outdir: Path, rotation_results) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    written = []

    def save(fig, name):
        p = outdir / name
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)

    def function_plot(ax, f, a, b, r, title):
        x = np.linspace(a, b, 800)
        ax.plot(x, f(x), "k-", lw=1.2, label="f(x)")
        ax.plot(r.knots, r.values, "r.-", lw=1.0, label="delta(x)")
        for k in r.knots[1:-1]:
            ax.axvline(k, color="0.85", lw=0.6, zorder=0)
        ax.set_title(f"{title}: L1 error {r.l1_error:.3g}", fontsize=9)
        ax.legend(fontsize=8)

    fig, ax = plt.subplots(figsize=(6, 4))
    function_plot(ax, cubic, 0, 1, optimal_knots(cubic, 0, 1, 4), "Fig. 3.1 x^3 + x^2, four interior knots")
    save(fig, "fig3_1_convex.png")
    fig, ax = plt.subplots(figsize=(6, 4))
    function_plot(ax, np.cosh, -3, 3, optimal_knots(np.cosh, -3, 3, 6), "Fig. 3.2 catenary, six interior knots")
    save(fig, "fig3_2_catenary.png")
    fig, axs = plt.subplots(2, 1, figsize=(6, 7))
    for ax, n in zip(axs, (4, 10)):
        function_plot(ax, quartic, 0, 1, optimal_knots(quartic, 0, 1, n, d2f=d2_quartic),
                      f"Fig. 3.3 x^4 - x^2 - 1, {n} interior knots")
    save(fig, "fig3_3_not_convex.png")
    fig, ax = plt.subplots(figsize=(6, 4))
    function_plot(ax, cos3, 0, math.pi, optimal_knots(cos3, 0, math.pi, 8, d2f=d2_cos3),
                  "Fig. 3.4 cos^3(x), eight interior knots")
    save(fig, "fig3_4_cos3.png")

    r = curve_knots(SPIRAL, 0.0, 2 * math.pi, 12, derivs=SPIRAL_D)
    t = np.linspace(0, 2 * math.pi, 1500)
    P = np.column_stack([c(t) for c in SPIRAL])
    fig, axs = plt.subplots(1, 3, figsize=(12, 4))
    axs[0].plot(P[:, 0], P[:, 1], "k-")
    axs[0].set_title("Fig. 3.5 (a) spiral r = theta", fontsize=9)
    for ax in axs[1:]:
        ax.plot(P[:, 0], P[:, 1], "k-", lw=1.0)
        ax.plot(r.values[:, 0], r.values[:, 1], "r.-", lw=1.0)
    for ax in axs[:2]:
        ax.set_aspect("equal", adjustable="datalim")
    axs[2].set_aspect("equal", adjustable="box")
    axs[1].set_title(f"(b) twelve interior knots, L1 error {r.l1_error:.3g}", fontsize=9)
    axs[2].set_xlim(-1.2, 1.2)
    axs[2].set_ylim(-1.0, 2.2)
    axs[2].set_title("(c) zoom", fontsize=9)
    save(fig, "fig3_5_spiral.png")

    for name, funcs, a, b, centre, r0, q in rotation_results:
        t = np.linspace(a, b, 1000)
        P = np.column_stack([c(t) for c in funcs])
        Q = rot_points(P, math.pi / 2, centre)
        fig, axs = plt.subplots(1, 2, figsize=(10, 4.2))
        axs[0].plot(P[:, 0], P[:, 1], "k-", label="curve")
        axs[0].plot(Q[:, 0], Q[:, 1], "b-", label="rotated by pi/2")
        axs[0].plot(*centre, "k*", ms=12)
        axs[0].set_title(f"Fig. {name} (a)", fontsize=9)
        axs[1].plot(r0.values[:, 0], r0.values[:, 1], "r.-", label="approximation")
        axs[1].plot(q.values[:, 0], q.values[:, 1], "m.-", label="approximation of the rotated curve")
        back = rot_points(r0.values, math.pi / 2, centre)
        axs[1].plot(back[:, 0], back[:, 1], "k+", ms=10, label="rotated approximation")
        axs[1].plot(*centre, "k*", ms=12)
        axs[1].set_title(f"(b) {r0.n_interior} interior knots", fontsize=9)
        for ax in axs:
            ax.set_aspect("equal", adjustable="datalim")
            ax.legend(fontsize=7)
        save(fig, f"fig{name.split()[0].replace('.', '_')}_rotation.png")

    h = hamideh_knots(cubic, 0.0, 1.0, 8)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogy(h.history_error - h.history_error[-1] + 1e-18, "b-", label="Hamideh: E(u^k) - E*")
    ax.semilogy(np.r_[np.nan, h.history_step[1:]], "g--", label="Hamideh: knot move")
    k = ks_knots(cubic, 0.0, 1.0, 8)
    ax.semilogy(np.r_[np.nan, k.history_step[1:]], "r.-", label="Newton (ks): knot move")
    ax.set_xlabel("iteration")
    ax.set_title("x^3 + x^2, 8 interior knots: convergence", fontsize=9)
    ax.legend(fontsize=8)
    save(fig, "convergence_ks_vs_hamideh.png")
    return written


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="small cases only (under 30 s)")
    ap.add_argument("-o", "--output", type=Path, default=Path("optimal-knots-report"), help="folder for the figures")
    ap.add_argument("--no-figures", action="store_true", help="tables only")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    table_convergence("Table 3.1 - x^3 + x^2 on [0, 1], 2 interior knots, uniform start [0, 1/3, 2/3, 1]",
                      [1 / 3, 2 / 3], 8)
    table_convergence("Table 3.2 - x^3 + x^2 on [0, 1], 2 interior knots, start [0, 0.35, 0.7, 1]",
                      [0.35, 0.7], 8)
    table_nonconvex()
    table_spiral([4, 8, 12, 16] if args.quick else [4, 6, 8, 10, 12, 16, 20, 24, 32])
    table_35(args.quick)
    table_asymptotics([4, 16, 64] if args.quick else [2, 4, 8, 16, 32, 64, 128])
    table_iterations([2, 8, 16] if args.quick else [2, 4, 8, 16, 32, 64])
    rot = table_rotation(args.output)
    table_cubic([4, 8] if args.quick else [2, 4, 6, 8, 12, 16])
    if not args.no_figures:
        written = figures(args.output, rot)
        print()
        print(f"figures written to {args.output}/: " + ", ".join(p.name for p in written))
    print(f"\n(total {time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
