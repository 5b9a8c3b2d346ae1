"""Replace edge: put a smoothed curve back into its solid (what the command does, the view provider).

The command (:class:`.commands.ReplaceEdgeCommand`) hands the selection to
:func:`replace_selected`.  Select a curve object (a Smooth or Remove knots
result) whose ``Source`` is one edge of a solid or shell; the command finds the shape and the edge from that
link and commits ``make_replace_edge(shape, "EdgeN", curve)`` and a recompute
through ``Gui.doCommand`` in one undo transaction.  The rebuild is checked
before anything is added: a curve that cannot bound a face leaves the document
as it was and the report view names the face.  On success the report view
confirms what was done (the gap on each face, the edge tolerance).  The source
shape is hidden, as Part features hide their base; the result claims the shape
and the curve in the tree.
"""

from __future__ import annotations

import FreeCAD as App

from .resources import icon_path

__all__ = ["replace_selected", "ViewProviderReplaceEdge", "replace_edge_lines", "SELECT"]

#: What the command takes.
SELECT = "select a Smooth or Remove knots result made from one edge of a solid"


def replace_edge_lines(doc, shape_obj, edge_name: str, curve_obj) -> list[str]:
    """The Python lines the command runs (recorded in the macro)."""
    d = f"App.getDocument({doc.Name!r})"

    def ref(o) -> str:
        return f"App.getDocument({o.Document.Name!r}).getObject({o.Name!r})"

    return [
        "import freecad_sketchwb.features.replace_edge as sketchwb_replace_edge",
        f"sketchwb_replace_edge.make_replace_edge({ref(shape_obj)}, {edge_name!r}, {ref(curve_obj)}, doc={d})",
        f"{d}.recompute()",
    ]


def replace_selected(links, menu: str = "Replace edge", select: str = SELECT) -> None:
    """What the command does with the selection ``links`` (``[(object, subs)]``): one curve
    object whose Source is one edge of a shape; raises CurveError before any change."""
    from sketchwb_core.bspline import CurveError

    from freecad_sketchwb.features.replace_edge import ReplaceEdgeFeature, edge_source, rebuild

    from .commands import dialog_free
    from .panel_base import run_transaction

    if not dialog_free(menu):
        return
    if len(links) != 1:
        raise CurveError(f"{len(links)} objects selected; {select}")
    curve_obj = links[0][0]
    shape_obj, edge_name = edge_source(curve_obj)
    res = rebuild(shape_obj, edge_name, curve_obj)  # refuses before the document changes
    doc = shape_obj.Document
    before = {o.Name for o in doc.Objects}
    run_transaction(doc, "Replace edge", replace_edge_lines(doc, shape_obj, edge_name, curve_obj))
    made = [o for o in doc.Objects if o.Name not in before
            and getattr(getattr(o, "Proxy", None), "Type", "") == ReplaceEdgeFeature.TYPE]
    if not made:
        App.Console.PrintError(f"sketchwb {menu}: no result was made\n")
        return
    obj = made[0]
    state = getattr(obj, "State", [])
    if "Invalid" in state or "Error" in state:
        App.Console.PrintError(f"sketchwb {menu}: {obj.Label} failed to recompute\n")
        return
    App.Console.PrintMessage(f"sketchwb {menu}: {shape_obj.Label}.{res.describe()} -> {obj.Label}\n")


class ViewProviderReplaceEdge:
    """The result's icon; the shape and the curve shown as its children in the tree."""

    ICON = "replace_edge"

    def __init__(self, vobj):
        vobj.Proxy = self

    def attach(self, vobj) -> None:
        self.Object = vobj.Object

    def getIcon(self) -> str:
        return icon_path(self.ICON)

    def claimChildren(self) -> list:
        obj = getattr(self, "Object", None)
        if obj is None:
            return []
        link = getattr(obj, "Edge", None)
        kids = [link[0]] if link else []
        curve = getattr(obj, "Curve", None)
        if curve is not None:
            kids.append(curve)
        return kids

    def __getstate__(self):
        return None

    def __setstate__(self, state) -> None:
        return None

    def dumps(self):
        return None

    def loads(self, state) -> None:
        return None
