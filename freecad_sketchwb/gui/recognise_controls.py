"""The lines-and-arcs part of the Sketch stroke panel: tolerances, the inferred constraints, a worker.

With the output "Sketch: lines, arcs, constraints" every stroke of the panel's
session is read again from its raw samples by
:func:`sketchwb_core.stroke_sketch.sketch_stroke` (lines, arcs, circles and free
curves between the feature points, the constraints a designer would draw, the
geometry adjusted to them) in a worker thread, newest settings first.  The panel
shows the primitives in the 3D view and lists every inferred constraint with a
check box before OK: unchecked ones are left out of the sketch (an unchecked
tangent join stays a coincident one, so the profile stays closed).  The
tolerances of the inference are spin boxes: angles in degrees, radii in percent.
"""

from __future__ import annotations

from typing import Any

from PySide import QtCore, QtGui

from .panel_base import debounce, spin_row

__all__ = ["RecogniseControls", "constraint_text"]

#: Milliseconds a tolerance must rest before the strokes are read again.
SETTLE_MS = 150


def _name(prims, i: int) -> str:
    return f"{prims[i].type} {i + 1}"


def constraint_text(c: Any, prims) -> str:
    """A short row for one constraint: ``"horizontal: line 2"``, ``"tangent: line 1 end, arc 2 start"``."""
    parts = []
    for i, v in c.refs:
        parts.append(_name(prims, i) + (f" {v}" if v and c.type in ("coincident", "tangent") else ""))
    return f"{c.type}: " + ", ".join(parts)


class _Chosen:
    """One stroke as it goes into the sketch: its primitives and the checked constraints."""

    def __init__(self, primitives, constraints):
        self.primitives = primitives
        self.constraints = constraints


class RecogniseControls:
    """Tolerance spin boxes, the constraint list and the recognition worker of a Sketch stroke panel."""

    def __init__(self, panel, layout) -> None:
        from sketchwb_core import sketch_constraints as sc

        self.panel = panel
        self.box = QtGui.QGroupBox("Lines, arcs and constraints")
        self.box.setObjectName("sketchwbRecognise")
        lay = QtGui.QVBoxLayout(self.box)
        self.spins: dict[str, QtGui.QDoubleSpinBox] = {}
        for key, label, value, top, tip in (
                ("hv_deg", "Horizontal / vertical (\u00b0):", sc.HV_DEG, 30.0,
                 "A line this close to an axis of the sketch gets a horizontal or vertical constraint"),
                ("tangent_deg", "Tangent join (\u00b0):", sc.TANGENT_DEG, 45.0,
                 "Two pieces meeting with a turn below this are joined tangentially"),
                ("pair_deg", "Parallel / perpend. (\u00b0):", sc.PERPENDICULAR_DEG, 30.0,
                 "Two lines this close to parallel or to a right angle get that constraint"),
                ("radius_pct", "Equal radius (%):", 100 * sc.RADIUS_REL, 50.0,
                 "Arcs whose radii (centres) differ by less than this fraction of the larger radius")):
            s = QtGui.QDoubleSpinBox()
            s.setObjectName(f"sketchwbRecognise_{key}")
            s.setRange(0.0, top)
            s.setDecimals(1)
            s.setSingleStep(1.0)
            s.setValue(float(value))
            s.setToolTip(tip)
            lay.addLayout(spin_row(label, s))
            self.spins[key] = s
        self.list = QtGui.QListWidget()
        self.list.setObjectName("sketchwbConstraintList")
        self.list.setMinimumHeight(100)
        self.list.setToolTip("The inferred constraints: uncheck one to leave it out of the sketch")
        lay.addWidget(self.list)
        self.status = QtGui.QLabel("")
        self.status.setObjectName("sketchwbRecogniseStatus")
        self.status.setWordWrap(True)
        lay.addWidget(self.status)
        layout.addWidget(self.box)
        self.box.setVisible(False)
        self.job = panel.worker("recognise")
        self.settle = debounce(panel.form, SETTLE_MS, self.request)
        panel._timers.append(self.settle)
        for s in self.spins.values():
            s.valueChanged.connect(lambda _v: self.settle.start())
        self.active = False
        #: Per stroke: a StrokeSketch, or the message of why it could not be sketched.
        self.results: list = []
        self._rows: list[tuple[int, int]] = []
        self._serial = 0
        self._asked: tuple = ()
        self.last_ms = float("nan")

    # ------------------------------------------------------------ state
    @property
    def busy(self) -> bool:
        return self.active and (self.job.busy or self.settle.isActive())

    def options(self) -> dict:
        v = {k: s.value() for k, s in self.spins.items()}
        return {"hv_deg": v["hv_deg"], "tangent_deg": v["tangent_deg"], "parallel_deg": v["pair_deg"],
                "perpendicular_deg": v["pair_deg"], "radius_rel": v["radius_pct"] / 100.0,
                "center_rel": v["radius_pct"] / 100.0}

    def set_active(self, on: bool) -> None:
        self.active = bool(on)
        self.box.setVisible(self.active)
        if self.active:
            self.request()
        else:
            self.job.cancel()

    def stale(self) -> bool:
        """Whether the session's strokes or the settings differ from those of the shown results."""
        return self._asked != self._signature()

    def _signature(self) -> tuple:
        models = self.panel.session.models
        return tuple(id(m) for m in models) + tuple(sorted(self.options().items()))

    # ------------------------------------------------------------ worker
    def request(self) -> None:
        """Read every stroke again in the worker (a newer request supersedes a running one)."""
        if not self.active or self.panel.closed:
            return
        if self.panel.busy_strokes:  # the stroke worker owns the session: come back when it is done
            return
        from sketchwb_core.bspline import CurveError
        from sketchwb_core.stroke_sketch import sketch_stroke

        strokes = [(m.raw.copy(), None if m.times is None else m.times.copy()) for m in self.panel.session.models]
        opts = self.options()
        self._asked = self._signature()
        self._serial += 1
        if not strokes:
            self._done(self._serial, [], None, 0.0)
            return
        self.status.setText(f"reading {len(strokes)} strokes as lines and arcs...")

        def work(_report, strokes=strokes, opts=opts):
            out = []
            for X, t in strokes:
                try:
                    out.append(sketch_stroke(X, t, **opts))
                except CurveError as err:
                    out.append(str(err))
            return out

        self.job.submit(self._serial, work, self._done)

    def _done(self, key, value, err, ms) -> None:
        if self.panel.closed or key != self._serial:
            return
        self.last_ms = ms
        if err is not None:
            self.results = [f"{type(err).__name__}: {err}"] * len(self.panel.session.models)
        else:
            self.results = list(value)
        self._fill()
        self.panel.update_view()
        if self.panel.ok_pending:
            QtCore.QTimer.singleShot(0, self.panel._commit_pending)

    # ------------------------------------------------------------ display
    def _fill(self) -> None:
        self.list.clear()
        self._rows = []
        texts = []
        for k, r in enumerate(self.results):
            if isinstance(r, str):
                item = QtGui.QListWidgetItem(f"Stroke {k + 1}: not sketched")
                item.setToolTip(r)
                self.list.addItem(item)
                self._rows.append((k, -1))
                texts.append(f"stroke {k + 1}: {r}")
                continue
            counts = ", ".join(f"{n} {t}{'s' * (n > 1)}" for t, n in sorted(r.counts().items()))
            head = QtGui.QListWidgetItem(f"Stroke {k + 1}: {counts}" + (", closed" if r.closed else ""))
            head.setFlags(QtCore.Qt.ItemIsEnabled)
            head.setToolTip(f"tolerance {r.tolerance:.3g}, noise {r.noise:.3g}"
                            + ("" if r.within_tolerance else "; NOT within the tolerance everywhere")
                            + (f"; left out: {', '.join(constraint_text(c, r.primitives) for c in r.dropped)}"
                               if r.dropped else ""))
            self.list.addItem(head)
            self._rows.append((k, -1))
            for j, c in enumerate(r.constraints):
                item = QtGui.QListWidgetItem("  " + constraint_text(c, r.primitives))
                item.setFlags(QtCore.Qt.ItemIsEnabled | QtCore.Qt.ItemIsUserCheckable | QtCore.Qt.ItemIsSelectable)
                item.setCheckState(QtCore.Qt.Checked)
                self.list.addItem(item)
                self._rows.append((k, j))
        n = sum(len(r.constraints) for r in self.results if not isinstance(r, str))
        self.status.setText(f"{n} constraints inferred ({self.last_ms:.0f} ms)" + ("; " + "; ".join(texts) if texts else ""))

    def polylines(self) -> list:
        """The primitives' sample points (plane coordinates), for the 3D view."""
        out = []
        for r in self.results:
            if not isinstance(r, str):
                out.extend(p.sample() for p in r.primitives)
        return out

    def set_checked(self, stroke: int, index: int, on: bool) -> None:
        """Check or uncheck constraint ``index`` of ``stroke`` (what a click on its box does)."""
        row = self._rows.index((stroke, index))
        self.list.item(row).setCheckState(QtCore.Qt.Checked if on else QtCore.Qt.Unchecked)

    def chosen(self) -> list:
        """The strokes as they go into the sketch (raises ValueError naming a stroke that was not sketched)."""
        from sketchwb_core.sketch_constraints import Constraint

        out = []
        for k, r in enumerate(self.results):
            if isinstance(r, str):
                raise ValueError(f"stroke {k + 1} could not be sketched as lines and arcs ({r}); delete it "
                                 "or choose another output")
            cons = []
            for j, c in enumerate(r.constraints):
                on = self.list.item(self._rows.index((k, j))).checkState() == QtCore.Qt.Checked
                if on:
                    cons.append(c)
                elif c.type == "tangent":  # the join stays: the profile must stay connected
                    cons.append(Constraint("coincident", c.refs))
            out.append(_Chosen(r.primitives, cons))
        return out
