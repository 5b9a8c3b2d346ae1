"""Import of pen strokes and point files as document objects that Fit and Segment take.

Formats (read by the core readers, :mod:`sketchwb_core.points_io` and
:mod:`sketchwb_core.sketch_io`):

* ``.csv`` (and ``.txt``) - one point a line, ``x,y[,z][,t]``, one stroke;
* ``.json`` - ``{"points": [[x, y], ...]}``, one stroke;
* ``.jsonl`` - one stroke a line, ``{"points": [[x, y, t], ...], ...}``;
* ``.scap`` - StrokeStrip sketches, ``{ #id cluster  x y pressure ... }`` per stroke.

Coordinates are taken as they are in the file (millimetres; a time or
pressure column is dropped; ``z = 0`` when the file has none): screen and
canvas formats have ``y`` growing downwards, so a drawing may appear mirrored
in the top view until its placement is changed.

:func:`make_imported_points` creates one ``Part::Feature`` whose shape is one
polyline (a wire) per stroke, or, with ``as_points``, the samples as a
compound of vertices in drawing order.  One stroke - the whole object or a
chosen ``stroke`` - is what Fit (vertices in order, or the polyline's
vertices) and Segment (the polyline as a degree-1 curve) take as their
selection.  :func:`import_file` makes one object per stroke (in a group when
there are several), which is what the GUI command and FreeCAD's File > Import
use.

Bad input - a missing file, a folder, an empty file, a malformed line, a
coordinate that is NaN, a file or a stroke count beyond the limits - raises
:class:`~sketchwb_core.bspline.CurveError` with one line naming the file (and
the line where the reader knows it); nothing is added to the document then.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import FreeCAD

__all__ = ["ImportedStroke", "read_import", "make_imported_points", "import_file", "FORMATS", "FILE_FILTER",
           "MAX_IMPORT_POINTS", "MAX_IMPORT_OBJECTS"]

#: File name endings read, and what they hold.
FORMATS = {
    ".csv": "CSV points (x,y[,z][,t])",
    ".txt": "CSV points (x,y[,z][,t])",
    ".json": "JSON points",
    ".jsonl": "JSON lines strokes",
    ".scap": "StrokeStrip sketch",
}
#: The file dialog's filter.
FILE_FILTER = "Strokes and points (*.csv *.txt *.json *.jsonl *.scap);;All files (*)"
#: Most samples imported from one file (a larger drawing is refused before any object is made).
MAX_IMPORT_POINTS = 2_000_000
#: Most objects :func:`import_file` makes (one a stroke).
MAX_IMPORT_OBJECTS = 5000


@dataclass(frozen=True)
class ImportedStroke:
    """One stroke read: ``points`` ``(N, 3)`` as in the file (z = 0 when absent) and where it came from."""

    points: Any
    where: str


def _error(text: str):
    from sketchwb_core.bspline import CurveError

    return CurveError(text)


def _check_file(p: Path) -> None:
    from sketchwb_core.points_io import MAX_INPUT_BYTES

    try:
        st = p.stat()
    except FileNotFoundError:
        raise _error(f"{p}: no such file") from None
    except OSError as err:
        raise _error(f"{p}: cannot read: {err.strerror or err}") from None
    if p.is_dir():
        raise _error(f"{p}: is a folder, not a file")
    if st.st_size == 0:
        raise _error(f"{p}: the file is empty")
    if st.st_size > MAX_INPUT_BYTES:
        raise _error(f"{p}: the file is larger than {MAX_INPUT_BYTES // 2**20} MiB, the most sketchwb reads")


def _three(P):
    import numpy as np

    P = np.asarray(P, dtype=float)
    if P.shape[1] == 2:
        P = np.c_[P, np.zeros(P.shape[0])]
    return P


def _csv_problem_line(p: Path) -> int | None:
    """The number of the first line of a CSV points file that is not a row of
    finite numbers as wide as the first one (the header and ``#`` comments
    allowed), for the reader's message; None when every line reads."""
    import csv
    import math

    width, first = None, True
    with p.open(encoding="utf-8-sig", errors="replace", newline="") as fh:
        for number, line in enumerate(fh, 1):
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            cells = [c.strip() for c in next(csv.reader([line]), []) if c.strip() != ""]
            if not cells:
                continue
            try:
                values = [float(c) for c in cells]
            except ValueError:
                if first:
                    first = False
                    continue
                return number
            first = False
            if width is None:
                width = len(values)
            if len(values) != width or not all(math.isfinite(v) for v in values):
                return number
    return None


def _read_csv(p: Path):
    """:func:`sketchwb_core.points_io.read_points` of a CSV file; its refusal names the line."""
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.points_io import read_points

    try:
        return read_points(p)
    except CurveError as err:
        line = _csv_problem_line(p)
        if line is None:
            raise
        text = str(err)
        text = text[len(str(p)) + 2:] if text.startswith(f"{p}: ") else text
        raise _error(f"{p}, line {line}: {text}") from None


def read_import(path: str | os.PathLike) -> list[ImportedStroke]:
    """The strokes of a file (see the module doc), each ``(N, 3)``, in file order.

    Raises
    ------
    CurveError
        For what the module doc lists, naming the file (and line).
    """
    import numpy as np

    from sketchwb_core.points_io import read_points, read_stroke_lines
    from sketchwb_core.sketch_io import read_scap

    p = Path(path)
    suffix = p.suffix.lower()
    _check_file(p)
    if suffix not in FORMATS:
        raise _error(f"{p}: unknown format {suffix or '(no ending)'!r}; sketchwb imports {', '.join(FORMATS)}")
    strokes: list[ImportedStroke] = []
    if suffix == ".jsonl":
        for entry in read_stroke_lines(p):
            if entry.problem is not None:
                raise _error(f"{p}, line {entry.line}: {entry.problem}")
            strokes.append(ImportedStroke(_three(entry.stroke.xy), f"{p}, line {entry.line}"))
    elif suffix == ".scap":
        sketch = read_scap(p)
        strokes = [ImportedStroke(_three(s.xy), f"{p}, stroke #{s.stroke_id}") for s in sketch.strokes]
    elif suffix == ".json":
        strokes = [ImportedStroke(_three(read_points(p).xy), str(p))]
    else:
        strokes = [ImportedStroke(_three(_read_csv(p).xy), str(p))]
    if not strokes:
        raise _error(f"{p}: no strokes in the file")
    total = sum(s.points.shape[0] for s in strokes)
    if total > MAX_IMPORT_POINTS:
        raise _error(f"{p}: {total} samples, more than the {MAX_IMPORT_POINTS} sketchwb imports from one file")
    for s in strokes:
        if not np.all(np.isfinite(s.points)):
            raise _error(f"{s.where}: a coordinate is not finite (NaN or infinity)")
    return strokes


def _polyline(P):
    """A wire through the points (consecutive repeats dropped); None for fewer than 2 distinct points."""
    import numpy as np
    import Part

    keep = np.r_[True, np.any(P[1:] != P[:-1], axis=1)] if P.shape[0] else np.zeros(0, dtype=bool)
    Q = P[keep]
    if Q.shape[0] < 2:
        return None
    return Part.makePolygon([FreeCAD.Vector(*map(float, q)) for q in Q])


def _vertices(P):
    import Part

    return Part.makeCompound([Part.Vertex(FreeCAD.Vector(*map(float, q))) for q in P])


def _shape(strokes: list[ImportedStroke], as_points: bool):
    """``(shape, skipped)``: one wire (or vertex compound) a stroke; strokes of one point are skipped as wires."""
    import Part

    parts, skipped = [], 0
    for s in strokes:
        piece = _vertices(s.points) if as_points else _polyline(s.points)
        if piece is None:
            skipped += 1
            continue
        parts.append(piece)
    if not parts:
        where = strokes[0].where if len(strokes) == 1 else "the file"
        raise _error(f"{where}: no stroke has two distinct points; import it as points")
    if len(parts) == 1:
        return parts[0], skipped
    return Part.makeCompound(parts), skipped


def _add_object(doc, name: str, shape, path: Path, strokes: int, points: int, skipped: int, stroke: int):
    obj = doc.addObject("Part::Feature", name)
    obj.Shape = shape
    group = "Sketchwb"
    obj.addProperty("App::PropertyFile", "SourceFile", group, "The file the strokes were imported from")
    obj.addProperty("App::PropertyInteger", "StrokeIndex", group, "The stroke of the file (from 0); -1: all of them")
    obj.addProperty("App::PropertyInteger", "StrokeCount", group, "Strokes in this object")
    obj.addProperty("App::PropertyInteger", "PointCount", group, "Samples in this object")
    obj.addProperty("App::PropertyInteger", "SkippedStrokes", group, "Strokes of a single point, not drawn as wires")
    obj.SourceFile = str(path)
    obj.StrokeIndex, obj.StrokeCount, obj.PointCount, obj.SkippedStrokes = stroke, strokes, points, skipped
    for prop in ("SourceFile", "StrokeIndex", "StrokeCount", "PointCount", "SkippedStrokes"):
        obj.setEditorMode(prop, 1)
    return obj


def _document(doc):
    doc = doc or FreeCAD.ActiveDocument
    if doc is None:
        raise _error("no active document: create or open one first")
    return doc


def _object_name(path: Path) -> str:
    import re

    stem = re.sub(r"[^A-Za-z0-9_]", "_", path.stem) or "Strokes"
    return stem if not stem[0].isdigit() else f"Strokes_{stem}"


def make_imported_points(path: str | os.PathLike, doc=None, name: str | None = None, stroke: int | None = None,
                         as_points: bool = False):
    """Import a stroke or point file as one ``Part::Feature``.

    Parameters
    ----------
    path
        A ``.csv``, ``.txt``, ``.json``, ``.jsonl`` or ``.scap`` file.
    doc : FreeCAD document, optional
        Default: the active one.
    name : str, optional
        Object name; default from the file name.
    stroke : int, optional
        Import only this stroke (from 0, in file order); default all of them.
    as_points : bool
        The samples as a compound of vertices (drawing order) instead of polylines.

    Returns
    -------
    The object; its shape is one wire (or vertex compound) for one stroke, a
    compound of them for several.  Read-only properties ``SourceFile``,
    ``StrokeIndex``, ``StrokeCount``, ``PointCount``, ``SkippedStrokes``.

    Raises
    ------
    CurveError
        Bad file (module doc), a stroke index outside the file; nothing is added then.
    """
    from sketchwb_core.checks import whole_number

    doc = _document(doc)
    p = Path(path)
    strokes = read_import(p)
    index = -1
    if stroke is not None:
        index = whole_number(stroke, "stroke", minimum=0)
        if index >= len(strokes):
            raise _error(f"{p}: stroke {index} asked for, the file has {len(strokes)} (0 to {len(strokes) - 1})")
        strokes = [strokes[index]]
    shape, skipped = _shape(strokes, bool(as_points))
    return _add_object(doc, name or _object_name(p), shape, p, len(strokes),
                       sum(s.points.shape[0] for s in strokes), skipped, index)


def import_file(path: str | os.PathLike, doc=None, as_points: bool = False) -> list:
    """One object a stroke (:func:`make_imported_points` of each), in a group named
    after the file when there are several; the objects, in file order.

    Strokes of a single point are left out (they are no polyline).  Raises
    :class:`~sketchwb_core.bspline.CurveError` before anything is added, as
    :func:`make_imported_points`, and for more than :data:`MAX_IMPORT_OBJECTS` strokes.
    """
    doc = _document(doc)
    p = Path(path)
    strokes = read_import(p)
    if len(strokes) > MAX_IMPORT_OBJECTS:
        raise _error(f"{p}: {len(strokes)} strokes, more than the {MAX_IMPORT_OBJECTS} objects sketchwb makes "
                     "from one file; use make_imported_points(path) for one object of all of them")
    pieces = []
    for i, s in enumerate(strokes):
        piece = _vertices(s.points) if as_points else _polyline(s.points)
        if piece is not None:
            pieces.append((i, s, piece))
    if not pieces:
        raise _error(f"{p}: no stroke has two distinct points; import it as points")
    base = _object_name(p)
    objs = [_add_object(doc, base if len(pieces) == 1 else f"{base}_{i:03d}", piece, p, 1, s.points.shape[0], 0, i)
            for i, s, piece in pieces]
    if len(objs) > 1:
        group = doc.addObject("App::DocumentObjectGroup", base)
        group.Group = objs
    return objs


def insert(filename: str, docname: str) -> None:
    """FreeCAD's File > Import hook (``FreeCAD.addImportType``): the file into document ``docname``."""
    from sketchwb_core.bspline import CurveError

    try:
        doc = FreeCAD.getDocument(docname)
    except NameError:
        doc = FreeCAD.newDocument(docname)
    try:
        import_file(filename, doc)
    except CurveError as err:
        FreeCAD.Console.PrintError(f"sketchwb Import: {err}\n")
        return
    doc.recompute()


def open(filename: str) -> None:  # noqa: A001 - the name FreeCAD's importer protocol asks for
    """FreeCAD's File > Open hook: a new document holding the file's strokes."""
    doc = FreeCAD.newDocument(_object_name(Path(filename)))
    insert(filename, doc.Name)
