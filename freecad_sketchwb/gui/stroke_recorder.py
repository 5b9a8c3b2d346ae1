"""Recording pen strokes in the 3D view: Coin event callbacks, projection onto a plane.

:class:`WorkPlane` - the drawing plane (origin, orthonormal ``u, v, n``) and
its placement; :func:`choose_plane` picks it: the plane of a selected sketch
(strokes go into that sketch) or planar face, else Draft's working plane when
Draft has one, else the XY plane, or, when the view looks at XY edge-on
(:data:`EDGE_ON`), the view's own plane through the origin.

:class:`StrokeRecorder` registers ``SoMouseButtonEvent``, ``SoLocation2Event``
and ``SoKeyboardEvent`` callbacks on the view (``addEventCallbackPivy``).
(The left-button mouse events are taken first by a Qt event filter on the
view's GL widget where it is reachable, see :class:`_TabletFilter`.)
Left button down starts a stroke, each motion adds the cursor's ray meeting
the plane (time in ms from the stroke's start; pressure from the last Qt
tablet event, if a tablet sends any), release hands the stroke to
``on_stroke(points_xy, times, pressure)``.  Events it uses are marked handled
so that the navigation style does not also rotate or select.  The stroke is
drawn live as a Coin line.  Keys go to ``on_key(name)``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["WorkPlane", "choose_plane", "StrokeRecorder", "EDGE_ON", "LIVE_COLOR", "KEYS"]

#: Below this |cos| between the view direction and Z, the XY plane is edge-on.
EDGE_ON = 0.2
LIVE_COLOR = (0.1, 0.55, 0.15)
#: Coin key names -> actions (PageUp / PageDown zoom in FreeCAD's navigation styles before
#: the scene graph sees them: they work in the panel only).
KEYS = {
    "MINUS": "coarser", "PAD_SUBTRACT": "coarser",
    "EQUAL": "finer", "PAD_ADD": "finer",
    "Z": "undo", "Y": "redo", "ESCAPE": "finish", "RETURN": "finish", "ENTER": "finish",
}


@dataclass
class WorkPlane:
    """Origin ``o`` and orthonormal axes ``u, v`` (in the plane) and ``n = u x v``."""

    o: np.ndarray
    u: np.ndarray
    v: np.ndarray
    n: np.ndarray
    description: str = ""
    sketch: object = None
    #: ``(obj, "FaceN")`` when the plane is a selected face: a new sketch is attached to it.
    support: object = None

    @classmethod
    def from_axes(cls, origin, normal, xdir, description="", sketch=None) -> "WorkPlane":
        n = np.array(normal, dtype=float)
        n /= np.linalg.norm(n)
        u = np.array(xdir, dtype=float)
        u = u - np.dot(u, n) * n
        if np.linalg.norm(u) < 1e-9:  # x direction along the normal: any other
            u = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
        u /= np.linalg.norm(u)
        return cls(np.array(origin, dtype=float), u, np.cross(n, u), n, description, sketch)

    @classmethod
    def from_placement(cls, pl, description="", sketch=None) -> "WorkPlane":
        import FreeCAD as App

        r = pl.Rotation
        return cls.from_axes(list(pl.Base), list(r.multVec(App.Vector(0, 0, 1))),
                             list(r.multVec(App.Vector(1, 0, 0))), description, sketch)

    def placement(self):
        from freecad_sketchwb.fcbridge.sketcher import plane_placement

        return plane_placement(self.o, self.n, self.u)

    def to_plane(self, P) -> np.ndarray:
        d = np.atleast_2d(np.asarray(P, dtype=float)) - self.o
        return np.c_[d @ self.u, d @ self.v]

    def to_3d(self, xy) -> np.ndarray:
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        return self.o + xy[:, :1] * self.u + xy[:, 1:2] * self.v

    def intersect(self, p, d) -> np.ndarray | None:
        """The ray ``p + t d`` meeting the plane (None if parallel)."""
        den = float(np.dot(self.n, d))
        if abs(den) < 1e-12:
            return None
        t = float(np.dot(self.n, self.o - p)) / den
        return p + t * np.asarray(d, dtype=float)


def _draft_plane():
    import FreeCAD as App

    try:  # FreeCAD 1.x
        import WorkingPlane

        get = getattr(WorkingPlane, "get_working_plane", None)
        if get is not None:
            wp = get(update=False)
            return list(wp.position), list(wp.axis), list(wp.u)
    except Exception:  # noqa: BLE001 - Draft not usable: no working plane
        pass
    wp = getattr(App, "DraftWorkingPlane", None)  # FreeCAD 0.19-0.21 once Draft is loaded
    if wp is not None:
        return list(wp.position), list(wp.axis), list(wp.u)
    return None


def _face_plane(face):
    """(origin, normal, x direction) of a planar face, or None."""
    if face.findPlane() is None:
        return None
    a, b, c, d = face.ParameterRange
    p = face.valueAt((a + b) / 2, (c + d) / 2)
    n = face.normalAt((a + b) / 2, (c + d) / 2)  # follows the face's orientation
    e = face.OuterWire.Edges[0]
    xdir = e.valueAt(e.LastParameter) - e.valueAt(e.FirstParameter)
    return list(p), list(n), list(xdir)


def choose_plane(selection, view) -> WorkPlane:
    """The drawing plane for the current selection (see the module doc).

    ``selection``: ``Gui.Selection.getSelectionEx()``.  Raises CurveError for a
    selection that is neither empty, a sketch, nor a planar face.
    """
    from sketchwb_core.bspline import CurveError

    sel = list(selection)
    if sel:
        s = sel[0]
        obj = s.Object
        if obj.isDerivedFrom("Sketcher::SketchObject"):
            return WorkPlane.from_placement(obj.getGlobalPlacement(), f"sketch {obj.Label}", sketch=obj)
        faces = [sub for sub in s.SubElementNames if sub.startswith("Face")]
        if faces:
            from freecad_sketchwb.fcbridge.sketcher import global_face

            face = global_face(obj, faces[0])
            fp = _face_plane(face)
            if fp is None:
                raise CurveError(f"{obj.Label}.{faces[0]} is not planar; select a sketch, a planar face, or nothing")
            wp = WorkPlane.from_axes(*fp, description=f"face {obj.Label}.{faces[0]}")
            wp.support = (obj, faces[0])
            return wp
        raise CurveError(f"cannot draw on {obj.Label}{'.' + s.SubElementNames[0] if s.SubElementNames else ''}; "
                         "select a sketch, a planar face, or nothing (working plane)")
    wp = _draft_plane()
    if wp is not None:
        return WorkPlane.from_axes(*wp, description="Draft working plane")
    d = np.array(list(view.getViewDirection()), dtype=float)
    if abs(d[2]) / max(np.linalg.norm(d), 1e-300) >= EDGE_ON:
        return WorkPlane.from_axes((0, 0, 0), (0, 0, 1), (1, 0, 0), "XY plane")
    cam = view.getCameraNode()
    rot = cam.orientation.getValue()
    right = rot.multVec(__import__("pivy").coin.SbVec3f(1, 0, 0))
    return WorkPlane.from_axes((0, 0, 0), -d, list(right.getValue()), "view plane through the origin")


class StrokeRecorder:
    """Draw strokes with the left mouse button on ``plane`` in ``view`` (module doc)."""

    def __init__(self, view, plane: WorkPlane, on_stroke: Callable, on_key: Callable | None = None):
        from pivy import coin

        from .preview import CurvePreview

        self.view = view
        self.plane = plane
        self.on_stroke = on_stroke
        self.on_key = on_key
        self.drawing = False
        self.points: list = []
        self.times: list = []
        self.pressure: list = []
        self.last_pressure = None
        self.t0 = 0.0
        self.live = CurvePreview(view, color=LIVE_COLOR, width=2.0)
        self.live.root.setName("SketchwbLiveStroke")
        self._callbacks = [
            (coin.SoMouseButtonEvent.getClassTypeId(), view.addEventCallbackPivy(coin.SoMouseButtonEvent.getClassTypeId(), self._button)),
            (coin.SoLocation2Event.getClassTypeId(), view.addEventCallbackPivy(coin.SoLocation2Event.getClassTypeId(), self._move)),
            (coin.SoKeyboardEvent.getClassTypeId(), view.addEventCallbackPivy(coin.SoKeyboardEvent.getClassTypeId(), self._key)),
        ]
        self._tablet = _TabletFilter(self)
        self._tablet.install(view)

    # --------------------------------------------------------- geometry
    def project(self, pos) -> np.ndarray | None:
        """The plane point under the pixel ``pos`` (Coin coordinates, y up)."""
        from pivy import coin

        x, y = int(pos[0]), int(pos[1])
        p = np.array(list(self.view.getPoint(x, y)), dtype=float)
        cam = self.view.getCameraNode()
        if isinstance(cam, coin.SoPerspectiveCamera):
            eye = np.array(cam.position.getValue().getValue(), dtype=float)
            d = p - eye
        else:
            d = np.array(list(self.view.getViewDirection()), dtype=float)
        q = self.plane.intersect(p, d)
        return None if q is None else self.plane.to_plane(q)[0]

    def pixel_size(self) -> float:
        """Plane distance between the points under two neighbouring pixels in the view's middle."""
        try:
            w, h = self.view.getSize()
        except Exception:  # noqa: BLE001 - no size: the middle of a small view
            w, h = 200, 200
        a = self.project((w // 2, h // 2))
        b = self.project((w // 2 + 10, h // 2))
        if a is None or b is None:
            return 0.0
        return float(np.linalg.norm(b - a)) / 10.0

    # ------------------------------------------------------------ events
    def press(self, pos) -> None:
        self.drawing = True
        self.points, self.times, self.pressure = [], [], []
        self.t0 = time.perf_counter()
        self._add(pos)

    def motion(self, pos) -> None:
        if self.drawing:
            self._add(pos)

    def release(self, pos) -> None:
        if not self.drawing:
            return
        self._add(pos)
        self.drawing = False
        pts, ts = np.array(self.points), np.array(self.times)
        pr = np.array(self.pressure) if all(p is not None for p in self.pressure) and self.pressure else None
        self.live.clear()
        self.on_stroke(pts, ts, pr)

    def _button(self, cb) -> None:
        from pivy import coin

        ev = cb.getEvent()
        if ev.getButton() != coin.SoMouseButtonEvent.BUTTON1:
            return
        if ev.getState() == coin.SoButtonEvent.DOWN:
            self.press(ev.getPosition().getValue())
            cb.setHandled()
        elif ev.getState() == coin.SoButtonEvent.UP and self.drawing:
            cb.setHandled()
            self.release(ev.getPosition().getValue())

    def _move(self, cb) -> None:
        if not self.drawing:
            return
        self.motion(cb.getEvent().getPosition().getValue())
        cb.setHandled()

    def _add(self, pos) -> None:
        q = self.project(pos)
        if q is None:
            return
        if self.points and np.array_equal(q, self.points[-1]):
            return
        self.points.append(q)
        self.times.append((time.perf_counter() - self.t0) * 1e3)
        self.pressure.append(self.last_pressure)
        if len(self.points) >= 2:
            self.live.set_points(self.plane.to_3d(np.array(self.points)))

    def _key(self, cb) -> None:
        from pivy import coin

        ev = cb.getEvent()
        if ev.getState() != coin.SoButtonEvent.DOWN or self.on_key is None:
            return
        for name, action in KEYS.items():
            key = getattr(coin.SoKeyboardEvent, name, None)
            if key is not None and ev.getKey() == key:
                cb.setHandled()
                self.on_key(action)
                return

    def remove(self) -> None:
        """Unregister the callbacks and take the live line out (safe twice)."""
        for kind, cb in self._callbacks:
            try:
                self.view.removeEventCallbackPivy(kind, cb)
            except Exception:  # noqa: BLE001 - the view may be closed already
                pass
        self._callbacks = []
        self._tablet.uninstall()
        self.live.remove()


class _TabletFilter:
    """Qt event filter on the view's GL widget: remembers the pressure of tablet
    events (Coin has none) and takes the left-button mouse events itself, so
    that a stroke drawn over an object neither selects it (the selection node
    would handle the press before any event callback) nor navigates.  Without
    the widget (another FreeCAD API), the Coin callbacks record the strokes."""

    def __init__(self, recorder: StrokeRecorder):
        self.recorder = recorder
        self.widget = None
        self.obj = None

    def install(self, view) -> None:
        from PySide import QtCore

        try:
            widget = view.graphicsView().viewport()
        except Exception:  # noqa: BLE001 - older/newer API: no pressure then
            return
        rec = self.recorder

        def coin_pos(event):
            p = event.localPos() if hasattr(event, "localPos") else event.position()
            r = widget.devicePixelRatioF() if hasattr(widget, "devicePixelRatioF") else 1.0
            return (int(round(p.x() * r)), int(round((widget.height() - 1 - p.y()) * r)))

        E = QtCore.QEvent
        L = QtCore.Qt.LeftButton

        class Filter(QtCore.QObject):
            def eventFilter(self, obj, event):  # noqa: N802 - Qt API
                kind = event.type()
                if kind in (E.TabletMove, E.TabletPress, E.TabletRelease):
                    rec.last_pressure = float(event.pressure())
                    return False
                if kind == E.MouseButtonPress and event.button() == L:
                    rec.press(coin_pos(event))
                    return True
                if kind == E.MouseMove and rec.drawing:
                    rec.motion(coin_pos(event))
                    return True
                if kind == E.MouseButtonRelease and event.button() == L and rec.drawing:
                    rec.release(coin_pos(event))
                    return True
                return False

        self.obj = Filter()
        self.widget = widget
        widget.installEventFilter(self.obj)

    def uninstall(self) -> None:
        if self.widget is not None and self.obj is not None:
            try:
                self.widget.removeEventFilter(self.obj)
            except RuntimeError:
                pass
        self.widget = self.obj = None
