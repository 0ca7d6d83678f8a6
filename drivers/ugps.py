"""Water Linked Underwater GPS (G2, and the Explorer kit): the locator's position from the
topside unit's HTTP JSON API, as position fixes with their uncertainty and measurement time.

The API (Water Linked's published OpenAPI document; no authorization):

- ``GET /api/v1/position/acoustic/filtered``: the locator relative to the topside (``x``, ``y``
  in the topside housing's frame, ``z`` the depth, m), ``std`` (m: the topside's filtered
  acoustic position's accuracy), ``position_valid``, and per receiver ``receiver_valid`` (and
  distances, NSD, RSSI);
- ``GET /api/v1/position/global``: the locator's latitude and longitude (``lat``, ``lon``), the
  topside's acoustic position placed by its own GNSS, whose ``fix_quality`` (0: no data),
  ``numsats`` and ``hdop`` (-1: no data) it gives; updated at about 4 Hz;
- ``PUT /api/v1/external/depth`` with ``{"depth": m, "temp": degC}`` (both required): the
  locator's depth, which a Locator-A1 needs from the vehicle.

A fix is the global position. Its error has two parts: the acoustic ``std``, its own, and the
topside GNSS's, ``hdop`` x ``gnss_uere_m``, which every fix shares while it wanders (the
estimator carries it in its covariance: core.navigation.estimator). It is
refused, with the reason, when the topside has no GNSS fix (``fix_quality`` 0), fewer than 4
satellites, or fewer than 3 receivers hear the locator. The depth is sent only as the vehicle
measures it (depth and water temperature), or as the user states it (``depth_m`` and ``temp_c``
together): never an invented value.

Times. Neither response carries a time (the API has none), so a fix is dated ``latency_s`` (the
acoustic round trip and the topside's filter, 1-2 s: the user states it, as a DVL states its
own delay) before it was published, and it was published between the previous acoustic
answer (which did not have it) and the one that first had it: the midpoint of their answer
instants, each the middle of its own request's round trip (not of the whole poll, whose depth
PUT and other GET come after). The global position is paired with it: a fix is made when both
the acoustic and the global answer are new since the last fix, the global one of the same
poll or, when a publication fell between the two GETs of a poll, of the next. A repeat of the
last fix is not a new one, across reconnections too. :class:`UgpsProtocol` is the sans-I/O part
(h11: requests out, responses in, fixes out); :class:`UgpsClient` polls it over one keep-alive
TCP connection, each request bounded by ``timeout_s``, reconnecting with a doubling back-off: a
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
MIN_SATS = 4  # a topside GNSS fix from fewer is no position
MIN_RECEIVERS = 3  # a locator heard by fewer has no acoustic position


@dataclass(frozen=True)
class AcousticFix:
    """A position of the locator: latitude, longitude (deg), when it was measured (the caller's
    clock, s), and its error (m, each axis): ``sigma_m`` its own (the acoustic std),
    ``shared_sigma_m`` the part every fix shares (the topside GNSS's, wandering over a minute)."""

    t_s: float
    lat_deg: float
    lon_deg: float
    sigma_m: float
    shared_sigma_m: float = 0.0


@dataclass(frozen=True)
class GlobalPosition:
    """A ``/position/global`` answer: the locator's position and the topside GNSS's quality
    (``numsats``, ``hdop``: -1 when not given)."""

    lat_deg: float
    lon_deg: float
    fix_quality: float
    numsats: float
    hdop: float


@dataclass(frozen=True)
class AcousticPosition:
    """A ``/position/acoustic/filtered`` answer (x, y, z m in the topside's frame; std m)."""

    x_m: float
    y_m: float
    z_m: float
    std_m: float
    valid: bool
    receivers: int  # how many receivers hear the locator (-1: not given)


class UgpsError(ValueError):
    """A response that is not what the API documents (the message says what and where)."""


def parse_global(body: bytes) -> GlobalPosition | None:
    """A ``/position/global`` response; None when it has none yet (0, 0: the API's "no data")."""
    obj = _json(body, GLOBAL_PATH)
    lat, lon = _num(obj, "lat", GLOBAL_PATH), _num(obj, "lon", GLOBAL_PATH)
    if lat == 0.0 and lon == 0.0:
        return None
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise UgpsError(f"{GLOBAL_PATH}: lat {lat:g}, lon {lon:g} is not a position")
    quality = {k: _num(obj, k, GLOBAL_PATH) if k in obj else -1.0 for k in ("fix_quality", "numsats", "hdop")}
    return GlobalPosition(lat, lon, **quality)


def parse_acoustic(body: bytes) -> AcousticPosition:
    """A ``/position/acoustic/filtered`` response."""
    obj = _json(body, ACOUSTIC_PATH)
    std = _num(obj, "std", ACOUSTIC_PATH)
    valid = obj.get("position_valid")
    if not isinstance(valid, bool):
        raise UgpsError(f"{ACOUSTIC_PATH}: position_valid {valid!r} is not true or false")
    xyz = [_num(obj, k, ACOUSTIC_PATH) if k in obj else math.nan for k in ("x", "y", "z")]
    heard = obj.get("receiver_valid")
    if heard is not None and not (isinstance(heard, list) and all(isinstance(v, (int, float)) for v in heard)):
        raise UgpsError(f"{ACOUSTIC_PATH}: receiver_valid {heard!r} is not a list of numbers")
    receivers = sum(1 for v in heard if v > 0.5) if heard else -1
    return AcousticPosition(*xyz, std, valid, receivers)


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


MAX_POLL_GAP_S = 1.0  # answers further apart than this (a reconnect, a stall): the fix is dated by its own


class UgpsProtocol:
    """The API without I/O: the requests of each poll, the responses fed in as they arrive, the
    fixes out. One object for the client's life: :meth:`connect` starts each new connection,
    keeping what the fixes need (the last fix, the last answers) across them.

    :meth:`requests` gives the bytes of one poll (the acoustic and the global position, then the
    depth when there is one to send); feed what the socket reads to :meth:`receive` with its
    arrival time; after the poll, :meth:`fix` gives the new fix, or None with :attr:`why` saying
    why not."""

    def __init__(self, host: str, latency_s: float, gnss_uere_m: float = 0.5):
        self.host = host
        self.latency_s, self.gnss_uere_m = latency_s, gnss_uere_m
        self.depth: tuple[float, float] | None = None  # (m, degC) sent with the next poll; None: not sent
        self.bodies: dict[str, bytes] = {}
        self.counters = {"polls": 0, "fixes": 0, "repeats": 0, "invalid": 0, "bad": 0, "refused": 0, "connects": 0}
        self.why = ""  # why the last poll gave no fix ("": it gave one, or nothing new)
        self._fixed: tuple | None = None  # (acoustic, global) of the last fix: a repeat is not a new one
        self._acoustic: tuple[AcousticPosition, float] | None = None  # the newest acoustic answer, first seen at
        self._answered: float | None = None  # the last acoustic answer's instant (s)
        self._sent: dict[str, float] = {}
        self._arrived: dict[str, float] = {}
        self.connect()

    def connect(self) -> None:
        """A new connection: HTTP state from scratch, the fixes' memory kept."""
        self.conn = h11.Connection(h11.CLIENT)
        self._expect: list[str] = []  # the paths whose responses are still to come, in order
        self._pending: list[str] = []  # the poll's requests not sent yet (one at a time on the connection)
        self._status = 0
        self._body = bytearray()
        self.counters["connects"] += 1

    def requests(self, now: float) -> bytes:
        """The next poll's first request (the others follow each answer on the same connection)."""
        if self.conn.our_state is h11.DONE and self.conn.their_state is h11.DONE:
            self.conn.start_next_cycle()
        paths = [ACOUSTIC_PATH, GLOBAL_PATH] + ([DEPTH_PATH] if self.depth is not None else [])
        self._pending, self._expect = paths[1:], list(paths)
        self.bodies, self._sent, self._arrived = {}, {paths[0]: now}, {}
        self.counters["polls"] += 1
        return self._request(paths[0])

    def _request(self, path: str) -> bytes:
        headers = [("Host", self.host), ("Accept", "application/json")]
        if path == DEPTH_PATH:
            depth, temp = self.depth
            body = json.dumps({"depth": round(depth, 3), "temp": round(temp, 2)}).encode()
            headers += [("Content-Type", "application/json"), ("Content-Length", str(len(body)))]
            return (
                self.conn.send(h11.Request(method="PUT", target=path, headers=headers))
                + self.conn.send(h11.Data(data=body))
                + self.conn.send(h11.EndOfMessage())
            )
        return self.conn.send(h11.Request(method="GET", target=path, headers=headers)) + self.conn.send(
            h11.EndOfMessage()
        )

    def receive(self, data: bytes, now: float) -> tuple[bytes, bool]:
        """Feed bytes read at ``now`` (b"": the peer closed). Returns (bytes to send next, whether
        the poll is complete). Raises UgpsError on a response the connection cannot go on after."""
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
                self.bodies[path], self._arrived[path] = bytes(self._body), now
                if not self._pending:
                    return bytes(out), True
                self.conn.start_next_cycle()
                nxt = self._pending.pop(0)
                self._sent[nxt] = now
                out += self._request(nxt)

    def fix(self) -> AcousticFix | None:
        """The poll's new fix (see the module's "Times"); None when there is none, with
        :attr:`why` set when one was there and could not be taken. Raises UgpsError on a bad body."""
        self.why = ""
        answered = 0.5 * (self._sent[ACOUSTIC_PATH] + self._arrived[ACOUSTIC_PATH])
        prev, self._answered = self._answered, answered
        try:
            ac = parse_acoustic(self.bodies[ACOUSTIC_PATH])
            glob = parse_global(self.bodies[GLOBAL_PATH])
        except UgpsError:
            self.counters["bad"] += 1
            raise
        if self._acoustic is None or ac != self._acoustic[0]:  # a new publication since the last answer
            near = prev is not None and 0.0 <= answered - prev <= MAX_POLL_GAP_S
            self._acoustic = (ac, 0.5 * (prev + answered) if near else answered)
        ac, published = self._acoustic
        if not ac.valid or not ac.std_m > 0.0 or glob is None:  # no acoustic position (or not placed yet)
            self.counters["invalid"] += 1
            return None
        if self._fixed is not None and (ac == self._fixed[0] or glob == self._fixed[1]):
            self.counters["repeats"] += 1  # not new, or its global answer still to come (the next poll's)
            return None
        self._fixed = (ac, glob)
        self.why = _refusal(ac, glob)
        if self.why:
            self.counters["refused"] += 1
            return None
        gnss = (glob.hdop if glob.hdop > 0.0 else 2.0) * self.gnss_uere_m  # unknown HDOP: taken as 2
        self.counters["fixes"] += 1
        return AcousticFix(published - self.latency_s, glob.lat_deg, glob.lon_deg, ac.std_m, gnss)


def _refusal(ac: AcousticPosition, glob: GlobalPosition) -> str:
    """Why a fix with these answers is no position ("": it is one)."""
    if glob.fix_quality == 0:
        return "the topside has no GNSS fix (fix_quality 0)"
    if 0 <= glob.numsats < MIN_SATS:
        return f"the topside's GNSS has {glob.numsats:.0f} satellites (fewer than {MIN_SATS})"
    if 0 <= ac.receivers < MIN_RECEIVERS:
        return f"{ac.receivers} receivers hear the locator (fewer than {MIN_RECEIVERS})"
    return ""


class UgpsClient:
    """Polls the topside at ``rate_hz``; ``on_fix(fix)`` for every new fix (``clock``: the
    autopilot's monotonic clock, for the times of requests and answers). The locator's depth:
    ``depth()``, the vehicle's measured (depth m, water temperature degC, NaN when the sensor
    gives none) or None; else ``depth_m`` with ``temp_c`` as the user states them; else none is
    sent. A measured depth without a temperature takes ``temp_c`` if given, else is not sent."""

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
        temp_c: float | None = None,
        gnss_uere_m: float = 0.5,
    ):
        self.host, self.port = parse_url(url)
        self.on_fix, self.clock = on_fix, clock
        self.period_s, self.latency_s, self.depth = 1.0 / rate_hz, latency_s, depth
        self.depth_m, self.temp_c = depth_m, temp_c
        self.timeout_s, self.retry_s, self.retry_max_s = timeout_s, retry_s, retry_max_s
        self.connected = False
        self.protocol = UgpsProtocol(self.host, latency_s, gnss_uere_m)
        self.counters = {"connects": 0, "errors": 0, "timeouts": 0}
        self.last_error = ""
        self.last_refusal = ""  # why the last fix refused was no position
        self.last_answer_s = -math.inf  # when a poll was last answered whole (our clock)
        self._task: asyncio.Task | None = None

    async def start(self) -> None:
        self._task = asyncio.create_task(self._run(), name="ugps")

    async def close(self) -> None:
        await stop_task(self._task)
        self._task = None

    def locator_depth(self) -> tuple[float, float] | None:
        """(depth m, temperature degC) to send now, or None (see the class)."""
        measured = self.depth() if self.depth is not None else None
        if measured is not None:
            depth, temp = measured
            temp = temp if math.isfinite(temp) else self.temp_c
            return None if temp is None else (max(depth, 0.0), temp)
        if self.depth_m is not None and self.temp_c is not None:
            return self.depth_m, self.temp_c
        return None

    async def _run(self) -> None:
        delay = self.retry_s
        proto = self.protocol
        while True:
            writer = None
            try:
                # asyncio.timeout, not wait_for: on Python 3.11 wait_for can swallow a cancellation
                # that lands as its inner await completes, and close() would wait for ever
                async with asyncio.timeout(self.timeout_s):
                    reader, writer = await asyncio.open_connection(self.host, self.port)
                self.connected, delay = True, self.retry_s
                self.counters["connects"] += 1
                proto.connect()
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
        proto.depth = self.locator_depth()
        writer.write(proto.requests(self.clock()))
        while True:
            data = await reader.read(65536)
            out, done = proto.receive(data, self.clock())
            if out:
                writer.write(out)
            if done:
                break
        self.last_answer_s = self.clock()
        fix = proto.fix()
        if proto.why:
            self.last_refusal = proto.why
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
