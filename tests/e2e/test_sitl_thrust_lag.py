"""The motors' lag told to the observers, on the path the vehicle runs: uuv-sitl flies the MkII
with thrusters that spin down three times slower than up (0.1 s up, 0.3 s down) against the real
uuv-autopilot over CAN, the lags stored in its parameters (STATE_DIR/params.yaml, as after a
PARAM_SET or MAVProxy's `param load`). Not told them, the same run reversed the thrusters
18.7 / 26.7 times a minute (1.1 % of steps at a limit, steady 0.035 m); told, 1.3 / 1.1 and
0.015 m, the symmetric thrusters' figures (`uuv-sitl --vehicle FILE --speedup 10`, ideal nav).

Instance 39 (ports and CAN offset by it)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import yaml

from autopilot.resources import config_file

ROOT = Path(__file__).resolve().parents[2]


def test_told_the_motors_lag_the_autopilot_keeps_slow_thrusters_calm(tmp_path):
    vehicle = yaml.safe_load(config_file("vehicle", "mkii.yaml").read_text())
    vehicle["thrusters"]["spin_down_s"] = 0.3
    vfile = tmp_path / "mkii-slow-spin-down.yaml"
    vfile.write_text(yaml.safe_dump(vehicle))
    (tmp_path / "state").mkdir()
    (tmp_path / "state" / "params.yaml").write_text("THR_TAU_UP: 0.1\nTHR_TAU_DN: 0.3\n")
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
            "39",
            "--mission",
            str(config_file("missions", "paper.plan")),
            "--scenario",
            "paper-disturbance",
            "--vehicle",
            str(vfile),
            "--speedup",
            "10",
            "--summary-json",
            str(out),
            "--state-dir",
            str(tmp_path / "state"),
            "--log-dir",
            str(tmp_path / "logs"),
        ],
        cwd=ROOT,
        timeout=240,
    ).returncode
    s = json.loads(out.read_text())
    assert rc == 0 and s["mission_complete"], s
    th = s["thrusters"]
    assert max(th["reversals_per_min_port"], th["reversals_per_min_stbd"]) <= 3.0, th
    # alone 0.2 % at a limit and 0.015 m; in a loaded full suite 0.8 % (SITL's lockstep is bounded:
    # a late command acts a step later); untold, 1.1 % and 0.035 m: the reversals tell them apart
    assert th["saturation_fraction"] <= 0.02, th
    assert s["xtrack_ss_m"] <= 0.03, s
