"""Safe output files: a file is replaced whole or not at all, and never anything but a file.

Every command that writes a file goes through :func:`atomic_output`:

1. the target is checked before any work (:func:`check_output_path`): a path
   that exists must be a regular file (a device, a folder, a socket or a pipe is
   refused: replacing ``/dev/null`` with a regular file, as a plain rename would,
   breaks the machine), a new path must lie in an existing folder that can be
   written;
2. the content is written to a unique temporary file in the target's own folder
   (:func:`tempfile.mkstemp`, a hidden ``.<name>.<random>.tmp``, so concurrent
   writers never share a temp file and the final rename stays on one file
   system), flushed and ``fsync``-ed;
3. :func:`os.replace` puts it in place atomically (readers see the old file or
   the new one, never a half-written one); the replaced file's permission bits
   are kept, a new file gets the umask's;
4. on any error, and on SIGINT / SIGTERM while the block runs, the temporary file
   is removed; errors reach the caller as :class:`OutputError` with one line that
   names the file and the cause (a full disk, a missing folder, no permission).

A symbolic link as the target is replaced by the file (the file it pointed to
is left alone), as ``mv`` and most editors do.
"""

from __future__ import annotations

import atexit
import contextlib
import errno
import os
import signal
import stat
import tempfile
import threading
from pathlib import Path
from typing import IO, Any, Iterator

from .bspline import CurveError

__all__ = ["OutputError", "check_output_path", "atomic_output", "write_text", "write_bytes", "error_reason"]

#: The modes of :func:`atomic_output`.
MODES = ("w", "wb", "path")

_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM") if hasattr(signal, name))


class OutputError(CurveError):
    """An output file that cannot be written (the message names it and the reason)."""


def error_reason(err: OSError) -> str:
    """The cause of a failed write in a few words ("the disk is full", "permission denied", ...).

    Examples
    --------
    >>> import errno
    >>> error_reason(OSError(errno.ENOSPC, "No space left on device"))
    'the disk is full'
    """
    if err.errno == errno.ENOSPC:
        return "the disk is full"
    if err.errno == errno.EDQUOT:
        return "the disk quota is exceeded"
    if err.errno == errno.EFBIG:
        return "the file is larger than this system allows (a file size limit)"
    if err.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    if err.errno == errno.EROFS:
        return "the file system is read-only"
    return err.strerror or str(err)


def check_output_path(path: str | os.PathLike) -> Path:
    """The output path, checked: a regular file to replace or a new name in a writable folder.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    OutputError
        For an empty name, a name ending in a path separator, a folder, a
        device or another special file, a missing or unwritable folder.

    Examples
    --------
    >>> check_output_path("/dev/null")
    Traceback (most recent call last):
    ...
    sketchwb_core.atomic_write.OutputError: cannot write /dev/null: it is not a regular file (a device, pipe or socket); sketchwb replaces only regular files
    """
    text = os.fsdecode(os.fspath(path))
    if not text.strip():
        raise OutputError("the output file name is empty")
    p = Path(text)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except OSError as err:
        raise OutputError(f"cannot write {p}: {error_reason(err)}") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputError(f"cannot write {p}: it is a folder (give a file name)")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise OutputError(f"cannot write {p}: it is not a regular file (a device, pipe or socket); "
                          "sketchwb replaces only regular files")
    if text.endswith(("/", os.sep)):
        raise OutputError(f"cannot write {text}: the name ends in '/', a folder (give a file name)")
    folder = _folder(p)
    if not folder.exists():
        raise OutputError(f"cannot write {p}: the folder {folder} does not exist")
    if not folder.is_dir():
        raise OutputError(f"cannot write {p}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {p}: the folder {folder} is not writable")
    return p


def _folder(p: Path) -> Path:
    return p.parent if str(p.parent) else Path(".")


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
    """Remove the temp files of running blocks when a signal ends the process.

    The handlers are installed while the main thread has a block running
    (from its first temp file to its last), over the action the program had:
    a signal the process ignores stays ignored, any other handler is called
    by ours.  A signal whose previous handler is a Python function (SIGINT's
    :class:`KeyboardInterrupt`) is passed on to it: the exception unwinds the
    blocks, whose ``finally`` removes their temp files.  A signal whose default action kills the process (SIGTERM) first
    removes every pending temp file, then kills the process with the default
    action, so the exit status says which signal ended it.  Temp files of
    blocks still running when the interpreter exits (daemon threads) are
    removed at exit; a forked child starts with none of its parent's and
    with the previous handlers (a worker process killed by SIGTERM dies at once).
    """

    lock = threading.Lock()
    pending: dict[str, int] = {}  # temp file -> the process that made it
    installed = False
    previous: dict[int, Any] = {}

    @classmethod
    def add(cls, name: str) -> None:
        with cls.lock:
            cls.pending[name] = os.getpid()
            if not cls.installed and threading.current_thread() is threading.main_thread():
                cls._install()

    @classmethod
    def _install(cls) -> None:
        for sig in _SIGNALS:
            try:
                current = signal.getsignal(sig)
                if current is signal.SIG_IGN or current is None:
                    continue
                cls.previous[sig] = signal.signal(sig, cls.handle)
            except (ValueError, OSError):  # pragma: no cover - not the main interpreter
                continue
        cls.installed = True

    @classmethod
    def remove(cls, name: str) -> None:
        with cls.lock:
            cls.pending.pop(name, None)
            if not cls.pending and cls.installed and threading.current_thread() is threading.main_thread():
                cls._restore()

    @classmethod
    def _restore(cls) -> None:
        """The previous handlers back (a host such as FreeCAD keeps its own signal handling between writes)."""
        for sig, prev in cls.previous.items():
            with contextlib.suppress(ValueError, OSError, TypeError):
                signal.signal(sig, prev)
        cls.previous = {}
        cls.installed = False

    @classmethod
    def remove_all(cls) -> None:
        """Delete this process's pending temp files (without the lock: a signal may arrive while it is held).

        A forked child inherits the table; the files are its parent's, not its own.
        """
        me = os.getpid()
        for name, pid in list(cls.pending.items()):
            if pid == me:
                with contextlib.suppress(OSError):
                    os.unlink(name)

    @classmethod
    def handle(cls, signum: int, frame: Any) -> None:
        prev = cls.previous.get(signum, signal.SIG_DFL)
        if callable(prev):
            prev(signum, frame)
            return
        cls.remove_all()
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)

    @classmethod
    def forget(cls) -> None:
        """In a forked child: a fresh lock (another thread may have held it at the fork), none of the
        parent's files, and the signals' previous handlers back until the child writes a file itself."""
        cls.lock = threading.Lock()
        cls.pending = {}
        if cls.installed:
            cls._restore()


atexit.register(_SignalCleanup.remove_all)
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_SignalCleanup.forget)


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM held back in this thread (so a temp file is never created unregistered)."""
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    except (AttributeError, OSError, ValueError):  # pragma: no cover - not POSIX
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _temp_file(target: Path) -> tuple[int, str]:
    """A new unique temp file beside ``target``, registered for removal on a signal."""
    name = target.name[:100]  # the random part and '.tmp' must fit in the file-name limit
    with _signals_blocked():
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=_folder(target))
        except OSError as err:
            raise OutputError(f"cannot write {target}: {error_reason(err)}") from None
        _SignalCleanup.add(tmp)
    return fd, tmp


def _fsync_folder(folder: Path) -> None:
    """Make the rename durable (best effort: not every system can open a folder)."""
    with contextlib.suppress(OSError, AttributeError):
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _is_output_error(err: OSError, tmp: str, target: Path) -> bool:
    """Whether ``err`` came from writing the output (not from other files the block touches)."""
    names = {err.filename, getattr(err, "filename2", None)} - {None}
    return not names or bool(names & {tmp, str(target), os.fspath(target)})


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "w", encoding: str | None = "utf-8") -> Iterator[Any]:
    """Write a file safely (module doc); yields an open file object.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (checked by :func:`check_output_path`).
    mode : {"w", "wb", "path"}
        ``"w"`` yields a text file, ``"wb"`` a binary one.  For writers that
        need a file *name* (OpenCASCADE's STEP writer), ``"path"`` yields the
        temporary file's name (a ``str``, ending in ``.tmp``), which the block
        writes itself.
    encoding : str, optional
        The text encoding of mode ``"w"``.

    Raises
    ------
    OutputError
        The target is refused, or writing fails (the message names the file
        and the reason: "the disk is full", "permission denied", ...).  An
        exception raised by the block itself passes through unchanged; either
        way the target is left as it was and the temp file is removed.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> with atomic_output(os.path.join(d, "out.json")) as f:
    ...     _ = f.write("{}")
    >>> sorted(os.listdir(d))
    ['out.json']
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    target = check_output_path(path)
    fd, tmp = _temp_file(target)
    placed = False
    try:
        try:
            if mode == "path":
                os.close(fd)
                yield tmp
                with open(tmp, "rb+") as fh:
                    os.fsync(fh.fileno())
            else:
                yield from _write_through(fd, mode, encoding)
            os.chmod(tmp, _mode_for(target))  # mkstemp's 0600 would hide the file from others
            if os.path.lexists(target):  # it may have become a special file meanwhile
                check_output_path(target)
            os.replace(tmp, target)
            placed = True
        except OSError as err:
            if not _is_output_error(err, tmp, target):
                raise
            raise OutputError(f"cannot write {target}: {error_reason(err)}") from None
    finally:
        _SignalCleanup.remove(tmp)
        if not placed:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    _fsync_folder(_folder(target))


def _write_through(fd: int, mode: str, encoding: str | None) -> Iterator[IO]:
    """Yield the open temp file; on success flush, ``fsync`` and close it, on failure just close it."""
    binary = "b" in mode
    fh = os.fdopen(fd, "wb" if binary else "w", encoding=None if binary else encoding)
    try:
        yield fh
        fh.flush()
        os.fsync(fh.fileno())
    except BaseException:
        with contextlib.suppress(OSError):  # the buffer's rest would fail the same way; the file goes anyway
            fh.close()
        raise
    fh.close()


def write_text(path: str | os.PathLike, text: str) -> None:
    """:func:`atomic_output` for a whole text."""
    with atomic_output(path) as f:
        f.write(text)


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """:func:`atomic_output` for whole bytes."""
    with atomic_output(path, "wb") as f:
        f.write(data)
