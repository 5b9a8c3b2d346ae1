"""``sketchwb optimal-knots``: JSON output checked against independent computations."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import fsolve, least_squares

from sketchwb_core.bspline import BSplineCurve, clamped_knots
from sketchwb_core.points_io import read_curve
from freecad_sketchwb.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys, *argv):
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def quarter(f, lo, hi):
    """Best L1 line on [lo, hi] for convex f: through the quarter points; returns its end values."""
    b1, b2 = (3 * lo + hi) / 4, (lo + 3 * hi) / 4
    return (3 * f(b1) - f(b2)) / 2, (3 * f(b2) - f(b1)) / 2


def ks_oracle(f, a, b, N):
    """Solve the thesis's system (2.2.4) with fsolve; values where the lines meet."""

    def eqs(k):
        u = np.concatenate([[a], k, [b]])
        q = lambda i, w: f((1 - w) * u[i - 1] + w * u[i])  # noqa: E731
        return [q(i, 0.25) - 3 * q(i, 0.75) + 3 * q(i + 1, 0.25) - q(i + 1, 0.75) for i in range(1, N + 1)]

    k = fsolve(eqs, np.linspace(a, b, N + 2)[1:-1], xtol=1e-12)
    u = np.concatenate([[a], k, [b]])
    ends = [quarter(f, u[i], u[i + 1]) for i in range(N + 1)]
    vals = [ends[0][0]] + [ends[i][1] for i in range(N)] + [ends[-1][1]]
    return u, np.array(vals)


def l1_quad(f, u, v):
    return sum(
        quad(lambda x: abs(f(x) - np.interp(x, u, v)), u[i], u[i + 1], limit=400, epsabs=1e-14, epsrel=1e-12)[0]
        for i in range(len(u) - 1)
    )


@pytest.mark.parametrize("method", ["auto", "ks", "hamideh"])
def test_function_json_matches_the_ks_system(capsys, method):
    d = run_json(capsys, "optimal-knots", "--function", "x**3 + x**2", "--interval", "0", "1", "--knots", "2",
                 "--method", method)
    f = lambda x: x**3 + x**2  # noqa: E731
    u, v = ks_oracle(f, 0.0, 1.0, 2)
    assert len(d["knots"]) == 4 and d["knots"][0] == 0.0 and d["knots"][-1] == 1.0
    assert np.allclose(d["knots"], u, atol=1e-10)
    assert np.allclose(d["values"], v, atol=1e-10)
    assert d["l1_error"] == pytest.approx(l1_quad(f, u, v), rel=1e-9)
    assert isinstance(d["iterations"], int) and d["iterations"] >= 1 and d["converged"] is True
    assert d["method"] == ("ks" if method == "auto" else method)
    # asymptotic value (1/(32 n^2)) (int |f''|^(1/3))^3 for n = 3 pieces, closed form
    c = ((16.0 - 2.0 ** (4.0 / 3.0)) / 8.0) ** 3
    assert d["asymptotic_l1_error"] == pytest.approx(c / (32 * 9), rel=1e-8)


def test_catenary_with_constant_formulas_and_start_knots(capsys):
    d = run_json(capsys, "optimal-knots", "--function", "cosh(x)", "--interval", "-3", "3", "--start-knots",
                 "-2", "-1.9", "0", "2")
    u, v = ks_oracle(np.cosh, -3.0, 3.0, 4)
    assert np.allclose(d["knots"], u, atol=1e-9) and np.allclose(d["values"], v, atol=1e-9)
    e = run_json(capsys, "optimal-knots", "--function", "sin(x)", "--interval", "0", "pi", "--knots", "3")
    assert e["knots"][-1] == pytest.approx(math.pi, abs=1e-15)
    u, v = ks_oracle(np.sin, 0.0, math.pi, 3)
    assert np.allclose(e["knots"], u, atol=1e-9)


def test_non_convex_function(capsys):
    d = run_json(capsys, "optimal-knots", "--function", "x**4 - x**2 - 1", "--interval", "0", "1", "--knots", "4")
    f = lambda x: x**4 - x**2 - 1  # noqa: E731
    assert d["method"] == "nonconvex"
    assert min(abs(k - 1 / math.sqrt(6)) for k in d["knots"]) < 1e-10  # a knot on the inflection
    assert d["l1_error"] == pytest.approx(l1_quad(f, np.array(d["knots"]), np.array(d["values"])), rel=1e-9)


def test_curve_json_matches_an_independent_least_squares(capsys):
    d = run_json(capsys, "optimal-knots", "--curve", "t*cos(t)", "t*sin(t)", "--interval", "0", "6.2832",
                 "--knots", "6")
    fs = [lambda t: t * np.cos(t), lambda t: t * np.sin(t)]
    a, b = 0.0, 6.2832

    def res(k):
        u = np.concatenate([[a], np.sort(k), [b]])
        out = []
        for f in fs:
            q = lambda i, w: f((1 - w) * u[i - 1] + w * u[i])  # noqa: E731
            out += [0.5 * (q(i, 0.25) - 3 * q(i, 0.75) + 3 * q(i + 1, 0.25) - q(i + 1, 0.75)) for i in range(1, 7)]
        return np.array(out)

    sol = least_squares(res, np.linspace(a, b, 8)[1:-1], xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert np.allclose(d["knots"][1:-1], sol.x, atol=1e-6)
    assert d["resnorm"] == pytest.approx(2 * sol.cost, rel=1e-8)
    assert np.array(d["values"]).shape == (8, 2)
    u, v = np.array(d["knots"]), np.array(d["values"])

    def dist(t):
        return math.hypot(fs[0](t) - np.interp(t, u, v[:, 0]), fs[1](t) - np.interp(t, u, v[:, 1]))

    ref = sum(quad(dist, u[i], u[i + 1], limit=400, epsabs=1e-13)[0] for i in range(7))
    assert d["l1_error"] == pytest.approx(ref, rel=1e-9)


def test_plain_text_output(capsys):
    code, out, _ = run(capsys, "optimal-knots", "--function", "exp(x)", "--interval", "0", "1", "--knots", "3")
    assert code == 0 and "ks: 3 interior knots" in out and "L1 error" in out


def test_plot_writes_a_png_and_matplotlib_is_imported_lazily(capsys, tmp_path):
    png = tmp_path / "f.png"
    d = run_json(capsys, "optimal-knots", "--function", "x**3 + x**2", "--interval", "0", "1", "--knots", "4",
                 "--plot", str(png))
    assert d["plot"] == str(png) and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    png2 = tmp_path / "c.png"
    run_json(capsys, "optimal-knots", "--curve", "t*cos(t)", "t*sin(t)", "--interval", "0", "2*pi", "--knots", "8",
             "--plot", str(png2))
    assert png2.stat().st_size > 1000
    probe = "import sys, freecad_sketchwb.cli.optimal_knots; print('matplotlib' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "False"


def test_bspline_curve(capsys, tmp_path):
    tt = np.linspace(0, 2 * math.pi, 20)
    from scipy.interpolate import make_interp_spline

    spl = make_interp_spline(tt, np.column_stack([tt * np.cos(tt), tt * np.sin(tt)]), k=3)
    src = tmp_path / "in.json"
    src.write_text(BSplineCurve(3, spl.t, spl.c).to_json())
    out = tmp_path / "out.json"
    d = run_json(capsys, "optimal-knots", "--bspline", str(src), "--knots", "6", "-o", str(out),
                 "--plot", str(tmp_path / "b.png"))
    S = read_curve(out)
    assert S.degree == 3 and np.allclose(S.knots, clamped_knots(d["knots"], 3))
    assert np.allclose(S(0.0), spl(0.0), atol=1e-12) and np.allclose(S(2 * math.pi), spl(2 * math.pi), atol=1e-10)
    t = np.linspace(0, 2 * math.pi, 100001)
    dd = np.linalg.norm(S(t) - spl(t), axis=1)
    assert d["l1_error"] == pytest.approx(float(np.sum((dd[1:] + dd[:-1]) / 2 * np.diff(t))), rel=1e-5)
    assert d["l1_error"] <= d["bound"]


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--function", "__import__('os').system('echo hacked')", "--interval", "0", "1", "--knots", "2"],
         "attribute access"),
        (["--function", "__import__('os')", "--interval", "0", "1", "--knots", "2"], "'__import__' is not allowed"),
        (["--function", "x.__class__", "--interval", "0", "1", "--knots", "2"], "attribute access"),
        (["--function", "y**2", "--interval", "0", "1", "--knots", "2"], "the name 'y' is not allowed"),
        (["--function", "x**2", "--interval", "1", "1", "--knots", "2"], "empty: a == b"),
        (["--function", "x**2", "--interval", "1", "0", "--knots", "2"], "reversed"),
        (["--function", "x**2", "--interval", "0", "1", "--knots", "0"], "N >= 1"),
        (["--function", "x**2", "--interval", "0", "1"], "--knots N"),
        (["--function", "x**2", "--knots", "2"], "--interval A B is required"),
        (["--function", "x**2", "--interval", "0", "x", "--knots", "2"], "constant formula"),
        (["--function", "log(x)", "--interval", "0", "1", "--knots", "2"], r"not finite on \[0, 1\]"),
        (["--function", "x**4 - x**2", "--interval", "0", "1", "--knots", "2", "--method", "ks"],
         "strictly convex or concave"),
        (["--function", "x**4 - x**2", "--interval", "0", "1", "--knots", "2", "--method", "hamideh"],
         "strictly convex or concave"),
        (["--curve", "t", "t**2", "--interval", "0", "1", "--knots", "2", "--method", "ks"], "--method applies"),
        (["--curve", "x", "t**2", "--interval", "0", "1", "--knots", "2"], "unknown name 'x'"),
        (["--function", "x**2", "--interval", "0", "1", "--start-knots", "0.5", "0.2"], "strictly increasing"),
        (["--function", "x**2", "--interval", "0", "1", "--knots", "2", "-o", "out.json"], "for --bspline"),
    ],
)
def test_bad_input_gives_a_clear_error(capsys, argv, match):
    code, out, err = run(capsys, "optimal-knots", *argv)
    assert code == 2 and out == ""
    assert err.startswith("sketchwb: error: ")
    import re

    assert re.search(match, err), err
    assert "hacked" not in out + err


@pytest.mark.slow
def test_report_quick_reproduces_chapter_3(tmp_path):
    """``benchmarks/report_optimal_knots.py --quick`` runs, prints every table, writes the figures."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    proc = subprocess.run(
        [sys.executable, str(root / "benchmarks" / "report_optimal_knots.py"), "--quick", "-o", str(tmp_path)],
        cwd=str(root), capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout
    for title in ("Table 3.1", "Table 3.2", "Table 3.3", "Table 3.4", "Table 3.5", "Asymptotics",
                  "Rotation invariance", "Cubic B-splines (2.5)"):
        assert any(line.startswith(title) for line in out.splitlines()), title
    # Table 3.1's last Newton row holds the knots of the K-S system (independent fsolve)
    u, _ = ks_oracle(lambda x: x**3 + x**2, 0.0, 1.0, 2)
    last_ks = [line.split() for line in out.splitlines() if line.startswith("ks ")][5]
    assert float(last_ks[2]) == pytest.approx(u[1], abs=1e-6) and float(last_ks[3]) == pytest.approx(u[2], abs=1e-6)
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert len(pngs) >= 9 and "fig3_5_spiral.png" in pngs and "fig3_8_rotation.png" in pngs


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--function", "tan(x)", "--interval", "0", "3", "--knots", "4"],
         r"tan\(x\) is unbounded near x = 1.5708 in \[0, 3\]"),
        (["--curve", "t", "1/(t - 0.5)", "--interval", "0", "1", "--knots", "4"],
         r"coordinate y\(t\) = 1/\(t - 0.5\) is (unbounded near|not finite).* t = 0.5"),
        (["--function", "x**2", "--interval", "0", "1", "--knots", "100000000"],
         r"100000000 interior knots .* need about .* GiB of memory .*the limits are 1000000 knots"),
        (["--curve", "t", "t**2", "--interval", "0", "1", "--knots", "100000000"], r"GiB of memory"),
        (["--function", "x**2", "--interval", "0", "1", "--knots", "3", "--xtol", "1"],
         r"--xtol must be a finite number in \[0, 0.5\]"),
        (["--function", "x**2", "--interval", "0", "1", "--knots", "3", "--xtol", "nan"], r"--xtol must be"),
        (["--function", "x**2", "--interval", "0", "1", "--knots", "3", "--max-iter", "0"], r"--max-iter must be"),
        (["--function", "x**2", "--interval", "0", "1e400", "--knots", "3"], r"interval must be finite"),
    ],
)
def test_ranges_and_unbounded_functions_are_refused(capsys, argv, match):
    import re

    code, out, err = run(capsys, "optimal-knots", *argv)
    assert code == 2 and out == "" and err.startswith("sketchwb: error: ") and err.count("\n") == 1
    assert re.search(match, err), err


@pytest.mark.parametrize("value", ["0", "-3", "nan", "x"])
def test_max_seconds_range_is_checked(capsys, value):
    with pytest.raises(SystemExit) as err:
        main(["optimal-knots", "--function", "x**2", "--interval", "0", "1", "--knots", "2", "--max-seconds", value])
    assert err.value.code == 2 and "--max-seconds" in capsys.readouterr().err


def test_time_budget_reports_the_best_knots_so_far(capsys):
    code, out, err = run(capsys, "optimal-knots", "--function", "exp(x)", "--interval", "0", "1", "--knots", "40",
                         "--method", "hamideh", "--xtol", "0", "--max-seconds", "0.001", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["converged"] is False and d["stopped"].startswith("time budget of 0.001 s reached after")
    assert len(d["knots"]) == 42 and np.all(np.diff(d["knots"]) > 0)
    assert "sketchwb: warning: hamideh: time budget of 0.001 s" in err
    # the error reported is that of the spline reported
    f, u, v = np.exp, np.array(d["knots"]), np.array(d["values"])
    e = sum(quad(lambda x: abs(f(x) - np.interp(x, u, v)), lo, hi, limit=200, epsabs=1e-14)[0]
            for lo, hi in zip(u[:-1], u[1:]))
    assert d["l1_error"] == pytest.approx(e, rel=1e-6)


def test_converged_runs_say_so(capsys):
    d = run_json(capsys, "optimal-knots", "--function", "x**3 + x**2", "--interval", "0", "1", "--knots", "2")
    assert d["converged"] is True and d["stopped"] is None


def test_help_documents_the_budget(capsys):
    with pytest.raises(SystemExit):
        main(["optimal-knots", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--max-seconds S" in text and "default 120" in text and "1 <= N <= 1000000" in text
