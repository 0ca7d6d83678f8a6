"""Run the vehicle's GCS service in a background asyncio loop; talk to it with pymavlink."""

from __future__ import annotations

import asyncio
import os
import socket
import threading
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

mavutil.set_dialect("common")

from autopilot.core.geometry.geo import Home  # noqa: E402
from autopilot.core.vehicle.vehicle_state import Health  # noqa: E402
from autopilot.protocol.endpoint import VehicleEndpoint  # noqa: E402
from autopilot.runtime.gcs import GcsService  # noqa: E402
from autopilot.runtime.log_files import DirectoryLogs  # noqa: E402
from autopilot.runtime.storage import FileParamStore, file_mission_store  # noqa: E402

HOME = Home(59.88, 10.65)


def free_port(kind=socket.SOCK_DGRAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class VehicleThread:
    """A GcsService with file stores in ``state_dir``, in its own event loop thread."""

    def __init__(self, urls, state_dir, key=None, item0=None, health=None, log_dir=None):
        self.urls, self.state_dir, self.key, self.item0 = urls, state_dir, key, item0
        self.log_dir = log_dir  # served over the MAVLink log protocol (None: no logs)
        self.health = health or Health(nav_fresh=True, thrusters_ok=True, mission_ready=True, home_set=True)
        self.events = []
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)

    def __enter__(self):
        self.thread.start()
        fut = asyncio.run_coroutine_threadsafe(self._start(), self.loop)
        fut.result(5)
        return self

    async def _start(self):
        params = FileParamStore(self.state_dir)
        missions = file_mission_store(self.state_dir, HOME)
        logs = DirectoryLogs(self.log_dir) if self.log_dir is not None else None
        self.endpoint = VehicleEndpoint(params, missions, item0=self.item0, logs=logs)
        self.endpoint.health = self.health
        self.service = GcsService(self.endpoint, self.urls, self.key, on_event=self.events.append)
        await self.service.start()

    def __exit__(self, *exc):
        asyncio.run_coroutine_threadsafe(self.service.close(), self.loop).result(5)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(5)
        self.loop.close()


def gcs(url, key=None):
    conn = mavutil.mavlink_connection(url, source_system=255, source_component=190, dialect="common")
    if key is not None:
        conn.setup_signing(key, sign_outgoing=True)
    return conn


def wait(conn, types, timeout=3.0, cond=lambda m: True):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = conn.recv_match(type=types, blocking=True, timeout=0.1)
        if m is not None and m.get_srcSystem() == 1 and cond(m):
            return m
    return None


def hello(conn):
    """Wait for the vehicle's heartbeat (sending ours so a udpin/tcp vehicle learns us)."""
    for _ in range(50):
        conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = wait(conn, "HEARTBEAT", 0.2)
        if hb is not None:
            return hb
    raise AssertionError("no heartbeat from the vehicle")


def upload(conn, points, timeout=5.0, legacy=False):
    """Upload waypoints as a GCS does; returns the MISSION_ACK type (or None)."""
    m = mavutil.mavlink
    conn.mav.mission_count_send(1, 1, len(points), 0)
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        msg = conn.recv_match(
            type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True, timeout=0.2
        )
        if msg is None:
            continue
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        if legacy and msg.get_type() == "MISSION_REQUEST_INT":
            continue  # behave like MAVProxy: answer only the legacy request
        lat, lon = points[msg.seq]
        conn.mav.mission_item_int_send(
            1,
            1,
            msg.seq,
            m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            m.MAV_CMD_NAV_WAYPOINT,
            0,
            1,
            0,
            0,
            0,
            0,
            int(round(lat * 1e7)),
            int(round(lon * 1e7)),
            0.0,
            0,
        )
    return None


def download(conn, timeout=5.0):
    conn.mav.mission_request_list_send(1, 1, 0)
    count = wait(conn, "MISSION_COUNT", timeout)
    items = []
    for seq in range(count.count):
        conn.mav.mission_request_int_send(1, 1, seq, 0)
        items.append(wait(conn, "MISSION_ITEM_INT", timeout, lambda m, s=seq: m.seq == s))
    conn.mav.mission_ack_send(1, 1, 0, 0)
    return items


def stop(proc, timeout_s: float = 20.0) -> None:
    """Stop a process the test started as Ctrl-C would (uuv-sitl then stops its autopilot), and
    kill it if it does not end in ``timeout_s``; nothing if it has ended."""
    import signal
    import subprocess

    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(5)
