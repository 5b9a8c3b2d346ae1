"""One JSON object a stroke: the JSON-lines loop shared by ``sketchwb segment --jsonl`` and ``sketch --jsonl``.

Each stroke of the file gives one line on standard output with its file line
number (``"line"``), its id where it has one (:func:`stroke_id`) and either the
command's result or ``"error"``; a bad line never stops the run.  The summary
goes to standard error; the exit status is 2 when any line failed.
"""

from __future__ import annotations

import json
import sys
from typing import Any, Callable

from sketchwb_core.bspline import CurveError

from .common import PROG, print_error

__all__ = ["run_stroke_lines", "stroke_id", "ID_KEYS"]


def run_stroke_lines(path: Any, one: Callable[[Any], dict], command: str) -> int:
    """Print ``one(stroke)`` (or the error it raised, a CurveError) for every stroke of ``path``; exit status."""
    from sketchwb_core.points_io import read_stroke_lines

    total = 0
    failed: list[int] = []
    for entry in read_stroke_lines(path):
        total += 1
        out: dict = {"line": entry.line}
        ident = stroke_id(entry.meta)
        if ident is not None:
            out["id"] = ident
        problem = entry.problem
        if problem is None:
            try:
                out.update(one(entry.stroke))
            except CurveError as err:
                problem = str(err)
        if problem is not None:
            out["error"] = problem
            failed.append(entry.line)
        print(json.dumps(out))
    if total == 0:
        raise CurveError(f"{path}: no strokes in the file")
    summary = f"{total} {_plural(total, 'stroke')}, {len(failed)} {_plural(len(failed), 'error')}"
    if failed:
        print_error(f"{summary} (file {_plural(len(failed), 'line')} {_line_list(failed)})")
        return 2
    print(f"{PROG} {command}: {summary}", file=sys.stderr)
    return 0


def _plural(n: int, word: str) -> str:
    return word if n == 1 else word + "s"


def _line_list(numbers: list[int], shown: int = 10) -> str:
    text = ", ".join(str(n) for n in numbers[:shown])
    return text + (f" and {len(numbers) - shown} more" if len(numbers) > shown else "")


#: The keys of the $1 gesture logs that name a stroke when it has no ``"id"``.
ID_KEYS = ("subject", "speed", "class", "rep")


def stroke_id(meta: dict) -> str | int | None:
    """A stroke's id: its ``"id"`` (a string or a whole number; other values as their JSON text),
    else its ``subject/speed/class/rep`` values joined by ``/``, else None.

    Examples
    --------
    >>> stroke_id({"subject": "s02", "speed": "fast", "class": "v", "rep": 3})
    's02/fast/v/3'
    """
    if "id" in meta:
        v = meta["id"]
        return v if isinstance(v, str) or (isinstance(v, int) and not isinstance(v, bool)) else _short(v)
    parts = [v if isinstance(v, str) else _short(v) for v in (meta[k] for k in ID_KEYS if k in meta)]
    return "/".join(parts) if parts else None


def _short(value: Any, limit: int = 40) -> str:
    text = json.dumps(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
