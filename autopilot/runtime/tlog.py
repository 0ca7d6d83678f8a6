"""Telemetry log (.tlog) of the GCS link: what MAVProxy, QGroundControl and mavlogdump read.

The format is pymavlink's: each record is an 8-byte big-endian timestamp (microseconds since
the Unix epoch) followed by one raw MAVLink frame, in and out alike. Failures pause logging
(never the vehicle); files rotate at ``max_bytes``, keeping the newest ``keep``.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path

from autopilot.runtime.rotating import RotatingFile


class TlogWriter:
    def __init__(self, directory: str | Path, max_bytes: int = 50 << 20, keep: int = 10):
        self.file = RotatingFile(directory, "gcs", "tlog", max_bytes, keep, binary=True)

    def write(self, frame: bytes, unix_time: float | None = None) -> None:
        t = time.time() if unix_time is None else unix_time
        self.file.write(struct.pack(">Q", int(t * 1e6)) + frame)

    def close(self) -> None:
        self.file.close()
