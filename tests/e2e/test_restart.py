"""The autopilot SIGKILLed mid-mission and restarted: mission and parameters still there, the
vehicle comes back disarmed in HOLD, and the ESCs stopped the thrusters while it was gone."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from test_sitl_e2e import PLAN, CanSniffer, M, arm_and_start, connect

from sitl.cli.uuv_sitl import ports
from sitl.devices.server import LOCKSTEP_PATIENCE_S

INSTANCE = 14


def autopilot(tmp):
    cfg = tmp / "ap.yaml"
    cfg.write_text(
        "can: {interface: udp_multicast, channel: '239.74.163.2', options: {port: %d, hop_limit: 0}}\n"
        % (43113 + INSTANCE)
    )
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "autopilot.runtime.cli",
            "--config",
            str(cfg),
            "--sim-clock",
            "--nav",
            f"udpin:127.0.0.1:{ports(INSTANCE)['nav']}",
            "--gcs",
            f"tcpin:127.0.0.1:{ports(INSTANCE)['tcp']}",
            "--state-dir",
            str(tmp / "state"),
            "--log-dir",
            str(tmp / "logs"),
            "--mission",
            str(PLAN),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def test_sigkill_and_restart(tmp_path):
    sim = subprocess.Popen(
        [sys.executable, "-m", "sitl.cli.uuv_sitl", "--instance", str(INSTANCE), "--speedup", "10", "--quiet"]
    )
    sniff = CanSniffer(INSTANCE)
    sniff.start()
    ap = autopilot(tmp_path)
    try:
        conn = connect(INSTANCE)
        conn.mav.param_set_send(1, 1, b"WP_RADIUS", 2.5, M.MAV_PARAM_TYPE_REAL32)
        arm_and_start(conn)
        reached = set()
        end = time.monotonic() + 60
        while len(reached) < 2 and time.monotonic() < end:
            conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)  # or the GCS failsafe holds it
            msg = conn.recv_match(type="MISSION_ITEM_REACHED", blocking=True, timeout=0.5)
            if msg is not None:
                reached.add(msg.seq)
        assert len(reached) >= 2
        conn.close()
        ap.send_signal(signal.SIGKILL)
        ap.wait(10)
        t_kill = time.monotonic()
        time.sleep(LOCKSTEP_PATIENCE_S + 2.0)
        cfg = tmp_path / "ap.yaml"
        ap = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "autopilot.runtime.cli",
                "--config",
                str(cfg),
                "--sim-clock",
                "--nav",
                f"udpin:127.0.0.1:{ports(INSTANCE)['nav']}",
                "--gcs",
                f"tcpin:127.0.0.1:{ports(INSTANCE)['tcp']}",
                "--state-dir",
                str(tmp_path / "state"),
                "--log-dir",
                str(tmp_path / "logs"),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        conn = connect(INSTANCE)
        hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=20)
        assert not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED and hb.custom_mode == 4  # disarmed, HOLD (Rover number)
        conn.mav.mission_request_list_send(1, 1, 0)
        count = conn.recv_match(type="MISSION_COUNT", blocking=True, timeout=20)
        assert count.count == 8
        conn.mav.param_request_read_send(1, 1, b"WP_RADIUS", -1)
        pv = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=20)
        assert pv.param_id == "WP_RADIUS" and abs(pv.param_value - 2.5) < 1e-6
        conn.close()
    finally:
        for p in (ap, sim):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(15)
                except subprocess.TimeoutExpired:
                    p.kill()
        sniff.stop = True
        sniff.join(5)
    # while the autopilot was dead no command reached the ESCs (they stop after 0.5 s by themselves)
    gap = [f for f in sniff.frames if f[1] >> 8 == 3 and t_kill + 0.2 < f[0] < t_kill + 1.8]
    assert gap == []
    # SITL's lockstep waits LOCKSTEP_PATIENCE_S for the autopilot before it runs on without it; then
    # the motors spin down (0.1 s lag after the ESCs' 0.5 s timeout): under 20 rpm (ERPM 140)
    after = t_kill + LOCKSTEP_PATIENCE_S
    status = [f for f in sniff.frames if f[1] >> 8 == 9 and after + 1.0 < f[0] < after + 1.8]
    assert status and all(abs(int.from_bytes(f[2][:4], "big", signed=True)) < 140 for f in status)
