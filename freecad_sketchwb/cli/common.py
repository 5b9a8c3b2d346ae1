"""What the ``sketchwb`` sub-commands share: argument types, the report, the error line.

* :func:`number_arg` and :func:`count_arg` are argparse ``type`` functions: a
  bad value is a usage error that names the option (exit status 2).
  :func:`number_arg` checks through :func:`sketchwb_core.checks.real_number`, so
  a NaN or an infinity reads as it does everywhere else ("must be a finite
  number").
* :func:`positive_number` checks a tolerance that must be above zero.
* :func:`output_file`, :func:`plot_file` and :func:`output_folder` are the
  argparse ``type`` of every option that names something a command writes: the
  path is checked while the arguments are parsed, before any work
  (:func:`sketchwb_core.atomic_write.check_output_path`; a plot also needs one of
  :data:`PLOT_FORMATS`), and a refusal is one ``sketchwb: error:`` line naming
  the option (:class:`OutputRefused`, turned into that line by ``main``).
* :func:`save_figure` writes a matplotlib figure through
  :func:`sketchwb_core.atomic_write.atomic_output`.
* :func:`add_budget_options` gives a long-running command ``--max-seconds``
  (:func:`seconds_arg`, default :data:`DEFAULT_MAX_SECONDS`) and
  ``--progress``; :func:`progress_printer` is the matching ``progress``
  callback (standard error), :func:`print_warning` the ``sketchwb: warning:`` line.
* :func:`report` prints a command's result: the JSON summary with ``--json``,
  its one line (or lines) without.
* :func:`print_error` writes the one error line, ``sketchwb: error: ...``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
import warnings
from pathlib import Path
from typing import Any, Callable, Iterator

from sketchwb_core.atomic_write import OutputError, atomic_output, check_output_path
from sketchwb_core.bspline import CurveError
from sketchwb_core.checks import real_number

__all__ = [
    "number_arg",
    "count_arg",
    "positive_number",
    "output_file",
    "plot_file",
    "output_folder",
    "OutputRefused",
    "PLOT_FORMATS",
    "plot_format",
    "check_output_folder",
    "make_output_folder",
    "save_figure",
    "DEFAULT_MAX_SECONDS",
    "seconds_arg",
    "add_budget_options",
    "progress_printer",
    "end_progress",
    "print_warning",
    "warnings_as_lines",
    "report",
    "print_error",
    "PROG",
]

#: The file types ``--plot`` writes (by the file name's extension).
PLOT_FORMATS = ("png", "svg", "pdf")

#: The command's name, the prefix of its error line.
PROG = "sketchwb"


def number_arg(option: str) -> Callable[[str], float]:
    """An argparse ``type``: a finite float, or a usage error naming ``option``.

    Examples
    --------
    >>> number_arg("--tol")("0.5")
    0.5
    >>> number_arg("--tol")("abc")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: --tol takes a number, got 'abc'
    >>> number_arg("--tol")("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: --tol must be a finite number, got 'nan'
    """

    def parse(text: str) -> float:
        try:
            float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} takes a number, got {text!r}") from None
        try:
            return real_number(text, option)
        except CurveError as err:
            raise argparse.ArgumentTypeError(str(err)) from None

    return parse


def count_arg(option: str, minimum: int = 0) -> Callable[[str], int]:
    """An argparse ``type``: a whole number ``>= minimum``, or a usage error naming ``option``.

    Examples
    --------
    >>> count_arg("--count")("3")
    3
    >>> count_arg("--count")("-2")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: --count must be >= 0, got -2
    """

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} takes a whole number, got {text!r}") from None
        if n < minimum:
            raise argparse.ArgumentTypeError(f"{option} must be >= {minimum}, got {n}")
        return n

    return parse


def positive_number(value: Any, name: str, what: str = "number") -> float:
    """``value`` as a float that is finite and above zero.

    Raises
    ------
    CurveError
        ``"<name> must be a positive <what>, got ..."`` otherwise (a string, a
        NaN, an infinity, zero or less).
    """
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0
    if not ok:
        raise CurveError(f"{name} must be a positive {what}, got {value!r}")
    return float(value)


class OutputRefused(Exception):
    """An output option refused while the arguments are parsed (the message names the option).

    Not a ``ValueError``, so argparse lets it through instead of replacing the
    message by its own ``invalid value``; ``main`` prints it as one error line.
    """


def _refusing(option: str, check: Callable[[str], Any]) -> Callable[[str], Path]:
    def parse(text: str) -> Path:
        try:
            check(text)
        except CurveError as err:
            raise OutputRefused(f"{option}: {err}") from None
        return Path(text)

    return parse


def output_file(option: str) -> Callable[[str], Path]:
    """An argparse ``type``: a file the command writes, checked now (a regular file or a new name).

    Examples
    --------
    >>> output_file("-o/--output")("/dev/null")
    Traceback (most recent call last):
    ...
    freecad_sketchwb.cli.common.OutputRefused: -o/--output: cannot write /dev/null: it is not a regular file (a device, pipe or socket); sketchwb replaces only regular files
    """
    return _refusing(option, check_output_path)


def plot_file(option: str) -> Callable[[str], Path]:
    """An argparse ``type``: a plot file, checked now (its folder, and an extension of :data:`PLOT_FORMATS`).

    Examples
    --------
    >>> plot_file("--plot")("figure.gif")
    Traceback (most recent call last):
    ...
    freecad_sketchwb.cli.common.OutputRefused: --plot: cannot write figure.gif: a plot file name ends in .png, .svg or .pdf
    """

    def check(text: str) -> None:
        plot_format(text)
        check_output_path(text)

    return _refusing(option, check)


def output_folder(option: str) -> Callable[[str], Path]:
    """An argparse ``type``: a folder the command writes files into, checked now (:func:`check_output_folder`)."""
    return _refusing(option, check_output_folder)


def plot_format(path: str | os.PathLike) -> str:
    """The matplotlib format of a plot file (its extension, one of :data:`PLOT_FORMATS`).

    Raises
    ------
    OutputError
        For any other extension, naming the path and the allowed ones.
    """
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in PLOT_FORMATS:
        allowed = ", ".join(f".{e}" for e in PLOT_FORMATS[:-1]) + f" or .{PLOT_FORMATS[-1]}"
        raise OutputError(f"cannot write {os.fspath(path)}: a plot file name ends in {allowed}")
    return ext


def check_output_folder(path: str | os.PathLike) -> Path:
    """A folder to write files into: an existing writable folder, or a new one that can be made.

    Raises
    ------
    OutputError
        If the path is empty, is a file, or neither it nor its nearest
        existing parent is a writable folder.
    """
    text = os.fspath(path)
    if not str(text).strip():
        raise OutputError("the output folder name is empty")
    p = Path(text)
    if p.exists() and not p.is_dir():
        raise OutputError(f"cannot write into {p}: it exists and is not a folder")
    existing = p
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if existing.exists() and not existing.is_dir():
        raise OutputError(f"cannot write into {p}: {existing} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write into {p}: the folder {existing} is not writable")
    return p


def make_output_folder(path: str | os.PathLike) -> Path:
    """:func:`check_output_folder`, then the folder made (with its parents) if it is new."""
    p = check_output_folder(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"cannot make the folder {p}: {err.strerror or err}") from None
    return p


def save_figure(fig: Any, path: str | os.PathLike, dpi: int = 100) -> None:
    """Write a matplotlib figure to ``path`` (format from the extension) through ``atomic_output``.

    Raises
    ------
    OutputError
        For an extension not in :data:`PLOT_FORMATS`, or a path or write
        that :func:`~sketchwb_core.atomic_write.atomic_output` refuses.
    """
    fmt = plot_format(path)
    with atomic_output(path, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi=dpi)


#: The time budget of the long computations (``--max-seconds``) when none is given.
DEFAULT_MAX_SECONDS = 120.0


def seconds_arg(option: str) -> Callable[[str], float]:
    """An argparse ``type``: a time budget in seconds, a finite number above zero.

    Examples
    --------
    >>> seconds_arg("--max-seconds")("30")
    30.0
    >>> seconds_arg("--max-seconds")("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: --max-seconds must be a finite number of seconds > 0, got '0'
    """

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} takes a number of seconds, got {text!r}") from None
        if not (math.isfinite(x) and x > 0):
            raise argparse.ArgumentTypeError(f"{option} must be a finite number of seconds > 0, got {text!r}")
        return x

    return parse


def add_budget_options(p: argparse.ArgumentParser) -> None:
    """``--max-seconds S`` (default :data:`DEFAULT_MAX_SECONDS`) and ``--progress``."""
    p.add_argument(
        "--max-seconds", type=seconds_arg("--max-seconds"), default=DEFAULT_MAX_SECONDS, metavar="S",
        help="time budget in seconds (> 0, default %(default)g): when it runs out, the best result so far "
        "is written and reported with \"stopped\" saying so",
    )
    p.add_argument(
        "--progress", action="store_true",
        help="report progress on standard error (the default when standard error is a terminal)",
    )


def progress_printer(args: argparse.Namespace, command: str) -> Callable[[int, Any, str], None] | None:
    """A ``progress(done, total, message)`` callback that writes to standard error, or ``None``.

    Active with ``--progress`` or when standard error is a terminal; on a
    terminal the line is rewritten in place, otherwise one line per report
    (at most two a second).
    """
    stream = sys.stderr
    tty = bool(getattr(stream, "isatty", lambda: False)())
    if stream is None or not (getattr(args, "progress", False) or tty):
        return None
    import time

    state = {"last": -1.0, "start": time.monotonic()}

    def show(done: int, total: Any, message: str) -> None:
        now = time.monotonic()
        if total is None or done < total:
            if now - state["last"] < 0.5:
                return
        state["last"] = now
        count = f"{done}/{total}" if total is not None else f"{done}"
        text = f"{PROG} {command}: {count} {message}, {now - state['start']:.1f} s"
        try:
            stream.write(("\r\x1b[K" + text) if tty else text + "\n")
            stream.flush()
        except (OSError, ValueError):
            pass

    return show


def end_progress(args: argparse.Namespace) -> None:
    """End a progress line rewritten in place (a newline on a terminal)."""
    stream = sys.stderr
    if stream is not None and bool(getattr(stream, "isatty", lambda: False)()):
        try:
            stream.write("\n")
        except (OSError, ValueError):
            pass


def print_warning(message: str) -> None:
    """Write ``sketchwb: warning: <message>`` to standard error (nothing if it is closed or full)."""
    if sys.stderr is None:
        return
    try:
        print(f"{PROG}: warning: {message}", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


@contextlib.contextmanager
def warnings_as_lines() -> Iterator[None]:
    """Show the ``RuntimeWarning`` s of the work inside as ``sketchwb: warning:`` lines, once each.

    Floating-point noise from numpy (``overflow encountered in ...``) is not
    shown: results are checked for finiteness where it matters.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        finally:
            seen = set()
            for w in caught:
                text = str(w.message)
                if not issubclass(w.category, RuntimeWarning) or " encountered in " in text or text in seen:
                    continue
                seen.add(text)
                print_warning(text)


def report(args: argparse.Namespace, summary: dict, text: str) -> None:
    """Print ``summary`` as one JSON line if ``args.json``, else ``text``."""
    print(json.dumps(summary) if args.json else text)


def print_error(message: str) -> None:
    """Write ``sketchwb: error: <message>`` to standard error (nothing if it is closed or full)."""
    if sys.stderr is None:
        return
    try:
        print(f"{PROG}: error: {message}", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass
