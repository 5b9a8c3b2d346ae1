"""The fuzz suite's strategies, checks and cases, shared by the tests and ``scripts/fuzz.py``.

Every case takes hypothesis-drawn input, runs one API call or one ``sketchwb``
command line, and accepts exactly two endings:

(a) a result that passes its own check: a curve with finite poles whose end
    points are the data's where that is promised, a JSON summary that parses,
    an output file that exists and reads back;
(b) a refusal: a :class:`~sketchwb_core.bspline.CurveError` with a one-line
    message (API), or exit status 2 with one line ``sketchwb: error: ...`` on
    standard error (CLI).  A refusal must be true: "all points are equal" for
    points that differ, or "must be finite" for finite input, is a failure.

Anything else raises :class:`CaseFailure` (or lets the unexpected exception
through): another exception type, a traceback, a result that fails its check,
a leftover temporary file, or more than :data:`HARD_SECONDS` for one case
(:class:`TooSlow`).  The tests run each case through :func:`isolated`: in a
forked child with its address space capped (:func:`memory_limit`, so a
runaway allocation fails in the case instead of exhausting the machine) and a
timer, killed if it hangs in compiled code; a crash (a segfault) is a failure
of its own, not the end of the test run.

``SKETCHWB_FUZZ_SCALE`` (default 1) multiplies every example count
(:func:`examples`); the test command draws a fixed set of examples, ``scripts/fuzz.py``
runs a larger set of new ones (``SKETCHWB_FUZZ_EXPLORE=1``).
"""

from __future__ import annotations

import atexit
import contextlib
import faulthandler
import io
import json
import math
import os
import pickle
import resource
import select
import shutil
import signal
import stat
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from sketchwb_core.bspline import BSplineCurve, CurveError

#: Hypothesis's per-example deadline (milliseconds): generous, the work is small.
DEADLINE_MS = 10_000
#: A case still running after this many seconds is stopped (:class:`TooSlow`).
HARD_SECONDS = 30.0
#: Address space a case may add to the test process (bytes).
MEMORY_HEADROOM = 4 * 2**30
#: A fitted curve must stay within its data's bounding box grown by this many diagonals.
FIT_SWING_LIMIT = 10.0
#: Poles beyond this may truly overflow (a derivative kept at an end, a refit's swing): an
#: "overflowed" refusal of such a curve is a true one.
NEAR_FLOAT_LIMIT = 1e250
#: Relative tolerance of positional checks (end points, joins), times the data's extent.
REL_TOL = 1e-8


#: Set to 1 by ``scripts/fuzz.py``: random examples instead of the fixed set of the test command.
EXPLORE_ENV = "SKETCHWB_FUZZ_EXPLORE"


def examples(n: int) -> int:
    """``n`` times ``$SKETCHWB_FUZZ_SCALE`` (the larger runs of ``scripts/fuzz.py``)."""
    return max(1, int(n * float(os.environ.get("SKETCHWB_FUZZ_SCALE", "1"))))


def fuzz_settings(n: int, **kw: Any) -> settings:
    """Hypothesis settings of a fuzz test: ``examples(n)``, the deadline, no slow-data checks."""
    return settings(
        max_examples=examples(n),
        deadline=DEADLINE_MS,
        # the test command always draws the same examples (a user's run cannot fail at random);
        # scripts/fuzz.py explores new ones (SKETCHWB_FUZZ_EXPLORE=1, a seed it prints)
        derandomize=os.environ.get(EXPLORE_ENV) != "1",
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
        **kw,
    )


# ------------------------------------------------------------------ failures
class CaseFailure(AssertionError):
    """A case that ended neither in a checked result nor in a one-line refusal."""


class TooSlow(CaseFailure):
    """A case that ran past its time (:data:`HARD_SECONDS`, or a command's budget)."""


@contextlib.contextmanager
def time_limit(seconds: float = HARD_SECONDS, what: str = "the call") -> Iterator[None]:
    """Raise :class:`TooSlow` in the block once ``seconds`` have passed (main thread only)."""

    def on_alarm(signum: int, frame: Any) -> None:
        raise TooSlow(f"{what} took more than {seconds:g} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _address_space() -> int:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


@contextlib.contextmanager
def memory_limit(headroom: int = MEMORY_HEADROOM) -> Iterator[None]:
    """Cap the process's address space at its current size plus ``headroom`` in the block."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    now = _address_space()
    cap = now + headroom if now else resource.RLIM_INFINITY
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def check_refusal(err: CurveError, what: str) -> None:
    """A refusal must be one non-empty line."""
    text = str(err)
    if not text.strip() or "\n" in text:
        raise CaseFailure(f"{what}: the error is not one line: {text!r}")


#: How the calls of the running case ended ("fit_stroke: result", "smooth: refused (level must be ...)"),
#: sent back by :func:`isolated` and shown by ``pytest --hypothesis-show-statistics``.
OUTCOMES: list[str] = []


def _gist(text: str, limit: int = 60) -> str:
    import re

    text = re.sub(r"'[^']*'|\"[^\"]*\"|\[[^\]]*\]|\([^)]*\)", "...", text.splitlines()[0] if text else "")
    text = re.sub(r"-?\d+(\.\d+)?(e[-+]?\d+)?", "N", text)
    return text[:limit]


def attempt(call: Callable[..., Any], *args: Any, what: str = "", **kw: Any) -> Any:
    """``call(*args, **kw)``: its result, or its CurveError once checked to be one line."""
    name = what or getattr(call, "__name__", "call")
    try:
        res = call(*args, **kw)
    except CurveError as err:
        check_refusal(err, name)
        OUTCOMES.append(f"{name}: refused ({_gist(str(err))})")
        return err
    OUTCOMES.append(f"{name}: result")
    return res


_CHILD_FAILURES: dict[str, type] = {}


def _failure_type(name: str) -> type:
    """A CaseFailure subclass per exception type seen in a child (so hypothesis tells the classes apart)."""
    if name not in _CHILD_FAILURES:
        _CHILD_FAILURES[name] = type(name if name.endswith("Failure") or name == "TooSlow" else f"Raised{name}",
                                     (TooSlow if name == "TooSlow" else CaseFailure,), {})
    return _CHILD_FAILURES[name]


def isolated(case: Callable[..., Any], *args: Any, seconds: float = HARD_SECONDS,
             headroom: int = MEMORY_HEADROOM) -> None:
    """Run ``case(*args)`` in a forked child, bounded in time and memory; re-raise how it failed.

    The child has :func:`time_limit` (a Python-level :class:`TooSlow` with the
    place it was stuck) and :func:`memory_limit`; the parent kills it
    ``seconds + 15`` s later if it is stuck in compiled code, and reports a
    crash (a signal, as a segfault) as a failure of its own.  The failure comes
    back as a :class:`CaseFailure` subclass named after the exception type with
    the child's traceback in its message.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    crash_fd, crash_log = tempfile.mkstemp(prefix="sketchwb-fuzz-crash-")
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: run, report, leave without running any clean-up of the parent's
        status = 0
        try:
            os.close(r)
            faulthandler.enable(file=crash_fd)  # a crash's Python stack goes to the parent's report
            try:
                OUTCOMES.clear()
                with memory_limit(headroom), time_limit(seconds, getattr(case, "__name__", "the case")):
                    case(*args)
                msg: tuple = ("ok", list(OUTCOMES))
            except BaseException as exc:  # noqa: BLE001 - everything is reported to the parent
                msg = ("failed", type(exc).__name__, str(exc)[:4000], traceback.format_exc()[-6000:])
            data = pickle.dumps(msg)
            with os.fdopen(w, "wb") as fh:
                fh.write(data)
        except BaseException:  # noqa: BLE001
            status = 3
        finally:
            os._exit(status)
    os.close(w)
    os.close(crash_fd)
    try:
        _wait_for_child(pid, r, seconds + 15, getattr(case, "__name__", "the case"), crash_log, args)
    finally:
        os.unlink(crash_log)


def _wait_for_child(pid: int, r: int, deadline: float, name: str, crash_log: str, args: Sequence[Any]) -> None:
    """Collect the child's report (or notice its crash, or kill it past ``deadline``) and raise its failure."""
    chunks = []
    with os.fdopen(r, "rb") as fh:
        while True:
            ready, _, _ = select.select([fh], [], [], deadline)
            if not ready:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                text = f"{name} was still running after {deadline:g} s (stuck in compiled code); killed"
                if os.environ.get(CENSUS_ENV):
                    record_failure(os.environ[CENSUS_ENV], "TooSlow", text, "", args)
                    return
                raise _failure_type("TooSlow")(text)
            block = os.read(fh.fileno(), 1 << 16)
            if not block:
                break
            chunks.append(block)
    _, wstatus = os.waitpid(pid, 0)
    if os.WIFSIGNALED(wstatus):
        sig = os.WTERMSIG(wstatus)
        stack = Path(crash_log).read_text(errors="replace")[-4000:]
        text = f"{name} crashed the process with signal {sig} ({signal.Signals(sig).name})"
        if os.environ.get(CENSUS_ENV):
            record_failure(os.environ[CENSUS_ENV], "CrashFailure", text, stack, args)
            return
        raise _failure_type("CrashFailure")(f"{text}\n--- the child's stack:\n{stack}")
    try:
        msg = pickle.loads(b"".join(chunks))
    except Exception:  # noqa: BLE001
        raise _failure_type("CrashFailure")(f"{name}: the process ended (status {wstatus}) without a report") from None
    if msg[0] == "ok":
        _report_outcomes(msg[1])
        return
    _, exc_name, text, tb = msg
    if os.environ.get(CENSUS_ENV):
        record_failure(os.environ[CENSUS_ENV], exc_name, text, tb, args)
        return
    if exc_name in ("CaseFailure", "TooSlow"):
        raise _failure_type(exc_name)(text)
    raise _failure_type(exc_name)(f"{exc_name}: {text}\n--- in the child process:\n{tb}")


def _report_outcomes(outcomes: Sequence[str]) -> None:
    """Pass the child's outcomes to hypothesis's statistics (outside a hypothesis test: nowhere)."""
    from hypothesis import event
    from hypothesis.errors import InvalidArgument

    for label in outcomes:
        try:
            event(label)
        except (InvalidArgument, AttributeError):
            return


#: With this variable set to a file name, :func:`isolated` appends each failure
#: there (one JSON object a line) instead of raising it, so that a run sees every
#: failure class, not only the first (``scripts/fuzz.py --census``).
CENSUS_ENV = "SKETCHWB_FUZZ_CENSUS"


def failure_class(name: str, text: str, tb: str) -> str:
    """A short key of a failure: the exception type and where the project raised it (or the check's message)."""
    import re

    if name in ("CaseFailure", "TooSlow", "CrashFailure"):
        head = re.sub(r"\[[^\]]*\]|'[^']*'|\"[^\"]*\"", "...", text.splitlines()[0] if text else "")
        head = re.sub(r"-?\d+(\.\d+)?(e[-+]?\d+)?", "N", head)
        return f"{name}: {head[:120]}"
    frames = re.findall(r'File "([^"]+)", line (\d+), in (\w+)', tb)
    mine = [f for f in frames if "/core/" in f[0] or "/freecad_sketchwb/" in f[0]]
    where = mine[-1] if mine else (frames[-1] if frames else ("?", "?", "?"))
    path = where[0].split("/work/main/")[-1] if "/work/main/" in where[0] else Path(where[0]).name
    return f"{name} at {path}:{where[1]} in {where[2]}"


def record_failure(path: str, name: str, text: str, tb: str, args: Sequence[Any]) -> None:
    example = ", ".join(_short_repr(a) for a in args)
    entry = {"test": os.environ.get("PYTEST_CURRENT_TEST", "?").split(" ")[0], "class": failure_class(name, text, tb),
             "message": text[:600], "example": example, "traceback": tb[-2500:]}
    with open(path, "a") as fh:
        fh.write(json.dumps(entry) + "\n")


def _short_repr(value: Any, limit: int = 3000) -> str:
    with np.printoptions(threshold=60, precision=17):
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 20] + " ...(cut)"


# --------------------------------------------------------------- geometry facts
def extent(X: np.ndarray) -> float:
    """The largest coordinate range of ``X`` (0 for one point), computed without overflow."""
    X = np.asarray(X, dtype=float).reshape(-1, np.asarray(X).shape[-1])
    if X.shape[0] == 0:
        return 0.0
    return float(np.max(np.max(X, axis=0) - np.min(X, axis=0)))


def magnitude(X: np.ndarray) -> float:
    X = np.asarray(X, dtype=float)
    return float(np.max(np.abs(X))) if X.size else 0.0


def tolerance(X: np.ndarray) -> float:
    """Positional slack for data ``X``: :data:`REL_TOL` of its extent plus rounding of its magnitude."""
    return REL_TOL * extent(X) + 1e-12 * magnitude(X) + 1e-300


def assert_close(a: Any, b: Any, tol: float, what: str) -> None:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    gap = float(np.max(np.abs(a - b))) if a.size else 0.0
    if not gap <= tol:
        raise CaseFailure(f"{what}: off by {gap:.3g} (allowed {tol:.3g}): {a.tolist()} vs {b.tolist()}")


def assert_finite_curve(curve: Any, what: str) -> BSplineCurve:
    if not isinstance(curve, BSplineCurve):
        raise CaseFailure(f"{what}: not a BSplineCurve: {type(curve).__name__}")
    if not np.all(np.isfinite(curve.poles)) or not np.all(np.isfinite(curve.knots)):
        raise CaseFailure(f"{what}: the curve has non-finite poles or knots")
    if curve.weights is not None and not (np.all(np.isfinite(curve.weights)) and np.all(curve.weights > 0)):
        raise CaseFailure(f"{what}: the curve has non-finite or non-positive weights")
    if not np.all(np.isfinite(curve.sample(64))):
        raise CaseFailure(f"{what}: the curve evaluates to non-finite points")
    return curve


def distinct_run_count(X: np.ndarray, rel: float) -> int:
    """How many points are left when consecutive ones within ``rel`` of the extent are merged.

    Computed on coordinates divided by their magnitude first, so that points at
    1e200 are not all "equal" because their squared distances overflow.
    """
    X = np.asarray(X, dtype=float)
    if X.shape[0] == 0:
        return 0
    s = magnitude(X) or 1.0
    Y = X / s
    ext = extent(Y)
    step = np.max(np.abs(np.diff(Y, axis=0)), axis=1) if X.shape[0] > 1 else np.zeros(0)
    return int(1 + np.count_nonzero(step > rel * ext)) if ext > 0 else 1


def all_finite(values: Any) -> bool:
    try:
        return bool(np.all(np.isfinite(np.asarray(values, dtype=float))))
    except (TypeError, ValueError, OverflowError):
        return False


def hausdorff_lower_bound(a: BSplineCurve, b: BSplineCurve, n: int = 1500) -> float:
    """A lower bound of the two-sided distance between two curves, from dense samples.

    For a sample ``x`` of one curve, ``d(x, other) >= d(x, samples) - h``
    with ``h`` the largest gap between consecutive samples of the other curve.
    """
    from scipy.spatial import cKDTree

    A, B = a.sample(n), b.sample(n)
    hA = float(np.max(np.linalg.norm(np.diff(A, axis=0), axis=1)))
    hB = float(np.max(np.linalg.norm(np.diff(B, axis=0), axis=1)))
    dAB = float(np.max(cKDTree(B).query(A)[0])) - hB
    dBA = float(np.max(cKDTree(A).query(B)[0])) - hA
    return max(dAB, dBA, 0.0)


# ------------------------------------------------------------------ strategies
MAGNITUDES = [1e-300, 1e-150, 1e-20, 1e-6, 1.0, 1e3, 1e20, 1e150, 1e200, 1e300]
#: Option values that every numeric option is tried with.
WILD_TEXT = ["nan", "inf", "-inf", "-1", "0", "1", "2", "3", "5", "7", "17", "24", "1e9", "1e-300",
             "", "abc", "2.5", "-0.5", "0x10", "1e400", " 3"]


@st.composite
def point_sets(draw: Any, max_points: int = 160) -> np.ndarray:
    """Pen samples: random, duplicated, collinear, circular, non-finite, mis-shaped, huge counts (bounded)."""
    kind = draw(st.sampled_from(["random", "random", "arc", "duplicates", "collinear", "nonfinite", "empty", "one",
                                 "few", "equal", "shape", "many", "outlier", "zigzag", "near_duplicates"]))
    dim = draw(st.sampled_from([2, 2, 3]))
    scale = draw(st.sampled_from(MAGNITUDES))
    offset = scale * draw(st.sampled_from([0.0, 0.0, 1.0, -3.0, 1e6]))
    offset = offset if math.isfinite(offset) and abs(offset) < 1e305 else 0.0
    if kind == "many":  # a long smooth stroke with noise: 2,000 .. 20,000 samples
        n = draw(st.integers(2000, 20000))
        seed = draw(st.integers(0, 2**16))
        t = np.linspace(0, 1, n)
        rng = np.random.default_rng(seed)
        X = np.c_[np.cos(5 * t), np.sin(7 * t), t][:, :dim] + rng.normal(0, 1e-3, (n, dim))
        return X * scale + offset
    if kind == "empty":
        return np.zeros((0, dim))
    if kind == "shape":
        return np.asarray(draw(st.sampled_from([np.zeros(5), np.zeros((6, 1)), np.zeros((6, 4)),
                                                np.zeros((2, 3, 2)), np.array([[1.0, 2.0]])])))
    n = {"one": 1, "few": draw(st.integers(2, 5))}.get(kind, draw(st.integers(4, max_points)))
    coords = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
    base = np.array(draw(st.lists(st.lists(coords, min_size=dim, max_size=dim), min_size=n, max_size=n)),
                    dtype=float).reshape(n, dim)
    if kind == "arc":
        t = np.sort(np.abs(base[:, 0]))
        base = np.c_[np.cos(3 * t), np.sin(3 * t), t][:, :dim] + 1e-3 * base
    elif kind == "collinear":
        s = np.cumsum(np.abs(base[:, 0])) if draw(st.booleans()) else base[:, 0]
        base = s[:, None] * np.array([0.6, -0.8, 0.5][:dim])
    elif kind == "equal":
        base = np.repeat(base[:1], n, axis=0)
    elif kind == "duplicates":
        reps = draw(st.lists(st.integers(1, 5), min_size=n, max_size=n))
        base = np.repeat(base, reps, axis=0)
    elif kind == "zigzag":  # back and forth along one segment, with a few small steps
        base = np.outer(np.where(np.arange(n) % 2 == 0, 0.0, 1.0), np.ones(dim)) + 1e-3 * base
    elif kind == "near_duplicates":  # repeats off by a relative 1e-13 .. 1e-10 (around the repeat rule)
        eps = draw(st.sampled_from([1e-13, 1e-12, 1e-11, 1e-10]))
        base = np.repeat(base[: max(2, n // 3)], 3, axis=0)
        base = base + eps * np.arange(base.shape[0])[:, None] % 3
    X = base * scale + offset
    if kind == "outlier":  # one sample far away from the rest, at another magnitude
        X[draw(st.integers(0, n - 1))] = draw(st.sampled_from([1e300, -1e300, 1e150, 1e-300]))
    if kind == "nonfinite":
        i = draw(st.integers(0, n - 1))
        X[i, draw(st.integers(0, dim - 1))] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
    return X


@dataclass
class CurveSpec:
    """A curve to build: its degree, knots, poles and weights as plain lists (maybe invalid)."""

    degree: Any
    knots: list
    poles: list
    weights: list | None = None
    kind: str = ""

    def to_dict(self) -> dict:
        d = {"degree": self.degree, "knots": self.knots, "poles": self.poles}
        if self.weights is not None:
            d["weights"] = self.weights
        return d

    def build(self) -> BSplineCurve | CurveError:
        return attempt(BSplineCurve, self.degree, self.knots, self.poles, self.weights, what="BSplineCurve")


def _clamped(a: float, b: float, p: int, inner: Sequence[float]) -> list[float]:
    return [a] * (p + 1) + list(inner) + [b] * (p + 1)


@st.composite
def curve_specs(draw: Any, max_poles: int = 24, valid: bool = False, dims: Sequence[int] = (2, 3)) -> CurveSpec:
    """Curves of degree 1-7: uniform, random and multiple knots (valid) or broken knot vectors,
    poles at any magnitude, all equal, collinear; weights none, positive, extreme, zero or negative."""
    p = draw(st.integers(1, 7))
    n = draw(st.integers(p + 1, max(p + 1, max_poles)))
    dim = draw(st.sampled_from(list(dims)))
    a = draw(st.sampled_from([0.0, 0.0, -1.0, 5.0, 1e6, 1e300]))
    length = draw(st.sampled_from([1.0, 1.0, 1e-6, 1e3, 1e9, 1e-300, 1e300] if a < 1e300 else [1e300]))
    if valid and abs(a) > 0 and length < 1e-9 * abs(a):  # a range lost in rounding is not a valid curve
        length = abs(a)
    b = a + length
    n_inner = n - p - 1
    knot_kind = draw(st.sampled_from(["uniform", "random", "multiple"] +
                                     ([] if valid else ["unclamped", "decreasing", "short", "nan", "overmultiple",
                                                        "empty range"])))
    if knot_kind == "uniform" or n_inner == 0:
        inner = list(np.linspace(a, b, n_inner + 2)[1:-1])
    else:
        fr = draw(st.lists(st.floats(0.001, 0.999), min_size=n_inner, max_size=n_inner))
        if knot_kind == "multiple":
            m = draw(st.integers(1, p))
            fr = [fr[(i // m) * m] for i in range(n_inner)]
        inner = sorted(a + f * length for f in fr)
    knots = _clamped(a, b, p, inner)
    if knot_kind == "unclamped":
        knots[0] = a - length
    elif knot_kind == "decreasing" and n_inner >= 2:
        knots[p + 1], knots[p + 2] = b - 0.1 * length, a + 0.1 * length
    elif knot_kind == "short":
        knots = knots[:-1]
    elif knot_kind == "nan":
        knots[len(knots) // 2] = float("nan")
    elif knot_kind == "overmultiple" and n_inner >= p + 1:
        knots[p + 1 : 2 * p + 2] = [a + 0.5 * length] * (p + 1)
    elif knot_kind == "empty range":
        knots = [a] * len(knots)
    scale = draw(st.sampled_from(MAGNITUDES))
    pole_kind = draw(st.sampled_from(["random", "random", "random", "equal", "collinear", "mixed"] +
                                     ([] if valid else ["nonfinite"])))
    coords = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
    P = np.array(draw(st.lists(st.lists(coords, min_size=dim, max_size=dim), min_size=n, max_size=n)),
                 dtype=float).reshape(n, dim)
    if pole_kind == "equal":
        P = np.repeat(P[:1], n, axis=0)
    elif pole_kind == "collinear":
        P = P[:, :1] * np.array([0.6, -0.8, 0.5][:dim])
    if pole_kind == "mixed":  # every pole at its own magnitude
        P = P * np.array([draw(st.sampled_from(MAGNITUDES)) for _ in range(n)])[:, None]
    else:
        P = P * scale
    if pole_kind == "nonfinite":
        P[draw(st.integers(0, n - 1)), 0] = draw(st.sampled_from([np.nan, np.inf]))
    w_kind = draw(st.sampled_from(["none", "none", "none", "positive", "extreme", "ones", "wild"] +
                                  ([] if valid else ["zero", "negative", "length"])))
    weights = None
    if w_kind != "none":
        lo, hi = {"extreme": (1e-6, 1e6), "wild": (1e-300, 1e300)}.get(w_kind, (0.2, 5.0))
        ws = draw(st.lists(st.floats(lo, hi), min_size=n, max_size=n))
        if w_kind == "ones":
            ws = [1.0] * n
        elif w_kind == "zero":
            ws[draw(st.integers(0, n - 1))] = 0.0
        elif w_kind == "negative":
            ws[draw(st.integers(0, n - 1))] = -1.0
        elif w_kind == "length":
            ws = ws[:-1]
        weights = ws
    return CurveSpec(p, [float(k) for k in knots], P.tolist(), weights,
                     kind=f"{knot_kind} knots, {pole_kind} poles at {scale:g}, weights {w_kind}")


def valid_curves(max_poles: int = 24, dims: Sequence[int] = (2, 3)) -> st.SearchStrategy:
    """Specs that build (the checks then apply to an operation on the curve)."""
    return curve_specs(max_poles=max_poles, valid=True, dims=dims)


def real_values() -> st.SearchStrategy:
    """Numbers an option may be given: ordinary, huge, tiny, negative, NaN, infinite."""
    return st.one_of(st.floats(-30, 30), st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e9, -1.0,
                                                          0.0, 1e-300, 1e300]))


# -------------------------------------------------------------------- API cases
def case_fit(points: np.ndarray, level: Any) -> None:
    """``fit_stroke``: a bounded curve through the data's end points, or a true refusal."""
    from sketchwb_core.fitting import fit_stroke

    res = attempt(fit_stroke, points, level)
    X = np.asarray(points, dtype=float)
    if isinstance(res, CurveError):
        check_points_refusal(res, X)
        return
    curve = assert_finite_curve(res.curve, "fit_stroke")
    if curve.n_poles != 2**res.level + 3:
        raise CaseFailure(f"fit_stroke: level {res.level} but {curve.n_poles} poles")
    if level is not None and res.level != float(level):
        raise CaseFailure(f"fit_stroke: asked for level {level!r}, got {res.level}")
    tol = tolerance(X)
    assert_close(curve(0.0), X[0], tol, "fit_stroke: the first point")
    assert_close(curve(1.0), X[-1], tol, "fit_stroke: the last point")
    n_distinct = distinct_run_count(X, 1e-12)
    if curve.n_poles > n_distinct:
        raise CaseFailure(f"fit_stroke: {curve.n_poles} poles from {n_distinct} distinct points (not well posed)")
    check_bounded(curve, X, "fit_stroke")
    if not (math.isfinite(res.rms) and math.isfinite(res.max_residual)):
        raise CaseFailure(f"fit_stroke: residuals not finite: rms {res.rms}, max {res.max_residual}")


def check_bounded(curve: BSplineCurve, X: np.ndarray, what: str) -> None:
    """The curve stays within the data's box grown by :data:`FIT_SWING_LIMIT` diagonals."""
    lo, hi = X.min(axis=0), X.max(axis=0)
    s = magnitude(X) or 1.0
    S = curve.sample(2001) / s
    lo, hi = lo / s, hi / s
    diag = float(np.linalg.norm(hi - lo)) or 1e-300
    out = max(float(np.max(lo - S)), float(np.max(S - hi)), 0.0) / diag
    if out > FIT_SWING_LIMIT:
        raise CaseFailure(f"{what}: the curve swings {out:.3g} box diagonals outside its data")


def check_points_refusal(err: CurveError, X: np.ndarray) -> None:
    """A refusal of pen samples must say something true of them."""
    text = str(err)
    shaped = X.ndim == 2 and X.shape[1] in (2, 3) and X.shape[0] > 0
    if claims_not_finite(text) and shaped and all_finite(X):
        raise CaseFailure(f"refused finite points as not finite: {text}")
    claimed = claimed_distinct(text)
    if shaped and all_finite(X) and claimed is not None:
        actual = distinct_run_count(X, 1e-9)
        if actual > claimed:
            raise CaseFailure(f"says {claimed} distinct points, there are {actual}: {text}")


def claimed_distinct(text: str) -> int | None:
    """How many distinct points a refusal says the data has, if it says so."""
    import re

    if "all points are equal" in text:
        return 1
    m = re.search(r"distinct points, got (\d+)", text) or re.search(r"has (\d+) distinct", text)
    return int(m.group(1)) if m else None


def claims_not_finite(text: str) -> bool:
    """Whether a message says that some data is not finite (not an option's range: "must be a finite number")."""
    import re

    return bool(re.search(r"not finite|must be finite|contains? NaN|NaN or infinit|non-finite|overflow", text))


def check_curve_refusal(err: CurveError, curve: BSplineCurve, what: str, options_finite: bool = True) -> None:
    """A refusal of a valid curve must not call it (or what came of it) non-finite."""
    text = str(err)
    near_the_limit = "overflow" in text and magnitude(curve.poles) > NEAR_FLOAT_LIMIT
    if options_finite and claims_not_finite(text) and not near_the_limit:
        raise CaseFailure(f"{what}: refused a valid, finite curve as not finite: {text}")


def case_smooth(spec: CurveSpec, level: Any, continuity: Any) -> None:
    """``smooth``: finite poles on the input's domain, the ends kept as asked, lines kept straight."""
    from sketchwb_core.smoothing import smooth

    src = spec.build()
    if isinstance(src, CurveError):
        return
    res = attempt(smooth, src, level, continuity)
    if isinstance(res, CurveError):
        finite_opts = isinstance(level, (int, float)) and math.isfinite(level)
        check_curve_refusal(res, src, "smooth", finite_opts)
        return
    out = assert_finite_curve(res.curve, "smooth")
    if not math.isfinite(res.deviation) or res.deviation < 0:
        raise CaseFailure(f"smooth: deviation {res.deviation}")
    assert_close(out.domain, src.domain, 1e-12 * max(map(abs, src.domain)) + 1e-300, "smooth: the domain")
    P = src.poles
    tol = tolerance(P)
    a, b = src.domain
    if res.continuity in ("C0", "C1", "C2"):
        assert_close(out(a), src(a), tol, "smooth: the start point")
        assert_close(out(b), src(b), tol, "smooth: the end point")
    if extent(P) == 0:
        assert_close(out.poles, np.repeat(P[:1], out.n_poles, axis=0), tol, "smooth: a one-point curve moved")
    elif is_collinear(P):
        if not is_collinear(out.poles, P):
            raise CaseFailure("smooth: a straight curve came out bent")


def is_collinear(P: np.ndarray, ref: np.ndarray | None = None, rel: float = 1e-7) -> bool:
    """All points of ``P`` on one line (the line of ``ref`` if given), to ``rel`` of the extent."""
    R = np.asarray(P if ref is None else ref, dtype=float)
    s = magnitude(R) or 1.0
    Q, R = np.asarray(P, dtype=float) / s, R / s
    c = R.mean(axis=0)
    _, sv, vt = np.linalg.svd(R - c, full_matrices=False)
    if sv.size == 0 or sv[0] == 0:
        return True
    d = vt[0]
    off = (Q - c) - np.outer((Q - c) @ d, d)
    return bool(np.max(np.linalg.norm(off, axis=1)) <= rel * max(extent(R), extent(Q)))


def case_segment(spec: CurveSpec, method: Any, threshold: Any) -> None:
    """``segment``: finite, increasing interior parameters with their points; none on a one-point curve."""
    from sketchwb_core.segmentation import segment

    src = spec.build()
    if isinstance(src, CurveError):
        return
    res = attempt(segment, src, method, threshold)
    if isinstance(res, CurveError):
        check_curve_refusal(res, src, "segment", threshold is None or all_finite(threshold))
        return
    u = np.asarray(res.params, dtype=float)
    a, b = res.curve.domain
    if not (np.all(np.isfinite(u)) and np.all(np.diff(u) > 0) and np.all((u > a) & (u < b))):
        raise CaseFailure(f"segment: parameters not increasing inside ({a}, {b}): {u.tolist()}")
    assert_finite_curve(res.curve, "segment (its curve)")
    if u.size:
        assert_close(res.points, res.curve(u)[:, : np.asarray(res.points).shape[1]], tolerance(src.poles),
                     "segment: the points are not curve(params)")
    if extent(src.poles) == 0 and u.size:
        raise CaseFailure(f"segment: {u.size} feature points on a curve whose poles are one point")


def case_split(spec: CurveSpec, fractions: list) -> None:
    """``split_curve``: ``k + 1`` finite segments that follow the curve and meet at the cuts."""
    from sketchwb_core.splitting import split_curve

    src = spec.build()
    if isinstance(src, CurveError):
        return
    a, b = src.domain
    params = [a + f * (b - a) if isinstance(f, float) and math.isfinite(f) else f for f in fractions]
    res = attempt(split_curve, src, params)
    if isinstance(res, CurveError):
        text = str(res)
        if claims_not_finite(text) and all_finite(params):
            raise CaseFailure(f"split_curve: finite parameters refused as not finite: {text}")
        return
    u = np.sort(np.asarray(params, dtype=float))
    if len(res) != u.size + 1:
        raise CaseFailure(f"split_curve: {len(res)} segments for {u.size} cuts")
    ends = np.r_[a, u, b]
    tol = tolerance(src.poles) * 10
    for i, seg in enumerate(res):
        assert_finite_curve(seg, f"split_curve: segment {i}")
        s0, s1 = seg.domain
        assert_close([s0, s1], ends[i : i + 2], 1e-9 * (b - a), f"split_curve: segment {i}'s range")
        mid = np.linspace(s0, s1, 7)
        assert_close(seg(mid), src(mid), tol, f"split_curve: segment {i} leaves the curve")


def case_remove_knots(spec: CurveSpec, count: Any, tol_fraction: Any, method: Any, continuity: Any) -> None:
    """``remove_knots``: the poles asked for fewer, the ends kept, the distance within ``tol``."""
    from sketchwb_core.knot_removal import remove_knots

    src = spec.build()
    if isinstance(src, CurveError):
        return
    size = extent(src.poles)
    tol = None if tol_fraction is None else (tol_fraction * size if isinstance(tol_fraction, float)
                                             and math.isfinite(tol_fraction) else tol_fraction)
    res = attempt(remove_knots, src, count=count, tol=tol, method=method, continuity=continuity)
    if isinstance(res, CurveError):
        check_curve_refusal(res, src, "remove_knots", all_finite([count if count is not None else 0,
                                                                  tol if tol is not None else 0]))
        return
    out = assert_finite_curve(res.curve, "remove_knots")
    if res.poles_before != src.n_poles or res.poles_after != out.n_poles:
        raise CaseFailure(f"remove_knots: reports {res.poles_before} -> {res.poles_after} poles, "
                          f"the curves have {src.n_poles} -> {out.n_poles}")
    if isinstance(count, (int, float)) and not isinstance(count, bool) and out.n_poles != src.n_poles - count:
        raise CaseFailure(f"remove_knots: asked to remove {count}, {src.n_poles} -> {out.n_poles} poles")
    if not math.isfinite(res.max_deviation) or res.max_deviation < 0:
        raise CaseFailure(f"remove_knots: max_deviation {res.max_deviation}")
    a, b = src.domain
    oa, ob = out.domain
    slack = tolerance(src.poles)
    if continuity in ("C0", "C1", "C2"):
        assert_close(out(oa), src(a), slack, "remove_knots: the start point")
        assert_close(out(ob), src(b), slack, "remove_knots: the end point")
    speed = extent(src.poles) / (b - a)
    if continuity in ("C1", "C2") and out.n_poles < src.n_poles:
        for k, (u0, u1) in enumerate(((a, oa), (b, ob))):
            d_in, d_out = src(u0, 1), out(u1, 1) * ((ob - oa) / (b - a))
            assert_close(d_out, d_in, 1e-6 * (magnitude(d_in) + speed) + 1e-300, f"remove_knots: end tangent {k}")
    if continuity == "C2" and out.n_poles < src.n_poles and src.degree >= 2:
        for k, (u0, u1) in enumerate(((a, oa), (b, ob))):
            d_in, d_out = src(u0, 2), out(u1, 2) * ((ob - oa) / (b - a)) ** 2
            assert_close(d_out, d_in, 1e-5 * (magnitude(d_in) + speed / (b - a)) + 1e-300,
                         f"remove_knots: end second derivative {k} (C2 asked)")
    if tol is not None:
        if res.max_deviation > tol * (1 + 1e-9):
            raise CaseFailure(f"remove_knots: max_deviation {res.max_deviation:.6g} above tol {tol:.6g}")
        low = hausdorff_lower_bound(src, out)
        if low > tol * (1 + 1e-6) + tolerance(src.poles):
            raise CaseFailure(f"remove_knots: sampled distance {low:.6g} above tol {tol:.6g}")
        if low > res.max_deviation * (1 + 1e-6) + tolerance(src.poles):
            raise CaseFailure(f"remove_knots: reports max_deviation {res.max_deviation:.6g}, "
                              f"sampled distance is at least {low:.6g}")


# ------------------------------------------------------------------ file input
def json_values() -> st.SearchStrategy:
    scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30),
                        st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8))
    return st.recursive(scalars, lambda c: st.one_of(st.lists(c, max_size=6),
                                                     st.dictionaries(st.sampled_from(
                                                         ["points", "degree", "knots", "poles", "weights", "x",
                                                          "id"]), c, max_size=5)), max_leaves=40)


@st.composite
def file_contents(draw: Any) -> bytes:
    """What a points or curve file may hold: good and broken JSON, CSV, deep nesting, huge numbers, bytes."""
    kind = draw(st.sampled_from(["json", "json", "points", "curve", "csv", "csv", "deep", "hugeint", "bytes",
                                 "text", "empty", "jsonl"]))
    if kind == "json":
        return json.dumps(draw(json_values())).encode()
    if kind == "points":
        X = draw(point_sets(max_points=30))
        return json.dumps({"points": X.tolist()}).encode()
    if kind == "curve":
        return json.dumps(draw(curve_specs(max_poles=12)).to_dict()).encode()
    if kind == "csv":
        cells = st.sampled_from(["1", "2.5", "-3", "nan", "inf", "1e400", "-1e308", "abc", "", "x", "y", "z", "t",
                                 "time", "#", "0"])
        rows = draw(st.lists(st.lists(cells, min_size=1, max_size=5), max_size=12))
        return "\n".join(",".join(r) for r in rows).encode()
    if kind == "deep":
        depth = draw(st.sampled_from([1000, 10000, 100000]))
        opener = draw(st.sampled_from(["[", '{"points": [', '{"a":']))
        return (opener * depth).encode()
    if kind == "hugeint":
        digits = draw(st.sampled_from([309, 400, 4301, 10000]))
        return ('{"points": [[0, 0], [1, ' + "9" * digits + '], [2, 0], [3, 1]], "degree": ' + "9" * digits
                + "}").encode()
    if kind == "bytes":
        return draw(st.binary(max_size=200))
    if kind == "empty":
        return draw(st.sampled_from([b"", b"\n", b"   \n\n", b"\xef\xbb\xbf"]))
    if kind == "jsonl":
        lines = draw(st.lists(st.one_of(json_values().map(json.dumps), st.just("{bad"), st.just("")), max_size=5))
        return "\n".join(lines).encode()
    return draw(st.text(max_size=200)).encode("utf-8", "surrogatepass")


SUFFIXES = [".json", ".csv", ".jsonl", ".txt", ""]


def check_stroke(s: Any, what: str) -> None:
    from sketchwb_core.points_io import Stroke

    if not isinstance(s, Stroke):
        raise CaseFailure(f"{what}: not a Stroke: {type(s).__name__}")
    xy = s.xy
    if not (isinstance(xy, np.ndarray) and xy.dtype == float and xy.ndim == 2 and xy.shape[1] in (2, 3)
            and xy.shape[0] >= 1):
        raise CaseFailure(f"{what}: points of shape {getattr(xy, 'shape', None)}")
    if s.t is not None and np.asarray(s.t).shape != (xy.shape[0],):
        raise CaseFailure(f"{what}: {np.asarray(s.t).shape} times for {xy.shape[0]} points")


def case_readers(content: bytes, suffix: str, folder: Path) -> None:
    """``points_io``: a Stroke / a curve that passes its checks, or a one-line refusal."""
    from sketchwb_core import points_io

    path = folder / f"input{suffix}"
    path.write_bytes(content)
    readers: list[tuple[str, Callable[[Path], Any]]] = [
        ("read_points", points_io.read_points),
        ("read_strokes", lambda p: list(points_io.read_strokes(p))),
        ("read_curve", points_io.read_curve),
        ("load_curve_or_points", points_io.load_curve_or_points),
    ]
    for name, reader in readers:
        res = attempt(reader, path, what=name)
        if isinstance(res, CurveError):
            continue
        if isinstance(res, BSplineCurve):
            assert_finite_curve(res, name)
        elif isinstance(res, list):
            for k, s in enumerate(res):
                check_stroke(s, f"{name}[{k}]")
        else:
            check_stroke(res, name)


def case_reader_paths(kind: str, folder: Path) -> None:
    """``points_io`` on a folder, a missing file, a device, an empty name: a one-line refusal."""
    from sketchwb_core import points_io

    path = {"folder": folder, "missing": folder / "missing.json", "devnull": Path("/dev/null"),
            "dotdir": folder / "sub.json"}[kind]
    if kind == "dotdir":
        path.mkdir(exist_ok=True)
    for name in ("read_points", "read_curve", "load_curve_or_points"):
        res = attempt(getattr(points_io, name), path, what=name)
        if not isinstance(res, CurveError):
            raise CaseFailure(f"{name}({kind}): returned {type(res).__name__} instead of refusing")
    res = attempt(lambda p: list(points_io.read_strokes(p)), path, what="read_strokes")
    if not isinstance(res, CurveError):
        raise CaseFailure(f"read_strokes({kind}): returned {len(res)} strokes instead of refusing")


# ------------------------------------------------------------------------ CLI
@dataclass
class Workspace:
    """A fresh folder for one command line: ``in/`` (inputs), ``out/`` (outputs), the working folder."""

    root: Path
    inputs: Path = field(init=False)
    outputs: Path = field(init=False)

    def __post_init__(self) -> None:
        self.inputs = self.root / "in"
        self.outputs = self.root / "out"
        self.inputs.mkdir()
        self.outputs.mkdir()

    def snapshot(self) -> dict[str, Any]:
        """Every entry below the root (hidden ones too) with its kind and, for files, its bytes."""
        seen: dict[str, Any] = {}
        for dirpath, dirnames, filenames in os.walk(self.root):
            for name in dirnames + filenames:
                p = Path(dirpath) / name
                st_ = os.lstat(p)
                rel = str(p.relative_to(self.root))
                if stat.S_ISREG(st_.st_mode):
                    seen[rel] = p.read_bytes()
                else:
                    seen[rel] = stat.S_IFMT(st_.st_mode)
        return seen


#: The parent folder of every workspace, made by the test process and removed when it ends
#: (a child that is killed or crashes cannot clean up after itself).
WORK_ROOT = Path(tempfile.mkdtemp(prefix="sketchwb-fuzz-"))
atexit.register(shutil.rmtree, WORK_ROOT, True)


@contextlib.contextmanager
def workspace() -> Iterator[Workspace]:
    """A fresh :class:`Workspace` under :data:`WORK_ROOT`, the working folder while the block runs."""
    root = Path(tempfile.mkdtemp(dir=WORK_ROOT))
    old = os.getcwd()
    os.chdir(root)
    try:
        yield Workspace(root)
    finally:
        os.chdir(old)
        shutil.rmtree(root, ignore_errors=True)


def make_device(path: Path) -> bool:
    """A character device like ``/dev/null`` (1, 3) at ``path``; False where that is not allowed."""
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        return True
    except (OSError, AttributeError):
        return False


def v_points(n: int = 61) -> np.ndarray:
    """A V: ``n`` samples down and up again (one corner, in the middle)."""
    h = n // 2 + 1
    down = np.c_[np.linspace(0, 1, h), np.linspace(1, 0, h)]
    up = np.c_[np.linspace(1, 2, h), np.linspace(0, 1, h)]
    return np.r_[down, up[1:]]


def good_curve() -> BSplineCurve:
    from sketchwb_core.bspline import uniform_knots

    x = np.linspace(0, 6, 19)
    return BSplineCurve(3, uniform_knots(16), np.c_[x, np.sin(x) + 0.05 * np.cos(9 * x)])


def rational_curve() -> BSplineCurve:
    """A quarter circle as a rational quadratic in two exact pieces (an interior double knot)."""
    t, w = math.tan(math.pi / 8), math.cos(math.pi / 8)
    s = math.sqrt(0.5)
    poles = [[1, 0], [1, t], [s, s], [t, 1], [0, 1]]
    return BSplineCurve(2, [0, 0, 0, 0.5, 0.5, 1, 1, 1], poles, [1, w, 1, w, 1])


INPUT_KINDS = ["points_csv", "points_json", "strokes_jsonl", "curve", "curve_rational", "curve_random",
               "file_random", "folder", "missing", "devnull", "empty_name"]
OUTPUT_KINDS = ["new", "new", "new", "existing", "folder", "missing_folder", "empty_name", "device", "relative"]


def place_input(ws: Workspace, kind: str, data: Any) -> str:
    """Write the input of ``kind`` into ``ws.inputs``; its path as given on the command line."""
    if kind == "points_csv":
        X = np.asarray(data if data is not None else v_points(), dtype=float)
        A = X.reshape(X.shape[0], -1) if X.ndim and X.size else X.reshape(-1, X.shape[-1] if X.ndim > 1 else 1)
        p = ws.inputs / "pts.csv"
        header = ",".join(["x", "y", "z", "t"][: A.shape[1]]) if A.shape[1] <= 4 else ""
        p.write_text(header + "\n" + "".join(",".join(repr(v) for v in row) + "\n" for row in A.tolist()))
    elif kind == "points_json":
        p = ws.inputs / "pts.json"
        p.write_text(json.dumps({"points": np.asarray(data if data is not None else v_points()).tolist()}))
    elif kind == "strokes_jsonl":
        p = ws.inputs / "strokes.jsonl"
        V = v_points()
        lines = [json.dumps({"id": "a", "points": np.c_[V, np.arange(len(V))].tolist()}), "{bad", "",
                 json.dumps({"points": []}), json.dumps({"id": 2, "points": V[::-1].tolist()})]
        p.write_text("\n".join(lines) + "\n")
    elif kind == "curve":
        p = ws.inputs / "curve.json"
        p.write_text(good_curve().to_json())
    elif kind == "curve_rational":
        p = ws.inputs / "rational.json"
        p.write_text(rational_curve().to_json())
    elif kind == "curve_random":
        p = ws.inputs / "random.json"
        p.write_text(json.dumps(data.to_dict()))
    elif kind == "file_random":
        content, suffix = data
        p = ws.inputs / f"random{suffix}"
        p.write_bytes(content)
    elif kind == "folder":
        return str(ws.inputs)
    elif kind == "missing":
        return str(ws.inputs / "missing.json")
    elif kind == "devnull":
        return "/dev/null"
    elif kind == "empty_name":
        return ""
    else:  # pragma: no cover
        raise ValueError(kind)
    return str(p)


def place_output(ws: Workspace, kind: str, name: str = "o.json") -> tuple[str, bool]:
    """The output path of ``kind`` (created as needed); and whether the command may write it."""
    if kind in ("new", "relative"):
        return (str(ws.outputs / name) if kind == "new" else f"out/{name}"), True
    if kind == "existing":
        p = ws.outputs / name
        p.write_text("OLD CONTENT\n")
        return str(p), True
    if kind == "folder":
        return str(ws.outputs), False
    if kind == "missing_folder":
        return str(ws.outputs / "nope" / name), False
    if kind == "empty_name":
        return "", False
    if kind == "device":
        p = ws.outputs / "device"
        if make_device(p):
            return str(p), False
        return str(ws.outputs), False
    raise ValueError(kind)  # pragma: no cover


@dataclass
class CliRun:
    argv: list[str]
    code: int
    out: str
    err: str


def run_cli(argv: Sequence[str]) -> CliRun:
    """``main(argv)`` in this process, its output captured (run it through :func:`isolated`)."""
    from freecad_sketchwb.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    argv = [str(a) for a in argv]
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse usage errors and --help
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    last = err.getvalue().strip().splitlines()[-1:] or [""]
    OUTCOMES.append(f"sketchwb {argv[0] if argv else ''}: exit {code}" +
                    (f" ({_gist(last[0].split('error: ', 1)[-1])})" if code else ""))
    return CliRun(argv, code, out.getvalue(), err.getvalue())


def check_error_lines(run: CliRun) -> None:
    """Exit status 2 and one ``sketchwb: error:`` line (argparse: its usage lines, then one error line)."""
    lines = run.err.splitlines()
    if "Traceback" in run.err:
        raise CaseFailure(f"{run.argv}: a traceback:\n{run.err[-3000:]}")
    if len(lines) == 1 and lines[0].startswith("sketchwb: error: ") and lines[0][17:].strip():
        return
    if lines and lines[0].startswith("usage: sketchwb") and lines[-1].startswith("sketchwb ") \
            and ": error: " in lines[-1]:
        return
    raise CaseFailure(f"{run.argv}: exit {run.code} without one 'sketchwb: error:' line; stderr: {run.err!r}")


def check_cli(ws: Workspace, before: dict[str, Any], run: CliRun, outputs: dict[str, str],
              summary_json: bool) -> None:
    """The ending of one command line: checked outputs (exit 0), or one error line and nothing written (exit 2).

    ``outputs`` maps each output path the command was given (that it may write) to
    its kind: ``"curve"`` (curve JSON) or ``"png"``.
    """
    if "Traceback" in run.err or "Traceback" in run.out:
        raise CaseFailure(f"{run.argv}: a traceback:\n{run.err[-3000:]}")
    after = ws.snapshot()
    written = {str(Path(o).resolve().relative_to(ws.root)) for o in outputs
               if o and Path(o).resolve().is_relative_to(ws.root)}
    for rel, content in after.items():
        old = before.get(rel)
        if rel in before and content == old:
            continue
        if run.code == 0 and rel in written:
            continue
        what = "new" if rel not in before else "changed"
        raise CaseFailure(f"{run.argv}: exit {run.code} left a {what} entry {rel!r} behind")
    for rel in before:
        if rel not in after:
            raise CaseFailure(f"{run.argv}: {rel!r} disappeared")
    if run.code == 2:
        check_error_lines(run)
        return
    if run.code != 0:
        raise CaseFailure(f"{run.argv}: exit status {run.code}; stderr {run.err!r}")
    for o, kind in outputs.items():
        p = Path(o)
        if not p.is_file():
            raise CaseFailure(f"{run.argv}: exit 0 but no output file {o!r}")
        if kind == "png" and p.read_bytes()[:8] != b"\x89PNG\r\n\x1a\n":
            raise CaseFailure(f"{run.argv}: {o} is not a PNG")
        if kind == "curve":
            try:
                d = json.loads(p.read_text())
                assert_finite_curve(BSplineCurve.from_dict(d), f"{run.argv}: the output curve")
            except (ValueError, CurveError) as err:
                raise CaseFailure(f"{run.argv}: the output does not read back as a curve: {err}") from None
    if summary_json:
        lines = run.out.splitlines()
        try:
            docs = [json.loads(line) for line in lines]
        except ValueError:
            raise CaseFailure(f"{run.argv}: --json output does not parse: {run.out[:500]!r}") from None
        if not docs or not all(isinstance(d, dict) for d in docs):
            raise CaseFailure(f"{run.argv}: --json output is not JSON objects: {run.out[:500]!r}")
    elif not run.out.strip():
        raise CaseFailure(f"{run.argv}: exit 0 and nothing printed")


@st.composite
def option_text(draw: Any, sane: Sequence[str] = ()) -> str:
    """An option's value: half of the time a sensible one of ``sane``, else from :data:`WILD_TEXT` or random text."""
    choices = [st.sampled_from(list(WILD_TEXT)), st.text(max_size=6)]
    if sane:
        choices = [st.sampled_from(list(sane))] * 2 + choices
    return draw(st.one_of(*choices))


COMMANDS = ["fit", "smooth", "segment", "remove-knots", "optimal-knots"]
EXPRESSIONS = ["x**3 + x**2", "sin(x)", "tan(x)", "exp(x)", "1/x", "log(x)", "sqrt(x)", "abs(x - 0.5)", "x", "0",
               "sin(1000*x)", "__import__('os').system('true')", "", "x**", "1e308*x*x", "exp(1000*x)", "nan",
               "x**0.5", "cos(x)"]
CURVE_EXPRESSIONS = ["t*cos(t)", "t*sin(t)", "cos(t)", "sin(t)", "t", "0", "1/t", "tan(t)", "t**", ""]
#: ``--max-seconds`` given to the commands that take a time budget (so a case stays short), and how much
#: longer than its budget a run may take (start-up, the last step, writing the result).
BUDGET_SECONDS = 4.0
BUDGET_SLACK = 6.0
BUDGETED = ("remove-knots", "optimal-knots")


@st.composite
def command_lines(draw: Any, cmd: str | None = None, inputs: Sequence[str] | None = None) -> dict:
    """One command line of ``cmd`` (default: any): its input kind and data, output kind, the options.

    ``inputs`` narrows the input kinds (e.g. only good files, to reach the options and outputs).
    Half of the option values are sensible ones, so that commands also get to do their work.
    """
    cmd = cmd or draw(st.sampled_from(COMMANDS))
    spec: dict[str, Any] = {"cmd": cmd, "options": [], "json": draw(st.booleans()), "plot": None}
    curve_inputs = ["curve", "curve", "curve_rational", "curve_random", "file_random", "folder", "missing",
                    "devnull", "empty_name"]
    point_inputs = ["points_csv", "points_csv", "points_json", "strokes_jsonl", "file_random", "folder", "missing",
                    "devnull", "empty_name"]
    if inputs is not None:
        curve_inputs = [k for k in curve_inputs if k in inputs] or list(inputs)
        point_inputs = [k for k in point_inputs if k in inputs] or list(inputs)
    opts = spec["options"]
    if cmd == "fit":
        spec["input"] = draw(st.sampled_from(point_inputs))
        if draw(st.booleans()):
            opts += ["--level", draw(option_text(["2", "3", "4"]))]
        f = draw(st.sampled_from([None, "bare", "value"]))
        if f == "value":
            opts += ["--filter", draw(option_text(["0.5", "1.5", "auto"]))]
        elif f == "bare":
            opts.append("--filter")
        spec["output"] = draw(st.sampled_from(OUTPUT_KINDS))
    elif cmd == "smooth":
        spec["input"] = draw(st.sampled_from(curve_inputs))
        opts += ["--level", draw(option_text(["1", "2.5", "3", "-1", "-0.5"]))]
        if draw(st.booleans()):
            opts += ["--continuity", draw(st.sampled_from(["none", "C0", "C1", "C2", "C3", "", "c1"]))]
        spec["output"] = draw(st.sampled_from(OUTPUT_KINDS))
    elif cmd == "segment":
        jsonl = draw(st.integers(0, 4)) == 0
        spec["input"] = "strokes_jsonl" if jsonl else draw(st.sampled_from(point_inputs + ["curve", "curve_random"]))
        spec["jsonl"] = jsonl
        if draw(st.booleans()):
            opts += ["--method", draw(st.sampled_from(["multiscale", "thesis", "bogus"]))]
        if draw(st.booleans()):
            opts += ["--threshold", draw(option_text(["0.1", "0.3", "0.9"]))]
        if draw(st.booleans()):
            opts += ["--angle", draw(option_text(["10", "40", "90", "190"]))]
        if not jsonl and draw(st.integers(0, 5)) == 0:
            spec["plot"] = draw(st.sampled_from(["new", "missing_folder", "folder", "unknown_ext"]))
        spec["output"] = None
    elif cmd == "remove-knots":
        spec["input"] = draw(st.sampled_from(curve_inputs))
        if draw(st.booleans()):
            opts += ["--count", draw(option_text(["1", "2", "3"]))]
        else:
            opts += ["--tol", draw(option_text(["0.01", "0.1", "1"]))]
        opts += ["--method", draw(st.sampled_from(["standard", "standard", "lsq", "auto", "optimal", "bogus"]))]
        if draw(st.booleans()):
            opts += ["--continuity", draw(st.sampled_from(["C0", "C1", "C2", "none", ""]))]
        spec["output"] = draw(st.sampled_from(OUTPUT_KINDS))
    else:
        source = draw(st.sampled_from(["function", "function", "curve", "bspline"]))
        spec["source"] = source
        knots = draw(option_text(["1", "3", "5"]))
        interval = list(draw(st.one_of(st.sampled_from([("0", "1"), ("-1", "2"), ("0", "2*pi"), ("0", "3")]),
                                       st.tuples(option_text(), option_text()))))
        if source == "function":
            opts += ["--function", draw(st.sampled_from(EXPRESSIONS)), "--interval", *interval, "--knots", knots]
            if draw(st.booleans()):
                opts += ["--method", draw(st.sampled_from(["auto", "ks", "hamideh", "nonconvex", "bogus"]))]
        elif source == "curve":
            opts += ["--curve", draw(st.sampled_from(CURVE_EXPRESSIONS)), draw(st.sampled_from(CURVE_EXPRESSIONS)),
                     "--interval", *interval, "--knots", knots]
        if draw(st.booleans()):
            opts += ["--max-iter", draw(option_text(["10", "50"]))]
        if draw(st.booleans()):
            opts += ["--xtol", draw(option_text(["1e-8", "1e-4"]))]
        if source == "bspline":
            spec["input"] = draw(st.sampled_from(curve_inputs))
            opts += ["--knots", knots]
            spec["output"] = draw(st.sampled_from(OUTPUT_KINDS + [None]))
        else:
            spec["input"] = None
            spec["output"] = None
    if cmd in BUDGETED:
        budget = draw(st.one_of(st.just(str(BUDGET_SECONDS)), st.just(str(BUDGET_SECONDS)),
                                st.sampled_from(["nan", "inf", "-1", "0", "", "abc", "1e-300"])))
        opts += ["--max-seconds", budget]
    if spec["input"] == "curve_random":
        spec["data"] = draw(curve_specs(max_poles=16))
    elif spec["input"] == "file_random":
        spec["data"] = (draw(file_contents()), draw(st.sampled_from(SUFFIXES)))
    elif spec["input"] in ("points_csv", "points_json") and draw(st.booleans()):
        spec["data"] = draw(point_sets(max_points=80))
    else:
        spec["data"] = None
    return spec


def case_cli(spec: dict) -> None:
    """Run one drawn command line in a fresh workspace and check how it ended."""
    with workspace() as ws:
        argv: list[str] = [spec["cmd"]]
        src = place_input(ws, spec["input"], spec.get("data")) if spec.get("input") else None
        if spec["cmd"] == "segment" and spec.get("jsonl"):
            argv += ["--jsonl", src]
        elif spec["cmd"] == "optimal-knots" and spec.get("source") == "bspline":
            argv += ["--bspline", src]
        elif src is not None:
            argv.append(src)
        argv += spec["options"]
        outputs: dict[str, str] = {}
        if spec.get("output"):
            out, ok = place_output(ws, spec["output"])
            argv += ["-o", out]
            if ok:
                outputs[out] = "curve"
        if spec.get("plot"):
            plot = {"new": str(ws.outputs / "p.png"), "missing_folder": str(ws.outputs / "nope" / "p.png"),
                    "folder": str(ws.outputs), "unknown_ext": str(ws.outputs / "p.xyz")}[spec["plot"]]
            argv += ["--plot", plot]
            if spec["plot"] == "new":
                outputs[plot] = "png"
        if spec["json"]:
            argv.append("--json")
        before = ws.snapshot()
        t0 = time.monotonic()
        run = run_cli(argv)
        elapsed = time.monotonic() - t0
        if spec["cmd"] in BUDGETED and elapsed > BUDGET_SECONDS + BUDGET_SLACK:
            raise CaseFailure(f"{run.argv}: took {elapsed:.1f} s (exit {run.code}), more than its time budget "
                              f"allows ({BUDGET_SECONDS:g} s + {BUDGET_SLACK:g} s)")
        dev = ws.outputs / "device"
        if "out/device" in before and not (dev.is_symlink() or dev.exists() and stat.S_ISCHR(os.lstat(dev).st_mode)):
            raise CaseFailure(f"{run.argv}: the device {dev} was replaced or removed (exit {run.code})")
        check_cli(ws, before, run, outputs, spec["json"] or bool(spec.get("jsonl")))


def warm_up() -> None:
    """Import (in this process) what the cases import lazily, so each forked child does not import it again."""
    import importlib

    for name in ("scipy.spatial", "sketchwb_core.fitting", "sketchwb_core.smoothing", "sketchwb_core.segmentation",
                 "sketchwb_core.splitting", "sketchwb_core.knot_removal", "sketchwb_core.knot_insertion",
                 "sketchwb_core.points_io", "sketchwb_core.optimal_knots", "sketchwb_core.l1_linear",
                 "sketchwb_core.expr", "sketchwb_core.multires", "freecad_sketchwb.cli.main", "matplotlib"):
        try:
            importlib.import_module(name)
        except ImportError:  # a module another part of the suite will report
            pass
