"""Navigation through the onboard estimator: the paper mission on emulated DVL + AHRS, dead-reckoning
drift, a surface GPS fix, 60 s of bottom-lock loss. Prints each figure beside its target.

    python bench/bench_sensor_nav.py [--baseline REV]

In process (sitl.sim.closed_loop with sitl.devices.estimated_nav: NavSensor's samples into
autopilot.core.navigation.estimator, then the Pilot): the DVL A50 at 5 Hz, velocity sigma 0.02 m/s, 60 ms
latency; the AHRS at 50 Hz, heading sigma 0.2 deg, 20 ms. Cross-track is measured twice: the
pilot's (against the estimate) and the truth's (the true position against the leg), and every
line carries thruster health (hard reversals per minute, port / stbd; share of steps at a limit).
SITL through the real drivers and sockets: tests/e2e/test_sitl_sensors.py.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace

import numpy as np
import same_run  # noqa: E402

same_run.use_code()

from sitl.devices.estimated_nav import EstimatedNav  # noqa: E402
from sitl.plant.sensors import PRESETS  # noqa: E402
from sitl.scenarios.scenario import Scenario, load_scenario  # noqa: E402
from sitl.sim.closed_loop import simulate  # noqa: E402
from sitl.sim.metrics import second_halves, true_xtrack  # noqa: E402

A50 = PRESETS["dvl"]  # the DVL at 5 Hz, 0.02 m/s, 60 ms; the AHRS at 50 Hz, 0.2 deg, 20 ms
assert (A50.velocity_rate_hz, A50.velocity_sigma_ms, A50.velocity_latency_s, A50.rate_hz, A50.heading_sigma_deg) == (
    5.0,
    0.02,
    0.06,
    50.0,
    0.2,
)


def steady(x: np.ndarray, k: np.ndarray, n_legs: int) -> float:
    """RMS over the second half of every leg after the first (sitl.sim.metrics' xtrack_ss_m)."""
    sel = second_halves(k, range(1, n_legs))
    return float(np.sqrt(np.mean(x[sel] ** 2)))


def fly(sc: Scenario, cond, **kw):
    en = EstimatedNav(cond, 0.02, start_xy=tuple(sc.start[:2]))
    r = simulate(sc, nav=cond, sensor=en, **kw)
    return r, en


def ok(flag: bool) -> str:
    return "OK" if flag else "MISS"


def mission_through_sensors(seeds: int = 6) -> None:
    print(
        f"1. Paper mission, DVL 5 Hz sigma 0.02 m/s 60 ms + AHRS 50 Hz sigma 0.2 deg, through the estimator "
        f"({seeds} noise seeds each: mean / worst)"
    )
    for name in ("paper-current", "paper-disturbance"):
        sc = load_scenario(name)
        rows = []
        for seed in range(1, seeds + 1):
            r, en = fly(sc, replace(A50, seed=seed))
            m, log = r.metrics, r.log
            ss_true = steady(true_xtrack(sc, log), log["wp_index"].astype(int), len(sc.path))
            rows.append(
                (
                    m.mission_complete,
                    m.xtrack_ss_m,
                    ss_true,
                    m.reversals_per_min_port,
                    m.reversals_per_min_stbd,
                    m.saturation_fraction,
                    en.error_m(log["x"][-1], log["y"][-1]),
                )
            )
        a = np.array(rows, float)
        rev = a[:, 3:5].max()
        same_run.figure(f"{name}: true xtrack_ss, worst seed", a[:, 2].max(), "m", target=0.05)
        same_run.figure(f"{name}: hard reversals, worst", rev, "/min", target=3)
        print(
            f"   {name:18s} complete {int(a[:, 0].sum())}/{seeds}  xtrack steady: pilot {a[:, 1].mean():.3f} / "
            f"{a[:, 1].max():.3f} m, truth {a[:, 2].mean():.3f} / {a[:, 2].max():.3f} m (target <= 0.05: "
            f"{ok(a[:, 2].max() <= 0.05)})  rev/min port {a[:, 3].mean():.1f} / {a[:, 3].max():.1f}, stbd "
            f"{a[:, 4].mean():.1f} / {a[:, 4].max():.1f} (<= 3: {ok(rev <= 3)}), at a limit {a[:, 5].max():.1%}; "
            f"estimate off at the end {a[:, 6].mean():.2f} / {a[:, 6].max():.2f} m"
        )


def drift_and_fix() -> None:
    print("2. Dead-reckoning drift with a 0.2 deg heading bias (paper-current), then a surface GPS fix")
    sc = load_scenario("paper-current")
    cond = replace(A50, heading_bias_deg=0.2)
    r, en = fly(sc, cond)
    log = r.log
    dist = float(np.sum(np.hypot(np.diff(log["x"]), np.diff(log["y"]))))
    err = en.error_m(log["x"][-1], log["y"][-1])
    same_run.figure("drift, share of distance", 100 * err / dist, "%", target=1)
    print(
        f"   travelled {dist:.0f} m, estimate off by {err:.2f} m = {100 * err / dist:.2f} % of distance "
        f"(target <= 1 %: {ok(err / dist <= 0.01)}); reported sigma {math.sqrt(en.est.variance()):.2f} m"
    )
    # the same run surfacing for the last 20 s: GPS at 1 Hz, sigma 1.5 m
    t_end = float(log["t"][-1])
    cond = replace(cond, surfaced=((t_end - 20.0, 40.0),))
    r, en = fly(sc, cond)
    err2 = en.error_m(r.log["x"][-1], r.log["y"][-1])
    sigma = math.sqrt(en.est.variance())
    same_run.figure("surfaced: off by", err2, "m", target=3.0)
    print(
        f"   surfaced for the last 20 s ({en.delivered['fixes']} fixes, 1.5 m each): off by {err2:.2f} m, "
        f"reported sigma {sigma:.2f} m (target: within 2 sigma of the fix: {ok(err2 <= 2 * 1.5)})"
    )


def lock_loss() -> None:
    print("3. 60 s of bottom-lock loss in the middle of a 300 m leg (0.5 m/s current at 45 deg to the leg)")
    base = load_scenario("paper-current")
    sc = replace(base, name="long-leg", path=np.array([[300.0, 0.0]]), max_time_s=400.0)
    for action in ("crab", "no-learning"):
        cond = replace(A50, bottom_lock_lost=((100.0, 60.0),))
        params = (
            sc.params_for("ds-adrc").replace(FS_DVL_ACT="crab")
            if action == "crab"
            else sc.params_for("ds-adrc").replace(FS_DVL_TOUT=600.0)
        )
        r, en = fly(sc, cond, params=params)
        log, m = r.log, r.metrics
        t = log["t"]
        xt = true_xtrack(sc, log)
        during = (t >= 100.0) & (t < 160.0)
        after = (t >= 190.0) & (t < 250.0)
        back = t >= 160.0
        out = np.nonzero(np.abs(log["xtrack"][back]) > 0.05)[0]
        settle = float(t[back][out[-1]] - 160.0) if out.size else 0.0
        pilot_after = np.abs(log["xtrack"][after]).max()
        same_run.figure(f"lock lost, {action}: truth max during", np.abs(xt[during]).max(), "m", target=1)
        same_run.figure(f"lock lost, {action}: settled after", settle, "s", target=30)
        print(
            f"   {action:11s} during the loss: truth max {np.abs(xt[during]).max():.2f} m (target <= 1: "
            f"{ok(np.abs(xt[during]).max() <= 1.0)}), pilot max {np.abs(log['xtrack'][during]).max():.3f} m; "
            f"after: the pilot's within 0.05 m {settle:.1f} s after lock returns (target <= 30 s: {ok(settle <= 30)}), "
            f"30-90 s after: pilot max {pilot_after:.3f} m, truth max {np.abs(xt[after]).max():.3f} m (the "
            f"estimate's offset, kept until a position fix); "
            f"{m.reversals_per_min_port:.1f} / {m.reversals_per_min_stbd:.1f} rev/min"
        )


def main(argv: list[str]) -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    mission_through_sensors()
    drift_and_fix()
    lock_loss()


if __name__ == "__main__":
    same_run.main(main)
