"""The command line: fit, smooth, demo; errors; files."""

import json

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve
from sketchwb_core.points_io import read_curve
from freecad_sketchwb.cli import main


def write_points(path, n=300, header="x,y", seed=0):
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, n)
    X = np.c_[4 * s, np.sin(6 * s)] + rng.normal(0, 0.002, (n, 2))
    cols = np.c_[X, 1000 * s] if header.endswith(",t") else X
    np.savetxt(path, cols, delimiter=",", header=header, comments="")
    return X


def test_fit_then_smooth(tmp_path, capsys):
    X = write_points(tmp_path / "p.csv")
    assert main(["fit", str(tmp_path / "p.csv"), "--level", "5", "-o", str(tmp_path / "c.json"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    crv = read_curve(tmp_path / "c.json")
    assert summary["poles"] == crv.n_poles == 35
    res = np.linalg.norm(crv(np.linspace(0, 1, 2000))[:, None, :] - X[None, ::10, :], axis=2).min(axis=0)
    assert res.max() < 0.01
    assert main(["smooth", str(tmp_path / "c.json"), "--level", "2.5", "--continuity", "C1",
                 "-o", str(tmp_path / "s.json"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    out = read_curve(tmp_path / "s.json")
    assert s["poles_in"] == 35 and s["poles_out"] == out.n_poles == 11
    assert np.allclose(out(0.0), crv(0.0), atol=1e-12) and np.allclose(out(1.0, 1), crv(1.0, 1), atol=1e-9)
    # the reported deviation is the distance between the curves (brute force check)
    A, B = out(np.linspace(0, 1, 2500)), crv(np.linspace(0, 1, 2500))
    D = np.linalg.norm(A[:, None] - B[None], axis=2)
    brute = max(D.min(0).max(), D.min(1).max())
    assert s["max_deviation"] == pytest.approx(brute, rel=5e-3)


def test_smooth_refits_a_non_uniform_curve(tmp_path, capsys):
    c = BSplineCurve(3, [0, 0, 0, 0, 0.2, 0.7, 2, 2, 2, 2], [[0, 0], [1, 2], [2, -1], [3, 3], [4, 0], [5, 1]])
    (tmp_path / "c.json").write_text(c.to_json())
    assert main(["smooth", str(tmp_path / "c.json"), "--level", "3", "--continuity", "C0", "--allow-more-poles",
                 "-o", str(tmp_path / "o.json"), "--json"]) == 0  # 6 poles in, 11 out: asked for
    s = json.loads(capsys.readouterr().out)
    assert 0 < s["refit_deviation"] < 1e-5 and s["finest_level"] >= 3
    out = read_curve(tmp_path / "o.json")
    assert out.domain == (0.0, 2.0) and out.n_poles == 11


@pytest.mark.parametrize(
    "content, match",
    [
        ("x,y\n0,0\n1,1\n", "at least 4"),
        ("x,y\n0,0\n1,nan\n2,0\n3,1\n", "not finite"),
        ("x,y\n0,0\n1,a\n", "not a number"),
        ("", "no points"),
    ],
)
def test_bad_points_file_gives_one_line_error_and_no_output(tmp_path, capsys, content, match):
    (tmp_path / "p.csv").write_text(content)
    out = tmp_path / "c.json"
    assert main(["fit", str(tmp_path / "p.csv"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sketchwb: error:") and len(err.strip().splitlines()) == 1
    assert pytest.importorskip("re").search(match, err)
    assert not out.exists()


def test_bad_curve_file(tmp_path, capsys):
    (tmp_path / "c.json").write_text('{"degree": 3, "knots": [0, 1], "poles": [[0, 0]]}')
    assert main(["smooth", str(tmp_path / "c.json"), "--level", "1", "-o", str(tmp_path / "o.json")]) == 2
    assert "poles" in capsys.readouterr().err
    assert main(["smooth", str(tmp_path / "missing.json"), "--level", "1", "-o", str(tmp_path / "o.json")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert not (tmp_path / "o.json").exists()


def test_bad_continuity(tmp_path, capsys):
    c = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [[0, 0], [1, 1], [2, 0], [3, 1]])
    (tmp_path / "c.json").write_text(c.to_json())
    assert main(["smooth", str(tmp_path / "c.json"), "--level", "0", "--continuity", "G3",
                 "-o", str(tmp_path / "o.json")]) == 2
    assert "continuity" in capsys.readouterr().err


def test_fit_with_tremor_filter_and_time_column(tmp_path, capsys):
    write_points(tmp_path / "p.csv", header="x,y,t")
    # a third column named t is time, not z
    arr = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)
    assert main(["fit", str(tmp_path / "p.csv"), "--filter", "-o", str(tmp_path / "c.json"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    crv = read_curve(tmp_path / "c.json")
    assert crv.dim == 2 and s["poles"] == crv.n_poles
    assert np.allclose(crv(0.0), arr[0, :2]) and np.allclose(crv(1.0), arr[-1, :2])


def test_demo_writes_its_outputs(tmp_path, capsys):
    assert main(["demo", "-o", str(tmp_path / "d")]) == 0
    out = capsys.readouterr().out
    assert "outputs written to" in out
    summary = json.loads((tmp_path / "d" / "summary.json").read_text())
    filt = read_curve(tmp_path / "d" / "filtered.json")
    for entry in summary["smoothed"]:
        name = f"smooth_{entry['continuity']}_L{entry['level']:g}.json"
        crv = read_curve(tmp_path / "d" / name)
        assert np.allclose(crv(0.0), filt(0.0), atol=1e-12) and np.allclose(crv(1.0), filt(1.0), atol=1e-12)
        if entry["continuity"] == "C1":
            assert np.allclose(crv(0.0, 1), filt(0.0, 1), rtol=1e-10, atol=1e-9)
    pytest.importorskip("matplotlib")
    assert (tmp_path / "d" / "demo.png").stat().st_size > 10_000
    assert (tmp_path / "d" / "demo.svg").exists()
    try:
        from freecad_sketchwb import occ
    except ImportError:  # no OCP here (Debian's python)
        return
        # the STEP file holds every written curve, read back as edges
        shape = occ.read_shape(tmp_path / "d" / "demo.step")
        assert occ.count_topology(shape)["edges"] == 2 + len(summary["smoothed"])


def test_every_command_is_registered_and_help_loads_nothing_heavy():
    """``sketchwb --help`` lists every sub-command module; building the parser
    imports neither matplotlib nor OCP (they load when a command needs them)."""
    import subprocess
    import sys

    probe = (
        "import sys\n"
        "from freecad_sketchwb.cli.main import COMMANDS, build_parser\n"
        "names = sorted(build_parser()._subparsers._group_actions[0].choices)\n"
        "print(' '.join(names))\n"
        "print(len(COMMANDS), all(callable(m.register) for m in COMMANDS))\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('matplotlib', 'OCP')))\n"
    )
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    names, count, heavy = r.stdout.splitlines()
    assert names == "batch demo fit optimal-knots remove-knots report segment sketch smooth"
    assert count == "9 True"
    assert heavy == "[]"
    r = subprocess.run([sys.executable, "-m", "freecad_sketchwb.cli", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.startswith("usage: sketchwb")


@pytest.mark.parametrize("text, message", [("abc", "--threshold takes a number, got 'abc'"),
                                           ("nan", "--threshold must be a finite number, got 'nan'")])
def test_number_options_are_usage_errors_naming_the_option(capsys, text, message):
    with pytest.raises(SystemExit) as err:
        main(["segment", "curve.json", "--threshold", text])
    assert err.value.code == 2
    assert message in capsys.readouterr().err
