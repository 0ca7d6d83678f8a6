"""The bring-up path a team runs, end to end: uuv-sitl flies a vehicle the autopilot does not know
(config/vehicle/survey-pod.yaml: every coefficient off the MkII's by up to 40 %, thrust astern
70 %, a slower spin-down) through the real uuv-autopilot's SYSID mode, over CAN, with a DVL's
navigation on its own clock and a depth sensor (so the heave segments are flown too);
uuv-identify fits the autopilot's control log and meets the
issue's targets against the vehicle file's truth; uuv-tune tunes on the fit; the parameters go
to the vehicle over MAVLink the way MAVProxy's `param load` sends them (pymavlink's mavparm);
and the vehicle, restarted with the fit's vehicle file and its own sensors, flies the paper
mission with them."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
INSTANCE = 38


def sitl(*args, tmp: Path, timeout: float = 1200) -> subprocess.CompletedProcess:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--vehicle",
            "survey-pod",
            "--speedup",
            "10",
            "--instance",
            str(INSTANCE),
            "--log-dir",
            str(tmp / "logs"),
            "--state-dir",
            str(tmp / "state"),
            "--quiet",
            *args,
        ],
        cwd=ROOT,
        timeout=timeout,
    )


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sysid")
    run = sitl(
        "--sysid",
        "--scenario",
        "calm",
        "--nav",
        "dvl",
        "--depth-sensor",
        "--summary-json",
        str(tmp / "summary.json"),
        tmp=tmp,
    )
    summary = json.loads((tmp / "summary.json").read_text())
    assert run.returncode == 0 and summary["sysid_complete"], summary
    # every step of the manoeuvre waited for the autopilot's answer: the log is decided by sim
    # time, not by how fast this machine ran the lockstep
    assert summary["sitl"]["lockstep_gave_up"] == 0, summary["sitl"]
    out = tmp / "pod.yaml"
    logs = sorted((tmp / "logs").glob("control_*.csv"))
    fit = subprocess.run(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_identify",
            *map(str, logs),
            "--prior",
            "mkii",
            "--out",
            str(out),
            "--params-out",
            str(tmp / "found.yaml"),
            "--json",
            str(tmp / "fit.json"),
        ],
        cwd=ROOT,
        timeout=600,
        capture_output=True,
        text=True,
    )
    assert fit.returncode == 0, fit.stderr
    return tmp, summary, json.loads((tmp / "fit.json").read_text()), out


def test_sysid_through_the_autopilot_identifies_the_unknown_vehicle(flown):
    from sitl.scenarios.vehicle import load_vehicle

    _, summary, res, out = flown
    assert summary["thrusters"]["reversals_per_min"] <= 3.0  # the manoeuvre is gentle on the thrusters too
    true = load_vehicle("survey-pod").hull
    b_s, b_y = res["b0_surge"], res["b0_yaw"]
    for name, got, truth, rel in (
        ("b0 surge", b_s, true.b_surge, 0.05),
        ("b0 yaw", b_y, true.b_yaw, 0.05),
        ("d11", res["d11_at_1ms"], true.X_u + true.X_uu, 0.10),
    ):
        assert got["value"] == pytest.approx(truth, rel=rel), name
        assert abs(got["value"] - truth) <= 3.0 * got["se"], name
    c = res["coefficients"]
    for name, truth, rel in (
        ("m11", true.m11, 0.10),
        ("m22", true.m22, 0.10),
        ("m66", true.m66, 0.10),
        ("astern_ratio", 0.7, 0.05),
    ):
        assert c[name]["value"] == pytest.approx(truth, rel=rel), name
    assert res["spin_down_s"] == pytest.approx(0.2, rel=0.1)
    # the parameters found, as a file laid over a vehicle's configuration
    from autopilot.runtime.settings import load_app_config

    tmp = out.parent
    (tmp / "mine.yaml").write_text("mavlink: {sysid: 4}\n")
    cfg = load_app_config([tmp / "mine.yaml", tmp / "found.yaml"])
    assert cfg.sysid == 4 and cfg.params["THR_ASTERN"] == pytest.approx(0.7, rel=0.05)
    assert cfg.params["ADH_B0"] == pytest.approx(b_y["value"], rel=1e-4) and cfg.params["THR_TAU_DN"] > 0
    identified = load_vehicle(str(out))  # the file written is a vehicle file the simulators fly
    assert identified.thrusters.astern_ratio == pytest.approx(0.7, rel=0.05)
    assert yaml.safe_load(out.read_text())["identified"]["b0_yaw"]["param"] == "ADH_B0"
    # the heave segment, fitted against the pod's heave (m33 = 48 + 26.88 kg, B_net 1 N), not the
    # MkII prior's (78.4 kg, 2 N); the damping's split is not asserted (docs/identification.md)
    pod = load_vehicle("survey-pod").heave
    hv = res["heave"]
    assert hv["coefficients"]["m33"]["value"] == pytest.approx(pod.m33, rel=0.10)
    assert hv["coefficients"]["net_buoyancy_n"]["value"] == pytest.approx(pod.net_buoyancy_n, abs=0.2)
    assert hv["b0_heave"]["param"] == "ADZ_B0" and hv["b0_heave"]["value"] == pytest.approx(1.0 / pod.m33, rel=0.10)
    assert not identified.heave.assumed and identified.heave.m33 == pytest.approx(pod.m33, rel=0.10)
    assert identified.vertical == load_vehicle("mkii").vertical  # the vertical thruster: the prior's


def test_tuned_on_the_fit_loaded_over_mavlink_and_flown(flown, tmp_path):
    from pymavlink.mavparm import MAVParmDict

    from sitl.ground_station import gcs_link

    _, _, res, vehicle_file = flown
    # tuned on a short mission (the bench tunes on the paper's, with 2000 runs)
    short = tmp_path / "short.yaml"
    short.write_text(
        "name: short\npath: [[25, 0], [25, 25]]\nspeed_ms: 1.0\nmax_time_s: 90\n"
        "environment: {current: {speed_ms: 0.2, direction_deg: 90}}\n"
    )
    parm = tmp_path / "tuned.parm"
    tune = subprocess.run(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_tune",
            str(vehicle_file),
            "--scenario",
            str(short),
            "--runs",
            "19",
            "--workers",
            "2",
            "--mavproxy",
            str(parm),
            "--quiet",
        ],
        cwd=ROOT,
        timeout=900,
    )
    assert tune.returncode in (0, 1) and parm.exists()  # 1: no candidate met the limits on so few runs
    tuned = {
        line.split()[0]: float(line.split()[1]) for line in parm.read_text().splitlines() if not line.startswith("#")
    }
    assert tuned["ADH_B0"] == pytest.approx(res["b0_yaw"]["value"], rel=1e-4) and tuned["THR_ASTERN"] < 0.75

    state = tmp_path / "vehicle"
    up = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--vehicle",
            "survey-pod",
            "--instance",
            str(INSTANCE),
            "--state-dir",
            str(state / "state"),
            "--log-dir",
            str(state / "logs"),
            "--quiet",
        ],
        cwd=ROOT,
    )
    try:
        conn = gcs_link(
            f"tcp:127.0.0.1:{5760 + 10 * INSTANCE}", alive=lambda: up.poll() is None
        )  # waits for it to listen
        assert conn.wait_heartbeat(timeout=120) is not None
        assert MAVParmDict().load(str(parm), mav=conn, check=False)  # MAVProxy's `param load`: PARAM_SET each
        got = {}
        end = time.monotonic() + 120
        while time.monotonic() < end and len(got) < len(tuned):
            for name in set(tuned) - set(got):
                conn.mav.param_request_read_send(1, 1, name.encode(), -1)
            m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
            if m is not None and m.param_id in tuned:
                got[m.param_id] = m.param_value
        conn.close()
    finally:
        up.terminate()
        up.wait(30)
    assert got == pytest.approx(tuned, rel=1e-5)  # the vehicle holds them (float32 on the wire)

    # restarted with the same state: the accepted parameters fly the paper mission, the autopilot
    # given the fit's vehicle file and navigating by its sensors, so its estimator learns the
    # current with the fit's water model (what LOS_SS_SRC = 1, if chosen, steers by)
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--auto",
            "--vehicle",
            "survey-pod",
            "--autopilot-vehicle",
            str(vehicle_file),
            "--sensors",
            "--scenario",
            "paper-disturbance",
            "--mission",
            str(ROOT / "config/missions/paper.plan"),
            "--speedup",
            "10",
            "--instance",
            str(INSTANCE),
            "--state-dir",
            str(state / "state"),
            "--log-dir",
            str(state / "logs2"),
            "--quiet",
            "--summary-json",
            str(tmp_path / "m.json"),
        ],
        cwd=ROOT,
        timeout=1200,
    )
    m = json.loads((tmp_path / "m.json").read_text())
    assert run.returncode == 0 and m["mission_complete"], m
    assert m["thrusters"]["reversals_per_min"] <= 3.0, m["thrusters"]
