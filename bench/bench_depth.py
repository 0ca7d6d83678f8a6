"""Depth steps 0 -> 5 -> 2 m as the issue measures them, and a Monte Carlo of the heave.

The depth loop alone against the heave plant (sitl.sim.depth_steps) with a Bar30's rate, noise
and latency and a slow 1 N vertical push; each controller (DEPTH_CTRL) with the model's
coefficients, then with the heave coefficients (added mass, both dampings, net buoyancy) drawn
uniformly within +-30 % (``--runs``). Prints overshoot, steady error and the vertical
thruster's health; targets: overshoot <= 5 %, steady <= 0.05 m, <= 3 hard reversals a minute.
``--lanes N``: instead, what depth costs uuv-sim's lanes: paper-dive and the same scenario in 2-D
(no depths) as N lanes, alternated in one process (the 2-D run is the baseline), 200 s each.
``--parts N``: where a batch's depth plane spends its time, timed in place inside N-lane
paper-dive batches (20 s) beside the same batches in 2-D, and the bytes of lane arrays the
compiled kernels take and return each step, the horizontal plane's and the depth's (a batch's
time goes mostly to moving lane arrays: these tell how much of it the depth can save).

    python bench/bench_depth.py [--runs 30] [--seed 1] [--lanes 1000 | --parts 10000] [--baseline REV]
"""

from __future__ import annotations

import argparse
import contextlib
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


class _Parts:
    """Seconds spent in chosen calls (the depth plane's parts) and the bytes of lane arrays through
    the compiled kernels, the depth plane's apart from the rest, while patched in."""

    def __init__(self, lanes: int, stack: contextlib.ExitStack):
        self.lanes, self.stack = lanes, stack
        self.seconds: dict[str, float] = {}
        self.bytes = {"horizontal": 0, "depth": 0}
        self.in_depth = False

    def _size(self, x) -> int:
        if isinstance(x, np.ndarray):
            return x.nbytes if x.size >= self.lanes else 0
        return sum(self._size(y) for y in x) if isinstance(x, tuple | list) else 0

    def timed(self, owner, name: str, label: str, depth_plane: bool = False) -> None:
        """``owner.name`` (or a kernel table's entry) timed under ``label`` when the depth plane
        calls it (``depth_plane``: it is the depth plane's step)."""
        f = _get(owner, name)

        def run(*a, **k):
            if not (depth_plane or self.in_depth):
                return f(*a, **k)
            self.in_depth = True
            t0 = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                self.seconds[label] = self.seconds.get(label, 0.0) + time.perf_counter() - t0
                self.in_depth = not depth_plane

        self.stack.enter_context(_patched(owner, name, run))

    def counted(self, owner, name: str) -> None:
        """The lane arrays ``owner.name`` takes and returns, counted for the plane that calls it."""
        f = _get(owner, name)

        def run(*a, **k):
            r = f(*a, **k)
            self.bytes["depth" if self.in_depth else "horizontal"] += self._size(a) + self._size(r)
            return r

        self.stack.enter_context(_patched(owner, name, run))


def _get(owner, name: str):
    return owner[name] if isinstance(owner, dict) else getattr(owner, name)


@contextlib.contextmanager
def _patched(owner, name: str, value):
    """``owner.name`` (an attribute, or a dict's entry) set to ``value`` while inside."""
    old = _get(owner, name)
    put = owner.__setitem__ if isinstance(owner, dict) else lambda k, v: setattr(owner, k, v)
    put(name, value)
    try:
        yield
    finally:
        put(name, old)


def depth_parts(n: int, rounds: int = 3, sim_s: float = 20.0) -> None:
    """The depth plane's parts in place (us a batch step, the best round's: a third batch a round,
    the timed one), beside the 2-D step and the depth's (each round's first two batches)."""
    from autopilot.core.control import depth as depth_loop
    from autopilot.core.vehicle.thruster_health import ThrusterHealth
    from sitl.plant import compiled_model
    from sitl.scenarios.scenario import load_scenario
    from sitl.sim import compiled_pilot, counter_rng, depth_steps
    from sitl.sim.closed_loop import monte_carlo_inputs, simulate_batch

    speed, direction, factors = monte_carlo_inputs(n, 1)
    dive = replace(load_scenario("paper-dive"), max_time_s=sim_s)
    flat = replace(dive, depths=None)
    first = {k: v[:2] for k, v in factors.items()}
    for sc in (flat, dive):
        simulate_batch(replace(sc, max_time_s=same_run.WARM_S), "ds-adrc", speed[:2], direction[:2], first)
    kernels = compiled_pilot.KERNELS  # (a batch's backend takes its kernels from here)
    inside = (  # (the parts of DepthLanes.step, each timed where the depth plane calls it)
        (depth_steps.SampledDepthLanes, "read", "  pressure sensor"),
        (counter_rng.LaneNoise, "normal", "    its noise (10 Hz)"),
        (depth_loop.DepthLoop, "step_lanes", "  depth loop"),
        (kernels, "heading_catch_up", "    observer catch-up (10 Hz)"),
        (kernels, "depth_step", "    TD, prediction, law (one kernel)"),
        (depth_steps, "thrust_and_heave", "  thruster and heave"),
        (ThrusterHealth, "update", "  thruster health"),
    )
    best: dict[str, float] = {}
    volume: dict[str, float] = {}
    for _ in range(rounds):
        for label, sc in (("2-D step", flat), ("with depth", dive)):  # (untimed inside: the ratio's)
            t0 = time.perf_counter()
            b = simulate_batch(sc, "ds-adrc", speed, direction, factors)
            steps = b.sim_s / 0.02
            best[label] = min(best.get(label, math.inf), (time.perf_counter() - t0) / steps * 1e6)
        with contextlib.ExitStack() as stack:
            parts = _Parts(n, stack)
            parts.timed(depth_steps.DepthLanes, "step", "depth plane", depth_plane=True)
            for owner, name, label in inside:
                parts.timed(owner, name, label)
            for name in kernels:
                parts.counted(kernels, name)
            for name in ("rk4_lanes", "thrusters_lanes", "vertical_lanes"):
                parts.counted(compiled_model, name)
            parts.counted(counter_rng, "_pair_compiled")
            simulate_batch(dive, "ds-adrc", speed, direction, factors)
        for label, sec in parts.seconds.items():
            best[label] = min(best.get(label, math.inf), sec / steps * 1e6)
        volume = {k: v / steps / 1e6 for k, v in parts.bytes.items()}
    print(f"{n} lanes, paper-dive {sim_s:.0f} s, the best of {rounds} rounds (us a batch step):")
    for label in ("2-D step", "with depth", "depth plane", *(label for _, _, label in inside)):
        print(f"  {label:40s} {best.get(label, 0.0):8.1f}")
    print(f"with depth / 2-D: {best['with depth'] / best['2-D step']:.2f}")
    print(
        f"lane arrays through the kernels a step: horizontal {volume['horizontal']:.3g} MB, depth"
        f" {volume['depth']:.3g} MB ({volume['depth'] / volume['horizontal']:.2f} of it)"
    )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--lanes", type=int, default=None)
    ap.add_argument("--parts", type=int, default=None)
    args = ap.parse_args(argv)
    if args.lanes:
        lane_cost(args.lanes)
        return
    if args.parts:
        depth_parts(args.parts)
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
