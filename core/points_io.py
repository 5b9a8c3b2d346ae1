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
  :func:`read_strokes` stops at the first bad line; :func:`read_stroke_lines`
  checks each line on its own and goes on.

A row of points holds 2 to 4 JSON numbers (not strings or booleans), every row
as many.

Curves
------
JSON ``{"degree": 3, "knots": [...], "poles": [...], "weights": [...]?}``.

Limits
------
Every reader takes a regular file or a pipe (``/dev/stdin``, ``<(...)``) of at
most :data:`MAX_INPUT_BYTES` (256 MiB); a device (``/dev/zero``), a socket or a
larger file is refused before it is read whole.  JSON lines are read line by
line, each of at most :data:`MAX_LINE_BYTES` (64 MiB).  In JSON, ``NaN``,
``Infinity``, numbers beyond the float range (``1e400``, a 400-digit integer)
and nesting deeper than Python's recursion limit are refused.  Each refusal is
a :class:`~sketchwb_core.bspline.CurveError` whose one line names the file.
Curves are written through :mod:`sketchwb_core.atomic_write`.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import stat
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Callable, Iterator

import numpy as np

from .atomic_write import OutputError, write_text
from .bspline import BSplineCurve, CurveError

__all__ = [
    "Stroke",
    "read_points",
    "read_strokes",
    "read_stroke_lines",
    "StrokeLine",
    "read_curve",
    "write_curve",
    "load_curve_or_points",
    "MAX_INPUT_BYTES",
    "MAX_LINE_BYTES",
]

#: The largest points or curve file read (bytes); a larger one is refused.
MAX_INPUT_BYTES = 256 * 2**20

#: The longest line of a JSON-lines file (bytes); reading stops at a longer one.
MAX_LINE_BYTES = 64 * 2**20

_READ_CHUNK = 2**20


@dataclass
class Stroke:
    """Pen samples: positions ``(N, 2|3)``, optional times ``(N,)``, and metadata."""

    xy: np.ndarray
    t: np.ndarray | None = None
    meta: dict = field(default_factory=dict)


def _stroke_from_json(obj: Any, time_column: bool) -> Stroke:
    """The stroke of a parsed JSON value: ``{"points": rows, ...}`` or a bare list of rows.

    Raises
    ------
    CurveError
        With the reason only (the caller names the file and line).
    """
    meta: dict = {}
    pts = obj
    if isinstance(obj, dict):
        if "points" not in obj:
            raise CurveError("the object has no 'points' key")
        pts = obj["points"]
        meta = {k: v for k, v in obj.items() if k != "points"}
    elif not isinstance(obj, list):
        raise CurveError(f"expected an object with a 'points' list (or a list of points), got {_short(obj)}")
    a = _points_array(pts)
    if time_column and a.shape[1] == 3:
        return Stroke(a[:, :2], a[:, 2], meta)
    if a.shape[1] == 4:
        return Stroke(a[:, :3], a[:, 3], meta)
    return Stroke(a, None, meta)


def _points_array(rows: Any) -> np.ndarray:
    """``rows`` (``[[x, y], ...]``, 2 to 4 numbers a row, all rows alike) as a float array, checked row by row."""
    if not isinstance(rows, list):
        raise CurveError(f"'points' must be a list of [x, y, ...] rows, got {_short(rows)}")
    if not rows:
        raise CurveError("'points' is empty")
    width = None
    for i, row in enumerate(rows):
        if not isinstance(row, list):
            raise CurveError(f"points[{i}] must be a list [x, y, ...], got {_short(row)}")
        if width is None:
            width = len(row)
            if not 2 <= width <= 4:
                raise CurveError(f"points must be [x, y], [x, y, z] or with a time; points[0] has {width} values")
        elif len(row) != width:
            raise CurveError(f"points[{i}] has {len(row)} values, points[0] has {width}")
        for v in row:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise CurveError(f"points[{i}] holds {_short(v)}, not a number")
    return np.array(rows, dtype=float)  # finite: the JSON parser refuses NaN, infinities and huge integers


def _short(value: Any, limit: int = 40) -> str:
    text = json.dumps(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _read_csv(text: str, where: str) -> Stroke:
    try:
        rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    except csv.Error as err:
        raise CurveError(f"{where}: not a CSV points file: {err}") from None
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
    bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
    if bad.size:
        raise CurveError(f"{where}: data row {bad[0] + 1} is not finite (NaN or infinity): {rows[bad[0]]}")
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
    suffix = p.suffix.lower()
    if suffix == ".jsonl":
        return next(read_strokes(p))
    text = _read_text(p)
    if suffix == ".json":
        return _named(str(p), lambda: _stroke_from_json(_loads(text), time_column=False))
    return _read_csv(text, str(p))


@dataclass
class StrokeLine:
    """One non-blank line of a JSON-lines stroke file, as :func:`read_stroke_lines` yields it.

    Attributes
    ----------
    line : int
        The line's number in the file (from 1).
    stroke : Stroke or None
        The stroke, or None if the line cannot be used.
    meta : dict
        The object's keys other than ``points`` (empty if it is no JSON object).
    problem : str or None
        Why the line cannot be used (one line, without the file's name), or None.
    """

    line: int
    stroke: Stroke | None
    meta: dict
    problem: str | None = None


def read_stroke_lines(path: str | os.PathLike) -> Iterator[StrokeLine]:
    """Every non-blank line of a JSON-lines stroke file, each checked on its own (a bad line does not stop the rest).

    The file is read line by line (a pipe works, and need not end); a line
    longer than :data:`MAX_LINE_BYTES` ends the reading with a problem saying so.

    Parameters
    ----------
    path : str or os.PathLike
        One JSON object a line, ``{"points": [[x, y, t], ...], ...}``; the
        third value is the time, four values are ``x, y, z, t``.

    Yields
    ------
    StrokeLine
        The stroke, or the reason the line cannot be used.

    Raises
    ------
    CurveError
        If the file cannot be opened or is no regular file or pipe (a device).
    """
    p = Path(path)
    with open(_open_input(p), "rb", closefd=True) as fh:
        number = 0
        while True:
            try:
                raw = fh.readline(MAX_LINE_BYTES + 1)
            except OSError as err:
                yield StrokeLine(number + 1, None, {}, f"cannot read the file: {err.strerror or err}; stopped here")
                return
            if not raw:
                return
            number += 1
            if len(raw) > MAX_LINE_BYTES:
                yield StrokeLine(number, None, {}, f"the line is longer than {_mib(MAX_LINE_BYTES)}; stopped here")
                return
            try:
                text = raw.decode("utf-8-sig" if number == 1 else "utf-8")
            except UnicodeDecodeError:
                yield StrokeLine(number, None, {}, "not UTF-8 text")
                continue
            if text.strip():
                yield _stroke_line(number, text)


def _stroke_line(number: int, text: str) -> StrokeLine:
    try:
        obj = _loads(text)
    except CurveError as err:
        return StrokeLine(number, None, {}, str(err))
    meta = {k: v for k, v in obj.items() if k != "points"} if isinstance(obj, dict) else {}
    try:
        return StrokeLine(number, _stroke_from_json(obj, time_column=True), meta)
    except CurveError as err:
        return StrokeLine(number, None, meta, str(err))


def read_strokes(path: str | os.PathLike) -> Iterator[Stroke]:
    """Every stroke of a JSON-lines file, in order (``[x, y, t]`` samples).

    Raises
    ------
    CurveError
        At the first line that cannot be used, naming the file and the line;
        for a file without strokes.
    """
    p = Path(path)
    n = 0
    for entry in read_stroke_lines(p):
        if entry.problem is not None:
            raise CurveError(f"{p}, line {entry.line}: {entry.problem}")
        n += 1
        yield entry.stroke
    if n == 0:
        raise CurveError(f"{p}: no strokes in the file")


def read_curve(path: str | os.PathLike) -> BSplineCurve:
    """A curve from its JSON file."""
    p = Path(path)
    text = _read_text(p)
    return _named(str(p), lambda: _curve_from_json(_loads(text)))


def write_curve(curve: BSplineCurve, path: str | os.PathLike) -> None:
    """Write a curve as JSON through :func:`sketchwb_core.atomic_write.atomic_output`.

    Raises
    ------
    OutputError
        If ``path`` is not a regular file or a new name in a writable folder,
        or the write fails (a full disk); the old file is then left as it was.
    """
    try:
        text = json.dumps(curve.to_dict(), allow_nan=False)
    except ValueError:
        raise OutputError(f"cannot write {path}: the curve has NaN or infinite values") from None
    write_text(path, text + "\n")


def load_curve_or_points(path: str | os.PathLike) -> BSplineCurve | Stroke:
    """A curve if the file is a curve JSON, else pen samples."""
    p = Path(path)
    if p.suffix.lower() != ".json":
        return read_points(p)
    text = _read_text(p)

    def parse() -> BSplineCurve | Stroke:
        obj = _loads(text)
        if isinstance(obj, dict) and "poles" in obj:
            return _curve_from_json(obj)
        return _stroke_from_json(obj, time_column=False)

    return _named(str(p), parse)


def _curve_from_json(obj: Any) -> BSplineCurve:
    try:
        return BSplineCurve.from_dict(obj)
    except OverflowError as err:
        raise CurveError(str(err)) from None


def _named(where: str, parse: Callable[[], Any]) -> Any:
    """``parse()``, its :class:`CurveError` prefixed with ``where`` (the file)."""
    try:
        return parse()
    except CurveError as err:
        raise CurveError(f"{where}: {err}") from None


class _NotFinite(Exception):
    """A JSON number token that is no finite float (raised by the parse hooks)."""

    def __init__(self, token: str, why: str) -> None:
        super().__init__(token)
        self.token, self.why = token, why


def _constant(token: str) -> Any:
    raise _NotFinite(token, "not a finite number")


def _finite_float(token: str) -> float:
    x = float(token)
    if not math.isfinite(x):
        raise _NotFinite(token, "not finite (beyond the float range)")
    return x


#: Integers longer than this (digits) cannot be a float.
_MAX_INT_DIGITS = 310


def _bounded_int(token: str) -> int:
    if len(token.lstrip("-")) > _MAX_INT_DIGITS:
        raise _NotFinite(token, "not finite (beyond the float range)")
    n = int(token)
    if abs(n) > sys.float_info.max:
        raise _NotFinite(token, "not finite (beyond the float range)")
    return n


def _loads(text: str) -> Any:
    """``json.loads`` of a points or curve file; every failure a one-line :class:`CurveError`."""
    try:
        return json.loads(text, parse_constant=_constant, parse_float=_finite_float, parse_int=_bounded_int)
    except _NotFinite as err:
        token = err.token if len(err.token) <= 24 else f"{err.token[:12]}... ({len(err.token)} characters)"
        raise CurveError(f"the number {token} is {err.why}") from None
    except RecursionError:
        raise CurveError("not valid JSON: nested too deeply") from None
    except json.JSONDecodeError as err:
        raise CurveError(f"not valid JSON: {err}") from None


def _read_text(p: Path) -> str:
    """The text of ``p``: a regular file or a pipe of at most :data:`MAX_INPUT_BYTES`, UTF-8."""
    data = _read_bytes(p)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise CurveError(f"{p}: not a text file (not UTF-8)") from None
    return text.replace("\r\n", "\n").replace("\r", "\n")


def _read_bytes(p: Path) -> bytes:
    with open(_open_input(p), "rb", buffering=0, closefd=True) as fh:
        return _read_at_most(fh, p)


def _open_input(p: Path) -> int:
    """A descriptor of ``p`` for reading, refused unless it is a regular file or a pipe (:func:`_check_input_kind`)."""
    try:
        # O_NONBLOCK: opening a named pipe without a writer must not wait for one
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise CurveError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise CurveError(f"{p}: is a folder, not a file") from None
    except OSError as err:
        raise CurveError(f"{p}: cannot read: {err.strerror or err}") from None
    try:
        _check_input_kind(fd, p)
    except BaseException:
        os.close(fd)
        raise
    return fd


def _check_input_kind(fd: int, p: Path) -> None:
    """Refuse a folder, a device, a socket or a file over the limit; a pipe is made blocking."""
    st = os.fstat(fd)
    if stat.S_ISDIR(st.st_mode):
        raise CurveError(f"{p}: is a folder, not a file")
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISFIFO(st.st_mode)):
        raise CurveError(f"{p}: cannot read: not a regular file or a pipe (a device or a socket)")
    if stat.S_ISFIFO(st.st_mode) and hasattr(os, "set_blocking"):
        os.set_blocking(fd, True)
    if stat.S_ISREG(st.st_mode) and st.st_size > MAX_INPUT_BYTES:
        raise CurveError(f"{p}: the file is larger than {_mib(MAX_INPUT_BYTES)}, the most sketchwb reads")


def _read_at_most(fh: IO[bytes], p: Path) -> bytes:
    chunks: list[bytes] = []
    size = 0
    while True:
        try:
            chunk = fh.read(min(_READ_CHUNK, MAX_INPUT_BYTES + 1 - size))
        except OSError as err:
            raise CurveError(f"{p}: cannot read: {err.strerror or err}") from None
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)
        size += len(chunk)
        if size > MAX_INPUT_BYTES:
            raise CurveError(f"{p}: the input is larger than {_mib(MAX_INPUT_BYTES)}, the most sketchwb reads")


def _mib(n: int) -> str:
    return f"{n / 2**20:g} MiB"
