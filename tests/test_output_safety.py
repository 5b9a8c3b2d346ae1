"""Output files and standard output under faults: refused targets, full disks, signals, pipes, races.

Each case checks the file system afterwards (no temp file left, the old output
intact, a device still a device) and the process's own view (exit status, one
error line, no traceback).  Cases that involve the process (signals, closed
or full standard output, a pipe closed early, a file size limit) run the real
command line in a subprocess; the rest call ``main`` in-process.
"""

from __future__ import annotations

import doctest
import errno
import json
import os
import resource
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from sketchwb_core import atomic_write
from sketchwb_core.atomic_write import OutputError, atomic_output, check_output_path, write_text
from sketchwb_core.bspline import BSplineCurve
from sketchwb_core.points_io import read_curve, write_curve
from freecad_sketchwb.cli import common, main, stroke_lines

ROOT = Path(__file__).resolve().parents[1]
TIMEOUT = 60


def cli(*args, timeout=TIMEOUT, **kw) -> subprocess.CompletedProcess:
    """``python -m freecad_sketchwb.cli ARGS`` with this interpreter (the venv's), text output."""
    kw.setdefault("capture_output", True)
    return subprocess.run([sys.executable, "-m", "freecad_sketchwb.cli", *map(str, args)],
                          text=True, timeout=timeout, cwd=ROOT, **kw)


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def temp_leftovers(folder: Path) -> list[str]:
    """Names in ``folder`` that look like a writer's temp file (hidden, or ``*.tmp``)."""
    return sorted(n for n in os.listdir(folder) if n.startswith(".") or n.endswith(".tmp"))


def one_error_line(err: str, *words: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sketchwb: error: "), err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], (w, lines[0])


@pytest.fixture
def points(tmp_path) -> Path:
    """300 samples of a smooth plane curve as CSV."""
    s = np.linspace(0, 1, 300)
    p = tmp_path / "in" / "p.csv"
    p.parent.mkdir()
    np.savetxt(p, np.c_[4 * s, np.sin(6 * s)], delimiter=",", header="x,y", comments="")
    return p


@pytest.fixture
def no_work(monkeypatch):
    """Fitting and segmenting fail the test if they start (the output must be refused before)."""
    import sketchwb_core.fitting
    import sketchwb_core.segmentation

    def forbidden(*a, **k):
        raise AssertionError("the work started before the output was checked")

    for mod, name in ((sketchwb_core.fitting, "fit_stroke"), (sketchwb_core.segmentation, "segment_stroke"),
                      (sketchwb_core.segmentation, "segment")):
        monkeypatch.setattr(mod, name, forbidden)


def curve(k: float = 1.0) -> BSplineCurve:
    return BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [[0, 0], [1, k], [2, -k], [3, 0]])


# --- refused targets -------------------------------------------------------------------------


def test_special_files_are_refused_and_stay_what_they_are(points, tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    targets = [fifo]
    try:
        os.mknod(tmp_path / "null", 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        targets.append(tmp_path / "null")
    except (PermissionError, OSError):  # no CAP_MKNOD: the FIFO and /dev/null still run
        pass
    targets.append(Path("/dev/null"))  # last: only reached if the private ones were refused
    for target in targets:
        mode_before = os.stat(target).st_mode
        proc = cli("fit", points, "-o", target)
        assert proc.returncode == 2 and proc.stdout == ""
        one_error_line(proc.stderr, str(target), "not a regular file")
        after = os.stat(target).st_mode
        assert after == mode_before and not stat.S_ISREG(after)
        assert not [n for n in os.listdir(target.parent) if n.startswith(f".{target.name}.")]
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


@pytest.mark.parametrize("kind", ["missing folder", "a folder", "empty name", "trailing slash", "under a file"])
def test_bad_output_paths_refused_before_any_work(points, tmp_path, capsys, no_work, kind):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    target = {"missing folder": out / "nope" / "c.json", "a folder": out, "empty name": "",
              "trailing slash": f"{out / 'new'}/", "under a file": out / "keep.txt" / "c.json"}[kind]
    code, stdout, err = run(capsys, "fit", points, "-o", target)
    assert code == 2 and stdout == ""
    one_error_line(err, "-o/--output")
    assert sorted(os.listdir(out)) == ["keep.txt"] and (out / "keep.txt").read_text() == "x"
    assert sorted(os.listdir(points.parent)) == ["p.csv"]


def test_unwritable_folder(points, tmp_path, capsys, no_work):
    if os.geteuid() == 0:
        pytest.skip("running as root: permissions do not stop root (the check uses os.access)")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert not os.access(ro, os.W_OK)
        code, _, err = run(capsys, "fit", points, "-o", ro / "c.json")
        assert code == 2
        one_error_line(err, "not writable")
        assert os.listdir(ro) == []
    finally:
        ro.chmod(0o700)


@pytest.mark.parametrize("command", ["segment", "optimal-knots"])
@pytest.mark.parametrize("kind", ["missing folder", "unknown extension", "no extension"])
def test_plot_paths_refused_before_any_work(points, tmp_path, capsys, no_work, command, kind):
    target = {"missing folder": tmp_path / "nope" / "x.png", "unknown extension": tmp_path / "x.gif",
              "no extension": tmp_path / "x"}[kind]
    before = sorted(os.listdir(tmp_path))
    args = [points] if command == "segment" else ["--function", "x**3", "--interval", "0", "1", "--knots", "3"]
    code, out, err = run(capsys, command, *args, "--plot", target)
    assert code == 2 and out == ""
    one_error_line(err, "--plot", str(target))
    if kind != "missing folder":
        assert ".png, .svg or .pdf" in err
    assert sorted(os.listdir(tmp_path)) == before


def test_plot_formats_are_the_files_they_say(points, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    magic = {"png": b"\x89PNG", "svg": b"<?xml", "pdf": b"%PDF"}
    for ext, head in magic.items():
        target = tmp_path / f"seg.{ext}"
        code, _, _ = run(capsys, "segment", points, "--plot", target)
        assert code == 0 and target.read_bytes()[: len(head)] == head
    assert temp_leftovers(tmp_path) == []


def test_demo_folder_refused_before_work_and_written_whole(tmp_path, capsys, monkeypatch):
    (tmp_path / "file").write_text("x")
    for target, words in ((tmp_path / "file", "not a folder"), (tmp_path / "file" / "sub", "not a folder"),
                          ("", "empty")):
        code, _, err = run(capsys, "demo", "-o", target)
        assert code == 2
        one_error_line(err, "-o/--output", words)
    assert sorted(os.listdir(tmp_path)) == ["file"]
    # a file of the demo's folder that cannot be written: one line, the rest of the folder holds no temp
    d = tmp_path / "d"
    (d / "summary.json").mkdir(parents=True)
    code, _, err = run(capsys, "demo", "-o", d)
    assert code == 2
    one_error_line(err, "summary.json", "folder")
    assert temp_leftovers(d) == []


def test_replaced_file_keeps_its_permissions_and_a_new_one_gets_the_umask(tmp_path):
    old = tmp_path / "old.json"
    old.write_text("{}")
    old.chmod(0o640)
    write_curve(curve(), old)
    assert stat.S_IMODE(os.stat(old).st_mode) == 0o640 and read_curve(old).n_poles == 4
    mask = os.umask(0o027)
    try:
        write_curve(curve(), tmp_path / "new.json")
    finally:
        os.umask(mask)
    assert stat.S_IMODE(os.stat(tmp_path / "new.json").st_mode) == 0o640  # 0o666 & ~0o027
    assert temp_leftovers(tmp_path) == []


def test_a_symlink_target_is_replaced_by_the_file_and_its_file_left_alone(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    write_text(link, "new")
    assert not link.is_symlink() and link.read_text() == "new" and real.read_text() == "old"


# --- failing writes --------------------------------------------------------------------------


def _limit_file_size(limit: int):
    def apply() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def test_file_size_limit_one_line_old_output_intact_no_temp(points, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    target = out / "c.json"
    target.write_text('{"old": true}\n')
    proc = cli("fit", points, "-o", target, preexec_fn=_limit_file_size(1000))
    assert proc.returncode == 2 and proc.stdout == ""
    one_error_line(proc.stderr, str(target), "larger than this system allows")
    assert target.read_text() == '{"old": true}\n'
    assert temp_leftovers(out) == []
    # the same command without the limit writes the curve (the limit was the only obstacle)
    assert cli("fit", points, "-o", target).returncode == 0 and read_curve(target).n_poles > 4


def test_full_disk_one_line_old_output_intact_no_temp(points, tmp_path, capsys, monkeypatch):
    target = tmp_path / "c.json"
    target.write_text("old")
    real_fsync = os.fsync

    def full(fd):
        if os.path.realpath(f"/proc/self/fd/{fd}").startswith(str(tmp_path)):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_fsync(fd)

    monkeypatch.setattr(atomic_write.os, "fsync", full)
    code, out, err = run(capsys, "fit", points, "-o", target)
    assert code == 2 and out == ""
    one_error_line(err, str(target), "the disk is full")
    assert target.read_text() == "old" and temp_leftovers(tmp_path) == []


@pytest.fixture
def small_fs(tmp_path):
    """A 256 KiB tmpfs mounted for the test (needs root and a mount-capable container; skipped otherwise)."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)],
                                           capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small file system here")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=True)


def _fill(folder: Path) -> Path:
    """A file that takes every free byte of ``folder``'s file system."""
    filler = folder / "filler"
    with open(filler, "wb", buffering=0) as fh:
        try:
            while True:
                fh.write(b"\0" * 4096)
        except OSError as err:
            assert err.errno == errno.ENOSPC
    return filler


def test_a_really_full_disk_one_line_old_output_intact_no_temp(points, small_fs, capsys):
    target = small_fs / "c.json"
    target.write_text("old")
    filler = _fill(small_fs)
    code, out, err = run(capsys, "fit", points, "-o", target)
    assert code == 2 and out == ""
    one_error_line(err, str(target), "the disk is full")
    assert target.read_text() == "old" and sorted(os.listdir(small_fs)) == ["c.json", "filler"]
    filler.unlink()  # with room again the same command writes the curve
    assert run(capsys, "fit", points, "-o", target)[0] == 0 and read_curve(target).n_poles > 4


def test_an_error_in_the_block_passes_through_and_removes_the_temp(tmp_path):
    target = tmp_path / "c.json"
    target.write_text("old")

    class Stop(Exception):
        pass

    with pytest.raises(Stop):
        with atomic_output(target) as f:
            f.write("x" * 100000)
            raise Stop
    with pytest.raises(FileNotFoundError):  # another file's error is not the output's
        with atomic_output(target) as f:
            f.write("new")
            open(tmp_path / "missing")
    assert target.read_text() == "old" and temp_leftovers(tmp_path) == []


def test_concurrent_writers_all_succeed_and_one_wins_whole(tmp_path):
    target = tmp_path / "c.json"
    n = 80
    barrier = threading.Barrier(n)
    errors: list[BaseException] = []

    def writer(i: int) -> None:
        try:
            barrier.wait(timeout=30)
            write_text(target, json.dumps({"writer": i, "payload": [i] * 5000}))
        except BaseException as err:  # noqa: BLE001 - every failure is a test failure
            errors.append(err)

    threads = [threading.Thread(target=writer, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert not errors and not any(t.is_alive() for t in threads)
    final = json.loads(target.read_text())
    assert final["payload"] == [final["writer"]] * 5000
    assert os.listdir(tmp_path) == ["c.json"]


_BLOCKED_WRITER = """
import sys
from sketchwb_core.atomic_write import atomic_output
with atomic_output(sys.argv[1]) as f:
    f.write("half of the new content")
    f.flush()
    print("inside", flush=True)
    sys.stdin.read()
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_during_a_write_removes_the_temp_and_keeps_the_target(tmp_path, sig):
    target = tmp_path / "c.json"
    target.write_text("old")
    proc = subprocess.Popen([sys.executable, "-c", _BLOCKED_WRITER, str(target)], cwd=ROOT,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "inside"
        assert len(temp_leftovers(tmp_path)) == 1  # the block is running: its temp file exists
        proc.send_signal(sig)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stdin.close()
        proc.stdout.close()
        proc.stderr.close()
    if sig == signal.SIGTERM:
        assert proc.returncode == -signal.SIGTERM  # still killed by the signal
    else:
        assert proc.returncode != 0
    assert os.listdir(tmp_path) == ["c.json"] and target.read_text() == "old"


def test_the_signal_handlers_are_back_after_the_write(tmp_path):
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    with atomic_output(tmp_path / "c.json") as f:
        f.write("x")
        assert signal.getsignal(signal.SIGTERM) != before[signal.SIGTERM]  # ours, while the temp file exists
    assert {sig: signal.getsignal(sig) for sig in before} == before


def test_an_ignored_sigterm_stays_ignored(tmp_path):
    code = """
import os, signal, sys
from sketchwb_core.atomic_write import atomic_output
signal.signal(signal.SIGTERM, signal.SIG_IGN)
with atomic_output(sys.argv[1]) as f:
    f.write("new")
    os.kill(os.getpid(), signal.SIGTERM)
print("survived")
"""
    target = tmp_path / "c.json"
    proc = subprocess.run([sys.executable, "-c", code, str(target)], cwd=ROOT, capture_output=True, text=True,
                          timeout=TIMEOUT)
    assert proc.returncode == 0 and proc.stdout.strip() == "survived" and target.read_text() == "new"


# --- standard output -------------------------------------------------------------------------


def test_stdout_closed_one_line_before_any_work(points, tmp_path):
    target = tmp_path / "c.json"
    proc = cli("fit", points, "-o", target, "--json", capture_output=False, stderr=subprocess.PIPE,
               preexec_fn=lambda: os.close(1))
    assert proc.returncode == 2
    one_error_line(proc.stderr, "standard output is closed")
    assert not target.exists() and temp_leftovers(tmp_path) == []


@pytest.mark.parametrize("args", [["--help"], ["fit", "{points}", "-o", "{out}", "--json"]])
def test_stdout_full_one_line(points, tmp_path, args):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full here")
    args = [a.format(points=points, out=tmp_path / "c.json") for a in args]
    with open("/dev/full", "w") as full:
        proc = cli(*args, capture_output=False, stdout=full, stderr=subprocess.PIPE)
    assert proc.returncode == 2
    one_error_line(proc.stderr, "standard output", "the disk is full")


def _reader_leaves(args: list, read: int) -> tuple[bytes, str, int]:
    """Run the command into a pipe whose reader takes ``read`` bytes and leaves: (those bytes, stderr, status)."""
    proc = subprocess.Popen([sys.executable, "-m", "freecad_sketchwb.cli", *map(str, args)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        first = proc.stdout.read(read) if read else b""
        proc.stdout.close()
        err = proc.stderr.read().decode()
        proc.wait(timeout=TIMEOUT)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stderr.close()
    return first, err, proc.returncode


@pytest.mark.parametrize("args", [["segment", "--help"], ["fit", "{points}", "-o", "{out}", "--json"]])
def test_reader_gone_before_the_output_ends_quietly(points, tmp_path, args):
    args = [a.format(points=points, out=tmp_path / "c.json") for a in args]
    _, err, code = _reader_leaves(args, 0)  # the reader leaves before the command has printed anything
    assert err == "" and code == 141


def test_head_reads_a_few_bytes_of_a_long_output_and_closes(tmp_path):
    f = tmp_path / "many.jsonl"
    f.write_text("".join(json.dumps({"id": i, "points": []}) + "\n" for i in range(2500)))
    first, err, code = _reader_leaves(["segment", "--jsonl", f], 20)
    assert first.startswith(b'{"line": 1')
    assert err == "" and code == 141  # 2500 lines are far more than a pipe holds


# --- input -----------------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["fit", "smooth", "segment"])
def test_dev_zero_as_input_is_refused_quickly(tmp_path, command):
    target = tmp_path / "c.json"
    extra = {"fit": ["-o", target], "smooth": ["--level", "1", "-o", target], "segment": []}[command]
    t0 = time.monotonic()
    proc = cli(command, "/dev/zero", *extra, timeout=30)
    assert time.monotonic() - t0 < 30
    assert proc.returncode == 2 and proc.stdout == ""
    one_error_line(proc.stderr, "/dev/zero")
    assert not target.exists()


def _hostile_json(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    cases = {
        "nested": ("[" * 100000 + "]" * 100000, "nested too deeply"),
        "5000 digits": ('{"points": [[0, 0], [1, ' + "9" * 5000 + '], [2, 0], [3, 1]]}', "not finite"),
        "400 digits": ('{"points": [[0, 0], [1, ' + "9" * 400 + '], [2, 0], [3, 1]]}', "not finite"),
        "1e400": ('{"points": [[0, 0], [1, 1e400], [2, 0], [3, 1]]}', "1e400 is not finite"),
        "NaN": ('{"points": [[0, 0], [1, NaN], [2, 0], [3, 1]]}', "NaN is not a finite number"),
        "-Infinity": ('{"points": [[0, 0], [1, -Infinity], [2, 0], [3, 1]]}', "-Infinity is not a finite number"),
        "curve nested": ('{"degree": 3, "knots": ' + "[" * 100000 + "]" * 100000 + ', "poles": []}',
                         "nested too deeply"),
        "curve digits": ('{"degree": 1, "knots": [0, 0, 1, 1], "poles": [[0, 0], [1, ' + "9" * 5000 + "]]}",
                         "not finite"),
    }
    out = {}
    for name, (text, words) in cases.items():
        p = tmp_path / (name.replace(" ", "_") + ".json")
        p.write_text(text)
        out[name] = (p, words)
    return out


def test_hostile_json_one_line_naming_the_file(tmp_path, capsys):
    for name, (path, words) in _hostile_json(tmp_path).items():
        for command in ("fit", "smooth", "segment"):
            extra = {"fit": ["-o", tmp_path / "o.json"], "smooth": ["--level", "1", "-o", tmp_path / "o.json"],
                     "segment": []}[command]
            code, out, err = run(capsys, command, path, *extra)
            assert code == 2 and out == "", (name, command)
            one_error_line(err, str(path), words)
    assert not (tmp_path / "o.json").exists()


def test_hostile_json_through_the_real_cli(tmp_path):
    for name in ("nested", "5000 digits"):
        path, words = _hostile_json(tmp_path)[name]
        proc = cli("fit", path, "-o", tmp_path / "o.json")
        assert proc.returncode == 2
        one_error_line(proc.stderr, str(path), words)


@pytest.mark.parametrize("module", [atomic_write, common, stroke_lines])
def test_docstring_examples(module):
    failed, attempted = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)  # reports on stdout
    assert failed == 0 and attempted > 0


def test_check_output_path_api(tmp_path):
    assert check_output_path(tmp_path / "new.json") == tmp_path / "new.json"
    with pytest.raises(OutputError, match="is a folder"):
        check_output_path(tmp_path)
    with pytest.raises(OutputError, match="empty"):
        check_output_path("  ")
    with pytest.raises(ValueError, match="mode"):
        with atomic_output(tmp_path / "x", "a"):
            pass
    assert temp_leftovers(tmp_path) == []


def test_a_forked_child_killed_mid_block_leaves_the_parents_temp_alone(tmp_path):
    code = """
import os, signal, sys, time
from sketchwb_core.atomic_write import atomic_output
target = sys.argv[1]
with atomic_output(target) as f:
    f.write("parent")
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.write(w, b"SIG_DFL" if signal.getsignal(signal.SIGTERM) == signal.SIG_DFL else b"other")
        time.sleep(60)
        os._exit(0)
    print(os.read(r, 10).decode())
    os.kill(pid, signal.SIGTERM)
    _, status = os.waitpid(pid, 0)
    print(os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGTERM)
    print(len([n for n in os.listdir(os.path.dirname(target)) if n.endswith(".tmp")]))
"""
    target = tmp_path / "c.json"
    proc = subprocess.run([sys.executable, "-c", code, str(target)], cwd=ROOT, capture_output=True, text=True,
                          timeout=TIMEOUT)
    assert proc.returncode == 0, proc.stderr
    # the child runs with the default SIGTERM action, dies of it, and the parent's temp file survives it
    assert proc.stdout.split() == ["SIG_DFL", "True", "1"]
    assert target.read_text() == "parent" and os.listdir(tmp_path) == ["c.json"]
