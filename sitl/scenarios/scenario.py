"""Scenario files (``config/scenarios/*.yaml``): start state, path, environment, overrides.

A scenario is given by name (a file shipped in ``config/scenarios``) or by a path. Keys:
``name``, ``description``, ``start`` {x_m, y_m, psi_deg, u_ms, v_ms, r_dps, depth_m}, ``path``
[[north, east], ...] (m), ``depths`` (one per waypoint, m down, 0 keeps the depth: uuv-sim flies
the depth loop and the heave with them, one vehicle), ``speed_ms``, ``environment`` (see sitl.plant.environment),
``max_time_s``, ``params`` (parameter overrides for every controller), ``controller_params``
{controller: overrides} (e.g. the paper's DSC gain set per case), ``hull`` (coefficient
overrides of the simulated vehicle, e.g. ``current_coriolis: textbook``), ``nav`` (how
navigation reaches the pilot: a preset name ``ideal``/``ins``/``dvl`` or a mapping, see
sitl.plant.sensors; default ideal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from autopilot.config import CONTROLLERS, ConfigError, Params, load_yaml, params_from_mapping
from autopilot.core.model.heave import Heave
from autopilot.core.model.hull import Hull
from autopilot.resources import config_dir, config_file
from autopilot.schema import Section, convert, number
from autopilot.vehicle_file import ThrustersSection
from sitl.plant.environment import Environment, EnvironmentSection, as_lists
from sitl.plant.sensors import IDEAL, NavConditions, NavSection, nav_conditions
from sitl.plant.thrusters import VERTICAL, ThrusterSpec

_START_KEYS = ("x_m", "y_m", "psi_deg", "u_ms", "v_ms", "r_dps")


class StartSection(Section):
    x_m: number() = 0.0
    y_m: number() = 0.0
    psi_deg: number() = 0.0
    u_ms: number() = 0.0
    v_ms: number() = 0.0
    r_dps: number() = 0.0
    depth_m: number(0.0, 11000.0, unit="m") = 0.0


class FaultsSection(Section):
    """For uuv-sitl: ``nav_dropout: [[start_s, duration_s], ...]``, ``esc_dead: {port|stbd: from_s}``,
    ``can_drop: rate``; a current step is an environment current with ``start_s``."""

    nav_dropout: list[tuple[number(), number()]] = []
    esc_dead: dict[Literal["port", "stbd"], number()] = {}
    can_drop: number(0.0, 1.0) = 0.0


class ScenarioFile(Section):
    """A scenario file's shape; the sections below it are their own modules' (environment, nav, thrusters)."""

    name: str | None = None
    description: str = ""
    start: StartSection | None = None
    path: list[tuple[number(), number()]] | None = None
    depths: list[number(0.0, 11000.0, unit="m")] | None = None
    speed_ms: number() = 1.0
    environment: EnvironmentSection | None = None
    max_time_s: number() = 900.0
    params: dict[str, Any] | None = None  # checked against the parameter table (autopilot.config)
    controller_params: dict[Literal[CONTROLLERS], dict[str, Any]] | None = None
    hull: dict[str, Any] | None = None  # coefficient overrides, checked as a hull (core.model.hull.HullSection)
    faults: FaultsSection | None = None
    nav: NavSection | str | None = None
    thrusters: ThrustersSection | None = None


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    start: tuple[float, float, float, float, float, float]  # x, y (m), psi (rad), u, v (m/s), r (rad/s)
    path: np.ndarray  # (M, 2) north, east (m)
    speed_ms: float
    environment: Environment
    max_time_s: float
    params: dict = field(default_factory=dict)
    controller_params: dict = field(default_factory=dict)
    hull: dict = field(default_factory=dict)
    faults: dict = field(default_factory=dict)  # for uuv-sitl: nav_dropout, esc_dead, can_drop
    nav: NavConditions = IDEAL
    thrusters: ThrusterSpec = (
        ThrusterSpec()
    )  # the simulated thrusters (sitl.plant.thrusters: astern ratio, dead band, lags)
    source: str = ""
    start_depth_m: float = 0.0  # m below the surface
    heave: Heave = Heave()  # the simulated vehicle's vertical plane (a vehicle file's ``heave:``)
    vertical_thruster: ThrusterSpec = VERTICAL
    depths: np.ndarray | None = None  # (M,) each waypoint's depth (m, down; 0 keeps it); None: a 2-D scenario

    def params_for(self, controller: str, base: Params | None = None) -> Params:
        """The parameter set a run of ``controller`` uses in this scenario."""
        p = params_from_mapping(self.params, base, f"{self.source}: params") if self.params else (base or Params())
        p = p.replace(PILOT_CTRL=CONTROLLERS.index(controller), WP_SPEED=self.speed_ms)
        extra = self.controller_params.get(controller)
        return params_from_mapping(extra, p, f"{self.source}: controller_params.{controller}") if extra else p

    def make_hull(self, base: Hull | None = None) -> Hull:
        from dataclasses import asdict

        if not self.hull:
            return base or Hull()
        merged = {k: v for k, v in asdict(base or Hull()).items() if k != "paper_current_term"}
        merged["current_coriolis"] = "paper" if (base or Hull()).paper_current_term else "textbook"
        merged.update(self.hull)
        return Hull.from_mapping(merged, self.source)

    def describe(self) -> dict[str, Any]:
        x, y, psi, u, v, r = self.start
        return {
            "name": self.name,
            "description": self.description,
            "start": {
                "x_m": x,
                "y_m": y,
                "psi_deg": math.degrees(psi),
                "u_ms": u,
                "v_ms": v,
                "r_dps": math.degrees(r),
                "depth_m": self.start_depth_m,
            },
            "path": self.path.tolist(),
            **({"depths": self.depths.tolist()} if self.depths is not None else {}),
            "speed_ms": self.speed_ms,
            "environment": self.environment.describe(),
            "max_time_s": self.max_time_s,
            "hull": dict(self.hull),
            "nav": self.nav.describe(),
        }


def scenario_names() -> list[str]:
    return sorted(p.stem for p in (config_dir() / "scenarios").glob("*.yaml"))


def load_scenario(name_or_path: str) -> Scenario:
    p = Path(name_or_path)
    if not p.suffix and not p.exists():
        p = config_file("scenarios", f"{name_or_path}.yaml")
        if not p.exists():
            raise ConfigError(
                f"unknown scenario {name_or_path!r} (shipped: {', '.join(scenario_names())}; or give a file)"
            )
    return scenario_from_mapping(load_yaml(p), str(p))


def scenario_from_mapping(d: Any, source: str = "scenario") -> Scenario:
    if isinstance(d, dict) and isinstance(d.get("environment"), dict):
        d = {**d, "environment": as_lists(d["environment"])}
    f = convert(d, ScenarioFile, source)
    if not f.path:
        raise ConfigError(f"{source}: path: expected a non-empty list of [north_m, east_m] pairs")
    sv = [getattr(f.start or StartSection(), k) for k in _START_KEYS]
    sv[2], sv[5] = math.radians(sv[2]), math.radians(sv[5])
    faults = f.faults
    scenario = Scenario(
        name=f.name or Path(source).stem,
        description=f.description,
        start=tuple(sv),
        path=np.asarray(f.path, dtype=float),
        speed_ms=f.speed_ms,
        environment=Environment.from_section(f.environment or EnvironmentSection()),
        max_time_s=f.max_time_s,
        params=f.params or {},
        controller_params=f.controller_params or {},
        hull=f.hull or {},
        faults={}
        if faults is None
        else {"nav_dropout": list(faults.nav_dropout), "esc_dead": dict(faults.esc_dead), "can_drop": faults.can_drop},
        nav=nav_conditions(f.nav, f"{source}: nav"),
        thrusters=ThrusterSpec.from_settings(f.thrusters.given(), source) if f.thrusters else ThrusterSpec(),
        source=source,
        start_depth_m=(f.start or StartSection()).depth_m,
        depths=None if f.depths is None else np.asarray(f.depths, dtype=float),
    )
    if scenario.depths is not None and len(scenario.depths) != len(scenario.path):
        raise ConfigError(
            f"{source}: depths: {len(scenario.depths)} given for {len(scenario.path)} waypoints (one each, 0 keeps)"
        )
    if scenario.start_depth_m > scenario.environment.water_depth_m:
        raise ConfigError(
            f"{source}: start.depth_m: {scenario.start_depth_m:g} m is below the seabed "
            f"(environment.water_depth_m {scenario.environment.water_depth_m:g} m)"
        )
    for c in CONTROLLERS:  # validate overrides now, not in the middle of a batch
        scenario.params_for(c)
    scenario.make_hull()
    return scenario
