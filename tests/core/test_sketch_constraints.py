"""Constraint inference, the adjustment, and the whole stroke-to-sketch pipeline on strokes of known shape."""

import json
import math
from collections import Counter

import numpy as np
import pytest

from sketchwb_core.bspline import CurveError
from sketchwb_core.primitives import Arc, Line
from sketchwb_core.sketch_constraints import (Constraint, Join, adjust_sketch, infer_constraints,
                                              redundant_constraints, solve_constraints)
from sketchwb_core.stroke_sketch import sketch_stroke


def polyline(corners, n=40, sigma=0.5, seed=0):
    c = np.asarray(corners, float)
    pts = np.vstack([np.linspace(c[k], c[k + 1], n, endpoint=False) for k in range(len(c) - 1)] + [c[-1:]])
    return pts + np.random.default_rng(seed).normal(0, sigma, pts.shape)


def rotation(deg):
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


RECT = np.array([[0, 0], [200, 0], [200, 100], [0, 100], [0, 0]], float)


def kinds(sk):
    return Counter(c.type for c in sk.constraints)


def vertex(sk, i, v):
    return np.asarray(sk.primitives[i].vertex(v), float)


def check_satisfied(sk, atol=1e-7):
    """Every constraint holds on the returned geometry, measured directly."""
    for c in sk.constraints:
        if c.type in ("coincident", "tangent", "concentric"):
            (i, vi), (k, vk) = c.refs
            assert np.allclose(vertex(sk, i, vi), vertex(sk, k, vk), atol=atol), c
            if c.type == "tangent":
                a, b = sk.primitives[i].tangent(vi), sk.primitives[k].tangent(vk)
                assert abs(a[0] * b[1] - a[1] * b[0]) < 1e-7, c
        elif c.type in ("horizontal", "vertical"):
            d = sk.primitives[c.refs[0][0]].direction()
            assert abs(d[1] if c.type == "horizontal" else d[0]) < 1e-9, c
        elif c.type in ("parallel", "perpendicular"):
            a, b = (sk.primitives[i].direction() for i in c.primitives)
            val = a[0] * b[1] - a[1] * b[0] if c.type == "parallel" else a @ b
            assert abs(val) < 1e-9, c
        elif c.type == "equal":
            i, k = c.primitives
            assert abs(sk.primitives[i].radius - sk.primitives[k].radius) < atol, c


def dense(sk):
    return np.vstack([p.sample(400) for p in sk.primitives])


def check_close_to_stroke(sk, X, factor=3.0):
    """Every sample lies within ``factor`` tolerances of the sketch (the ends of rounded corners included)."""
    from sketchwb_core.primitives import point_distances

    d = point_distances(np.asarray(X, float), dense(sk))
    assert float(d.max()) <= factor * sk.tolerance


def test_noisy_rectangle_is_four_lines_two_horizontal_two_vertical():
    X = polyline(RECT, seed=1)
    sk = sketch_stroke(X)
    assert sk.counts() == {"line": 4} and sk.closed
    assert kinds(sk) == {"coincident": 4, "horizontal": 2, "vertical": 2}
    check_satisfied(sk)
    check_close_to_stroke(sk, X)
    # the corners are where the drawn corners are
    corners = np.array([vertex(sk, i, "start") for i in range(4)])
    for c in RECT[:4]:
        assert float(np.min(np.hypot(*(corners - c).T))) < 2.0
    # degrees of freedom: 16 coordinates, 8 + 4 independent equations -> 4 (position, width, height)
    assert not redundant_constraints(sk.primitives, sk.constraints)


def test_rotated_rectangle_gets_three_perpendiculars_not_four():
    X = polyline(RECT @ rotation(25).T, seed=2)
    sk = sketch_stroke(X)
    assert sk.counts() == {"line": 4} and sk.closed
    assert kinds(sk) == {"coincident": 4, "perpendicular": 3}
    check_satisfied(sk)
    check_close_to_stroke(sk, X)
    # the fourth right angle follows
    d = [p.direction() for p in sk.primitives]
    assert all(abs(d[k] @ d[(k + 1) % 4]) < 1e-9 for k in range(4))


def test_triangle_is_three_closed_lines_with_its_base_horizontal():
    X = polyline([[0, 0], [200, 0], [70, 160], [0, 0]], seed=3)
    sk = sketch_stroke(X)
    assert sk.counts() == {"line": 3} and sk.closed
    assert kinds(sk) == {"coincident": 3, "horizontal": 1}
    check_satisfied(sk)
    check_close_to_stroke(sk, X)


def test_circle_stroke_is_one_circle():
    a = np.linspace(0, 2 * math.pi, 160)
    X = np.c_[120 + 50 * np.cos(a), 80 + 50 * np.sin(a)] + np.random.default_rng(4).normal(0, 0.5, (160, 2))
    sk = sketch_stroke(X)
    assert sk.counts() == {"circle": 1} and sk.constraints == []
    c = sk.primitives[0]
    assert np.allclose(c.center, [120, 80], atol=1.0) and abs(c.radius - 50) < 1.0


def test_overlapping_open_circle_is_still_one_circle():
    a = np.linspace(0, 2 * math.pi * 1.08, 170)  # the pen goes on past its start
    X = np.c_[50 * np.cos(a), 50 * np.sin(a)] + np.random.default_rng(5).normal(0, 0.4, (170, 2))
    assert sketch_stroke(X).counts() == {"circle": 1}


def test_d_shape_is_a_line_and_an_arc_joined_at_both_corners():
    a = np.linspace(-math.pi / 2, math.pi / 2, 90)
    D = np.r_[np.c_[np.zeros(60), np.linspace(100, -100, 60)], np.c_[100 * np.cos(a), 100 * np.sin(a)][1:]]
    X = D + np.random.default_rng(6).normal(0, 0.5, D.shape)
    sk = sketch_stroke(X)
    assert sk.counts() == {"line": 1, "arc": 1} and sk.closed
    assert kinds(sk) == {"coincident": 2, "vertical": 1}
    arc = next(p for p in sk.primitives if p.type == "arc")
    assert abs(arc.radius - 100) < 3 and np.allclose(arc.center, [0, 0], atol=3)
    assert abs(abs(arc.sweep) - math.pi) < 0.1
    check_satisfied(sk)
    check_close_to_stroke(sk, X)


def test_slightly_bent_line_is_one_horizontal_line():
    t = np.linspace(0, 1, 100)
    X = np.c_[300 * t, 4 * np.sin(math.pi * t)] + np.random.default_rng(7).normal(0, 0.5, (100, 2))
    sk = sketch_stroke(X)
    assert sk.counts() == {"line": 1} and not sk.closed
    assert kinds(sk) == {"horizontal": 1}


def test_s_curve_is_one_free_curve_within_the_tolerance():
    t = np.linspace(0, 1, 150)
    X = np.c_[300 * t, 60 * np.sin(2 * math.pi * t)] + np.random.default_rng(8).normal(0, 0.5, (150, 2))
    sk = sketch_stroke(X)
    assert sk.counts() == {"bspline": 1}
    assert sk.primitives[0].curve.n_poles < 20
    check_close_to_stroke(sk, X, factor=1.0)


def test_closed_blob_without_a_corner_is_one_closed_free_curve_without_a_seam_corner():
    a = np.linspace(0, 2 * math.pi, 240)  # an ellipse with a dent: no corner, and too far from a circle
    X = np.c_[100 * np.cos(a), 60 * np.sin(a) + 10 * np.sin(3 * a)] + np.random.default_rng(9).normal(0, 0.4, (240, 2))
    sk = sketch_stroke(X)
    assert sk.counts() == {"bspline": 1} and sk.closed
    c = sk.primitives[0].curve
    d = c(np.array([0.0, 1.0]), 1)
    assert np.allclose(c(np.array([0.0]))[0], c(np.array([1.0]))[0])
    assert abs(d[0][0] * d[1][1] - d[0][1] * d[1][0]) < 1e-6 * float(np.abs(d).max()) ** 2  # no corner at the seam
    assert sk.constraints == []
    check_close_to_stroke(sk, X, factor=1.0)


def test_rectangle_started_mid_side_has_no_seam_join_inside_a_side():
    c = np.array([[100, 0], [200, 0], [200, 100], [0, 100], [0, 0], [100, 0]], float)
    X = polyline(c, seed=10)
    sk = sketch_stroke(X)
    assert sk.counts() == {"line": 4} and sk.closed
    assert kinds(sk) == {"coincident": 4, "horizontal": 2, "vertical": 2}
    corners = np.array([vertex(sk, i, "start") for i in range(4)])
    for q in c[1:5]:  # the joins are the four corners, none at the pen's start
        assert float(np.min(np.hypot(*(corners - q).T))) < 2.0


def test_arc_line_tangent_join_gets_a_tangent_constraint_that_holds():
    # a line, then a quarter arc tangent to it, then a corner and a line back: a slot end
    a = np.linspace(-math.pi / 2, 0, 50)
    X = np.r_[np.c_[np.linspace(-150, 0, 60), np.full(60, -50.0)],
              np.c_[50 * np.cos(a), 50 * np.sin(a)][1:]]
    prims = [Line(np.array([-150.0, -50.0]), np.array([0.0, -50.0])), Arc(np.zeros(2), 50.0, -math.pi / 2, 0.0, True)]
    joins = [Join(0, "end", 1, "start")]
    cons = infer_constraints(prims, joins)
    assert [c.type for c in cons] == ["tangent", "horizontal"]
    moved = [Line(np.array([-150.0, -50.0]), np.array([0.0, -47.0])), Arc(np.array([1.0, 2.0]), 49.0, -1.5, 0.0, True)]
    samples = [X[:60], X[60:]]
    out, ok = solve_constraints(moved, samples, cons, sigma=0.5)
    assert ok
    p, q = out
    assert np.allclose(p.p1, q.vertex("start"), atol=1e-9)
    assert abs(p.direction()[1]) < 1e-12  # horizontal
    t = q.tangent("start")
    assert abs(t[1]) < 1e-9 and t[0] > 0  # tangent, same way
    assert abs(float(np.hypot(*(q.center - p.p1))) - q.radius) < 1e-9


def test_redundant_relations_are_found_by_rank():
    sq = [Line(np.array(a, float), np.array(b, float)) for a, b in
          [((0, 0), (2, 0)), ((2, 0), (2, 1)), ((2, 1), (0, 1)), ((0, 1), (0, 0))]]
    cons = [Constraint("coincident", ((k, "end"), ((k + 1) % 4, "start"))) for k in range(4)]
    cons += [Constraint("perpendicular", ((k, None), ((k + 1) % 4, None))) for k in range(4)]
    assert redundant_constraints(sq, cons) == [7]
    both = cons[:4] + [Constraint("horizontal", ((0, None),)), Constraint("horizontal", ((2, None),)),
                       Constraint("parallel", ((0, None), (2, None)))]
    assert redundant_constraints(sq, both) == [6]


def test_a_constraint_that_breaks_the_tolerance_is_dropped():
    t = np.linspace(0, 1, 50)
    X = np.c_[100 * t, 30 * t]  # a line at 16.7 degrees, exactly
    line = Line(X[0], X[-1])
    out = adjust_sketch([line], [X], [Constraint("horizontal", ((0, None),))], tol=1.0, sigma=0.25)
    assert out.constraints == [] and [c.type for c in out.dropped] == ["horizontal"]
    assert out.within_tolerance


def test_tolerances_are_options_and_checked():
    X = polyline(RECT @ rotation(7).T, seed=11)
    assert kinds(sketch_stroke(X))["horizontal"] == 2  # 7 degrees off: still on the axes by default
    assert "horizontal" not in kinds(sketch_stroke(X, hv_deg=3.0, perpendicular_deg=3.0))
    with pytest.raises(CurveError, match="hv_deg"):
        sketch_stroke(X, hv_deg=-1)
    with pytest.raises(CurveError, match="not finite"):
        sketch_stroke([[0, 0], [1, np.nan], [2, 0], [3, 1]])
    with pytest.raises(CurveError, match="at least 4"):
        sketch_stroke([[0, 0], [1, 1], [0, 0], [1, 1]][:3])


def test_to_dict_is_json_with_the_documented_keys():
    sk = sketch_stroke(polyline(RECT, seed=12))
    d = json.loads(json.dumps(sk.to_dict()))
    assert set(d) == {"primitives", "constraints"}
    assert all(p["type"] == "line" and set(p) == {"type", "start", "end"} for p in d["primitives"])
    co = [c for c in d["constraints"] if c["type"] == "coincident"]
    assert all(set(c) == {"type", "first", "first_vertex", "second", "second_vertex"} for c in co)
    assert all(set(c) == {"type", "first"} for c in d["constraints"] if c["type"] in ("horizontal", "vertical"))


def test_any_magnitude_gives_the_same_sketch_scaled():
    X = polyline(RECT, seed=13)
    a, b = sketch_stroke(X), sketch_stroke(X * 1e6)
    assert kinds(a) == kinds(b) and a.counts() == b.counts()
    assert np.allclose(np.array([p.p0 for p in a.primitives]) * 1e6, [p.p0 for p in b.primitives], rtol=0,
                       atol=1e-6 * 200e6)


# ------------------------------------------------------------------ the shared real strokes

CORNERS = {"caret": 1, "v": 1, "check": 1, "x": 2, "left_sq_bracket": 2, "right_sq_bracket": 2,
           "triangle": 2, "rectangle": 3, "star": 4}


def test_real_strokes_become_the_right_number_of_lines_and_circles(shared_data):
    path = shared_data / "strokes" / "dollar1-s02-s05.jsonl"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    # subjects s02-s03 (the tuning subjects), every 5th stroke to keep the test short
    rows = [r for r in rows if r["subject"] in ("s02", "s03") and r["class"] in set(CORNERS) | {"circle"}][::5]
    lines_ok = lines_n = circ_ok = circ_n = 0
    for r in rows:
        P = np.asarray(r["points"], float)
        sk = sketch_stroke(P[:, :2], P[:, 2])
        if r["class"] == "circle":
            circ_n += 1
            circ_ok += sk.counts() == {"circle": 1}
        else:
            lines_n += 1
            lines_ok += sk.counts() == {"line": CORNERS[r["class"]] + 1}
    assert lines_ok / lines_n >= 0.9
    assert circ_ok / circ_n >= 0.9


def test_rectangle_stopped_short_of_its_start_is_closed_by_its_lines():
    c = np.array([[0, 0], [200, 0], [200, 100], [0, 100], [0, 40]], float)  # a 60-unit gap: 10% of the length
    X = polyline(c, seed=14)
    sk = sketch_stroke(X)
    assert sk.counts() == {"line": 4} and sk.closed
    assert kinds(sk) == {"coincident": 4, "horizontal": 2, "vertical": 2}
    assert np.allclose(vertex(sk, 3, "end"), [0, 0], atol=2.0)  # the lines meet at the drawn corner
    check_satisfied(sk)
    # an open polyline whose end lines do not meet near its ends stays open
    assert not sketch_stroke(polyline([[0, 0], [200, 0], [200, 100], [40, 100]], seed=15)).closed


def two_arc_check(seed: int, n1: int = 14, n2: int = 30) -> np.ndarray:
    """A fast check mark of two arcs meeting at a sharp tip (screen pixels, rounded like a mouse's):
    a short arm on a radius of 28, a long one on a radius of 85, jitter 0.6."""
    rng = np.random.default_rng(seed)
    a = np.linspace(1.45 * math.pi, 2.0 * math.pi, n1)
    A = np.array([84.0, 218.0]) + 28.0 * np.c_[np.cos(a), np.sin(a)]
    b = np.linspace(math.pi, 1.45 * math.pi, n2)
    B = np.array([197.0, 218.0]) + 85.0 * np.c_[np.cos(b), np.sin(b)]
    return np.round(np.r_[A, B[1:]] + rng.normal(0, 0.6, (n1 + n2 - 1, 2)))


def _arcs_are_arcs(sk) -> None:
    """Each arc's sweep is signed as its direction says and below a full turn."""
    for p in sk.primitives:
        if isinstance(p, Arc):
            assert (p.sweep > 0) == p.ccw and 0 < abs(p.sweep) < 2 * math.pi
            assert p.radius > 0


def test_joined_arcs_stay_on_their_samples():
    """The adjustment moves a join along an arc only as far as its samples allow: every sample
    away from the tip (farther than 25 px) lies within 3 tolerances of the sketch's primitives
    (distances to each primitive itself, its sweep included)."""
    for seed in range(40):
        X = two_arc_check(seed)
        sk = sketch_stroke(X)
        _arcs_are_arcs(sk)
        D = np.min([p.distances(X) for p in sk.primitives], axis=0)
        far = np.hypot(*(X - X[13]).T) > 25.0
        assert float(D[far].max()) <= 3.0 * sk.tolerance, (seed, sk.counts())


def test_real_checks_and_vs_stay_on_their_samples(shared_data):
    """Held-out subjects' check and v strokes (often drawn with curved arms, so arcs): the
    primitives follow the samples away from the corner and the pen's end ticks (farther than 0.1
    of the diagonal from the tip and from the two end samples), within 3 tolerances."""
    path = shared_data / "strokes" / "dollar1-s02-s05.jsonl"
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    rows = [r for r in rows if r["subject"] in ("s04", "s05") and r["class"] in ("check", "v")][::2]
    assert len(rows) >= 50
    for r in rows:
        P = np.asarray(r["points"], float)
        X = P[:, :2]
        sk = sketch_stroke(X, P[:, 2])
        _arcs_are_arcs(sk)
        tip = int(np.argmax(X[:, 1]))  # screen y grows downwards: the tip is the lowest sample
        diag = float(np.hypot(*np.ptp(X, axis=0)))
        far = np.min([np.hypot(*(X - X[k]).T) for k in (0, tip, -1)], axis=0) > 0.1 * diag
        D = np.min([p.distances(X) for p in sk.primitives], axis=0)
        assert float(D[far].max()) <= 3.0 * sk.tolerance, (r["subject"], r["speed"], r["rep"], sk.counts())
