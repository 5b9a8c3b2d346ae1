"""``sketchwb batch`` over every shared STEP/IGES file, with damaged copies among them.

Runs ``sketchwb batch FILES... -o OUT --jobs 2 --report REPORT`` once (a
subprocess, as a user would) on every STEP and IGES file of the shared data folder
(``../shared/data/cad`` beside the checkout, or ``$SKETCHWB_SHARED_DATA/cad``)
plus damaged copies made in a temporary folder:

* ``damaged-screw.step``: 300 bytes cut out of the middle of screw.step;
  OpenCASCADE's reader says "done", its check list names the failed entities:
  the batch refuses the file with an error;
* ``crash-hammer.iges``: 300 bytes cut out of hammer.iges where OpenCASCADE's
  IGES reader itself crashes (a segmentation fault in ``ReadFile``): the
  worker process dies and the batch reports the file as crashed
  (``--no-crash`` leaves it out).

Prints the batch's own summary table, its error lines, the wall time and the
statuses (read from the JSON report file the batch wrote); exits
0 when every damaged copy is reported (error or crashed) and every real file
is done, else 1.  Nothing here asserts on time.

::

    .venv/bin/python benchmarks/batch_shared_files.py               # every file, --jobs 2
    .venv/bin/python benchmarks/batch_shared_files.py --smallest 2  # the two smallest only
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CAD_TYPES = (".step", ".stp", ".iges", ".igs")
#: Where 300 bytes cut out of hammer.iges crash OpenCASCADE's IGES reader.
IGES_CRASH_AT, CUT = 237206, 300


def shared_cad() -> Path | None:
    env = os.environ.get("SKETCHWB_SHARED_DATA")
    for base in ([Path(env)] if env else []) + [ROOT.parent / "shared" / "data"]:
        if (base / "cad").is_dir():
            return base / "cad"
    return None


def cut(src: Path, dest: Path, at: int | None = None) -> Path:
    data = src.read_bytes()
    k = len(data) // 2 if at is None else at
    dest.write_bytes(data[:k] + data[k + CUT :])
    return dest


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--smallest", type=int, default=None, help="only the N smallest shared files")
    ap.add_argument("--no-crash", action="store_true", help="leave out the IGES copy that crashes the kernel")
    ap.add_argument("--operation", default="smooth", choices=("smooth", "remove-knots"))
    args = ap.parse_args(argv)
    cad = shared_cad()
    if cad is None:
        print("shared data not found: ../shared/data/cad is absent (set SKETCHWB_SHARED_DATA)", file=sys.stderr)
        return 2
    files = sorted((p for p in cad.iterdir() if p.suffix.lower() in CAD_TYPES), key=lambda p: p.stat().st_size)
    if args.smallest is not None:
        files = files[: args.smallest]
    with tempfile.TemporaryDirectory(prefix="sketchwb-batch-bench.") as tmp:
        damaged = [cut(cad / "screw.step", Path(tmp) / "damaged-screw.step")]
        if not args.no_crash and (cad / "hammer.iges").is_file():
            damaged.append(cut(cad / "hammer.iges", Path(tmp) / "crash-hammer.iges", IGES_CRASH_AT))
        report = Path(tmp) / "report.json"
        cmd = [sys.executable, "-m", "freecad_sketchwb.cli", "batch", *map(str, files + damaged),
               "--operation", args.operation, "-o", str(Path(tmp) / "out"), "--jobs", str(args.jobs),
               "--report", str(report), "--no-progress"]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=str(ROOT), capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if not report.is_file():
            print(f"the batch wrote no report (exit {proc.returncode}):\n{proc.stderr[-3000:]}", file=sys.stderr)
            return 1
        doc = json.loads(report.read_text())
    print(f"sketchwb batch --operation {args.operation} --jobs {args.jobs}: {len(files)} shared files "
          f"+ {len(damaged)} damaged copies")
    print()
    print(proc.stdout.rstrip())
    print()
    print(f"wall time {wall:.1f} s (exit status {proc.returncode}); "
          + ", ".join(f"{n} {s}" for s, n in doc["totals"].items() if s != "files" and n))
    for line in proc.stderr.strip().splitlines():
        print(f"  {line}")
    status = {Path(e["input"]).name: e["status"] for e in doc["files"]}
    ok = all(status[p.name] == "done" for p in files) and all(status[p.name] in ("error", "crashed") for p in damaged)
    print("every damaged copy reported, every shared file done" if ok else "UNEXPECTED STATUSES")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
