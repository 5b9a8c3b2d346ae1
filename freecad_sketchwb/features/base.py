"""What every sketchwb document object shares: properties, version stamp, proxy base.

The version comes from one place, :data:`freecad_sketchwb.__version__`; each
object stores the version that last built it in ``SketchwbVersion`` (read
only), which :meth:`FeatureProxy.onDocumentRestored` can use to migrate old
objects.  Results are computed only in ``execute``; a failure raises
:class:`~sketchwb_core.bspline.CurveError` there, which FreeCAD shows on the object.
"""

from __future__ import annotations

from typing import Any, Sequence

import FreeCAD

from freecad_sketchwb import __version__

__all__ = ["VERSION", "FeatureProxy", "add_property", "add_enum_property", "set_read_only", "new_feature",
           "view_provider_class", "normalise_links", "link_value", "links_text", "display_points"]

VERSION = __version__
#: Property group of the inputs and of the computed values.
INPUT_GROUP = "Sketchwb"
RESULT_GROUP = "Result"


def add_property(obj, kind: str, name: str, group: str, doc: str, value: Any = None, read_only: bool = False) -> None:
    """Add a property if the object lacks it (old documents get new ones this way)."""
    if name not in obj.PropertiesList:
        obj.addProperty(kind, name, group, doc)
        if value is not None:
            setattr(obj, name, value)
    if read_only:
        set_read_only(obj, name)


def add_enum_property(obj, name: str, doc: str, choices: Sequence[str], default: str, group: str = INPUT_GROUP) -> None:
    """Add an ``App::PropertyEnumeration`` of ``choices`` set to ``default`` if the object lacks it."""
    if name not in obj.PropertiesList:
        obj.addProperty("App::PropertyEnumeration", name, group, doc)
        setattr(obj, name, list(choices))
        setattr(obj, name, default)


def display_points(P):
    """Points ``(n, 3)`` for the 3D view: z = 0 added to plane points ``(n, 2)``."""
    import numpy as np

    P = np.asarray(P)
    if P.shape[1] == 2:
        P = np.c_[P, np.zeros(P.shape[0])]
    return P


def set_read_only(obj, name: str) -> None:
    obj.setEditorMode(name, 1)


def _is_object(x: Any) -> bool:
    return hasattr(x, "TypeId") and hasattr(x, "Document")


def _is_pair(x: Any) -> bool:
    if not (isinstance(x, (tuple, list)) and len(x) == 2 and _is_object(x[0])):
        return False
    subs = x[1]
    return isinstance(subs, str) or (isinstance(subs, (tuple, list)) and all(isinstance(s, str) for s in subs))


def normalise_links(source: Any) -> list[tuple[Any, tuple[str, ...]]]:
    """The value of an ``App::PropertyLinkSubList`` from friendly forms.

    Accepts a document object (all of it), ``(obj, "Edge1")``,
    ``(obj, ["Edge1", "Edge2"])``, or a list of these.  The order is kept.
    """
    from sketchwb_core.bspline import CurveError

    def one(item: Any) -> tuple[Any, tuple[str, ...]]:
        if _is_object(item):
            return item, ()
        if _is_pair(item):
            obj, subs = item
            if isinstance(subs, str):
                subs = (subs,)
            return obj, tuple(s for s in subs if s)
        raise CurveError(f"a source is a document object or (object, sub-element names); got {item!r}")

    if source is None:
        return []
    if _is_object(source) or _is_pair(source):
        return [one(source)]
    try:
        items = list(source)
    except TypeError:
        raise CurveError(f"a source is a document object or (object, sub-element names); got {source!r}") from None
    return [one(item) for item in items]


def link_value(links: Sequence[tuple[Any, Sequence[str]]]) -> list:
    """What to assign to an ``App::PropertyLinkSubList``: a whole object needs an
    empty sub-name (an empty tuple would drop the link)."""
    return [(obj, tuple(subs) if subs else "") for obj, subs in links]


def view_provider_class(path: str):
    """The view provider class at the dotted ``path``
    (``freecad_sketchwb.gui.view_providers_more.ViewProviderSegment``).

    The feature modules are headless and never import :mod:`freecad_sketchwb.gui`
    at module level; the class is imported by its path, only with the GUI up.
    """
    import importlib

    module, _, cls = path.rpartition(".")
    return getattr(importlib.import_module(module), cls)


def new_feature(doc, name: str, proxy_cls, view_provider: str | None = None):
    """Create a ``Part::FeaturePython`` with ``proxy_cls`` and, with the GUI up,
    its view provider.

    ``view_provider`` is the dotted path of the class (see
    :func:`view_provider_class`); ``None`` takes the proxy class's
    :attr:`FeatureProxy.VIEW_PROVIDER`.  The module path of that class is what
    saved documents record: a view provider that moves leaves a re-export at
    its old path.
    """
    doc = doc or FreeCAD.ActiveDocument
    if doc is None:
        from sketchwb_core.bspline import CurveError

        raise CurveError("no active document: create or open one first")
    obj = doc.addObject("Part::FeaturePython", name)
    proxy_cls(obj)
    vp = view_provider or getattr(proxy_cls, "VIEW_PROVIDER", None)
    if FreeCAD.GuiUp and vp:
        view_provider_class(vp)(obj.ViewObject)
    return obj


class FeatureProxy:
    """Base of the sketchwb proxies.  Subclasses set :attr:`TYPE` and define
    :meth:`setup_properties` (idempotent) and :meth:`execute`."""

    TYPE = "Sketchwb::Feature"
    #: Dotted path of the view provider class; None: FreeCAD's default.
    VIEW_PROVIDER: str | None = None

    def __init__(self, obj):
        self.Type = self.TYPE
        obj.Proxy = self
        self._setup(obj)
        obj.SketchwbVersion = VERSION

    def _setup(self, obj) -> None:
        add_property(obj, "App::PropertyString", "SketchwbVersion", "Base",
                     "sketchwb version that last built this object", read_only=True)
        self.setup_properties(obj)

    def setup_properties(self, obj) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def onDocumentRestored(self, obj) -> None:
        """Add properties that newer versions introduced; the stored
        ``SketchwbVersion`` tells which migration applies (none so far)."""
        self._setup(obj)

    def stamp(self, obj) -> None:
        if obj.SketchwbVersion != VERSION:
            obj.SketchwbVersion = VERSION

    def store(self, obj, shape, **results: Any) -> None:
        """End of :meth:`execute`: the shape, the result properties, the version stamp."""
        obj.Shape = shape
        for name, value in results.items():
            setattr(obj, name, value)
        self.stamp(obj)

    # persistence: FreeCAD 0.20 calls __getstate__/__setstate__, 1.x dumps/loads
    def __getstate__(self) -> dict:
        return {"Type": self.TYPE}

    def __setstate__(self, state) -> None:
        self.Type = (state or {}).get("Type", self.TYPE) if isinstance(state, dict) else self.TYPE

    def dumps(self) -> dict:
        return self.__getstate__()

    def loads(self, state) -> None:
        self.__setstate__(state)


def links_text(links: Sequence[tuple[Any, Sequence[str]]]) -> str:
    """``Sketch:Edge1,Edge2; Wire`` for messages."""
    parts = []
    for obj, subs in links:
        subs = [s for s in subs if s]
        parts.append(f"{obj.Label}:{','.join(subs)}" if subs else obj.Label)
    return "; ".join(parts) if parts else "(nothing)"
