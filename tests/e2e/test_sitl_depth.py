"""Depth on the path the vehicle runs: SITL's vessel heaves (a vehicle file ballasted 1 N heavy),
its flight controller sends SCALED_PRESSURE2 on the nav link on its own clock, the real
uuv-autopilot takes the surface pressure at start-up and reports the depth to a ground station
as ArduSub does (GLOBAL_POSITION_INT relative_alt = -depth, VFR_HUD alt, LOCAL_POSITION_NED z,
SCALED_PRESSURE2). Disarmed, nothing commands the vertical thruster: the vehicle sinks at the
terminal speed of its 1 N, which the test computes from the heave model. Then the paper mission
flown at depth over CAN, the vertical thruster as the third ESC.

Instances 41 and 42 (ports and CAN offset by them)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import replace

import pytest
import yaml
from test_sitl_e2e import Sitl, connect

from autopilot.core.model.heave import Heave
from autopilot.resources import config_file
from sitl.plant.heave import heave_step

INSTANCE = 41


def model_depth(hv: Heave, t_s: float) -> float:
    w = z = 0.0
    for _ in range(round(t_s / 0.02)):
        w, z = heave_step(hv, w, z, 0.0, 0.02, 100.0)
    return z


@pytest.mark.parametrize("nav", ["odometry", "sensors"])
def test_a_sinking_vehicle_reports_its_depth_as_ardusub_does(tmp_path, nav):
    """With ODOMETRY the depth reported is the pressure's; with the drivers (--sensors) the
    onboard estimator's, carried to the tick by the DVL's vertical velocity, its vertical position
    flagged in EKF_STATUS_REPORT with a small ratio."""
    vehicle = yaml.safe_load(config_file("vehicle", "mkii.yaml").read_text())
    vehicle["heave"]["net_buoyancy_n"] = -1.0  # ballasted heavy: it sinks unpowered
    vfile = tmp_path / "heavy.yaml"
    vfile.write_text(yaml.safe_dump(vehicle))
    hv = replace(Heave(), net_buoyancy_n=-1.0)
    extra = ("--sensors",) if nav == "sensors" else ()
    sitl = Sitl(INSTANCE, tmp_path, "--vehicle", str(vfile), "--scenario", "calm", "--depth-sensor", *extra)
    ekf = []  # (stamp, flags, pos_vert_variance)
    try:
        conn = connect(INSTANCE, dialect="ardupilotmega")
        pairs = []  # (autopilot time s, reported depth m) from GLOBAL_POSITION_INT
        others = []  # (the last stamp before it, kind, the depth it says)
        stamp = 0.0
        end = time.monotonic() + 90
        while time.monotonic() < end and (not pairs or pairs[-1][0] < 40.0):
            msg = conn.recv_match(blocking=True, timeout=1.0)
            if msg is None or msg.get_srcSystem() != 1:
                continue
            kind = msg.get_type()
            if hasattr(msg, "time_boot_ms"):
                stamp = msg.time_boot_ms * 1e-3
            if kind == "GLOBAL_POSITION_INT":
                pairs.append((stamp, -msg.relative_alt * 1e-3))
                others.append((stamp, "alt", -msg.alt * 1e-3))  # below the origin, at 0 m in the shipped config
            elif kind == "VFR_HUD":  # no stamp of its own: ATTITUDE (10 Hz) or another came just before
                others.append((stamp, kind, -msg.alt))
            elif kind == "LOCAL_POSITION_NED":
                others.append((stamp, kind, msg.z))
            elif kind == "EKF_STATUS_REPORT":
                ekf.append((stamp, msg.flags, msg.pos_vert_variance))
            elif kind == "SCALED_PRESSURE2":  # hPa: the surface taken at start, water of specific gravity 1
                others.append((stamp, kind, (msg.press_abs - 1013.25) * 100.0 / (1000.0 * 9.80665)))
        conn.close()
    finally:
        sitl.close()
    assert pairs and pairs[-1][0] >= 40.0, "the autopilot's telemetry stopped"
    late = [(t, d) for t, d in pairs if t >= 10.0]
    for t, d in late:  # the surface pressure taken in the first 2 s, when it had sunk < 3 cm
        assert d == pytest.approx(model_depth(hv, t), abs=0.05), t
    assert late[-1][1] > 1.0  # it really went down (0.05 m/s terminal)
    kinds = {k for _, k, _ in others}
    assert kinds == {"alt", "VFR_HUD", "LOCAL_POSITION_NED", "SCALED_PRESSURE2"}, kinds
    for t, kind, d in others:
        if t >= 10.0:  # VFR_HUD up to one ATTITUDE period (2 s of sim time at 20x: 0.1 m) behind its stamp
            assert d == pytest.approx(model_depth(hv, t), abs=0.15 if kind == "VFR_HUD" else 0.06), (kind, t)
    if nav == "odometry":
        assert not ekf  # an external navigator's: no onboard estimator to report
    else:
        late_ekf = [(f, v) for t, f, v in ekf if t >= 10.0]
        assert late_ekf and all(f & 32 and v < 0.2 for f, v in late_ekf), (ekf[:3], ekf[-3:])  # EKF_POS_VERT_ABS


def test_the_paper_mission_at_3_m_then_6_m_over_can(tmp_path):
    """config/missions/paper-dive.waypoints (the paper's waypoints, -3 m to the third, -6 m after)
    under the paper's disturbance, SITL's depth sensor on the nav link: the depth held within
    0.1 m RMS of its reference (NAV_CONTROLLER_OUTPUT alt_error), 6 m reached without more than
    5 % overshoot of the 3 m descent, every thruster (the vertical one's commands counted by
    SITL's third ESC) <= 3 hard reversals a minute."""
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
            "42",
            "--mission",
            str(config_file("missions", "paper-dive.waypoints")),
            "--scenario",
            "paper-disturbance",
            "--depth-sensor",
            "--speedup",
            "20",
            "--summary-json",
            str(out),
            "--state-dir",
            str(tmp_path / "s"),
            "--log-dir",
            str(tmp_path / "l"),
        ],
        timeout=300,
    ).returncode
    s = json.loads(out.read_text())
    assert rc == 0 and s["mission_complete"], s["reason"]
    assert s["depth_rms_m"] <= 0.1 and 5.9 <= s["depth_max_m"] <= 6.0 + 0.05 * 3.0, s
    assert s["thrusters"]["reversals_per_min"] <= 3.0 and s["vertical_thruster"]["reversals_per_min"] <= 3.0, s
    assert s["vertical_thruster"]["thrust_step_rms_n"] > 0.0  # the third ESC was commanded over CAN
    assert s["xtrack_rms_m"] < 0.5, s


def test_the_depth_sensor_lost_at_6_m_surfaces_in_the_time_the_docs_state(tmp_path):
    """paper-dive with SITL's depth stream cut from 200 s (the vehicle at 6 m): the DEPTH failsafe
    takes AUTO to SURFACE, whose open-loop half thrust up brings the vehicle (SITL's truth) from
    6 m to the surface in about 30 s (docs/results.md, "Depth"): within 45 s here."""
    import csv

    from pymavlink import mavutil
    from test_sitl_e2e import arm_and_start, upload_plan

    from autopilot.runtime.storage import load_mission_file

    truth = tmp_path / "truth.csv"
    _, mission = load_mission_file(config_file("missions", "paper-dive.waypoints"))
    sitl = Sitl(
        43,
        tmp_path,
        "--scenario",
        "calm",
        "--depth-sensor",
        "--depth-dropout",
        "200",
        "600",
        "--truth-log",
        str(truth),
    )
    texts, surface_seen, boot_s = [], None, 0.0
    try:
        conn = connect(43)
        assert upload_plan(conn, mission) == mavutil.mavlink.MAV_MISSION_ACCEPTED
        arm_and_start(conn)
        end = time.monotonic() + 240
        while time.monotonic() < end and (surface_seen is None or boot_s < surface_seen + 60.0):
            msg = conn.recv_match(blocking=True, timeout=1.0)
            if msg is None or msg.get_srcSystem() != 1:
                continue
            if msg.get_type() == "STATUSTEXT":
                texts.append(msg.text)
            elif msg.get_type() == "GLOBAL_POSITION_INT":
                boot_s = msg.time_boot_ms * 1e-3  # the autopilot's clock: SITL's simulated time
            elif msg.get_type() == "HEARTBEAT" and msg.custom_mode == 14 and surface_seen is None:
                surface_seen = boot_s  # then 60 s of simulated time
            conn.mav.heartbeat_send(6, 8, 0, 0, 0) if msg.get_type() == "HEARTBEAT" else None
        conn.close()
    finally:
        sitl.close()
    assert surface_seen is not None, texts[-8:]
    assert any("depth not measured (last 6.0 m)" in t for t in texts), texts[-8:]
    rows = [(float(r["t"]), float(r["depth"])) for r in csv.DictReader(truth.open())]
    left = max(t for t, d in rows if d >= 5.9)  # the failsafe: the last instant at 6 m
    up = min((t for t, d in rows if t > left and d <= 0.1), default=None)
    assert up is not None and up - left <= 45.0, (left, up, rows[-3:])
