"""Time budgets and progress reports for long computations.

Knot removal and the optimal-knot iterations take ``max_seconds`` and
``progress``: a :class:`TimeBudget` holds the deadline and the callback, the
loops ask :meth:`TimeBudget.expired` between their steps and call
:meth:`TimeBudget.report` after each one.  When the deadline has passed the
computation returns the best result it has so far, with a ``stopped`` message
(:meth:`TimeBudget.stop_message`) saying so, and warns (``RuntimeWarning``).

A deadline is only checked between steps; one step is not interrupted, so a
run may end a step's duration late.  :meth:`TimeBudget.expired` takes a
``reserve`` (the expected duration of the next step), so that loops whose steps
take long stop before a step that would end past the deadline; the budget's own
:attr:`TimeBudget.reserve` keeps time for the work after the loop (measuring the
result).

Examples
--------
>>> b = TimeBudget(None)
>>> b.expired(), b.limited
(False, False)
>>> TimeBudget(0).expired()
True
>>> TimeBudget(30).stop_message("41 of 87 removals")
'time budget of 30 s reached after 41 of 87 removals'
"""

from __future__ import annotations

import time
import warnings
from typing import Any, Callable, Optional

from .bspline import CurveError
from .checks import real_number

__all__ = ["TimeBudget", "BudgetExpired", "Progress", "as_budget"]

#: ``progress(done, total_or_None, message)``, called between the steps of a long computation.
Progress = Callable[[int, Optional[int], str], Any]


class BudgetExpired(Exception):
    """Raised inside a step (an optimiser's callback) to end it when the deadline has passed."""


class TimeBudget:
    """A deadline (``max_seconds`` from now, or none) and a progress callback.

    Parameters
    ----------
    max_seconds : float or None
        Seconds from now; ``None`` for no limit, ``0`` to stop at the first check.
    progress : callable, optional
        ``progress(done, total_or_None, message)``; called by :meth:`report`.

    Raises
    ------
    CurveError
        For a ``max_seconds`` that is not a finite number ``>= 0``, or a
        ``progress`` that is not callable.
    """

    def __init__(self, max_seconds: Any = None, progress: Optional[Progress] = None):
        self.max_seconds = None if max_seconds is None else real_number(max_seconds, "max_seconds", minimum=0)
        if progress is not None and not callable(progress):
            raise CurveError(f"progress must be a callable (done, total, message), got {type(progress).__name__}")
        self.progress = progress
        self.start = time.monotonic()
        #: Seconds kept for the work after the steps (an estimate set by the computation).
        self.reserve = 0.0

    @property
    def limited(self) -> bool:
        """Whether there is a deadline."""
        return self.max_seconds is not None

    def elapsed(self) -> float:
        """Seconds since the budget was made."""
        return time.monotonic() - self.start

    def remaining(self) -> float:
        """Seconds left (``inf`` without a limit; may be negative)."""
        if self.max_seconds is None:
            return float("inf")
        return self.max_seconds - self.elapsed()

    def expired(self, reserve: float = 0.0) -> bool:
        """True when fewer than ``reserve`` seconds, plus :attr:`reserve`, are left."""
        if self.max_seconds is None:
            return False
        return self.remaining() <= max(float(reserve), 0.0) + self.reserve

    def report(self, done: int, total: Optional[int], message: str) -> None:
        """Call the progress callback, if any."""
        if self.progress is not None:
            self.progress(int(done), None if total is None else int(total), str(message))

    def stop_message(self, after: str) -> str:
        """``"time budget of S s reached after <after>"``."""
        return f"time budget of {self.max_seconds:g} s reached after {after}"

    def warn(self, message: str, stacklevel: int = 3) -> None:
        """Warn (``RuntimeWarning``) that the result is the best one so far."""
        warnings.warn(f"{message}; returning the best result so far", RuntimeWarning, stacklevel=stacklevel)


def as_budget(max_seconds: Any = None, progress: Optional[Progress] = None,
              budget: Optional[TimeBudget] = None) -> TimeBudget:
    """``budget`` itself if given (a computation inside another shares its deadline), else a new one."""
    if budget is not None:
        return budget
    return TimeBudget(max_seconds, progress)
