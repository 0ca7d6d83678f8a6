"""The pre-arm checks on the path the vehicle runs: the real uuv-autopilot process against SITL's
ESCs on CAN and its nav link. With the ESCs sending their STATUS_1 only (set up as the old docs
said, without STATUS_4/5: no battery data), the ground station hears "PreArm: Battery 1
unhealthy" at CRITICAL without asking, SYS_STATUS shows the battery monitor present and
unhealthy and the PREARM_CHECK bit down, and an arm command is answered FAILED with "Arm:
Battery 1 unhealthy", as ArduPilot answers. With the frames flowing, PREARM_CHECK comes up.

Instances 44 and 45 (ports and CAN offset by them)."""

from __future__ import annotations

import time

from pymavlink import mavutil
from test_sitl_e2e import Sitl, connect

M = mavutil.mavlink


def watch(conn, seconds: float, until):
    """(STATUSTEXTs, the last SYS_STATUS) from the autopilot until ``until(texts, status)`` or the time is up."""
    texts, status = [], None
    end = time.monotonic() + seconds
    while time.monotonic() < end and not until(texts, status):
        conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        msg = conn.recv_match(type=["STATUSTEXT", "SYS_STATUS"], blocking=True, timeout=0.5)
        if msg is None or msg.get_srcSystem() != 1:
            continue
        if msg.get_type() == "STATUSTEXT":
            texts.append((msg.severity, msg.text))
        else:
            status = msg
    return texts, status


def test_escs_without_their_power_frames_refuse_arming_in_ardupilots_words(tmp_path):
    sitl = Sitl(44, tmp_path, "--scenario", "calm", "--no-power-frames")
    try:
        conn = connect(44)
        texts, status = watch(conn, 60, lambda texts, st: any("PreArm" in t for _, t in texts) and st is not None)
        assert (M.MAV_SEVERITY_CRITICAL, "PreArm: Battery 1 unhealthy") in texts, texts
        batt, pre = M.MAV_SYS_STATUS_SENSOR_BATTERY, M.MAV_SYS_STATUS_PREARM_CHECK
        assert status.onboard_control_sensors_present & (batt | pre) == batt | pre
        assert not status.onboard_control_sensors_health & (batt | pre)
        conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=10)
        assert ack is not None and ack.command == M.MAV_CMD_COMPONENT_ARM_DISARM
        assert ack.result == M.MAV_RESULT_FAILED
        texts, _ = watch(conn, 10, lambda texts, st: any(t.startswith("Arm:") for _, t in texts))
        assert (M.MAV_SEVERITY_CRITICAL, "Arm: Battery 1 unhealthy") in texts, texts
        conn.close()
    finally:
        sitl.close()


def test_with_every_frame_flowing_the_prearm_bit_comes_up(tmp_path):
    sitl = Sitl(45, tmp_path, "--scenario", "calm")
    try:
        conn = connect(45)
        pre = M.MAV_SYS_STATUS_PREARM_CHECK
        texts, status = watch(conn, 60, lambda texts, st: st is not None and st.onboard_control_sensors_health & pre)
        assert status is not None and status.onboard_control_sensors_health & pre, texts
        assert not [t for _, t in texts if t.startswith("PreArm")]
        conn.close()
    finally:
        sitl.close()
