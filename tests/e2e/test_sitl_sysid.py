"""The identification path a team runs, end to end: uuv-sitl flies a vehicle the autopilot does not
know (config/vehicle/survey-pod.yaml: every coefficient off the MkII's by up to 40 %, thrust astern
70 %, a slower spin-down) through the real uuv-autopilot's SYSID mode, over CAN, with a DVL's
navigation on its own clock; uuv-identify fits the autopilot's control log; the fit meets the
issue's targets against the vehicle file's truth."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
INSTANCE = 38


def test_sysid_through_the_autopilot_identifies_the_unknown_vehicle(tmp_path):
    from sitl.vehicle import load_vehicle

    run = subprocess.run([sys.executable, "-m", "sitl.sitl_cli", "--autopilot", "--sysid", "--vehicle", "survey-pod",
                          "--scenario", "calm", "--nav", "dvl", "--speedup", "10", "--instance", str(INSTANCE),
                          "--log-dir", str(tmp_path / "logs"), "--state-dir", str(tmp_path / "state"), "--quiet",
                          "--summary-json", str(tmp_path / "summary.json")], cwd=ROOT, timeout=600)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert run.returncode == 0 and summary["sysid_complete"], summary
    assert summary["thrusters"]["reversals_per_min"] <= 3.0  # the manoeuvre is gentle on them too
    logs = sorted((tmp_path / "logs").glob("control_*.csv"))
    out = tmp_path / "pod.yaml"
    fit = subprocess.run([sys.executable, "-m", "sitl.identify_cli", *map(str, logs), "--prior", "mkii",
                          "--out", str(out), "--json", str(tmp_path / "fit.json")], cwd=ROOT, timeout=120,
                         capture_output=True, text=True)
    assert fit.returncode == 0, fit.stderr
    res = json.loads((tmp_path / "fit.json").read_text())
    true = load_vehicle("survey-pod").hull
    b_s, b_y = res["b0_surge"], res["b0_yaw"]
    for name, got, truth, rel in (("b0 surge", b_s, true.b_surge, 0.05), ("b0 yaw", b_y, true.b_yaw, 0.05),
                                  ("d11", res["d11_at_1ms"], true.X_u + true.X_uu, 0.10)):
        assert got["value"] == pytest.approx(truth, rel=rel), name
        assert abs(got["value"] - truth) <= 3.0 * got["se"], name
    c = res["coefficients"]
    for name, truth, rel in (("m11", true.m11, 0.10), ("m22", true.m22, 0.10), ("m66", true.m66, 0.10),
                             ("astern_ratio", 0.7, 0.05)):
        assert c[name]["value"] == pytest.approx(truth, rel=rel), name
    assert res["spin_down_s"] == pytest.approx(0.2, rel=0.1)
    # the file written is a vehicle file the simulators fly
    identified = load_vehicle(str(out))
    assert identified.thrusters.astern_ratio == pytest.approx(0.7, rel=0.05)
    assert yaml.safe_load(out.read_text())["identified"]["b0_yaw"]["param"] == "ADH_B0"
