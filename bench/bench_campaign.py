"""Campaign figures: identical results however the work is cut and run, the speed-up of worker
processes, the cost of a lane-step, memory. Prints each figure beside its target.

    python bench/bench_campaign.py [--n 10000] [--sim-s 20] [--skip-dask] [--lanes-only] [--repeat 2]
        [--baseline REV]
    UUV_NUMBA=0 python bench/bench_campaign.py --lanes-only   # the numpy reference plant

The campaign is the built-in one (nav drawn between ideal and dvl, current 0-0.5 m/s, +/-30 % hull)
on paper-disturbance cut to ``--sim-s`` seconds of simulated time (the issue's measurement), one
controller (DS-ADRC). Identity: the per-run tables of chunk sizes 100 / 1 000 / 10 000 in process,
of --workers 2 and of a Dask LocalCluster (2 workers) compared bitwise. Throughput: runs per second
in process and with --workers 2 at the same N. Memory: peak resident set of this process and of
its children (ru_maxrss), i.e. one chunk's lanes.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import same_run  # noqa: E402
import yaml

same_run.use_code()

from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.sim.campaign import default_campaign  # noqa: E402
from sitl.sim.campaign_runner import load_runs, run_campaign  # noqa: E402
from sitl.sim.closed_loop import simulate  # noqa: E402


def short_scenario(tmp: Path, sim_s: float) -> str:
    from autopilot.resources import config_file

    tree = yaml.safe_load(Path(config_file("scenarios", "paper-disturbance.yaml")).read_text())
    tree["name"] = f"paper-disturbance-{sim_s:g}s"
    tree["max_time_s"] = sim_s
    f = tmp / "short.yaml"
    f.write_text(yaml.safe_dump(tree))
    return str(f)


def same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f") for k in a)


def rss_mib(who) -> float:
    return resource.getrusage(who).ru_maxrss / 1024.0


def lane_costs(n: int, sim_s: float) -> None:
    """simulate_batch alone (no campaign around it): us per vehicle-step at n lanes with ideal and
    with drawn nav, and the fixed cost of a step (one lane)."""
    from autopilot.core.model.hull import COEFFICIENTS
    from sitl.plant.sensors import draw_conditions
    from sitl.sim.closed_loop import monte_carlo_inputs, simulate_batch

    sc = replace(load_scenario("paper-disturbance"), max_time_s=sim_s)
    steps = int(round(sim_s / 0.02)) + 1
    speed, direction, factors = monte_carlo_inputs(n, 1)
    lanes = draw_conditions(n, np.random.default_rng(2))
    warm = replace(sc, max_time_s=0.1)  # load (or compile) the numba kernels before timing
    simulate_batch(warm, "ds-adrc", speed[:2], direction[:2], {k: v[:2] for k, v in factors.items()})
    simulate(warm, "ds-adrc", record=False)

    def best(run, repeat: int) -> float:  # the machine is shared: the least disturbed of a few
        times = []
        for _ in range(repeat):
            t = time.perf_counter()
            run()
            times.append(time.perf_counter() - t)
        return min(times)

    for label, kw in (("ideal nav", {}), ("drawn nav", {"nav_lanes": lanes})):
        w = best(lambda: simulate_batch(sc, "ds-adrc", speed, direction, factors, **kw), 2)
        same_run.figure(f"{n} lanes, {label}", w / (n * steps) * 1e6, "us/vehicle-step", target=0.3)
        print(
            f"  simulate_batch, {n} lanes, {label}: {w:.2f} s = {w / (n * steps) * 1e6:.3f} us per vehicle-step "
            f"(target <= 0.3 us; best of 2)"
        )
    # depth at no cost: paper-dive (paper case 2 at 3 m, then 6 m) with its depths and without
    # (the same run, the horizontal plane alone), each ratio within this run
    dive = replace(load_scenario("paper-dive"), max_time_s=sim_s)
    flat = replace(dive, depths=None)
    first = {k: v[:2] for k, v in factors.items()}
    simulate_batch(replace(dive, max_time_s=same_run.WARM_S), "ds-adrc", speed[:2], direction[:2], first)
    for label, kw in (("ideal nav", {}), ("drawn nav", {"nav_lanes": lanes})):
        w_flat = best(lambda: simulate_batch(flat, "ds-adrc", speed, direction, factors, **kw), 2)
        w_dive = best(lambda: simulate_batch(dive, "ds-adrc", speed, direction, factors, **kw), 2)
        same_run.figure(f"{n} lanes with depth / without, {label}", w_dive / w_flat, "x", target=1.15)
        print(
            f"  with depth (paper-dive), {n} lanes, {label}: {w_dive / (n * steps) * 1e6:.3f} us per vehicle-step "
            f"against {w_flat / (n * steps) * 1e6:.3f} without, {w_dive / w_flat:.2f}x (target <= 1.15x)"
        )
    one = {k: v[:1] for k, v in factors.items() if k in COEFFICIENTS}
    w = best(lambda: simulate_batch(sc, "ds-adrc", speed[:1], direction[:1], one), 3)
    same_run.figure("a batch step's fixed cost", w / steps * 1e6, "us", target=200)
    print(f"  simulate_batch, 1 lane: {w / steps * 1e6:.0f} us per step, the fixed cost (target <= 200 us)")
    sc_full = load_scenario("paper-disturbance")
    r = simulate(sc_full, "ds-adrc", record=False)
    one = best(lambda: simulate(sc_full, "ds-adrc", record=False), 3)
    same_run.figure("one vehicle, paper mission", r.metrics.duration_s / one, "x real time", "higher", 500)
    print(
        f"  one vehicle, the paper mission ({r.metrics.duration_s:.0f} s simulated): {one:.2f} s wall, "
        f"{r.metrics.duration_s / one:.0f}x real time (target >= 500x)"
    )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--sim-s", type=float, default=20.0)
    ap.add_argument("--skip-dask", action="store_true")
    ap.add_argument("--lanes-only", action="store_true", help="only the lane-step and fixed per-step costs")
    ap.add_argument("--repeat", type=int, default=2, help="rounds of the in-process / --workers 2 comparison")
    args = ap.parse_args(argv)
    from sitl.plant import compiled_model

    print(
        f"the plant's RK4: {'compiled (numba)' if compiled_model.AVAILABLE else 'numpy reference'} "
        f"(UUV_NUMBA=0 for the reference)"
    )
    lane_costs(args.n, args.sim_s)
    if args.lanes_only:
        return
    tmp = Path(tempfile.mkdtemp(prefix="bench-campaign-"))
    sc = short_scenario(tmp, args.sim_s)
    base = replace(default_campaign(args.n, 1), scenarios=(sc,), controllers=("ds-adrc",))
    steps = int(round(args.sim_s / 0.02)) + 1

    print(f"campaign: {args.n} runs of {args.sim_s:g} s simulated ({steps} steps), nav drawn, DS-ADRC")
    timing = {}
    ref = None
    for chunk in (100, 1000, 10_000):
        if chunk > args.n:
            continue
        c = replace(base, chunk=chunk)
        t = time.perf_counter()
        run_campaign(c, tmp / f"c{chunk}", quiet=True)
        timing[chunk] = time.perf_counter() - t
        runs = load_runs(c, tmp / f"c{chunk}")
        ok = True if ref is None else same(ref, runs)
        ref = runs if ref is None else ref
        us = timing[chunk] / (args.n * steps) * 1e6
        same_run.figure(f"campaign in process, chunks of {chunk}", args.n / timing[chunk], "runs/s", "higher")
        print(
            f"  in process, chunks of {chunk:6d}: {timing[chunk]:7.1f} s, {args.n / timing[chunk]:7.1f} runs/s, "
            f"{us:.3f} us per vehicle-step; identical to chunks of 100: {ok}"
        )

    def timed(c, where: str, workers: int = 0) -> float:
        t = time.perf_counter()
        run_campaign(c, tmp / where, workers=workers, quiet=True)
        return time.perf_counter() - t

    def two_workers(chunk: int, against: int, note: str = "") -> None:
        """--workers 2 against the in-process run of `against`-run chunks, the two alternated
        `--repeat` times and the best of each kept: on a shared machine a neighbour's burst
        otherwise decides the ratio (single pairs here ranged 1.4x-2.0x)."""
        c, ref_c = replace(base, chunk=chunk), replace(base, chunk=against)
        one, two = [timing[against]], []
        for r in range(args.repeat):
            two.append(timed(c, f"w2-{chunk}-{r}", workers=2))
            if r + 1 < args.repeat:
                one.append(timed(ref_c, f"again-{against}-{r}"))
        w2 = min(two)
        same_run.figure(f"campaign --workers 2, chunks of {chunk}", args.n / w2, "runs/s", "higher")
        print(
            f"  --workers 2, chunks of {chunk}: {w2:7.1f} s, {args.n / w2:7.1f} runs/s; identical: "
            f"{same(ref, load_runs(c, tmp / f'w2-{chunk}-0'))}; speed-up over in process (chunks of {against}): "
            f"{min(one) / w2:.2f}x{note} (best of {args.repeat} each, alternated: in process "
            f"{', '.join(f'{x:.1f}' for x in one)} s, --workers 2 {', '.join(f'{x:.1f}' for x in two)} s)"
        )

    two_workers(1000, 1000, " (target >= 1.7x)")
    if 10_000 in timing and args.n % 2 == 0:  # two chunks, one a worker, against the one big chunk in process
        two_workers(args.n // 2, 10_000)
    if not args.skip_dask:
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None, host="127.0.0.1") as cl:
            c = replace(base, chunk=1000)  # (the loop above left c at its last chunk size, one chunk)
            t = time.perf_counter()
            run_campaign(c, tmp / "dask", dask=cl.scheduler_address, quiet=True)
            dk = time.perf_counter() - t
        same_run.figure("campaign on Dask (2 workers)", args.n / dk, "runs/s", "higher")
        print(
            f"  Dask LocalCluster (2 workers), chunks of 1000: {dk:7.1f} s, {args.n / dk:7.1f} runs/s; identical: "
            f"{same(ref, load_runs(c, tmp / 'dask'))}"
        )
    same_run.figure("peak RSS, this process", rss_mib(resource.RUSAGE_SELF), "MiB")
    same_run.figure("peak RSS, the largest worker", rss_mib(resource.RUSAGE_CHILDREN), "MiB")
    print(
        f"  peak resident memory: this process {rss_mib(resource.RUSAGE_SELF):.0f} MiB, its worker processes "
        f"{rss_mib(resource.RUSAGE_CHILDREN):.0f} MiB (the largest child)"
    )


if __name__ == "__main__":
    same_run.main(main)
