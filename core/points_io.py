"""Reading pen samples and curves from files.

Points
------
* CSV: one point a line, ``x,y``, ``x,y,z`` or ``x,y,z,t``; an optional header
  line names the columns (``x``, ``y``, ``z``, ``t`` or ``time``), which is how
  ``x,y,t`` is told apart from ``x,y,z`` (without a header three columns mean
  ``x, y, z``).  Blank lines and lines starting with ``#`` are skipped.
* JSON: ``{"points": [[x, y], ...]}`` (or a bare list of points).
* JSON lines (``.jsonl``): one stroke a line, ``{"points": [[x, y, t], ...], ...}``
  as in the $1 gesture logs; the third value is the time in milliseconds.

Curves
------
JSON ``{"degree": 3, "knots": [...], "poles": [...], "weights": [...]?}``.
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from .bspline import BSplineCurve, CurveError

__all__ = ["Stroke", "read_points", "read_strokes", "read_curve", "write_curve", "load_curve_or_points"]


@dataclass
class Stroke:
    """Pen samples: positions ``(N, 2|3)``, optional times ``(N,)``, and metadata."""

    xy: np.ndarray
    t: np.ndarray | None = None
    meta: dict = field(default_factory=dict)


def _stroke_from_json(obj: Any, where: str, time_column: bool) -> Stroke:
    meta: dict = {}
    pts = obj
    if isinstance(obj, dict):
        if "points" not in obj:
            raise CurveError(f"{where}: a JSON object needs a 'points' list")
        pts = obj["points"]
        meta = {k: v for k, v in obj.items() if k != "points"}
    try:
        a = np.array(pts, dtype=float)
    except (TypeError, ValueError):
        raise CurveError(f"{where}: 'points' must be a list of [x, y, ...] number lists") from None
    if a.ndim != 2 or a.shape[1] < 2 or a.shape[1] > 4:
        raise CurveError(f"{where}: points must be [x, y], [x, y, z] or with a time; got shape {a.shape}")
    if time_column and a.shape[1] == 3:
        return Stroke(a[:, :2], a[:, 2], meta)
    if a.shape[1] == 4:
        return Stroke(a[:, :3], a[:, 3], meta)
    return Stroke(a, None, meta)


def _read_csv(text: str, where: str) -> Stroke:
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    rows = [[c.strip() for c in r if c.strip() != ""] for r in rows]
    rows = [r for r in rows if r]
    if not rows:
        raise CurveError(f"{where}: no points in the file")
    names = None
    try:
        float(rows[0][0])
    except ValueError:
        names = [c.lower() for c in rows[0]]
        rows = rows[1:]
    if not rows:
        raise CurveError(f"{where}: no points in the file")
    widths = {len(r) for r in rows}
    if len(widths) > 1:
        raise CurveError(f"{where}: every line must have the same number of columns, found {sorted(widths)}")
    try:
        a = np.array([[float(c) for c in r] for r in rows], dtype=float)
    except ValueError as err:
        raise CurveError(f"{where}: not a number: {err}") from None
    ncol = a.shape[1]
    if names is None:
        names = ["x", "y", "z", "t"][:ncol] if ncol <= 4 else None
    names = ["t" if n == "time" else n for n in (names or [])]
    if len(names) != ncol or "x" not in names or "y" not in names:
        raise CurveError(f"{where}: need columns x, y[, z][, t]; got {ncol} columns {names or ''}")
    cols = [names.index("x"), names.index("y")] + ([names.index("z")] if "z" in names else [])
    t = a[:, names.index("t")] if "t" in names else None
    return Stroke(a[:, cols], t)


def read_points(path: str | os.PathLike) -> Stroke:
    """Pen samples from a CSV, JSON or JSON-lines file (the first stroke)."""
    p = Path(path)
    text = _read_text(p)
    suffix = p.suffix.lower()
    if suffix == ".jsonl":
        return next(read_strokes(p))
    if suffix == ".json":
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as err:
            raise CurveError(f"{p}: not valid JSON: {err}") from None
        return _stroke_from_json(obj, str(p), time_column=False)
    return _read_csv(text, str(p))


def read_strokes(path: str | os.PathLike) -> Iterator[Stroke]:
    """Every stroke of a JSON-lines file, in order (``[x, y, t]`` samples)."""
    p = Path(path)
    text = _read_text(p)
    n = 0
    for i, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as err:
            raise CurveError(f"{p}, line {i}: not valid JSON: {err}") from None
        n += 1
        yield _stroke_from_json(obj, f"{p}, line {i}", time_column=True)
    if n == 0:
        raise CurveError(f"{p}: no strokes in the file")


def read_curve(path: str | os.PathLike) -> BSplineCurve:
    """A curve from its JSON file."""
    p = Path(path)
    try:
        obj = json.loads(_read_text(p))
    except json.JSONDecodeError as err:
        raise CurveError(f"{p}: not valid JSON: {err}") from None
    try:
        return BSplineCurve.from_dict(obj)
    except CurveError as err:
        raise CurveError(f"{p}: {err}") from None


def write_curve(curve: BSplineCurve, path: str | os.PathLike) -> None:
    """Write a curve as JSON, atomically (a temporary file renamed into place)."""
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(json.dumps(curve.to_dict()) + "\n")
    os.replace(tmp, p)


def load_curve_or_points(path: str | os.PathLike) -> BSplineCurve | Stroke:
    """A curve if the file is a curve JSON, else pen samples."""
    p = Path(path)
    if p.suffix.lower() == ".json":
        try:
            obj = json.loads(_read_text(p))
        except json.JSONDecodeError as err:
            raise CurveError(f"{p}: not valid JSON: {err}") from None
        if isinstance(obj, dict) and "poles" in obj:
            return read_curve(p)
        return _stroke_from_json(obj, str(p), time_column=False)
    return read_points(p)


def _read_text(p: Path) -> str:
    try:
        return p.read_text()
    except FileNotFoundError:
        raise CurveError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise CurveError(f"{p}: is a folder, not a file") from None
    except UnicodeDecodeError:
        raise CurveError(f"{p}: not a text file") from None
    except OSError as err:
        raise CurveError(f"{p}: cannot read: {err.strerror}") from None
