"""How fast acoustic fixes can tell an AHRS's heading bias: the estimator as shipped beside the same
filter told the simulated errors exactly, so a slow bias is put down to the filter or to the
information in the fixes.

  python bench/bench_heading_bias.py [--seeds 1 2 3] [--laps 2] [--baseline REV]

In process (sitl.sim.closed_loop with sitl.devices.estimated_nav), bench/bench_acoustic.py's
conditions: the paper mission's waypoints ``--laps`` times out and back in paper-current, the
DVL preset (5 Hz, 0.02 m/s), an AHRS 1 deg off true north, 60 s without bottom lock from
t = 100 s, and the emulated Underwater GPS at 1 Hz, 1.5 s late, sigma 1 m, 10 % multipath outliers
5-20 m off, its topside GNSS wandering 0.3 m over a minute. Cases:

- ``shipped``: the estimator's defaults, the driver's shared-error model (HDOP x ugps_gnss_uere_m);
- ``told the truth``: the same filter with the simulated error model: the position walk of the
  DVL's white noise alone (0.02 m/s held 0.2 s: 0.009 m/sqrt(s)), the shared error's true 0.3 m,
  no bias drift (the simulated bias is constant), its prior 1 deg;
- ``told the truth, no topside wander``: as above with the topside GNSS exact.

Printed per case and seed: the bias's error and the sigma the filter gives it 5 and 10 minutes
after the first fix, the 2-D coverage of the position's 2-sigma circle (86 % when the sigma is
exactly right) and its RMS error, the true steady cross-track, hard reversals per minute (the
worse thruster) and the share of steps at a thrust limit.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import same_run  # noqa: E402

same_run.use_code()
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_acoustic import laps_of  # noqa: E402
from bench_sensor_nav import A50, steady  # noqa: E402

from autopilot.core.geometry.angles import body_to_ne  # noqa: E402
from autopilot.core.navigation.estimator import EstimatorSettings  # noqa: E402
from sitl.devices.estimated_nav import EstimatedNav  # noqa: E402
from sitl.devices.ugps_emulator import GNSS_SIGMA_M  # noqa: E402
from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.sim.closed_loop import simulate  # noqa: E402
from sitl.sim.metrics import true_xtrack  # noqa: E402

BIAS_DEG = 1.0
ACOUSTIC = dict(acoustic_rate_hz=1.0, acoustic_latency_s=1.5, acoustic_sigma_m=1.0, acoustic_outlier_rate=0.1)
HDOP = 0.9  # the emulator's
TRUE_WALK_MS = A50.velocity_sigma_ms * math.sqrt(1.0 / A50.velocity_rate_hz)  # each sample's error held 0.2 s


class Recorded(EstimatedNav):
    """EstimatedNav keeping, per step: time, bias, its sigma, the position error and its sigma."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.rows: list[tuple[float, ...]] = []

    def sample(self, truth):
        n = super().sample(truth)
        vn, ve = body_to_ne(n.u_ms, n.v_ms, n.psi_rad)
        age = truth.t_s - n.t_s  # the sample carried to the control instant, as the pilot does
        err = math.hypot(n.x_m + vn * age - truth.x_m, n.y_m + ve * age - truth.y_m)
        est = self.est
        self.rows.append((truth.t_s, est.b, math.sqrt(est.P[4, 4]), err, est.position_sigma(), est.counters["fixes"]))
        return n


def cases() -> dict[str, dict]:
    truth = EstimatorSettings(
        velocity_sigma_ms=A50.velocity_sigma_ms,
        position_walk_ms=TRUE_WALK_MS,
        heading_walk_rads=0.0,
        heading_sigma_rad=math.radians(BIAS_DEG),
    )
    told = dict(settings=truth, gnss_uere_m=GNSS_SIGMA_M / HDOP)
    return {
        "shipped": {},
        "told the truth": told,
        "told the truth, no topside wander": dict(told, topside_gnss_sigma_m=0.0, gnss_uere_m=0.0),
    }


def fly(seed: int, laps: int, **nav_kw) -> dict:
    sc = load_scenario("paper-current")
    sc = replace(sc, path=np.array(laps_of([tuple(p) for p in sc.path], laps)), max_time_s=sc.max_time_s * laps)
    cond = replace(A50, seed=seed, heading_bias_deg=BIAS_DEG, bottom_lock_lost=((100.0, 60.0),), **ACOUSTIC)
    en = Recorded(cond, 0.02, start_xy=tuple(sc.start[:2]), **nav_kw)
    r = simulate(sc, nav=cond, sensor=en)
    t, b, b_sd, err, sig, fixes = np.array(en.rows).T
    first = t[np.argmax(fixes > 0)]
    after = {}
    for minutes in (5, 10):
        k = int(np.searchsorted(t, first + 60.0 * minutes))
        after[minutes] = (math.degrees(b[k]) - BIAS_DEG, math.degrees(b_sd[k])) if k < len(t) else None
    m, log = r.metrics, r.log
    return {
        "after": after,
        "coverage": float(np.mean(err <= 2.0 * sig)),
        "rms": float(np.sqrt(np.mean(err**2))),
        "ss": steady(true_xtrack(sc, log), log["wp_index"].astype(int), len(sc.path)),
        "rev": max(m.reversals_per_min_port, m.reversals_per_min_stbd),
        "sat": m.saturation_fraction,
        "complete": bool(m.mission_complete),
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--laps", type=int, default=2)
    args = ap.parse_args(argv)
    print(
        f"{'case':<36}{'seed':>5}{'bias err 5 min':>18}{'10 min':>16}{'2-D cov':>9}{'RMS':>7}{'true ss':>9}"
        f"{'rev/min':>8}{'sat':>7}"
    )
    for name, kw in cases().items():
        for seed in args.seeds:
            m = fly(seed, args.laps, **kw)
            after = [("-" if a is None else f"{a[0]:+.3f} +-{a[1]:.3f}") for a in m["after"].values()]
            f = lambda what, *a, **k: same_run.figure(f"{name} seed {seed}: {what}", *a, **k)  # noqa: E731
            if m["after"][10] is not None:
                f("|bias error| 10 min after the first fix", abs(m["after"][10][0]), "deg", target=0.1)
            f("2-D coverage", 100 * m["coverage"], "%", "higher", 95)
            f("position RMS", m["rms"], "m")
            f("true steady cross-track", m["ss"], "m")
            f("hard reversals", m["rev"], "/min", target=3)
            print(
                f"{name:<36}{seed:>5}{after[0]:>18}{after[1]:>16}{100 * m['coverage']:>8.0f}%{m['rms']:>7.2f}"
                f"{m['ss']:>9.3f}{m['rev']:>8.1f}{100 * m['sat']:>6.1f}%"
                + ("" if m["complete"] else "  (not complete)"),
                flush=True,
            )


if __name__ == "__main__":
    same_run.main(main)
