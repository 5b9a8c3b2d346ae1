"""Shape files: STEP, IGES and BREP read and written through OpenCASCADE.

:func:`read_shape` / :func:`write_shape` read and write STEP, IGES and BREP
files (chosen by the extension, :func:`shape_format`).  Writing is atomic: the
file goes to a temporary name in the target folder, is read back and checked
(same number of edges and faces), and only then renamed over the target.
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
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Reader, STEPControl_Writer
from OCP.TopoDS import TopoDS_Compound, TopoDS_Shape

from sketchwb_core.bspline import BSplineCurve, CurveError

from .curves import to_edge
from .topology import count_topology

__all__ = [
    "SHAPE_FORMATS",
    "shape_format",
    "read_shape",
    "write_shape",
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


def read_shape(path: str | Path) -> TopoDS_Shape:
    """Read a STEP, IGES or BREP file into one shape.

    The format comes from the extension (:data:`SHAPE_FORMATS`); OpenCASCADE's
    console messages are captured, and the last one is quoted when the file
    cannot be read.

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
        Unknown extension; missing, empty or unreadable file, or a file
        without any shape or without edges.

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
    shape: TopoDS_Shape | None = None
    with _captured_stdout() as log:
        try:
            if fmt == "BREP":
                s = TopoDS_Shape()
                ok = BRepTools.Read_s(s, str(p), BRep_Builder())
                shape = s if ok and not s.IsNull() else None
            else:
                reader = STEPControl_Reader() if fmt == "STEP" else IGESControl_Reader()
                # Never transfer after a failed read: OpenCASCADE may crash.
                if reader.ReadFile(str(p)) == IFSelect_RetDone and reader.TransferRoots() > 0:
                    s = reader.OneShape()
                    shape = None if s.IsNull() else s
        except Exception as err:
            raise CurveError(f"{p}: OpenCASCADE failed to read the {fmt} file: {err}") from err
    if shape is None:
        why = _occ_message(log)
        raise CurveError(f"{p}: cannot read it as a {fmt} file" + (f" ({why})" if why else "") + " or it holds no shape")
    counts = count_topology(shape)
    if counts["edges"] == 0:
        raise CurveError(f"{p}: the {fmt} file holds no edges")
    return shape


def _write_raw(shape: TopoDS_Shape, path: Path, fmt: str) -> None:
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
            raise CurveError(f"{path}: OpenCASCADE failed to write the {fmt} file: {err}") from err
    if not ok:
        why = _occ_message(log)
        raise CurveError(f"{path}: OpenCASCADE could not write the {fmt} file" + (f" ({why})" if why else ""))


def write_shape(shape: TopoDS_Shape, path: str | Path, verify: bool = True) -> dict:
    """Write ``shape`` to a STEP, IGES or BREP file, atomically.

    The file is written under a temporary name in the target folder, read back
    (``verify``: the same number of edges and faces as ``shape``, else a
    :class:`CurveError`) and renamed over ``path``; an existing ``path`` is
    never half-written, and nothing is left behind on failure.  The written
    file gets the permissions of the file it replaces, else those of a new
    file.

    Parameters
    ----------
    shape : TopoDS_Shape
        The shape to write (not null).
    path : str or Path
        Target file; its extension chooses the format (:data:`SHAPE_FORMATS`)
        and its folder must exist.
    verify : bool, default True
        Read the written file back and compare the numbers of edges and faces.

    Returns
    -------
    dict
        ``{"edges", "faces"}`` of the file as read back (of ``shape`` when
        ``verify`` is False).

    Raises
    ------
    CurveError
        Unknown extension, empty shape, missing folder, OpenCASCADE failing to
        write, or (``verify``) a file that does not read back with the same
        numbers of edges and faces; ``path`` is then left as it was.

    Examples
    --------
    >>> import build123d as bd
    >>> from freecad_sketchwb import occ
    >>> occ.write_shape(bd.Box(1, 2, 3).wrapped, "box.step")  # doctest: +SKIP
    {'edges': 12, 'faces': 6}
    """
    p = Path(path)
    fmt = shape_format(p)
    if shape is None or shape.IsNull():
        raise CurveError("nothing to write: the shape is empty")
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise CurveError(f"{p}: the folder {folder} does not exist")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=p.suffix, dir=folder)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        _write_raw(shape, tmp, fmt)
        want = count_topology(shape)
        got = want
        if verify:
            back = read_shape(tmp)
            got = count_topology(back)
            if (got["edges"], got["faces"]) != (want["edges"], want["faces"]):
                raise CurveError(
                    f"{p}: the written {fmt} file reads back with {got['edges']} edges and {got['faces']} faces "
                    f"instead of {want['edges']} and {want['faces']}; not written"
                )
        os.chmod(tmp, _target_mode(p))
        os.replace(tmp, p)
    finally:
        if tmp.exists():
            tmp.unlink()
    return {"edges": got["edges"], "faces": got["faces"]}


def _target_mode(path: Path) -> int:
    """Permissions for the written file: those of the file it replaces, else
    what a plain ``open(path, "w")`` would give (``mkstemp`` makes 0600)."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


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

