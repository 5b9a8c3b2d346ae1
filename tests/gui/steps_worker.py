"""GUI steps of the panels' shared readout worker (freecad_sketchwb/gui/worker.py), run by gui_test.py.

A :class:`LatestJob` in the running GUI: the newest request wins (a superseded
job is interrupted and never delivered), partial results arrive before the
final one, Cancel leaves no thread running, and a pure-Python computation in
the worker leaves the event loop running (the longest heartbeat gap while it
runs is printed: the GIL is shared, so this is the figure that says whether a
process pool would be needed).
"""

import time

from PySide import QtGui


def _spin(seconds):
    """Pure Python for ``seconds`` (holds the GIL between switches), then its iteration count."""
    end = time.perf_counter() + seconds
    n = 0
    while time.perf_counter() < end:
        n += 1
    return n


def step_worker_latest_wins(t):
    from freecad_sketchwb.gui.worker import LatestJob, running_jobs

    parent = QtGui.QWidget()
    job = LatestJob(parent, "sketchwb-test")
    got, partial = [], []

    def done(key, value, err, ms):
        got.append((key, value, err, ms))

    def slow(report):
        report("bound")
        return _spin(30.0)  # interrupted long before

    def quick(report):
        report("first")
        _spin(0.05)
        return "final"

    t.act("worker: a 30 s job superseded")
    job.submit("slow", slow, done, lambda k, v: partial.append((k, v)))
    t.wait_until(lambda: partial, "worker: the slow job's partial result delivered", 30.0)
    t0 = time.perf_counter()
    job.submit("quick", quick, done, lambda k, v: partial.append((k, v)))
    t.check(t.wait_until(lambda: not job.busy, "worker: the newest job delivered"), "worker: newest job done")
    ms = (time.perf_counter() - t0) * 1e3
    t.check([g[0] for g in got] == ["quick"] and got[0][1] == "final" and got[0][2] is None,
            f"worker: only the newest result delivered ({[(g[0], g[1]) for g in got]})")
    t.check(partial == [("slow", "bound"), ("quick", "first")], f"worker: partial results in order ({partial})")
    t.check(ms < 10_000, f"worker: the superseded 30 s job was interrupted; newest delivered after {ms:.0f} ms")
    t.say(f"measured: worker: superseding a running pure-Python job, newest result delivered {ms:.0f} ms later")
    # Cancel: the running job stops, nothing delivered
    got.clear()
    job.submit("slow2", lambda r: _spin(30.0), done)
    t.wait_until(lambda: running_jobs() > 0, "worker: the job runs", 10.0)
    t0 = time.perf_counter()
    job.cancel()
    t.check(t.wait_until(lambda: running_jobs() == 0, "worker: cancelled job gone", 10.0),
            f"worker: Cancel leaves nothing running ({running_jobs()} alive)")
    t.say(f"measured: worker: a pure-Python job stops {(time.perf_counter() - t0) * 1e3:.0f} ms after Cancel")
    t.settle()
    t.check(not got and not job.busy, "worker: a cancelled job delivers nothing")
    job.close()


def step_worker_gil_gap(t):
    """The event loop while the worker runs pure Python for 3 s (the GIL is shared)."""
    from freecad_sketchwb.gui.worker import LatestJob

    parent = QtGui.QWidget()
    job = LatestJob(parent, "sketchwb-test")
    got = []
    t.act("worker: 3 s of pure Python in the worker")
    n0 = len(t.hb.long)
    job.submit("spin", lambda r: _spin(3.0), lambda k, v, e, ms: got.append(v))
    t.wait_until(lambda: got, "worker: 3 s pure-Python job done", 60.0)
    gaps = [g for g, _c, _k, _w in t.hb.long[n0:]]
    worst = t.hb.worst.get("input", (0.0, ""))[0]
    t.say(f"measured: event loop while a pure-Python worker ran 3 s: longest gap {worst * 1e3:.0f} ms, "
          f"{len(gaps)} gaps over 100 ms (switch interval of the GIL: 5 ms)")
    t.check(got, "worker: the pure-Python job finished")
    job.close()


STEPS = [step_worker_latest_wins, step_worker_gil_gap]
