"""What the FreeCAD-side tests share: test curves, oracles, a document per test.

Oracles are independent of the code under test: OpenCASCADE's own evaluation
(``Part.BSplineCurve.value``, ``distToShape``) against the core's scipy
evaluation, exact identities (a curve at its finest level is itself, a line is
fitted exactly), and geometry known in closed form (points on a circle).
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import unittest

import numpy as np

import FreeCAD as App
import Part

from sketchwb_core.bspline import BSplineCurve, uniform_knots

from freecad_sketchwb.fcbridge import curves as pb

V = App.Vector
#: The addon folder (the repository root: ``Mod/sketchwb`` in a FreeCAD user folder).
ADDON_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


# ------------------------------------------------------------------ helpers
def noisy_curve(level: int = 6, seed: int = 1, noise: float = 0.05, dim: int = 2) -> BSplineCurve:
    """A uniform cubic with ``2**level + 3`` poles along a wavy path, plus noise."""
    rng = np.random.default_rng(seed)
    m = 2**level + 3
    u = np.linspace(0.0, 1.0, m)
    P = np.c_[10 * u, 2 * np.sin(2 * math.pi * u), 0.5 * np.cos(3 * u)][:, :dim]
    P = P + noise * rng.standard_normal(P.shape)
    return BSplineCurve(3, uniform_knots(2**level), P)


def zigzag(level: int = 6, seed: int = 3, noise: float = 0.1) -> BSplineCurve:
    """A noisy uniform cubic along 0,0 -> 20,0 -> 20,20 -> 40,20 (two corners: 20,0 and 20,20)."""
    rng = np.random.default_rng(seed)
    m = 2**level + 3
    u = np.linspace(0.0, 1.0, m)
    x = np.interp(u, [0, 1 / 3, 2 / 3, 1], [0, 20, 20, 40])
    y = np.interp(u, [0, 1 / 3, 2 / 3, 1], [0, 0, 20, 20])
    return BSplineCurve(3, uniform_knots(2**level), np.c_[x, y] + noise * rng.standard_normal((m, 2)))


def edge_curve(obj) -> BSplineCurve:
    """The core curve of a one-edge result object (exact conversion)."""
    edges = obj.Shape.Edges
    assert len(edges) == 1, f"{obj.Label} has {len(edges)} edges"
    return pb.convert_edge(edges[0]).curve


def part_points(bs, params) -> np.ndarray:
    return np.array([[p.x, p.y, p.z] for p in (bs.value(float(u)) for u in params)])


def dist_to_shape(shape, P: np.ndarray) -> np.ndarray:
    P3 = P if P.shape[1] == 3 else np.c_[P, np.zeros(P.shape[0])]
    return np.array([shape.distToShape(Part.Vertex(V(*map(float, p))))[0] for p in P3])


#: FreeCAD stores shapes as ASCII BREP by default, rounding coordinates to about
#: 15 significant digits; saved geometry is compared within this relative tolerance.
BREP_RTOL = 1e-14


def assert_same_curve(test, got: BSplineCurve, want: BSplineCurve, exact: bool) -> None:
    """Same degree and pole/knot counts; values equal (bit for bit when ``exact``)."""
    test.assertEqual((got.degree, got.n_poles, got.knots.size), (want.degree, want.n_poles, want.knots.size))
    if exact:
        np.testing.assert_array_equal(got.poles, want.poles)
        np.testing.assert_array_equal(got.knots, want.knots)
    else:
        scale = float(np.abs(want.poles).max())
        np.testing.assert_allclose(got.poles, want.poles, rtol=0, atol=BREP_RTOL * scale)
        np.testing.assert_allclose(got.knots, want.knots, rtol=0, atol=BREP_RTOL * float(np.abs(want.knots).max()))


def vec(p) -> np.ndarray:
    """A FreeCAD vector as a numpy array ``(3,)``."""
    return np.array([p.x, p.y, p.z], dtype=float)


def shape_curves(obj) -> list:
    """The core curves of every edge of ``obj``'s shape (exact conversion), in edge order."""
    return [pb.convert_edge(e).curve for e in obj.Shape.Edges]


def assert_same_curves(test, got, want, exact: bool) -> None:
    """:func:`assert_same_curve` edge by edge; knots within ``BREP_RTOL`` of ``max(1, |knot|)``."""
    test.assertEqual(len(got), len(want))
    for g, w in zip(got, want):
        test.assertEqual((g.degree, g.n_poles), (w.degree, w.n_poles))
        if exact:
            np.testing.assert_array_equal(g.poles, w.poles)
            np.testing.assert_array_equal(g.knots, w.knots)
        else:
            np.testing.assert_allclose(g.poles, w.poles, rtol=0, atol=BREP_RTOL * float(np.abs(w.poles).max()))
            np.testing.assert_allclose(g.knots, w.knots, rtol=0, atol=BREP_RTOL * max(1.0, float(np.abs(w.knots).max())))


class BinaryBrep:
    """Context: FreeCAD saves shapes as binary BREP (exact), the user's setting restored after."""

    PATH = "User parameter:BaseApp/Preferences/Document"

    def __enter__(self):
        self.grp = App.ParamGet(self.PATH)
        self.had = "SaveBinaryBrep" in self.grp.GetBools()
        self.old = self.grp.GetBool("SaveBinaryBrep", False)
        self.grp.SetBool("SaveBinaryBrep", True)
        return self

    def __exit__(self, *exc):
        if self.had:
            self.grp.SetBool("SaveBinaryBrep", self.old)
        else:
            self.grp.RemBool("SaveBinaryBrep")
        return False


class DocumentCase(unittest.TestCase):
    """A fresh document per test, closed afterwards."""

    def setUp(self) -> None:
        self.doc = App.newDocument("SketchwbTest")
        self.tmp = tempfile.mkdtemp(prefix="sketchwb-fc-")

    def tearDown(self) -> None:
        for name in list(App.listDocuments()):
            if name.startswith("SketchwbTest"):
                App.closeDocument(name)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def add_curve(self, curve: BSplineCurve, name: str = "Stroke"):
        obj = self.doc.addObject("Part::Feature", name)
        obj.Shape = pb.to_edge(curve)
        return obj

    def reopen(self, name: str = "doc.FCStd"):
        path = os.path.join(self.tmp, name)
        self.doc.saveAs(path)
        App.closeDocument(self.doc.Name)
        self.doc = App.openDocument(path)
        return self.doc
