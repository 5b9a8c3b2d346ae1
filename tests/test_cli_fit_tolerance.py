"""``sketchwb fit --tol``: the fewest poles within the tolerance, checked by brute force."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from sketchwb_core.fitting import fit_stroke
from sketchwb_core.points_io import read_curve
from freecad_sketchwb.cli import main

sys.path.insert(0, str(Path(__file__).parent / "core"))
from test_fit_tolerance import brute_deviation  # noqa: E402


def write_points(path, n=300, seed=0):
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, n)
    X = np.c_[4 * s, np.sin(6 * s)] + rng.normal(0, 0.002, (n, 2))
    np.savetxt(path, X, delimiter=",", header="x,y", comments="")
    return X


@pytest.mark.parametrize("tol, degree", [(0.01, 3), (0.006, 3), (0.01, 5)])
def test_fit_to_tolerance(tmp_path, capsys, tol, degree):
    X = write_points(tmp_path / "p.csv")
    args = ["fit", str(tmp_path / "p.csv"), "--tol", str(tol), "-o", str(tmp_path / "c.json"), "--json"]
    if degree != 3:
        args += ["--degree", str(degree)]
    assert main(args) == 0
    s = json.loads(capsys.readouterr().out)
    crv = read_curve(tmp_path / "c.json")
    assert s["poles"] == crv.n_poles == 2 ** int(s["level"]) + degree and s["degree"] == crv.degree == degree
    value, sag = brute_deviation(X, crv)
    assert value <= tol + sag and value - sag - 1e-12 <= s["max_deviation"] <= tol and s["tolerance"] == tol
    coarse = fit_stroke(X, level=int(s["level"]) - 1, degree=degree)
    v, sag = brute_deviation(X, coarse.curve)
    assert v - sag > tol and s["coarser_deviation"] > tol


def test_level_and_tol_exclude_each_other(tmp_path, capsys):
    write_points(tmp_path / "p.csv")
    with pytest.raises(SystemExit):
        main(["fit", str(tmp_path / "p.csv"), "--tol", "0.1", "--level", "3", "-o", str(tmp_path / "c.json")])
    assert "not allowed with" in capsys.readouterr().err


@pytest.mark.parametrize("extra, match", [
    (["--tol", "0"], "tolerance must be"),
    (["--tol", "1e-9"], "no fit of degree 3 up to level 7"),
    (["--degree", "8"], "degree must be"),
    (["--degree", "5", "--filter"], "tremor filter smooths the cubic"),
])
def test_bad_tolerance_or_degree_one_line(tmp_path, capsys, extra, match):
    write_points(tmp_path / "p.csv")
    out = tmp_path / "c.json"
    assert main(["fit", str(tmp_path / "p.csv"), *extra, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sketchwb: error:") and len(err.strip().splitlines()) == 1 and match in err
    assert not out.exists()


def test_default_is_the_default_level(tmp_path, capsys):
    X = write_points(tmp_path / "p.csv")
    assert main(["fit", str(tmp_path / "p.csv"), "-o", str(tmp_path / "c.json"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["level"] == 6 and s["poles"] == 67 and s["degree"] == 3 and "max_deviation" not in s
    assert 2**6 <= X.shape[0] / 4 < 2**7
