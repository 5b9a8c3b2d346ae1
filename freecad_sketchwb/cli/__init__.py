"""The ``sketchwb`` command line (the console script ``freecad_sketchwb.cli:main``).

Commands::

    sketchwb demo [-o DIR]
    sketchwb fit POINTS [--level J] [--filter [STRENGTH]] -o CURVE.json [--json]
    sketchwb smooth CURVE.json --level L [--continuity none|C0|C1|C2] -o OUT.json [--json]
    sketchwb segment CURVE_OR_POINTS [--method multiscale|thesis] [--angle DEG | --threshold TR] [--json] [--plot FILE.png]
    sketchwb sketch (POINTS | --jsonl STROKES.jsonl) [--json]
    sketchwb optimal-knots (--function F | --curve X Y | --bspline CURVE.json) --knots N ...
    sketchwb remove-knots CURVE.json (--count N | --tol T) ... -o OUT.json [--json]
    sketchwb report CURVE_OR_FILE [--edge N ...] [--source FILE] [--json]
    sketchwb batch IN --operation smooth|remove-knots [--tol T | --rel-tol R] ... -o OUT

Errors in the input are reported in one line (``sketchwb: error: ...``) with
exit status 2; no output file is written then.

Modules
-------
main            :func:`main` and :func:`build_parser`; :data:`~.main.COMMANDS` lists the sub-commands
common          argument types (:func:`~.common.number_arg`, :func:`~.common.count_arg`),
                the ``--json`` report and the error line
demo            ``sketchwb demo``, and :func:`~.demo.run_demo`, the demo itself
fit             ``sketchwb fit``
smooth          ``sketchwb smooth``
segment         ``sketchwb segment`` and its plot
sketch          ``sketchwb sketch``: strokes as lines, arcs, circles and free curves with constraints
stroke_lines    the ``--jsonl`` loop of segment and sketch: one JSON object a stroke, errors as entries
optimal_knots   ``sketchwb optimal-knots`` and its plots
remove_knots    ``sketchwb remove-knots``
report          ``sketchwb report``: fairness numbers of a curve or of a file's edges
batch           ``sketchwb batch`` and :func:`~.batch.process_file`, its headless form

Each sub-command module defines ``register(subparsers)``.  The package's
``main`` is the function (``from freecad_sketchwb.cli import main``); the
module of that name is reached as ``from freecad_sketchwb.cli.main import ...``.
``python -m freecad_sketchwb.cli`` runs the command line too.
"""

from .main import build_parser, main

__all__ = ["main", "build_parser"]
