"""Water Linked Underwater GPS (G2, and the Explorer kit): the locator's position from the
topside unit's HTTP JSON API, as position fixes with their uncertainty and measurement time.

The API (Water Linked's published OpenAPI and examples; no authorization):

- ``GET /api/v1/position/global``: the locator's latitude and longitude (``lat``, ``lon``, degrees;
  ``fix_quality``, ``numsats``, ``hdop`` of the topside's own GNSS, -1 or 0 for no data), updated
  at about 4 Hz;
- ``GET /api/v1/position/acoustic/filtered``: the locator relative to the topside (``x``, ``y``,
  ``z`` m), ``std`` (m, the position's accuracy) and ``position_valid``;
- ``PUT /api/v1/external/depth`` with ``{"depth": m, "temp": degC}``: the locator's depth, which
  a Locator-A1 needs from the vehicle: the vehicle's measured depth each poll (the pressure
  sensor's, ``depth`` of :class:`UgpsClient`), else a fixed configured one.

A fix is the global position with the acoustic ``std`` as its sigma; neither response carries a
time, so it is dated ``latency_s`` (the acoustic round trip and the topside's filter, 1-2 s: the
user states it, as a DVL states its own delay) before it was published, and it was published
between the previous poll's answer (which did not have it) and this one's: their midpoint (at
4 Hz polling, taking the arrival would date every fix 0.125 s late on average, 0.12 m at 1 m/s).
A response equal to the last one is the same fix, not a new one. :class:`UgpsProtocol` is the sans-I/O part (h11:
requests out, responses in, fixes out); :class:`UgpsClient` polls it over one keep-alive TCP
connection, each request bounded by ``timeout_s``, reconnecting with a doubling back-off: a
topside that is slow, silent or gone never holds up the control loop (it only reads the fixes).
"""

from __future__ import annotations

import asyncio
import json
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import h11

from drivers.background import os_reason, stop_task

LOG = logging.getLogger(__name__)
GLOBAL_PATH = "/api/v1/position/global"
ACOUSTIC_PATH = "/api/v1/position/acoustic/filtered"
DEPTH_PATH = "/api/v1/external/depth"


@dataclass(frozen=True)
class AcousticFix:
    """A position of the locator: latitude, longitude (deg), sigma (m) and when it was measured
    (the caller's clock, s)."""

    t_s: float
    lat_deg: float
    lon_deg: float
    sigma_m: float


class UgpsError(ValueError):
    """A response that is not what the API documents (the message says what and where)."""


def parse_global(body: bytes) -> tuple[float, float] | None:
    """(lat, lon) from a ``/position/global`` response; None when it has none yet (0, 0: the API's
    "no data", e.g. answered just before the acoustic position the next GET reports valid)."""
    obj = _json(body, GLOBAL_PATH)
    lat, lon = _num(obj, "lat", GLOBAL_PATH), _num(obj, "lon", GLOBAL_PATH)
    if lat == 0.0 and lon == 0.0:
        return None
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise UgpsError(f"{GLOBAL_PATH}: lat {lat:g}, lon {lon:g} is not a position")
    return lat, lon


def parse_acoustic(body: bytes) -> tuple[float, bool]:
    """(std m, position_valid) from a ``/position/acoustic/filtered`` response."""
    obj = _json(body, ACOUSTIC_PATH)
    std = _num(obj, "std", ACOUSTIC_PATH)
    valid = obj.get("position_valid")
    if not isinstance(valid, bool):
        raise UgpsError(f"{ACOUSTIC_PATH}: position_valid {valid!r} is not true or false")
    return std, valid


def _json(body: bytes, where: str) -> dict:
    try:
        obj = json.loads(body)
    except (ValueError, UnicodeDecodeError) as exc:
        raise UgpsError(f"{where}: not JSON ({exc})") from None
    if not isinstance(obj, dict):
        raise UgpsError(f"{where}: expected a JSON object, got {type(obj).__name__}")
    return obj


def _num(obj: dict, key: str, where: str) -> float:
    v = obj.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise UgpsError(f"{where}: {key} {v!r} is not a number")
    return float(v)


MAX_POLL_GAP_S = 1.0  # polls further apart than this (a reconnect, a stall): the fix is dated by its arrival


class UgpsProtocol:
    """One keep-alive HTTP/1.1 connection's worth of the API, without I/O.

    :meth:`requests` gives the bytes of one poll (the global and the acoustic position, the depth
    when one is set); feed what the socket reads to :meth:`receive`; after both responses,
    :meth:`fix` turns them into an :class:`AcousticFix` (None: no new valid fix)."""

    def __init__(self, host: str, latency_s: float, depth_m: float | None = None, temp_c: float = 10.0):
        self.host = host
        self.latency_s = latency_s
        self.depth_m = depth_m  # sent with the next poll (None: not sent)
        self.temp_c = temp_c
        self.conn = h11.Connection(h11.CLIENT)
        self.bodies: dict[str, bytes] = {}
        self._expect: list[str] = []  # the paths whose responses are still to come, in order
        self._pending: list[str] = []  # the poll's requests not sent yet (one at a time on the connection)
        self._status = 0
        self._body = bytearray()
        self._last: tuple | None = None  # the last fix's (lat, lon, std): a repeat is not a new fix
        self._prev_arrival: float | None = None  # the previous poll's answer (s): a new fix appeared after it
        self.counters = {"polls": 0, "fixes": 0, "repeats": 0, "invalid": 0, "bad": 0}

    def requests(self) -> bytes:
        """The next poll's requests (pipelined on the connection)."""
        if self.conn.our_state is h11.DONE and self.conn.their_state is h11.DONE:
            self.conn.start_next_cycle()
        out = bytearray()
        paths = [GLOBAL_PATH, ACOUSTIC_PATH] + ([DEPTH_PATH] if self.depth_m is not None else [])
        # h11 handles one request at a time: the others go on the same connection after it
        self._pending = paths[1:]
        out += self._request(paths[0])
        self._expect = list(paths)
        self.bodies = {}
        self.counters["polls"] += 1
        return bytes(out)

    def _request(self, path: str) -> bytes:
        headers = [("Host", self.host), ("Accept", "application/json")]
        if path == DEPTH_PATH:
            body = json.dumps({"depth": round(self.depth_m, 3), "temp": round(self.temp_c, 2)}).encode()
            headers += [("Content-Type", "application/json"), ("Content-Length", str(len(body)))]
            return (
                self.conn.send(h11.Request(method="PUT", target=path, headers=headers))
                + self.conn.send(h11.Data(data=body))
                + self.conn.send(h11.EndOfMessage())
            )
        return self.conn.send(h11.Request(method="GET", target=path, headers=headers)) + self.conn.send(
            h11.EndOfMessage()
        )

    def receive(self, data: bytes) -> tuple[bytes, bool]:
        """Feed bytes read (b"": the peer closed). Returns (bytes to send next, whether the poll is
        complete). Raises UgpsError on a response the connection cannot go on after."""
        self.conn.receive_data(data)
        out = bytearray()
        while True:
            try:
                ev = self.conn.next_event()
            except h11.RemoteProtocolError as exc:
                raise UgpsError(f"HTTP: {exc}") from None
            if ev is h11.NEED_DATA:
                return bytes(out), False
            if isinstance(ev, h11.ConnectionClosed):
                raise UgpsError("HTTP: the topside closed the connection")
            if isinstance(ev, h11.Response):
                self._status, self._body = ev.status_code, bytearray()
            elif isinstance(ev, h11.Data):
                self._body += ev.data
            elif isinstance(ev, h11.EndOfMessage):
                path = self._expect.pop(0)
                if self._status != 200:
                    raise UgpsError(f"{path}: HTTP {self._status}")
                self.bodies[path] = bytes(self._body)
                if not self._pending:
                    return bytes(out), True
                self.conn.start_next_cycle()
                out += self._request(self._pending.pop(0))

    def fix(self, arrival_s: float) -> AcousticFix | None:
        """The poll's fix, dated ``latency_s`` before it was published (midway between the previous
        poll's ``arrival_s`` and this one's); None when the topside has no valid acoustic position or
        it repeats the last one. Raises UgpsError on a bad body."""
        prev, self._prev_arrival = self._prev_arrival, arrival_s
        published = (
            arrival_s if prev is None or not 0.0 <= arrival_s - prev <= MAX_POLL_GAP_S else 0.5 * (prev + arrival_s)
        )
        try:
            std, valid = parse_acoustic(self.bodies[ACOUSTIC_PATH])
            if not valid or not std > 0.0:  # no acoustic position (the global one is then not the locator's)
                self.counters["invalid"] += 1
                return None
            got = parse_global(self.bodies[GLOBAL_PATH])
            if got is None:  # the two GETs straddled the first publication: no fix this poll
                self.counters["invalid"] += 1
                return None
            lat, lon = got
        except UgpsError:
            self.counters["bad"] += 1
            raise
        key = (lat, lon, std)
        if key == self._last:
            self.counters["repeats"] += 1
            return None
        self._last = key
        self.counters["fixes"] += 1
        return AcousticFix(published - self.latency_s, lat, lon, std)


class UgpsClient:
    """Polls the topside at ``rate_hz``; ``on_fix(fix)`` for every new fix (``clock``: the
    autopilot's monotonic clock, for the arrival time). ``depth()``: the vehicle's measured
    (depth m, water temperature degC) for the locator, or None, when ``depth_m`` (fixed) is sent."""

    def __init__(
        self,
        url: str,
        on_fix: Callable[[AcousticFix], None],
        clock: Callable[[], float],
        rate_hz: float = 4.0,
        latency_s: float = 1.5,
        depth_m: float | None = None,
        depth: Callable[[], tuple[float, float] | None] | None = None,
        timeout_s: float = 1.0,
        retry_s: float = 0.5,
        retry_max_s: float = 5.0,
    ):
        self.host, self.port = parse_url(url)
        self.on_fix, self.clock = on_fix, clock
        self.period_s, self.latency_s, self.depth_m, self.depth = 1.0 / rate_hz, latency_s, depth_m, depth
        self.timeout_s, self.retry_s, self.retry_max_s = timeout_s, retry_s, retry_max_s
        self.connected = False
        self.protocol: UgpsProtocol | None = None
        self.counters = {"connects": 0, "errors": 0, "timeouts": 0}
        self.last_error = ""
        self.last_answer_s = -math.inf  # when a poll was last answered whole (our clock)
        self._task: asyncio.Task | None = None

    async def start(self) -> None:
        self._task = asyncio.create_task(self._run(), name="ugps")

    async def close(self) -> None:
        await stop_task(self._task)
        self._task = None

    async def _run(self) -> None:
        delay = self.retry_s
        while True:
            writer = None
            try:
                # asyncio.timeout, not wait_for: on Python 3.11 wait_for can swallow a cancellation
                # that lands as its inner await completes, and close() would wait for ever
                async with asyncio.timeout(self.timeout_s):
                    reader, writer = await asyncio.open_connection(self.host, self.port)
                self.connected, delay = True, self.retry_s
                self.counters["connects"] += 1
                self.protocol = proto = UgpsProtocol(self.host, self.latency_s, self.depth_m)
                LOG.info("ugps: polling http://%s:%d at %.1f Hz", self.host, self.port, 1.0 / self.period_s)
                loop = asyncio.get_running_loop()
                while True:
                    due = loop.time() + self.period_s
                    async with asyncio.timeout(self.timeout_s):
                        await self._poll(proto, reader, writer)
                    await asyncio.sleep(max(0.0, due - loop.time()))
            except TimeoutError:
                self.counters["timeouts"] += 1
                self.last_error = f"no answer within {self.timeout_s:g} s"
            except (OSError, UgpsError, h11.LocalProtocolError) as exc:
                self.counters["errors"] += 1
                self.last_error = os_reason(exc) if isinstance(exc, OSError) else str(exc)
            finally:
                self.connected = False
                if writer is not None:
                    writer.close()
            LOG.warning("ugps: %s:%d: %s; again in %.1f s", self.host, self.port, self.last_error, delay)
            await asyncio.sleep(delay)
            delay = min(delay * 2.0, self.retry_max_s)

    async def _poll(self, proto: UgpsProtocol, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        measured = self.depth() if self.depth is not None else None
        proto.depth_m, proto.temp_c = measured if measured is not None else (self.depth_m, proto.temp_c)
        writer.write(proto.requests())
        while True:
            data = await reader.read(65536)
            out, done = proto.receive(data)
            if out:
                writer.write(out)
            if done:
                break
        self.last_answer_s = self.clock()
        fix = proto.fix(self.last_answer_s)
        if fix is not None:
            self.on_fix(fix)


def parse_url(url: str) -> tuple[str, int]:
    """``http://HOST[:PORT]`` -> (host, port); UgpsError naming what is wrong."""
    scheme, sep, rest = url.partition("://")
    if scheme != "http" or not sep or not rest or "/" in rest.rstrip("/"):
        raise UgpsError(f"expected http://HOST[:PORT], got {url!r}")
    host, _, port = rest.rstrip("/").partition(":")
    if not host or (port and not port.isdigit()) or not 0 < int(port or 80) < 65536:
        raise UgpsError(f"expected http://HOST[:PORT], got {url!r}")
    return host, int(port or 80)
