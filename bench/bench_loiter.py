"""LOITER in a current: distance to the loiter point and thruster health (issue 14 target).

The real Pilot (station keeping, core.guidance.station_keeping) against the MkII model, in-process: the vehicle
starts on the point at rest, heading north, in a current of --current m/s from each of
--directions directions, with the paper's yaw disturbance optional and navigation ideal or a
preset (ins: 10 Hz, dvl: 5 Hz + latency + noise). Prints per run the RMS and largest distance
to the point over --minutes, the hard reversals per minute of the worse thruster, the share of
time a thruster is at full thrust ("limit") and the share of steps the mixer cut the
controllers' request ("cut": station keeping limits astern thrust, so a pivot is slow), then the
worst of each.

    python bench/bench_loiter.py                      # 0.5 m/s, 8 directions, ideal nav, 5 min
    python bench/bench_loiter.py --nav dvl --disturbance

Target: RMS distance <= 3 m, <= 3 reversals per minute.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import same_run  # noqa: E402

same_run.use_code()

from autopilot.config import Params  # noqa: E402
from autopilot.core.pilot import CONTROL_STEP_S, Pilot  # noqa: E402
from autopilot.core.vehicle.thruster_health import ThrusterHealth  # noqa: E402
from sitl.plant.sensors import PRESETS, NavSensor  # noqa: E402
from sitl.plant.thrusters import ThrusterBank, ThrusterSpec  # noqa: E402
from sitl.scenarios.scenario import load_scenario, scenario_from_mapping  # noqa: E402
from sitl.sim.closed_loop import _fly, _initial_state, _nav  # noqa: E402


def run(current_ms: float, direction_deg: float, minutes: float, nav: str, disturbance: bool, params: Params) -> dict:
    env = {"current": {"speed_ms": current_ms, "direction_deg": direction_deg}}
    if disturbance:
        env["yaw_disturbance"] = load_scenario("paper-disturbance").describe()["environment"]["yaw_disturbance"]
    sc = scenario_from_mapping(
        {
            "name": "loiter",
            "description": "loiter",
            "path": [[1e6, 0]],
            "speed_ms": 1.0,
            "start": {"x_m": 0, "y_m": 0, "psi_deg": 0, "u_ms": 0, "v_ms": 0, "r_dps": 0},
            "environment": env,
            "max_time_s": minutes * 60.0,
        }
    )
    hull = sc.make_hull()
    bank = ThrusterBank(ThrusterSpec())
    pilot = Pilot(params)
    h = CONTROL_STEP_S
    cur_n, cur_e = sc.environment.current_ne(0.0)
    s = _initial_state(sc, cur_n, cur_e)
    pilot.start_loiter(_nav(0.0, s, cur_n, cur_e), 0.0, 0.0)
    sensor = None if nav == "ideal" else NavSensor(PRESETS[nav], h)
    health = ThrusterHealth(pilot.mixer.max_thrust_n, h)
    dist = []
    cut = [0]

    def keep(i, t, s, truth, got, out, tp, ts, esc):
        dist.append(math.hypot(s[3], s[4]))
        health.update(out.mix.thrust_port_n, out.mix.thrust_stbd_n)  # at a limit: |T| at full thrust
        cut[0] += bool(out.mix.saturated)

    _fly(pilot, hull, bank, sc, s, sc.environment.current_ne, sensor, params["MIX_ARM"], keep, None)
    d = np.asarray(dist)
    f = health.figures()
    return {
        "dir": direction_deg,
        "rms": float(np.sqrt(np.mean(d**2))),
        "max": float(d.max()),
        "rev": f.worst_reversals_per_min,
        "sat": f.saturation_fraction,
        "cut": cut[0] / max(len(d), 1),
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--current", type=float, default=0.5, help="current speed (m/s)")
    ap.add_argument("--directions", type=int, default=8, help="current directions, evenly spread")
    ap.add_argument("--minutes", type=float, default=5.0)
    ap.add_argument("--nav", default="ideal", help="ideal, or a nav preset (ins, dvl)")
    ap.add_argument("--disturbance", action="store_true", help="add the paper's yaw disturbance")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a parameter (repeatable)")
    a = ap.parse_args(argv)
    params = Params().replace(**{k: float(v) for k, v in (x.split("=", 1) for x in a.set)})
    print(
        f"LOITER, current {a.current:g} m/s, nav {a.nav}, {a.minutes:g} min, LOIT_RADIUS {params['LOIT_RADIUS']:g} m"
        + (", paper yaw disturbance" if a.disturbance else "")
    )
    print(f"{'towards':>8} {'RMS m':>7} {'max m':>7} {'rev/min':>8} {'limit %':>8} {'cut %':>6}")
    rows = []
    for k in range(a.directions):
        r = run(a.current, 360.0 * k / a.directions, a.minutes, a.nav, a.disturbance, params)
        rows.append(r)
        print(
            f"{r['dir']:8.0f} {r['rms']:7.2f} {r['max']:7.2f} {r['rev']:8.2f} {100 * r['sat']:8.2f} "
            f"{100 * r['cut']:6.1f}"
        )
    same_run.figure("worst RMS from the point", max(r["rms"] for r in rows), "m", target=3)
    same_run.figure("worst max from the point", max(r["max"] for r in rows), "m")
    same_run.figure("worst hard reversals", max(r["rev"] for r in rows), "/min", target=3)
    same_run.figure("worst at a limit", 100 * max(r["sat"] for r in rows), "%")
    print(
        f"{'worst':>8} {max(r['rms'] for r in rows):7.2f} {max(r['max'] for r in rows):7.2f} "
        f"{max(r['rev'] for r in rows):8.2f} {100 * max(r['sat'] for r in rows):8.2f} "
        f"{100 * max(r['cut'] for r in rows):6.1f}"
        "   (target: RMS <= 3 m, <= 3 rev/min)"
    )


if __name__ == "__main__":
    same_run.main(main)
