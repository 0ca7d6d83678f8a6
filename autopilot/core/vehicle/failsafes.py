"""The failsafes as one table: what each watches, how long, what it does, in which modes. Pure.

Each control tick, armed, :meth:`Failsafes.evaluate` walks :data:`TABLE` in order. A row whose
condition holds starts (reported once, :class:`~autopilot.core.vehicle.events.Event` FAILSAFE) and
takes its action; when the condition ends it clears (reported once). Disarmed, every failsafe
in force clears. The table is also the documentation: :func:`failsafe_table` writes the
failsafe section of docs/vehicle.md (``python -m autopilot.reference failsafes``), and a test
keeps the two equal.

Actions (:class:`Action`): REPORT (say so, change nothing), CRAB (report; the mission goes on
and the pilot's LOS learns the crab angle from the cross-track error: core.pilot), HOLD,
LOITER, RTL (HOLD where there is no home), DISARM. A row's mode action takes effect only in
the modes it lists for that action (``acts_in``; any mode when it lists none); the vehicle
changes mode as ArduPilot's failsafes do, with the failsafe as the cause
(core.vehicle.vehicle_state.VehicleState.fall_back). Some rows also stop the horizontal thrusters every tick they
hold; the depth loop goes on (the vertical plane needs no navigation), and DISARM stops all.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import Enum

from autopilot.core.vehicle.battery import BatteryLevel
from autopilot.core.vehicle.events import Cause, Event, Kind
from autopilot.core.vehicle.modes import Mode


class Failsafe(Enum):
    """A failsafe; the value is its short name (the log's, "Failsafe cleared: <name>")."""

    ESC = "esc"
    NAV = "nav"
    CONTROLLER = "controller"
    OVERRUN = "overrun"
    BATTERY_LOW = "battery_low"
    BATTERY_CRITICAL = "battery_critical"
    FENCE = "fence"
    VELOCITY = "velocity"
    POSITION = "position"
    GCS = "gcs"
    DEPTH = "depth"
    DEPTH_LIMIT = "depth_limit"
    DEPTH_ERROR = "depth_error"
    ALTITUDE = "altitude"

    @property
    def label(self) -> str:
        """How a mode change it made names it ("Mode HOLD: <label> failsafe")."""
        return _LABELS[self]

    @property
    def mode_reason(self) -> int:
        """ArduPilot's ModeReason (AP_Vehicle/ModeReason.h) for a mode change it made: the log's MODE.Rsn."""
        return _MODE_REASONS.get(self, 25)  # FAILSAFE, ArduPilot's general one


_LABELS = {
    Failsafe.ESC: "ESC",
    Failsafe.NAV: "navigation",
    Failsafe.CONTROLLER: "controller",
    Failsafe.OVERRUN: "loop overrun",
    Failsafe.BATTERY_LOW: "battery low",
    Failsafe.BATTERY_CRITICAL: "battery critical",
    Failsafe.FENCE: "geofence",
    Failsafe.VELOCITY: "bottom lock",
    Failsafe.POSITION: "position uncertainty",
    Failsafe.GCS: "GCS",
    Failsafe.DEPTH: "depth sensor",
    Failsafe.DEPTH_LIMIT: "maximum depth",
    Failsafe.DEPTH_ERROR: "depth error",
    Failsafe.ALTITUDE: "minimum altitude",
}
_MODE_REASONS = {  # BATTERY_FAILSAFE 4, GCS_FAILSAFE 5, EKF_FAILSAFE 6 (the navigation), FENCE_BREACHED 10
    Failsafe.BATTERY_LOW: 4,
    Failsafe.BATTERY_CRITICAL: 4,
    Failsafe.GCS: 5,
    Failsafe.NAV: 6,
    Failsafe.VELOCITY: 6,
    Failsafe.POSITION: 6,
    Failsafe.FENCE: 10,
}


class Action(Enum):
    REPORT = "report"
    CRAB = "crab"
    HOLD = "hold"
    LOITER = "loiter"
    RTL = "rtl"
    SURFACE = "surface"
    DISARM = "disarm"

    @classmethod
    def of(cls, choice: str) -> Action:
        """A failsafe action parameter's choice (FS_GCS_ACT continue, BATT_FS_*_ACT none, ...)."""
        return cls.REPORT if choice in ("continue", "none") else cls(choice)


@dataclass(frozen=True)
class FailsafeInputs:
    nav_fresh: bool
    thrusters_ok: bool
    thrusters_reason: str = ""
    gcs_age_s: float | None = None  # None: no GCS seen yet
    overruns_in_a_row: int = 0
    controller_ok: bool = True
    home_set: bool = False
    battery: BatteryLevel = BatteryLevel.UNKNOWN
    fence_breached: bool = False
    velocity_lost_s: float = 0.0  # how long velocity over ground has not been measured (BottomLockTimer)
    position_sigma_m: float = math.nan  # the onboard estimator's position uncertainty (NaN: not reported)
    depth_stale: bool = False  # a depth is held below the surface and the sensor's depth is stale
    depth_m: float = math.nan  # the last fresh depth (m)
    depth_error_s: float = 0.0  # how long the depth has been FS_DEPTH_ERR from its reference
    altitude_m: float = math.nan  # the DVL's altitude over the seabed, below the surface (NaN: none)


@dataclass(frozen=True)
class FailsafeSettings:
    """The failsafe parameters, as set (the action choices as the parameters spell them)."""

    gcs_timeout_s: float = 5.0
    gcs_action: str = "hold"  # continue | hold | rtl
    overrun_burst: int = 5
    battery_low_action: str = "none"  # none | rtl | hold
    battery_critical_action: str = "hold"
    fence_action: str = "rtl"  # report | rtl | hold | loiter
    velocity_timeout_s: float = 2.0
    velocity_action: str = "crab"  # crab | hold | loiter
    position_limit_m: float = 20.0  # FS_POS_SIGMA (0: no limit)
    position_action: str = "hold"  # report | hold
    depth_action: str = "surface"  # surface | hold
    max_depth_m: float = 50.0  # DEPTH_MAX
    depth_error_s: float = 10.0  # FS_DEPTH_ERR_T (the error's size is the depth keeping's: FS_DEPTH_ERR)
    depth_error_on: bool = True  # FS_DEPTH_ERR > 0
    min_altitude_m: float = 1.0  # FS_ALT_MIN (0: off)

    @classmethod
    def from_params(cls, p) -> FailsafeSettings:
        return cls(
            p["FS_GCS_TOUT"],
            p.choice("FS_GCS_ACT"),
            int(p["FS_OVR_BURST"]),
            p.choice("BATT_FS_LOW_ACT"),
            p.choice("BATT_FS_CRT_ACT"),
            p.choice("FENCE_ACTION"),
            p["FS_DVL_TOUT"],
            p.choice("FS_DVL_ACT"),
            p["FS_POS_SIGMA"],
            p.choice("FS_POS_ACT"),
            p.choice("FS_DEPTH_ACT"),
            p["DEPTH_MAX"],
            p["FS_DEPTH_ERR_T"],
            p["FS_DEPTH_ERR"] > 0.0,
            p["FS_ALT_MIN"],
        )

    def position_uncertain(self, sigma_m: float) -> bool:
        """The position is known worse than FS_POS_SIGMA (NaN, not reported: never)."""
        return self.position_limit_m > 0 and sigma_m > self.position_limit_m


ROUTE_MODES = frozenset({Mode.AUTO, Mode.GUIDED, Mode.RTL})  # steer along a route (need a velocity)
# the modes a depth failsafe takes the vehicle out of: those holding a depth below the surface
# (RTL and SURFACE climb already; SYSID ends itself on any failsafe)
DEPTH_MODES = frozenset({Mode.ALT_HOLD, Mode.HOLD, Mode.LOITER, Mode.AUTO, Mode.GUIDED})


@dataclass(frozen=True)
class Row:
    failsafe: Failsafe
    condition: str  # in words, for the documentation
    timer: str  # the parameter that times it (where it is timed)
    action_param: str  # the parameter choosing the action ("" when fixed)
    on: Callable[[FailsafeInputs, FailsafeSettings], bool]
    action: Callable[[FailsafeSettings], Action]
    says: Callable[[FailsafeInputs, FailsafeSettings], str]  # the FAILSAFE event's detail
    actions: tuple[Action, ...]  # what the action parameter can choose (the fixed action alone)
    acts_in: Mapping[Action, frozenset] = field(default_factory=dict)  # action -> modes (none listed: any)
    stops_thrusters: bool | frozenset = False  # zero thrust every tick the condition holds (or: with these actions)
    clears: str = "when the condition ends"


def _position_says(f: FailsafeInputs, s: FailsafeSettings) -> str:
    what = "flying on by dead reckoning" if Action.of(s.position_action) is Action.REPORT else "thrusters stopped"
    return f"position uncertain, sigma {f.position_sigma_m:.1f} m above FS_POS_SIGMA {s.position_limit_m:g} m, {what}"


def _velocity_says(f: FailsafeInputs, s: FailsafeSettings) -> str:
    act = s.velocity_action
    what = "learning the crab angle from the cross-track error" if act == "crab" else f"action {act}"
    return f"bottom lock lost for {s.velocity_timeout_s:g} s, {what}"


TABLE: tuple[Row, ...] = (
    Row(
        Failsafe.ESC,
        "an ESC's status missing or a CAN bus fault",
        "FS_ESC_TOUT (the thruster driver)",
        "",
        lambda f, s: not f.thrusters_ok,
        lambda s: Action.DISARM,
        lambda f, s: f"{f.thrusters_reason or 'ESC fault'}: disarming",
        (Action.DISARM,),
        stops_thrusters=True,
        clears="on disarming",
    ),
    Row(
        Failsafe.NAV,
        "navigation stale (no heading: the AHRS, or ODOMETRY, not heard within FS_NAV_TOUT)",
        "FS_NAV_TOUT (the nav source)",
        "",
        lambda f, s: not f.nav_fresh,
        lambda s: Action.HOLD,
        lambda f, s: "navigation stale, thrusters stopped",
        (Action.HOLD,),
        stops_thrusters=True,
        clears="when navigation is fresh again (the mode stays HOLD)",
    ),
    Row(
        Failsafe.CONTROLLER,
        "the controller's output not finite on the tick before",
        "-",
        "",
        lambda f, s: not f.controller_ok,
        lambda s: Action.HOLD,
        lambda f, s: "controller output not finite, thrusters stopped",
        (Action.HOLD,),
        stops_thrusters=True,
    ),
    Row(
        Failsafe.OVERRUN,
        "FS_OVR_BURST control loop overruns in a row (0: off)",
        "FS_OVR_BURST (ticks)",
        "",
        lambda f, s: s.overrun_burst > 0 and f.overruns_in_a_row >= s.overrun_burst,
        lambda s: Action.HOLD,
        lambda f, s: f"{f.overruns_in_a_row} loop overruns in a row",
        (Action.HOLD,),
    ),
    Row(
        Failsafe.BATTERY_LOW,
        "battery low (core.vehicle.battery)",
        "BATT_LOW_TIMER",
        "BATT_FS_LOW_ACT",
        lambda f, s: f.battery >= BatteryLevel.LOW,
        lambda s: Action.of(s.battery_low_action),
        lambda f, s: f"battery low, action {s.battery_low_action}",
        (Action.REPORT, Action.RTL, Action.HOLD),
    ),
    Row(
        Failsafe.BATTERY_CRITICAL,
        "battery critical (core.vehicle.battery)",
        "BATT_LOW_TIMER",
        "BATT_FS_CRT_ACT",
        lambda f, s: f.battery >= BatteryLevel.CRITICAL,
        lambda s: Action.of(s.battery_critical_action),
        lambda f, s: f"battery critical, action {s.battery_critical_action}",
        (Action.REPORT, Action.RTL, Action.HOLD),
    ),
    Row(
        Failsafe.FENCE,
        "outside the geofence (FENCE_ENABLE, core.mission.geofence)",
        "-",
        "FENCE_ACTION",
        lambda f, s: f.fence_breached,
        lambda s: Action.of(s.fence_action),
        lambda f, s: f"outside the geofence, action {s.fence_action}",
        (Action.REPORT, Action.RTL, Action.HOLD, Action.LOITER),
    ),
    Row(
        Failsafe.VELOCITY,
        "velocity over ground not measured (a DVL without bottom lock), navigation fresh",
        "FS_DVL_TOUT (BottomLockTimer)",
        "FS_DVL_ACT",
        lambda f, s: f.nav_fresh and f.velocity_lost_s > s.velocity_timeout_s,
        lambda s: Action.of(s.velocity_action),
        _velocity_says,
        (Action.CRAB, Action.HOLD, Action.LOITER),
        acts_in={Action.HOLD: ROUTE_MODES, Action.LOITER: ROUTE_MODES},
    ),
    Row(
        Failsafe.POSITION,
        "the onboard estimator's position uncertainty above FS_POS_SIGMA, navigation fresh",
        "- (the estimator's sigma)",
        "FS_POS_ACT",
        lambda f, s: f.nav_fresh and s.position_uncertain(f.position_sigma_m),
        lambda s: Action.of(s.position_action),
        _position_says,
        (Action.REPORT, Action.HOLD),
        stops_thrusters=frozenset({Action.HOLD}),
        clears="when the uncertainty is within FS_POS_SIGMA again (a fix; the mode stays HOLD)",
    ),
    Row(
        Failsafe.GCS,
        "no GCS heartbeat, once a GCS has been seen",
        "FS_GCS_TOUT",
        "FS_GCS_ACT",
        lambda f, s: f.gcs_age_s is not None and f.gcs_age_s > s.gcs_timeout_s,
        lambda s: Action.of(s.gcs_action),
        lambda f, s: f"no GCS heartbeat for {s.gcs_timeout_s:g} s, action {s.gcs_action}",
        (Action.REPORT, Action.HOLD, Action.RTL),
        acts_in={Action.HOLD: frozenset({Mode.AUTO, Mode.GUIDED, Mode.MANUAL})},
    ),
    Row(
        Failsafe.DEPTH,
        "the depth stale (FS_DEPTH_TOUT) in a mode that holds one, the vehicle last known below the surface",
        "FS_DEPTH_TOUT",
        "FS_DEPTH_ACT",
        lambda f, s: f.depth_stale,
        lambda s: Action(s.depth_action),
        lambda f, s: f"depth not measured (last {f.depth_m:.1f} m), action {s.depth_action}",
        (Action.SURFACE, Action.HOLD),
        acts_in={Action.HOLD: DEPTH_MODES, Action.SURFACE: DEPTH_MODES},
        clears="when the depth is measured again (the mode stays)",
    ),
    Row(
        Failsafe.DEPTH_LIMIT,
        "deeper than DEPTH_MAX",
        "-",
        "",
        lambda f, s: f.depth_m > s.max_depth_m,
        lambda s: Action.SURFACE,
        lambda f, s: f"depth {f.depth_m:.1f} m beyond DEPTH_MAX {s.max_depth_m:g} m, surfacing",
        (Action.SURFACE,),
        acts_in={Action.SURFACE: DEPTH_MODES | {Mode.MANUAL}},
    ),
    Row(
        Failsafe.DEPTH_ERROR,
        "the depth more than FS_DEPTH_ERR from the depth loop's reference (0: off)",
        "FS_DEPTH_ERR_T",
        "",
        lambda f, s: s.depth_error_on and f.depth_error_s > s.depth_error_s,
        lambda s: Action.SURFACE,
        lambda f, s: f"depth off its reference for {s.depth_error_s:g} s, surfacing",
        (Action.SURFACE,),
        acts_in={Action.SURFACE: DEPTH_MODES},
    ),
    Row(
        Failsafe.ALTITUDE,
        "the DVL's altitude over the seabed below FS_ALT_MIN, below the surface (0: off)",
        "- (the DVL's report)",
        "",
        lambda f, s: s.min_altitude_m > 0 and f.altitude_m < s.min_altitude_m,
        lambda s: Action.SURFACE,
        lambda f, s: f"{f.altitude_m:.1f} m over the seabed, below FS_ALT_MIN {s.min_altitude_m:g} m: surfacing",
        (Action.SURFACE,),
        acts_in={Action.SURFACE: DEPTH_MODES | {Mode.MANUAL}},
    ),
)

_TARGET = {Action.HOLD: Mode.HOLD, Action.LOITER: Mode.LOITER, Action.RTL: Mode.RTL, Action.SURFACE: Mode.SURFACE}


class Failsafes:
    """The failsafes in force and what they ask of this tick."""

    def __init__(self, table: tuple[Row, ...] = TABLE):
        self.table = table
        self.active: set[Failsafe] = set()
        self.stop_thrusters = False  # this tick: zero thrust whatever the mode says

    def evaluate(self, vehicle, f: FailsafeInputs, s: FailsafeSettings) -> list[Event]:
        """One tick's evaluation against ``vehicle`` (core.vehicle.vehicle_state.VehicleState); returns its events."""
        out: list[Event] = []
        self.stop_thrusters = False
        if not vehicle.armed:
            for fs in sorted(self.active, key=lambda x: x.value):
                out.append(self._cleared(vehicle, fs))
            return out
        for row in self.table:
            on = row.on(f, s)
            fs = row.failsafe
            if not on:
                if fs in self.active:
                    out.append(self._cleared(vehicle, fs))
                continue
            action = row.action(s)
            stops = row.stops_thrusters
            self.stop_thrusters |= stops if isinstance(stops, bool) else action in stops
            if fs not in self.active:
                self.active.add(fs)
                out.append(Event(Kind.FAILSAFE, vehicle.armed, vehicle.mode, Cause.FAILSAFE, fs, row.says(f, s)))
                out += self._act(vehicle, row, action, f.home_set)
            if action is Action.DISARM:
                out += vehicle.disarm(failsafe=fs)
                return out  # disarmed: nothing else this tick
        return out

    def _cleared(self, vehicle, fs: Failsafe) -> Event:
        self.active.discard(fs)
        return Event(Kind.FAILSAFE_CLEARED, vehicle.armed, vehicle.mode, Cause.FAILSAFE, fs)

    @staticmethod
    def _act(vehicle, row: Row, action: Action, home_set: bool) -> list[Event]:
        if action is Action.RTL and not home_set:
            action = Action.HOLD  # RTL needs a home
        target = _TARGET.get(action)
        modes = row.acts_in.get(action)
        if target is None or (modes is not None and vehicle.mode not in modes):
            return []
        return vehicle.fall_back(target, failsafe=row.failsafe)


def acting_in(mode: Mode) -> list[Failsafe]:
    """The failsafes whose action can take effect in ``mode`` (core.vehicle.modes reads this)."""

    def acts(r: Row, a: Action) -> bool:
        return (a in _TARGET or a is Action.DISARM) and mode in r.acts_in.get(a, (mode,))

    return [r.failsafe for r in TABLE if any(acts(r, a) for a in r.actions)]


def _thrusters(stops: bool | frozenset) -> str:
    if isinstance(stops, bool):
        return "horizontal stopped (the depth still held)" if stops else "as the mode says"
    return f"horizontal stopped with {', '.join(a.value for a in stops)}; else as the mode says"


def failsafe_table() -> str:
    """The failsafe section of docs/vehicle.md, made from :data:`TABLE`."""
    lines = [
        "| failsafe | when (armed) | timed by | action | acts in | thrusters | clears |",
        "|---|---|---|---|---|---|---|",
    ]
    from autopilot.config import PARAMS, Params

    defaults, choices = Params(), {p.name: p.choices for p in PARAMS}
    for r in TABLE:
        p = r.action_param
        action = (
            f"`{p}` ({', '.join(choices[p])}; default {defaults.choice(p)})"
            if p
            else ", ".join(a.value for a in r.actions)
        )
        acts = "; ".join(f"{a.value}: {', '.join(m.name for m in sorted(ms))}" for a, ms in r.acts_in.items())
        lines.append(
            f"| {r.failsafe.value} | {r.condition} | {r.timer} | {action} | {acts or 'any mode'} | "
            f"{_thrusters(r.stops_thrusters)} | {r.clears} |"
        )
    return "\n".join(lines) + "\n"
