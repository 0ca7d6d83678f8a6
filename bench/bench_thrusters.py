"""The paper mission (case 2) on thrusters like real ones, against the autopilot's mixer that
assumes the MkII's symmetric k n|n| unless told THR_ASTERN: each departure alone, then all three.

    python bench/bench_thrusters.py [--nav ideal|ins|dvl|FILE] [--baseline REV]

In process (sitl.sim.closed_loop, ideal navigation unless --nav): the scenario's ``thrusters:`` section
(sitl.plant.thrusters) with 70 % thrust astern, a 150 rpm dead band, a spin-down three times slower
than the spin-up (0.3 s against 0.1 s); with and without the mixer told the astern ratio
(THR_ASTERN) and the motors' lag (THR_TAU_UP / THR_TAU_DN: what DS-ADRC's observers are told
acted). Each row: steady cross-track, hard reversals per minute (the worse thruster) and
the share of steps at a limit, per controller.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import same_run  # noqa: E402

same_run.use_code()

from sitl.plant.sensors import load_nav  # noqa: E402
from sitl.plant.thrusters import ThrusterSpec  # noqa: E402
from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.sim.closed_loop import simulate  # noqa: E402

ALL = {"astern_ratio": 0.7, "dead_band_rpm": 150.0, "spin_down_s": 0.3}
LAG = {"THR_TAU_UP": 0.1, "THR_TAU_DN": 0.3}  # the observers told the motors' lag (core.model.thrust_lag)
# (name, the simulated thrusters, what the autopilot is told: THR_ASTERN, THR_TAU_UP / _DN)
CASES = [
    ("the MkII's (symmetric)", {}, {}),
    ("the MkII's, THR_TAU 0.1 s", {}, {"THR_TAU_UP": 0.1}),
    ("astern 70 %", {"astern_ratio": 0.7}, {}),
    ("astern 70 %, THR_ASTERN 0.7", {"astern_ratio": 0.7}, {"THR_ASTERN": 0.7}),
    ("dead band 150 rpm", {"dead_band_rpm": 150.0}, {}),
    ("spin-down 0.3 s (up 0.1 s)", {"spin_down_s": 0.3}, {}),
    ("spin-down 0.3 s, THR_TAU", {"spin_down_s": 0.3}, LAG),
    ("all three", ALL, {}),
    ("all three, THR_ASTERN 0.7", ALL, {"THR_ASTERN": 0.7}),
    ("all three, THR_ASTERN, THR_TAU", ALL, {"THR_ASTERN": 0.7, **LAG}),
]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nav", default="ideal", help="navigation preset or file (default ideal)")
    args = ap.parse_args(argv)
    base = replace(load_scenario("paper-disturbance"), nav=load_nav(args.nav))
    print(f"nav {args.nav}")
    print(f"{'thrusters':<32}" + "".join(f"{c + ': ss m / rev/min / sat':>32}" for c in ("ds-adrc", "dsc", "pid")))
    for name, kw, told in CASES:
        sc = replace(base, thrusters=ThrusterSpec(**kw))
        cells = []
        for controller in ("ds-adrc", "dsc", "pid"):
            m = simulate(sc, controller, params=sc.params_for(controller).replace(**told), record=False).metrics
            rev = max(m.reversals_per_min_port, m.reversals_per_min_stbd)
            same_run.figure(f"{name}, {controller}: xtrack_ss", m.xtrack_ss_m, "m")
            same_run.figure(f"{name}, {controller}: hard reversals", rev, "/min")
            cells.append(
                f"{m.xtrack_ss_m:.4f} / {rev:4.1f} / {100 * m.saturation_fraction:4.1f} %"
                + ("" if m.mission_complete else " (incomplete)")
            )
        print(f"{name:<32}" + "".join(f"{c:>32}" for c in cells))


if __name__ == "__main__":
    same_run.main(main)
