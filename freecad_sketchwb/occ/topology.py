"""Topology queries on OpenCASCADE shapes: counts, size, edges with their faces, validity.

Edges and faces are numbered from 1 in ``TopExp.MapShapes`` order (distinct
shapes, as OpenCASCADE maps them); :func:`edge_records` lists every edge with
the faces it bounds, :func:`invalid_faces` and :func:`face_is_valid` give
``BRepCheck_Analyzer``'s verdict.

Every function here, and every OCP entry point of the bridge, first passes its
shapes through :func:`require_shape`: a null shape (an empty ``TopoDS_Shape()``
or ``TopoDS_Edge()``), or one of the wrong type, is a
:class:`~sketchwb_core.bspline.CurveError`, never a call into OpenCASCADE
(which would dereference it and crash the process).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Tool
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.Geom import Geom_TrimmedCurve
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_ShapeEnum
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape

from sketchwb_core.bspline import CurveError

__all__ = [
    "EdgeRecord",
    "require_shape",
    "count_topology",
    "bounding_diagonal",
    "edge_records",
    "face_index_map",
    "face_is_valid",
    "invalid_faces",
]

def _kind_name(kind: TopAbs_ShapeEnum) -> str:
    return kind.name.replace("TopAbs_", "").lower()


def require_shape(shape: Any, what: str = "shape", kind: TopAbs_ShapeEnum | None = None) -> TopoDS_Shape:
    """``shape`` itself when it is a non-null ``TopoDS_Shape`` (of type ``kind`` if given).

    ``kind`` shapes are returned downcast (``TopoDS.Edge_s``, ``TopoDS.Face_s``),
    so the result can go to OpenCASCADE functions that take that type.

    Parameters
    ----------
    shape : TopoDS_Shape
        What the caller was given.
    what : str
        Its name in the error message (``"edge"``, ``"face 2"``, ...).
    kind : TopAbs_ShapeEnum, optional
        The shape type it must have (``TopAbs_EDGE``, ``TopAbs_FACE``).

    Raises
    ------
    CurveError
        For what is not a ``TopoDS_Shape``, a null shape, or a shape of another type.

    Examples
    --------
    >>> from OCP.TopoDS import TopoDS_Edge
    >>> require_shape(TopoDS_Edge(), "edge")
    Traceback (most recent call last):
    ...
    sketchwb_core.bspline.CurveError: the edge is a null shape (an empty TopoDS_Edge): nothing to work on
    """
    if not isinstance(shape, TopoDS_Shape):
        raise CurveError(f"the {what} must be an OpenCASCADE TopoDS_Shape, got {type(shape).__name__}")
    if shape.IsNull():
        raise CurveError(f"the {what} is a null shape (an empty {type(shape).__name__}): nothing to work on")
    if kind is None:
        return shape
    got = shape.ShapeType()
    if got != kind:
        raise CurveError(f"the {what} must be a {_kind_name(kind)}, got a {_kind_name(got)}")
    if kind == TopAbs_EDGE:
        return shape if isinstance(shape, TopoDS_Edge) else TopoDS.Edge_s(shape)
    if kind == TopAbs_FACE:
        return shape if isinstance(shape, TopoDS_Face) else TopoDS.Face_s(shape)
    return shape


def count_topology(shape: TopoDS_Shape) -> dict:
    """Numbers of distinct edges and faces of a shape."""
    shape = require_shape(shape)
    em, fm = TopTools_IndexedMapOfShape(), TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_EDGE, em)
    TopExp.MapShapes_s(shape, TopAbs_FACE, fm)
    return {"edges": em.Extent(), "faces": fm.Extent()}


def bounding_diagonal(shape: TopoDS_Shape) -> float:
    """Length of the diagonal of the shape's (geometric) bounding box."""
    shape = require_shape(shape)
    box = Bnd_Box()
    BRepBndLib.AddOptimal_s(shape, box, False, False)
    if box.IsVoid():
        raise CurveError("the shape has an empty bounding box")
    x0, y0, z0, x1, y1, z1 = box.Get()
    return float(math.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2 + (z1 - z0) ** 2))


@dataclass
class EdgeRecord:
    """One distinct edge of a shape, with the faces it bounds."""

    index: int  # 1-based, as in TopExp.MapShapes
    edge: TopoDS_Edge
    faces: list[TopoDS_Face] = field(default_factory=list)

    @property
    def kind(self) -> str:
        """OpenCASCADE curve type of the edge (``"BSplineCurve"``, ``"Line"``, ...)."""
        if BRep_Tool.Degenerated_s(self.edge):
            return "Degenerated"
        crv = BRep_Tool.Curve_s(self.edge, 0.0, 0.0)
        if crv is None:
            return "NoCurve"
        while isinstance(crv, Geom_TrimmedCurve):
            crv = crv.BasisCurve()
        return type(crv).__name__.replace("Geom_", "")

    @property
    def tolerance(self) -> float:
        return float(BRep_Tool.Tolerance_s(self.edge))

    def is_seam(self) -> bool:
        """True when the edge is a seam (used twice) of one of its faces."""
        return any(BRep_Tool.IsClosed_s(self.edge, f) for f in self.faces)


def edge_records(shape: TopoDS_Shape) -> list[EdgeRecord]:
    """Every distinct edge of ``shape`` with its faces, in ``MapShapes`` order."""
    shape = require_shape(shape)
    m = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, m)
    out = []
    for i in range(1, m.Extent() + 1):
        faces: list[TopoDS_Face] = []
        for f in m.FindFromIndex(i):
            face = TopoDS.Face_s(f)
            if not any(face.IsSame(g) for g in faces):
                faces.append(face)
        out.append(EdgeRecord(i, TopoDS.Edge_s(m.FindKey(i)), faces))
    return out


def face_index_map(shape: TopoDS_Shape) -> Callable[[TopoDS_Shape], int]:
    """``face -> its 1-based index`` in ``MapShapes`` order (0 when not in ``shape``)."""
    shape = require_shape(shape)
    fm = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, fm)
    return lambda face: int(fm.FindIndex(face))


def face_is_valid(face: TopoDS_Shape) -> bool:
    """``BRepCheck_Analyzer`` verdict on one face (its wires, edges, vertices)."""
    face = require_shape(face, "face", TopAbs_FACE)
    return bool(BRepCheck_Analyzer(face).IsValid())


def invalid_faces(shape: TopoDS_Shape) -> list[int]:
    """1-based indices (``MapShapes`` order) of the faces that fail ``BRepCheck``, one face at a time."""
    shape = require_shape(shape)
    fm = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, fm)
    return [i for i in range(1, fm.Extent() + 1) if not face_is_valid(fm.FindKey(i))]

