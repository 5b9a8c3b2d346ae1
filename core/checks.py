"""Checked numbers: one place for the messages that name a bad setting.

Every public entry point that takes a level, a tolerance, a threshold or a
count checks it with :func:`real_number` (or :func:`whole_number`), so the same
mistake reads the same everywhere, and no check lets a NaN through::

    >>> real_number("0.5", "tol", minimum=0)
    0.5
    >>> real_number(float("nan"), "tol", minimum=0)
    Traceback (most recent call last):
    ...
    sketchwb_core.bspline.CurveError: tol must be a finite number >= 0, got nan
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .bspline import CurveError

__all__ = ["real_number", "whole_number", "plane_points"]


def _bounds_text(minimum: float | None, maximum: float | None) -> str:
    if minimum is not None and maximum is not None:
        return f" in [{minimum:g}, {maximum:g}]"
    if minimum is not None:
        return f" >= {minimum:g}"
    if maximum is not None:
        return f" <= {maximum:g}"
    return ""


def real_number(value: Any, name: str, minimum: float | None = None, maximum: float | None = None) -> float:
    """``value`` as a finite float within ``[minimum, maximum]`` (either bound optional).

    Raises
    ------
    CurveError
        ``"<name> must be a number, got ..."`` for what is not a number;
        ``"<name> must be a finite number >= 0, got ..."`` (or ``in [a, b]``,
        ``<= b``, or just ``finite``) for NaN, infinities and values out of range.
    """
    if isinstance(value, bool):
        raise CurveError(f"{name} must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        raise CurveError(f"{name} must be a number, got {value!r}") from None
    ok = math.isfinite(x) and (minimum is None or x >= minimum) and (maximum is None or x <= maximum)
    if not ok:
        raise CurveError(f"{name} must be a finite number{_bounds_text(minimum, maximum)}, got {value!r}")
    return x


def whole_number(value: Any, name: str, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an int within ``[minimum, maximum]``; a float must be whole (``3.0`` is 3)."""
    x = real_number(value, name, minimum, maximum)
    if x != int(x):
        raise CurveError(f"{name} must be a whole number{_bounds_text(minimum, maximum)}, got {value!r}")
    return int(x)


def plane_points(points: Any, what: str, minimum: int = 0) -> np.ndarray:
    """``points`` as a float array of shape ``(N, 2)``, all finite, ``N >= minimum``.

    Raises
    ------
    CurveError
        ``"<what> takes plane points, shape (N, 2); got ..."``, ``"point k is not
        finite (NaN or infinity): ..."``, ``"<what> needs at least m points, got N"``.
    """
    try:
        X = np.array(points, dtype=float)
    except (TypeError, ValueError, OverflowError) as err:
        raise CurveError(f"{what} takes plane points (numbers): {err}") from None
    if X.ndim != 2 or X.shape[1] != 2:
        raise CurveError(f"{what} takes plane points, shape (N, 2); got {X.shape}")
    if not np.all(np.isfinite(X)):
        bad = int(np.argmax(~np.all(np.isfinite(X), axis=1)))
        raise CurveError(f"point {bad} is not finite (NaN or infinity): {X[bad].tolist()}")
    if X.shape[0] < minimum:
        raise CurveError(f"{what} needs at least {minimum} points, got {X.shape[0]}")
    return X
