"""Recording pen strokes in the 3D view: every pointer event, projected onto a plane.

:class:`WorkPlane` - the drawing plane (origin, orthonormal ``u, v, n``) and
its placement; :func:`choose_plane` picks it: the plane of a selected sketch
(strokes go into that sketch) or planar face, else Draft's working plane when
Draft has one, else the XY plane, or, when the view looks at XY edge-on
(:data:`EDGE_ON`), the view's own plane through the origin.

:class:`StrokeRecorder` takes the pointer events from a Qt event filter on the
3D view's viewport widget (:class:`_PointerFilter`), so a stroke gets every
sample the window system delivers, however slowly the view redraws (the pen
input of the thesis, section 5, is a dense time-stamped polyline, section 4.5):

* ``QMouseEvent`` press / move / release of the left button, and
  ``QTabletEvent`` press / move / release of a pen (with its pressure; the
  mouse events Qt makes up from a pen are then ignored).  Each event's own
  timestamp (the window system's, in ms) gives the sample time, so samples
  that wait in the queue while the view redraws keep the times they were
  drawn at; events without one (made up by a script) take the clock.
* While the recorder is installed, Qt's merging of queued motion events
  (``Qt.AA_CompressHighFrequencyEvents``, on by default under X11) is turned
  off, and restored when it is removed: merged events are lost samples.
* Each sample is the cursor's ray meeting the plane (:meth:`StrokeRecorder.project`:
  ``view.getPoint`` and the camera).  Release hands the stroke to
  ``on_stroke(points_xy, times, pressure)`` (``pressure`` None for a mouse).
* The live stroke (a Coin line) is redrawn from what has been recorded by a
  timer every :data:`LIVE_MS` ms while a stroke is drawn, never per event.

Without the viewport widget (another view API) the recorder falls back to
``SoMouseButtonEvent`` / ``SoLocation2Event`` callbacks on the view
(``addEventCallbackPivy``), which only see one motion per redraw.  Keys always
come from a ``SoKeyboardEvent`` callback and go to ``on_key(name)``.  Events
the recorder uses are marked handled, so that the navigation style neither
rotates nor selects.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["WorkPlane", "choose_plane", "StrokeRecorder", "EDGE_ON", "LIVE_COLOR", "LIVE_MS", "KEYS"]

#: Below this |cos| between the view direction and Z, the XY plane is edge-on.
EDGE_ON = 0.2
LIVE_COLOR = (0.1, 0.55, 0.15)
#: The live stroke is redrawn this often (ms) while a stroke is drawn.
LIVE_MS = 30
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
    """Draw strokes with the left mouse button or a pen on ``plane`` in ``view`` (module doc).

    Attributes for scripts and tests: :attr:`drawing`, :attr:`source` (``"mouse"`` or
    ``"tablet"``), :attr:`sample_count` (samples of the stroke being drawn, else of the last one),
    :attr:`event_count` (pointer events that stroke received, repeats of a pixel included),
    :attr:`live_updates` (live-line redraws of that stroke), :attr:`filtered` (the Qt event filter
    is installed), :attr:`clock_times` (the last stroke's times came from the clock).
    """

    def __init__(self, view, plane: WorkPlane, on_stroke: Callable, on_key: Callable | None = None,
                 live_ms: int = LIVE_MS):
        from pivy import coin
        from PySide import QtCore

        from .preview import CurvePreview

        self.view = view
        self.plane = plane
        self.on_stroke = on_stroke
        self.on_key = on_key
        self.drawing = False
        self.source: str | None = None
        self.points: list = []
        self.times: list = []
        self.pressure: list = []
        self.pixels: list = []
        self.event_count = 0
        self.live_updates = 0
        self.clock_times = True
        self._t0 = 0.0
        self._ts0: int | None = None
        self._shown = 0
        self.live = CurvePreview(view, color=LIVE_COLOR, width=2.0)
        self.live.root.setName("SketchwbLiveStroke")
        self._live_timer = QtCore.QTimer()
        self._live_timer.setInterval(int(live_ms))
        self._live_timer.timeout.connect(self._draw_live)
        self._filter = _PointerFilter(self)
        self.filtered = self._filter.install(view)
        handlers = [(coin.SoKeyboardEvent, self._key)]
        if not self.filtered:
            handlers += [(coin.SoMouseButtonEvent, self._button), (coin.SoLocation2Event, self._move)]
        self._callbacks = [(cls.getClassTypeId(), view.addEventCallbackPivy(cls.getClassTypeId(), fn))
                           for cls, fn in handlers]
        self._compression = _MotionCompression()
        if self.filtered:
            self._compression.disable()

    @property
    def sample_count(self) -> int:
        return len(self.points)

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
    def press(self, pos, stamp: int | None = None, pressure: float | None = None, source: str = "mouse") -> None:
        """Start a stroke at the pixel ``pos`` (Coin coordinates); ``stamp``: the event's
        timestamp in ms (None or 0: none, the clock gives the times)."""
        self.drawing = True
        self.source = source
        self.points, self.times, self.pressure, self.pixels = [], [], [], []
        self.event_count = 0
        self.live_updates = 0
        self._shown = 0
        self._t0 = time.perf_counter()
        self.clock_times = not stamp
        self._ts0 = None if self.clock_times else int(stamp)
        self._add(pos, stamp, pressure)
        self._live_timer.start()

    def motion(self, pos, stamp: int | None = None, pressure: float | None = None) -> None:
        if self.drawing:
            self._add(pos, stamp, pressure)

    def release(self, pos, stamp: int | None = None, pressure: float | None = None) -> None:
        if not self.drawing:
            return
        self._add(pos, stamp, pressure)
        self.drawing = False
        self._live_timer.stop()
        pts, ts = np.array(self.points), np.array(self.times)
        pr = np.array(self.pressure) if self.pressure and all(p is not None for p in self.pressure) else None
        self.live.clear()
        self.on_stroke(pts, ts, pr)

    def _time(self, stamp) -> float:
        """Sample time in ms from the stroke's start, never decreasing."""
        if self.clock_times or not stamp:
            t = (time.perf_counter() - self._t0) * 1e3
        else:
            d = int(stamp) - self._ts0
            if d < -(2**31):  # X11 times wrap at 2**32 ms
                d += 2**32
            t = float(max(d, 0))
        return max(t, self.times[-1]) if self.times else t

    def _add(self, pos, stamp=None, pressure=None) -> None:
        self.event_count += 1
        px = (int(pos[0]), int(pos[1]))
        if self.pixels and px == self.pixels[-1]:
            return
        q = self.project(px)
        if q is None:
            return
        self.pixels.append(px)
        self.points.append(q)
        self.times.append(self._time(stamp))
        self.pressure.append(None if pressure is None else float(pressure))

    def _draw_live(self) -> None:
        """Timer: show the samples recorded so far (when there are new ones)."""
        n = len(self.points)
        if not self.drawing or n < 2 or n == self._shown:
            return
        self._shown = n
        self.live_updates += 1
        self.live.set_points(self.plane.to_3d(np.array(self.points)))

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
        """Unregister the callbacks and the filter, take the live line out (safe twice)."""
        self._live_timer.stop()
        self.drawing = False
        for kind, cb in self._callbacks:
            try:
                self.view.removeEventCallbackPivy(kind, cb)
            except Exception:  # noqa: BLE001 - the view may be closed already
                pass
        self._callbacks = []
        self._filter.uninstall()
        self._compression.restore()
        self.live.remove()


class _MotionCompression:
    """Qt merges queued motion events into the newest one (``AA_CompressHighFrequencyEvents``,
    read by the X11 platform plugin at each event): off while strokes are recorded."""

    def __init__(self):
        self._saved: bool | None = None

    @staticmethod
    def _attribute():
        from PySide import QtCore

        return getattr(QtCore.Qt, "AA_CompressHighFrequencyEvents", None)

    def disable(self) -> None:
        from PySide import QtCore

        attr = self._attribute()
        if attr is None or self._saved is not None:
            return
        self._saved = bool(QtCore.QCoreApplication.testAttribute(attr))
        QtCore.QCoreApplication.setAttribute(attr, False)

    def restore(self) -> None:
        from PySide import QtCore

        attr = self._attribute()
        if attr is not None and self._saved is not None:
            QtCore.QCoreApplication.setAttribute(attr, self._saved)
        self._saved = None


def _event_pos(event):
    """The event's position in its widget (Qt 5 and Qt 6 names)."""
    for name in ("position", "posF", "localPos"):
        fn = getattr(event, name, None)
        if fn is not None:
            try:
                return fn()
            except TypeError:  # a property or another signature: try the next name
                continue
    return event.pos()


class _PointerFilter:
    """Qt event filter on the view's viewport widget: every left-button mouse event
    and every pen event of a stroke goes to the recorder (module doc), and is
    not passed on, so that a stroke drawn over an object neither selects it
    (the selection node would handle the press before any Coin callback) nor
    navigates.  While a pen stroke is drawn, mouse events (Qt makes them up
    from pen events nobody accepted) are swallowed."""

    def __init__(self, recorder: StrokeRecorder):
        self.recorder = recorder
        self.widget = None
        self.obj = None

    def install(self, view) -> bool:
        """Install on ``view``'s viewport; False when the view has none (another API)."""
        from PySide import QtCore

        try:
            widget = view.graphicsView().viewport()
        except Exception:  # noqa: BLE001 - older/newer API: the Coin callbacks record
            return False
        if widget is None:
            return False
        rec = self.recorder

        def coin_pos(event):
            p = _event_pos(event)
            r = widget.devicePixelRatioF() if hasattr(widget, "devicePixelRatioF") else 1.0
            return (int(round(p.x() * r)), int(round((widget.height() - 1 - p.y()) * r)))

        def stamp(event):
            try:
                return int(event.timestamp())
            except Exception:  # noqa: BLE001 - no timestamp: the clock
                return None

        E = QtCore.QEvent
        L = QtCore.Qt.LeftButton
        tablet = (E.TabletPress, E.TabletMove, E.TabletRelease)
        mouse = (E.MouseButtonPress, E.MouseMove, E.MouseButtonRelease, E.MouseButtonDblClick)

        class Filter(QtCore.QObject):
            def eventFilter(self, obj, event):  # noqa: N802 - Qt API
                kind = event.type()
                if kind in tablet:
                    return self._tablet(kind, event)
                if kind not in mouse:
                    return False
                if rec.drawing and rec.source == "tablet":
                    return True  # made up from the pen's events: the pen stroke has them already
                if kind == E.MouseButtonPress and event.button() == L and not rec.drawing:
                    rec.press(coin_pos(event), stamp(event))
                    return True
                if kind == E.MouseMove and rec.drawing:
                    rec.motion(coin_pos(event), stamp(event))
                    return True
                if kind == E.MouseButtonRelease and event.button() == L and rec.drawing:
                    rec.release(coin_pos(event), stamp(event))
                    return True
                if kind == E.MouseButtonDblClick and event.button() == L:
                    return True  # the second press of a quick pair of strokes: no selection
                return False

            def _tablet(self, kind, event):
                pressure = float(event.pressure())
                if kind == E.TabletPress and event.button() == L and not rec.drawing:
                    rec.press(coin_pos(event), stamp(event), pressure, source="tablet")
                elif kind == E.TabletMove and rec.drawing and rec.source == "tablet":
                    rec.motion(coin_pos(event), stamp(event), pressure)
                elif kind == E.TabletRelease and rec.drawing and rec.source == "tablet":
                    rec.release(coin_pos(event), stamp(event), pressure)
                else:
                    return False  # hovering pen, other buttons: Qt makes mouse events of it
                event.accept()
                return True

        self.obj = Filter()
        self.widget = widget
        widget.installEventFilter(self.obj)
        return True

    def uninstall(self) -> None:
        if self.widget is not None and self.obj is not None:
            try:
                self.widget.removeEventFilter(self.obj)
            except RuntimeError:
                pass
        self.widget = self.obj = None
