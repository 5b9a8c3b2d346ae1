"""The ``sketchwb`` entry point: the parser of every sub-command, and :func:`main`.

Each module of :data:`COMMANDS` defines ``register(subparsers)``, which adds its
sub-parser and sets ``func`` (an ``args -> exit status`` function); the
commands appear in ``sketchwb --help`` in this order.  A sub-command module
imports nothing heavy (OCP, matplotlib, the numerical work) at module level, so
``sketchwb --help`` stays fast; its command imports what it needs when it runs.
"""

from __future__ import annotations

import argparse
from typing import Sequence

from sketchwb_core.bspline import CurveError

from . import batch, demo, fit, optimal_knots, remove_knots, segment, smooth
from .common import PROG, print_error

__all__ = ["main", "build_parser", "COMMANDS"]

#: The sub-command modules, in the order of ``sketchwb --help``.
COMMANDS = (demo, fit, smooth, segment, optimal_knots, remove_knots, batch)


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

    Bad input (a :class:`~sketchwb_core.bspline.CurveError`) is reported in one
    line, ``sketchwb: error: ...``, with exit status 2; usage errors exit
    through argparse with status 2 as well.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CurveError as err:
        print_error(str(err))
        return 2
    except KeyboardInterrupt:  # pragma: no cover
        return 130
