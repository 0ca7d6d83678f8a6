"""One round of bench/speed_table.py's figures for one checkout of this project, as JSON on stdout.

  python bench/speed_probe.py CHECKOUT [--lanes 10000] [--sim-s 20]

Runs CHECKOUT's own code (bench/same_run.py's use_code: its directory first on sys.path, an
editable install's finder of another tree removed), only through interfaces every version since the lanes has had
(load_scenario, simulate, simulate_batch, monte_carlo_inputs, draw_conditions), so the same
probe measures this tree and an older checkout alike. Figures: the control step alone (Pilot.step,
median us, with ideal and with 5 Hz DVL samples; bench/bench_core.py's (a)), one vehicle's closed loop on
the paper mission (us a step), the lanes at ``--lanes`` on paper-disturbance cut to ``--sim-s``
with ideal and drawn navigation (us a vehicle-step), a batch step's fixed cost (one lane, us a
step), and paper-dive with and without its depths (us a vehicle-step each; null for a version
before depth, as e543ab1, the one the speed issue's figures were measured at).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from dataclasses import replace
from pathlib import Path


def step_cost_us(pilot_class, nav_class, load_scenario, n_steps: int = 20000, dvl: bool = False, arcs: bool = False):
    """Median cost of one Pilot.step (us) on the paper mission's legs with a made-up track, the
    classes given (a checkout's own); ``dvl``: position/velocity samples at 5 Hz 60 ms late and
    heading 20 ms late (the observers integrate over the sample intervals and predict); ``arcs``:
    the vehicle's default corner arcs (the paper's scenario keeps its legs)."""
    sc = load_scenario("paper-disturbance")
    if arcs:
        sc = replace(sc, params={})
    pilot = pilot_class(sc.params_for("ds-adrc"))
    nav = nav_class(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    pilot.start_mission(nav, sc.path[:, 0], sc.path[:, 1])
    samples = []
    x = 0.0
    for i in range(n_steps):
        t = i * 0.02
        nav = nav_class(t, x, 0.1 * math.sin(i * 1e-3), 0.05 * math.sin(i * 2e-3), 1.0, 0.01, 0.001)
        if dvl:
            nav.t_s, nav.att_t_s = max(0.0, math.floor((t - 0.06) / 0.2) * 0.2), max(0.0, t - 0.02)
        t0 = time.perf_counter_ns()
        pilot.step(nav, t)
        samples.append(time.perf_counter_ns() - t0)
        x += 0.02
    return statistics.median(samples) / 1e3


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("checkout", type=Path)
    ap.add_argument("--lanes", type=int, default=10_000)
    ap.add_argument("--sim-s", type=float, default=20.0)
    args = ap.parse_args()
    import same_run

    root = str(same_run.use_code(args.checkout))
    import numpy as np

    import sitl

    if not sitl.__file__.startswith(root):
        raise SystemExit(f"{args.checkout}: imported sitl from {sitl.__file__}, not from the checkout")
    from autopilot.core.pilot import Pilot
    from autopilot.types import NavState

    try:
        from sitl.plant.sensors import draw_conditions
        from sitl.scenarios.scenario import load_scenario
        from sitl.sim.closed_loop import monte_carlo_inputs, simulate, simulate_batch
    except ImportError:  # (sitl before its rooms: e543ab1, the version the speed issue was filed at)
        from sitl.closed_loop import monte_carlo_inputs, simulate, simulate_batch
        from sitl.scenario import load_scenario
        from sitl.sensors import draw_conditions

    n, h = args.lanes, 0.02
    speed, direction, factors = monte_carlo_inputs(n, 1)
    drawn = draw_conditions(n, np.random.default_rng(2))
    paper = load_scenario("paper-disturbance")
    short = replace(paper, max_time_s=args.sim_s)
    try:
        dive = replace(load_scenario("paper-dive"), max_time_s=args.sim_s)
    except (FileNotFoundError, ValueError, KeyError):  # a version before depth: its figures None
        dive = None
    first = {k: v[:2] for k, v in factors.items()}
    for sc in (short, dive):  # kernels loaded before timing
        if sc is not None:
            simulate_batch(replace(sc, max_time_s=same_run.WARM_S), "ds-adrc", speed[:2], direction[:2], first)
    simulate(replace(paper, max_time_s=same_run.WARM_S), "ds-adrc", record=False)

    def batch_s(sc, kw, lanes=n) -> float:
        f = {k: v[:lanes] for k, v in factors.items()}
        t = time.perf_counter()
        b = simulate_batch(sc, "ds-adrc", speed[:lanes], direction[:lanes], f, **kw)
        return (time.perf_counter() - t) / (b.sim_s / h)  # s a step

    out = {
        "control_step_us": step_cost_us(Pilot, NavState, load_scenario),
        "control_step_dvl_us": step_cost_us(Pilot, NavState, load_scenario, dvl=True),
    }
    r = simulate(paper, "ds-adrc", record=False)
    out["one_vehicle_us"] = r.wall_s / round(r.metrics.duration_s / h) * 1e6
    out["one_vehicle_real_time"] = r.metrics.duration_s / r.wall_s
    for label, kw in (("ideal", {}), ("drawn", {"nav_lanes": drawn})):
        out[f"lanes_{label}_us"] = batch_s(short, kw) / n * 1e6
        out[f"flat_{label}_us"] = None if dive is None else batch_s(replace(dive, depths=None), kw) / n * 1e6
        out[f"dive_{label}_us"] = None if dive is None else batch_s(dive, kw) / n * 1e6
    out["fixed_us"] = batch_s(short, {}, 1) * 1e6
    print(json.dumps(out))


if __name__ == "__main__":
    main()
