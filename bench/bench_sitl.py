"""The paper mission end to end in SITL (real processes) against uuv-sim, and the speedup limit.

  python bench/bench_sitl.py [--speedups 20 40 80 120] [--scenario paper-current] [--baseline REV]

For each speedup: uuv-sitl --autopilot --auto on config/missions/paper.plan, its summary
(mission complete, xtrack RMS / max from GLOBAL_POSITION_INT, sim and wall time), and from the
autopilot's control log whether its loop held 50 Hz of simulated time (share of control ticks
exactly 20 ms of sim time after the previous one). Compared with uuv-sim's xtrack_rms_m for
the same scenario and controller (the in-process loop, no I/O): the tolerance stated in the
docs/results.md is 0.05 m on the RMS.
"""

from __future__ import annotations

import argparse
import glob
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
import same_run  # noqa: E402

same_run.use_code()

from dataclasses import replace  # noqa: E402

from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.sim.closed_loop import simulate  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--speedups", type=float, nargs="+", default=[20, 40, 80, 120])
    ap.add_argument("--scenario", default="paper-current")
    args = ap.parse_args(argv)
    # the autopilot in SITL flies its own parameters (corner arcs): uuv-sim without the scenario's
    # parameter overrides (the paper's scenarios keep the paper's legs) flies the same
    ref = simulate(replace(load_scenario(args.scenario), params={}), "ds-adrc", record=False).metrics
    print(
        f"uuv-sim {args.scenario}: xtrack RMS {ref.xtrack_rms_m:.3f} m, max {ref.xtrack_max_m:.3f} m, "
        f"{ref.duration_s:.0f} s"
    )
    print(
        f"{'speedup':>7s} {'complete':>8s} {'RMS (m)':>8s} {'dRMS (m)':>8s} {'max (m)':>8s} {'sim s':>6s} "
        f"{'wall s':>6s} "
        f"{'x real':>6s} {'50 Hz held':>10s}"
    )
    for i, s in enumerate(args.speedups):
        with tempfile.TemporaryDirectory() as d:
            summary = Path(d) / "s.json"
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "sitl.cli.uuv_sitl",
                    "--autopilot",
                    "--auto",
                    "--quiet",
                    "--instance",
                    str(20 + i),
                    "--mission",
                    str(ROOT / "config" / "missions" / "paper.plan"),
                    "--scenario",
                    args.scenario,
                    "--speedup",
                    str(s),
                    "--summary-json",
                    str(summary),
                    "--log-dir",
                    f"{d}/logs",
                    "--state-dir",
                    f"{d}/state",
                ],
                timeout=900,
                check=False,
            )
            r = json.loads(summary.read_text()) if summary.exists() else {}
            held = float("nan")
            logs = glob.glob(f"{d}/logs/control_*.csv")
            if logs:
                t = np.genfromtxt(logs[0], delimiter=",", names=True, usecols=(0,))["t"]
                dt = np.diff(t[np.isfinite(t)])
                held = float(np.mean(np.abs(dt - 0.02) < 1e-6)) if dt.size else float("nan")
        rms = r.get("xtrack_rms_m") or float("nan")
        wall = r.get("wall_s") or float("nan")
        sim = r.get("duration_sim_s") or float("nan")
        same_run.figure(f"{s:g}x: xtrack RMS over uuv-sim's", rms - ref.xtrack_rms_m, "m")
        same_run.figure(f"{s:g}x: real time reached", sim / wall, "x", "higher", s)
        same_run.figure(f"{s:g}x: ticks 20 ms apart", 100 * held, "%", "higher")
        print(
            f"{s:7g} {str(r.get('mission_complete')):>8s} {rms:8.3f} {rms - ref.xtrack_rms_m:+8.3f} "
            f"{(r.get('xtrack_max_m') or float('nan')):8.3f} {sim:6.0f} {wall:6.1f} {sim / wall:6.1f} {held:10.1%}"
        )
    return 0


if __name__ == "__main__":
    same_run.main(main)
