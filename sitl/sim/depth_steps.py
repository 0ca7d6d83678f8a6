"""The depth loop flown alone against the heave plant: what a depth step does. Pure.

The autopilot's depth loop (core.control.depth.DepthLoop) against the simulators' heave
(sitl.plant.heave) and vertical thruster (its curve and lag), the depth measured as a pressure
sensor gives it: ``rate_hz`` samples with Gaussian noise, ``latency_s`` old on arrival. Used by
the depth tests and ``bench/bench_depth.py``; :class:`DepthChannel` (one vehicle) and
:class:`DepthLanes` (a batch) are uuv-sim's vertical plane.
"""

from __future__ import annotations

import math
import random
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from autopilot.config import Params
from autopilot.core.control.depth import DepthLoop, DepthSample
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.mission.items import carry_depths
from autopilot.core.model.heave import Heave
from autopilot.core.vehicle.depth_keeping import SURFACE_M, DepthKeeping, at_surface, depth_to_hold
from autopilot.core.vehicle.thruster_health import HealthFigures, ThrusterHealth
from sitl.plant.heave import heave_step, thrust_and_heave
from sitl.plant.thrusters import VERTICAL, VerticalThruster
from sitl.sim.counter_rng import LaneNoise

H = 0.02
BAR30 = {"rate_hz": 10.0, "noise_m": 0.002, "latency_s": 0.05}  # a Bar30 at OSR 4096 polled at 10 Hz
DEPTH_NOISE_STREAM = 16  # the depth sensor's noise stream of a LaneNoise (the nav sensor's are below)


@dataclass
class DepthRun:
    t: np.ndarray  # s
    z: np.ndarray  # true depth (m)
    tau: np.ndarray  # the vertical force commanded (N, down, within the thruster's limit)
    v2: np.ndarray  # the reference's rate (m/s)
    z3: np.ndarray  # the observer's total disturbance (m/s^2)
    v1: np.ndarray | None = None  # the loop's reference (m)

    def health(self) -> HealthFigures:
        """The vertical thruster's health (its figures in the "port" place)."""
        return ThrusterHealth.from_series(np.c_[self.tau, np.zeros_like(self.tau)], VERTICAL.max_thrust_n, H)


class SampledDepth:
    """A pressure sensor's depth as the loop has it: one sample every 1/``rate_hz`` with Gaussian
    noise, dated when it was measured and arriving ``latency_s`` later."""

    def __init__(self, rate_hz: float, noise_m: float, latency_s: float, seed: int, z0: float = 0.0):
        self.every = max(1, round(1.0 / (rate_hz * H)))
        self.noise_m, self.latency_s, self.rng = noise_m, latency_s, random.Random(seed)
        self.sample = DepthSample(z0, 0.0)
        self._pending: list[tuple[float, DepthSample]] = []
        self._k = 0

    def read(self, t: float, z: float) -> DepthSample:
        """The latest sample the loop has at control step ``t`` (s), the true depth being ``z`` (m)."""
        if self._k % self.every == 0:
            self._pending.append((t + self.latency_s, DepthSample(z + self.rng.gauss(0.0, self.noise_m), t)))
        self._k += 1
        while self._pending and self._pending[0][0] <= t + 1e-9:
            self.sample = self._pending.pop(0)[1]
        return self.sample


def fly_depth(
    params: Params,
    target: Callable[[float], float],
    t_end: float,
    heave: Heave | None = None,
    rate_hz: float = 10.0,
    noise_m: float = 0.002,
    latency_s: float = 0.0,
    disturbance: Callable[[float], float] = lambda t: 0.0,
    z0: float = 0.0,
    seed: int = 1,
    water_depth_m: float = 30.0,
) -> DepthRun:
    """``target(t)``: the depth asked (m); ``disturbance(t)``: an extra vertical force (N, down)."""
    hv = heave or Heave()
    loop, thruster, sensor = DepthLoop(params), VerticalThruster(), SampledDepth(rate_hz, noise_m, latency_s, seed, z0)
    z, w = z0, 0.0
    n = int(round(t_end / H))
    out = np.zeros((6, n))
    for k in range(n):
        t = k * H
        step = loop.step(target(t), sensor.read(t, z), t, H)
        force = thruster.step(step.rpm, H)
        w, z = heave_step(hv, w, z, force + disturbance(t), H, water_depth_m)
        out[:, k] = (t, z, step.applied.tau_z_n, step.info.v2, step.info.z3, step.info.v1)
    return DepthRun(*out)


class DepthChannel:
    """The vertical plane of a uuv-sim run (one vehicle): each waypoint's depth (0 keeps the one
    before) held by the autopilot's depth keeping (core.vehicle.depth_keeping: the surface, the
    loop) against the heave plant, the depth measured as a Bar30 gives it. Decoupled from the
    horizontal plane: stepped after the pilot, given the leg it flies."""

    def __init__(
        self,
        params: Params,
        depths: np.ndarray,
        heave: Heave,
        start_m: float = 0.0,
        water_m: float = 30.0,
        seed: int = 1,
        noise_m: float = BAR30["noise_m"],
    ):
        # per waypoint, a 0 keeping the one before (as a mission's altitude 0); NaN before any asks one
        self.depths = carry_depths(np.where(np.asarray(depths, float) > 0.0, depths, np.nan))
        self.keep, self.heave, self.water_m = DepthKeeping(params, H), heave, water_m
        sensor = {**BAR30, "noise_m": noise_m}
        self.thruster, self.sensor = VerticalThruster(), SampledDepth(**sensor, seed=seed, z0=start_m)
        self.z, self.w = start_m, 0.0
        self.cmd = None

    def step(self, t: float, leg: int) -> None:
        """One control step at ``t`` with the guidance on leg ``leg`` (1-based: towards waypoint leg - 1)."""
        sample, keep = self.sensor.read(t, self.z), self.keep
        keep.observe(sample, t)
        d = float(self.depths[min(max(int(leg), 1), len(self.depths)) - 1])
        self.cmd = keep.step(d if math.isfinite(d) else keep.held, sample, t)
        keep.count(self.cmd)
        force = self.thruster.step(self.cmd.rpm, H)
        self.w, self.z = heave_step(self.heave, self.w, self.z, force, H, self.water_m)


class SampledDepthLanes:
    """:class:`SampledDepth` for N lanes: one schedule (rate and latency) for all, the noise of
    sample k on lane j from ``noise`` (sitl.sim.counter_rng.LaneNoise: the same whatever the
    lanes beside it, as a campaign needs)."""

    def __init__(self, rate_hz: float, noise_m: float, latency_s: float, noise: LaneNoise, z0: float = 0.0):
        self.every = max(1, round(1.0 / (rate_hz * H)))
        self.noise_m, self.latency_s, self.noise = noise_m, latency_s, noise
        self.sample = DepthSample(np.full(len(noise.runs), z0), 0.0)
        self._pending: deque[tuple[float, DepthSample]] = deque()
        self._k = 0

    def read(self, t: float, z: np.ndarray) -> DepthSample:
        """The latest sample the lanes have at control step ``t`` (s), the true depths being ``z`` (m)."""
        if self._k % self.every == 0:
            e = self.noise.normal(DEPTH_NOISE_STREAM, self._k // self.every)
            self._pending.append((t + self.latency_s, DepthSample(z + self.noise_m * e, t)))
        self._k += 1
        while self._pending and self._pending[0][0] <= t + 1e-9:
            self.sample = self._pending.popleft()[1]
        return self.sample


class DepthLanes:
    """:class:`DepthChannel` for N lanes of a batch: lane j's heave the coefficients' j-th
    (``heave`` with (N,) arrays), its own sensor noise, the vehicle's rule for the surface
    (core.vehicle.depth_keeping: the depth held where the run began, the thruster off at the
    surface when asked for it) and its depth loop on lanes. Finished lanes (``alive`` False)
    go on holding their depth; their thruster health stops counting."""

    def __init__(
        self,
        params: Params,
        depths: np.ndarray,
        heave: Heave,
        noise: LaneNoise,
        start_m: float = 0.0,
        water_m: float = 30.0,
        lanes: LaneBackend = REFERENCE,
        noise_m: float = BAR30["noise_m"],
    ):
        n = len(noise.runs)
        self.depths = carry_depths(np.where(np.asarray(depths, float) > 0.0, depths, np.nan))
        self.loop, self.heave, self.water_m = DepthLoop(params, lanes), heave, water_m
        self.thruster = VerticalThruster(n=n)
        self.sensor = SampledDepthLanes(**{**BAR30, "noise_m": noise_m}, noise=noise, z0=start_m)
        self.z, self.w = np.full(n, float(start_m)), np.zeros(n)
        self.held: np.ndarray | None = None
        self.health = ThrusterHealth(params["THR_V_MAX_N"], H, n, lanes=lanes, thrusters=1)
        self.thrust_n, self.ref_m = np.zeros(n), np.full(n, np.nan)
        # every waypoint asks a depth below the surface band (the usual mission): the target is
        # the leg's depth, and no lane is at the surface asked for it (at_surface is False)
        self.below = bool(np.all(self.depths > SURFACE_M))
        self._legs: tuple | None = None  # (the leg array last given, a copy of it, its depths)

    def _leg_depths(self, leg) -> np.ndarray:
        """Each lane's waypoint depth on leg ``leg`` (1..len: its waypoint's). The legs change only
        at a waypoint, so the last step's depths serve while ``leg`` is the same array with the
        same values (the check ~6 us at 10 000 lanes, the gather it spares ~14)."""
        held = self._legs
        if held is not None and held[0] is leg and np.array_equal(held[1], leg):
            return held[2]
        leg = np.asarray(leg)
        d = np.take(self.depths, leg - 1, mode="clip")
        self._legs = (leg, leg.copy(), d)
        return d

    def step(self, t: float, leg: np.ndarray, alive: np.ndarray) -> None:
        """One control step at ``t``, lane j's guidance on leg ``leg[j]`` (1-based, as DepthChannel.step)."""
        sample = self.sensor.read(t, self.z)
        if self.held is None:
            self.held = depth_to_hold(sample.depth_m)
        d = self._leg_depths(leg)
        if self.below:
            target, run = d, True
        else:
            target = np.maximum(np.where(np.isfinite(d), d, self.held), 0.0)
            run = ~at_surface(target, sample.depth_m)
        out = self.loop.step_lanes(target, sample, t, H, run)
        _, self.w, self.z = thrust_and_heave(self.thruster, self.heave, out.rpm, self.w, self.z, H, self.water_m)
        self.thrust_n = out.applied.tau_z_n
        self.ref_m = out.info.v1 if run is True else np.where(run, out.info.v1, target)
        self.health.update(self.thrust_n, 0.0, None, alive)  # (the lone vertical thruster: no second)


def step_figures(run: DepthRun, first_m: float, second_m: float, t_switch: float) -> dict:
    """Overshoot (% of each step), the steady error over the last 30 s before each change (m)."""
    t, z = run.t, run.z
    a, b = z[t < t_switch], z[t >= t_switch]
    up = second_m < first_m
    over1 = (a.max() - first_m) / first_m
    over2 = ((second_m - b.min()) if up else (b.max() - second_m)) / abs(first_m - second_m)
    steady = np.r_[np.abs(z[(t > t_switch - 30.0) & (t < t_switch)] - first_m), np.abs(z[t > t[-1] - 30.0] - second_m)]
    f = run.health()
    return {
        "overshoot_1_pct": round(100.0 * max(float(over1), 0.0), 2),
        "overshoot_2_pct": round(100.0 * max(float(over2), 0.0), 2),
        "steady_max_m": round(float(steady.max()), 4),
        "reversals_per_min": round(f.reversals_per_min[0], 2),
        "saturation_pct": round(100.0 * f.saturation_fraction, 2),
        "step_rms_n": round(f.step_rms_n[0], 3),
    }


def paper_like_push(amplitude_n: float = 1.0, w_rads: float = 0.2) -> Callable[[float], float]:
    """A slow vertical force (N): the paper's disturbances are horizontal, so this stands for what a
    vertical one would be (an internal wave, a tether's tug)."""
    return lambda t: amplitude_n * math.sin(w_rads * t)
