"""Several GCS links flooding the vehicle with requests while it flies the paper mission in SITL:
the mission completes and the heartbeat keeps its 1 Hz."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

from test_sitl_e2e import PLAN, M, mavutil

from autopilot.runtime.storage import load_mission_file
from sitl.ground_station import run_mission

INSTANCE = 15
TCP = 5760 + 10 * INSTANCE


def flood_round(conn, beats: list) -> int:
    """One round of the flood (also bench/bench_mission_load.py's): 20 x (parameter list, mission
    list, REQUEST_MESSAGE, parameter read), then drain what came back, noting the vehicle's
    heartbeat times in ``beats``. Returns the requests sent."""
    for _ in range(20):
        conn.mav.param_request_list_send(1, 1)
        conn.mav.mission_request_list_send(1, 1, 0)
        conn.mav.command_long_send(
            1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0
        )
        conn.mav.param_request_read_send(1, 1, b"LOS_DELTA", -1)
    while (m := conn.recv_match(blocking=False)) is not None:
        if m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1:
            beats.append(time.monotonic())
    return 80


def flood(url: str, stop: threading.Event, stats: dict, key: str) -> None:
    # a connect tried each second for a minute: the SITL may still be starting on a busy machine
    conn = mavutil.mavlink_connection(
        url, source_system=200 + len(stats), source_component=190, dialect="common", autoreconnect=True, retries=60
    )
    sent, beats = 0, []
    while not stop.is_set():
        sent += flood_round(conn, beats)
        time.sleep(0.02)
    stats[key] = (sent, beats)
    conn.close()


def test_mission_completes_under_a_request_flood(tmp_path):
    sitl = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--instance",
            str(INSTANCE),
            "--mission",
            str(PLAN),
            "--speedup",
            "20",
            "--gcs",
            f"tcpin:127.0.0.1:{TCP + 1}",
            "--gcs",
            f"tcpin:127.0.0.1:{TCP + 2}",
            "--state-dir",
            str(tmp_path / "s"),
            "--log-dir",
            str(tmp_path / "l"),
            "--quiet",
        ]
    )
    stop = threading.Event()
    stats: dict = {}
    try:
        time.sleep(2.0)
        floods = [
            threading.Thread(target=flood, args=(f"tcp:127.0.0.1:{TCP + k}", stop, stats, f"link{k}"), daemon=True)
            for k in (1, 2)
        ]
        for t in floods:
            t.start()
        home, mission = load_mission_file(PLAN)
        t0 = time.monotonic()
        summary = run_mission(f"tcp:127.0.0.1:{TCP}", mission, home, 900.0)
        wall = time.monotonic() - t0
        stop.set()
        for t in floods:
            t.join(10)
    finally:
        stop.set()
        sitl.send_signal(signal.SIGINT)
        try:
            sitl.wait(20)
        except subprocess.TimeoutExpired:
            sitl.kill()
    assert summary.mission_complete, summary.reason
    total = sum(s for s, _ in stats.values())
    rate = total / wall
    print(
        f"\nflood: {total} requests in {wall:.1f} s = {rate:.0f}/s over 2 links; xtrack RMS "
        f"{summary.xtrack_rms_m:.3f} m"
    )
    assert rate > 1000  # thousands of messages a second, as asked
    for _, beats in stats.values():
        gaps = [b - a for a, b in zip(beats, beats[1:])]
        assert len(beats) >= wall - 3 and max(gaps) < 2.0, gaps  # 1 Hz held under the flood
    assert summary.xtrack_rms_m < 0.5


def test_a_gcs_that_answers_every_reply_does_not_starve_the_control_loop(tmp_path):
    """A feedback storm: after the nav-dropout failsafe this GCS sends ARM + AUTO again for every
    ACK or STATUSTEXT it gets, as fast as the vehicle answers (tens of thousands a second between
    the two). The control loop must go on ticking and the failsafe clear when navigation comes
    back. Before the link read TCP 4 KiB at a time, one 256 KiB read of this backlog was ~6 000
    frames in a single callback: sim time stood still for 45 s and memory grew."""
    from test_sitl_e2e import Sitl, arm_and_start, connect

    sitl = Sitl(16, tmp_path, "--nav-dropout", "40", "2")
    try:
        conn = connect(16)
        arm_and_start(conn)
        storm = False
        failsafe_at = cleared_at = None
        sent = 0
        end = time.monotonic() + 90
        while time.monotonic() < end and cleared_at is None:
            if storm:
                conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
                conn.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 3, 0, 0, 0, 0, 0)
                sent += 2
            msg = conn.recv_match(type=["STATUSTEXT", "COMMAND_ACK"], blocking=True, timeout=0.5)
            if msg is None or msg.get_type() != "STATUSTEXT":
                continue
            if msg.text.startswith("Failsafe: navigation"):
                failsafe_at, storm = time.monotonic(), True
            elif msg.text.startswith("Failsafe cleared: nav"):
                cleared_at = time.monotonic()
        conn.close()
    finally:
        sitl.close()
    assert failsafe_at is not None, "the nav dropout never raised its failsafe"
    assert cleared_at is not None, f"failsafe not cleared {time.monotonic() - failsafe_at:.0f} s into the storm"
    print(
        f"\nstorm: {sent} commands sent; failsafe cleared {cleared_at - failsafe_at:.1f} s (wall) after it was raised"
    )
    assert sent > 1000  # it was a storm
    # the 2 s dropout is 0.1 s of wall time at 20x; it clears in ~1 s here, and took 21 s before the fix
    assert cleared_at - failsafe_at < 10.0
