"""In-process closed loop behind ``uuv-sim``: the Pilot against the MkII model, no I/O.

Per tick of h = 0.02 s at time t: the nav state is read off the model (over-ground body
velocity, as a DVL-aided INS gives it) -- exactly, as the paper assumes, or through
:class:`sitl.plant.sensors.NavSensor` with the scenario's nav conditions (rate, latency, noise, ...);
the pilot steps at t with the sample it has; the thrusters lag towards its RPM
and give the step's thrust; the hull integrates one RK4 step with the current at t and the
external yaw moment at t + h/2. The run ends when the mission completes or at max_time_s.

:func:`simulate` runs one vehicle on floats and records every tick; :func:`simulate_batch`
runs N vehicles (each with its own current and hull) as numpy lanes and records what the
metrics need at 10 Hz.
"""

from __future__ import annotations

import functools
import gc
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from autopilot.config import Params
from autopilot.core.geometry.angles import heading_cs, ne_to_body
from autopilot.core.lanes.backend import LaneBackend
from autopilot.core.lanes.elementwise import all_true
from autopilot.core.model.hull import Hull
from autopilot.core.pilot import CONTROL_STEP_S, Pilot
from autopilot.core.vehicle.record import COLUMNS, tick_record
from autopilot.core.vehicle.thruster_health import ThrusterHealth
from autopilot.types import NavState
from sitl.plant.model import over_ground, rk4_step
from sitl.plant.sensors import NavConditions, NavSensor
from sitl.plant.thrusters import ThrusterBank, ThrusterSpec
from sitl.scenarios.scenario import Scenario
from sitl.sim import compiled_pilot, compiled_vehicle
from sitl.sim.metrics import RunMetrics, batch_metrics, rounded, run_metrics

LOG_COLUMNS = COLUMNS  # the vehicle's control log's (core.vehicle.record): x..r are the truth here, tau_u/tau_r
# what the thruster model delivered; the vehicle-only columns (loop timing, reversals) stay empty


@dataclass
class RunResult:
    scenario: Scenario
    controller: str
    guidance: str
    metrics: RunMetrics
    wall_s: float
    log: dict[str, np.ndarray] | None = None  # LOG_COLUMNS at loop rate
    params: Params | None = None
    nav: NavConditions = field(default_factory=NavConditions)
    depth: dict | None = None  # a scenario with depths: depth_figures

    def summary(self) -> dict:
        return {
            "scenario": self.scenario.name,
            "controller": self.controller,
            "guidance": self.guidance,
            "nav": self.nav.name,
            **self.metrics.as_dict(),
            **({"depth": self.depth} if self.depth is not None else {}),
            "wall_s": round(self.wall_s, 4),
        }


def _nav(t: float, s: tuple, cur_n, cur_e, cs=None) -> NavState:
    u, v = over_ground(s, cur_n, cur_e, cs)
    return NavState(t, s[3], s[4], s[5], u, v, s[2], cur_n, cur_e)


def _initial_state(scenario: Scenario, cur_n, cur_e) -> tuple:
    """Start state given over ground (the paper's 'at rest'); the model wants it through the water."""
    x, y, psi, u, v, r = scenario.start
    u_c, v_c = ne_to_body(cur_n, cur_e, psi)
    return (u - u_c, v - v_c, r, x, y, psi)


_sparing_lock = threading.Lock()
_sparing_runs = 0  # the runs sparing the collector now (the first freezes, the last unfreezes)


def spare_the_collector(run: Callable) -> Callable:
    """``run`` with the objects alive before it left out of the garbage collector's passes: the
    outermost run (of any thread) calls gc.freeze() and, when the last one ends, gc.unfreeze()
    (which also unfreezes what a caller had frozen before; gc.get_freeze_count() would tell, but
    it walks them: 4-7 ms). A full collection walks every tracked object: with the project and
    numba loaded ~80 ms, triggered at random by a run's allocations (one 20 s batch of 10 000
    lanes in two paid one, ~85 us a step; one vehicle's mission ~4 us a step). A run's own
    objects, the ones a collection may free, are still collected."""

    @functools.wraps(run)
    def spared(*args, **kwargs):
        global _sparing_runs
        with _sparing_lock:
            _sparing_runs += 1
            if _sparing_runs == 1:
                gc.freeze()
        try:
            return run(*args, **kwargs)
        finally:
            with _sparing_lock:
                _sparing_runs -= 1
                if _sparing_runs == 0:
                    gc.unfreeze()

    return spared


@spare_the_collector
def _fly(
    pilot: Pilot,
    hull: Hull,
    bank: ThrusterBank,
    scenario: Scenario,
    s: tuple,
    current: Callable,
    sensor,
    arm: float,
    record: Callable,
    progress: Callable[[float, float], None] | None,
    yaw_moment: Callable | None = None,
    step: Callable | None = None,
) -> int:
    """The closed loop, for one vehicle (floats) or N lanes (arrays): per step of h the nav
    sample (truth, or the sensor's), the pilot's step (``step(got, t)``, default Pilot.step), the
    thrusters, ``record(i, t, s, truth, got, out, thrust_port, thrust_stbd, esc_rpm)`` (esc_rpm:
    the motors' RPM at t, as ESCs report it), then RK4 with the scenario's yaw disturbance;
    ``current(t, x, y)`` is (north, east) m/s where the vehicle is. Ends when every lane's route
    is complete or at the scenario's time limit; returns the number of steps recorded."""
    env, h = scenario.environment, CONTROL_STEP_S
    yaw_moment = yaw_moment or env.yaw_moment
    step = step or pilot.step
    n_max = int(math.ceil(scenario.max_time_s / h)) + 1
    i = 0
    while i < n_max:
        t = i * h
        cur_n, cur_e = current(t, s[3], s[4])
        cs = heading_cs(s[5], pilot.lanes)  # the nav read and the first RK4 stage rotate at the same heading
        truth = _nav(t, s, cur_n, cur_e, cs)
        got = truth if sensor is None else sensor.sample(truth)
        out = step(got, t)
        if all_true(out.guidance.complete):
            break
        esc = (bank.rpm_port, bank.rpm_stbd)
        tp, ts = bank.step(out.command.rpm_port, out.command.rpm_stbd, h)
        if hasattr(sensor, "thrust"):  # an onboard estimator is told what the thrusters give (its water model)
            sensor.thrust(t, tp + ts, arm * (tp - ts))
        record(i, t, s, truth, got, out, tp, ts, esc)
        s = rk4_step(hull, s, tp + ts, arm * (tp - ts) + yaw_moment(t + 0.5 * h), cur_n, cur_e, h, cs)
        i += 1
        if progress is not None and i % 2500 == 0:
            progress(t, scenario.max_time_s)
    return i


@spare_the_collector
def simulate(
    scenario: Scenario,
    controller: str = "ds-adrc",
    guidance: str | None = None,
    params: Params | None = None,
    hull: Hull | None = None,
    thrusters: ThrusterSpec | None = None,
    record: bool = True,
    progress: Callable[[float, float], None] | None = None,
    nav: NavConditions | None = None,
    sensor=None,
) -> RunResult:
    """One vehicle through ``scenario`` with ``controller`` (ds-adrc, dsc, pid); navigation as
    ``nav`` (default: the scenario's nav conditions), or from ``sensor`` (an object whose
    ``sample(truth)`` gives the nav state: sitl.devices.estimated_nav.EstimatedNav)."""
    p = scenario.params_for(controller, params)
    if guidance:
        p = p.replace(LOS_LAW=guidance)
    hull = hull or scenario.make_hull()
    bank = ThrusterBank(thrusters or scenario.thrusters)
    pilot = Pilot(p, lanes=compiled_vehicle.vehicle_backend())  # the controllers' usual tick compiled
    env, h = scenario.environment, CONTROL_STEP_S
    arm = p["MIX_ARM"]
    n_max = int(math.ceil(scenario.max_time_s / h)) + 1
    cols = {c: np.full(n_max, "AUTO") if c == "mode" else np.empty(n_max) for c in LOG_COLUMNS} if record else None
    rows: list[tuple] = []  # what the metrics need, a tuple a step (a list append: ~10x cheaper than 8 array writes)
    nav = scenario.nav if nav is None else nav
    if sensor is None:
        sensor = None if nav.is_ideal else NavSensor(nav, h)

    cur_n, cur_e = env.current_ne(0.0, *scenario.start[:2])
    s = _initial_state(scenario, cur_n, cur_e)
    pilot.start_mission(_nav(0.0, s, cur_n, cur_e), scenario.path[:, 0], scenario.path[:, 1])
    depth = None
    if scenario.depths is not None:  # the vertical plane: the depth loop against the heave
        from sitl.sim.depth_steps import DepthChannel

        depth = DepthChannel(
            p,
            scenario.depths,
            replace(scenario.heave, m=float(hull.m)),
            scenario.start_depth_m,
            env.water_depth_m,
        )
    depth_log = np.full((n_max, 3), np.nan)  # depth, its reference (the loop's v1), vertical thrust

    def step(got, t):
        out = pilot.step(got, t)
        if depth is not None:
            depth.step(t, pilot.guidance.k)
        return out

    def keep(i, t, s, truth, got, out, tp, ts, esc):
        g, mix = out.guidance, out.mix
        rows.append(
            (
                g.xtrack_m,
                g.wp_index,
                g.xtrack_leg_m,
                g.on_arc,
                out.tau_u_cmd,
                out.tau_r_cmd,
                mix.thrust_port_n,
                mix.thrust_stbd_n,
                mix.saturated,
            )
        )
        if depth is not None:
            c = depth.cmd
            ref = c.loop.info.v1 if c.loop is not None and c.loop.active else c.target_m
            depth_log[i] = depth.z, ref, c.thrust_n
        if cols is not None:
            rec = tick_record(
                t,
                truth,
                out,
                tp + ts,
                arm * (tp - ts),
                mix.rpm_port,
                mix.rpm_stbd,
                mix.thrust_port_n,
                mix.thrust_stbd_n,
            )
            rec.nav_meas_age_ms, rec.vel_ok = (t - got.t_s) * 1e3, int(bool(got.vel_ok))
            rec.att_meas_age_ms = (t - got.att_time_s) * 1e3
            rec.esc_rpm_port, rec.esc_rpm_stbd = float(esc[0]), float(esc[1])
            if depth is not None:
                rec.depth, rec.depth_d, rec.thrust_vert = depth.z, depth.cmd.target_m, depth.cmd.thrust_n
                rec.rpm_vert, rec.reversals_vert = depth.cmd.rpm, int(depth.keep.health.reversals[0])
            for c in LOG_COLUMNS:
                cols[c][i] = getattr(rec, c)

    wall0 = time.perf_counter()
    i = _fly(pilot, hull, bank, scenario, s, env.current_ne, sensor, arm, keep, progress, step=step)
    cols_of = list(zip(*rows)) if rows else [()] * 9
    eps_log, leg_log, tau_u_log, tau_r_log = (np.array(cols_of[j], float) for j in (0, 2, 4, 5))
    k_log, arc_log, sat_log = np.array(cols_of[1], np.int16), np.array(cols_of[3], bool), np.array(cols_of[8], bool)
    thrust_log = np.empty((i, 2))
    thrust_log[:, 0], thrust_log[:, 1] = cols_of[6], cols_of[7]
    wall = time.perf_counter() - wall0  # (the rows gathered counted: they were written in the loop)
    complete = bool(pilot.complete)
    metrics = run_metrics(
        h,
        eps_log[:i],
        k_log[:i],
        tau_u_log[:i],
        tau_r_log[:i],
        thrust_log[:i],
        sat_log[:i],
        complete,
        len(scenario.path),
        ThrusterHealth.from_series(thrust_log[:i], p["THR_MAX_N"], h, sat_log[:i]),
        arc_log[:i],
        leg_log[:i],
    )
    log = {c: v[:i] for c, v in cols.items()} if cols is not None else None
    res = RunResult(scenario, controller, p.choice("LOS_LAW"), metrics, wall, log, p, nav)
    if depth is not None:
        res.depth = depth_figures(depth_log[:i], depth.keep.health.figures())
    return res


def depth_figures(log: np.ndarray, health) -> dict:
    """A run's depth: RMS from the loop's reference (m), the deepest, the vertical thruster's health."""
    z, ref = log[:, 0], log[:, 1]
    ok = np.isfinite(ref)
    return {
        "depth_rms_m": round(float(np.sqrt(np.mean((z[ok] - ref[ok]) ** 2))), 5) if ok.any() else None,
        "depth_max_m": round(float(np.max(z)), 4) if len(z) else None,
        "vertical_reversals_per_min": round(health.reversals_per_min[0], 3),
        "vertical_step_rms_n": round(health.step_rms_n[0], 4),
        "vertical_saturation": round(health.saturation_fraction, 6),
    }


@dataclass
class BatchResult:
    scenario: Scenario
    controller: str
    guidance: str
    metrics: list[RunMetrics]
    wall_s: float
    sim_s: float  # simulated seconds (the longest lane)
    current_speed: np.ndarray = field(default_factory=lambda: np.zeros(0))
    current_dir_deg: np.ndarray = field(default_factory=lambda: np.zeros(0))
    depth: list[dict] | None = None  # a scenario with depths: depth_figures per lane


def monte_carlo_inputs(n: int, seed: int = 1, max_current_ms: float = 0.5, coef_error: float = 0.3):
    """Random current (speed U(0, max), direction U(0, 360) deg) and hull factors U(1 -/+ err)."""
    from autopilot.core.model.hull import COEFFICIENTS

    rng = np.random.default_rng(seed)
    speed = rng.uniform(0.0, max_current_ms, n)
    direction = rng.uniform(0.0, 2.0 * math.pi, n)
    factors = {name: rng.uniform(1.0 - coef_error, 1.0 + coef_error, n) for name in COEFFICIENTS}
    return speed, direction, factors


@spare_the_collector
def simulate_batch(
    scenario: Scenario,
    controller: str,
    current_speed: np.ndarray,
    current_dir: np.ndarray,
    hull_factors: dict[str, np.ndarray] | None = None,
    guidance: str | None = None,
    params: Params | None = None,
    thrusters: ThrusterSpec | None = None,
    hull: Hull | None = None,
    progress: Callable[[float, float], None] | None = None,
    nav: NavConditions | None = None,
    nav_lanes: dict[str, np.ndarray] | None = None,
    seed: int = 1,
    nav_noise=None,
    yaw_moment: Callable | None = None,
    start_psi: np.ndarray | None = None,
    lanes: LaneBackend | None = None,
    heave_factors: dict[str, np.ndarray] | None = None,
) -> BatchResult:
    """N vehicles at once, lane j in a constant current (speed_j, dir_j) plus the scenario's
    yaw disturbance, with hull coefficients scaled by ``hull_factors[name][j]``; navigation as
    ``nav`` (default: the scenario's), its rates, latencies and sigmas per lane from ``nav_lanes``
    (:func:`sitl.plant.sensors.draw_conditions`), its noise per lane from ``nav_noise``
    (sitl.sim.counter_rng.LaneNoise: a campaign's, the same whatever the lanes beside); ``yaw_moment(t)``
    (N m, per lane) replaces the scenario's disturbance and ``start_psi`` (rad, per lane) its start
    heading. ``lanes``: how the pilot runs its lane code (default: numba's kernels when numba is
    here, sitl.sim.compiled_pilot; the numpy reference otherwise), the same numbers either way.
    A scenario with depths flies the vertical plane too (sitl.sim.depth_steps.DepthLanes), lane
    j's heave coefficients scaled by ``heave_factors[name][j]``, its depth noise ``nav_noise``'s
    (or one keyed by the lane's index)."""
    n = len(current_speed)
    p = scenario.params_for(controller, params)
    if guidance:
        p = p.replace(LOS_LAW=guidance)
    hull = hull or scenario.make_hull()
    if hull_factors:
        hull = hull.scaled(hull_factors)
    bank = ThrusterBank(thrusters or scenario.thrusters, n)
    lanes = compiled_pilot.lane_backend() if lanes is None else lanes
    pilot = Pilot(p, lanes=lanes)
    h = CONTROL_STEP_S
    arm = p["MIX_ARM"]
    cur_n = np.asarray(current_speed, float) * np.cos(current_dir)
    cur_e = np.asarray(current_speed, float) * np.sin(current_dir)
    x, y, psi, u, v, r = scenario.start
    if start_psi is not None:
        psi = np.asarray(start_psi, float)
    u_c, v_c = ne_to_body(cur_n, cur_e, psi)
    ones = np.ones(n)
    s = (u - u_c, v - v_c, r * ones, x * ones, y * ones, psi * ones)
    pilot.start_mission(_nav(0.0, s, cur_n, cur_e), scenario.path[:, 0], scenario.path[:, 1])
    nav = scenario.nav if nav is None else nav
    sensor = None if nav.is_ideal and not nav_lanes else NavSensor(nav, h, n, nav_lanes, seed, nav_noise)
    health = ThrusterHealth(p["THR_MAX_N"], h, n, lanes=lanes)
    n_max = int(math.ceil(scenario.max_time_s / h)) + 1
    every = 5  # record at 10 Hz
    rows = n_max // every + 1
    depth, step = None, None
    if scenario.depths is not None:  # the vertical plane: the depth loop against each lane's heave
        from sitl.sim.counter_rng import LaneNoise
        from sitl.sim.depth_steps import DepthLanes

        hv = replace(scenario.heave, m=hull.m)
        depth = DepthLanes(
            p,
            scenario.depths,
            hv.scaled(heave_factors) if heave_factors else hv,
            nav_noise if nav_noise is not None else LaneNoise(seed, np.arange(n)),
            scenario.start_depth_m,
            scenario.environment.water_depth_m,
            lanes,
        )
        depth_z = np.zeros((rows, n), np.float32)
        depth_ref = np.full((rows, n), np.nan, np.float32)

        def step(got, t):
            out = pilot.step(got, t)
            depth.step(t, pilot.guidance.k, ~out.guidance.complete)
            return out

    eps = np.zeros((rows, n), np.float32)
    eps_leg = np.zeros((rows, n), np.float32)
    on_arc = np.zeros((rows, n), bool)
    kk = np.zeros((rows, n), np.int16)
    tu = np.zeros((rows, n), np.float32)
    tr = np.zeros((rows, n), np.float32)
    thrust = np.zeros((rows, n, 2), np.float32)
    sat = np.zeros((rows, n), bool)
    alive = np.zeros((rows, n), bool)

    def keep(i, t, s, truth, got, out, tp, ts, esc):
        g, mix = out.guidance, out.mix
        health.update(mix.thrust_port_n, mix.thrust_stbd_n, mix.saturated, ~g.complete)
        if i % every == 0:
            j = i // every
            eps[j], kk[j], tu[j], tr[j] = g.xtrack_m, g.wp_index, out.tau_u_cmd, out.tau_r_cmd
            eps_leg[j], on_arc[j] = g.xtrack_leg_m, g.on_arc
            thrust[j, :, 0], thrust[j, :, 1] = mix.thrust_port_n, mix.thrust_stbd_n
            sat[j], alive[j] = mix.saturated, ~g.complete
            if depth is not None:
                depth_z[j], depth_ref[j] = depth.z, depth.ref_m

    wall0 = time.perf_counter()
    current = lambda t, x, y: (cur_n, cur_e)  # noqa: E731
    i = _fly(pilot, hull, bank, scenario, s, current, sensor, arm, keep, progress, yaw_moment, step)
    wall = time.perf_counter() - wall0
    complete = np.broadcast_to(np.asarray(pilot.complete), (n,))
    ran = alive.any(axis=0)
    length = np.where(ran, len(alive) - np.argmax(alive[::-1], axis=0), 0)  # rows up to the last alive one
    metrics = batch_metrics(
        h * every,
        eps,
        kk,
        tu,
        tr,
        thrust,
        sat,
        length,
        complete,
        len(scenario.path),
        health,
        on_arc=on_arc,
        eps_leg=eps_leg,
    )
    return BatchResult(
        scenario,
        controller,
        p.choice("LOS_LAW"),
        metrics,
        wall,
        i * h,
        np.asarray(current_speed),
        np.degrees(np.asarray(current_dir)),
        None if depth is None else depth_lane_figures(depth_z, depth_ref, length, depth.health),
    )


FIGURE_BLOCK = 1 << 19  # depth_lane_figures' buffers: lanes x rows (~4 MB each)
_add = np.add.reduce  # (np.mean is this sum over the size, with ~4 us of Python around it)


def depth_lane_figures(z: np.ndarray, ref: np.ndarray, length: np.ndarray, health: ThrusterHealth) -> list[dict]:
    """:func:`depth_figures` per lane of a batch: rows (10 Hz) up to each lane's ``length``; the
    same numbers. A block of lanes at a time, transposed into two buffers kept for the whole call
    (a batch's rows x lanes in fresh memory cost more to touch than to compute); the mean of a
    lane's squares is its row summed as np.mean sums a lane's own array (np.add.reduce over the
    rows' contiguous axis sums each row as it sums that row alone): at once for the lanes of one
    length whose reference is known throughout (the common case), a lane at a time for the others."""
    rows, lanes = z.shape
    n_of = np.asarray(length, np.int64)
    rms, has = np.zeros(lanes), np.zeros(lanes, bool)  # (has: a row of known reference, else None)
    deepest = np.empty(lanes)
    block = max(1, FIGURE_BLOCK // max(rows, 1))
    zb, sb = np.empty((block, rows)), np.empty((block, rows))
    after = np.arange(rows)[None, :]
    for s0 in range(0, lanes, block):
        s1 = min(s0 + block, lanes)
        zt, sq, n_b = zb[: s1 - s0], sb[: s1 - s0], n_of[s0:s1]
        np.copyto(zt, z[:, s0:s1].T)
        np.copyto(sq, ref[:, s0:s1].T)
        known = np.isfinite(sq)
        every = known.all(axis=1)  # lanes whose reference is known at every row
        np.subtract(zt, sq, out=sq)
        np.multiply(sq, sq, out=sq)
        zt[after >= n_b[:, None]] = -np.inf  # (rows past a lane's length)
        zt.max(axis=1, initial=-np.inf, out=deepest[s0:s1])
        for n in np.unique(n_b[every]).tolist():
            if n:
                idx = np.flatnonzero(every & (n_b == n))
                rms[s0 + idx], has[s0 + idx] = np.sqrt(_add(sq[idx, :n], axis=1) / n), True
        for j in np.flatnonzero(~every).tolist():
            own = sq[j, : n_b[j]][known[j, : n_b[j]]]  # (the rows whose reference is known)
            if own.size:
                rms[s0 + j], has[s0 + j] = np.sqrt(_add(own) / own.size), True
    per_min, sat, step_rms = health.lane_arrays()
    rms_m = [r if h else None for r, h in zip(rounded(rms, 5), has.tolist())]
    max_m = [d if n else None for d, n in zip(rounded(deepest, 4), n_of.tolist())]
    return [
        {
            "depth_rms_m": r,
            "depth_max_m": deep,
            "vertical_reversals_per_min": p,
            "vertical_step_rms_n": q,
            "vertical_saturation": s,
        }
        for r, deep, p, q, s in zip(rms_m, max_m, rounded(per_min[0], 3), rounded(step_rms[0], 4), rounded(sat, 6))
    ]
