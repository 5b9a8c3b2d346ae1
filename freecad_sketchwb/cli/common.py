"""What the ``sketchwb`` sub-commands share: argument types, the report, the error line.

* :func:`number_arg` and :func:`count_arg` are argparse ``type`` functions: a
  bad value is a usage error that names the option (exit status 2).
  :func:`number_arg` checks through :func:`sketchwb_core.checks.real_number`, so
  a NaN or an infinity reads as it does everywhere else ("must be a finite
  number").
* :func:`positive_number` checks a tolerance that must be above zero.
* :func:`report` prints a command's result: the JSON summary with ``--json``,
  its one line (or lines) without.
* :func:`print_error` writes the one error line, ``sketchwb: error: ...``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any, Callable

from sketchwb_core.bspline import CurveError
from sketchwb_core.checks import real_number

__all__ = ["number_arg", "count_arg", "positive_number", "report", "print_error", "PROG"]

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


def report(args: argparse.Namespace, summary: dict, text: str) -> None:
    """Print ``summary`` as one JSON line if ``args.json``, else ``text``."""
    print(json.dumps(summary) if args.json else text)


def print_error(message: str) -> None:
    """Write ``sketchwb: error: <message>`` to standard error."""
    print(f"{PROG}: error: {message}", file=sys.stderr)
