"""The process configuration of uuv-autopilot: YAML -> a frozen, validated AppConfig.

The shipped ``config/autopilot.yaml`` holds the defaults; a user file overrides any part of it
(nested mappings merge). Every error names the field and what was expected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from autopilot.config import PARAMS, ConfigError, Params, load_yaml, params_from_mapping, spec_for
from autopilot.core.geometry.geo import Home
from autopilot.core.model.hull import Hull
from autopilot.core.navigation.estimator import EstimatorSettings
from autopilot.resources import config_file
from autopilot.runtime.links import LinkSpec
from autopilot.schema import Section, convert, number
from autopilot.vehicle_file import load_vehicle_file
from drivers.can_codec import CanCodecSection
from drivers.ms5837 import OSR
from drivers.sensor_nav import SensorNavSettings
from drivers.timesync import TIME_MODES
from drivers.ugps import UgpsError, parse_url

TOP_KEYS = {"mavlink", "origin", "navigation", "can", "loop", "manual", "logs", "state_dir", "params", "vehicle"}
# parameter sections a config may also give at the top level, as a parameter file does (mavlink.*
# parameters, sharing the links' section name, must sit under params:)
PARAM_SECTIONS = frozenset(p.path.split(".")[0] for p in PARAMS) - TOP_KEYS
NAV_SOURCES = ("odometry", "sensors")
DEPTH_SOURCES = ("mavlink", "bar30", "none")


@dataclass(frozen=True)
class DepthSettings:
    source: str = "mavlink"
    instance: int = 2
    i2c_bus: int = 1
    osr: int = 4096
    calibration_s: float = 2.0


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
    depth: DepthSettings = field(default_factory=DepthSettings)
    set_by: tuple[tuple[str, str], ...] = ()  # (dotted key, the file that set it) of every value not a default


# the estimator's current and error model (core.navigation.estimator.EstimatorSettings: m/s, m/s or rad per sqrt s)
WALKS = ("current_sigma_ms", "current_walk_ms", "water_sigma_ms", "position_walk_ms", "heading_walk_rads")


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(base[k], v) if isinstance(v, dict) and isinstance(base.get(k), dict) else v
    return out


Link = str  # udp:HOST:PORT, tcp:HOST:PORT or serial:DEVICE[:BAUD] (drivers' links), checked by _link
Degrees = number(-180.0, 180.0, unit="deg")
Sigma = number(0.0, 10.0)
MB = number(0.01, 1e5, unit="MB")


class MavlinkSection(Section):
    sysid: number(1, 255, integer=True)
    compid: number(1, 255, integer=True)
    nav: str
    gcs: list[str] | str | None = None  # pymavlink connection strings
    signing_key: str | None = None  # 64 hex characters or a file holding them


class OriginSection(Section):
    lat: number(-90.0, 90.0, unit="deg")
    lon: number(-180.0, 180.0, unit="deg")
    alt: number(-12000.0, 10000.0, unit="m") = 0.0


# what a section does not give, drivers.sensor_nav.SensorNavSettings (and the estimator's settings) default
class AhrsSection(Section):
    sysid: number(0, 255, integer=True) | None = None
    yaw_offset_deg: Degrees | None = None


class DvlSection(Section):
    host: str
    port: number(1, 65535, integer=True) | None = None
    mount_yaw_deg: Degrees | None = None
    max_fom_ms: number(0.001, 10.0, unit="m/s") | None = None


class GpsSection(Section):
    link: Link
    uere_m: number(0.01, 100.0, unit="m") | None = None


class UgpsSection(Section):
    url: str = ""
    rate_hz: number(0.1, 50.0, unit="Hz") | None = None
    latency_s: number(0.0, 10.0, unit="s") | None = None
    depth_m: number(0.0, 500.0, unit="m") | None = None
    temp_c: number(-10.0, 60.0, unit="degC") | None = None
    gnss_uere_m: number(0.0, 100.0, unit="m") | None = None


class UsblSection(Section):
    link: Link
    sigma_m: number(0.01, 100.0, unit="m") | None = None
    latency_s: number(0.0, 10.0, unit="s") | None = None


class EstimatorSection(Section):
    """The estimator's error model (core.navigation.estimator.EstimatorSettings; degrees here)."""

    heading_sigma_deg: number(0.0, 45.0, unit="deg") | None = None
    velocity_sigma_ms: Sigma | None = None
    lock_timeout_s: number(0.05, 60.0, unit="s") | None = None
    lost_sigma_ms: Sigma | None = None
    initial_sigma_m: number(0.0, 1e5, unit="m") | None = None
    current_sigma_ms: Sigma | None = None
    current_walk_ms: Sigma | None = None
    water_sigma_ms: Sigma | None = None
    position_walk_ms: Sigma | None = None
    heading_walk_rads: Sigma | None = None
    shared_tau_s: number(0.0, 3600.0, unit="s") | None = None


class DepthSection(Section):
    """Where depth comes from (runtime.depth_input): a flight controller's SCALED_PRESSURE<instance>
    on the nav link (ArduSub's Bar30 is 2), the Bar30 on an I2C bus, or none."""

    source: Literal[DEPTH_SOURCES] = "mavlink"
    instance: number(1, 3, integer=True) = 2
    i2c_bus: number(0, 255, integer=True) = 1
    osr: Literal[OSR] = 4096
    calibration_s: number(0.0, 60.0, unit="s") = 2.0


class NavigationSection(Section):
    source: Literal[NAV_SOURCES] = "odometry"
    time: Literal[TIME_MODES] = "timesync"
    timesync_max_rtt_ms: number(1.0, 5000.0, unit="ms") = 50.0
    ahrs: AhrsSection | None = None
    dvl: DvlSection | None = None
    gps: GpsSection | None = None
    ugps: UgpsSection | None = None
    usbl: UsblSection | None = None
    estimator: EstimatorSection | None = None
    depth: DepthSection | None = None


class CanSection(CanCodecSection, kw_only=True):
    """The bus (python-can's interface, channel, options) and the ESCs' protocol (drivers.can_codec)."""

    interface: str
    channel: str
    options: dict[str, Any] | None = None


class LoopSection(Section):
    rate_hz: number(1.0, 1000.0, unit="Hz")
    rt_priority: number(0, 99, integer=True) = 0


class ManualSection(Section):
    timeout_s: number(0.05, 60.0, unit="s")


class LogsSection(Section):
    control_max_mb: MB
    tlog_max_mb: MB
    keep: number(1, 10000, integer=True)
    dir: str = "logs"


class AppFile(Section):
    """uuv-autopilot's configuration (config/autopilot.yaml and a user file merged over it)."""

    KEY_NOUN = "section"

    mavlink: MavlinkSection
    origin: OriginSection
    can: CanSection
    loop: LoopSection
    manual: ManualSection
    logs: LogsSection
    navigation: NavigationSection | None = None
    state_dir: str | None = None
    params: dict[str, Any] | None = None  # checked against the parameter table (autopilot.config)
    vehicle: str | None = None  # a vehicle file (autopilot.vehicle_file)


def _link(value: str, where: str) -> str:
    if value.partition(":")[0] not in ("udp", "tcp", "serial"):
        raise ConfigError(f"{where}: expected udp:HOST:PORT, tcp:HOST:PORT or serial:DEVICE[:BAUD], got {value!r}")
    return value


@dataclass(frozen=True)
class NavTimeSettings:
    """How nav stamps reach our clock (drivers.timesync): ``navigation.time`` and its round-trip limit."""

    mode: str = "timesync"
    max_rtt_s: float = 0.05  # TIMESYNC round trips longer than this are not used (a queue, not the clocks)


def _navigation(nav: NavigationSection, src: str) -> SensorNavSettings:
    """The sensors' settings from the ``navigation:`` section; errors name the field."""
    where = f"{src}: navigation"
    ahrs, dvl, gps, ugps, usbl = nav.ahrs, nav.dvl, nav.gps, nav.ugps, nav.usbl
    if gps is not None:
        _link(gps.link, f"{where}.gps.link")
    if usbl is not None:
        _link(usbl.link, f"{where}.usbl.link")
    if ugps is not None:
        try:
            parse_url(ugps.url)
        except UgpsError as exc:
            raise ConfigError(f"{where}.ugps.url: {exc}") from None
        if ugps.depth_m is not None and ugps.temp_c is None:
            raise ConfigError(
                f"{where}.ugps.depth_m: needs temp_c beside it (the depth sent carries the water temperature)"
            )
    if nav.source == "sensors" and dvl is None:
        raise ConfigError(f"{where}.dvl: source 'sensors' needs a DVL (navigation.dvl.host)")
    seen: dict[str, str] = {}  # one device a link: two readers of one port would each take half its data
    for key, link in (("gps.link", gps and gps.link), ("usbl.link", usbl and usbl.link)):
        if link:
            if link in seen:
                raise ConfigError(f"{where}.{key}: {link} is navigation.{seen[link]}'s too: one device, one link")
            seen[link] = key
    # what is given, under SensorNavSettings' and EstimatorSettings' names (in radians); the rest
    # their defaults. The devices' keys are SensorNavSettings' less the prefix (gps.uere_m: gps_uere_m)
    kw = {
        f"{name}_{k}": v
        for name, s in (("gps", gps), ("ugps", ugps), ("usbl", usbl))
        if s
        for k, v in s.given().items()
    }
    a, d = ahrs.given() if ahrs else {}, dvl.given() if dvl else {}
    e = nav.estimator.given() if nav.estimator else {}
    renamed = (
        (a, "sysid", kw, "ahrs_sysid", None),
        (a, "yaw_offset_deg", kw, "ahrs_yaw_offset_rad", math.radians),
        (d, "host", kw, "dvl_host", None),
        (d, "port", kw, "dvl_port", None),
        (e, "initial_sigma_m", kw, "initial_sigma_m", None),
        (d, "mount_yaw_deg", e, "mount_yaw_rad", math.radians),
        (d, "max_fom_ms", e, "max_fom_ms", None),
        (e, "heading_sigma_deg", e, "heading_sigma_rad", math.radians),
    )
    for src, key, dst, name, to in renamed:
        if key in src:
            v = src.pop(key)
            dst[name] = v if to is None else to(v)
    return SensorNavSettings(**kw, estimator=EstimatorSettings(**e))


def _user_file(path: str | Path) -> dict:
    """A user's config file as a tree; a parameter file's top-level sections moved under ``params:``."""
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
    return user


def _leaves(tree: dict, prefix: str = "") -> list[str]:
    """The dotted paths of a tree's values (a mapping is walked, anything else is a leaf)."""
    out = []
    for k, v in tree.items():
        path = f"{prefix}{k}"
        out += _leaves(v, path + ".") if isinstance(v, dict) and v else [path]
    return out


def read_config_files(paths) -> tuple[dict, dict[str, str]]:
    """The shipped defaults with each user file merged over them in order (a later file wins a
    value), and which file set each value that is not a default (dotted path -> file)."""
    tree = load_yaml(config_file("autopilot.yaml"))
    by: dict[str, str] = {}
    for p in paths:
        user = _user_file(p)
        params_from_mapping(user.get("params") or {}, Params(), f"{p}: params")  # each file's own parameters named
        tree = _merge(tree, user)
        for leaf in _leaves(user):
            spec = spec_for(leaf.removeprefix("params.")) if leaf.startswith("params.") else None
            leaf = f"params.{spec.name}" if spec is not None else leaf  # a parameter by its one name
            for old in [k for k in by if k.startswith(leaf + ".") or leaf.startswith(k + ".")]:
                del by[old]  # a mapping replaced by a value, or the reverse: the new file's now
            by[leaf] = str(p)
    return tree, by


def _blame(error: str, by: dict[str, str], default: str) -> str:
    """``error`` ("KEY: what", from a check of the merged tree) named with the file that set KEY."""
    where = error.split(": ", 1)[0].split("[", 1)[0]  # mavlink.gcs[0] is mavlink.gcs's
    files = {f for k, f in by.items() if k == where or k.startswith(where + ".") or where.startswith(k + ".")}
    return f"{' or '.join(sorted(files)) if files else default}: {error}"


def load_app_config(path=None) -> AppConfig:
    """The configuration from the shipped defaults and ``path``: one file, or several merged in
    order (a vehicle file's settings, then a tuned parameter file, ...); an error names the file
    that set the value it is about."""
    paths = [] if path is None else [path] if isinstance(path, (str, Path)) else list(path)
    tree, by = read_config_files(paths)
    src = " + ".join(map(str, paths)) if paths else str(config_file("autopilot.yaml"))
    base_dir = Path(paths[0]).resolve().parent if paths else Path.cwd()
    try:
        f = convert(tree, AppFile, "")
        params = params_from_mapping(f.params or {}, Params(), "params")
    except ConfigError as exc:
        raise ConfigError(_blame(str(exc), by, str(config_file("autopilot.yaml")))) from None
    nav = f.navigation or NavigationSection()
    sensors = _navigation(nav, src)
    if (
        paths
        and nav.source == "sensors"
        and sensors.initial_sigma_m == 0
        and not any(k.startswith("origin.") for k in by)
    ):
        raise ConfigError(
            f"{src}: origin: required with navigation.estimator.initial_sigma_m 0, which says the vehicle starts "
            "exactly there (give origin: {lat: ..., lon: ...}, or a large initial_sigma_m to wait for a GPS fix)"
        )
    mav = f.mavlink
    gcs = [mav.gcs] if isinstance(mav.gcs, str) else list(mav.gcs or [])
    for u in (*gcs, mav.nav):
        LinkSpec.parse(u)
    can = f.can
    codec_part = {k: v for k, v in tree["can"].items() if k not in ("interface", "channel", "options")}
    return AppConfig(
        sysid=mav.sysid,
        compid=mav.compid,
        gcs=tuple(gcs),
        nav=mav.nav,
        nav_source=nav.source,
        sensors=sensors,
        nav_time=NavTimeSettings(nav.time, nav.timesync_max_rtt_ms * 1e-3),
        signing_key=mav.signing_key,
        origin=Home(f.origin.lat, f.origin.lon, f.origin.alt),
        can=codec_part,
        can_interface=can.interface,
        can_channel=can.channel,
        can_options=can.options or {},
        rate_hz=f.loop.rate_hz,
        rt_priority=f.loop.rt_priority,
        manual_timeout_s=f.manual.timeout_s,
        log_dir=Path(f.logs.dir),
        control_log_max_mb=f.logs.control_max_mb,
        tlog_max_mb=f.logs.tlog_max_mb,
        log_keep=f.logs.keep,
        state_dir=Path(f.state_dir or "state"),
        params=params,
        source=src,
        base_dir=base_dir,
        hull=_hull(f.vehicle, base_dir, src),
        depth=_depth(nav.depth),
        set_by=tuple(sorted(by.items())),
    )


def _depth(d: DepthSection | None) -> DepthSettings:
    d = d or DepthSection()
    return DepthSettings(d.source, d.instance, d.i2c_bus, d.osr, d.calibration_s)


def _hull(vehicle, base_dir: Path, src: str) -> Hull:
    """``vehicle: FILE``: a vehicle file (config/vehicle/, or uuv-identify's) whose ``hull:`` is the
    autopilot's model; none: the MkII's Table 1."""
    if vehicle is None:
        return Hull()
    if not isinstance(vehicle, str):
        raise ConfigError(f"{src}: vehicle: expected the path of a vehicle file")
    try:
        return load_vehicle_file(vehicle, base_dir).hull
    except ConfigError as exc:
        raise ConfigError(f"{src}: vehicle: {exc}") from None


def with_overrides(cfg: AppConfig, **kw: Any) -> AppConfig:
    from dataclasses import replace

    return replace(cfg, **{k: v for k, v in kw.items() if v is not None})
