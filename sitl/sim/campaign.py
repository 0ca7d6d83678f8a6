"""Monte Carlo campaigns: what to draw, how the runs are cut into chunks of lanes, and one chunk run. Pure.

A campaign (YAML, :func:`load_campaign`) names scenarios, controllers, the distributions to draw,
an optional grid over parameters, N and a seed. Every run i of a campaign has the draws

    current speed and direction, disturbance amplitude and period, start heading,
    a factor on each hydrodynamic coefficient, nav conditions (rates, latencies, sigmas)

computed from (seed, variable, i) alone (sitl.sim.counter_rng), so results do not depend on the chunk
size, the number of workers or the order chunks run in, and every scenario, controller and grid
point sees the same draws (a gain sweep compares like with like). The nav noise of run i is keyed
by i too (LaneNoise). A :class:`Chunk` is (scenario, controller, grid point, runs [start, stop));
:func:`run_chunk` simulates it as numpy lanes (sitl.sim.closed_loop.simulate_batch) and returns its
per-run table: the draws and every metric. Where chunks run (this process, worker processes, a
Dask cluster) is sitl.sim.campaign_runner's business.
"""

from __future__ import annotations

import itertools
import math
import re
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from autopilot.config import (
    CONTROLLERS,
    GUIDANCE_LAWS,
    LANE_PARAMS,
    SPECS,
    ConfigError,
    Params,
    load_yaml,
    params_from_mapping,
)
from autopilot.core.model.heave import HEAVE_COEFFICIENTS
from autopilot.core.model.hull import COEFFICIENTS
from autopilot.schema import Section, convert, number
from autopilot.vehicle_file import load_vehicle_file
from sitl.plant.sensors import DRAWN, PRESETS, NavConditions, conditions_from_uniforms, nav_conditions
from sitl.scenarios.scenario import load_scenario
from sitl.sim import counter_rng

# stream ids of the draws (fixed: a campaign file's results must not change when a field is added)
_STREAMS = {
    "current_speed_ms": 1,
    "current_dir_deg": 2,
    "disturbance_amp_nm": 3,
    "disturbance_period_s": 4,
    "disturbance_phase_deg": 5,
    "start_psi_deg": 6,
}
_HULL_STREAM = 20  # + coefficient index
_HEAVE_STREAM = 40  # + heave coefficient index
_NAV_STREAM = 50  # + nav field index
NAV_NOISE_SEED_OFFSET = 7919  # the nav noise's seed: the campaign's plus this
NAV_DRAWN = DRAWN  # their streams: _NAV_STREAM + the index here


@dataclass(frozen=True)
class Dist:
    """A distribution: ``const`` (a), ``uniform`` [a, b), ``normal`` (mean a, sd b), ``loguniform`` [a, b)."""

    kind: str
    a: float
    b: float = 0.0

    def draw(self, seed: int, stream: int, runs: np.ndarray) -> np.ndarray:
        if self.kind == "const":
            return np.full(len(runs), self.a)
        if self.kind == "normal":
            return self.a + self.b * counter_rng.normal(seed, stream, runs)
        u = counter_rng.uniform(seed, stream, runs)
        if self.kind == "loguniform":
            return np.exp(math.log(self.a) + u * (math.log(self.b) - math.log(self.a)))
        return self.a + u * (self.b - self.a)

    def describe(self) -> Any:
        return self.a if self.kind == "const" else {self.kind: [self.a, self.b]}


class DistSection(Section):
    """One of ``{uniform: [a, b]}``, ``{normal: [mean, sd]}``, ``{loguniform: [a, b]}``."""

    KEY_NOUN = "distribution"

    uniform: tuple[number(), number()] | None = None
    normal: tuple[number(), number()] | None = None
    loguniform: tuple[number(), number()] | None = None


Drawn = number() | DistSection | None  # a constant, or a distribution


class DrawsSection(Section):
    current_speed_ms: Drawn = None
    current_dir_deg: Drawn = None
    disturbance_amp_nm: Drawn = None
    disturbance_period_s: Drawn = None
    disturbance_phase_deg: Drawn = None
    start_psi_deg: Drawn = None
    hull_error: number(0.0, 0.9) | None = None  # each coefficient times U(1 - e, 1 + e)
    nav: Any = None  # "drawn", {drawn: CONDITIONS} (the upper ones), or fixed conditions (sitl.plant.sensors)


class CampaignFile(Section):
    name: str | None = None
    scenarios: list[str] | str | None = None
    controllers: list[str] | str | None = None
    guidance: Literal[GUIDANCE_LAWS] | None = None
    n: number(1, 10**8, integer=True) | None = None
    seed: number(0, 2**63 - 1, integer=True) | None = None
    chunk: number(1, 10**6, integer=True) | None = None
    draws: DrawsSection | None = None
    grid: dict[str, Any] | None = None  # MAVLink parameter name -> its values, checked by the parameter table
    points_as_lanes: bool | None = None  # the grid's points flown as lanes of the same chunks (LANE_PARAMS only)
    params: dict[str, Any] | None = None  # overrides for every run, checked by the parameter table
    vehicle: str | None = None  # a vehicle file flown in every scenario


def _dist(v: Any, where: str, lo: float | None = None) -> Dist:
    if isinstance(v, float):
        if lo is not None and v < lo:
            raise ConfigError(f"{where}: must be >= {lo:g}, got {v!r}")
        return Dist("const", v)
    given = list(v.given().items())
    if len(given) != 1:
        raise ConfigError(
            f"{where}: expected a number or one of {{uniform: [a, b]}}, {{normal: [mean, sd]}}, "
            f"{{loguniform: [a, b]}}, got {len(given)} of them"
        )
    ((kind, (a, b)),) = given
    if lo is not None and kind != "normal" and min(a, b) < lo:
        raise ConfigError(f"{where}.{kind}: must be >= {lo:g}, got [{a:g}, {b:g}]")
    if kind == "normal":
        if b < 0:
            raise ConfigError(f"{where}.normal: the standard deviation must be >= 0, got {b:g}")
    elif b < a:
        raise ConfigError(f"{where}.{kind}: expected a <= b, got [{a:g}, {b:g}]")
    if kind == "loguniform" and a <= 0:
        raise ConfigError(f"{where}.loguniform: expected a > 0, got {a:g}")
    return Dist(kind, a, b)


@dataclass(frozen=True)
class Campaign:
    name: str = "default"
    scenarios: tuple[str, ...] = ("paper-current", "paper-disturbance")
    controllers: tuple[str, ...] = ("ds-adrc", "dsc", "pid")
    guidance: str | None = None
    n: int = 1000
    seed: int = 1
    chunk: int = 1000  # runs per chunk (lanes simulated together)
    current_speed_ms: Dist = Dist("uniform", 0.0, 0.5)
    current_dir_deg: Dist = Dist("uniform", 0.0, 360.0)
    disturbance_amp_nm: Dist | None = None  # None: the scenario's disturbance
    disturbance_period_s: Dist = Dist("const", 20.0)
    disturbance_phase_deg: Dist = Dist("const", 0.0)
    start_psi_deg: Dist | None = None  # None: the scenario's start heading
    hull_error: float = 0.3  # each coefficient times U(1 - e, 1 + e)
    nav: str | NavConditions = "drawn"  # "drawn": each run's between ideal and nav_hi; or fixed conditions
    nav_hi: NavConditions = PRESETS["dvl"]
    grid: tuple[tuple[str, tuple[float, ...]], ...] = ()  # (MAVLink param name, values)
    params: dict = field(default_factory=dict)  # parameter overrides for every run
    hull_model: str | None = None  # the simulated hull's current term: paper, textbook (None: the scenario's)
    vehicle: str | None = (
        None  # a vehicle file flown in every scenario (sitl.scenarios.vehicle; None: the scenario's hull)
    )
    hull_sd: tuple[tuple[str, float], ...] = ()  # (coefficient, relative sd): normal hull draws instead of hull_error's
    points: tuple[tuple[tuple[str, float], ...], ...] = ()  # explicit grid points (several parameters each; uuv-tune)
    # the grid points fly as lanes of the same chunks, each lane its point's parameters (only
    # autopilot.config.LANE_PARAMS): the batch's fixed cost is paid once, not once a point
    points_as_lanes: bool = False
    source: str = "built-in"

    @property
    def grid_points(self) -> list[dict[str, float]]:
        if self.points:
            return [dict(pt) for pt in self.points]
        if not self.grid:
            return [{}]
        names = [g[0] for g in self.grid]
        return [dict(zip(names, combo)) for combo in itertools.product(*(g[1] for g in self.grid))]

    def describe(self) -> dict:
        return {
            "name": self.name,
            "scenarios": list(self.scenarios),
            "controllers": list(self.controllers),
            "guidance": self.guidance,
            "n": self.n,
            "seed": self.seed,
            "chunk": self.chunk,
            "draws": {k: (getattr(self, k).describe() if getattr(self, k) is not None else None) for k in _STREAMS},
            "hull_error": self.hull_error,
            "nav": self.nav if isinstance(self.nav, str) else self.nav.describe(),
            "grid": {k: list(v) for k, v in self.grid},
            "params": dict(self.params),
            "vehicle": self.vehicle,
            "hull_sd": dict(self.hull_sd),
            "points": self.grid_points if self.points else [],
            "points_as_lanes": self.points_as_lanes,
        }


def load_campaign(source: str | Path | dict, n: int | None = None, seed: int | None = None) -> Campaign:
    """A campaign file (or its mapping); one clear ConfigError naming the field when it is wrong."""
    if isinstance(source, dict):
        tree, src = source, "campaign"
    else:
        tree, src = load_yaml(source), str(source)
    f = convert(tree, CampaignFile, src)
    kw: dict[str, Any] = {"source": src}
    if f.name is not None:
        kw["name"] = f.name
    kw |= _what_flies(f, src)
    kw |= {k: getattr(f, k) for k in ("n", "seed", "chunk") if getattr(f, k) is not None}
    kw |= _draws(f.draws or DrawsSection(), tree.get("draws") or {}, src)
    kw["grid"] = _grid(f.grid or {}, src)
    if f.points_as_lanes:
        for name, _ in kw["grid"]:
            if name not in LANE_PARAMS:
                raise ConfigError(
                    f"{src}: points_as_lanes: {name} cannot differ lane by lane "
                    f"(grid over {', '.join(sorted(LANE_PARAMS))}, or points_as_lanes: false)"
                )
        kw["points_as_lanes"] = True
    kw |= _overrides(f, src)
    if n is not None:
        kw["n"] = n
    if seed is not None:
        kw["seed"] = seed
    return Campaign(**{**Campaign().__dict__, **kw})


def _what_flies(f: CampaignFile, src: str) -> dict[str, Any]:
    """``scenarios``, ``controllers`` (a name or a list) and ``guidance``, each checked."""
    kw: dict[str, Any] = {}
    for key, choices in (("scenarios", None), ("controllers", CONTROLLERS)):
        v = getattr(f, key)
        if v is None:
            continue
        v = [v] if isinstance(v, str) else v
        if not v:
            raise ConfigError(f"{src}: {key}: expected a name or a list of names")
        for x in v:
            if choices is not None and x not in choices:
                raise ConfigError(f"{src}: {key}: unknown {x!r} (expected {', '.join(choices)})")
            if choices is None:
                try:
                    load_scenario(x)
                except ConfigError as exc:
                    raise ConfigError(f"{src}: scenarios: {exc}") from None
        kw[key] = tuple(v)
    if f.guidance is not None:
        kw["guidance"] = f.guidance
    return kw


def _draws(d: DrawsSection, given: dict, src: str) -> dict[str, Any]:
    """The ``draws:`` section: each stream's distribution, the hull error, the nav conditions."""
    kw: dict[str, Any] = {}
    for key in _STREAMS:
        v = getattr(d, key)
        if v is not None:
            lo = 0.0 if key in ("current_speed_ms", "disturbance_period_s") else None
            kw[key] = _dist(v, f"{src}: draws.{key}", lo)
        elif key in given and key in ("disturbance_amp_nm", "start_psi_deg"):
            kw[key] = None  # given as null: the scenario's
    period = kw.get("disturbance_period_s")
    if period is not None and period.kind != "normal" and period.a <= 0:
        raise ConfigError(f"{src}: draws.disturbance_period_s: periods must be > 0")
    if d.hull_error is not None:
        kw["hull_error"] = d.hull_error
    if "nav" in given:
        kw.update(_nav(given["nav"], f"{src}: draws.nav"))
    return kw


def _grid(grid: dict, src: str) -> tuple:
    """The ``grid:`` section: (MAVLink parameter name, its values), each value checked."""
    g = []
    for name, values in grid.items():
        spec = SPECS.get(name)
        if spec is None:
            raise ConfigError(f"{src}: grid: unknown parameter {name!r} (MAVLink names, as in docs/parameters.md)")
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{src}: grid.{name}: expected a list of values")
        g.append((name, tuple(spec.check(v, f"{src}: grid.{name}") for v in values)))
    return tuple(g)


def _overrides(f: CampaignFile, src: str) -> dict[str, Any]:
    """``params:`` (checked, kept as given) and ``vehicle:`` (a vehicle file that loads)."""
    kw: dict[str, Any] = {}
    if f.params is not None:
        params_from_mapping(f.params, Params(), f"{src}: params")  # the check; kept as given
        kw["params"] = dict(f.params)
    if f.vehicle is not None:
        try:
            load_vehicle_file(f.vehicle)
        except ConfigError as exc:
            raise ConfigError(f"{src}: vehicle: {exc}") from None
        kw["vehicle"] = f.vehicle
    return kw


def _nav(v: Any, where: str) -> dict:
    if v == "drawn" or (isinstance(v, dict) and "drawn" in v):
        hi = PRESETS["dvl"] if v == "drawn" else nav_conditions(v["drawn"], f"{where}.drawn")
        if isinstance(v, dict) and len(v) > 1:
            raise ConfigError(f"{where}: 'drawn' takes the upper conditions alone, e.g. {{drawn: dvl}}")
        return {"nav": "drawn", "nav_hi": hi}
    return {"nav": nav_conditions(v, where)}


def default_campaign(n: int = 1000, seed: int = 1) -> Campaign:
    """``uuv-sim --monte-carlo N``: the paper's two scenarios x three controllers, current 0-0.5 m/s
    from any direction, +/-30 % on every hydrodynamic coefficient, nav drawn between ideal and dvl."""
    return Campaign(n=n, seed=seed, chunk=min(n, 1000))


# -- the draws -----------------------------------------------------------------------------------
def draws(c: Campaign, runs: np.ndarray) -> dict[str, np.ndarray]:
    """Every drawn value of runs ``runs`` (run indices), as arrays of len(runs)."""
    runs = np.asarray(runs, dtype=np.int64)
    out: dict[str, np.ndarray] = {}
    for key, stream in _STREAMS.items():
        dist = getattr(c, key)
        if dist is not None:
            out[key] = dist.draw(c.seed, stream, runs)
    out.update(_factors(c, "hull", COEFFICIENTS, _HULL_STREAM, runs))
    if c.nav == "drawn":
        lanes = conditions_from_uniforms(
            lambda name: counter_rng.uniform(c.seed, _NAV_STREAM + NAV_DRAWN.index(name), runs), len(runs), c.nav_hi
        )
        out.update({f"nav_{name}": lanes[name] for name in NAV_DRAWN})
    return out


def heave_draws(c: Campaign, runs: np.ndarray) -> dict[str, np.ndarray]:
    """The heave factors of runs ``runs`` (a scenario with depths), drawn as the hull's: ``heave_<name>``."""
    return _factors(c, "heave", HEAVE_COEFFICIENTS, _HEAVE_STREAM, np.asarray(runs, dtype=np.int64))


def _factors(c: Campaign, prefix: str, names: tuple[str, ...], stream: int, runs: np.ndarray) -> dict:
    """Each coefficient's factor: U(1 -/+ hull_error), or normal with its standard error (hull_sd)."""
    e, sd, out = c.hull_error, dict(c.hull_sd), {}
    for j, name in enumerate(names):
        if c.hull_sd:  # an identified hull's uncertainty: normal, each coefficient its own standard error
            out[f"{prefix}_{name}"] = np.maximum(
                0.05, 1.0 + sd.get(name, 0.0) * counter_rng.normal(c.seed, stream + j, runs)
            )
        else:
            out[f"{prefix}_{name}"] = 1.0 - e + 2.0 * e * counter_rng.uniform(c.seed, stream + j, runs)
    return out


# -- the chunks ----------------------------------------------------------------------------------
def scenario_label(scenario: str) -> str:
    """A file-name-safe name: a shipped scenario's own, a file's stem and a checksum of its path."""
    if "/" in scenario or scenario.endswith((".yaml", ".yml")):
        return re.sub(r"[^A-Za-z0-9_.-]", "_", Path(scenario).stem) + f"-{zlib.crc32(scenario.encode()):08x}"
    return scenario


ALL_POINTS = -1  # a Chunk's grid_index when the grid points are its lanes (Campaign.points_as_lanes)


@dataclass(frozen=True)
class Chunk:
    """Runs [start, stop) of one grid point, or with grid_index ALL_POINTS lanes [start, stop) of
    every point's runs in order (lane L: point L // n, run L % n)."""

    scenario: str
    controller: str
    grid_index: int
    start: int
    stop: int

    @property
    def key(self) -> str:
        """A file-name-safe identity (the resume key); a scenario given as a file is named by its
        file name and a checksum of its path (two short.yaml in two folders are two scenarios)."""
        span = f"{self.start:09d}-{self.stop:09d}"
        grid = "gall" if self.grid_index == ALL_POINTS else f"g{self.grid_index:03d}"
        return f"{scenario_label(self.scenario)}__{self.controller}__{grid}__{span}"


def chunks(c: Campaign) -> list[Chunk]:
    out = []
    for sc in c.scenarios:
        for ctl in c.controllers:
            if c.points_as_lanes:
                total = len(c.grid_points) * c.n
                out.extend(Chunk(sc, ctl, ALL_POINTS, a, min(a + c.chunk, total)) for a in range(0, total, c.chunk))
                continue
            for gi in range(len(c.grid_points)):
                for a in range(0, c.n, c.chunk):
                    out.append(Chunk(sc, ctl, gi, a, min(a + c.chunk, c.n)))
    return out


METRICS = (
    "complete",
    "xtrack_rms_m",
    "xtrack_max_m",
    "xtrack_ss_m",
    "settle_mean_s",
    "legs_reached",
    "reversals_per_min",
    "reversals_per_min_port",
    "reversals_per_min_stbd",
    "saturation_fraction",
    "thrust_step_rms_n",
    "duration_s",
)


DEPTH_METRICS = (  # sitl.sim.closed_loop.depth_figures; NaN in a 2-D scenario's rows
    "depth_rms_m",
    "depth_max_m",
    "vertical_reversals_per_min",
    "vertical_step_rms_n",
    "vertical_saturation",
)


def _points_on_lanes(points: list[dict], lane_points: np.ndarray, params: Params) -> tuple[dict, Params]:
    """(the grid values' columns, the parameters a lane) of lanes flying ``points[lane_points]``
    (Campaign.points_as_lanes); a point without a name flies ``params``' value, and its column
    holds NaN there (as that point's own chunk's table would have no such column)."""
    from autopilot.config import LaneParams

    names = list(dict.fromkeys(k for p in points for k in p))
    cols = {k: np.array([points[g].get(k, math.nan) for g in lane_points], float) for k in names}
    per_lane = {k: [points[g].get(k, params[k]) for g in lane_points] for k in names}
    return cols, LaneParams(params, per_lane)


def run_chunk(c: Campaign, chunk: Chunk) -> dict[str, np.ndarray]:
    """Simulate one chunk; its per-run table (run index, the grid values, the draws, the metrics;
    with the points as lanes, each lane's grid point too)."""
    from sitl.sim.closed_loop import simulate_batch  # here: a worker imports what it runs

    runs = np.arange(chunk.start, chunk.stop, dtype=np.int64)
    lane_points = None
    if chunk.grid_index == ALL_POINTS:  # lane L: point L // n, run L % n
        runs, lane_points = runs % c.n, runs // c.n
    dr = draws(c, runs)
    sc = load_scenario(chunk.scenario)
    if c.vehicle:
        from sitl.scenarios.vehicle import load_vehicle

        sc = load_vehicle(c.vehicle).fly_in(sc)
    base = params_from_mapping(c.params, Params(), "params") if c.params else None
    params = sc.params_for(chunk.controller, base)
    point, point_cols = {}, {}
    if lane_points is not None:
        point_cols, params = _points_on_lanes(c.grid_points, lane_points, params)
    else:
        point = c.grid_points[chunk.grid_index]
    if point:
        params = params.replace(**point)
    yaw = None
    if c.disturbance_amp_nm is not None:
        amp, period = dr["disturbance_amp_nm"], dr["disturbance_period_s"]
        phase = np.radians(dr["disturbance_phase_deg"])
        w = 2.0 * np.pi / period
        yaw = lambda t: amp * np.sin(w * t + phase)  # noqa: E731
    nav, lanes, noise = None, None, None
    if c.nav == "drawn":
        nav = c.nav_hi
        lanes = {name: dr[f"nav_{name}"] for name in NAV_DRAWN}
        lanes["rate_hz"] = np.full(len(runs), c.nav_hi.rate_hz)
    else:
        nav = c.nav
    if not nav.is_ideal or lanes is not None:
        noise = counter_rng.LaneNoise(c.seed + NAV_NOISE_SEED_OFFSET, runs)
    factors = {name: dr[f"hull_{name}"] for name in COEFFICIENTS}
    hull = sc.make_hull()
    if c.hull_model is not None:
        from dataclasses import replace

        hull = replace(hull, paper_current_term=c.hull_model == "paper")
    heave = heave_draws(c, runs) if sc.depths is not None else {}
    b = simulate_batch(
        sc,
        chunk.controller,
        dr["current_speed_ms"],
        np.radians(dr["current_dir_deg"]),
        factors,
        c.guidance,
        params,
        hull=hull,
        nav=nav,
        nav_lanes=lanes,
        nav_noise=noise,
        yaw_moment=yaw,
        start_psi=np.radians(dr["start_psi_deg"]) if "start_psi_deg" in dr else None,
        heave_factors={k.removeprefix("heave_"): v for k, v in heave.items()},
    )
    out: dict[str, np.ndarray] = {"run": runs}
    if lane_points is not None:
        out["grid_point"] = lane_points
        out.update(point_cols)
    for name, v in point.items():
        out[name] = np.full(len(runs), v)
    out.update(dr)
    out.update(heave)
    ms = b.metrics
    out["complete"] = np.array([m.mission_complete for m in ms])
    for key in (
        "xtrack_rms_m",
        "xtrack_max_m",
        "xtrack_ss_m",
        "legs_reached",
        "reversals_per_min",
        "reversals_per_min_port",
        "reversals_per_min_stbd",
        "saturation_fraction",
        "thrust_step_rms_n",
        "duration_s",
    ):
        out[key] = np.array([getattr(m, key) for m in ms], dtype=float)
    out["settle_mean_s"] = np.array(
        [
            np.mean([s for s in m.settle_s if s is not None]) if any(s is not None for s in m.settle_s) else math.nan
            for m in ms
        ]
    )
    for key in DEPTH_METRICS:  # NaN for a 2-D scenario: one table for every scenario of a campaign
        out[key] = np.array([math.nan if b.depth is None else b.depth[j][key] for j in range(len(runs))], float)
    return out
