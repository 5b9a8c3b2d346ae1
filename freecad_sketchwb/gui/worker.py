"""Readouts computed off the GUI thread: the newest request wins, stale results are dropped.

Every task panel computes its cheap preview in the GUI thread and hands the
expensive readout (deviation, knot removal, segmentation, curvature plot) to a
:class:`LatestJob`:

* :meth:`LatestJob.submit` starts ``fn(report)`` in a worker thread (one per
  job, at most one running per :class:`LatestJob`).  A new submit supersedes
  the running job: that job is interrupted (:func:`interrupt`: an exception
  raised in its thread at the next Python bytecode, so a core computation in
  pure Python stops within milliseconds; a numpy / scipy call in C finishes
  first) and the new one starts as soon as the old thread has gone.
* The job may call ``report(value)`` with partial results (a fast bound before
  the certified value); the GUI thread delivers them and the final value to
  the panel's callbacks from a :class:`QtCore.QTimer` poll, never from the
  worker, so the panel touches Qt and Coin only in the GUI thread.  Results of
  a superseded job are never delivered.
* :meth:`LatestJob.cancel` (the panel's Cancel / close) drops the pending job
  and interrupts the running one: nothing of the panel keeps computing.

:func:`running_jobs` counts the worker threads alive (tests wait for it to reach 0
after a Cancel).  Pure-Python work in a thread still holds the GIL between
switches (``sys.getswitchinterval``, 5 ms), so the GUI loop keeps running, but
slower; the GUI test measures the longest event-loop gap per command.
"""

from __future__ import annotations

import ctypes
import threading
import time
from typing import Any, Callable, Hashable

from PySide import QtCore

__all__ = ["Cancelled", "LatestJob", "running_jobs", "interrupt", "POLL_MS"]

#: How often the GUI thread looks for finished work.
POLL_MS = 15

_LIVE: set = set()
_LIVE_LOCK = threading.Lock()


class Cancelled(BaseException):
    """Raised inside a superseded or cancelled job (a BaseException: ``except Exception`` in
    core code does not swallow it)."""


def running_jobs() -> int:
    """Worker threads of sketchwb panels still alive."""
    with _LIVE_LOCK:
        return sum(1 for j in _LIVE if j.thread.is_alive())


def interrupt(thread: threading.Thread) -> bool:
    """Raise :class:`Cancelled` in ``thread`` at its next Python bytecode (CPython's
    ``PyThreadState_SetAsyncExc``); False when the thread is gone."""
    if thread.ident is None or not thread.is_alive():
        return False
    n = ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(thread.ident), ctypes.py_object(Cancelled))
    if n > 1:  # cannot happen for one id; undo as the API asks
        ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(thread.ident), None)
        return False
    return n == 1


class _Job:
    def __init__(self, key: Hashable, fn: Callable, on_done: Callable, on_partial: Callable | None, name: str):
        self.key, self.fn, self.on_done, self.on_partial = key, fn, on_done, on_partial
        self.cancelled = False
        self.done = False
        self.value: Any = None
        self.error: BaseException | None = None
        self.partials: list = []
        self.started = time.perf_counter()
        self.ms = 0.0
        self.lock = threading.Lock()
        self.interruptible = False
        self.thread = threading.Thread(target=self._run, name=name, daemon=True)

    def report(self, value: Any) -> None:
        if self.cancelled:
            raise Cancelled()
        with self.lock:
            self.partials.append(value)

    def _run(self) -> None:
        try:
            try:
                with self.lock:
                    self.interruptible = not self.cancelled
                if not self.interruptible:
                    raise Cancelled()
                value = self.fn(self.report)
                error = None
            except Cancelled:
                value, error = None, Cancelled()
            except Exception as err:  # a CurveError, or a core failure shown instead of a traceback
                value, error = None, err
            finally:
                with self.lock:
                    self.interruptible = False
                    # clear an interrupt that was requested but not yet raised
                    ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(threading.get_ident()), None)
        except Cancelled:  # raised in the finally block above: the job was cancelled anyway
            value, error = None, Cancelled()
        self.ms = (time.perf_counter() - self.started) * 1e3
        self.value, self.error = value, error
        self.done = True
        with _LIVE_LOCK:
            _LIVE.discard(self)

    def start(self) -> None:
        with _LIVE_LOCK:
            _LIVE.add(self)
        self.thread.start()

    def cancel(self) -> None:
        with self.lock:
            self.cancelled = True
            if self.interruptible:
                interrupt(self.thread)

    def take_partials(self) -> list:
        with self.lock:
            out, self.partials = self.partials, []
        return out


class LatestJob:
    """One readout of a panel: at most one worker running, the newest request wins.

    ``parent`` owns the poll timer (the panel's form); callbacks run in the GUI thread:
    ``on_done(key, value, error, ms)`` once per job that was not superseded,
    ``on_partial(key, value)`` for each ``report(value)`` the job made.
    """

    def __init__(self, parent, name: str = "sketchwb-readout", poll_ms: int = POLL_MS):
        self.name = name
        self._running: _Job | None = None
        self._pending: _Job | None = None
        self._timer = QtCore.QTimer(parent)
        self._timer.setInterval(int(poll_ms))
        self._timer.timeout.connect(self._poll)
        self.closed = False

    # ----------------------------------------------------------- state
    @property
    def busy(self) -> bool:
        """A job is waiting or running whose result has not been delivered."""
        return self._pending is not None or (self._running is not None and not self._running.cancelled)

    @property
    def key(self) -> Hashable | None:
        """The key of the newest job asked for (None: none outstanding)."""
        job = self._pending or (self._running if self._running is not None and not self._running.cancelled else None)
        return None if job is None else job.key

    def elapsed(self) -> float:
        """Seconds since the newest outstanding job was asked for (0 when idle)."""
        job = self._pending or self._running
        return 0.0 if job is None or not self.busy else time.perf_counter() - job.started

    # ----------------------------------------------------------- control
    def submit(self, key: Hashable, fn: Callable, on_done: Callable, on_partial: Callable | None = None) -> None:
        """Compute ``fn(report)`` in a worker for ``key``; supersedes what runs unless it is for the same key."""
        if self.closed:
            return
        run = self._running
        if self._pending is None and run is not None and not run.cancelled and run.key == key:
            return  # already computing exactly this
        if run is not None and not run.cancelled:
            run.cancel()
        self._pending = _Job(key, fn, on_done, on_partial, self.name)
        self._start_pending()
        self._timer.start()

    def cancel(self) -> None:
        """Drop the pending job, interrupt the running one; nothing is delivered."""
        self._pending = None
        if self._running is not None:
            self._running.cancel()

    def close(self) -> None:
        self.cancel()
        self.closed = True
        self._timer.stop()

    def _start_pending(self) -> None:
        if self._running is not None:
            if not self._running.done:
                return  # it was interrupted; the poll starts the pending one once it has gone
            self._running = None
        job, self._pending = self._pending, None
        if job is not None:
            job.started = time.perf_counter()
            self._running = job
            job.start()

    def _poll(self) -> None:
        job = self._running
        if job is not None:
            if not job.cancelled and job.on_partial is not None:
                for value in job.take_partials():
                    if job.cancelled or self.closed:
                        break
                    job.on_partial(job.key, value)
            if job.done:
                self._running = None
                if not job.cancelled and not self.closed and not isinstance(job.error, Cancelled):
                    job.on_done(job.key, job.value, job.error, job.ms)
        if self.closed:  # the callback closed the panel (and this job with it): its timer is gone
            return
        if self._running is None and self._pending is not None:
            self._start_pending()
        if self._running is None and self._pending is None:
            self._timer.stop()

    def wait(self, timeout_s: float = 120.0) -> bool:
        """Process events until the newest job has been delivered (scripts and tests)."""
        from PySide import QtGui

        end = time.perf_counter() + timeout_s
        while self.busy and time.perf_counter() < end:
            QtGui.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 10)
            time.sleep(0.002)
        return not self.busy
