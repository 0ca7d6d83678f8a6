"""uuv-sitl --wall-clock as real processes: the autopilot on its own clock, SITL's devices on theirs.

On the wall clock every nav stamp goes through the mapping a vehicle uses (drivers.timesync):
TIMESYNC with the nav peer for ODOMETRY and ATTITUDE, the DVL's stated delay for its reports.
SITL's devices keep clocks of their own (the nav peer 1000 s ahead and 50 ppm fast, the DVL on
Unix time), so an age taken from arrival alone shows here. Before TIMESYNC and the stated delay
the DVL case below gave 36-38 hard reversals per minute on the paper mission, its samples taken
as fresh while they were 0.19 s old.

A short mission (3 legs, two 45 deg turns, ~70 s) in the paper's current and yaw
disturbance; both cases fly at once, first on SITL's clock, then on the wall clock (instances 30, 31).
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from autopilot.core.geometry.geo import DEFAULT_HOME

pytestmark = pytest.mark.alone  # the wall clock measured is the vehicle computer's, not the other worker's load

POINTS_NE = [(5.0, 0.0), (30.0, 25.0), (30.0, 50.0)]  # m from home; start (0, 0) heading north


def write_mission(path) -> str:
    """A QGC WPL 110 file: home, then the waypoints."""
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{DEFAULT_HOME.lat_deg:.8f}\t{DEFAULT_HOME.lon_deg:.8f}\t0\t1"]
    for k, (n, e) in enumerate(POINTS_NE, start=1):
        lat, lon = DEFAULT_HOME.to_latlon(n, e)
        lines.append(f"{k}\t0\t3\t16\t0\t0\t0\t0\t{lat:.8f}\t{lon:.8f}\t0\t1")
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def start(tmp, name: str, instance: int, mission: str, wall: bool, *extra: str) -> subprocess.Popen:
    d = tmp / name
    # the polyline's legs (WP_FILLET 0, stored as a GCS would set it): this compares the clocks, and
    # on this short mission the corner arcs make the steady state hang on where the vehicle drifted
    # before it was armed (the first corner's arc), which differs between the clocks
    (d / "s").mkdir(parents=True)
    (d / "s" / "params.yaml").write_text("WP_FILLET: 0\n")
    clock = ["--wall-clock"] if wall else ["--speedup", "20"]
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--auto",
            "--quiet",
            *clock,
            "--instance",
            str(instance),
            "--mission",
            mission,
            "--scenario",
            "paper-disturbance",
            "--summary-json",
            str(d / "summary.json"),
            "--state-dir",
            str(d / "s"),
            "--log-dir",
            str(d / "l"),
            *extra,
        ]
    )


def sample_ages_ms(tmp, name: str) -> np.ndarray:
    rows = list(csv.DictReader(next((tmp / name / "l").glob("control_*.csv")).open()))
    return np.array([float(r["nav_meas_age_ms"]) for r in rows if r["armed"] == "1" and r["mode"] == "AUTO"])


def test_on_the_wall_clock_samples_are_dated_at_their_measurement_and_the_thrusters_stay_calm(tmp_path):
    """A DVL 5 Hz 0.19 s behind its ping through the drivers (--sensors), and ODOMETRY 5 Hz 60 ms
    from an INS beside a 50 Hz AHRS (--nav dvl), each on the wall clock and on SITL's clock: the
    ages the autopilot logs on the wall clock are the true ones (the jitter correction alone gave
    0-200 ms for the DVL), and the wall clock flies about as well as SITL's clock does: at most 6
    more hard reversals per minute per thruster (counted from the SET_RPM frames SITL received;
    7 reversals more in this 70 s mission) and a cross-track within 50 % + 2 cm. (The mission's
    start from rest and two turns cost 2-7 reversals a thruster on either clock, measured, and 8
    once on the wall clock in a burst of this shared host's load against 2 on SITL's: a bar of 4
    a minute, 5 reversals, was within that spread; the per-minute target is the paper mission's:
    bench/bench_nav_time.py. The bug gave 36-38 per minute.)"""
    mission = write_mission(tmp_path / "short.waypoints")
    cases = {"dvl": ("--sensors", "--nav", "dvl", "--nav-set", "velocity_latency_s=0.19"), "odometry": ("--nav", "dvl")}
    rcs = {}
    # SITL's clock first, both at once (seconds at 20x; beside the wall-clock ones they would starve
    # them of CPU), then each wall-clock case alone: two of them together are four processes on a
    # 2-core machine, and the timing the test measures would be the machine's load
    batches = [[(name, False) for name in cases]] + [[(name, True)] for name in cases]
    for batch in batches:
        runs = {
            (name, wall): start(tmp_path, f"{name}-{'wall' if wall else 'sim'}", 30 + k, mission, wall, *cases[name])
            for k, (name, wall) in enumerate(batch)
        }
        try:
            rcs.update({key: p.wait(timeout=200) for key, p in runs.items()})
        finally:
            for p in runs.values():
                if p.poll() is None:
                    p.kill()
                    p.wait()
    got = {}
    for (name, wall), rc in rcs.items():
        s = json.loads((tmp_path / f"{name}-{'wall' if wall else 'sim'}" / "summary.json").read_text())
        assert rc == 0 and s["mission_complete"], (name, wall, s)
        got[(name, wall)] = s
    for name in cases:
        w, sim = got[(name, True)], got[(name, False)]
        for side in ("port", "stbd"):
            key = f"reversals_per_min_{side}"
            assert w["thrusters"][key] <= sim["thrusters"][key] + 6.0, (name, w["thrusters"], sim["thrusters"])
        # within a point of SITL's clock, or the issue's own bar of 2 %: how long the vehicle drifts
        # in the current before it is armed differs between the clocks, and with it the first corner
        # (from 5 m off the first waypoint, a tight arc flown slower than the current: 1.25 % once)
        assert w["thrusters"]["saturation_fraction"] <= max(sim["thrusters"]["saturation_fraction"] + 0.01, 0.02), (
            name,
            w["thrusters"],
            sim["thrusters"],
        )
        assert w["xtrack_ss_m"] <= 1.5 * sim["xtrack_ss_m"] + 0.02, (name, w["xtrack_ss_m"], sim["xtrack_ss_m"])
    # a report is first used 0.19 s after its ping at the least (an age taken from arrival reads ~0:
    # the bug this guards against), 0.19 + 0.2 + a tick at the most, plus what SITL's loop falls
    # behind the wall clock on a busy host: one CI run read 213 / 314 / 514 ms (p1 / p50 / p99), its
    # reports ~280 ms apart, where 190 / 300 / 410 is usual; a delay counted twice would read ~600
    dvl = sample_ages_ms(tmp_path, "dvl-wall")
    assert 185.0 <= np.percentile(dvl, 1) and np.percentile(dvl, 99) <= 540.0, np.percentile(dvl, [1, 50, 99])
    odo = sample_ages_ms(tmp_path, "odometry-wall")  # ODOMETRY 60 ms late at 5 Hz: 60 to 280 ms (+ the same)
    assert 55.0 <= np.percentile(odo, 1) and np.percentile(odo, 99) <= 400.0, np.percentile(odo, [1, 50, 99])
