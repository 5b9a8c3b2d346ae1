"""The level slider: display points of the curve at any real level, fast.

Evaluation is linear in the poles, so the fractional-level curve
:math:`f^{j+t} = (1 - t) f^j + t f^{j+1}` (thesis 4.5) evaluated at fixed
display parameters is the same blend of the two integer levels' display
points.  :class:`LevelSlider` evaluates each integer level once, when the slider
first reaches it, and every further step costs one blend of two ``(N, d)`` arrays:
a few microseconds for a thousand display points, whatever the pole count.
"""

from __future__ import annotations

import math

import numpy as np

from .bspline import BSplineCurve
from .checks import real_number, whole_number
from .multires import Multiresolution, parse_continuity, poles_to_curve

__all__ = ["LevelSlider", "MAX_DISPLAY_POINTS"]

#: The most display points a slider keeps per level (a display, not an integration).
MAX_DISPLAY_POINTS = 1_000_000


class LevelSlider:
    """Display points of ``mr`` at real levels, for a fixed continuity.

    Parameters
    ----------
    mr : Multiresolution
        The decomposed curve.
    n_points : int
        Number of display points, equally spaced in the parameter: a whole
        number in ``[2,`` :data:`MAX_DISPLAY_POINTS` ``]``.
    continuity : {"none", "C0", "C1", "C2"}
        End conditions (thesis 4.7).
    """

    def __init__(self, mr: Multiresolution, n_points: int = 1000, continuity: str = "none"):
        n = whole_number(n_points, "the number of display points", 2, MAX_DISPLAY_POINTS)
        self.mr = mr
        self.continuity = parse_continuity(continuity)
        self.u = np.linspace(0.0, 1.0, n)
        self._points: dict[int, np.ndarray] = {}

    def _level_points(self, j: int) -> np.ndarray:
        pts = self._points.get(j)
        if pts is None:
            pts = poles_to_curve(self.mr.poles(j, self.continuity), j)(self.u)
            self._points[j] = pts
        return pts

    def points(self, level: float) -> np.ndarray:
        """Display points ``(n_points, d)`` of the curve at the real ``level``
        (a finite number in ``[lowest, finest]``)."""
        L = real_number(level, "level", self.mr.lowest, self.mr.finest)
        j = math.floor(L)
        t = L - j
        if t == 0.0:
            return self._level_points(j)
        return (1.0 - t) * self._level_points(j) + t * self._level_points(j + 1)

    def curve(self, level: float) -> BSplineCurve:
        """The curve itself at ``level`` (for committing the slider's choice)."""
        return self.mr.curve(level, self.continuity)
