"""The process configuration of uuv-autopilot: YAML -> a frozen, validated AppConfig.

The shipped ``config/autopilot.yaml`` holds the defaults; a user file overrides any part of it
(nested mappings merge). Every error names the field and what was expected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from autopilot.config import PARAMS, ConfigError, Params, check_number, load_yaml, params_from_mapping
from autopilot.core.geometry.geo import Home
from autopilot.core.model.hull import Hull
from autopilot.core.navigation.estimator import EstimatorSettings
from autopilot.resources import config_file
from autopilot.runtime.links import LinkSpec
from drivers.sensor_nav import SensorNavSettings
from drivers.timesync import TIME_MODES
from drivers.ugps import UgpsError, parse_url

TOP_KEYS = {"mavlink", "origin", "navigation", "can", "loop", "manual", "logs", "state_dir", "params", "vehicle"}
# parameter sections a config may also give at the top level, as a parameter file does (mavlink.*
# parameters, sharing the links' section name, must sit under params:)
PARAM_SECTIONS = frozenset(p.path.split(".")[0] for p in PARAMS) - TOP_KEYS
NAV_SOURCES = ("odometry", "sensors")


@dataclass(frozen=True)
class AppConfig:
    sysid: int
    compid: int
    gcs: tuple[str, ...]
    nav: str
    nav_source: str  # "odometry" (ODOMETRY on the nav link) or "sensors" (drivers + the onboard estimator)
    sensors: SensorNavSettings
    nav_time: NavTimeSettings
    signing_key: str | None
    origin: Home
    can: dict
    can_interface: str
    can_channel: str
    can_options: dict
    rate_hz: float
    rt_priority: int
    manual_timeout_s: float
    log_dir: Path
    control_log_max_mb: float
    tlog_max_mb: float
    log_keep: int
    state_dir: Path
    params: Params
    source: str = ""
    base_dir: Path = field(default=Path("."))
    hull: Hull = field(default_factory=Hull)  # the autopilot's own model: the DSC's terms, the estimator's water model


# the estimator's current and error model (core.navigation.estimator.EstimatorSettings: m/s, m/s or rad per sqrt s)
WALKS = ("current_sigma_ms", "current_walk_ms", "water_sigma_ms", "position_walk_ms", "heading_walk_rads")


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(base[k], v) if isinstance(v, dict) and isinstance(base.get(k), dict) else v
    return out


def _num(d: dict, key: str, where: str, lo: float, hi: float) -> float:
    return check_number(d.get(key), f"{where}.{key}", lo, hi)


def _int(d: dict, key: str, where: str, lo: int, hi: int) -> int:
    return int(check_number(d.get(key, 0), f"{where}.{key}", lo, hi, integer=True))


def _section(tree: dict, name: str, src: str) -> dict:
    v = tree.get(name) or {}
    if not isinstance(v, dict):
        raise ConfigError(f"{src}: {name}: expected a mapping")
    return v


def _keys(d: dict, where: str, known: tuple[str, ...]) -> None:
    unknown = [str(k) for k in d if k not in known]
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {', '.join(unknown)} (known: {', '.join(known)})")


@dataclass(frozen=True)
class NavTimeSettings:
    """How nav stamps reach our clock (drivers.timesync): ``navigation.time`` and its round-trip limit."""

    mode: str = "timesync"
    max_rtt_s: float = 0.05  # TIMESYNC round trips longer than this are not used (a queue, not the clocks)


def _nav_time(nav: dict, where: str) -> NavTimeSettings:
    mode = nav.get("time", "timesync")
    if mode not in TIME_MODES:
        raise ConfigError(f"{where}.time: expected one of {', '.join(TIME_MODES)}, got {mode!r}")
    rtt = check_number(nav.get("timesync_max_rtt_ms", 50.0), f"{where}.timesync_max_rtt_ms", 1.0, 5000.0, unit="ms")
    return NavTimeSettings(mode, rtt * 1e-3)


def _navigation(tree: dict, src: str) -> tuple[str, SensorNavSettings, NavTimeSettings]:
    """The ``navigation:`` section: which source, the sensors' settings and the stamps' clock; errors name the field."""
    where = f"{src}: navigation"
    nav = _section(tree, "navigation", src)
    _keys(nav, where, ("source", "time", "timesync_max_rtt_ms", "ahrs", "dvl", "gps", "ugps", "usbl", "estimator"))
    source = nav.get("source", "odometry")
    if source not in NAV_SOURCES:
        raise ConfigError(f"{where}.source: expected one of {', '.join(NAV_SOURCES)}, got {source!r}")
    sub = {}
    for name in ("ahrs", "dvl", "gps", "ugps", "usbl", "estimator"):
        v = nav.get(name)
        if v is not None and not isinstance(v, dict):
            raise ConfigError(f"{where}.{name}: expected a mapping (or null)")
        sub[name] = v
    ahrs = sub["ahrs"] or {}
    _keys(ahrs, f"{where}.ahrs", ("sysid", "yaw_offset_deg"))
    dvl = sub["dvl"]
    if dvl is not None:
        _keys(dvl, f"{where}.dvl", ("host", "port", "mount_yaw_deg", "max_fom_ms"))
        if not isinstance(dvl.get("host"), str) or not dvl["host"]:
            raise ConfigError(f"{where}.dvl.host: expected the DVL's address (e.g. 192.168.194.95)")
    gps = sub["gps"]
    if gps is not None:
        _keys(gps, f"{where}.gps", ("link", "uere_m"))
        link = gps.get("link")
        if not isinstance(link, str) or link.partition(":")[0] not in ("udp", "tcp", "serial"):
            raise ConfigError(
                f"{where}.gps.link: expected udp:HOST:PORT, tcp:HOST:PORT or serial:DEVICE[:BAUD], got {link!r}"
            )
    ugps, usbl = sub["ugps"], sub["usbl"]
    if ugps is not None:
        _keys(ugps, f"{where}.ugps", ("url", "rate_hz", "latency_s", "depth_m"))
        try:
            parse_url(ugps.get("url") if isinstance(ugps.get("url"), str) else "")
        except UgpsError as exc:
            raise ConfigError(f"{where}.ugps.url: {exc}") from None
    if usbl is not None:
        _keys(usbl, f"{where}.usbl", ("link", "sigma_m", "latency_s"))
        link = usbl.get("link")
        if not isinstance(link, str) or link.partition(":")[0] not in ("udp", "tcp", "serial"):
            raise ConfigError(
                f"{where}.usbl.link: expected udp:HOST:PORT, tcp:HOST:PORT or serial:DEVICE[:BAUD], got {link!r}"
            )
    u, b = ugps or {}, usbl or {}
    depth = u.get("depth_m")
    acoustic = dict(
        ugps_url=u.get("url"),
        ugps_rate_hz=check_number(u.get("rate_hz", 4.0), f"{where}.ugps.rate_hz", 0.1, 50, unit="Hz"),
        ugps_latency_s=check_number(u.get("latency_s", 1.5), f"{where}.ugps.latency_s", 0.0, 10, unit="s"),
        ugps_depth_m=None if depth is None else check_number(depth, f"{where}.ugps.depth_m", 0.0, 1000, unit="m"),
        usbl_link=b.get("link"),
        usbl_sigma_m=check_number(b.get("sigma_m", 2.0), f"{where}.usbl.sigma_m", 0.01, 100, unit="m"),
        usbl_latency_s=check_number(b.get("latency_s", 1.0), f"{where}.usbl.latency_s", 0.0, 10, unit="s"),
    )
    est = sub["estimator"] or {}
    _keys(
        est,
        f"{where}.estimator",
        ("heading_sigma_deg", "velocity_sigma_ms", "lock_timeout_s", "lost_sigma_ms", "initial_sigma_m") + WALKS,
    )
    d = EstimatorSettings()
    w = f"{where}.estimator"
    settings = SensorNavSettings(
        ahrs_sysid=_int(ahrs, "sysid", f"{where}.ahrs", 0, 255),
        ahrs_yaw_offset_rad=math.radians(
            check_number(ahrs.get("yaw_offset_deg", 0.0), f"{where}.ahrs.yaw_offset_deg", -180, 180)
        ),
        dvl_host=dvl["host"] if dvl else None,
        dvl_port=_int({"port": (dvl or {}).get("port", 16171)}, "port", f"{where}.dvl", 1, 65535),
        gps_link=gps["link"] if gps else None,
        gps_uere_m=check_number((gps or {}).get("uere_m", 2.5), f"{where}.gps.uere_m", 0.01, 100, unit="m"),
        initial_sigma_m=check_number(est.get("initial_sigma_m", 0.0), f"{w}.initial_sigma_m", 0, 1e5, unit="m"),
        **acoustic,
        estimator=EstimatorSettings(
            mount_yaw_rad=math.radians(
                check_number((dvl or {}).get("mount_yaw_deg", 0.0), f"{where}.dvl.mount_yaw_deg", -180, 180)
            ),
            max_fom_ms=check_number((dvl or {}).get("max_fom_ms", d.max_fom_ms), f"{where}.dvl.max_fom_ms", 0.001, 10),
            velocity_sigma_ms=check_number(
                est.get("velocity_sigma_ms", d.velocity_sigma_ms), f"{w}.velocity_sigma_ms", 0.0, 10
            ),
            heading_sigma_rad=math.radians(
                check_number(
                    est.get("heading_sigma_deg", math.degrees(d.heading_sigma_rad)), f"{w}.heading_sigma_deg", 0.0, 45
                )
            ),
            lock_timeout_s=check_number(
                est.get("lock_timeout_s", d.lock_timeout_s), f"{w}.lock_timeout_s", 0.05, 60, unit="s"
            ),
            lost_sigma_ms=check_number(est.get("lost_sigma_ms", d.lost_sigma_ms), f"{w}.lost_sigma_ms", 0.0, 10),
            **{k: check_number(est.get(k, getattr(d, k)), f"{w}.{k}", 0.0, 10) for k in WALKS},
        ),
    )
    if source == "sensors" and settings.dvl_host is None:
        raise ConfigError(f"{where}.dvl: source 'sensors' needs a DVL (navigation.dvl.host)")
    return source, settings, _nav_time(nav, where)


def load_app_config(path: str | Path | None = None) -> AppConfig:
    defaults = load_yaml(config_file("autopilot.yaml"))
    tree = defaults
    src = str(config_file("autopilot.yaml"))
    base_dir = Path.cwd()
    if path is not None:
        user = load_yaml(path)
        if user is None:
            user = {}
        if not isinstance(user, dict):
            raise ConfigError(f"{path}: expected a mapping at the top level")
        # a parameter file (config/params/*.yaml, as uuv-sim takes it): its sections are the params'
        moved = {k: user.pop(k) for k in list(user) if k in PARAM_SECTIONS}
        if moved:
            given = user.get("params") or {}
            if not isinstance(given, dict):
                raise ConfigError(f"{path}: params: expected a mapping, got {given!r}")
            user["params"] = _merge(moved, given)
        unknown = set(user) - TOP_KEYS
        if unknown:
            raise ConfigError(
                f"{path}: unknown section(s) {', '.join(sorted(map(str, unknown)))} "
                f"(expected {', '.join(sorted(TOP_KEYS))}, or a parameter section: "
                f"{', '.join(sorted(PARAM_SECTIONS))})"
            )
        tree = _merge(defaults, user)
        src = str(path)
        base_dir = Path(path).resolve().parent
    mav = _section(tree, "mavlink", src)
    gcs = mav.get("gcs") or []
    if isinstance(gcs, str):
        gcs = [gcs]
    if not isinstance(gcs, list) or not all(isinstance(u, str) for u in gcs):
        raise ConfigError(f"{src}: mavlink.gcs: expected a list of connection strings")
    for u in gcs:
        LinkSpec.parse(u)
    nav = mav.get("nav")
    if not isinstance(nav, str):
        raise ConfigError(f"{src}: mavlink.nav: expected a connection string")
    LinkSpec.parse(nav)
    key = mav.get("signing_key")
    if key is not None and not isinstance(key, str):
        raise ConfigError(f"{src}: mavlink.signing_key: expected 64 hex characters or a file name")
    org = _section(tree, "origin", src)
    can = _section(tree, "can", src)
    for k in ("interface", "channel"):
        if not isinstance(can.get(k), str):
            raise ConfigError(f"{src}: can.{k}: expected a string")
    opts = can.get("options") or {}
    if not isinstance(opts, dict):
        raise ConfigError(f"{src}: can.options: expected a mapping")
    codec_part = {k: v for k, v in can.items() if k not in ("interface", "channel", "options")}
    logs = _section(tree, "logs", src)
    params = params_from_mapping(tree.get("params") or {}, Params(), f"{src}: params")
    nav_source, sensors, nav_time = _navigation(tree, src)
    return AppConfig(
        sysid=int(_num(mav, "sysid", f"{src}: mavlink", 1, 255)),
        compid=int(_num(mav, "compid", f"{src}: mavlink", 1, 255)),
        gcs=tuple(gcs),
        nav=nav,
        nav_source=nav_source,
        sensors=sensors,
        nav_time=nav_time,
        signing_key=key,
        origin=Home(
            _num(org, "lat", f"{src}: origin", -90, 90),
            _num(org, "lon", f"{src}: origin", -180, 180),
            _num(org, "alt", f"{src}: origin", -12000, 10000) if "alt" in org else 0.0,
        ),
        can=codec_part,
        can_interface=can["interface"],
        can_channel=can["channel"],
        can_options=opts,
        rate_hz=_num(_section(tree, "loop", src), "rate_hz", f"{src}: loop", 1, 1000),
        rt_priority=_int(_section(tree, "loop", src), "rt_priority", f"{src}: loop", 0, 99),
        manual_timeout_s=_num(_section(tree, "manual", src), "timeout_s", f"{src}: manual", 0.05, 60),
        log_dir=Path(str(logs.get("dir", "logs"))),
        control_log_max_mb=_num(logs, "control_max_mb", f"{src}: logs", 0.01, 1e5),
        tlog_max_mb=_num(logs, "tlog_max_mb", f"{src}: logs", 0.01, 1e5),
        log_keep=int(_num(logs, "keep", f"{src}: logs", 1, 10000)),
        state_dir=Path(str(tree.get("state_dir") or "state")),
        params=params,
        source=src,
        base_dir=base_dir,
        hull=_hull(tree.get("vehicle"), base_dir, src),
    )


def _hull(vehicle, base_dir: Path, src: str) -> Hull:
    """``vehicle: FILE``: a vehicle file (config/vehicle/, or uuv-identify's) whose ``hull:`` is the
    autopilot's model; none: the MkII's Table 1."""
    if vehicle is None:
        return Hull()
    if not isinstance(vehicle, str):
        raise ConfigError(f"{src}: vehicle: expected the path of a vehicle file")
    path = Path(vehicle)
    if not path.is_absolute():
        path = base_dir / path
        shipped = config_file("vehicle", vehicle if path.suffix else f"{vehicle}.yaml")
        if not path.exists() and shipped.exists():
            path = shipped
    tree = load_yaml(path)
    if not isinstance(tree, dict) or not isinstance(tree.get("hull"), dict):
        raise ConfigError(f"{src}: vehicle: {path} has no hull: section")
    return Hull.from_mapping(tree["hull"], f"{path}: hull")


def with_overrides(cfg: AppConfig, **kw: Any) -> AppConfig:
    from dataclasses import replace

    return replace(cfg, **{k: v for k, v in kw.items() if v is not None})
