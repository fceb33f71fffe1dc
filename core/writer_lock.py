"""One writer of a file at a time, on Linux, macOS and Windows.

A writer (``add-footage``, ``remove-footage``, ``build --out``, the panel's
operators) reads a database, changes it and renames a new file over it. Two at
once would each write what they read plus their own change, and the second
rename would silently drop the first one's. So every writer holds the file's
lock from before it reads until after it renames; readers (capture, ``info``)
take no lock: the rename is atomic, so they see the old file or the new one.

The lock is an operating-system lock on a small file beside the target,
``.NAME.lock`` (``flock`` on POSIX, ``msvcrt.locking`` on Windows), not the
existence of a file: the system drops it when its process ends however it
ends (``kill -9`` included), so a crash never leaves a database locked. The
holder removes the file as it releases; a waiter that then holds the lock of
the removed file sees that the name now gives another file and takes that
one's lock instead, so two writers never both hold "the" lock. (A crashed
writer's lock file stays, unlocked, until the next writer removes it.) The
target is the file a symbolic link names, so a link and its target share one
lock.
"""

import contextlib
import os
import pathlib
import time

from .errors import DatabaseError
from .jobs import Progress, drive

__all__ = ["DEFAULT_WAIT", "WriterLock", "iter_writer_lock", "writer_lock", "target_of"]

DEFAULT_WAIT = 120.0
_POLL = 0.1
_LOCK_OFFSET = 1 << 20  # Windows locks a byte far past the PID text, which stays readable

if os.name == "nt":  # pragma: no cover - exercised on Windows only
    import msvcrt

    def _try_lock(fd):
        os.lseek(fd, _LOCK_OFFSET, os.SEEK_SET)
        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True

    def _unlock(fd):
        os.lseek(fd, _LOCK_OFFSET, os.SEEK_SET)
        msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)
else:
    import fcntl

    def _try_lock(fd):
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        return True

    def _unlock(fd):
        fcntl.flock(fd, fcntl.LOCK_UN)


def _still_named(fd, path):
    """Whether the open file ``fd`` is still the one ``path`` names."""
    try:
        named = os.stat(path)
    except FileNotFoundError:
        return False
    held = os.fstat(fd)
    return (held.st_dev, held.st_ino) == (named.st_dev, named.st_ino)


def target_of(path):
    """The file ``path`` names once symbolic links are followed (where writes must go)."""
    return pathlib.Path(os.path.realpath(os.fspath(path)))


class WriterLock:
    """The writer lock of one file.

    Parameters
    ----------
    path : str or pathlib.Path
        The file to be written (it need not exist yet); links are followed.

    Attributes
    ----------
    lock_path : pathlib.Path
        ``.NAME.lock`` beside the target.
    """

    def __init__(self, path):
        self.target = target_of(path)
        self.lock_path = self.target.with_name(f".{self.target.name}.lock")
        self._fd = None

    @property
    def held(self):
        return self._fd is not None

    def try_acquire(self):
        """Take the lock if nobody holds it; True when taken. Writes this process's PID."""
        if self.held:
            return True
        try:
            fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise DatabaseError(f"{self.target}: cannot lock it for writing "
                                f"({exc.strerror or exc})") from exc
        if not _try_lock(fd):
            os.close(fd)
            return False
        if not _still_named(fd, self.lock_path):
            # The holder we waited for removed the file on release: this lock is on a file
            # nobody else can find. Take the lock of the file the name now gives.
            _unlock(fd)
            os.close(fd)
            return self.try_acquire()
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)   # (Windows left the position at the locked byte)
        os.write(fd, str(os.getpid()).encode())
        self._fd = fd
        return True

    def holder(self):
        """The PID text the current holder wrote ("" when unknown)."""
        try:
            return self.lock_path.read_text(errors="replace").strip()[:20]
        except OSError:
            return ""

    def release(self):
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            # Removed while still held, so that no writer leaves a file behind; a waiter
            # that locked the removed file notices (_still_named) and tries again.
            with contextlib.suppress(OSError):   # Windows keeps an open file: it stays
                os.unlink(self.lock_path)
            _unlock(fd)
        finally:
            os.close(fd)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def iter_writer_lock(path, wait=DEFAULT_WAIT):
    """Take ``path``'s writer lock, waiting up to ``wait`` seconds for another writer.

    A job step: yields a :class:`~.jobs.Progress` saying who it waits for (so a
    panel shows it and can cancel), returns the held :class:`WriterLock`.

    Raises
    ------
    DatabaseError
        Still held by another process after ``wait`` seconds; nothing was written.
    """
    lock = WriterLock(path)
    started = time.monotonic()
    while not lock.try_acquire():
        who = lock.holder()
        who = f"process {who}" if who else "another process"
        waited = time.monotonic() - started
        if waited >= wait:
            raise DatabaseError(f"{lock.target} is being written by {who}; gave up after "
                                f"waiting {float(wait):g} s, nothing was written (try again "
                                f"when it finishes, or give a longer --wait)")
        # A step every poll, so a modal operator stays responsive and can be cancelled.
        yield Progress(waited, wait, f"waiting for {who} to finish writing {lock.target} "
                                     f"(up to {float(wait):g} s)")
        time.sleep(_POLL)
    return lock


def writer_lock(path, wait=DEFAULT_WAIT, on_wait=None):
    """:func:`iter_writer_lock` run to the end; ``on_wait(message)`` is told each new message."""
    told = set()

    def tell(step):
        if on_wait is not None and step.message not in told:
            told.add(step.message)
            on_wait(step.message)
    return drive(iter_writer_lock(path, wait), tell)
