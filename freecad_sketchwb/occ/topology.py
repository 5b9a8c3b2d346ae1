"""Topology queries on OpenCASCADE shapes: counts, size, edges with their faces, validity.

Edges and faces are numbered from 1 in ``TopExp.MapShapes`` order (distinct
shapes, as OpenCASCADE maps them); :func:`edge_records` lists every edge with
the faces it bounds, :func:`invalid_faces` and :func:`face_is_valid` give
``BRepCheck_Analyzer``'s verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Tool
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.Geom import Geom_TrimmedCurve
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape

from sketchwb_core.bspline import CurveError

__all__ = [
    "EdgeRecord",
    "count_topology",
    "bounding_diagonal",
    "edge_records",
    "face_index_map",
    "face_is_valid",
    "invalid_faces",
]

def count_topology(shape: TopoDS_Shape) -> dict:
    """Numbers of distinct edges and faces of a shape."""
    em, fm = TopTools_IndexedMapOfShape(), TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_EDGE, em)
    TopExp.MapShapes_s(shape, TopAbs_FACE, fm)
    return {"edges": em.Extent(), "faces": fm.Extent()}


def bounding_diagonal(shape: TopoDS_Shape) -> float:
    """Length of the diagonal of the shape's (geometric) bounding box."""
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
    fm = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, fm)
    return lambda face: int(fm.FindIndex(face))


def face_is_valid(face: TopoDS_Shape) -> bool:
    """``BRepCheck_Analyzer`` verdict on one face (its wires, edges, vertices)."""
    return bool(BRepCheck_Analyzer(face).IsValid())


def invalid_faces(shape: TopoDS_Shape) -> list[int]:
    """1-based indices (``MapShapes`` order) of the faces that fail ``BRepCheck``."""
    fm = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, fm)
    return [i for i in range(1, fm.Extent() + 1) if not face_is_valid(fm.FindKey(i))]

