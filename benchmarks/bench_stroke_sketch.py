"""Benchmark of the stroke-to-sketch pipeline on real pen strokes: prints tables, asserts nothing.

Run from the checkout::

    .venv/bin/python benchmarks/bench_stroke_sketch.py             # every stroke of the classes below
    .venv/bin/python benchmarks/bench_stroke_sketch.py --quick     # every 4th stroke
    .venv/bin/python benchmarks/bench_stroke_sketch.py --data DIR  # the folder holding strokes/

For the classes of ``DIR/strokes/dollar1-s02-s05.jsonl`` whose name implies the
number of interior corners (caret 1, v 1, check 1, x 2, brackets 2, triangle 2,
rectangle 3, star 4, circle 0), :func:`sketchwb_core.stroke_sketch.sketch_stroke`
is run on each stroke (with its pen times) and the table gives, per class:

* ``lines``: the share of strokes that became exactly the implied number of
  lines and nothing else (corners + 1 for an open class; for the closed
  classes triangle, rectangle and star, drawn from a corner and back to it,
  corners + 1 as well: 3, 4, 5);
* ``+closed``: the same, and the profile is closed for the closed classes;
* ``rect axes``: rectangles only, the share of 4-line sketches with two
  horizontal and two vertical lines, or with the directions of all four lines
  tied by perpendicular / parallel constraints (a rotated rectangle);
* ``circle``: circles only, the share that became one circle;
* time per stroke (median and 95th percentile, one run each).

One table for subjects s02-s03 (on which the defaults were tuned), one for
s04-s05 (held out).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
for p in (str(ROOT), str(HERE)):
    if p not in sys.path:
        sys.path.insert(0, p)

from _timing import print_table  # noqa: E402

from sketchwb_core.bspline import CurveError  # noqa: E402
from sketchwb_core.stroke_sketch import sketch_stroke  # noqa: E402

#: Implied interior corner counts (../shared/data/README.md).
CORNERS = {
    "caret": 1, "v": 1, "check": 1, "x": 2, "left_sq_bracket": 2, "right_sq_bracket": 2,
    "triangle": 2, "rectangle": 3, "star": 4, "circle": 0,
}
#: Classes drawn from a corner round and back to it: one more line than interior corners, closed.
CLOSED = {"triangle", "rectangle", "star"}
STROKES = Path("strokes") / "dollar1-s02-s05.jsonl"
SPLITS = {"s02-s03 (defaults tuned here)": ("s02", "s03"), "s04-s05 (held out)": ("s04", "s05")}


def expected_lines(cls: str) -> int:
    """Lines a polyline class should become."""
    return CORNERS[cls] + 1


def rectangle_axes(sk) -> bool:
    """Four lines whose directions are all fixed by the constraints: two horizontal and two
    vertical, or tied to each other by perpendicular / parallel constraints (a rotated rectangle)."""
    lines = [i for i, p in enumerate(sk.primitives) if p.type == "line"]
    if len(lines) != 4:
        return False
    parent: dict = {i: i for i in lines + ["axes"]}

    def find(i):
        while parent[i] != i:
            i = parent[i]
        return i

    for c in sk.constraints:
        if c.type in ("horizontal", "vertical"):
            parent[find(c.primitives[0])] = find("axes")
        elif c.type in ("perpendicular", "parallel"):
            a, b = c.primitives
            parent[find(a)] = find(b)
    roots = {find(i) for i in lines}
    return len(roots) == 1


def evaluate(entries: list[dict]) -> dict:
    """Per class: counts of the scores above and the times."""
    out: dict = {}
    for e in entries:
        cls = e["class"]
        P = np.asarray(e["points"], dtype=float)
        row = out.setdefault(cls, {"n": 0, "lines": 0, "closed": 0, "axes": 0, "circle": 0, "errors": 0,
                                   "times": []})
        row["n"] += 1
        t0 = time.perf_counter()
        try:
            sk = sketch_stroke(P[:, :2], P[:, 2] if P.shape[1] > 2 else None)
        except CurveError:
            row["errors"] += 1
            continue
        row["times"].append(time.perf_counter() - t0)
        kinds = sk.counts()
        if cls == "circle":
            row["circle"] += kinds == {"circle": 1}
            continue
        right = kinds == {"line": expected_lines(cls)}
        row["lines"] += right
        row["closed"] += right and (sk.closed or cls not in CLOSED)
        if cls == "rectangle" and right:
            row["axes"] += rectangle_axes(sk)
    return out


def table(result: dict, title: str) -> None:
    rows = []
    tot = {"n": 0, "lines": 0, "closed": 0}
    times: list[float] = []
    for cls in CORNERS:
        r = result.get(cls)
        if not r:
            continue
        n = r["n"]
        times += r["times"]
        t = np.array(r["times"]) if r["times"] else np.zeros(1)
        if cls != "circle":
            tot["n"] += n
            tot["lines"] += r["lines"]
            tot["closed"] += r["closed"]
        rows.append([
            cls, str(n),
            "-" if cls == "circle" else f"{r['lines'] / n:.2f}",
            "-" if cls == "circle" else f"{r['closed'] / n:.2f}",
            f"{r['axes'] / n:.2f}" if cls == "rectangle" else "-",
            f"{r['circle'] / n:.2f}" if cls == "circle" else "-",
            str(r["errors"]),
            f"{1e3 * float(np.median(t)):.0f} ms", f"{1e3 * float(np.percentile(t, 95)):.0f} ms",
        ])
    if tot["n"]:
        t = np.array(times)
        rows.append(["polyline classes", str(tot["n"]), f"{tot['lines'] / tot['n']:.2f}",
                     f"{tot['closed'] / tot['n']:.2f}", "-", "-", "-",
                     f"{1e3 * float(np.median(t)):.0f} ms", f"{1e3 * float(np.percentile(t, 95)):.0f} ms"])
    print_table(title, ["class", "strokes", "lines", "+closed", "rect axes", "circle", "errors", "time median",
                        "time p95"], rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="every 4th stroke")
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data", help="folder holding strokes/")
    args = ap.parse_args(argv)
    path = args.data / STROKES
    if not path.is_file():
        print(f"no stroke data at {path}: nothing to measure")
        return 0
    entries = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    entries = [e for e in entries if e.get("class") in CORNERS]
    if args.quick:
        entries = entries[::4]
    for title, subjects in SPLITS.items():
        table(evaluate([e for e in entries if e.get("subject") in subjects]), f"Stroke to sketch, {title}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
