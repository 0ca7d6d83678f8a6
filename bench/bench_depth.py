"""Depth steps 0 -> 5 -> 2 m as the issue measures them, and a Monte Carlo of the heave.

The depth loop alone against the heave plant (sitl.sim.depth_steps) with a Bar30's rate, noise
and latency and a slow 1 N vertical push; each controller (DEPTH_CTRL) with the model's
coefficients, then with the heave coefficients (added mass, both dampings, net buoyancy) drawn
uniformly within +-30 % (``--runs``). Prints overshoot, steady error and the vertical
thruster's health; targets: overshoot <= 5 %, steady <= 0.05 m, <= 3 hard reversals a minute.
``--lanes N``: instead, what depth costs uuv-sim's lanes: paper-dive and the same scenario in 2-D
(no depths) as N lanes, alternated in one process (the 2-D run is the baseline), 200 s each.

    python bench/bench_depth.py [--runs 30] [--seed 1] [--lanes 1000] [--baseline REV]
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np
import same_run

same_run.use_code()

from autopilot.config import Params  # noqa: E402
from autopilot.core.model.heave import Heave  # noqa: E402
from sitl.sim.depth_steps import BAR30, fly_depth, paper_like_push, step_figures  # noqa: E402


def one(controller: str, heave: Heave, seed: int) -> dict:
    p = Params().replace(DEPTH_CTRL=controller)
    run = fly_depth(
        p, lambda t: 5.0 if t < 120.0 else 2.0, 240.0, heave, disturbance=paper_like_push(), seed=seed, **BAR30
    )
    return step_figures(run, 5.0, 2.0, 120.0)


def lane_cost(n: int, repeats: int = 3) -> None:
    """us a vehicle-step with and without depth, the best of ``repeats`` each, and their ratio."""
    from sitl.scenarios.scenario import load_scenario
    from sitl.sim.closed_loop import simulate_batch

    dive = replace(load_scenario("paper-dive"), max_time_s=200.0)
    flat = replace(dive, depths=None)
    cur, dirs = np.full(n, 0.5), np.full(n, math.pi / 4)
    simulate_batch(dive, "ds-adrc", cur[:2], dirs[:2])  # compile the kernels first
    best = {"2-D": math.inf, "depth": math.inf}
    for _ in range(repeats):
        for name, sc in (("2-D", flat), ("depth", dive)):
            t0 = time.perf_counter()
            b = simulate_batch(sc, "ds-adrc", cur, dirs)
            best[name] = min(best[name], (time.perf_counter() - t0) / (n * b.sim_s / 0.02) * 1e6)
    print(f"{n} lanes, paper-dive 200 s: 2-D {best['2-D']:.3f} us/vehicle-step, with depth {best['depth']:.3f}")
    print(f"depth / 2-D: {best['depth'] / best['2-D']:.2f}")
    same_run.figure(f"{n} lanes, 2-D", best["2-D"], "us/vehicle-step")
    same_run.figure(f"{n} lanes, with depth", best["depth"], "us/vehicle-step")
    same_run.figure("depth / 2-D", best["depth"] / best["2-D"], "x", target=1.15)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--lanes", type=int, default=None)
    args = ap.parse_args(argv)
    if args.lanes:
        lane_cost(args.lanes)
        return
    rng = np.random.default_rng(args.seed)
    nominal = Heave()
    print(f"Bar30 {BAR30}; 1 N push at 0.2 rad/s; steps 0 -> 5 m, 2 m at 120 s")
    for controller in ("ds-adrc", "pid"):
        f = one(controller, nominal, args.seed)
        print(f"{controller:8s} nominal  {f}")
        worst = {k: 0.0 for k in f}
        for i in range(args.runs):
            s = rng.uniform(0.7, 1.3, 4)
            hv = replace(
                nominal,
                Z_wdot=nominal.Z_wdot * s[0],
                Z_w=nominal.Z_w * s[1],
                Z_ww=nominal.Z_ww * s[2],
                net_buoyancy_n=nominal.net_buoyancy_n * s[3],
            )
            g = one(controller, hv, args.seed + i + 1)
            worst = {k: max(worst[k], g[k]) for k in g}
        ok = worst["overshoot_1_pct"] <= 5 and worst["overshoot_2_pct"] <= 5 and worst["steady_max_m"] <= 0.05
        ok = ok and worst["reversals_per_min"] <= 3
        for key, target in (("overshoot_1_pct", 5), ("overshoot_2_pct", 5), ("steady_max_m", 0.05)):
            same_run.figure(f"{controller}: worst {key}", worst[key], key.rsplit("_", 1)[1], target=target)
        same_run.figure(f"{controller}: worst reversals", worst["reversals_per_min"], "/min", target=3)
        print(f"{controller:8s} +-30 % worst of {args.runs}: {worst}  targets {'met' if ok else 'MISSED'}")


if __name__ == "__main__":
    same_run.main(main)
