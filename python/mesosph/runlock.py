"""One process per run folder: an advisory lock on ``RUN/.lock`` for as long as a run writes there.

Two processes writing the same run folder (a second ``mesosph run --resume`` while the first is
still alive, two sweeps pointed at the same folder) interleave their CSV rows and checkpoints. The
:class:`~mesosph.runner.Runner` takes this lock before it touches anything and gives it up when
its run ends; the second process stops at once with a clear error. ``fcntl.flock`` locks belong to
the open file, so a killed process (even with SIGKILL) leaves no stale lock. Where ``fcntl`` is
missing (Windows) there is no lock.
"""

from __future__ import annotations

import os
from pathlib import Path

from .config import CaseError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None


class RunLock:
    """The held lock of one run folder (``release()`` to give it up)."""

    def __init__(self, fh):
        self._fh = fh

    @classmethod
    def acquire(cls, out: Path) -> RunLock:
        """Lock ``out`` (created if missing) or raise :class:`CaseError` naming the holder's pid."""
        out.mkdir(parents=True, exist_ok=True)
        if fcntl is None:  # pragma: no cover
            return cls(None)
        fh = open(out / ".lock", "a+")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "?"
            fh.close()
            raise CaseError(f"{out}: the run folder is in use by another mesosph process (pid {holder}); "
                            "wait for it to end or stop it before running or resuming here") from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        return cls(fh)

    def release(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
