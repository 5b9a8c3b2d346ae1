"""``sketchwb demo``: the main job on an example the project makes itself.

::

    sketchwb demo [-o DIR]

A noisy hand-drawn car profile (straight runs, circular arcs and sharp
corners, with hand tremor and pen-speed changes) is fitted, filtered and
smoothed at several fractional levels with C0 and C1 ends.  Written to the
output folder (made if it is new): a figure (PNG and SVG), every curve as
JSON, a summary JSON, and a STEP file of the curves when the CAD bridge (OCP)
is available.  The folder is checked before the work starts, and every file is
written whole or not at all (:mod:`sketchwb_core.atomic_write`).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from sketchwb_core.atomic_write import atomic_output, write_text
from sketchwb_core.fitting import fit_stroke
from sketchwb_core.multires import Multiresolution
from sketchwb_core.points_io import write_curve
from sketchwb_core.smoothing import tremor_filter
from sketchwb_core.distance_estimate import estimate_hausdorff_distance, estimate_point_distances

from .common import make_output_folder, output_folder, save_figure

__all__ = ["register", "car_profile", "run_demo", "DEMO_LEVELS"]

#: Fractional levels shown by the demo.
DEMO_LEVELS = (3.0, 3.5, 4.25, 5.0)


def _arc(cx: float, cy: float, r: float, a0: float, a1: float, n: int) -> np.ndarray:
    a = np.linspace(a0, a1, n)
    return np.c_[cx + r * np.cos(a), cy + r * np.sin(a)]


def car_profile(n: int = 2400, noise: float = 0.004, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """Pen samples ``(n, 2)`` and times (ms) of a synthetic car side profile.

    Units: the car is about 4.2 long.  Tremor: white noise of ``noise`` plus a
    slow wobble of the same size; the pen slows down at the corners.
    """
    pieces = [
        np.c_[np.full(20, 0.0), np.linspace(0.35, 0.75, 20)],  # rear face (corner at both ends)
        np.c_[np.linspace(0.0, 0.55, 30), np.full(30, 0.75)],  # boot lid
        np.c_[np.linspace(0.55, 1.15, 30), np.linspace(0.75, 1.2, 30)],  # rear window
        _arc(1.85, 0.55, 0.95, math.radians(137), math.radians(62), 50),  # roof arc
        np.c_[np.linspace(2.3, 2.9, 30), np.linspace(1.39, 0.95, 30)],  # windscreen
        np.c_[np.linspace(2.9, 3.85, 40), np.linspace(0.95, 0.85, 40)],  # bonnet
        _arc(3.85, 0.6, 0.25, math.radians(90), math.radians(-60), 30),  # rounded nose
    ]
    path = np.vstack(pieces)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    # pen speed: slower near direction changes
    turn = np.zeros(len(path))
    d = np.diff(path, axis=0)
    ang = np.arctan2(d[:, 1], d[:, 0])
    dang = np.abs(np.angle(np.exp(1j * np.diff(ang))))
    turn[1:-1] = dang
    slow = 1.0 + 30.0 * np.convolve(turn, np.ones(9) / 9, mode="same")
    dt = np.r_[0.0, seg * 0.5 * (slow[1:] + slow[:-1])]
    tm = np.cumsum(dt)
    tq = np.linspace(0.0, tm[-1], n)
    sq = np.interp(tq, tm, s)
    pts = np.c_[np.interp(sq, s, path[:, 0]), np.interp(sq, s, path[:, 1])]
    rng = np.random.default_rng(seed)
    wob = np.cumsum(rng.normal(0.0, 1.0, (n, 2)), axis=0)
    wob = np.convolve(wob[:, 0], np.ones(60) / 60, "same"), np.convolve(wob[:, 1], np.ones(60) / 60, "same")
    wob = np.c_[wob[0] - np.linspace(wob[0][0], wob[0][-1], n), wob[1] - np.linspace(wob[1][0], wob[1][-1], n)]
    wob *= noise / max(np.abs(wob).max(), 1e-12)
    pts = pts + wob + rng.normal(0.0, noise, (n, 2))
    return pts, tq / tq[-1] * 3000.0


def run_demo(out_dir: str | Path = "sketchwb-demo", levels=DEMO_LEVELS, quiet: bool = False) -> dict:
    """Run the demo; return its summary (also written as ``summary.json``).

    Raises
    ------
    OutputError
        If ``out_dir`` is a file, or cannot be made or written (checked before
        the work), or one of its files cannot be written.
    """
    out = make_output_folder(out_dir)
    pts, times = car_profile()
    t0 = time.perf_counter()
    fit = fit_stroke(pts)
    filtered, filter_level = tremor_filter(fit)
    # Smooth the filtered stroke: its end tangents are free of tremor, which
    # matters for C1 (the tangent of the raw fit's last span is mostly noise).
    mr = Multiresolution.from_curve(filtered)
    results = {}
    for cont in ("C0", "C1"):
        for L in levels:
            results[(cont, L)] = mr.curve(L, cont)
    elapsed = time.perf_counter() - t0

    with atomic_output(out / "stroke.csv") as fh:
        np.savetxt(fh, np.c_[pts, times], delimiter=",", header="x,y,t", comments="")
    files = {"stroke": str(out / "stroke.csv")}
    write_curve(fit.curve, out / "fit.json")
    write_curve(filtered, out / "filtered.json")
    files["fit"], files["filtered"] = str(out / "fit.json"), str(out / "filtered.json")
    curves_summary = []
    for (cont, L), crv in results.items():
        name = f"smooth_{cont}_L{L:g}.json"
        write_curve(crv, out / name)
        files[f"{cont} L{L:g}"] = str(out / name)
        curves_summary.append(
            {
                "level": L,
                "continuity": cont,
                "poles": crv.n_poles,
                "max_deviation_from_filtered": estimate_hausdorff_distance(crv, filtered),
                "end_point_error": float(
                    max(np.linalg.norm(crv(0.0) - filtered(0.0)), np.linalg.norm(crv(1.0) - filtered(1.0)))
                ),
                "end_tangent_error": float(
                    max(
                        np.linalg.norm(crv(0.0, 1) - filtered(0.0, 1)),
                        np.linalg.norm(crv(1.0, 1) - filtered(1.0, 1)),
                    )
                ),
            }
        )
    figs = _figure(pts, fit, filtered, filter_level, results, out)
    files.update(figs)
    step = _write_step(fit, filtered, results, out)
    if step:
        files["step"] = step
    summary = {
        "points": int(pts.shape[0]),
        "fit": {
            "level": fit.level,
            "poles": fit.curve.n_poles,
            "rms_residual": fit.rms,
            "max_residual": fit.max_residual,
        },
        "tremor_filter": {
            "level": filter_level,
            "poles": filtered.n_poles,
            "max_distance_to_samples": float(estimate_point_distances(pts, filtered).max()),
        },
        "smoothed": curves_summary,
        "seconds": elapsed,
        "files": files,
    }
    write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    files["summary"] = str(out / "summary.json")
    if not quiet:
        print(f"sketchwb demo: {pts.shape[0]} noisy samples of a car profile")
        print(f"  fit: level {fit.level}, {fit.curve.n_poles} poles, rms residual {fit.rms:.2e}")
        print(f"  tremor filter: level {filter_level:.2f}, {filtered.n_poles} poles")
        for s in curves_summary:
            print(
                f"  smooth {s['continuity']} level {s['level']:<5g} {s['poles']:4d} poles, "
                f"max deviation {s['max_deviation_from_filtered']:.3e}, end tangent error {s['end_tangent_error']:.1e}"
            )
        print(f"  computed in {elapsed * 1e3:.1f} ms")
        print(f"outputs written to {out.resolve()}:")
        for k, v in files.items():
            print(f"  {k:10s} {v}")
        if not step:
            print("  (no STEP file: the CAD bridge needs OCP, from build123d or cadquery)")
    return summary


def _figure(pts, fit, filtered, filter_level, results, out: Path) -> dict:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return {}
    fig, axes = plt.subplots(2, 1, figsize=(13, 8), sharex=True)
    for ax, cont in zip(axes, ("C0", "C1")):
        ax.plot(pts[:, 0], pts[:, 1], ".", ms=1.5, color="0.7", label="pen samples")
        u = np.linspace(0, 1, 1500)
        ax.plot(*filtered(u).T, color="0.35", lw=1.0, label=f"tremor filter (level {filter_level:.2f})")
        for (c, L), crv in results.items():
            if c != cont:
                continue
            ax.plot(*crv(u).T, lw=1.4, label=f"level {L:g} ({crv.n_poles} poles)")
        ends = fit.curve(np.array([0.0, 1.0]))
        ax.plot(ends[:, 0], ends[:, 1], "ko", ms=4)
        ax.set_aspect("equal")
        ax.set_title(f"Fractional-level smoothing with {cont} ends")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    files = {}
    try:
        for ext in ("png", "svg"):
            p = out / f"demo.{ext}"
            save_figure(fig, p, dpi=130)
            files[f"figure_{ext}"] = str(p)
    finally:
        plt.close(fig)
    return files


def _write_step(fit, filtered, results, out: Path) -> str | None:
    try:
        from freecad_sketchwb import occ  # type: ignore[attr-defined]
    except ImportError:
        return None
    curves = [fit.curve, filtered] + list(results.values())
    path = out / "demo.step"
    occ.write_curves_step(curves, path)
    return str(path)


def _run(args: argparse.Namespace) -> int:
    run_demo(args.output)
    return 0


def register(subparsers: Any) -> None:
    """Add the ``demo`` sub-command."""
    p = subparsers.add_parser("demo", help="run the main job on a bundled synthetic car profile")
    p.add_argument("-o", "--output", type=output_folder("-o/--output"), default="sketchwb-demo",
                   help="output folder, made if it is new (default: %(default)s)")
    p.set_defaults(func=_run)
