"""Effect of the LOS lookahead Delta (docs/method.md: the paper gives none) on the paper mission.

python bench/sweep_lookahead.py [--scenario paper-disturbance] [--controller ds-adrc] [--baseline REV]
"""

from __future__ import annotations

import argparse

import same_run  # noqa: E402

same_run.use_code()

from autopilot.config import Params  # noqa: E402
from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.sim.closed_loop import simulate  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="paper-disturbance")
    ap.add_argument("--controller", default="ds-adrc")
    args = ap.parse_args(argv)
    sc = load_scenario(args.scenario)
    print(f"{args.scenario}, {args.controller}: LOS lookahead sweep (hull length 1.93 m)")
    print(
        f"{'Delta (m)':>9s} {'x L':>5s} {'complete':>8s} {'ss (m)':>8s} {'RMS (m)':>8s} {'max (m)':>8s} "
        f"{'settle mean (s)':>15s} {'rev/min p, s':>12s} {'saturated':>9s}"
    )
    for delta in (2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 12.0):
        m = simulate(sc, args.controller, params=Params().replace(LOS_DELTA=delta), record=False).metrics
        settled = [s for s in m.settle_s if s is not None]
        mean = sum(settled) / len(settled) if settled else float("nan")
        same_run.figure(f"Delta {delta:g} m: xtrack_ss", m.xtrack_ss_m, "m")
        same_run.figure(
            f"Delta {delta:g} m: hard reversals", max(m.reversals_per_min_port, m.reversals_per_min_stbd), "/min"
        )
        print(
            f"{delta:9.1f} {delta / 1.929:5.1f} {str(m.mission_complete):>8s} {m.xtrack_ss_m:8.4f} "
            f"{m.xtrack_rms_m:8.4f} {m.xtrack_max_m:8.3f} {mean:15.1f} "
            f"{m.reversals_per_min_port:5.1f}, {m.reversals_per_min_stbd:4.1f} {m.saturation_fraction:9.3f}"
        )
    return 0


if __name__ == "__main__":
    same_run.main(main)
