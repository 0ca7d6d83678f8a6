"""Scenario files (``config/scenarios/*.yaml``): start state, path, environment, overrides.

A scenario is given by name (a file shipped in ``config/scenarios``) or by a path. Keys:
``name``, ``description``, ``start`` {x_m, y_m, psi_deg, u_ms, v_ms, r_dps}, ``path``
[[north, east], ...] (m), ``speed_ms``, ``environment`` (see sitl.plant.environment),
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
from typing import Any

import numpy as np

from autopilot.config import CONTROLLERS, ConfigError, Params, check_number, load_yaml, params_from_mapping
from autopilot.core.model.hull import Hull
from autopilot.resources import config_dir, config_file
from sitl.plant.environment import Environment
from sitl.plant.sensors import IDEAL, NavConditions, nav_conditions
from sitl.plant.thrusters import ThrusterSpec

_KEYS = {
    "name",
    "description",
    "start",
    "path",
    "speed_ms",
    "environment",
    "max_time_s",
    "params",
    "controller_params",
    "hull",
    "faults",
    "nav",
    "thrusters",
}
_START_KEYS = ("x_m", "y_m", "psi_deg", "u_ms", "v_ms", "r_dps")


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
        return Hull.from_mapping(merged, f"{self.source}: hull")

    def describe(self) -> dict[str, Any]:
        x, y, psi, u, v, r = self.start
        return {
            "name": self.name,
            "description": self.description,
            "start": {"x_m": x, "y_m": y, "psi_deg": math.degrees(psi), "u_ms": u, "v_ms": v, "r_dps": math.degrees(r)},
            "path": self.path.tolist(),
            "speed_ms": self.speed_ms,
            "environment": self.environment.describe(),
            "max_time_s": self.max_time_s,
            "hull": dict(self.hull),
            "nav": self.nav.describe(),
        }


def scenario_names() -> list[str]:
    return sorted(p.stem for p in (config_dir() / "scenarios").glob("*.yaml"))


def _thrusters(d: Any, source: str) -> ThrusterSpec:
    if d is None:
        return ThrusterSpec()
    if not isinstance(d, dict):
        raise ConfigError(f"{source}: thrusters: expected a mapping")
    return ThrusterSpec.from_mapping(d, f"{source}: thrusters")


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
    if not isinstance(d, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    unknown = set(d) - _KEYS
    if unknown:
        raise ConfigError(f"{source}: unknown key(s) {', '.join(sorted(map(str, unknown)))}")
    start = d.get("start") or {}
    if not isinstance(start, dict) or set(start) - set(_START_KEYS):
        raise ConfigError(f"{source}: start: expected a mapping with keys among {', '.join(_START_KEYS)}")
    sv = [_finite(start.get(k, 0.0), f"{source}: start.{k}") for k in _START_KEYS]
    sv[2], sv[5] = math.radians(sv[2]), math.radians(sv[5])
    path = d.get("path")
    try:
        arr = np.asarray(path, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0 or not np.isfinite(arr).all():
        raise ConfigError(f"{source}: path: expected a non-empty list of [north_m, east_m] pairs")
    cp = d.get("controller_params") or {}
    if not isinstance(cp, dict) or set(cp) - set(CONTROLLERS):
        raise ConfigError(f"{source}: controller_params: expected a mapping keyed by {', '.join(CONTROLLERS)}")
    scenario = Scenario(
        name=str(d.get("name") or Path(source).stem),
        description=str(d.get("description", "")),
        start=tuple(sv),
        path=arr,
        speed_ms=_finite(d.get("speed_ms", 1.0), f"{source}: speed_ms"),
        environment=Environment.from_mapping(d.get("environment"), f"{source}: environment"),
        max_time_s=_finite(d.get("max_time_s", 900.0), f"{source}: max_time_s"),
        params=d.get("params") or {},
        controller_params=cp,
        hull=d.get("hull") or {},
        faults=_faults(d.get("faults"), source),
        nav=nav_conditions(d.get("nav"), f"{source}: nav"),
        thrusters=_thrusters(d.get("thrusters"), source),
        source=source,
    )
    for c in CONTROLLERS:  # validate overrides now, not in the middle of a batch
        scenario.params_for(c)
    scenario.make_hull()
    return scenario


def _faults(f: Any, source: str) -> dict:
    """``faults: {nav_dropout: [[start_s, duration_s], ...], esc_dead: {port: from_s}, can_drop: rate}``;
    a current step is an environment current with ``start_s``."""
    if not f:
        return {}
    if not isinstance(f, dict) or set(f) - {"nav_dropout", "esc_dead", "can_drop"}:
        raise ConfigError(f"{source}: faults: expected a mapping with nav_dropout, esc_dead, can_drop")
    out: dict = {}
    nd = f.get("nav_dropout") or []
    if not isinstance(nd, list) or not all(isinstance(p, list) and len(p) == 2 for p in nd):
        raise ConfigError(f"{source}: faults.nav_dropout: expected a list of [start_s, duration_s]")
    out["nav_dropout"] = [
        (_finite(a, f"{source}: faults.nav_dropout"), _finite(b, f"{source}: faults.nav_dropout")) for a, b in nd
    ]
    ed = f.get("esc_dead") or {}
    if not isinstance(ed, dict) or set(ed) - {"port", "stbd"}:
        raise ConfigError(f"{source}: faults.esc_dead: expected {{port|stbd: from_s}}")
    out["esc_dead"] = {k: _finite(v, f"{source}: faults.esc_dead.{k}") for k, v in ed.items()}
    rate = _finite(f.get("can_drop", 0.0), f"{source}: faults.can_drop")
    if not 0.0 <= rate <= 1.0:
        raise ConfigError(f"{source}: faults.can_drop: expected a rate in [0, 1]")
    out["can_drop"] = rate
    return out


def _finite(v: Any, where: str) -> float:
    return check_number(v, where)
