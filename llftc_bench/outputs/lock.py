"""One writer per run folder: an exclusive ``fcntl.flock`` on ``<run folder>/run.lock``.

A run (fresh or resumed) holds the lock from before it reads its folder for the last time
until it exits. A second run or resume into the folder while the lock is held is refused
(:class:`FolderBusy`, naming the holder's pid, which the holder writes into the file once it
has the lock). The kernel releases a flock when the process holding it dies, however it
dies (SIGKILL included), so a killed run never leaves its folder stuck: the next resume
gets the lock. The lock file itself stays in the folder (deleting a lock file that another
process may be opening would let two processes lock two different files); ``--overwrite``
leaves it too. flock works across processes of one machine; on a network filesystem it
is only as good as that filesystem's lock support (NFSv4 and Lustre map it to their own
locks; some FUSE filesystems ignore it).
"""
from __future__ import annotations

import fcntl
import os
from pathlib import Path

LOCK = "run.lock"


class FolderBusy(RuntimeError):
    """Another live process holds the run folder's lock; the message names it and the fix."""


class RunLock:
    """The lock of ``run_dir``: :meth:`acquire`, then :meth:`claim` to record this process's
    pid; released by :meth:`release` or when the process exits."""

    def __init__(self, run_dir: Path | str):
        self.path = Path(run_dir) / LOCK
        self.fd: int | None = None

    def holder(self) -> str:
        """The pid recorded in the lock file ('' when none)."""
        try:
            return self.path.read_text().strip()[:20]
        except OSError:
            return ""

    def acquire(self) -> None:
        """Take the lock without waiting; :class:`FolderBusy` when a live process holds it.
        Writes nothing into the file (an existing lock file keeps its bytes)."""
        if self.fd is not None:
            return
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)  # O_CLOEXEC: children do not inherit it
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            pid = self.holder()
            raise FolderBusy(f"{self.path.parent} is in use by another live run ({'pid ' + pid if pid else 'pid unknown'}"
                             f", holding {self.path}); one run writes a run folder at a time. Fix: wait until "
                             "it ends (or stop it: Ctrl-C or SIGTERM saves a checkpoint), then resume") from None
        self.fd = fd

    def claim(self) -> None:
        """Record this process's pid in the held lock file (call once the run goes ahead)."""
        assert self.fd is not None, "claim() before acquire()"
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, f"{os.getpid()}\n".encode(), 0)

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the last descriptor releases the flock
            self.fd = None
