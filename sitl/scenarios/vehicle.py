"""A vehicle file (config/vehicle/*.yaml): a hull and its thrusters, as uuv-sim and uuv-sitl fly
them (``--vehicle FILE``) and as ``uuv-identify`` writes them.

Sections: ``hull:`` (core.model.hull.Hull's coefficients, Table 1's names), ``thrusters:``
(sitl.plant.thrusters.ThrusterSpec: max_rpm, max_thrust_n, time_constant_s, spin_down_s,
astern_ratio, dead_band_rpm, command_timeout_s) and, in a file uuv-identify wrote,
``identified:`` (what the fit found, each with its standard error and whether the manoeuvre
or the prior gave it; read by uuv-tune, ignored here).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from autopilot.config import ConfigError, load_yaml
from autopilot.core.model.hull import Hull
from autopilot.resources import config_file
from sitl.plant.thrusters import ThrusterSpec
from sitl.scenarios.scenario import Scenario

_KEYS = {"hull", "thrusters", "identified"}


@dataclass(frozen=True)
class Vehicle:
    hull: Hull
    thrusters: ThrusterSpec
    identified: dict | None = None
    source: str = ""

    def fly_in(self, scenario: Scenario) -> Scenario:
        """``scenario`` with this hull under its own hull entries, and these thrusters."""
        return replace(scenario, hull={**hull_mapping(self.hull), **scenario.hull}, thrusters=self.thrusters)


def hull_mapping(hull: Hull) -> dict[str, Any]:
    d = {k: float(v) for k, v in asdict(hull).items() if k != "paper_current_term"}
    d["current_coriolis"] = "paper" if hull.paper_current_term else "textbook"
    return d


def vehicle_from_mapping(d: Any, source: str = "vehicle") -> Vehicle:
    if not isinstance(d, dict):
        raise ConfigError(f"{source}: expected a mapping with a hull: section")
    unknown = set(d) - _KEYS
    if unknown:
        raise ConfigError(
            f"{source}: unknown section(s) {', '.join(sorted(map(str, unknown)))} "
            f"(a vehicle file has {', '.join(sorted(_KEYS))})"
        )
    if not isinstance(d.get("hull"), dict):
        raise ConfigError(f"{source}: hull: expected a mapping of Table 1's coefficients")
    th = d.get("thrusters") or {}
    if not isinstance(th, dict):
        raise ConfigError(f"{source}: thrusters: expected a mapping")
    ident = d.get("identified")
    if ident is not None and not isinstance(ident, dict):
        raise ConfigError(f"{source}: identified: expected a mapping")
    return Vehicle(
        Hull.from_mapping(d["hull"], f"{source}: hull"),
        ThrusterSpec.from_mapping(th, f"{source}: thrusters"),
        ident,
        source,
    )


def load_vehicle(name_or_path: str) -> Vehicle:
    """A vehicle file by path, or a shipped one by name (``mkii``)."""
    p = Path(name_or_path)
    if not p.suffix and not p.exists():
        p = config_file("vehicle", f"{name_or_path}.yaml")
        if not p.exists():
            shipped = sorted(q.stem for q in p.parent.glob("*.yaml"))
            raise ConfigError(f"unknown vehicle {name_or_path!r} (shipped: {', '.join(shipped)}; or give a file)")
    return vehicle_from_mapping(load_yaml(p), str(p))
