"""Position that stays true: the autopilot's onboard estimator through its real drivers in SITL,
with and without acoustic positioning, bottom lock lost for 60 s across a turn.

  python bench/bench_acoustic.py [--speedup 10] [--seeds 1 2]

Each case runs ``uuv-sitl --autopilot --auto --sensors --mission config/missions/paper.plan
--scenario paper-current --nav dvl --nav-set bottom_lock_lost=[[100, 60]]`` (the loss begins on
the eastbound leg and spans the turn at waypoint 3), once as it is and once with an emulated
Water Linked Underwater GPS (``acoustic_rate_hz=1``, 1.5 s late, sigma 1 m, 10 % multipath
outliers 5-20 m off). From the autopilot's control log (its estimate) against ``--truth-log``:
the estimate's error when the loss ends and at p95 / max, how often the truth lay within the
reported 2 sigma, fixes taken and refused, the largest position step the pilot saw (the logged
position carried to the control instant by its velocity), and the run's summary: true steady
cross-track, hard reversals per minute and saturation.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
LOSS = (100.0, 60.0)
ACOUSTIC = ["acoustic_rate_hz=1", "acoustic_latency_s=1.5", "acoustic_sigma_m=1", "acoustic_outlier_rate=0.1"]


def fly(tmp: Path, speedup: float, acoustic: bool, seed: int, instance: int) -> dict:
    logs, truth, summary = tmp / "logs", tmp / "truth.csv", tmp / "summary.json"
    cmd = [
        sys.executable,
        "-m",
        "sitl.cli.uuv_sitl",
        "--autopilot",
        "--auto",
        "--quiet",
        "--sensors",
        "--instance",
        str(instance),
        "--mission",
        str(ROOT / "config/missions/paper.plan"),
        "--scenario",
        "paper-current",
        "--speedup",
        str(speedup),
        "--nav",
        "dvl",
        "--nav-set",
        f"bottom_lock_lost=[[{LOSS[0]:g}, {LOSS[1]:g}]]",
        "--nav-set",
        f"seed={seed}",
        "--truth-log",
        str(truth),
        "--log-dir",
        str(logs),
        "--summary-json",
        str(summary),
    ]
    for item in ACOUSTIC if acoustic else []:
        cmd += ["--nav-set", item]
    subprocess.run(cmd, cwd=ROOT, timeout=1800, check=False)
    return measure(logs, truth, json.loads(summary.read_text()))


def measure(logs: Path, truth_csv: Path, summary: dict) -> dict:
    truth = np.genfromtxt(truth_csv, delimiter=",", names=True)
    parts = [
        np.genfromtxt(f, delimiter=",", names=True, dtype=None, encoding=None)
        for f in sorted(glob.glob(str(logs / "control_*.csv")))
    ]
    d = np.concatenate(parts)
    d = d[d["armed"] == 1]
    t, x, y, sig = d["t"], d["x"], d["y"], d["pos_sigma_m"]
    # the logged position is the estimate at its own time (the last DVL sample's, t - nav_meas_age):
    # it is compared with the truth then, not at the control instant (1 m/s x 0.1-0.2 s would be
    # counted as error)
    age = np.nan_to_num(d["nav_meas_age_ms"]) * 1e-3
    xt, yt = np.interp(t - age, truth["t"], truth["x"]), np.interp(t - age, truth["t"], truth["y"])
    err = np.hypot(x - xt, y - yt)
    # the position the pilot steers by: the sample carried to the control instant by its velocity
    vn = d["u"] * np.cos(d["psi"]) - d["v"] * np.sin(d["psi"])
    ve = d["u"] * np.sin(d["psi"]) + d["v"] * np.cos(d["psi"])
    px, py = x + vn * age, y + ve * age
    xn, yn = np.interp(t, truth["t"], truth["x"]), np.interp(t, truth["t"], truth["y"])
    steps = np.hypot(np.diff(px), np.diff(py)) - np.hypot(np.diff(xn), np.diff(yn))  # beyond what it moved
    t0 = truth["t"][0]
    k_end = int(np.searchsorted(t, t0 + LOSS[0] + LOSS[1]))
    th = summary.get("thrusters", {})
    return {
        "err_end_of_loss_m": float(err[min(k_end, len(err) - 1)]),
        "err_p95_m": float(np.percentile(err, 95)),
        "err_max_m": float(err.max()),
        "within_2_sigma": float(np.mean(err <= 2.0 * sig)),
        "fixes": int(d["fixes"][-1]),
        "refused": int(d["fixes_refused"][-1]),
        "max_step_m": float(np.max(steps)) if len(steps) else float("nan"),
        "true_xtrack_ss_m": summary.get("true_xtrack_ss_m"),
        "complete": summary.get("mission_complete"),
        "rev_min": th.get("reversals_per_min"),
        "sat": th.get("saturation_fraction"),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speedup", type=float, default=10.0)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    args = ap.parse_args()
    os.environ.setdefault("MAVLINK20", "1")
    print(
        f"{'case':<22}{'seed':>5}{'err@end':>9}{'p95':>7}{'max':>7}{'in 2sig':>8}{'fixes':>7}{'refused':>8}"
        f"{'step':>7}{'true ss':>8}{'rev/min':>8}{'sat':>7}"
    )
    for seed in args.seeds:
        for acoustic in (False, True):
            with tempfile.TemporaryDirectory() as tmp:
                m = fly(Path(tmp), args.speedup, acoustic, seed, 40 + seed % 20)
            name = "acoustic 1 Hz, 10 % out" if acoustic else "DVL + AHRS only"
            print(
                f"{name:<22}{seed:>5}{m['err_end_of_loss_m']:>9.2f}{m['err_p95_m']:>7.2f}{m['err_max_m']:>7.2f}"
                f"{100 * m['within_2_sigma']:>7.0f}%{m['fixes']:>7}{m['refused']:>8}{m['max_step_m']:>7.3f}"
                f"{(m['true_xtrack_ss_m'] or float('nan')):>8.3f}{(m['rev_min'] or float('nan')):>8.1f}"
                f"{100 * (m['sat'] or 0.0):>6.1f}%" + ("" if m["complete"] else "  (not complete)")
            )


if __name__ == "__main__":
    main()
