"""Shared helpers of the benchmark scripts: medians of repeated runs, and tables.

Times are wall-clock seconds from :func:`time.perf_counter`.  The machine the
project runs on has two noisy cores, so every figure is a *median* of repeated
runs (the garbage collector is paused during each run, as :mod:`timeit` does),
and the scripts print the number of runs beside it.  Nothing here asserts on
time: the benchmarks print tables for people to read.
"""

from __future__ import annotations

import gc
import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

__all__ = ["Timing", "time_once", "median_time", "fmt_time", "fmt_ratio", "print_table"]


@dataclass(frozen=True)
class Timing:
    """Median and minimum of ``runs`` timed calls, in seconds."""

    median: float
    minimum: float
    runs: int


def time_once(fn: Callable[[], Any]) -> tuple[float, Any]:
    """Seconds taken by one call of ``fn`` (GC paused) and its result."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter()
        out = fn()
        t1 = time.perf_counter()
    finally:
        if was_enabled:
            gc.enable()
    return t1 - t0, out


def median_time(
    fn: Callable[[], Any],
    *,
    min_runs: int = 5,
    max_runs: int = 200,
    budget: float = 0.3,
    warmup: int = 1,
) -> Timing:
    """Median of repeated calls of ``fn``.

    ``warmup`` untimed calls come first (so caches are filled); then at least
    ``min_runs`` and at most ``max_runs`` timed calls, stopping once ``budget``
    seconds have been spent.
    """
    for _ in range(warmup):
        fn()
    times: list[float] = []
    spent = 0.0
    while len(times) < min_runs or (len(times) < max_runs and spent < budget):
        dt, _ = time_once(fn)
        times.append(dt)
        spent += dt
    times.sort()
    n = len(times)
    med = times[n // 2] if n % 2 else 0.5 * (times[n // 2 - 1] + times[n // 2])
    return Timing(med, times[0], n)


def fmt_time(seconds: float | None) -> str:
    """``12.3 us`` / ``4.56 ms`` / ``7.89 s``; ``-`` for ``None``."""
    if seconds is None:
        return "-"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.1f} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"


def fmt_ratio(x: float | None) -> str:
    if x is None:
        return "-"
    return f"{x:.3g}"


def print_table(
    title: str, headers: Sequence[str], rows: Sequence[Sequence[Any]], notes: Sequence[str] = ()
) -> None:
    """Print a plain-text table: the title over a ``=`` rule, the header over a ``-``
    rule, the rows, then the notes indented by two spaces."""
    cells = [[str(h) for h in headers]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]

    def line(r: Sequence[str]) -> str:
        # first column left-aligned (row labels), the others right-aligned (numbers)
        out = [c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))]
        return "  ".join(out).rstrip()

    print()
    print(title)
    print("=" * len(title))
    print(line(cells[0]))
    print("  ".join("-" * w for w in widths))
    for r in cells[1:]:
        print(line(r))
    for n in notes:
        print(f"  {n}")
