"""The identification manoeuvre (core.guidance.sysid) flown in process, as SYSID mode flies it on the vehicle.

The pilot, the manoeuvre and the log are the vehicle's (core.pilot.Pilot.excite,
core.guidance.sysid.Manoeuvre, core.vehicle.record); the hull, the thrusters, the current and the navigation are
the scenario's, or a vehicle file's (``hull:`` and ``thrusters:``): the vehicle whose numbers
``uuv-identify`` is to find. ``uuv-sim --sysid`` runs it and writes the control log.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from autopilot.config import Params
from autopilot.core.guidance.sysid import TOTAL_S
from autopilot.core.model.hull import Hull
from autopilot.core.pilot import CONTROL_STEP_S, Pilot
from autopilot.core.vehicle.events import Cause
from autopilot.core.vehicle.modes import SysidRun
from autopilot.core.vehicle.record import COLUMNS, tick_record
from autopilot.core.vehicle.thruster_health import HealthFigures, ThrusterHealth
from sitl.plant.sensors import NavConditions, NavSensor
from sitl.plant.thrusters import ThrusterBank, ThrusterSpec
from sitl.scenarios.scenario import Scenario
from sitl.sim.closed_loop import _fly, _initial_state, _nav


@dataclass
class SysidFlight:
    log: dict[
        str, np.ndarray
    ]  # core.vehicle.record.COLUMNS at 50 Hz; x..r the nav the pilot had, esc_rpm_* the motors'
    max_distance_m: float  # from where it began (the true position)
    max_speed_ms: float  # over ground
    health: HealthFigures
    complete: bool
    stopped: Cause | None = None  # why it ended early, as SYSID mode ends it (beyond SID_RADIUS, SID_REV_MAX)

    @property
    def left_radius(self) -> bool:
        return self.stopped is Cause.SYSID_RADIUS

    def summary(self) -> str:
        h = self.health
        why = f" ({self.stopped.value}, as the vehicle ends it)" if self.stopped is not None else ""
        return (
            f"manoeuvre {'complete' if self.complete else 'NOT complete'}{why}: {self.log['t'][-1]:.0f} s, "
            f"at most {self.max_distance_m:.0f} m from its start, {self.max_speed_ms:.2f} m/s; thrusters "
            f"{h.reversals_per_min[0]:.1f} / {h.reversals_per_min[1]:.1f} hard reversals per minute "
            f"(port / stbd, the PRBS's own switching included), {100 * h.saturation_fraction:.1f} % of steps at a limit"
        )


def fly_sysid(
    scenario: Scenario,
    params: Params | None = None,
    hull: Hull | None = None,
    thrusters: ThrusterSpec | None = None,
    nav: NavConditions | None = None,
    seed: int = 1,
) -> SysidFlight:
    """Fly the manoeuvre from the scenario's start in its environment; the scenario's path is not used."""
    p = scenario.params_for("ds-adrc", params)
    hull = hull or scenario.make_hull()
    bank = ThrusterBank(thrusters or scenario.thrusters)
    pilot = Pilot(p)
    env, h = scenario.environment, CONTROL_STEP_S
    arm = p["MIX_ARM"]
    nav = scenario.nav if nav is None else nav
    sensor = None if nav.is_ideal else NavSensor(nav, h, seed=seed)
    cur_n, cur_e = env.current_ne(0.0, *scenario.start[:2])
    s = _initial_state(scenario, cur_n, cur_e)
    run = SysidRun(pilot, p, _nav(0.0, s, cur_n, cur_e), 0.0)  # SYSID mode's own run of the manoeuvre
    done = [False]  # the manoeuvre's last excitation said it is over
    stopped: list[Cause | None] = [None]  # why SYSID mode would end it early (by the nav the pilot has)

    def step(got, t):
        stopped[0] = run.stop_cause(got)
        if stopped[0] is not None:
            raise _Ended
        ex = run.excitation(t, float(got.psi_rad))
        done[0] = ex.done
        out = pilot.excite(got, t, ex)
        run.flown(out, t)
        return out

    n_max = int(math.ceil((TOTAL_S + 1.0) / h)) + 1
    cols = {c: np.full(n_max, "SYSID", dtype=object) if c == "mode" else np.empty(n_max) for c in COLUMNS}
    true_xy = np.empty((n_max, 2))
    thrust = np.zeros((n_max, 2))
    sat = np.zeros(n_max, bool)

    def keep(i, t, s, tr, got, out, tp, ts, esc):
        mix = out.mix
        rec = tick_record(
            t, got, out, tp + ts, arm * (tp - ts), mix.rpm_port, mix.rpm_stbd, mix.thrust_port_n, mix.thrust_stbd_n
        )
        rec.mode = "SYSID"
        rec.current_n, rec.current_e = float(tr.current_n_ms), float(tr.current_e_ms)  # as a current estimate
        rec.esc_rpm_port, rec.esc_rpm_stbd = float(esc[0]), float(esc[1])
        for c in COLUMNS:
            cols[c][i] = getattr(rec, c)
        true_xy[i] = s[3], s[4]
        thrust[i] = mix.thrust_port_n, mix.thrust_stbd_n
        sat[i] = bool(mix.saturated)

    long_enough = replace(scenario, max_time_s=TOTAL_S + 1.0)
    i = [0]

    def counted(i_, *rest):
        i[0] = i_ + 1
        keep(i_, *rest)

    try:
        _fly(pilot, hull, bank, long_enough, s, env.current_ne, sensor, arm, counted, None, step=step)
    except _Ended:
        pass
    i = i[0]
    log = {c: v[:i] for c, v in cols.items()}
    dist = np.hypot(*(true_xy[:i] - true_xy[0]).T)
    health = ThrusterHealth.from_series(thrust[:i], p["THR_MAX_N"], h, sat[:i])
    run.finish()
    return SysidFlight(
        log,
        float(dist.max()),
        float(np.hypot(log["u"], log["v"]).max()),
        health,
        done[0] and not stopped[0],
        stopped[0],
    )


class _Ended(Exception):
    """The manoeuvre ended early (beyond SID_RADIUS): the flight stops at that tick."""
