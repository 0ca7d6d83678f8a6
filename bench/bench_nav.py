"""Path following under real navigation: presets, the rate x latency x noise sweep, the Monte Carlo.

    python bench/bench_nav.py [--presets] [--sweep] [--monte-carlo N] [--jobs K] [--config FILE]
        [--baseline REV]

Every figure is uuv-sim's (sitl.sim.closed_loop) on paper-disturbance, and every cross-track figure
comes with thruster health: hard reversals per minute (the worse thruster), share of steps at a
limit, RMS of the step-to-step thrust change. Each table ends with the targets of the
real-navigation issue and OK / MISS. Runs go to K worker processes (default: the CPUs).
"""

from __future__ import annotations

import argparse
import itertools
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import same_run  # noqa: E402

same_run.use_code()

from autopilot.config import Params, load_yaml, params_from_mapping  # noqa: E402
from sitl.plant.sensors import PRESETS, draw_conditions, nav_conditions  # noqa: E402
from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.sim.closed_loop import monte_carlo_inputs, simulate, simulate_batch  # noqa: E402

SCENARIO = "paper-disturbance"
PRESET_TARGET_SS = {"ideal": 0.01, "ins": 0.015, "dvl": 0.03}


def _params(config: str | None) -> Params | None:
    return params_from_mapping(load_yaml(config)) if config else None


def _run(job):
    controller, nav, config = job
    m = simulate(
        load_scenario(SCENARIO), controller, params=_params(config), record=False, nav=nav_conditions(nav)
    ).metrics
    return job, m


def _row(m) -> str:
    return (
        f"{'yes' if m.mission_complete else 'NO':>4s} {m.xtrack_ss_m:8.4f} {m.xtrack_rms_m:7.3f} "
        f"{m.reversals_per_min:8.1f} {m.saturation_fraction:7.3f} {m.thrust_step_rms_n:7.2f}"
    )


HEAD = f"{'done':>4s} {'ss (m)':>8s} {'RMS (m)':>7s} {'rev/min':>8s} {'sat':>7s} {'step N':>7s}"


def presets(pool, config) -> bool:
    jobs = [(c, n, config) for n in PRESETS for c in ("ds-adrc", "pid", "dsc")]
    res = dict(pool.map(_run, jobs))
    print(f"\nPresets ({SCENARIO}):\n{'nav':6s} {'controller':9s} {HEAD}")
    ok = True
    for (c, n, _), m in res.items():
        print(f"{n:6s} {c:9s} {_row(m)}")
    for n in PRESETS:
        a, pid = res[("ds-adrc", n, config)], res[("pid", n, config)]
        hit = (
            a.mission_complete
            and a.xtrack_ss_m <= PRESET_TARGET_SS[n]
            and a.reversals_per_min <= 3.0
            and a.saturation_fraction <= 0.02
            and a.xtrack_ss_m <= pid.xtrack_ss_m
        )
        ok &= hit
        same_run.figure(f"{n}: DS-ADRC xtrack_ss", a.xtrack_ss_m, "m", target=PRESET_TARGET_SS[n])
        same_run.figure(f"{n}: DS-ADRC reversals", a.reversals_per_min, "/min", target=3.0)
        print(
            f"  target {n}: DS-ADRC ss <= {PRESET_TARGET_SS[n]} m and <= PID's ({pid.xtrack_ss_m:.4f}), "
            f"<= 3 reversals/min per thruster, <= 2 % saturated: {'OK' if hit else 'MISS'}"
        )
    return ok


SWEEP_RATES = (50.0, 25.0, 10.0, 5.0)
SWEEP_LATENCIES = (0.0, 0.02, 0.04, 0.06)


def _sweep_nav(rate, latency, noise):
    d = {
        "name": f"{rate:g}Hz/{latency * 1e3:g}ms/{'noise' if noise else 'clean'}",
        "velocity_rate_hz": rate,
        "velocity_latency_s": latency,
        "latency_s": min(latency, 0.02),
    }
    if noise:
        d.update(heading_sigma_deg=0.2, velocity_sigma_ms=0.02, yaw_rate_sigma_dps=0.2)
    return d


def sweep(pool, config) -> bool:
    """Position/velocity rate x latency x noise (heading at 50 Hz, its latency min(latency, 20 ms))."""
    cells = list(itertools.product(SWEEP_RATES, SWEEP_LATENCIES, (False, True)))
    jobs = [("ds-adrc", _sweep_nav(*cell), config) for cell in cells]
    res = [m for _, m in pool.map(_run, jobs)]
    print(
        "\nSweep (DS-ADRC; velocity and position at the rate, heading 50 Hz; noise: heading 0.2 deg, "
        "velocity 0.02 m/s, rate 0.2 deg/s):"
    )
    print("| rate | latency | noise | complete | xtrack_ss (m) | reversals/min | saturated |")
    print("|---|---|---|---|---|---|---|")
    ok = True
    for (rate, lat, noise), m in zip(cells, res):
        hit = m.mission_complete and m.xtrack_ss_m <= 0.05 and m.reversals_per_min <= 6.0
        ok &= hit
        print(
            f"| {rate:g} Hz | {lat * 1e3:g} ms | {'on' if noise else 'off'} | {'yes' if m.mission_complete else 'NO'} "
            f"| {m.xtrack_ss_m:.4f} | {m.reversals_per_min:.1f} | {m.saturation_fraction:.3f} |{'' if hit else ' MISS'}"
        )
    worst_ss = max(m.xtrack_ss_m for m in res)
    worst_rev = max(m.reversals_per_min for m in res)
    same_run.figure("sweep: worst xtrack_ss", worst_ss, "m", target=0.05)
    same_run.figure("sweep: worst reversals", worst_rev, "/min", target=6.0)
    print(
        f"  target: every cell completes, xtrack_ss <= 0.05 m (worst {worst_ss:.4f}), <= 6 reversals/min "
        f"(worst {worst_rev:.1f}): {'OK' if ok else 'MISS'}"
    )
    return ok


def _mc_chunk(args):
    lo, hi, n_total, seed, config = args
    speed, direction, factors = monte_carlo_inputs(n_total, seed)
    lanes = draw_conditions(n_total, np.random.default_rng(seed + 1))
    sl = slice(lo, hi)
    b = simulate_batch(
        load_scenario(SCENARIO),
        "ds-adrc",
        speed[sl],
        direction[sl],
        {k: v[sl] for k, v in factors.items()},
        params=_params(config),
        nav_lanes={k: v[sl] for k, v in lanes.items()},
        seed=seed + lo,
    )
    return b.metrics, b.sim_s, b.wall_s


def monte_carlo(pool, n, seed, jobs, config) -> bool:
    """As ``uuv-sim --monte-carlo N`` (its draws), lanes split between the workers."""
    t0 = time.perf_counter()
    edges = np.linspace(0, n, jobs + 1).astype(int)
    parts = list(
        pool.map(_mc_chunk, [(int(a), int(b), n, seed, config) for a, b in zip(edges[:-1], edges[1:]) if b > a])
    )
    wall = time.perf_counter() - t0
    ms = [m for part in parts for m in part[0]]
    ss = np.array([m.xtrack_ss_m for m in ms])
    rev = np.array([m.reversals_per_min for m in ms])
    sat = np.array([m.saturation_fraction for m in ms])
    done = np.mean([m.mission_complete for m in ms])
    sim_s = max(p[1] for p in parts)
    same_run.figure("Monte Carlo: xtrack_ss p95", np.percentile(ss, 95), "m", target=0.05)
    same_run.figure("Monte Carlo: reversals p95", np.percentile(rev, 95), "/min", target=6.0)
    same_run.figure("Monte Carlo: vehicle-s/s", n * sim_s / wall, "vehicle-s/s", "higher")
    print(
        f"\nMonte Carlo: {n} vehicles, DS-ADRC, {SCENARIO}, current 0-0.5 m/s any direction, +/-30 % hull, "
        f"nav drawn between ideal and dvl, seed {seed} ({wall:.0f} s wall on {jobs} workers, "
        f"{n * sim_s / wall:,.0f} vehicle-s/s)"
    )
    print(
        f"  complete {done:.1%}; xtrack_ss p50 {np.percentile(ss, 50):.4f} p95 {np.percentile(ss, 95):.4f} "
        f"max {ss.max():.4f} m; reversals/min p50 {np.percentile(rev, 50):.1f} p95 {np.percentile(rev, 95):.1f} "
        f"max {rev.max():.1f}; saturated p95 {np.percentile(sat, 95):.3f}"
    )
    ok = done == 1.0 and np.percentile(ss, 95) <= 0.05 and np.percentile(rev, 95) <= 6.0
    print(f"  target: 100 % complete, p95 xtrack_ss <= 0.05 m, p95 reversals <= 6/min: {'OK' if ok else 'MISS'}")
    return ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--presets", action="store_true")
    ap.add_argument("--sweep", action="store_true")
    ap.add_argument("--monte-carlo", type=int, metavar="N")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--config", metavar="FILE", help="parameter file (e.g. config/params/paper-gains.yaml)")
    args = ap.parse_args(argv)
    everything = not (args.presets or args.sweep or args.monte_carlo)
    ok = True
    with ProcessPoolExecutor(args.jobs) as pool:
        if args.presets or everything:
            ok &= presets(pool, args.config)
        if args.sweep or everything:
            ok &= sweep(pool, args.config)
        if args.monte_carlo or everything:
            ok &= monte_carlo(pool, args.monte_carlo or 1000, args.seed, args.jobs, args.config)
    print(f"\nall targets: {'OK' if ok else 'MISS'}")
    return 0 if ok else 1


if __name__ == "__main__":
    same_run.main(main)
