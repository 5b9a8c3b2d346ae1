"""Reading sketches in the StrokeStrip ``.scap`` text format (real pen strokes for tests).

Format (as written by the StrokeStrip project, examples/*.scap)::

    #width height          canvas size
    @thickness             optional default thickness
    {                      a stroke
        #stroke_id cluster_id
        @thickness         optional, this stroke's thickness
        x y pressure       one sample a line, whitespace separated
        ...
    }

Strokes with the same ``cluster_id`` draw one intended curve.  Coordinates
are canvas pixels with ``y`` growing downwards; pressure is in ``[0, 1]``
(0 where the device gave none).  Blank lines are skipped.

Anything else - a sample outside a stroke, a non-number, a missing header, a
stroke without samples or an unclosed brace - is a
:class:`~sketchwb_core.bspline.CurveError` naming the file and line.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .bspline import CurveError

__all__ = ["ScapStroke", "ScapSketch", "read_scap", "parse_scap"]


@dataclass(frozen=True, eq=False)
class ScapStroke:
    """One stroke: samples ``xy`` ``(N, 2)``, ``pressure`` ``(N,)``, ids and thickness."""

    stroke_id: int
    cluster_id: int
    thickness: float
    xy: np.ndarray
    pressure: np.ndarray


@dataclass(frozen=True, eq=False)
class ScapSketch:
    """A whole sketch: canvas size and strokes in file order."""

    width: float
    height: float
    strokes: tuple = field(default_factory=tuple)

    def clusters(self) -> dict[int, list[ScapStroke]]:
        """Strokes grouped by cluster id (file order inside each cluster)."""
        out: dict[int, list[ScapStroke]] = {}
        for s in self.strokes:
            out.setdefault(s.cluster_id, []).append(s)
        return out


def _numbers(parts: list[str], where: str) -> list[float]:
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise CurveError(f"{where}: expected numbers, got {' '.join(parts)!r}") from None
    if not all(math.isfinite(v) for v in vals):
        raise CurveError(f"{where}: numbers must be finite, got {' '.join(parts)!r}")
    return vals


def _int(text: str, where: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise CurveError(f"{where}: {what} must be an integer, got {text!r}") from None


def parse_scap(text: str, where: str = "<scap>") -> ScapSketch:
    """Parse ``.scap`` text (see the module doc); ``where`` names it in errors."""
    width = height = None
    default_thickness = 1.0
    strokes: list[ScapStroke] = []
    current: dict | None = None
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        at = f"{where}:{lineno}"
        if not line:
            continue
        parts = line.split()
        if width is None:
            if not line.startswith("#"):
                raise CurveError(f"{at}: a .scap file starts with '#width height', got {line[:40]!r}")
            vals = _numbers([line[1:].split()[0]] + parts[1:], at) if len(parts) >= 2 else None
            if vals is None or len(vals) != 2 or vals[0] <= 0 or vals[1] <= 0:
                raise CurveError(f"{at}: the header must be '#width height' with two positive numbers")
            width, height = vals
            continue
        if line == "{":
            if current is not None:
                raise CurveError(f"{at}: '{{' inside a stroke (missing '}}' before it)")
            current = {"id": None, "cluster": None, "thickness": default_thickness, "pts": [], "line": lineno}
            continue
        if line == "}":
            if current is None:
                raise CurveError(f"{at}: '}}' without a stroke")
            if not current["pts"]:
                raise CurveError(f"{where}:{current['line']}: stroke has no samples")
            P = np.array(current["pts"], dtype=float)
            sid = current["id"] if current["id"] is not None else len(strokes)
            cid = current["cluster"] if current["cluster"] is not None else sid
            strokes.append(ScapStroke(sid, cid, float(current["thickness"]), P[:, :2].copy(), P[:, 2].copy()))
            current = None
            continue
        if line.startswith("#"):
            if current is None:
                raise CurveError(f"{at}: stroke ids '#id cluster' belong inside a stroke")
            ids = [line[1:].strip().split()[0]] + parts[1:] if line[1:].strip() else []
            if len(ids) != 2:
                raise CurveError(f"{at}: a stroke id line is '#stroke_id cluster_id', got {line!r}")
            current["id"] = _int(ids[0], at, "the stroke id")
            current["cluster"] = _int(ids[1], at, "the cluster id")
            continue
        if line.startswith("@"):
            vals = _numbers([line[1:]], at)
            if vals[0] <= 0:
                raise CurveError(f"{at}: thickness must be positive, got {vals[0]:g}")
            if current is None:
                default_thickness = vals[0]
            else:
                current["thickness"] = vals[0]
            continue
        if current is None:
            raise CurveError(f"{at}: a sample outside a stroke ('{{' ... '}}'): {line[:40]!r}")
        vals = _numbers(parts, at)
        if len(vals) not in (2, 3):
            raise CurveError(f"{at}: a sample is 'x y pressure', got {len(vals)} numbers")
        current["pts"].append(vals if len(vals) == 3 else vals + [0.0])
    if width is None:
        raise CurveError(f"{where}: empty file (no '#width height' header)")
    if current is not None:
        raise CurveError(f"{where}:{current['line']}: stroke not closed with '}}'")
    return ScapSketch(float(width), float(height), tuple(strokes))


def read_scap(path: str | os.PathLike) -> ScapSketch:
    """Read a ``.scap`` file (see the module doc)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise CurveError(f"cannot read {p}: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise CurveError(f"{p}: not a text file") from None
    return parse_scap(text, str(p))
