"""A Water Linked Underwater GPS topside at protocol level: its HTTP API on loopback, as the
published OpenAPI document (demo.waterlinked.com/swagger) describes it.

The topside sits at ``topside_ne`` with its housing's forward arrow ``topside_heading_deg`` from
north; its own GNSS reads its position with an error that wanders (first-order Gauss-Markov,
``gnss_sigma_m`` a horizontal axis, 60 s correlation) and reports ``hdop``, ``numsats`` and
``fix_quality`` 1 (0 and -1 before it has a fix). :meth:`UgpsEmulator.update` is called every
step with the true position; at ``rate_hz`` the acoustics measure the locator -- the truth plus
noise whose sigma grows with the horizontal range (``sigma_m`` at the topside and 1 % of the
range, in quadrature: Water Linked's accuracy figure), or with ``outlier_rate`` a multipath
outlier 5-20 m off -- and the topside's tracker (alpha-beta, constant velocity) smooths the
measurements, so consecutive answers share their error as the real unit's filtered ones do.
The filtered position is published ``latency_s`` after its measurement; between publications
the API answers with the last one.

Served (h11, keep-alive), each with the media type the API document gives it:

- ``GET /api/v1/position/acoustic/filtered`` (``application/vnd.waterlinked.accoustic.position+json``):
  ``x``, ``y`` relative to the topside in its housing's frame (x forward, y to starboard), ``z``
  the depth, ``std`` (what the topside believes its acoustic position's accuracy is: the
  measurement sigma through its filter; it does not know an outlier), ``position_valid``, and
  per receiver (four) ``receiver_distance``, ``receiver_nsd``, ``receiver_rssi``, ``receiver_valid``;
- ``GET /api/v1/position/global`` and ``/api/v1/position/master`` (``application/vnd.wl.satellite.position+json``):
  the locator's and the topside's latitude, longitude, ``fix_quality``, ``numsats``, ``hdop``,
  ``cog``/``sog`` (-1: no data) and ``orientation`` (the housing's heading, deg);
- ``PUT /api/v1/external/depth`` with ``{"depth": m, "temp": degC}`` (both required, depth
  0-500 m, temp -10-60 degC, else 400), answered with an operation response ``{"success": true}``.

Anything else is a 404. With ``needs_depth`` (a Locator-A1, which measures no depth of its own)
the position is valid only while a depth was PUT within the last 5 s.
"""

from __future__ import annotations

import asyncio
import json
import math
import random

import h11

from autopilot.core.geometry.geo import Home

OUTLIER_M = (5.0, 20.0)  # how far off a multipath outlier is
RANGE_SIGMA = 0.01  # the acoustic sigma's growth with horizontal range (m per m)
GNSS_TAU_S = 60.0  # the topside GNSS error's correlation time ...
GNSS_SIGMA_M = 0.3  # ... and its size (m, each horizontal axis)
DEPTH_STALE_S = 5.0  # a Locator-A1's depth older than this: no position
ALPHA, BETA = 0.7, 0.3  # the topside tracker's gains (a turn at 0.1 m/s^2 lags it by ~a T^2 (1 - ALPHA) / BETA)
# its steady position error over the measurement's, for white measurement noise (Kalata's alpha-beta result)
TRACKER_SIGMA = math.sqrt((2 * ALPHA**2 + 2 * BETA - 3 * ALPHA * BETA) / (ALPHA * (4 - 2 * ALPHA - BETA)))
RECEIVERS = ((0.25, 0.0), (0.0, 0.25), (-0.25, 0.0), (0.0, -0.25))  # the antenna's four, m in the housing frame
ACOUSTIC_TYPE = "application/vnd.waterlinked.accoustic.position+json"  # sic: the API's spelling
SATELLITE_TYPE = "application/vnd.wl.satellite.position+json"
OPERATION_TYPE = "application/vnd.waterlinked.operation_response+json"


class UgpsEmulator:
    def __init__(
        self,
        origin: Home,
        rate_hz: float = 4.0,
        latency_s: float = 1.5,
        sigma_m: float = 1.0,
        outlier_rate: float = 0.0,
        seed: int = 1,
        topside_ne: tuple[float, float] = (0.0, 0.0),
        topside_heading_deg: float = 30.0,
        gnss_sigma_m: float = GNSS_SIGMA_M,
        hdop: float = 0.9,
        numsats: int = 11,
        needs_depth: bool = False,
    ):
        self.origin = origin
        self.period_s = 1.0 / rate_hz
        self.latency_s, self.sigma_m, self.outlier_rate = latency_s, sigma_m, outlier_rate
        self.topside = topside_ne  # where the topside unit is (m N, E of the origin)
        self.heading = math.radians(topside_heading_deg)
        self.gnss_sigma_m, self.hdop, self.numsats = gnss_sigma_m, hdop, numsats
        self.needs_depth = needs_depth
        self.rng = random.Random(seed + 104729)
        self._queue: list[tuple[float, tuple]] = []  # (publish s, the publication)
        self._filtered: tuple[float, float] | None = None  # the topside filter's state (m N, E)
        self._velocity = (0.0, 0.0)  # ... and its velocity (m/s N, E)
        self._started = False  # the tracker has one measurement since its start
        self._gnss_err = [self.rng.gauss(0.0, gnss_sigma_m), self.rng.gauss(0.0, gnss_sigma_m)]
        self._gnss_t = 0.0
        self.published: tuple[float, float] | None = None  # the locator's position the API gives now (m N, E)
        self.published_std = 0.0
        self.published_t = -math.inf  # ... when it was measured (sim s)
        self.published_outlier = False  # ... and whether an outlier is in it (the simulator knows)
        self._next_s = 0.0
        self.t = 0.0
        self.depth_m: float | None = None
        self.temp_c: float | None = None
        self.depth_t = -math.inf  # when the depth was last PUT (sim s)
        self.vehicle_ne = (0.0, 0.0)
        self.counters = {"fixes": 0, "outliers": 0, "requests": 0, "not_found": 0, "bad_depth": 0}
        self._server: asyncio.base_events.Server | None = None
        self._writers: set = set()

    def update(self, t_s: float, north_m: float, east_m: float) -> None:
        """The true position at sim time ``t_s``: a measurement when one is due, publication when one is ready."""
        self._gnss_step(t_s)
        self.t, self.vehicle_ne = t_s, (north_m, east_m)
        if t_s >= self._next_s - 1e-9:
            self._next_s = t_s + self.period_s
            self._measure(t_s, north_m, east_m)
        while self._queue and self._queue[0][0] <= t_s + 1e-9:
            t_pub, (n, e, std, outlier) = self._queue.pop(0)
            self.published, self.published_std = (n, e), std
            self.published_t, self.published_outlier = t_pub - self.latency_s, outlier
            self.counters["fixes"] += 1
            self.counters["outliers"] += outlier

    def _measure(self, t_s: float, north_m: float, east_m: float) -> None:
        rng = self.rng
        rel_n, rel_e = north_m - self.topside[0], east_m - self.topside[1]
        sigma = math.hypot(self.sigma_m, RANGE_SIGMA * math.hypot(rel_n, rel_e)) if self.sigma_m > 0 else 0.0
        outlier = rng.random() < self.outlier_rate
        if outlier:
            d, a = rng.uniform(*OUTLIER_M), rng.uniform(0.0, 2.0 * math.pi)
            n, e = north_m + d * math.cos(a), east_m + d * math.sin(a)
        else:
            n, e = north_m + rng.gauss(0.0, sigma), east_m + rng.gauss(0.0, sigma)
        # the topside's filter: an alpha-beta (constant velocity) tracker over the measurements, so
        # it follows a vehicle without lag and its answers share their errors; its std the tracker's
        # steady position error for that measurement sigma. A jump (an outlier) restarts it.
        if self._filtered is None or outlier or math.hypot(n - self._filtered[0], e - self._filtered[1]) > 3.0:
            self._filtered, self._velocity, self._started = (n, e), (0.0, 0.0), True
            std = sigma
        elif self._started:  # the second measurement: the velocity from the two (the tracker's start)
            dt, (fn, fe) = self.period_s, self._filtered
            self._filtered, self._velocity, self._started = (n, e), ((n - fn) / dt, (e - fe) / dt), False
            std = sigma
        else:
            dt, (fn, fe), (vn, ve) = self.period_s, self._filtered, self._velocity
            pn, pe = fn + vn * dt, fe + ve * dt
            rn, re = n - pn, e - pe
            self._filtered = (pn + ALPHA * rn, pe + ALPHA * re)
            self._velocity = (vn + BETA * rn / dt, ve + BETA * re / dt)
            std = sigma * TRACKER_SIGMA
        std = max(std, 0.01)
        self._queue.append((t_s + self.latency_s, (*self._filtered, std, outlier)))

    def _gnss_step(self, t_s: float) -> None:
        dt = t_s - self._gnss_t
        if dt <= 0.0:
            return
        self._gnss_t = t_s
        a = math.exp(-dt / GNSS_TAU_S)
        w = self.gnss_sigma_m * math.sqrt(1.0 - a * a)
        self._gnss_err = [a * x + self.rng.gauss(0.0, w) for x in self._gnss_err]

    def locator_ne(self) -> tuple[float, float] | None:
        """The locator's position the API gives now (m N, E of the origin): the published fix as
        the topside's GNSS places it (None: none yet). What a driver reads, for in-process use."""
        if not self._valid():
            return None
        return self.published[0] + self._gnss_err[0], self.published[1] + self._gnss_err[1]

    # -- the API ---------------------------------------------------------------------------
    def _valid(self) -> bool:
        if self.published is None:
            return False
        return not self.needs_depth or self.t - self.depth_t <= DEPTH_STALE_S

    def _satellite(self, north: float, east: float) -> dict:
        """A satellite.position body for a point ``north``, ``east`` seen through the topside's GNSS."""
        lat, lon = self.origin.to_latlon(north + self._gnss_err[0], east + self._gnss_err[1])
        return {
            "lat": lat,
            "lon": lon,
            "fix_quality": 1,
            "numsats": self.numsats,
            "hdop": self.hdop,
            "cog": -1,
            "sog": -1,
            "orientation": math.degrees(self.heading) % 360.0,
        }

    def _acoustic(self) -> dict:
        n, e = self.published if self.published is not None else self.topside
        rel_n, rel_e = n - self.topside[0], e - self.topside[1]
        c, s = math.cos(self.heading), math.sin(self.heading)
        x, y = c * rel_n + s * rel_e, -s * rel_n + c * rel_e  # into the housing's frame
        valid = self._valid()
        distance = [math.hypot(x - rx, y - ry, self.depth_m or 0.0) for rx, ry in RECEIVERS]
        return {
            "x": x if valid else 0.0,
            "y": y if valid else 0.0,
            "z": (self.depth_m or 0.0) if valid else 0.0,
            "std": self.published_std if valid else 0.0,
            "position_valid": valid,
            "receiver_distance": distance,
            "receiver_nsd": [-40.0 if valid else 0.0] * 4,
            "receiver_rssi": [-20.0 if valid else 0.0] * 4,
            "receiver_valid": [1.0 if valid else 0.0] * 4,
        }

    def answer(self, method: str, path: str, body: bytes) -> tuple[int, str, dict]:
        """(HTTP status, media type, JSON body) for one request."""
        self.counters["requests"] += 1
        if method == "GET" and path == "/api/v1/position/global":
            if not self._valid():  # no locator position: the API's "no data"
                return 200, SATELLITE_TYPE, {"lat": 0.0, "lon": 0.0, "fix_quality": 0, "numsats": -1, "hdop": -1,
                                             "cog": -1, "sog": -1, "orientation": -1}  # fmt: skip
            return 200, SATELLITE_TYPE, self._satellite(*self.published)
        if method == "GET" and path == "/api/v1/position/master":
            return 200, SATELLITE_TYPE, self._satellite(*self.topside)
        if method == "GET" and path == "/api/v1/position/acoustic/filtered":
            return 200, ACOUSTIC_TYPE, self._acoustic()
        if method == "PUT" and path == "/api/v1/external/depth":
            try:
                obj = json.loads(body)
                depth, temp = float(obj["depth"]), float(obj["temp"])
                if not (0.0 <= depth <= 500.0 and -10.0 <= temp <= 60.0):
                    raise ValueError
            except (ValueError, KeyError, TypeError):
                self.counters["bad_depth"] += 1
                return 400, OPERATION_TYPE, {"success": False, "error": 'expected {"depth": 0-500, "temp": -10-60}'}
            self.depth_m, self.temp_c, self.depth_t = depth, temp, self.t
            return 200, OPERATION_TYPE, {"success": True}
        self.counters["not_found"] += 1
        return 404, "application/json", {"message": f"{method} {path}: no such endpoint"}

    async def start(self, host: str = "127.0.0.1", port: int = 0) -> int:
        self._server = await asyncio.start_server(self._serve, host, port)
        return self._server.sockets[0].getsockname()[1]

    async def close(self) -> None:
        if self._server is not None:
            self._server.close()
            for w in list(self._writers):  # a keep-alive client's connection, or wait_closed waits for it
                w.close()
            await self._server.wait_closed()
            self._server = None

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        conn = h11.Connection(h11.SERVER)
        request, body = None, bytearray()
        self._writers.add(writer)
        try:
            while True:
                ev = conn.next_event()
                if ev is h11.NEED_DATA:
                    data = await reader.read(65536)
                    conn.receive_data(data)
                    if not data:
                        return
                    continue
                if isinstance(ev, h11.Request):
                    request, body = ev, bytearray()
                elif isinstance(ev, h11.Data):
                    body += ev.data
                elif isinstance(ev, h11.EndOfMessage):
                    status, kind, obj = self.answer(request.method.decode(), request.target.decode(), bytes(body))
                    payload = json.dumps(obj).encode()
                    headers = [("Content-Type", kind), ("Content-Length", str(len(payload)))]
                    writer.write(conn.send(h11.Response(status_code=status, headers=headers)))
                    writer.write(conn.send(h11.Data(data=payload)) + conn.send(h11.EndOfMessage()))
                    await writer.drain()
                    if conn.our_state is h11.MUST_CLOSE:
                        return
                    conn.start_next_cycle()
                elif isinstance(ev, h11.ConnectionClosed):
                    return
        except (h11.ProtocolError, ConnectionError, asyncio.CancelledError):
            return
        finally:
            self._writers.discard(writer)
            writer.close()
