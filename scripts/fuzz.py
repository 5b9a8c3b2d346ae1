#!/usr/bin/env python3
"""Run the fuzz suite (``tests/fuzz``) at a larger scale than CI, and print a summary.

::

    .venv/bin/python scripts/fuzz.py                     # 20x the CI examples, random seeds
    .venv/bin/python scripts/fuzz.py --scale 5 -k fit    # fewer, only the fit tests
    .venv/bin/python scripts/fuzz.py --seed 1234         # repeat a run
    .venv/bin/python scripts/fuzz.py --census            # every distinct failure class, not only the first

By default each test stops at its first failure and hypothesis shrinks it to a
minimal example (printed under the test).  With ``--census`` no test stops:
every failing example is recorded, grouped by failure class (the exception type
and where the project raised it, or the check that failed), and each class is
printed with how often it occurred and its smallest example (unshrunk).

The exit status is 0 if no case failed, 1 otherwise, 2 for a usage error.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FUZZ = ROOT / "tests" / "fuzz"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], prog="scripts/fuzz.py")
    p.add_argument("--scale", type=float, default=20.0, help="examples per test, times the CI count (default 20)")
    p.add_argument("--seed", type=int, default=None, help="hypothesis seed (default: a random one, printed)")
    p.add_argument("-k", dest="keyword", default=None, help="only the tests matching this pytest -k expression")
    p.add_argument("--census", action="store_true", help="record every failing example and group them by class")
    p.add_argument("--examples", type=int, default=3, help="with --census: smallest examples shown per class")
    args = p.parse_args(argv)
    if not args.scale > 0:
        p.error(f"--scale must be > 0, got {args.scale}")
    return args


def run_pytest(args: argparse.Namespace, junit: Path, census: Path | None) -> tuple[int, float]:
    seed = args.seed if args.seed is not None else random.randrange(2**32)
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(FUZZ), f"--junitxml={junit}",
           f"--hypothesis-seed={seed}", "-o", "junit_logging=no"]
    if args.keyword:
        cmd += ["-k", args.keyword]
    env = dict(os.environ, SKETCHWB_FUZZ_SCALE=str(args.scale), SKETCHWB_FUZZ_EXPLORE="1")
    env.pop("CI", None)  # the CI profile would fix the examples (derandomize)
    if census is not None:
        env["SKETCHWB_FUZZ_CENSUS"] = str(census)
    print(f"fuzz: scale {args.scale:g}, seed {seed}{', census' if census else ''}: {' '.join(cmd[3:])}", flush=True)
    t0 = time.time()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    elapsed = time.time() - t0
    log = Path(tempfile.gettempdir()) / "sketchwb-fuzz-last.log"
    log.write_text(proc.stdout)
    print(f"fuzz: pytest exit {proc.returncode} after {elapsed:.0f} s (full log: {log})")
    return proc.returncode, elapsed


def junit_summary(junit: Path) -> list[tuple[str, str, float, str]]:
    """(test, outcome, seconds, message) per test case of a JUnit XML file."""
    rows = []
    if not junit.is_file():
        return rows
    for case in ET.parse(junit).getroot().iter("testcase"):
        name = f"{Path(case.get('file') or case.get('classname', '').replace('.', '/')).stem}::{case.get('name')}"
        outcome, message = "passed", ""
        for tag in ("failure", "error", "skipped"):
            el = case.find(tag)
            if el is not None:
                outcome = {"failure": "FAILED", "error": "ERROR", "skipped": "skipped"}[tag]
                message = (el.text or el.get("message") or "").strip()
                break
        rows.append((name, outcome, float(case.get("time", 0.0)), message))
    return rows


def falsifying(message: str) -> str:
    """The failure's last error line and hypothesis's falsifying example, from a pytest failure text."""
    lines = message.splitlines()
    errors = [ln[2:].strip() for ln in lines if ln.startswith("E ") and ln[2:].strip()]
    start = next((i for i, ln in enumerate(lines) if "Falsifying example" in ln), None)
    example = lines[start : start + 12] if start is not None else []
    head = next((e for e in errors if "Error" in e or "Failure" in e or "TooSlow" in e), errors[0] if errors else "")
    return "\n".join(["      " + head[:300]] + ["      " + ln.strip()[:300] for ln in example])


def print_tests(rows: list[tuple[str, str, float, str]]) -> int:
    failed = [r for r in rows if r[1] in ("FAILED", "ERROR")]
    width = max((len(r[0]) for r in rows), default=10)
    print(f"\n{'test':<{width}}  outcome  seconds")
    for name, outcome, secs, message in rows:
        print(f"{name:<{width}}  {outcome:<7}  {secs:7.1f}")
        if outcome in ("FAILED", "ERROR"):
            print(falsifying(message))
    print(f"\n{len(rows)} tests, {len(failed)} failed")
    return len(failed)


def print_census(census: Path, shown: int) -> int:
    entries = [json.loads(line) for line in census.read_text().splitlines()] if census.is_file() else []
    classes: dict[tuple[str, str], list[dict]] = {}
    for e in entries:
        classes.setdefault((e["test"], e["class"]), []).append(e)
    print(f"\n{len(entries)} failing examples in {len(classes)} classes")
    for (test, cls), group in sorted(classes.items(), key=lambda kv: (kv[0][0], -len(kv[1]))):
        group = sorted({e["example"]: e for e in group}.values(), key=lambda e: len(e["example"]))
        print(f"\n[{len(classes[(test, cls)])}x] {test.split('::')[-1]}: {cls}")
        print(f"    message: {group[0]['message'].splitlines()[0][:300] if group[0]['message'] else ''}")
        for e in group[:shown]:
            print(f"    example: {e['example'][:800]}")
    return len(classes)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="sketchwb-fuzz-run-") as tmp:
        junit = Path(tmp) / "junit.xml"
        census = Path(tmp) / "census.jsonl" if args.census else None
        code, _ = run_pytest(args, junit, census)
        failed = print_tests(junit_summary(junit))
        if census is not None:
            failed += print_census(census, args.examples)
    if code not in (0, 1):
        print(f"fuzz: pytest itself ended with status {code} (see the log)")
        return 1
    return 0 if failed == 0 and code == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
