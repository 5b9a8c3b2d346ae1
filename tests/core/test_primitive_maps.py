"""Rigid maps of sketch primitives: every mapped primitive is the map of its samples (an exact identity)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, CurveError, uniform_knots
from sketchwb_core.primitive_maps import map_primitive, map_primitives
from sketchwb_core.primitives import Arc, BSpline, Circle, Line


def _rotation(a: float, mirror: bool = False) -> np.ndarray:
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return R @ np.diag([1.0, -1.0]) if mirror else R


PRIMS = [
    Line(np.array([1.0, 2.0]), np.array([4.0, -3.0])),
    Arc(np.array([0.5, -1.0]), 3.0, 0.3, 2.4, True),
    Arc(np.array([2.0, 1.0]), 2.0, 1.0, -1.5, False),
    Circle(np.array([-2.0, 5.0]), 1.5),
    BSpline(BSplineCurve(3, uniform_knots(3), np.array([[0, 0], [1, 2], [3, 2], [4, 0], [5, 1], [6, 3.0]]))),
]


@pytest.mark.parametrize("mirror", [False, True])
@pytest.mark.parametrize("k", range(len(PRIMS)))
def test_mapped_primitive_is_the_map_of_its_points(k, mirror):
    p = PRIMS[k]
    A, o = _rotation(0.7, mirror), np.array([10.0, -4.0])
    q = map_primitive(p, A, o)
    assert type(q) is type(p)
    if isinstance(p, Circle):  # a circle has no start: the same point set
        np.testing.assert_allclose(q.distances(p.sample(41) @ A.T + o), 0.0, atol=1e-12)
        assert q.radius == p.radius
    else:
        np.testing.assert_allclose(q.sample(41), p.sample(41) @ A.T + o, atol=1e-12)
    for name in ("start", "end", "center"):
        if name == "center" and not isinstance(p, (Arc, Circle)):
            continue
        if name != "center" and isinstance(p, Circle):
            continue
        np.testing.assert_allclose(q.vertex(name), A @ p.vertex(name) + o, atol=1e-12)
    if isinstance(p, Arc):
        assert q.ccw == (p.ccw != mirror)
        assert (q.sweep > 0) == q.ccw
        assert abs(abs(q.sweep) - abs(p.sweep)) < 1e-12
        for name in ("start", "end"):  # directions of travel map with A
            np.testing.assert_allclose(q.tangent(name), A @ p.tangent(name), atol=1e-12)


def test_identity_and_list():
    out = map_primitives(PRIMS, np.eye(2), [0.0, 0.0])
    for p, q in zip(PRIMS, out):
        np.testing.assert_allclose(q.sample(11), p.sample(11), atol=1e-12)


def test_refuses_what_is_not_a_rigid_map():
    with pytest.raises(CurveError, match="not rigid"):
        map_primitive(PRIMS[0], [[2.0, 0.0], [0.0, 1.0]], [0, 0])
    with pytest.raises(CurveError, match="finite 2 x 2"):
        map_primitive(PRIMS[0], np.eye(3), [0, 0])
    with pytest.raises(CurveError, match="not a sketch primitive"):
        map_primitive("line", np.eye(2), [0, 0])
