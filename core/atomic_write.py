"""Safe output files: a file is replaced whole or not at all, and never anything but a file.

Every command that writes a file goes through :func:`atomic_output`:

1. the target is checked before any work: a path that exists must be a regular
   file (a device, a folder, a socket or a pipe is refused: replacing ``/dev/null``
   with a regular file, as a plain rename would, breaks the machine), a new path
   must lie in an existing folder that can be written;
2. the content is written to a unique temporary file in the target's own folder
   (:func:`tempfile.mkstemp`, so concurrent writers never share a temp file and
   the final rename stays on one file system), flushed and ``fsync``-ed;
3. :func:`os.replace` puts it in place atomically (readers see the old file or
   the new one, never a half-written one);
4. on any error, and on SIGINT / SIGTERM while the block runs, the temporary file
   is removed; errors reach the caller as :class:`OutputError` with one line that
   names the file and the cause (a full disk, a missing folder, no permission).
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import stat
import tempfile
import threading
from pathlib import Path
from typing import IO, Iterator

from .bspline import CurveError

__all__ = ["OutputError", "check_output_path", "atomic_output", "write_text", "write_bytes"]


class OutputError(CurveError):
    """An output file that cannot be written (the message names it and the reason)."""


def _reason(err: OSError) -> str:
    if err.errno == errno.ENOSPC:
        return "the disk is full"
    if err.errno == errno.EFBIG:
        return "the file is larger than this system allows"
    if err.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        return "permission denied"
    return err.strerror or str(err)


def check_output_path(path: str | os.PathLike) -> Path:
    """The output path, checked: a regular file to replace or a new name in a writable folder.

    Raises
    ------
    OutputError
        For an empty name, a folder, a device or another special file, a
        missing or unwritable folder.
    """
    text = os.fspath(path)
    if not str(text).strip():
        raise OutputError("the output file name is empty")
    p = Path(text)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as err:
        raise OutputError(f"cannot write {p}: {_reason(err)}") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"cannot write {p}: it is a folder (give a file name)")
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(f"cannot write {p}: it is not a regular file (a device, pipe or socket); "
                              "sketchwb replaces only regular files")
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"cannot write {p}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {p}: the folder {folder} is not writable")
    return p


def _mode_for(target: Path) -> int:
    """The permission bits the output gets: the replaced file's, or the umask's default for a new one."""
    try:
        return stat.S_IMODE(os.stat(target).st_mode)
    except OSError:
        return 0o666 & ~_umask()


def _umask() -> int:
    try:  # Linux says it without changing it (os.umask would, for a moment, in every thread)
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class _SignalCleanup:
    """Remove the temp files of running blocks on SIGINT / SIGTERM, then die of the signal as usual."""

    lock = threading.Lock()
    pending: set[str] = set()
    installed = False
    previous: dict[int, object] = {}

    @classmethod
    def add(cls, name: str) -> None:
        with cls.lock:
            cls.pending.add(name)
            if not cls.installed and threading.current_thread() is threading.main_thread():
                for sig in (signal.SIGINT, signal.SIGTERM):
                    try:
                        cls.previous[sig] = signal.signal(sig, cls.handle)
                    except (ValueError, OSError):  # pragma: no cover - not in the main thread
                        continue
                cls.installed = True

    @classmethod
    def remove(cls, name: str) -> None:
        with cls.lock:
            cls.pending.discard(name)

    @classmethod
    def handle(cls, signum, frame) -> None:
        for name in list(cls.pending):
            with contextlib.suppress(OSError):
                os.unlink(name)
        cls.pending.clear()
        prev = cls.previous.get(signum)
        if callable(prev):
            prev(signum, frame)
            return
        if signum == signal.SIGINT and prev in (None, signal.default_int_handler):
            raise KeyboardInterrupt
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "w", encoding: str | None = "utf-8") -> Iterator[IO]:
    """Write a file safely (module doc); yields an open file object.

    ``mode`` is ``"w"`` (text) or ``"wb"`` (bytes).  For writers that need a
    file *name* (OpenCASCADE's STEP writer), use ``atomic_output(path, "path")``:
    the block gets the temporary file's name and writes it itself.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> with atomic_output(os.path.join(d, "out.json")) as f:
    ...     _ = f.write("{}")
    >>> sorted(os.listdir(d))
    ['out.json']
    """
    target = check_output_path(path)
    folder = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    except OSError as err:
        raise OutputError(f"cannot write {target}: {_reason(err)}") from None
    _SignalCleanup.add(tmp)
    placed = False
    try:
        try:
            if mode == "path":
                os.close(fd)
                yield tmp
                with open(tmp, "rb+") as fh:
                    os.fsync(fh.fileno())
            else:
                binary = "b" in mode
                with os.fdopen(fd, "wb" if binary else "w", encoding=None if binary else encoding) as fh:
                    yield fh
                    fh.flush()
                    os.fsync(fh.fileno())
            os.chmod(tmp, _mode_for(target))  # mkstemp's 0600 would hide the file from others
            if os.path.exists(target):  # it may have become a special file meanwhile
                check_output_path(target)
            os.replace(tmp, target)
            placed = True
        except OSError as err:
            raise OutputError(f"cannot write {target}: {_reason(err)}") from None
    finally:
        _SignalCleanup.remove(tmp)
        if not placed:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def write_text(path: str | os.PathLike, text: str) -> None:
    """:func:`atomic_output` for a whole text."""
    with atomic_output(path) as f:
        f.write(text)


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """:func:`atomic_output` for whole bytes."""
    with atomic_output(path, "wb") as f:
        f.write(data)
