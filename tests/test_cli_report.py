"""``sketchwb report``: the table, the JSON, the numbers against the core on independently read curves, errors."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, uniform_knots
from sketchwb_core.fairness import fairness_report
from freecad_sketchwb.cli import main


def ellipse(a: float, b: float) -> BSplineCurve:
    w = math.sqrt(0.5)
    sq = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float)
    return BSplineCurve(2, [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4], sq * [a, b], [1, w, 1, w, 1, w, 1, w, 1])


def three_quarter_ellipse(a: float, b: float) -> BSplineCurve:
    """From (a, 0) counter-clockwise to (0, -b): axis ends inside at (0, b) and (-a, 0)."""
    e = ellipse(a, b)
    return BSplineCurve(2, [0, 0, 0, 1, 1, 2, 2, 3, 3, 3], e.poles[:7], e.weights[:7])


def s_curve() -> BSplineCurve:
    return BSplineCurve(3, uniform_knots(3), [[0, 0], [1, 1.5], [2, -1], [3, 0.5], [4, 2], [5, 0]])


def run_json(capsys, *args) -> dict:
    assert main(["report", *map(str, args), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def close(a, b, rtol=1e-12, atol=1e-12):
    """Nested JSON values equal, floats to a tolerance."""
    if isinstance(a, dict):
        assert set(a) == set(b)
        for k in a:
            close(a[k], b[k], rtol, atol)
    elif isinstance(a, list):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            close(x, y, rtol, atol)
    elif isinstance(a, float) and isinstance(b, float):
        assert a == pytest.approx(b, rel=rtol, abs=atol)
    else:
        assert a == b


def test_json_report_of_a_curve_file_is_the_core_report(tmp_path, capsys):
    path = tmp_path / "e.json"
    path.write_text(ellipse(3.0, 1.0).to_json())
    out = run_json(capsys, path)
    assert out["file"] == str(path)
    (entry,) = out["reports"]
    assert entry["edge"] is None and entry["degree"] == 2 and entry["poles"] == 9 and entry["rational"] is True
    # the same file read here, without the project's reader
    d = json.loads(path.read_text())
    curve = BSplineCurve(d["degree"], d["knots"], d["poles"], d["weights"])
    close(entry["report"], fairness_report(curve).to_dict())
    r = entry["report"]
    assert r["curvature_extrema"] == 4 and r["curvature_sign_changes"] == 0 and r["closed"] is True
    assert r["curvature_max"]["curvature"] == pytest.approx(3.0, rel=1e-12)  # a / b^2
    assert r["radius_max"] == pytest.approx(9.0, rel=1e-12)  # a^2 / b


def test_plain_table(tmp_path, capsys):
    path = tmp_path / "s.json"
    path.write_text(s_curve().to_json())
    assert main(["report", str(path)]) == 0
    text = capsys.readouterr().out
    rep = fairness_report(s_curve())
    lines = text.splitlines()
    assert lines[0] == f"{path}: degree 3, 6 poles, 2-D, plane curve, open"
    rows = {m.group(1): m.group(2) for m in (re.match(r"  (\S.*?)  +(.*)$", ln) for ln in lines[1:]) if m}
    assert rows["curvature extrema"] == str(rep.curvature_extrema)
    assert rows["inflections"] == str(rep.curvature_sign_changes) and rep.curvature_sign_changes >= 1
    assert float(rows["length"]) == pytest.approx(rep.length, rel=1e-5)
    assert float(rows["curvature max"].split()[0]) == pytest.approx(rep.curvature_max.curvature, rel=1e-5)
    assert rows["radius min / max"].split(" / ")[1] == "inf"  # an inflection: straight there
    assert rows["largest knot jump"].startswith(f"{rep.max_knot_jump.absolute:.6g} (relative")
    assert float(rows["comb scale"].split()[0]) == pytest.approx(rep.comb_scale, rel=1e-5)
    assert "seam" not in rows


def test_source_gives_the_deviation(tmp_path, capsys):
    src = s_curve()
    moved = BSplineCurve(3, src.knots, src.poles + [0.0, 0.25])
    (tmp_path / "src.json").write_text(src.to_json())
    (tmp_path / "new.json").write_text(moved.to_json())
    out = run_json(capsys, tmp_path / "new.json", "--source", tmp_path / "src.json")
    r = out["reports"][0]["report"]
    # a translation by 0.25: the two-sided distance is at most 0.25 and reached at the ends' neighbourhoods
    want = fairness_report(moved, source=src).deviation[0]
    assert r["max_deviation"] == pytest.approx(want.hausdorff, rel=1e-12)
    assert r["deviation"][0]["parametric"] == pytest.approx(0.25, rel=1e-9)
    assert 0.0 < r["max_deviation"] <= 0.25 + 1e-12


def test_errors_are_one_line(tmp_path, capsys):
    def fails(args, pattern):
        assert main(["report", *map(str, args)]) == 2
        cap = capsys.readouterr()
        assert cap.out == ""
        assert cap.err.startswith("sketchwb: error:") and len(cap.err.strip().splitlines()) == 1, cap.err
        assert re.search(pattern, cap.err), cap.err

    fails([tmp_path / "missing.json"], "missing.json: no such file")
    (tmp_path / "not.json").write_text('{"points": [[0, 0], [1, 1]]}')
    fails([tmp_path / "not.json"], "missing degree, knots, poles")
    (tmp_path / "garbage.json").write_text("not json at all")
    fails([tmp_path / "garbage.json"], "garbage.json")
    (tmp_path / "c.json").write_text(s_curve().to_json())
    fails([tmp_path / "c.json", "--edge", "1"], "--edge selects edges of a STEP")
    fails([tmp_path / "c.json", "--rel-tol", "0"], "--rel-tol must lie strictly between 0 and 1")
    fails([tmp_path / "c.json", "--source", tmp_path / "part.step"], "a curve's source must be a curve JSON")
    (tmp_path / "point.json").write_text(BSplineCurve(1, [0, 0, 1, 1], [[1, 1], [1, 1]]).to_json())
    fails([tmp_path / "point.json"], "single point")
    fails([tmp_path / "missing.step"], "missing.step")


# ------------------------------------------------------------ shape files
def _occ():
    pytest.importorskip("OCP")
    from freecad_sketchwb import occ

    return occ


def _curve_from_occ(edge) -> BSplineCurve:
    """The B-spline of an untrimmed, non-periodic edge, read here straight from OpenCASCADE."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_BSplineCurve

    crv = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    g = Geom_BSplineCurve.DownCast(crv) if not isinstance(crv, Geom_BSplineCurve) else crv
    assert not g.IsPeriodic()
    knots = [g.Knot(i) for i in range(1, g.NbKnots() + 1)]
    mults = [g.Multiplicity(i) for i in range(1, g.NbKnots() + 1)]
    poles = [[g.Pole(i).X(), g.Pole(i).Y(), g.Pole(i).Z()] for i in range(1, g.NbPoles() + 1)]
    w = [g.Weight(i) for i in range(1, g.NbPoles() + 1)] if g.IsRational() else None
    return BSplineCurve(g.Degree(), np.repeat(knots, mults), poles, w)


def test_step_file_one_report_per_bspline_edge(tmp_path, capsys):
    occ = _occ()
    curves = [s_curve(), three_quarter_ellipse(2.0, 1.0)]
    occ.write_curves_step(curves, tmp_path / "two.step")
    out = run_json(capsys, tmp_path / "two.step")
    assert [e["kind"] for e in out["reports"]] == ["BSplineCurve", "BSplineCurve"]
    shape = occ.read_shape(tmp_path / "two.step")
    for e in out["reports"]:
        rec = occ.edge_records(shape)[e["edge"] - 1]
        c = _curve_from_occ(rec.edge)
        close(e["report"], fairness_report(c).to_dict(), rtol=1e-9, atol=1e-9)
    extrema = sorted(e["report"]["curvature_extrema"] for e in out["reports"])
    assert extrema == sorted([fairness_report(s_curve()).curvature_extrema, 2])
    # a selected edge only; a missing one is an error
    out = run_json(capsys, tmp_path / "two.step", "--edge", "2")
    assert [e["edge"] for e in out["reports"]] == [2]
    assert main(["report", str(tmp_path / "two.step"), "--edge", "7"]) == 2
    assert "--edge 7: the file has edges 1 to 2" in capsys.readouterr().err
    # the source: the same file, edge for edge: no deviation
    out = run_json(capsys, tmp_path / "two.step", "--source", tmp_path / "two.step")
    assert all(e["report"]["max_deviation"] < 1e-9 for e in out["reports"])
    # a plain table: one block per edge
    assert main(["report", str(tmp_path / "two.step")]) == 0
    text = capsys.readouterr().out
    assert text.count(f"{tmp_path / 'two.step'} edge ") == 2


def test_shared_step_file(shared_data, capsys):
    occ = _occ()
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_BSplineCurve
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS
    from OCP.TopTools import TopTools_IndexedMapOfShape

    path = shared_data / "cad" / "t4mec.stp"
    code = main(["report", str(path), "--json"])
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    # the B-spline edges, counted here on OpenCASCADE's own edge map
    m = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(occ.read_shape(path), TopAbs_EDGE, m)
    bsplines = []
    for i in range(1, m.Extent() + 1):
        e = TopoDS.Edge_s(m.FindKey(i))
        crv = BRep_Tool.Curve_s(e, 0.0, 0.0)
        if crv is not None and isinstance(crv, Geom_BSplineCurve):
            bsplines.append((i, e))
    assert [e["edge"] for e in out["reports"]] == [i for i, _ in bsplines]
    # edges whose parametrisation stops at an end (coincident end poles): reported, with the end named;
    # the derivative there, read from OpenCASCADE, is zero indeed
    from OCP.gp import gp_Pnt, gp_Vec

    assert code == 0 and all("report" in e for e in out["reports"]), cap.err
    edges = dict(bsplines)
    stops = [(e["edge"], s["u"]) for e in out["reports"] for s in e["report"]["singular_ends"]]
    for n, u in stops:
        g = BRep_Tool.Curve_s(edges[n], 0.0, 0.0)
        speeds = []
        for t in (u, 0.5 * (g.FirstParameter() + g.LastParameter())):
            p, v = gp_Pnt(), gp_Vec()
            g.D1(t, p, v)
            speeds.append(v.Magnitude())
        assert speeds[0] <= 1e-9 * speeds[1], (n, u, speeds)
    # a few of them against the core report of the curve read straight from OpenCASCADE
    checked = 0
    for (i, edge), entry in zip(bsplines, out["reports"]):
        a, b = BRep_Tool.Range_s(edge)
        g = BRep_Tool.Curve_s(edge, 0.0, 0.0)
        if g.IsPeriodic() or abs(a - g.FirstParameter()) > 1e-12 or abs(b - g.LastParameter()) > 1e-12:
            continue  # trimmed or periodic: the bridge converts those
        c = _curve_from_occ(edge)
        want = fairness_report(c).to_dict()
        r = entry["report"]
        assert r["curvature_extrema"] == want["curvature_extrema"]
        assert r["curvature_sign_changes"] == want["curvature_sign_changes"]
        assert r["curvature_max"]["curvature"] == pytest.approx(want["curvature_max"]["curvature"], rel=1e-9)
        checked += 1
        if checked == 5:
            break
    assert checked > 0
