"""Shape files: STEP, IGES and BREP read and written through OpenCASCADE.

:func:`read_shape` / :func:`write_shape` read and write STEP, IGES and BREP
files (chosen by the extension, :func:`shape_format`).

Reading checks what OpenCASCADE's reader says before the shape is used: the
status of ``ReadFile``, the model's check list (entities that failed to load:
bad syntax, unresolved references, wrong parameter counts; a damaged file is
refused *before* its transfer, which may crash on it), the number of roots
transferred, the entities that failed to translate, and a null result.

Writing is atomic (:func:`sketchwb_core.atomic_write.atomic_output`): the file
goes to a unique temporary name in the target folder, is read back and checked,
and only then renamed over the target; the temporary file is removed on any
error and on SIGINT / SIGTERM.  The read-back is compared with what the file
must give (:func:`shape_facts`: edges, faces, the faces that fail
``BRepCheck``): by default those of the shape itself, or, given a
``reference``, those of the reference shape after the same write and read
(:func:`round_trip`), so that a change the file format itself makes (a STEP
file whose 116 edges read back as 118) is not blamed on the new shape.  A
failed check raises :class:`ReadBackError`, which carries both sides.
:func:`write_curves_step` writes core curves as edges of one STEP compound.

OpenCASCADE prints its reader and writer messages on the C-level standard
output; every file operation here captures them (they end up in the error
message when a file cannot be read) so that ``--json`` output stays clean.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from pathlib import Path
from typing import Iterator, Sequence

from OCP.BRep import BRep_Builder
from OCP.BRepTools import BRepTools
from OCP.IFSelect import IFSelect_RetDone
from OCP.IGESControl import IGESControl_Reader, IGESControl_Writer
from OCP.Interface import Interface_CheckIterator, Interface_CheckTool
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Reader, STEPControl_Writer
from OCP.TopoDS import TopoDS_Compound, TopoDS_Shape

from sketchwb_core.atomic_write import atomic_output
from sketchwb_core.bspline import BSplineCurve, CurveError

from .curves import to_edge
from .topology import count_topology, invalid_faces, require_shape

__all__ = [
    "SHAPE_FORMATS",
    "ReadBackError",
    "shape_format",
    "read_shape",
    "write_shape",
    "round_trip",
    "shape_facts",
    "write_curves_step",
]

#: File extensions read and written, and the format of each.
SHAPE_FORMATS = {".step": "STEP", ".stp": "STEP", ".iges": "IGES", ".igs": "IGES", ".brep": "BREP", ".brp": "BREP"}


@contextlib.contextmanager
def _captured_stdout() -> Iterator[list[str]]:
    """Capture what OpenCASCADE prints on file descriptor 1.

    Yields a list that holds the captured text (one string) after the block.
    """
    out: list[str] = []
    try:
        sys.stdout.flush()
    except (AttributeError, ValueError):  # pragma: no cover - closed or odd stdout
        pass
    try:
        saved = os.dup(1)
    except OSError:  # pragma: no cover - no fd 1 (embedded interpreters)
        yield out
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 1)
        try:
            yield out
        finally:
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))


def _occ_message(captured: list[str]) -> str:
    """The last meaningful line OpenCASCADE printed, without colour codes."""
    import re

    text = re.sub(r"\x1b\[[0-9;]*m", "", "".join(captured))
    lines = [ln.strip(" *\t") for ln in text.splitlines() if ln.strip(" *\t")]
    return lines[-1] if lines else ""


def shape_format(path: str | Path) -> str:
    """``"STEP"``, ``"IGES"`` or ``"BREP"`` from the file extension."""
    ext = Path(path).suffix.lower()
    if ext not in SHAPE_FORMATS:
        raise CurveError(
            f"{Path(path).name}: unknown file type {ext or '(no extension)'!r}; use "
            + ", ".join(SHAPE_FORMATS)
        )
    return SHAPE_FORMATS[ext]


class ReadBackError(CurveError):
    """A written file that does not read back as it must (:func:`write_shape`).

    ``written`` and ``expected`` are :func:`shape_facts` of the file as read
    back and of what it had to give; the target file was left as it was.
    """

    def __init__(self, message: str, written: dict, expected: dict):
        super().__init__(message)
        self.written = written
        self.expected = expected


def read_shape(path: str | Path) -> TopoDS_Shape:
    """Read a STEP, IGES or BREP file into one shape.

    The format comes from the extension (:data:`SHAPE_FORMATS`); OpenCASCADE's
    console messages are captured, and the last one is quoted when the file
    cannot be read.  A STEP or IGES file is refused when OpenCASCADE's reader
    reports entities that failed to load (a damaged file: bad syntax,
    unresolved references) or to translate, so that no incomplete shape, and
    no transfer of a damaged model (which can crash the process), gets through.

    Parameters
    ----------
    path : str or Path
        A ``.step``/``.stp``, ``.iges``/``.igs`` or ``.brep``/``.brp`` file.

    Returns
    -------
    TopoDS_Shape
        All roots of the file as one shape (a compound when there are
        several); it holds at least one edge.

    Raises
    ------
    CurveError
        Unknown extension; missing, empty, unreadable or damaged file; a file
        without any shape or without edges.  The message names the file.

    Examples
    --------
    >>> from freecad_sketchwb import occ
    >>> shape = occ.read_shape("part.step")  # doctest: +SKIP
    >>> occ.count_topology(shape)  # doctest: +SKIP
    {'edges': 12, 'faces': 6}
    """
    p = Path(path)
    fmt = shape_format(p)
    if not p.is_file():
        raise CurveError(f"{p}: no such file")
    if p.stat().st_size == 0:
        raise CurveError(f"{p}: the file is empty")
    return _read_file(p, fmt, p)


def _read_file(path: Path, fmt: str, name: Path) -> TopoDS_Shape:
    """Read ``path`` as a ``fmt`` file (``name`` in the messages); see :func:`read_shape`."""
    with _captured_stdout() as log:
        try:
            shape = _read_brep(path) if fmt == "BREP" else _read_exchange(path, fmt, name)
        except CurveError:
            raise
        except Exception as err:
            raise CurveError(f"{name}: OpenCASCADE failed to read the {fmt} file: {err}") from err
    if shape is None or shape.IsNull():
        why = _occ_message(log)
        raise CurveError(f"{name}: cannot read it as a {fmt} file" + (f" ({why})" if why else "") + " or it holds no shape")
    if count_topology(shape)["edges"] == 0:
        raise CurveError(f"{name}: the {fmt} file holds no edges")
    return shape


def _read_brep(path: Path) -> TopoDS_Shape | None:
    s = TopoDS_Shape()
    ok = BRepTools.Read_s(s, str(path), BRep_Builder())
    return s if ok and not s.IsNull() else None


def _read_exchange(path: Path, fmt: str, name: Path) -> TopoDS_Shape | None:
    """A STEP or IGES file through its reader, every status checked before the next step."""
    reader = STEPControl_Reader() if fmt == "STEP" else IGESControl_Reader()
    status = reader.ReadFile(str(path))
    if status != IFSelect_RetDone:  # never transfer after a failed read: OpenCASCADE may crash
        return None
    model = reader.Model()
    n_bad, first = _failures(Interface_CheckTool(model).CompleteCheckList())
    if n_bad:
        raise CurveError(
            f"{name}: the {fmt} file is damaged: {n_bad} of its {model.NbEntities()} entities failed to load "
            f"(bad syntax, unresolved references or wrong parameters; first: {first}); it is not transferred"
        )
    if reader.NbRootsForTransfer() == 0:
        raise CurveError(f"{name}: the {fmt} file holds no shape to transfer")
    if reader.TransferRoots() == 0:
        return None
    process = reader.WS().TransferReader().TransientProcess()
    n_bad, first = _failures(process.CheckList(True))
    if n_bad:
        raise CurveError(
            f"{name}: {n_bad} entities of the {fmt} file failed to translate (first: {first}); "
            "the shape would be incomplete"
        )
    return reader.OneShape()


def _failures(checks: Interface_CheckIterator) -> tuple[int, str]:
    """Number of checks with a failure in the list (an entity, or the file as a whole), and the first message."""
    n, first = 0, ""
    checks.Start()
    while checks.More():
        c = checks.Value()
        if c.NbFails() > 0:
            n += 1
            if not first:
                first = str(c.CFail(1, True)).strip()
        checks.Next()
    return n, first


def _write_raw(shape: TopoDS_Shape, path: Path, fmt: str, name: Path) -> None:
    with _captured_stdout() as log:
        try:
            if fmt == "STEP":
                w = STEPControl_Writer()
                ok = w.Transfer(shape, STEPControl_AsIs) == IFSelect_RetDone and w.Write(str(path)) == IFSelect_RetDone
            elif fmt == "IGES":
                w = IGESControl_Writer("MM", 1)  # 1: B-rep entities (faces keep their edges)
                ok = bool(w.AddShape(shape))
                w.ComputeModel()
                ok = ok and bool(w.Write(str(path)))
            else:
                ok = bool(BRepTools.Write_s(shape, str(path)))
        except Exception as err:
            raise CurveError(f"{name}: OpenCASCADE failed to write the {fmt} file: {err}") from err
    if not ok:
        why = _occ_message(log)
        raise CurveError(f"{name}: OpenCASCADE could not write the {fmt} file" + (f" ({why})" if why else ""))


def shape_facts(shape: TopoDS_Shape) -> dict:
    """What a read-back is compared on: ``{"edges", "faces", "invalid_faces"}``.

    ``invalid_faces`` lists the 1-based indices (``MapShapes`` order) of the
    faces that fail ``BRepCheck``, each face checked on its own.
    """
    counts = count_topology(shape)
    return {"edges": counts["edges"], "faces": counts["faces"], "invalid_faces": invalid_faces(shape)}


def round_trip(shape: TopoDS_Shape, fmt: str, scratch: str | Path | None = None) -> TopoDS_Shape:
    """``shape`` written as a ``fmt`` file (``"STEP"``, ``"IGES"``, ``"BREP"``) and read back.

    ``scratch`` is the file to use (it is overwritten, and left for the caller
    to remove); without it a temporary file is made and removed.
    """
    shape = require_shape(shape, "shape to write")
    if fmt not in set(SHAPE_FORMATS.values()):
        raise CurveError(f"unknown format {fmt!r}; use one of STEP, IGES, BREP")
    if scratch is not None:
        _write_raw(shape, Path(scratch), fmt, Path(scratch))
        return _read_file(Path(scratch), fmt, Path(scratch))
    fd, name = tempfile.mkstemp(prefix=".sketchwb-round-trip.", suffix=".tmp")
    os.close(fd)
    try:
        return round_trip(shape, fmt, name)
    finally:
        with contextlib.suppress(OSError):
            os.unlink(name)


def _readback_problem(got: dict, want: dict, fmt: str, against: str) -> str:
    """What is wrong with a read-back (``""``: nothing); ``against`` names what ``want`` is of."""
    if (got["edges"], got["faces"]) != (want["edges"], want["faces"]):
        return (
            f"the written {fmt} file reads back with {got['edges']} edges and {got['faces']} faces "
            f"instead of {want['edges']} and {want['faces']} (those of {against})"
        )
    worse = sorted(set(got["invalid_faces"]) - set(want["invalid_faces"]))
    if worse:
        listed = ", ".join(map(str, worse[:20])) + (" ..." if len(worse) > 20 else "")
        return (
            f"in the written {fmt} file {len(worse)} face{'s' if len(worse) > 1 else ''} "
            f"({'faces' if len(worse) > 1 else 'face'} {listed}) fail BRepCheck that pass in {against}"
        )
    return ""


def write_shape(shape: TopoDS_Shape, path: str | Path, verify: bool = True, reference: TopoDS_Shape | None = None) -> dict:
    """Write ``shape`` to a STEP, IGES or BREP file, atomically and checked.

    The file is written under a unique temporary name in the target folder,
    read back and compared (``verify``) with what it must give, and only then
    renamed over ``path``; an existing ``path`` is never half-written, and
    nothing is left behind on failure or on SIGINT / SIGTERM.  The written
    file gets the permissions of the file it replaces, else those of a new
    file.

    Parameters
    ----------
    shape : TopoDS_Shape
        The shape to write (not null).
    path : str or Path
        Target file; its extension chooses the format (:data:`SHAPE_FORMATS`),
        it must be a regular file or a new name in an existing, writable folder.
    verify : bool, default True
        Read the written file back and compare its :func:`shape_facts` (numbers
        of edges and faces; no face failing ``BRepCheck`` that should pass).
    reference : TopoDS_Shape, optional
        The shape ``shape`` was made from (an input file's shape): the
        read-back must then match the reference's own round trip through the
        same writer and reader (:func:`round_trip`), not ``shape`` itself, so
        that what the format changes anyway is not counted.

    Returns
    -------
    dict
        ``{"edges", "faces", "invalid_faces"}`` of the file as read back (of
        ``shape`` when ``verify`` is False) and ``"expected"``: the facts it
        was compared with (None without ``verify``).

    Raises
    ------
    ReadBackError
        (``verify``) the file does not read back as it must; it carries both
        sides, and ``path`` is left as it was.
    CurveError
        Unknown extension, null shape, a refused target
        (:class:`~sketchwb_core.atomic_write.OutputError`: a folder, a device,
        a missing folder, a full disk), OpenCASCADE failing to write.

    Examples
    --------
    >>> import build123d as bd
    >>> from freecad_sketchwb import occ
    >>> info = occ.write_shape(bd.Box(1, 2, 3).wrapped, "box.step")  # doctest: +SKIP
    >>> info["edges"], info["faces"], info["invalid_faces"]  # doctest: +SKIP
    (12, 6, [])
    """
    p = Path(path)
    fmt = shape_format(p)
    shape = require_shape(shape, "shape to write")
    if reference is not None:
        reference = require_shape(reference, "reference shape")
    with atomic_output(p, "path") as tmp:
        expected = None
        if verify:
            # the reference's own round trip goes through the same temp file first
            expected = shape_facts(round_trip(reference, fmt, tmp) if reference is not None else shape)
        _write_raw(shape, Path(tmp), fmt, p)
        if not verify:
            return {**shape_facts(shape), "expected": None}
        got = shape_facts(_read_file(Path(tmp), fmt, p))
        against = "the input after the same write and read" if reference is not None else "the shape written"
        problem = _readback_problem(got, expected, fmt, against)
        if problem:
            raise ReadBackError(f"{p}: {problem}; not written", got, expected)
    return {**got, "expected": expected}


def write_curves_step(curves: Sequence[BSplineCurve], path: str | Path) -> None:
    """Write curves as edges of one compound to a STEP file (atomically).

    2-D curves lie in the plane ``z = 0``.  Used by ``sketchwb demo``.
    """
    if len(curves) == 0:
        raise CurveError("no curves to write")
    comp = TopoDS_Compound()
    builder = BRep_Builder()
    builder.MakeCompound(comp)
    for c in curves:
        builder.Add(comp, to_edge(c))
    fmt = shape_format(path)
    if fmt != "STEP":
        raise CurveError(f"write_curves_step writes STEP files (.step, .stp); got {Path(path).name}")
    write_shape(comp, path)

