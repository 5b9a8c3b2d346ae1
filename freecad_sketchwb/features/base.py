"""What every sketchwb document object shares: properties, version stamp, proxy base.

The version comes from one place, :data:`freecad_sketchwb.__version__`; each
object stores the version that last built it in ``SketchwbVersion`` (read
only), which :meth:`FeatureProxy.onDocumentRestored` can use to migrate old
objects.  Results are computed only in ``execute``; a failure raises
:class:`~sketchwb_core.bspline.CurveError` there, which FreeCAD shows on the object.

Every subclass's ``execute`` runs inside :func:`guarded_execute`: when an
input property edited since the last good result makes the computation fail
(a level above the finest one, a negative tolerance), the report view gets one
line ``sketchwb <Label>: <message>``, the edited properties return to the
values of that result and the shape stays as it was.  A failure with no result
to keep (a new object) or after a changed source fails the recompute as
before, marking the object.
"""

from __future__ import annotations

import functools
from typing import Any, Sequence

import FreeCAD

from freecad_sketchwb import __version__

__all__ = ["VERSION", "FeatureProxy", "add_property", "add_enum_property", "set_read_only", "new_feature",
           "view_provider_class", "normalise_links", "link_value", "links_text", "display_points",
           "guarded_execute", "one_line", "report_error", "set_hidden"]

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


def set_hidden(obj, name: str, hidden: bool) -> None:
    """Hide ``name`` in the property editor (editor mode 2) or show it again (0)."""
    if name in obj.PropertiesList:
        obj.setEditorMode(name, 2 if hidden else 0)


def one_line(err: BaseException) -> str:
    """The message of ``err`` on one line (a :class:`CurveError`'s text; else ``Type: text``)."""
    from sketchwb_core.bspline import CurveError

    text = str(err) if isinstance(err, CurveError) else f"{type(err).__name__}: {err}"
    return " ".join(text.split())


def report_error(obj, message: str) -> None:
    """``sketchwb <Label>: <message>`` as one line in the report view."""
    FreeCAD.Console.PrintError(f"sketchwb {obj.Label}: {' '.join(str(message).split())}\n")


def _is_link(obj, name: str) -> bool:
    return obj.getTypeIdOfProperty(name).startswith("App::PropertyLink")


def _inputs(obj) -> list[str]:
    return [n for n in obj.PropertiesList if obj.getGroupOfProperty(n) == INPUT_GROUP]


def _value_text(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    return str(getattr(value, "UserString", value))


def guarded_execute(run):
    """``run`` (a proxy's ``execute``) with the guard of the module doc."""
    if getattr(run, "sketchwb_guarded", False):
        return run

    @functools.wraps(run)
    def execute(self, obj) -> None:
        edited = sorted(self.edited_inputs())
        try:
            run(self, obj)
        except Exception as err:
            kept = self.kept_inputs()
            if not kept or not edited or any(n not in kept for n in edited):
                raise
            for n in edited:
                setattr(obj, n, kept[n])
            self.keep_inputs(obj)
            back = ", ".join(f"{n} = {_value_text(kept[n])}" for n in edited)
            report_error(obj, f"{one_line(err)}; kept {back}")
            return
        self.keep_inputs(obj)

    execute.sketchwb_guarded = True
    return execute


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

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        if "execute" in cls.__dict__:
            cls.execute = guarded_execute(cls.__dict__["execute"])

    # the guard's memory: transient (not saved), rebuilt from the document on restore
    def edited_inputs(self) -> set:
        """Input properties changed since the last good result."""
        if not hasattr(self, "_edited"):
            self._edited = set()
        return self._edited

    def kept_inputs(self) -> dict:
        """``{name: value}`` of the input properties (links excepted) of the last good result."""
        return getattr(self, "_kept", None) or {}

    def keep_inputs(self, obj) -> None:
        """Remember the current inputs as those of a good result."""
        kept = {}
        for n in _inputs(obj):
            if not _is_link(obj, n):
                v = getattr(obj, n)
                kept[n] = list(v) if isinstance(v, (list, tuple)) else v
        self._kept = kept
        self.edited_inputs().clear()

    def onChanged(self, obj, prop: str) -> None:
        if getattr(obj.Document, "Restoring", False) or prop not in obj.PropertiesList:
            return
        if obj.getGroupOfProperty(prop) == INPUT_GROUP:
            self.edited_inputs().add(prop)
        self.property_changed(obj, prop)

    def property_changed(self, obj, prop: str) -> None:
        """Called for every property change outside document restore (subclasses: editor modes)."""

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
        ``SketchwbVersion`` tells which migration applies (none so far).
        A stored shape is the result of the stored inputs: the guard keeps them."""
        self._setup(obj)
        self.restored(obj)
        shape = getattr(obj, "Shape", None)
        if shape is not None and not shape.isNull():
            self.keep_inputs(obj)
        else:
            self.edited_inputs().clear()

    def restored(self, obj) -> None:
        """After :meth:`onDocumentRestored` added new properties: migrations (subclasses)."""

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
