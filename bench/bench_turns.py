"""Turns the hull can follow: planner polylines (sitl.scenarios.turns) flown in uuv-sim, calm water, ideal
navigation, DS-ADRC, on the polyline's legs (WP_FILLET 0) and on corner arcs (1, the default).

Prints per case: hard reversals per minute (port / stbd), saturated steps, cross-track steady
on the straights, RMS on the arcs (against the planned corner path), RMS against the polyline,
duration; then the targets (<= 3 reversals/min per thruster, <= 2 % saturated, steady <= 0.05 m,
turn RMS <= 0.15 m) as OK/MISS; then the paper's mission on arcs beside its legs, in its current.

    python bench/bench_turns.py [--baseline REV]
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace

import same_run

same_run.use_code()

from autopilot.config import Params  # noqa: E402
from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.scenarios.turns import cases, scenario  # noqa: E402
from sitl.sim.closed_loop import simulate  # noqa: E402


def row(name, m):
    same_run.figure(f"{name}: hard reversals", max(m.reversals_per_min_port, m.reversals_per_min_stbd), "/min")
    same_run.figure(f"{name}: xtrack_ss", m.xtrack_ss_m, "m")
    if math.isfinite(m.xtrack_turn_rms_m):
        same_run.figure(f"{name}: turn RMS", m.xtrack_turn_rms_m, "m")
    f = lambda v, d=3: "-" if not math.isfinite(v) else f"{v:.{d}f}"  # noqa: E731
    print(
        f"{name:24s} {m.reversals_per_min_port:5.1f} / {m.reversals_per_min_stbd:<5.1f} "
        f"{100 * m.saturation_fraction:6.2f} "
        f"{f(m.xtrack_ss_m, 4):>8s} {f(m.xtrack_turn_rms_m):>7s} {f(m.xtrack_leg_rms_m):>7s} {m.duration_s:7.1f}"
        f" {'yes' if m.mission_complete else 'NO'}"
    )


def main(argv: list[str]) -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    head = f"{'':24s} {'rev/min p/s':13s} {'sat %':>6s} {'ss (m)':>8s} {'turn':>7s} {'vs poly':>7s} {'t (s)':>7s}"
    misses = []
    for fillet in (0, 1):
        print(f"\nWP_FILLET = {fillet} ({'corner arcs' if fillet else 'the polyline legs'})\n{head}")
        p = Params().replace(WP_FILLET=fillet)
        for name, path in cases().items():
            m = simulate(scenario(path), "ds-adrc", params=p, record=False).metrics
            row(f"{name}, WP_FILLET {fillet}", m)
            if fillet:
                ok = (
                    max(m.reversals_per_min_port, m.reversals_per_min_stbd) <= 3.0
                    and m.saturation_fraction <= 0.02
                    and m.xtrack_ss_m <= 0.05
                    and m.xtrack_turn_rms_m <= 0.15
                    and m.mission_complete
                )
                if not ok:
                    misses.append(name)
    print(f"\ntargets (arcs): {'OK' if not misses else 'MISS: ' + ', '.join(misses)}")
    print(f"\npivots instead of arcs above 120 deg (WP_PIVOT_ANGLE = 120)\n{head}")
    m = simulate(
        scenario(cases()["150 deg zigzag"]), "ds-adrc", params=Params().replace(WP_PIVOT_ANGLE=120.0), record=False
    ).metrics
    row("150 deg zigzag, pivots", m)
    print(f"\nthe paper's mission (uuv-sim paper-current, 0.5 m/s current)\n{head}")
    for fillet in (0, 1):
        p = Params().replace(WP_FILLET=fillet)
        sc = replace(load_scenario("paper-current"), params={})  # the scenario keeps the paper's legs: here both
        row(f"WP_FILLET = {fillet}", simulate(sc, "ds-adrc", params=p, record=False).metrics)


if __name__ == "__main__":
    same_run.main(main)
