"""Control log at loop rate: CSV with a header, and the same as a DataFlash log with the
vehicle's events (runtime.dataflash), rotated by size so a long mission can't fill the disk.

Files ``control_YYYYmmdd_HHMMSS_NNN.csv`` and ``.bin`` in the log directory; a new file every
``max_bytes``; only the newest ``keep`` of each are kept. A write that fails (disk full,
directory gone) turns logging off with one log line instead of stopping the control loop; it
retries every ``retry_s``.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from autopilot.config import Params
from autopilot.core.guidance.path import FILLET, PIVOT
from autopilot.core.vehicle.record import COLUMNS, TickRecord, format_row
from autopilot.runtime.dataflash import DataFlashLog
from autopilot.runtime.rotating import RotatingFile

LOG = logging.getLogger(__name__)

# The columns are core.vehicle.record.TickRecord's, by name (docs/architecture.md lists them with their
# units); the corner path itself goes to corner_path_*.csv beside this log.


class ControlLog:
    """``state()`` gives the parameters and the mode a new DataFlash file starts with;
    ``clock()`` the control clock its preamble is stamped with."""

    def __init__(
        self,
        directory: str | Path,
        max_bytes: int = 20 << 20,
        keep: int = 10,
        retry_s: float = 30.0,
        state: Callable[[], tuple[Params, int]] = lambda: (Params(), 0),
        clock: Callable[[], float] = time.monotonic,
    ):
        self.file = RotatingFile(
            directory, "control", "csv", max_bytes, keep, header=",".join(COLUMNS) + "\n", retry_s=retry_s
        )
        self.dataflash = DataFlashLog(directory, max_bytes, keep, state, clock, retry_s)

    @property
    def counters(self) -> dict:
        c = self.file.counters
        return {"rows": c["records"], "dropped": c["dropped"], "files": c["files"]}

    @property
    def paths(self) -> tuple[Path | None, Path | None]:
        """The files being written (CSV, DataFlash)."""
        return self.file.path, self.dataflash.file.path

    def problem(self) -> str:
        """Why the control log could not be written now ("": it could), the logging pre-arm check's."""
        return self.file.problem() or self.dataflash.file.problem()

    def write(self, rec: TickRecord) -> None:
        self.file.write(format_row(rec) + "\n")
        self.dataflash.write(rec)

    def event(self, t: float, ev) -> None:
        """A vehicle event (core.vehicle.events.Event) at control time ``t``: the DataFlash log's."""
        self.dataflash.event(t, ev)

    def param(self, t: float, name: str, value: float) -> None:
        self.dataflash.param(t, name, value)

    def close(self) -> None:
        self.file.close()
        self.dataflash.close()


class CornerPathLog:
    """Each new corner path the guidance flies (legs started, or their parameters changed): one
    log line, and its points (north, east m) in ``corner_path_YYYYmmdd_HHMMSS.csv`` beside the
    control log. A file that cannot be written is said in that line; control goes on."""

    def __init__(self, directory: str | Path):
        self.dir = Path(directory)
        self._logged = None  # the core.guidance.path.Corners last logged

    def update(self, guidance) -> None:
        c = guidance.corners
        if c is self._logged:
            return
        self._logged = c
        if c is None:
            return
        arcs, pivots = c.kind == FILLET, c.kind == PIVOT
        name = self.dir / time.strftime("corner_path_%Y%m%d_%H%M%S.csv")
        try:
            np.savetxt(name, guidance.planned_path(), fmt="%.3f", delimiter=",", header="north_m,east_m", comments="")
            where_to = str(name)
        except OSError as e:
            where_to = f"not written ({e})"
        LOG.info(
            "corner path: %d arcs (radius %.1f-%.1f m, %.2f-%.2f m/s), %d pivots; points: %s",
            arcs.sum(),
            c.radius[arcs].min(initial=math.inf),
            c.radius[arcs].max(initial=0.0),
            c.speed[arcs].min(initial=math.inf),
            c.speed[arcs].max(initial=0.0),
            pivots.sum(),
            where_to,
        )
