"""The depth loop tuned on a vehicle's heave (``uuv-tune``, after the horizontal gains). Pure.

Every candidate carries the vehicle's heave b0 (ADZ_B0: the fit's 1/m33, or the vehicle
file's model) and a point of a grid over the depth observer's bandwidth w (its three gains
placed from it, core.control.eso.heading_gains) and the surfaces' gain k1, k2 = 2.5 k1. The
shipped defaults fly beside them as candidate 0. Each flies depth steps 0 -> 3 -> 1 m (90 s)
with a Bar30's rate, noise and latency and a slow 1 N push (sitl.sim.depth_steps) on ``draws``
heaves: the vehicle file's, and its coefficients drawn within their standard errors (the
identified heave's) or +-30 % (an assumed one). The choice: among candidates whose worst
overshoot is <= OVERSHOOT_MAX, worst hard reversals <= REVERSALS_MAX a minute and thrust step
RMS at most STEP_GROWTH_MAX times the defaults' (a loop that tracks closer by working the
thruster harder is not better), the smallest worst tracking error (the depth from the loop's
reference, RMS); if none, the defaults.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from autopilot.config import Params
from autopilot.core.control.eso import heading_gains
from autopilot.core.model.heave import Heave
from sitl.scenarios.vehicle import Vehicle
from sitl.sim.depth_steps import BAR30, fly_depth, paper_like_push

OBSERVER_W = (1.5, 2.0, 3.0)  # rad/s (the shipped 2)
SURFACE_K1 = (0.4, 0.6, 0.9)  # 1/s (the shipped 0.6, k2 1.5)
K2_OVER_K1 = 2.5
OVERSHOOT_MAX = 0.05
REVERSALS_MAX = 3.0
STEP_GROWTH_MAX = 1.5
FIRST_M, SECOND_M, SWITCH_S, END_S = 3.0, 1.0, 45.0, 90.0


@dataclass
class DepthChoice:
    index: int
    params: dict[str, float]
    rows: list[dict]  # per candidate: its parameters and worst figures
    feasible: bool


def heave_draws(vehicle: Vehicle, draws: int, seed: int) -> list[Heave]:
    """The vehicle's heave, then ``draws - 1`` drawn around it (uniform within +-2 standard errors
    of an identified heave, +-30 % of an assumed one)."""
    hv = vehicle.heave
    coef = (((vehicle.identified or {}).get("heave") or {}).get("coefficients")) or {}
    rng = np.random.default_rng(seed)
    out = [hv]
    for _ in range(draws - 1):

        def drawn(value: float, key: str) -> float:
            se = (coef.get(key) or {}).get("se")
            width = 2.0 * float(se) if se is not None and not hv.assumed else 0.3 * abs(value)
            return float(value + rng.uniform(-width, width))

        m33 = max(drawn(float(hv.m33), "m33"), 0.5 * float(hv.m33))
        out.append(
            replace(
                hv,
                Z_wdot=float(hv.m) - m33,
                Z_w=max(0.0, drawn(float(hv.Z_w), "Z_w")),
                Z_ww=max(0.0, drawn(float(hv.Z_ww), "Z_ww")),
                net_buoyancy_n=drawn(float(hv.net_buoyancy_n), "net_buoyancy_n"),
            )
        )
    return out


def b0_of(vehicle: Vehicle) -> float:
    """ADZ_B0: the identified 1/m33, or the vehicle file's heave model's."""
    b = (((vehicle.identified or {}).get("heave") or {}).get("b0_heave") or {}).get("value")
    return round(float(b if b is not None else vehicle.heave.b_heave), 6)


def depth_candidates(vehicle: Vehicle, base: Params | None = None) -> list[dict[str, float]]:
    base = base or Params()
    out = [{"ADZ_B0": base["ADZ_B0"]}]
    b0, delta = b0_of(vehicle), base["ADZ_DELTA"]
    for w in OBSERVER_W:
        b1, b2, b3 = heading_gains(w, delta)
        for k1 in SURFACE_K1:
            out.append(
                {
                    "ADZ_B0": b0,
                    "ADZ_BETA1": round(b1, 4),
                    "ADZ_BETA2": round(b2, 4),
                    "ADZ_BETA3": round(b3, 4),
                    "ADZ_K1": k1,
                    "ADZ_K2": round(K2_OVER_K1 * k1, 4),
                }
            )
    return out


def fly_candidate(values: dict[str, float], heaves: list[Heave], base: Params, seed: int) -> dict:
    """A candidate's worst figures over the heaves."""
    p = base.replace(**values)
    worst = {"overshoot": 0.0, "tracking_rms_m": 0.0, "reversals_per_min": 0.0, "step_rms_n": 0.0}
    for i, hv in enumerate(heaves):
        run = fly_depth(
            p,
            lambda t: FIRST_M if t < SWITCH_S else SECOND_M,
            END_S,
            hv,
            disturbance=paper_like_push(),
            seed=seed + i,
            **BAR30,
        )
        t, z = run.t, run.z
        over = max((z[t < SWITCH_S].max() - FIRST_M) / FIRST_M, (SECOND_M - z[t >= SWITCH_S].min()) / 2.0, 0.0)
        ref = run.v1
        f = run.health()
        figures = {
            "overshoot": float(over),
            "tracking_rms_m": float(np.sqrt(np.mean((z - ref) ** 2))),
            "reversals_per_min": f.reversals_per_min[0],
            "step_rms_n": f.step_rms_n[0],
        }
        worst = {k: max(worst[k], figures[k]) for k in worst}
    return {**values, **{k: round(v, 5) for k, v in worst.items()}}


def tune_depth(vehicle: Vehicle, draws: int = 4, seed: int = 1, base: Params | None = None) -> DepthChoice:
    base = base or Params()
    heaves = heave_draws(vehicle, draws, seed)
    cands = depth_candidates(vehicle, base)
    rows = [fly_candidate(c, heaves, base, seed) for c in cands]
    step_max = STEP_GROWTH_MAX * rows[0]["step_rms_n"]

    def fits(r: dict) -> bool:
        return (
            r["overshoot"] <= OVERSHOOT_MAX and r["reversals_per_min"] <= REVERSALS_MAX and r["step_rms_n"] <= step_max
        )

    ok = [i for i, r in enumerate(rows) if fits(r)]
    index = min(ok, key=lambda i: rows[i]["tracking_rms_m"]) if ok else 0
    return DepthChoice(index, cands[index], rows, bool(ok))
