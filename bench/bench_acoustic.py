"""Position that stays true: the autopilot's onboard estimator through its real drivers in SITL,
with and without acoustic positioning, bottom lock lost for 60 s across a turn.

  python bench/bench_acoustic.py [--speedup 10] [--seeds 1 2 3] [--bias-deg 1.0] [--laps 2] [--baseline REV]

Each case runs ``uuv-sitl --autopilot --auto --sensors --scenario paper-current --nav dvl
--nav-set bottom_lock_lost=[[100, 60]]`` on the paper mission's waypoints (``--laps 2``: out
and back, ~10 minutes), the AHRS ``--bias-deg`` off true north, once as it is and once with the
emulated Water Linked Underwater GPS (``acoustic_rate_hz=1``, 1.5 s late, sigma 1 m, 10 %
multipath outliers 5-20 m off; sitl/devices/ugps_emulator.py follows Water Linked's API: a
tracker's correlated answers, a wandering topside GNSS). From the autopilot's control log (its
estimate, at its own time) against ``--truth-log``, by phase (bottom lock, lock lost, on a
turn's arc, the 10 s after a refused outlier, all): the 2-D coverage (how often the truth lay
inside the reported 2-sigma circle; a filter whose sigma is right covers 86 %, 1 - exp(-2)), the
RMS and maximum error; the largest position step the pilot saw; the heading bias's error at the
end, and 5 and 10 minutes after the first fix with the sigma the estimator gives it; the run's
true steady cross-track, hard reversals per minute and saturation.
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
import same_run

ROOT = Path(__file__).resolve().parents[1]
CODE = same_run.use_code()  # the code under test (cwd of the uuv-sitl child)
LOSS = (100.0, 60.0)
ACOUSTIC = ["acoustic_rate_hz=1", "acoustic_latency_s=1.5", "acoustic_sigma_m=1", "acoustic_outlier_rate=0.1"]


def laps_of(wps: list, laps: int) -> list:
    """The waypoints ``wps`` flown ``laps`` times: out, back, out... (each turning point once)."""
    legs = list(wps)
    for k in range(1, laps):
        legs += (wps[::-1] if k % 2 else wps)[1:]
    return legs


def mission_file(tmp: Path, laps: int) -> Path:
    """The paper mission's waypoints, ``laps`` > 1: out and back (and out...) as one mission."""
    lines = (ROOT / "config/missions/paper.waypoints").read_text().splitlines()
    head, wps = lines[:3], lines[3:]  # header, home, the speed command; then the waypoints
    out = head + ["\t".join([str(2 + i), *w.split("\t")[1:]]) for i, w in enumerate(laps_of(wps, laps))]
    path = tmp / "mission.waypoints"
    path.write_text("\n".join(out) + "\n")
    return path


def fly(tmp: Path, speedup: float, acoustic: bool, seed: int, instance: int, bias_deg: float, laps: int) -> dict:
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
        str(mission_file(tmp, laps)),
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
        "--nav-set",
        f"heading_bias_deg={bias_deg:g}",
        "--truth-log",
        str(truth),
        "--log-dir",
        str(logs),
        "--summary-json",
        str(summary),
    ]
    for item in ACOUSTIC if acoustic else []:
        cmd += ["--nav-set", item]
    subprocess.run(cmd, cwd=CODE, timeout=3600, check=False)
    return measure(logs, truth, json.loads(summary.read_text()), bias_deg)


PHASES = ("lock", "lost", "turns", "outliers", "all")


def phase_masks(d) -> dict:
    """Each phase's ticks: bottom lock, lock lost, on a turn's arc, the 10 s after a refused fix."""
    t, refused = d["t"], d["fixes_refused"]
    after = np.zeros(len(t), bool)
    for k in np.flatnonzero(np.diff(refused) > 0) + 1:
        after |= (t >= t[k]) & (t <= t[k] + 10.0)
    return {
        "lock": d["vel_ok"] == 1,
        "lost": d["vel_ok"] == 0,
        "turns": d["on_arc"] == 1,
        "outliers": after,
        "all": np.ones(len(t), bool),
    }


def measure(logs: Path, truth_csv: Path, summary: dict, bias_deg: float = 0.0) -> dict:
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
    phases = {}
    for name, m in phase_masks(d).items():
        e, sg = err[m], sig[m]
        phases[name] = (
            {
                "share": float(m.mean()),
                "within_2_sigma": float(np.mean(e <= 2.0 * sg)),
                "rms_m": float(np.sqrt(np.mean(e**2))),
                "max_m": float(e.max()),
            }
            if m.any()
            else None
        )
    bias = np.degrees(d["hdg_bias"]) - bias_deg
    bias_sd = np.degrees(d["hdg_bias_sd"])
    taken = np.flatnonzero(d["fixes"] > 0)
    after = {}  # the bias's error and its own sigma 5 and 10 minutes after the first fix
    for minutes in (5, 10):
        k = int(np.searchsorted(t, t[taken[0]] + 60.0 * minutes)) if len(taken) else len(t)
        after[minutes] = (float(bias[k]), float(bias_sd[k])) if k < len(t) else None
    return {
        "phases": phases,
        "bias_err_deg": float(bias[-1]),
        "bias_sd_deg": float(bias_sd[-1]),
        "bias_after": after,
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


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speedup", type=float, default=10.0)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--bias-deg", type=float, default=1.0, help="the AHRS's heading bias (deg)")
    ap.add_argument("--laps", type=int, default=1, help="the paper mission's waypoints out and back this often")
    args = ap.parse_args(argv)
    os.environ.setdefault("MAVLINK20", "1")
    print(
        f"{'case':<24}{'seed':>5}{'err@end':>9}{'max':>7}{'fixes':>7}{'refused':>8}"
        f"{'step':>7}{'bias err':>9}{'bias 5 / 10 min':>26}{'true ss':>8}{'rev/min':>8}{'sat':>7}"
        "   2-D coverage / RMS / max by phase"
    )
    for seed in args.seeds:
        for acoustic in (False, True):
            with tempfile.TemporaryDirectory() as tmp:
                m = fly(Path(tmp), args.speedup, acoustic, seed, 40 + seed % 20, args.bias_deg, args.laps)
            name = "acoustic 1 Hz, 10 % out" if acoustic else "DVL + AHRS only"
            f = lambda what, *a, **k: same_run.figure(f"seed {seed} {name}: {what}", *a, **k)  # noqa: E731
            f("position error p95", m["err_p95_m"], "m")
            f("position error max", m["err_max_m"], "m")
            f("within 2 sigma", 100 * m["within_2_sigma"], "%", "higher", 95)
            f("largest step", m["max_step_m"], "m")
            f("hard reversals", m["rev_min"] or float("nan"), "/min", target=3)
            f("saturated", 100 * (m["sat"] or 0.0), "%")
            by_phase = "  ".join(
                f"{k} {100 * p['within_2_sigma']:.0f}%/{p['rms_m']:.2f}/{p['max_m']:.2f}"
                for k, p in m["phases"].items()
                if p is not None
            )
            bias_after = " / ".join("-" if b is None else f"{b[0]:+.2f} +-{b[1]:.2f}" for b in m["bias_after"].values())
            print(
                f"{name:<24}{seed:>5}{m['err_end_of_loss_m']:>9.2f}{m['err_max_m']:>7.2f}"
                f"{m['fixes']:>7}{m['refused']:>8}{m['max_step_m']:>7.3f}{m['bias_err_deg']:>9.2f}{bias_after:>26}"
                f"{(m['true_xtrack_ss_m'] or float('nan')):>8.3f}{(m['rev_min'] or float('nan')):>8.1f}"
                f"{100 * (m['sat'] or 0.0):>6.1f}%   {by_phase}" + ("" if m["complete"] else "  (not complete)")
            )


if __name__ == "__main__":
    same_run.main(main)
