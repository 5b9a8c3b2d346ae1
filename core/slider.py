"""The level slider: display points of the curve at any real level, fast.

Evaluation is linear in the poles, so the fractional-level curve
:math:`f^{j+t} = (1 - t) f^j + t f^{j+1}` (thesis 4.5) evaluated at fixed
display parameters is the same blend of the two integer levels' display
points.  :class:`LevelSlider` evaluates each integer level once, when the slider
first reaches it, and every later step costs one blend of two ``(N, d)`` arrays:
a few microseconds for a thousand display points, whatever the pole count.
"""

from __future__ import annotations

import math

import numpy as np

from .bspline import BSplineCurve, CurveError
from .multires import Multiresolution, parse_continuity, poles_to_curve

__all__ = ["LevelSlider"]


class LevelSlider:
    """Display points of ``mr`` at real levels, for a fixed continuity.

    Parameters
    ----------
    mr : Multiresolution
        The decomposed curve.
    n_points : int
        Number of display points, equally spaced in the parameter.
    continuity : {"none", "C0", "C1", "C2"}
        End conditions (thesis 4.7).
    """

    def __init__(self, mr: Multiresolution, n_points: int = 1000, continuity: str = "none"):
        if n_points < 2:
            raise CurveError(f"a slider needs at least 2 display points, got {n_points}")
        self.mr = mr
        self.continuity = parse_continuity(continuity)
        self.u = np.linspace(0.0, 1.0, int(n_points))
        self._points: dict[int, np.ndarray] = {}

    def _level_points(self, j: int) -> np.ndarray:
        pts = self._points.get(j)
        if pts is None:
            pts = poles_to_curve(self.mr.poles(j, self.continuity), j)(self.u)
            self._points[j] = pts
        return pts

    def points(self, level: float) -> np.ndarray:
        """Display points ``(n_points, d)`` of the curve at the real ``level``."""
        L = float(level)
        lo, hi = self.mr.lowest, self.mr.finest
        if not (math.isfinite(L) and lo <= L <= hi):
            raise CurveError(f"level must be a number in [{lo}, {hi}], got {level!r}")
        j = math.floor(L)
        t = L - j
        if t == 0.0:
            return self._level_points(j)
        return (1.0 - t) * self._level_points(j) + t * self._level_points(j + 1)

    def curve(self, level: float) -> BSplineCurve:
        """The curve itself at ``level`` (for committing the slider's choice)."""
        return self.mr.curve(level, self.continuity)
