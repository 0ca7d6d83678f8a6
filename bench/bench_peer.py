"""One vehicle's closed loop against a peer's, side by side in one process: the project's paper
mission (uuv-sim's, DS-ADRC, the MkII model, 50 Hz) against PythonVehicleSimulator's Otter loop.

  python bench/bench_peer.py [--peer PATH] [--rounds 5] [--baseline REV]

PATH: a checkout of https://github.com/cybergalactic/PythonVehicleSimulator (not on the package
index; the directory holding ``src/python_vehicle_simulator`` or that package itself). The peer's
own code runs, nothing of it re-implemented: its ``otter('headingAutopilot', 100.0, 0.3, -30.0,
200.0)`` (its main.py's Otter case) stepped as its ``lib.mainLoop.simulate`` steps it -- the
heading autopilot, the 6-DOF dynamics, ``attitudeEuler`` -- at its 0.02 s, as many steps as the
paper mission takes, without ``simulate``'s table of every step (it grows by np.vstack, a copy of
the whole table each step; counting it would flatter us). Rounds alternate the two loops; each
figure is the best of the rounds (a shared machine) and the ratio is taken within the run, so
it holds on a slower or busier day when the absolute times do not.

Printed: the cost of one step of each loop (us), their ratio (target >= 4x the peer), the
project's real-time factor on the paper mission (target >= 1000x), and the cost of the control
step alone (Pilot.step, bench/bench_core.py's (a)). Without PATH: "peer not given", and our
figures alone. ``--baseline REV`` (bench/same_run.py): every figure beside another revision's
measured in the same run, the peer's too: a regression is measured side by side, not against a
figure from another day.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
import time
from pathlib import Path

import same_run

same_run.use_code()

from bench_core import step_cost_us  # noqa: E402

from sitl.scenarios.scenario import load_scenario  # noqa: E402
from sitl.sim.closed_loop import CONTROL_STEP_S, simulate  # noqa: E402

PEER_RATIO_TARGET = 4.0
REAL_TIME_TARGET = 1000.0


def load_peer(path: Path):
    """(otter class, attitudeEuler) from the peer's checkout at ``path``."""
    root = path / "src" if (path / "src" / "python_vehicle_simulator").is_dir() else path
    if not (root / "python_vehicle_simulator").is_dir():
        if path.name == "python_vehicle_simulator":
            root = path.parent
        else:
            raise SystemExit(f"--peer {path}: no python_vehicle_simulator package there (or in its src/)")
    os.environ.setdefault("MPLBACKEND", "Agg")  # its lib imports pyplot
    sys.path.insert(0, str(root))
    otter = importlib.import_module("python_vehicle_simulator.vehicles.otter").otter
    gnc = importlib.import_module("python_vehicle_simulator.lib.gnc")
    return otter, gnc.attitudeEuler


def peer_step_us(otter, attitude_euler, steps: int, h: float) -> float:
    """The peer's loop body (lib.mainLoop.simulate's, headingAutopilot mode), ``steps`` times: us a step."""
    import numpy as np

    vehicle = otter("headingAutopilot", 100.0, 0.3, -30.0, 200.0)
    eta = np.array([0, 0, 0, 0, 0, 0], float)
    nu, u_actual = vehicle.nu, vehicle.u_actual
    t0 = time.perf_counter()
    for _ in range(steps):
        u_control = vehicle.headingAutopilot(eta, nu, h)
        [nu, u_actual] = vehicle.dynamics(eta, nu, u_actual, u_control, h)
        eta = attitude_euler(eta, nu, h)
    wall = time.perf_counter() - t0
    if not np.all(np.isfinite(eta)):
        raise SystemExit("the peer's Otter diverged: not a run to compare with")
    return wall / steps * 1e6


def ours() -> tuple[float, float, int]:
    """(us a step, real-time factor, steps) of one vehicle on the paper mission, closed loop."""
    r = simulate(load_scenario("paper-disturbance"), "ds-adrc", record=False)
    steps = int(round(r.metrics.duration_s / CONTROL_STEP_S))
    return r.wall_s / steps * 1e6, r.metrics.duration_s / r.wall_s, steps


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peer", type=Path, help="a checkout of cybergalactic/PythonVehicleSimulator")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args(argv)
    peer = load_peer(args.peer) if args.peer else None
    ours()  # the compiled plant loaded (or compiled) first
    best_us, best_rate, steps = math.inf, 0.0, 0
    best_peer = math.inf
    for _ in range(args.rounds):
        us, rate, steps = ours()
        best_us, best_rate = min(best_us, us), max(best_rate, rate)
        if peer is not None:
            best_peer = min(best_peer, peer_step_us(*peer, steps, CONTROL_STEP_S))
    control = same_run.figure("the control step alone", min(step_cost_us() for _ in range(3)), "us")
    same_run.figure("one vehicle, paper mission, a step", best_us, "us")
    same_run.figure("one vehicle, paper mission, real time", best_rate, "x", "higher", REAL_TIME_TARGET)
    ok = lambda good: "OK" if good else "MISS"  # noqa: E731
    print(f"one vehicle, paper mission ({steps} steps of {CONTROL_STEP_S * 1e3:.0f} ms), best of {args.rounds} rounds:")
    print(f"  ours: {best_us:.1f} us a step (control step alone {control:.1f} us)")
    print(f"  real time: {best_rate:.0f}x  (target >= {REAL_TIME_TARGET:.0f}x: {ok(best_rate >= REAL_TIME_TARGET)})")
    if peer is None:
        print("  peer: peer not given (--peer PATH to a PythonVehicleSimulator checkout)")
        return
    same_run.figure("the peer's Otter loop (its code, the same on both sides)", best_peer, "us a step")
    ratio = same_run.figure("ours against the peer", best_peer / best_us, "x its speed", "higher", PEER_RATIO_TARGET)
    print(f"  peer, PythonVehicleSimulator's Otter loop: {best_peer:.1f} us a step")
    verdict = ok(ratio >= PEER_RATIO_TARGET)
    print(f"  ratio: ours is {ratio:.2f}x the peer's speed  (target >= {PEER_RATIO_TARGET:.0f}x: {verdict})")


if __name__ == "__main__":
    same_run.main(main)
