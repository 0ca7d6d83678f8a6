"""A log file that rotates by size, keeps the newest few, and pauses instead of failing.

Files ``PREFIX_YYYYmmdd_HHMMSS_NNN.SUFFIX`` in one directory; a new file once ``max_bytes``
are written; only the newest ``keep`` stay. A write that fails (disk full, directory gone)
logs one error, drops the record and pauses writing for ``retry_s``: a log never stops the
vehicle.
"""

from __future__ import annotations

import logging
import math
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

LOG = logging.getLogger(__name__)


MIN_FREE_BYTES = 16 << 20  # less free than this in the log directory fails the logging pre-arm check


class RotatingFile:
    def __init__(
        self,
        directory: str | Path,
        prefix: str,
        suffix: str,
        max_bytes: int,
        keep: int,
        binary: bool = False,
        header: str | bytes | Callable[[], str | bytes] = "",
        retry_s: float = 30.0,
    ):
        """``header`` opens every file: a constant, or made when the file opens (a DataFlash
        log's formats and current parameters)."""
        self.dir = Path(directory)
        self.prefix, self.suffix, self.binary, self.header = prefix, suffix, binary, header
        self.max_bytes, self.keep, self.retry_s = max_bytes, keep, retry_s
        self._f = None
        self._written = 0
        self._n = 0
        self._paused_until = 0.0
        self.counters = {"records": 0, "dropped": 0, "files": 0}
        self.last_error = ""  # the last write's failure ("" once one succeeds)
        self._checked = (-math.inf, "")  # (when, what) of the last problem() look at the directory

    def _open(self) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        stamp = time.strftime("%Y%m%d_%H%M%S")
        while True:  # never over a file already there: a process restarted within the same second
            self._n += 1
            path = self.dir / f"{self.prefix}_{stamp}_{self._n:03d}.{self.suffix}"
            try:
                self._f = path.open(
                    "xb" if self.binary else "x", buffering=1 << 16, **({} if self.binary else {"encoding": "ascii"})
                )
                break
            except FileExistsError:
                continue
        self._written = 0
        self.counters["files"] += 1
        header = self.header() if callable(self.header) else self.header
        if header:
            self._f.write(header)
        old = sorted(self.dir.glob(f"{self.prefix}_*.{self.suffix}"))
        for p in old[: max(0, len(old) - self.keep)]:
            try:
                p.unlink()
            except OSError:
                pass

    @property
    def path(self) -> Path | None:
        """The file being written (None between files)."""
        return None if self._f is None else Path(self._f.name)

    def write(self, record) -> bool:
        """Append ``record`` (bytes or str); False when it was dropped."""
        now = time.monotonic()
        if now < self._paused_until:
            self.counters["dropped"] += 1
            return False
        try:
            if self._f is None or self._written > self.max_bytes:
                self.close()
                self._open()
            self._f.write(record)
            self._written += len(record)
            self.counters["records"] += 1
            self.last_error = ""
            return True
        except OSError as exc:
            self.last_error = exc.strerror or str(exc)
            self.counters["dropped"] += 1
            self._paused_until = now + self.retry_s
            LOG.error("%s log: write failed (%s); paused %g s, control goes on", self.prefix, exc, self.retry_s)
            self._f = None
            return False

    def problem(self) -> str:
        """Why records would not be written now ("": they would): the last write failed, or the
        directory cannot be made, is not writable or has less than MIN_FREE_BYTES free. The
        directory is looked at once a second at most (a pre-arm check runs every tick)."""
        if self.last_error:
            return f"writing {self.dir} failed ({self.last_error})"
        now = time.monotonic()
        if now - self._checked[0] < 1.0:
            return self._checked[1]
        why = ""
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
            if not os.access(self.dir, os.W_OK):
                why = f"{self.dir} is not writable"
            elif (free := shutil.disk_usage(self.dir).free) < MIN_FREE_BYTES:
                why = f"only {free / 1e6:.1f} MB free in {self.dir}"
        except OSError as exc:
            why = f"cannot make {self.dir} ({exc.strerror or exc})"
        self._checked = (now, why)
        return why

    def close(self) -> None:
        if self._f is not None:
            try:
                self._f.close()
            except OSError:
                pass
            self._f = None
