"""Writing an output without losing anything: checked first, written whole, kept as it was.

Rules every output of Eigenmotion follows (databases, capture JSON, BVH, .blend):

* **Checked before the work.** :func:`check_output` refuses, before any
  filming or capturing, a path that is a folder, in a folder that does not
  exist or is read-only, the same file as one of the command's inputs (the
  database, the video, the plate, the opened .blend), a read-only file, or an
  existing file of another kind (``--json`` never replaces a database).
* **Written whole or not at all.** :func:`replacing` hands out a temporary
  file ``.NAME.PID.tmp`` beside the target and renames it over the target
  only when the writer finished; a failure removes it.
* **The target stays what it was.** A symbolic link keeps pointing at its
  target, which is the file updated; an existing file keeps its permission
  bits (a 0600 database stays 0600); a new file gets the umask's.
* **No leftovers.** Temporary files of a writer that crashed are removed by
  the next write of the same target, once their process is gone.
"""

import contextlib
import json
import os
import pathlib
import stat

from .errors import InputError
from .writer_lock import target_of

__all__ = ["FileKind", "CAPTURE_JSON", "BVH_FILE", "BLEND_FILE", "check_output", "replacing",
           "write_text", "remove_stale_temps", "same_file", "marked_read_only"]


class FileKind:
    """A kind of file an output may replace: ``name`` for messages, ``sniff(path) -> bool``."""

    def __init__(self, name, sniff):
        self.name = name
        self.sniff = sniff


def _head(path, n=64):
    try:
        with open(path, "rb") as fh:
            return fh.read(n)
    except OSError:
        return b""


def _is_capture_json(path):
    if path.stat().st_size > 512 << 20:
        return False
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    return isinstance(doc, dict) and {"video", "fps", "segments"} <= set(doc)


CAPTURE_JSON = FileKind("a capture JSON file", _is_capture_json)
BVH_FILE = FileKind("a BVH file", lambda p: _head(p).lstrip(b"\xef\xbb\xbf \t\r\n")
                    .startswith(b"HIERARCHY"))
# Blender writes .blend files plain, gzip- or zstd-compressed.
BLEND_FILE = FileKind("a .blend file", lambda p: _head(p).startswith(
    (b"BLENDER", b"\x1f\x8b", b"\x28\xb5\x2f\xfd")))


def same_file(a, b):
    """True when paths ``a`` and ``b`` name one file (links and hard links followed)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return target_of(a) == target_of(b)


def marked_read_only(path):
    """True when ``path`` (a file or folder) may not be written: by its mode bits, not only
    ``os.access`` (root may write anything, but a file the user marked read-only is a
    decision the tool honours)."""
    mode = path.stat().st_mode
    return not mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH) or not os.access(path, os.W_OK)


def check_output(path, what, kind, inputs=()):
    """Refuse an output path before any work is done.

    Parameters
    ----------
    path : str or pathlib.Path
    what : str
        The option, for messages (``"--json"``).
    kind : FileKind
        What an existing file there must be to be replaced.
    inputs : iterable of (str, path)
        (role, path) of what the command reads, e.g. ``("database", db)``.

    Returns
    -------
    pathlib.Path
        The file that will be written (links followed).

    Raises
    ------
    InputError
        Naming the problem.
    """
    given = str(path)
    if not given:
        raise InputError(f"{what} needs a file name")
    path = pathlib.Path(given)
    if path.is_dir():
        raise InputError(f"{what} {given!r} is a folder: give a file name in it")
    target = target_of(path)
    _check_folder(target.parent, what, given)
    for role, source in inputs:
        if source and pathlib.Path(source).exists() and same_file(target, source):
            raise InputError(f"{what} {given!r} is the {role} this command reads; "
                             f"write it to another file")
    if target.exists():
        if not target.is_file():
            raise InputError(f"{what} {given!r} is not a regular file; not replaced")
        if not kind.sniff(target):
            raise InputError(f"{what} {given!r} exists and is not {kind.name}; not replaced "
                             f"(remove it or choose another name)")
        if marked_read_only(target):
            raise InputError(f"{what} {given!r} is read-only; not replaced")
    return target


def _check_folder(folder, what, given):
    if not folder.is_dir():
        raise InputError(f"cannot write {what} {given!r}: folder {str(folder)!r} does not exist")
    if marked_read_only(folder):
        raise InputError(f"cannot write {what} {given!r}: folder {str(folder)!r} is read-only")


def _pid_alive(pid):
    if pid == os.getpid():
        return True
    if os.name == "nt":  # pragma: no cover - Windows only
        import ctypes

        kernel = ctypes.windll.kernel32
        handle = kernel.OpenProcess(0x1000, False, pid)  # PROCESS_QUERY_LIMITED_INFORMATION
        if not handle:
            return False
        code = ctypes.c_ulong()
        kernel.GetExitCodeProcess(handle, ctypes.byref(code))
        kernel.CloseHandle(handle)
        return code.value == 259  # STILL_ACTIVE
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temps(target):
    """Remove ``.NAME.PID.tmp`` (and its SQLite ``-journal``) beside ``target`` whose
    process is gone; returns the paths removed."""
    target = pathlib.Path(target)
    removed = []
    prefix = f".{target.name}."
    for leftover in target.parent.glob(f".{_glob_escape(target.name)}.*.tmp*"):
        middle, _, tail = leftover.name[len(prefix):].partition(".tmp")
        if not middle.isdigit() or tail not in ("", "-journal", "-wal", "-shm"):
            continue
        if _pid_alive(int(middle)):
            continue
        with contextlib.suppress(FileNotFoundError):
            leftover.unlink()
            removed.append(leftover)
    return removed


def _glob_escape(name):
    return "".join(f"[{c}]" if c in "*?[]" else c for c in name)


def _discard(tmp):
    for suffix in ("", "-journal", "-wal", "-shm"):
        pathlib.Path(f"{tmp}{suffix}").unlink(missing_ok=True)


@contextlib.contextmanager
def replacing(path):
    """``with replacing(path) as tmp:`` write ``tmp``; on success it replaces ``path``.

    The target is the file a link names; an existing file's permission bits
    are kept; the data is flushed to disk before the rename. An exception in
    the block (or in the rename) removes ``tmp`` and leaves ``path`` as it was.
    """
    target = target_of(path)
    remove_stale_temps(target)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    _discard(tmp)
    mode = stat.S_IMODE(target.stat().st_mode) if target.exists() else None
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        if mode is not None:
            os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        _discard(tmp)
        raise


def write_text(path, text):
    """Write ``text`` (UTF-8) to ``path`` through :func:`replacing`; a new file's mode
    follows the umask. Returns the target path."""
    with replacing(path) as tmp:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
    return target_of(path)
