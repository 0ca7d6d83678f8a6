"""A Water Linked DVL A50 for SITL, at protocol level: its TCP JSON API on a loopback port.

:func:`velocity_report` and :func:`dead_reckoning_report` format what the real DVL sends
(drivers.dvl_a50 documents the fields); :class:`DvlEmulator` serves them to every connected
client as lines ("\\r\\n"), answers the commands a driver sends (``get_config``, ``set_config``,
``reset_dead_reckoning``, ``calibrate_gyro``, ``trigger_ping``) with ``response`` objects, and
refuses anything else with ``success: false`` and an error message, as the DVL does. The
simulator decides what the DVL measures (rate, latency, noise, bottom-lock loss: sitl.plant.sensors)
and calls :meth:`DvlEmulator.publish`.
"""

from __future__ import annotations

import asyncio
import json
import logging
import socket

LOG = logging.getLogger(__name__)
FORMAT = "json_v3.1"


def velocity_report(
    time_of_validity_s: float,
    time_of_transmission_s: float,
    vx: float,
    vy: float,
    vz: float,
    fom: float,
    valid: bool,
    altitude_m: float,
    since_last_ms: float,
) -> dict:
    """A velocity report as the DVL writes it (velocities in its frame, m/s; times Unix s)."""
    sigma2 = fom * fom
    beams = [
        {
            "id": i,
            "velocity": 0.0,
            "distance": altitude_m if valid else -1.0,
            "rssi": -30.0 if valid else -90.0,
            "nsd": -90.0,
            "beam_valid": valid,
        }
        for i in range(4)
    ]
    return {
        "time": since_last_ms,
        "vx": vx if valid else 0.0,
        "vy": vy if valid else 0.0,
        "vz": vz if valid else 0.0,
        "fom": fom if valid else 2.0,
        "covariance": [[sigma2, 0.0, 0.0], [0.0, sigma2, 0.0], [0.0, 0.0, sigma2]],
        "altitude": altitude_m if valid else -1.0,
        "transducers": beams,
        "velocity_valid": valid,
        "status": 0,
        "format": FORMAT,
        "type": "velocity",
        "time_of_validity": int(round(time_of_validity_s * 1e6)),
        "time_of_transmission": int(round(time_of_transmission_s * 1e6)),
    }


def dead_reckoning_report(
    ts_s: float, x: float, y: float, z: float, std: float, roll: float, pitch: float, yaw: float
) -> dict:
    return {
        "ts": ts_s,
        "x": x,
        "y": y,
        "z": z,
        "std": std,
        "roll": roll,
        "pitch": pitch,
        "yaw": yaw,
        "type": "position_local",
        "status": 0,
        "format": FORMAT,
    }


class DvlEmulator:
    def __init__(self, host: str = "127.0.0.1", port: int = 0):
        self.host, self.port = host, port
        self.config = {
            "speed_of_sound": 1475.0,
            "acoustic_enabled": True,
            "dark_mode_enabled": False,
            "mounting_rotation_offset": 0.0,
            "range_mode": "auto",
            "periodic_cycling_enabled": True,
        }
        self.commands: list[str] = []
        self.dead_reckoning_resets = 0
        self._clients: set[asyncio.StreamWriter] = set()
        self._server: asyncio.base_events.Server | None = None

    async def start(self) -> int:
        """Listen; returns the port (a free one when 0 was asked)."""
        self._server = await asyncio.start_server(self._serve, self.host, self.port)
        self.port = self._server.sockets[0].getsockname()[1]
        return self.port

    async def close(self) -> None:
        for w in list(self._clients):
            w.close()
        self._clients.clear()
        if self._server is not None:
            self._server.close()
            await self._server.wait_closed()
            self._server = None

    def publish(self, report: dict) -> None:
        """Send a report to every connected client (never blocks: a slow client's buffer grows, as
        a real DVL's TCP stack would; a closed one is dropped)."""
        line = (json.dumps(report) + "\r\n").encode()
        for w in list(self._clients):
            if w.is_closing():
                self._clients.discard(w)
                continue
            w.write(line)

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        sock = writer.get_extra_info("socket")
        if sock is not None:  # each report goes out as it is made (Nagle would hold it up to ~40 ms,
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)  # seconds of sim time at 20x)
        self._clients.add(writer)
        try:
            while line := await reader.readline():
                writer.write((json.dumps(self._answer(line)) + "\r\n").encode())
        except (OSError, asyncio.IncompleteReadError):
            pass
        finally:
            self._clients.discard(writer)
            writer.close()

    def _answer(self, line: bytes) -> dict:
        def response(to: str, ok: bool, error: str = "", result=None) -> dict:
            return {
                "response_to": to,
                "success": ok,
                "error_message": error,
                "result": result,
                "format": FORMAT,
                "type": "response",
            }

        try:
            cmd = json.loads(line)
            name = cmd["command"]
        except (ValueError, KeyError, TypeError):
            return response("", False, "could not parse the command")
        self.commands.append(str(name))
        if name == "get_config":
            return response(name, True, result=dict(self.config))
        if name == "set_config":
            params = cmd.get("parameters")
            if not isinstance(params, dict) or any(k not in self.config for k in params):
                return response(name, False, "unknown or missing configuration parameters")
            self.config.update(params)
            return response(name, True)
        if name == "reset_dead_reckoning":
            self.dead_reckoning_resets += 1
            return response(name, True)
        if name in ("calibrate_gyro", "trigger_ping"):
            return response(name, True)
        return response(str(name), False, f"unknown command {name!r}")
