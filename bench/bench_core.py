"""Control-core speed and memory (issue: control core). Prints figures and target ratios.

  python bench/bench_core.py [--vehicles 1000] [--quick] [--baseline REV] [--baseline-rounds N]

(a) median cost of one Pilot.step for one vehicle (us), target <= 50 us
(b) simulated s per wall s, one vehicle, paper mission (closed loop incl. model), target >= 500
(c) vehicle-seconds per wall s for N vehicles stepped together (Monte Carlo lanes), target >= 20 000
(d) peak memory of the process (MiB) and of the N-vehicle run (tracemalloc)
(e) wall time of the whole paper table (uuv-sim defaults), target < 10 s

The targets are absolute and this host's speed moves from day to day: ``--baseline REV`` prints
every figure beside another revision's, measured in the same run (bench/same_run.py).
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
import tracemalloc
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import same_run  # noqa: E402
import speed_probe  # noqa: E402

same_run.use_code()

from autopilot.core.pilot import Pilot  # noqa: E402
from autopilot.types import NavState  # noqa: E402
from sitl.plant import compiled_model  # noqa: E402
from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.sim.closed_loop import monte_carlo_inputs, simulate, simulate_batch  # noqa: E402


def step_cost_us(n_steps: int = 20000, dvl: bool = False, arcs: bool = False) -> float:
    """Median cost of one Pilot.step (us): bench/speed_probe.py's, on this tree's classes."""
    return speed_probe.step_cost_us(Pilot, NavState, load_scenario, n_steps, dvl, arcs)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicles", type=int, default=1000)
    ap.add_argument("--quick", action="store_true", help="60 s of sim for the batch instead of the whole mission")
    args = ap.parse_args(argv)

    us = same_run.figure("control step", step_cost_us(), "us", target=50)
    print(f"(a) control step, one vehicle: median {us:.1f} us  (target <= 50 us: {'OK' if us <= 50 else 'MISS'})")
    us_dvl = same_run.figure("control step, 5 Hz DVL", step_cost_us(dvl=True), "us")
    print(f"    the same with a 5 Hz DVL 60 ms late and heading 20 ms late: median {us_dvl:.1f} us")
    us_arcs = same_run.figure("control step, corner arcs", step_cost_us(arcs=True), "us")
    print(
        f"    the same on corner arcs (WP_FILLET 1, the vehicle's default): median {us_arcs:.1f} us  "
        f"(ratio {us_arcs / us:.2f})"
    )

    sc = load_scenario("paper-disturbance")
    simulate(replace(sc, max_time_s=0.1), "ds-adrc", record=False)  # load (or compile) the numba plant first
    r = min((simulate(sc, "ds-adrc", record=False) for _ in range(3)), key=lambda r: r.wall_s)  # a shared machine
    rate = same_run.figure("one vehicle, paper mission", r.metrics.duration_s / r.wall_s, "x real time", "higher", 500)
    print(
        f"(b) one vehicle, paper mission: {r.metrics.duration_s:.0f} s sim in {r.wall_s:.3f} s wall = "
        f"{rate:.0f}x real time, best of 3  (target >= 500x: {'OK' if rate >= 500 else 'MISS'}; "
        f"plant {'compiled' if compiled_model.AVAILABLE else 'numpy'})"
    )

    n = args.vehicles
    batch_sc = replace(sc, max_time_s=60.0) if args.quick else sc
    speed, direction, factors = monte_carlo_inputs(n)
    first = {k: v[:2] for k, v in factors.items()}
    simulate_batch(replace(sc, max_time_s=0.1), "ds-adrc", speed[:2], direction[:2], first)  # kernels loaded first
    b = simulate_batch(batch_sc, "ds-adrc", speed, direction, factors)
    tracemalloc.start()  # a second, shorter run: tracemalloc slows every numpy allocation
    simulate_batch(replace(batch_sc, max_time_s=20.0), "ds-adrc", speed, direction, factors)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    vs = same_run.figure(f"{n} vehicles together", n * b.sim_s / b.wall_s, "vehicle-s/s", "higher", 20000)
    print(
        f"(c) {n} vehicles together: {b.sim_s:.0f} s sim in {b.wall_s:.2f} s wall = {vs:,.0f} vehicle-s/s "
        f"= {b.sim_s / b.wall_s:.1f}x real time for the batch  (target >= 20 000: {'OK' if vs >= 20000 else 'MISS'})"
    )
    rss = same_run.figure("process max RSS", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "MiB")
    same_run.figure(f"traced peak, 20 s of {n} vehicles", peak / 2**20, "MiB")
    print(
        f"(d) peak memory: process max RSS {rss:.0f} MiB; traced peak of a 20 s {n}-vehicle run {peak / 2**20:.1f} MiB"
    )

    t0 = time.perf_counter()
    for name in ("paper-current", "paper-disturbance"):
        s = load_scenario(name)
        for c in ("ds-adrc", "dsc", "pid"):
            simulate(s, c, record=True)
    table = same_run.figure("paper table", time.perf_counter() - t0, "s", target=10)
    print(
        f"(e) paper table (2 scenarios x 3 controllers, logged): {table:.2f} s wall  "
        f"(target < 10 s: {'OK' if table < 10 else 'MISS'})"
    )
    return 0


if __name__ == "__main__":
    same_run.main(main)
