"""Water Linked DVL A50 / A125 over TCP (the DVL's JSON API, port 16171): a pure parser and an asyncio client.

The protocol, as Water Linked documents it (docs.waterlinked.com/dvl/dvl-json-protocol, json_v3.1
and v3.2): one JSON object a line ("\\r\\n"), of ``type``
- ``velocity``: ``vx, vy, vz`` (m/s, in the DVL's frame: x forward, y right, z down when mounted
  as shipped), ``fom`` (figure of merit, m/s: the velocity's expected error), ``covariance``
  (3x3, (m/s)^2), ``altitude`` (m), ``transducers`` (four beams with ``beam_valid``),
  ``velocity_valid`` (bottom lock), ``status`` (bit 0: high temperature), ``time`` (ms since the
  last report), ``time_of_validity`` / ``time_of_transmission`` (Unix time, microseconds);
- ``position_local``: the DVL's own dead reckoning, ``ts`` (s), ``x, y, z`` (m), ``std`` (m),
  ``roll, pitch, yaw`` (deg), ``status``;
- ``response``: the answer to a command, ``response_to``, ``success``, ``error_message``,
  ``result``.
Commands are JSON lines too: ``{"command": "reset_dead_reckoning"}``, ``get_config``,
``set_config`` with ``parameters``, ``calibrate_gyro``, ``trigger_ping``.

:class:`DvlParser` takes bytes as they come and returns the reports in them; a line that is not
JSON, not an object, of an unknown type, or missing or mistyping a field is counted in
``counters["bad"]`` with the reason kept in ``last_error`` (naming the field), never raised.
:class:`DvlClient` keeps a TCP connection to the DVL (reconnecting with a back-off), hands every
report to a callback with its arrival time, and sends commands.
"""

from __future__ import annotations

import asyncio
import json
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from drivers.background import os_reason, stop_task
from drivers.lines import LineParser

LOG = logging.getLogger(__name__)

PORT = 16171
MAX_LINE = 65536  # longer than any report: a stream without line ends is dropped, not buffered for ever
COMMANDS = frozenset({"reset_dead_reckoning", "get_config", "set_config", "calibrate_gyro", "trigger_ping"})


class DvlError(ValueError):
    """A line that is not a report of the DVL's JSON API (the message names what is wrong)."""


@dataclass(frozen=True)
class DvlVelocity:
    time_of_validity_s: float  # Unix time of the ping's centre (s)
    time_of_transmission_s: float  # ... of the report leaving the DVL (s)
    vx: float  # m/s, DVL frame
    vy: float
    vz: float
    fom: float  # figure of merit (m/s)
    valid: bool  # bottom lock: the velocity is measured
    altitude_m: float
    covariance: tuple[tuple[float, float, float], ...] | None
    beams_valid: int  # of the four transducers
    status: int


@dataclass(frozen=True)
class DvlDeadReckoning:
    ts_s: float
    x_m: float
    y_m: float
    z_m: float
    std_m: float
    roll_deg: float
    pitch_deg: float
    yaw_deg: float
    status: int


@dataclass(frozen=True)
class DvlResponse:
    response_to: str
    success: bool
    error_message: str
    result: Any


def _num(d: dict, key: str, where: str) -> float:
    if key not in d:
        raise DvlError(f"{where}: field {key!r} missing")
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise DvlError(f"{where}: field {key!r} is not a finite number ({v!r})")
    return float(v)


def _bool(d: dict, key: str, where: str) -> bool:
    v = d.get(key)
    if not isinstance(v, bool):
        raise DvlError(f"{where}: field {key!r} is not true/false ({v!r})")
    return v


def parse_report(obj: Any) -> DvlVelocity | DvlDeadReckoning | DvlResponse:
    """One decoded JSON object as a report; DvlError naming what is wrong."""
    if not isinstance(obj, dict):
        raise DvlError(f"expected a JSON object, got {type(obj).__name__}")
    kind = obj.get("type")
    if kind == "velocity":
        w = "velocity report"
        cov = obj.get("covariance")
        covariance = None
        if cov is not None:
            if not (isinstance(cov, list) and len(cov) == 3 and all(isinstance(r, list) and len(r) == 3 for r in cov)):
                raise DvlError(f"{w}: field 'covariance' is not a 3x3 matrix")
            covariance = tuple(tuple(_num({"c": c}, "c", f"{w} covariance") for c in row) for row in cov)
        beams = obj.get("transducers", [])
        if not isinstance(beams, list):
            raise DvlError(f"{w}: field 'transducers' is not a list")
        return DvlVelocity(
            _num(obj, "time_of_validity", w) * 1e-6,
            _num(obj, "time_of_transmission", w) * 1e-6,
            _num(obj, "vx", w),
            _num(obj, "vy", w),
            _num(obj, "vz", w),
            _num(obj, "fom", w),
            _bool(obj, "velocity_valid", w),
            _num(obj, "altitude", w),
            covariance,
            sum(1 for b in beams if isinstance(b, dict) and b.get("beam_valid") is True),
            int(_num(obj, "status", w)),
        )
    if kind == "position_local":
        w = "dead-reckoning report"
        return DvlDeadReckoning(
            *(_num(obj, k, w) for k in ("ts", "x", "y", "z", "std", "roll", "pitch", "yaw")),
            int(_num(obj, "status", w)),
        )
    if kind == "response":
        w = "command response"
        to, msg = obj.get("response_to"), obj.get("error_message", "")
        if not isinstance(to, str) or not isinstance(msg, str):
            raise DvlError(f"{w}: 'response_to' and 'error_message' must be strings")
        return DvlResponse(to, _bool(obj, "success", w), msg, obj.get("result"))
    raise DvlError(f"unknown report type {kind!r}")


class DvlParser(LineParser):
    max_line = MAX_LINE
    too_long = f"a line longer than {MAX_LINE} bytes, dropped"
    _KEYS = {DvlVelocity: "velocity", DvlDeadReckoning: "dead_reckoning", DvlResponse: "responses"}

    def __init__(self):
        super().__init__({"lines": 0, "velocity": 0, "dead_reckoning": 0, "responses": 0})

    def parse_line(self, line: bytes):
        self.counters["lines"] += 1
        try:
            rep = parse_report(json.loads(line))
        except (DvlError, ValueError, RecursionError) as exc:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
            self.bad(str(exc)[:200])
            return None
        self.counters[self._KEYS[type(rep)]] += 1
        return rep


def encode_command(name: str, parameters: dict | None = None) -> bytes:
    """A command line for the DVL (``set_config`` takes ``parameters``)."""
    if name not in COMMANDS:
        raise ValueError(f"DVL command {name!r} unknown (expected one of {', '.join(sorted(COMMANDS))})")
    doc: dict[str, Any] = {"command": name}
    if parameters is not None:
        doc["parameters"] = parameters
    return (json.dumps(doc) + "\n").encode()


class DvlClient:
    """Keeps a TCP connection to the DVL; ``on_report(report, arrival_s)`` for every report.

    ``clock`` gives the arrival time (the autopilot's monotonic clock). A lost connection is
    retried after ``retry_s`` doubling up to ``retry_max_s``; ``connected`` says whether one is up."""

    def __init__(
        self,
        host: str,
        port: int = PORT,
        on_report: Callable[[Any, float], None] = lambda r, t: None,
        clock: Callable[[], float] | None = None,
        retry_s: float = 0.5,
        retry_max_s: float = 5.0,
    ):
        self.host, self.port = host, port
        self.on_report = on_report
        self.clock = clock or (lambda: asyncio.get_running_loop().time())
        self.retry_s, self.retry_max_s = retry_s, retry_max_s
        self.parser = DvlParser()
        self.connected = False
        self.last_error = ""  # why the last connection attempt failed or the connection was lost
        self.counters = {"connects": 0, "disconnects": 0}
        self._writer: asyncio.StreamWriter | None = None
        self._task: asyncio.Task | None = None

    async def start(self) -> None:
        self._task = asyncio.create_task(self._run(), name="dvl")

    async def close(self) -> None:
        await stop_task(self._task)
        self._task = None
        self._drop()

    def send(self, name: str, parameters: dict | None = None) -> bool:
        """Send a command; False when not connected."""
        line = encode_command(name, parameters)
        if self._writer is None or self._writer.is_closing():
            return False
        self._writer.write(line)
        return True

    async def _run(self) -> None:
        delay = self.retry_s
        while True:
            try:
                reader, self._writer = await asyncio.open_connection(self.host, self.port)
            except OSError as exc:
                self.last_error = os_reason(exc)
                LOG.debug("dvl: %s:%d not reachable (%s), again in %.1f s", self.host, self.port, exc, delay)
                await asyncio.sleep(delay)
                delay = min(delay * 2.0, self.retry_max_s)
                continue
            self.connected, delay, self.last_error = True, self.retry_s, ""
            self.counters["connects"] += 1
            LOG.info("dvl: connected to %s:%d", self.host, self.port)
            try:
                while data := await reader.read(4096):
                    now = self.clock()
                    for rep in self.parser.feed(data):
                        self.on_report(rep, now)
            except (OSError, asyncio.IncompleteReadError) as exc:
                self.last_error = f"connection lost ({os_reason(exc) if isinstance(exc, OSError) else exc})"
                LOG.warning("dvl: connection lost (%s)", exc)
            self._drop()
            self.counters["disconnects"] += 1
            await asyncio.sleep(delay)

    def _drop(self) -> None:
        self.connected = False
        if self._writer is not None:
            self._writer.close()
            self._writer = None
