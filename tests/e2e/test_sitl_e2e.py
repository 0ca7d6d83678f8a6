"""uuv-sitl --autopilot as real processes; a pymavlink GCS flies the paper mission; CAN sniffed.

Each test uses its own SITL instance number (ports and CAN multicast port offset by it).
"""

from __future__ import annotations

import os
import signal
import struct
import subprocess
import sys
import threading
import time

import numpy as np

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from autopilot.config import Params  # noqa: E402
from autopilot.core.mission.items import plan_legs  # noqa: E402
from autopilot.resources import config_file  # noqa: E402
from autopilot.runtime.storage import load_mission_file  # noqa: E402
from sitl.devices.server import can_bus_for_instance  # noqa: E402
from sitl.ground_station import PlannedPath  # noqa: E402

mavutil.set_dialect("common")
M = mavutil.mavlink
PLAN = config_file("missions", "paper.plan")


class Sitl:
    def __init__(self, instance, tmp, *extra):
        self.instance = instance
        self.p = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "sitl.cli.uuv_sitl",
                "--autopilot",
                "--instance",
                str(instance),
                "--mission",
                str(PLAN),
                "--speedup",
                "20",
                "--state-dir",
                str(tmp / "state"),
                "--log-dir",
                str(tmp / "logs"),
                "--quiet",
                *extra,
            ]
        )

    def close(self):
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGINT)
            try:
                self.p.wait(20)
            except subprocess.TimeoutExpired:
                self.p.kill()


class CanSniffer(threading.Thread):
    def __init__(self, instance):
        super().__init__(daemon=True)
        import can

        iface, group, opts = can_bus_for_instance(instance)
        self.bus = can.Bus(interface=iface, channel=group, **opts)
        self.frames = []  # (monotonic, arbitration id, data)
        self.stop = False

    def run(self):
        while not self.stop:
            m = self.bus.recv(timeout=0.2)
            if m is not None:
                self.frames.append((time.monotonic(), m.arbitration_id, bytes(m.data)))
        self.bus.shutdown()


def connect(instance, timeout=60, dialect="common"):
    # pymavlink tries a TCP connect `retries` times a second apart (3 by default): give the SITL
    # process the whole timeout to start listening, as a slow machine may need
    conn = mavutil.mavlink_connection(
        f"tcp:127.0.0.1:{5760 + 10 * instance}",
        source_system=255,
        source_component=190,
        dialect=dialect,
        autoreconnect=True,
        retries=timeout,
    )
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if hb is not None and hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1:
            return conn
    raise AssertionError("no heartbeat from the autopilot")


def upload_plan(conn, mission):
    conn.mav.mission_count_send(1, 1, len(mission), 0)
    end = time.monotonic() + 20
    while time.monotonic() < end:
        msg = conn.recv_match(
            type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True, timeout=0.5
        )
        if msg is None:
            continue
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        it = mission.items[msg.seq]
        scale = 1e7 if it.frame in (0, 3, 5, 6) else 1e4
        conn.mav.mission_item_int_send(
            1,
            1,
            msg.seq,
            it.frame,
            it.command,
            0,
            1,
            it.param1,
            it.param2,
            it.param3,
            it.param4,
            int(round(it.x * scale)),
            int(round(it.y * scale)),
            it.z,
            0,
        )
    return None


def arm_and_start(conn, timeout=60):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
        if ack is not None and ack.command == 400 and ack.result == M.MAV_RESULT_ACCEPTED:
            conn.mav.command_long_send(1, 1, M.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
            return
    raise AssertionError("the vehicle would not arm")


def reversals_per_minute_from_frames(frames, pole_pairs=7):
    """Hard reversals per minute of each thruster, counted from the sniffed VESC SET_RPM frames
    (one per thruster per 20 ms step of sim time, lockstep), from its first non-zero command on."""
    out = {}
    for node in (1, 2):
        rpm = np.array([struct.unpack(">i", f[2][:4])[0] / pole_pairs for f in frames if f[1] == (3 << 8) | node])
        moving = np.nonzero(rpm)[0]
        rpm = rpm[moving[0] : moving[-1] + 1] if moving.size else rpm[:0]
        thrust = 80.0 * (rpm / 2000.0) * np.abs(rpm / 2000.0)
        side = np.where(thrust > 20.0, 1, np.where(thrust < -20.0, -1, 0))
        marked = side[side != 0]
        minutes = len(rpm) * 0.02 / 60.0
        out[node] = int(np.count_nonzero(marked[1:] != marked[:-1])) / minutes if minutes else 0.0
    return out


def fly_paper_mission(tmp_path, instance, *extra):
    """Upload the plan, arm, start, follow to 'mission complete'; returns (xtrack list, CAN frames)."""
    home, mission = load_mission_file(PLAN)
    legs = plan_legs(mission, home)
    sniff = CanSniffer(instance)
    sniff.start()
    sitl = Sitl(instance, tmp_path, *extra)
    try:
        conn = connect(instance)
        assert upload_plan(conn, mission) == M.MAV_MISSION_ACCEPTED
        arm_and_start(conn)
        reached, xt, texts = set(), [], []
        start = None
        # no wall-clock budget for the mission itself (a busy machine runs the lockstep slower, not
        # differently): it fails when the vehicle's own clock stops for 60 s, or after 15 minutes
        end, stalled, boot_ms = time.monotonic() + 900, time.monotonic() + 60, -1
        done = False
        while time.monotonic() < min(end, stalled) and not done:
            msg = conn.recv_match(blocking=True, timeout=1.0)
            if msg is None or msg.get_srcSystem() != 1:
                continue
            kind = msg.get_type()
            if getattr(msg, "time_boot_ms", -1) > boot_ms:
                boot_ms, stalled = msg.time_boot_ms, time.monotonic() + 60
            if kind == "MISSION_ITEM_REACHED":
                reached.add(msg.seq)
            elif kind == "STATUSTEXT":
                texts.append(msg.text)
                done = "mission complete" in msg.text
            elif kind == "GLOBAL_POSITION_INT":
                p = np.array(home.to_ne(msg.lat * 1e-7, msg.lon * 1e-7))
                if start is None:  # the path the vehicle means to fly: legs and corner arcs, default parameters
                    start, path = p, PlannedPath(legs, p, Params())
                xt.append(path.cross_track(min(len(reached), len(legs) - 1), p))
            conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0) if kind == "HEARTBEAT" else None
        assert done, f"no 'mission complete' (the vehicle at {boot_ms / 1e3:.0f} s); statustexts: {texts[-8:]}"
        assert reached == set(legs.item_seq)  # every waypoint, by its mission item number
        conn.close()
    finally:
        sitl.close()
        sniff.stop = True
        sniff.join(5)
    return np.abs(np.array(xt)), sniff.frames


def test_paper_mission_end_to_end_with_can_traffic(tmp_path):
    xt, frames = fly_paper_mission(tmp_path, 11)
    assert np.sqrt(np.mean(xt**2)) < 0.5 and xt.max() < 3.0  # uuv-sim: RMS 0.235 m, max 1.99 m (calm: less)
    # the thrusters as the ESCs see them: before navigation timing, 1 184 reversals in 311 s
    rev = reversals_per_minute_from_frames(frames)
    assert rev[1] <= 3.0 and rev[2] <= 3.0, rev
    cmds = [f for f in frames if f[1] >> 8 == 3]
    status = [f for f in frames if f[1] >> 8 == 9]
    assert {f[1] & 0xFF for f in cmds} == {1, 2, 3} and {f[1] & 0xFF for f in status} == {1, 2, 3}  # 3: vertical
    assert max(abs(struct.unpack(">i", f[2][:4])[0]) for f in cmds) > 0  # thrust was commanded
    # a 2-D mission at the surface never turns the vertical thruster (the surface is held, buoyant)
    assert all(struct.unpack(">i", f[2][:4])[0] == 0 for f in cmds if f[1] & 0xFF == 3)
    assert_dataflash_log_is_the_csv(tmp_path / "logs")


def assert_dataflash_log_is_the_csv(logs):
    """The DataFlash control log beside the CSV (runtime.dataflash), read by pymavlink's DFReader:
    every row of the CSV, every column, in its .bin (the CSV to 6 digits, the .bin in float32),
    and the mission's modes and events in ArduPilot's records."""
    import csv
    import math

    from pymavlink import DFReader

    (csv_path,), (bin_path,) = logs.glob("control_*.csv"), logs.glob("control_*.bin")
    r = DFReader.DFReader_binary(str(bin_path))
    ticks, modes, events = {}, [], []
    while (m := r.recv_msg()) is not None:
        kind = m.get_type()
        if kind.startswith("TK"):
            ticks.setdefault(m.TimeUS, {}).update(m.to_dict())
        elif kind == "MODE":
            modes.append(r.flightmode)
        elif kind == "EV":
            events.append(m.Id)
    rows = list(csv.DictReader(csv_path.open()))
    assert len(rows) > 1000 and len(ticks) == len(rows)
    for row in rows:
        got = ticks[round(float(row["t"]) * 1e6)]
        for c, text in row.items():
            if c == "t":
                continue
            if c == "mode":
                assert got[c] == text
                continue
            want = float(text)
            assert (math.isnan(got[c]) and math.isnan(want)) or math.isclose(
                got[c], want, rel_tol=1e-5, abs_tol=1e-3
            ), (
                c,
                got[c],
                text,
            )
    assert "AUTO" in modes and 10 in events  # armed, then flown in AUTO


def test_a_5_hz_dvl_with_an_ahrs_flies_the_mission_without_slamming_the_thrusters(tmp_path):
    """--nav dvl: ODOMETRY at 5 Hz stamped 60 ms in the past, ATTITUDE at 50 Hz, noise; the paper's
    current and disturbance. Reversals counted from the SET_RPM frames on the bus."""
    xt, frames = fly_paper_mission(tmp_path, 17, "--nav", "dvl", "--scenario", "paper-disturbance")
    assert np.sqrt(np.mean(xt**2)) < 0.6 and xt.max() < 3.0
    rev = reversals_per_minute_from_frames(frames)
    assert rev[1] <= 3.0 and rev[2] <= 3.0, rev
    import csv

    rows = list(csv.DictReader(next((tmp_path / "logs").glob("control_*.csv")).open()))
    ages = np.array([float(r["nav_meas_age_ms"]) for r in rows if r["armed"] == "1"])
    assert 55 < np.median(ages) < 200  # the autopilot saw the DVL's samples as 60-260 ms old


def test_nav_dropout_stops_the_thrusters(tmp_path):
    sniff = CanSniffer(12)
    sniff.start()
    # no ODOMETRY from 100 s to 160 s of sim time (5-8 s of wall at speedup 20): armed and moving by then.
    # The window checked below (0.1-1.0 s of wall after the STATUSTEXT) must lie inside the dropout
    # even when the STATUSTEXT is late: once navigation returns, HOLD keeps station and thrust comes back.
    sitl = Sitl(12, tmp_path, "--nav-dropout", "100", "60")
    try:
        conn = connect(12)
        arm_and_start(conn)
        texts = []
        end = time.monotonic() + 60
        t_fs = None
        while time.monotonic() < end:
            msg = conn.recv_match(type="STATUSTEXT", blocking=True, timeout=1.0)
            if msg is not None:
                texts.append(msg.text)
                if "navigation stale" in msg.text:
                    t_fs = time.monotonic()
                    break
        assert t_fs is not None, f"no navigation failsafe; statustexts: {texts}"
        time.sleep(1.0)  # into the dropout
        conn.close()
    finally:
        sitl.close()
        sniff.stop = True
        sniff.join(5)
    after = [
        struct.unpack(">i", f[2][:4])[0] for f in sniff.frames if f[1] >> 8 == 3 and t_fs + 0.1 < f[0] < t_fs + 1.0
    ]
    before = [struct.unpack(">i", f[2][:4])[0] for f in sniff.frames if f[1] >> 8 == 3 and f[0] < t_fs - 0.2]
    assert after and all(v == 0 for v in after), "thrust must be zero while navigation is stale"
    assert any(v != 0 for v in before)


def test_auto_exits_non_zero_when_an_esc_dies(tmp_path):
    out = tmp_path / "summary.json"
    rc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--auto",
            "--quiet",
            "--instance",
            "13",
            "--mission",
            str(PLAN),
            "--speedup",
            "20",
            "--esc-dead",
            "stbd",
            "60",
            "--summary-json",
            str(out),
            "--state-dir",
            str(tmp_path / "s"),
            "--log-dir",
            str(tmp_path / "l"),
        ],
        timeout=180,
    ).returncode
    import json

    summary = json.loads(out.read_text())
    assert rc == 1 and summary["mission_complete"] is False
    assert "stbd" in summary["reason"] or "Disarmed" in summary["reason"]


def test_auto_prints_plain_progress_lines_when_piped(tmp_path):
    """Under systemd or a pipe there is no terminal: --auto still says where it is, a line every 5 s."""
    plan = tmp_path / "short.waypoints"
    plan.write_text(
        "QGC WPL 110\n"
        "0\t1\t0\t16\t0\t0\t0\t0\t59.88000000\t10.65000000\t0.0\t1\n"
        "1\t0\t3\t16\t0\t0\t0\t0\t59.88054000\t10.65000000\t0.0\t1\n"
    )  # 60 m north
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--auto",
            "--instance",
            "18",
            "--mission",
            str(plan),
            "--speedup",
            "5",
            "--state-dir",
            str(tmp_path / "s"),
            "--log-dir",
            str(tmp_path / "l"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("leg 1 of 1")]
    assert len(lines) >= 2 and "\r" not in out.stdout  # plain lines, several during the ~13 s of wall time
    assert "mission complete" in out.stdout and "hard reversals per minute" in out.stdout
    assert "uuv-autopilot: stopped after" in out.stdout  # stopped by SIGINT at the end, not SIGKILLed
