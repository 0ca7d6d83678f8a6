"""A Water Linked Underwater GPS topside at protocol level: its HTTP JSON API on loopback.

SITL calls :meth:`UgpsEmulator.update` every step with the true position; at ``rate_hz`` it makes
a fix of it measured then -- the truth plus ``sigma_m`` of noise, or with ``outlier_rate`` a
multipath outlier 5-20 m off in any direction, reported with the same ``std`` (the topside does
not know) -- and publishes it ``latency_s`` later. Between fixes the API answers with the last
published one, as the real unit does. Served (h11, keep-alive): ``GET /api/v1/position/global``
(lat, lon, and the topside's own GNSS fields), ``GET /api/v1/position/acoustic/filtered`` (x, y
relative to the topside, z the depth, std, position_valid) and ``PUT /api/v1/external/depth``
(kept in :attr:`depth_m`); anything else is a 404.
"""

from __future__ import annotations

import asyncio
import json
import math
import random

import h11

from autopilot.core.geometry.geo import Home

OUTLIER_M = (5.0, 20.0)  # how far off a multipath outlier is


class UgpsEmulator:
    def __init__(
        self,
        origin: Home,
        rate_hz: float = 1.0,
        latency_s: float = 1.5,
        sigma_m: float = 1.0,
        outlier_rate: float = 0.0,
        seed: int = 1,
        topside_ne: tuple[float, float] = (0.0, 0.0),
    ):
        self.origin = origin
        self.period_s = 1.0 / rate_hz
        self.latency_s, self.sigma_m, self.outlier_rate = latency_s, sigma_m, outlier_rate
        self.topside = topside_ne  # where the topside unit is (m N, E of the origin)
        self.rng = random.Random(seed + 104729)
        self._queue: list[tuple[float, float, float, bool]] = []  # (publish s, north, east, outlier)
        self.published: tuple[float, float] | None = None  # the fix the API gives now (m N, E)
        self.published_t = -math.inf  # ... when it was measured (sim s)
        self.published_outlier = False  # ... and whether it is a multipath outlier (the simulator knows)
        self._next_s = 0.0
        self.depth_m: float | None = None
        self.counters = {"fixes": 0, "outliers": 0, "requests": 0, "not_found": 0}
        self._server: asyncio.base_events.Server | None = None
        self._writers: set = set()

    def update(self, t_s: float, north_m: float, east_m: float) -> None:
        """The true position at sim time ``t_s``: a fix when one is due, publication when one is ready."""
        if t_s >= self._next_s - 1e-9:
            self._next_s = t_s + self.period_s
            outlier = self.rng.random() < self.outlier_rate
            if outlier:
                d, a = self.rng.uniform(*OUTLIER_M), self.rng.uniform(0.0, 2.0 * math.pi)
                n, e = north_m + d * math.cos(a), east_m + d * math.sin(a)
            else:
                n, e = north_m + self.rng.gauss(0.0, self.sigma_m), east_m + self.rng.gauss(0.0, self.sigma_m)
            self._queue.append((t_s + self.latency_s, n, e, outlier))
        while self._queue and self._queue[0][0] <= t_s + 1e-9:
            t_pub, n, e, outlier = self._queue.pop(0)
            self.published, self.published_t, self.published_outlier = (n, e), t_pub - self.latency_s, outlier
            self.counters["fixes"] += 1
            self.counters["outliers"] += outlier

    # -- the API ---------------------------------------------------------------------------
    def answer(self, method: str, path: str, body: bytes) -> tuple[int, dict]:
        """(HTTP status, JSON body) for one request."""
        self.counters["requests"] += 1
        if method == "GET" and path == "/api/v1/position/global":
            if self.published is None:
                return 200, {
                    "lat": 0.0,
                    "lon": 0.0,
                    "fix_quality": 0,
                    "numsats": -1,
                    "hdop": -1,
                    "cog": -1,
                    "sog": -1,
                    "orientation": -1,
                }
            lat, lon = self.origin.to_latlon(*self.published)
            return 200, {
                "lat": lat,
                "lon": lon,
                "fix_quality": 1,
                "numsats": 12,
                "hdop": 0.8,
                "cog": -1,
                "sog": -1,
                "orientation": 0.0,
            }
        if method == "GET" and path == "/api/v1/position/acoustic/filtered":
            if self.published is None:
                return 200, {"x": 0.0, "y": 0.0, "z": 0.0, "std": 0.0, "position_valid": False}
            n, e = self.published
            return 200, {
                "x": n - self.topside[0],
                "y": e - self.topside[1],
                "z": self.depth_m or 0.0,
                "std": max(self.sigma_m, 0.01),
                "position_valid": True,
                "receiver_distance": [],
                "receiver_nsd": [],
                "receiver_rssi": [],
                "receiver_valid": [],
            }
        if method == "PUT" and path == "/api/v1/external/depth":
            try:
                self.depth_m = float(json.loads(body)["depth"])
            except (ValueError, KeyError, TypeError):
                return 400, {"message": 'expected {"depth": m, "temp": degC}'}
            return 200, {}
        self.counters["not_found"] += 1
        return 404, {"message": f"{method} {path}: no such endpoint"}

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
                    status, obj = self.answer(request.method.decode(), request.target.decode(), bytes(body))
                    payload = json.dumps(obj).encode()
                    writer.write(
                        conn.send(
                            h11.Response(
                                status_code=status,
                                headers=[("Content-Type", "application/json"), ("Content-Length", str(len(payload)))],
                            )
                        )
                    )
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
