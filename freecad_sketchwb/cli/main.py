"""The ``sketchwb`` entry point: the parser of every sub-command, and :func:`main`.

Each module of :data:`COMMANDS` defines ``register(subparsers)``, which adds its
sub-parser and sets ``func`` (an ``args -> exit status`` function); the
commands appear in ``sketchwb --help`` in this order.  A sub-command module
imports nothing heavy (OCP, matplotlib, the numerical work) at module level, so
``sketchwb --help`` stays fast; its command imports what it needs when it runs.

Standard output behaves as in Unix tools: when the reader goes away early
(``sketchwb ... --json | head -c 10``) the command ends quietly with status
141 (128 + SIGPIPE, what the shell reports for a tool killed by the broken
pipe); when standard output is closed (``>&-``) or cannot be written (a full
disk, ``> /dev/full``) the command says so in one error line, exit status 2.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import os
import sys
from typing import Any, Sequence

from sketchwb_core.atomic_write import error_reason
from sketchwb_core.bspline import CurveError

from . import batch, demo, fit, optimal_knots, remove_knots, report, segment, sketch, smooth
from .common import PROG, OutputRefused, print_error

__all__ = ["main", "build_parser", "COMMANDS"]

#: The sub-command modules, in the order of ``sketchwb --help``.
COMMANDS = (demo, fit, smooth, segment, sketch, optimal_knots, remove_knots, report, batch)


def build_parser() -> argparse.ArgumentParser:
    """The ``sketchwb`` parser with every sub-command of :data:`COMMANDS`."""
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Turn rough curves into clean CAD curves (multiresolution fitting and smoothing).",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for command in COMMANDS:
        command.register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``sketchwb`` on ``argv`` (default: the process's arguments); return the exit status.

    Bad input (a :class:`~sketchwb_core.bspline.CurveError`) and refused output
    paths (checked while the arguments are parsed, before any work) are
    reported in one line, ``sketchwb: error: ...``, with exit status 2; usage
    errors exit through argparse with status 2 as well.  Standard output: see
    the module's documentation.
    """
    if sys.stdout is None:
        print_error("standard output is closed; nothing would show the result (give it a file or a pipe)")
        return 2
    real = sys.stdout
    sys.stdout = _GuardedStream(real)
    try:
        code = _parse_and_run(argv)
        sys.stdout.flush()  # on every path: a failing flush at the interpreter's exit would be a traceback
        return code
    except _StdoutFailed as err:
        return _stdout_failure(err.error)
    finally:
        sys.stdout = real


def _parse_and_run(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except OutputRefused as err:
        print_error(str(err))
        return 2
    except SystemExit:  # --help or a usage error: what argparse printed must reach the reader
        sys.stdout.flush()
        raise
    try:
        return int(args.func(args) or 0)
    except CurveError as err:
        print_error(str(err))
        return 2
    except KeyboardInterrupt:  # pragma: no cover
        return 130


class _StdoutFailed(BaseException):
    """Writing to standard output failed (``error`` is the ``OSError``).

    A ``BaseException``, as ``KeyboardInterrupt``: a command's ``except
    Exception`` (one bad file among many) must not take it for its own error.
    """

    def __init__(self, error: OSError) -> None:
        super().__init__(str(error))
        self.error = error


class _GuardedStream:
    """Standard output whose write errors are :class:`_StdoutFailed`, told apart from the command's own errors."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except OSError as err:
            raise _StdoutFailed(err) from None

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as err:
            raise _StdoutFailed(err) from None

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _stdout_failure(error: OSError) -> int:
    """The exit status after standard output failed; the buffered rest goes to the null device."""
    _discard_stdout()
    if isinstance(error, BrokenPipeError) or error.errno == errno.EPIPE:
        return 141
    print_error(f"cannot write to standard output: {error_reason(error)}")
    return 2


def _discard_stdout() -> None:
    """Point standard output at the null device, so the interpreter's last flush does not fail again."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a real file (a test's capture): nothing to do
        return
    with contextlib.suppress(OSError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, fd)
        os.close(devnull)
