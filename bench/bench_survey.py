"""An hour of lawnmower survey through the onboard estimator, with and without acoustic fixes:
issue 27's survey targets, each figure printed beside its target.

    python bench/bench_survey.py [--seeds 1 2] [--baseline REV]

In process (sitl.sim.closed_loop with sitl.devices.estimated_nav): twelve 280 m lines 20 m apart (3.58 km,
about an hour at 1 m/s), a 0.3 m/s current whose direction turns 90 deg over the hour and whose
speed grows 0.3 m/s per km eastward (sitl.plant.environment, taken where the vehicle is); the DVL
A50 at 5 Hz, 0.02 m/s, 60 ms; the AHRS at 50 Hz, 0.2 deg of noise and 0.2 deg of bias; acoustic
fixes (sitl.devices.ugps_emulator's) at 1 Hz, 1.5 s late, sigma 1 m, 10 % multipath outliers 5-20 m
off. The estimate is compared with the truth at the estimate's own time; the step into the pilot
is the correction fed into the position in one tick (and, for scale, the estimate carried to the
control instant against the truth's motion that tick, which moves ~0.05 m with no fix at all). SITL runs
the same estimator behind the real drivers and sockets (bench/bench_acoustic.py).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import same_run  # noqa: E402

same_run.use_code()
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_sensor_nav import A50, ok, steady  # noqa: E402

from sitl.devices.estimated_nav import EstimatedNav  # noqa: E402
from sitl.plant.environment import Current, Environment  # noqa: E402
from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.sim.closed_loop import simulate  # noqa: E402
from sitl.sim.metrics import true_xtrack  # noqa: E402

LINE_M, SPACING_M, LINES = 280.0, 20.0, 12
ACOUSTIC = dict(acoustic_rate_hz=1.0, acoustic_latency_s=1.5, acoustic_sigma_m=1.0, acoustic_outlier_rate=0.1)


def lawnmower() -> np.ndarray:
    pts = []
    for k in range(LINES):
        far = LINE_M if k % 2 == 0 else 0.0
        pts += [(far, k * SPACING_M)] + ([(far, (k + 1) * SPACING_M)] if k < LINES - 1 else [])
    return np.array(pts)


class Recorded(EstimatedNav):
    """The estimator's nav state at every step, with its sigma: the bench's view of the estimate."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.rows: list[tuple[float, float, float, float, float, float, float]] = []

    def sample(self, truth):
        n = super().sample(truth)
        vn = n.u_ms * math.cos(n.psi_rad) - n.v_ms * math.sin(n.psi_rad)
        ve = n.u_ms * math.sin(n.psi_rad) + n.v_ms * math.cos(n.psi_rad)
        self.rows.append((truth.t_s, n.t_s, n.x_m, n.y_m, vn, ve, self.est.position_sigma()))
        return n


def fly(seed: int, acoustic: bool) -> dict:
    base = load_scenario("paper-current")
    # 0.3 m/s at the start, turning 90 deg over the hour and 0.3 m/s per km faster eastward (+0.07 m/s
    # across the survey's 220 m): a current that changes with time and place
    cur = Current(
        0.3,
        math.radians(45.0),
        rotation_rads=math.radians(90.0) / 3600.0,
        gradient_ms_per_km=0.3,
        gradient_direction_rad=math.radians(90.0),
    )
    sc = replace(
        base,
        name="survey",
        start=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        path=lawnmower(),
        environment=Environment(currents=(cur,)),
        max_time_s=5400.0,
    )
    cond = replace(A50, seed=seed, heading_bias_deg=0.2, **(ACOUSTIC if acoustic else {}))
    en = Recorded(cond, 0.02, start_xy=(0.0, 0.0))
    t0 = time.perf_counter()
    r = simulate(sc, nav=cond, sensor=en)
    wall = time.perf_counter() - t0
    log, m = r.log, r.metrics
    rows = np.array(en.rows)
    t, t_s, x, y, vn, ve, sig = rows.T
    xt, yt = np.interp(t_s, log["t"], log["x"]), np.interp(t_s, log["t"], log["y"])
    err = np.hypot(x - xt, y - yt)
    px, py = x + vn * (t - t_s), y + ve * (t - t_s)  # carried to the control instant
    xn, yn = np.interp(t, log["t"], log["x"]), np.interp(t, log["t"], log["y"])
    step = np.hypot(np.diff(px) - np.diff(xn), np.diff(py) - np.diff(yn))
    ss = steady(true_xtrack(sc, log), log["wp_index"].astype(int), len(sc.path))
    out = en.outcomes
    big = [o for o in out if o[1]]  # the emulator's multipath outliers (5-20 m off)
    dist = float(np.sum(np.hypot(np.diff(log["x"]), np.diff(log["y"]))))
    return {
        "complete": bool(m.mission_complete),
        "dist_km": dist / 1e3,
        "sim_s": float(log["t"][-1]),
        "err_p95": float(np.percentile(err, 95)),
        "err_max": float(err.max()),
        "err_end": float(err[-1]),
        "in_2sig": float(np.mean(err <= 2.0 * sig)),
        "step_max": float(step.max()),
        "fed_max": en.est.corrections.fed_max_m,
        "fixes": len(out),
        "taken": sum(o[3] for o in out),
        "big": len(big),
        "big_refused": sum(not o[3] for o in big),
        "ss": ss,
        "rev": max(m.reversals_per_min_port, m.reversals_per_min_stbd),
        "sat": m.saturation_fraction,
        "current": (en.est.cn, en.est.ce),
        "true_current": cur.ne(float(log["t"][-1]), log["x"][-1], log["y"][-1]),
        "wall_s": wall,
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    args = ap.parse_args(argv)
    print(
        f"Lawnmower survey: {LINES} lines of {LINE_M:g} m, {SPACING_M:g} m apart; 0.3 m/s current turning 90 deg "
        "in the hour, 0.3 m/s per km faster eastward; DVL 5 Hz, AHRS 0.2 deg + 0.2 deg bias"
    )
    for seed in args.seeds:
        for acoustic in (False, True):
            m = fly(seed, acoustic)
            name = "acoustic 1 Hz, 10 % out" if acoustic else "DVL + AHRS only"
            cn, ce = m["current"]
            tn, te = m["true_current"]
            f = lambda what, *a, **k: same_run.figure(f"seed {seed} {name}: {what}", *a, **k)  # noqa: E731
            f("position error p95", m["err_p95"], "m", target=1.5)
            f("within 2 sigma", 100 * m["in_2sig"], "%", "higher", 95)
            f("largest correction in a tick", m["fed_max"], "m", target=0.05)
            f("steady cross-track RMS", m["ss"], "m", target=0.15)
            f("hard reversals", m["rev"], "/min", target=3)
            f("wall", m["wall_s"], "s")
            print(
                f"  seed {seed} {name}: {m['dist_km']:.2f} km in {m['sim_s']:.0f} s"
                f"{'' if m['complete'] else ' (NOT complete)'} ({m['wall_s']:.0f} s wall)"
            )
            print(
                f"    true position error p95 {m['err_p95']:.2f} m (target <= 1.5: {ok(m['err_p95'] <= 1.5)}), "
                f"max {m['err_max']:.2f}, at the end {m['err_end']:.2f} m; within 2 sigma {100 * m['in_2sig']:.0f} % "
                f"(target >= 95: {ok(m['in_2sig'] >= 0.95)})"
            )
            if acoustic:
                print(
                    f"    fixes {m['fixes']}, taken {m['taken']}; multipath outliers: {m['big']}, refused "
                    f"{m['big_refused']} (target all: {ok(m['big_refused'] == m['big'])})"
                )
            print(
                f"    largest correction fed into the position in a tick {m['fed_max']:.3f} m (target <= 0.05: "
                f"{ok(m['fed_max'] <= 0.05)}; the estimate carried to the control instant against the truth's motion: "
                f"{m['step_max']:.3f} m, its floor without any fix ~0.05 m); "
                f"true steady cross-track RMS {m['ss']:.3f} m (target <= 0.15: {ok(m['ss'] <= 0.15)}); "
                f"hard reversals {m['rev']:.1f} / min (target <= 3: {ok(m['rev'] <= 3)}), at a limit "
                f"{100 * m['sat']:.1f} %; current {cn:+.2f} {ce:+.2f} m/s (true {tn:+.2f} {te:+.2f})"
            )


if __name__ == "__main__":
    same_run.main(main)
