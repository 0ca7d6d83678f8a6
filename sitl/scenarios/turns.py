"""Polylines as planners draw them, with the corners a vehicle has to fly (for uuv-sim's runs,
bench/bench_turns.py and tests/sim/test_turns.py): a U-turn in chords, a right angle, a zigzag.
Points (north, east) in m; the vehicle starts at (0, 0) heading north (scenario ``calm``)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from sitl.scenarios.scenario import Scenario, load_scenario

U_TURN_RADIUS_M = 15.0
STRAIGHT_M = 60.0


def u_turn(spacing_m: float, radius_m: float = U_TURN_RADIUS_M) -> np.ndarray:
    """North for STRAIGHT_M, a half circle of ``radius_m`` to the right in chords of about
    ``spacing_m``, south back to the start's latitude."""
    n = max(1, round(math.pi * radius_m / spacing_m))
    a = math.pi * np.arange(1, n + 1) / n
    arc = np.stack([STRAIGHT_M + radius_m * np.sin(a), radius_m - radius_m * np.cos(a)], axis=1)
    return np.vstack([[STRAIGHT_M, 0.0], arc, [0.0, 2.0 * radius_m]])


def right_angle() -> np.ndarray:
    return np.array([[STRAIGHT_M, 0.0], [STRAIGHT_M, STRAIGHT_M]])


def zigzag(angle_deg: float = 150.0, leg_m: float = 30.0, legs: int = 5) -> np.ndarray:
    """North 40 m, then ``legs`` legs of ``leg_m``, turning ``angle_deg`` right and left by turns."""
    pts, heading, side = [(40.0, 0.0)], 0.0, 1.0
    for _ in range(legs):
        heading += side * math.radians(angle_deg)
        side = -side
        x, y = pts[-1]
        pts.append((x + leg_m * math.cos(heading), y + leg_m * math.sin(heading)))
    return np.array(pts)


def cases() -> dict[str, np.ndarray]:
    """The issue's set: U-turns at 2 / 3 / 5 / 8 / 12 m chords, a 90 deg corner, a 150 deg zigzag."""
    out = {f"U-turn, {s:g} m chords": u_turn(s) for s in (2.0, 3.0, 5.0, 8.0, 12.0)}
    out["90 deg corner"] = right_angle()
    out["150 deg zigzag"] = zigzag()
    return out


def scenario(path: np.ndarray, base: str = "calm", max_time_s: float = 600.0) -> Scenario:
    return replace(load_scenario(base), path=np.asarray(path, float), max_time_s=max_time_s)
