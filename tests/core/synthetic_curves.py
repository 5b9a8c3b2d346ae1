"""Synthetic test curves with known feature points, after the thesis's tests A-D.

Thesis ch. 5 (figures 5.2-5.5) validates the segmentation on curves "borrowed
from signal theory" with "sharp corners and singular points separated by
straight lines and circular arcs".  The figures' exact curves are not in the
text; these four are built here in that spirit, each from straight pieces and
circular arcs whose joins are known exactly:

* ``curve_a`` - a rectangular pulse train (90 degree corners);
* ``curve_b`` - a triangle / sawtooth wave with turns of 75 to 130 degrees;
* ``curve_c`` - lines and circular arcs: a semicircular bump meeting the line at
  right angles (corners), a tangent (G1) line-arc join, an arc-line corner;
* ``curve_d`` - singular points: a rectified "sine" made of semicircles, whose
  joins are cusps (the tangent reverses), then a straight run and a corner.

Each curve is sampled uniformly in arc length (a pen moving steadily, slower
near corners when ``slow_corners``), optionally with Gaussian tremor, and comes
with its features (sample index, kind) and its runs (pieces between joins).
Kinds of join: ``"corner"`` (tangent discontinuity), ``"cusp"`` (the tangent
reverses) - both must be found - and ``"smooth"`` (a tangent-continuous
line-arc join: only the curvature jumps; a segmentation may or may not mark it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["SyntheticCurve", "curve_a", "curve_b", "curve_c", "curve_d", "ALL_TESTS", "chord_params"]


@dataclass(frozen=True)
class SyntheticCurve:
    """Samples of a synthetic curve and the truth about it.

    ``joins[i]`` is ``(sample index, kind)`` of the join between ``runs[i]`` and
    ``runs[i + 1]``; ``runs[i]`` is ``(kind, first index, last index)`` with kind
    ``"line"`` or ``"arc"``.
    """

    name: str
    points: np.ndarray
    times: np.ndarray
    joins: tuple[tuple[int, str], ...]
    runs: tuple[tuple[str, int, int], ...]

    def params(self) -> np.ndarray:
        """Chord-length parameters of the samples (what the stroke fit uses)."""
        return chord_params(self.points)

    def required(self) -> np.ndarray:
        """Parameters of the features that must be found (corners and cusps)."""
        u = self.params()
        return np.array([u[i] for i, k in self.joins if k in ("corner", "cusp")])

    def optional(self) -> np.ndarray:
        u = self.params()
        return np.array([u[i] for i, k in self.joins if k == "smooth"])


def chord_params(X: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(np.diff(X, axis=0), axis=1)
    u = np.r_[0.0, np.cumsum(d)]
    return u / u[-1]


# ------------------------------------------------------------------ pieces
class _Path:
    """A path of lines and arcs, turned into samples at a fixed arc-length step."""

    def __init__(self, start=(0.0, 0.0), heading_deg=0.0):
        self.pos = np.array(start, float)
        self.heading = math.radians(heading_deg)
        self.pieces: list[tuple[str, float, float]] = []  # kind, length, curvature
        self.kinds: list[str] = []  # join kind before each piece after the first

    def line(self, length: float, turn_deg: float = 0.0, kind: str | None = None) -> "_Path":
        return self._add("line", length, 0.0, turn_deg, kind)

    def arc(self, radius: float, sweep_deg: float, turn_deg: float = 0.0, kind: str | None = None) -> "_Path":
        """Arc of ``radius`` turning by ``sweep_deg`` (positive: left)."""
        length = abs(math.radians(sweep_deg)) * radius
        return self._add("arc", length, math.copysign(1.0 / radius, sweep_deg), turn_deg, kind)

    def _add(self, kind, length, curv, turn_deg, join_kind):
        if self.pieces:
            if join_kind is None:
                join_kind = "corner" if abs(turn_deg) > 1e-9 else "smooth"
            self.kinds.append(join_kind)
        self.pieces.append((kind, length, curv, math.radians(turn_deg)))
        return self

    def sample(self, step: float) -> tuple[np.ndarray, list[int], list[int]]:
        """Samples, the index of each join, and the index where each piece ends."""
        pts = [self.pos.copy()]
        pos, head = self.pos.copy(), self.heading
        joins, ends = [], []
        for i, (kind, length, curv, turn) in enumerate(self.pieces):
            if i > 0:
                joins.append(len(pts) - 1)
                head += turn
            n = max(2, int(round(length / step)))
            ds = length / n
            for _ in range(n):
                if curv == 0.0:
                    pos = pos + ds * np.array([math.cos(head), math.sin(head)])
                else:
                    # exact arc step: chord of the arc
                    dh = curv * ds
                    chord = 2.0 * math.sin(dh / 2.0) / curv
                    pos = pos + chord * np.array([math.cos(head + dh / 2), math.sin(head + dh / 2)])
                    head += dh
                pts.append(pos.copy())
            ends.append(len(pts) - 1)
        return np.array(pts), joins, ends


def _finish(name, path: _Path, n: int, noise: float, seed: int, slow_corners: bool) -> SyntheticCurve:
    total = sum(p[1] for p in path.pieces)
    X, joins, ends = path.sample(total / n)
    rng = np.random.default_rng(seed)
    if noise > 0:
        X = X + noise * total * rng.normal(size=X.shape)
    # pen times: unit speed, slowed to 30 % within 3 % of the length around corners
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    speed = np.ones_like(s)
    if slow_corners:
        for j, k in zip(joins, path.kinds):
            if k in ("corner", "cusp"):
                speed = np.minimum(speed, 0.3 + 0.7 * np.clip(np.abs(s - s[j]) / (0.03 * s[-1]), 0, 1))
    dt = np.diff(s) / (0.5 * (speed[1:] + speed[:-1]))
    t = np.r_[0.0, np.cumsum(dt)] * 1000.0 / s[-1]
    runs = []
    start = 0
    for (kind, *_), end in zip(path.pieces, ends):
        runs.append((kind, start, end))
        start = end
    return SyntheticCurve(name, X, t, tuple(zip(joins, path.kinds)), tuple(runs))


def curve_a(n: int = 800, noise: float = 0.0, seed: int = 0, slow_corners: bool = False) -> SyntheticCurve:
    """Rectangular pulse train: two pulses of different width (8 corners of 90 degrees)."""
    p = _Path()
    p.line(1.0).line(1.0, 90).line(0.8, -90).line(1.0, -90).line(1.0, 90)
    p.line(0.7, 90).line(1.4, -90).line(0.7, -90).line(1.0, 90)
    return _finish("A", p, n, noise, seed, slow_corners)


def curve_b(n: int = 800, noise: float = 0.0, seed: int = 0, slow_corners: bool = False) -> SyntheticCurve:
    """Triangle / sawtooth wave with turns of 75 to 130 degrees (6 corners)."""
    p = _Path(heading_deg=30)
    p.line(1.2).line(1.0, -90).line(1.4, 120).line(0.9, -130).line(1.1, 75).line(1.0, -80).line(0.9, 100)
    return _finish("B", p, n, noise, seed, slow_corners)


def curve_c(n: int = 900, noise: float = 0.0, seed: int = 0, slow_corners: bool = False) -> SyntheticCurve:
    """Lines and circular arcs: a semicircular bump met at right angles (2 corners),
    a tangent line-arc join and an arc-line join (smooth, optional), an arc-line
    corner of 70 degrees."""
    p = _Path()
    p.line(1.0).arc(0.6, -180, 90).line(1.0, 90)  # bump: corners at both ends
    p.arc(1.0, 90, 0).line(1.0, 0)  # tangent join in, tangent join out
    p.arc(0.8, -60, 0).line(0.9, -70)  # smooth in, corner out
    return _finish("C", p, n, noise, seed, slow_corners)


def curve_d(n: int = 900, noise: float = 0.0, seed: int = 0, slow_corners: bool = False) -> SyntheticCurve:
    """Singular points: three semicircles standing on a line, joined at cusps
    (the tangent reverses), then a straight run after a right-angle corner and a
    final corner of 110 degrees."""
    p = _Path(heading_deg=90)
    p.arc(0.5, -180).arc(0.4, -180, 180, "cusp").arc(0.6, -180, 180, "cusp")
    p.line(1.2, 90).line(1.0, 110)
    return _finish("D", p, n, noise, seed, slow_corners)


ALL_TESTS = (curve_a, curve_b, curve_c, curve_d)
