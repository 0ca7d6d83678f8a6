"""Arming and modes: a state machine fed requests and health, returning refusals as text. Pure.

Modes carry ArduPilot Rover's custom_mode numbers and meanings (docs/mavlink.md says why: the
ground stations read a MAV_TYPE_SURFACE_BOAT's modes from Rover's table, and these are the
modes of an underactuated vehicle steering in the horizontal plane):

    MANUAL  0  surge and yaw from the sticks (MANUAL_CONTROL, RC_CHANNELS_OVERRIDE)
    HOLD    4  stop where it is: with HOLD_KEEP_POS = 1 (default) keep station at the point
               where HOLD began (as LOITER); 0: thrusters stopped, the vehicle drifts (Rover's Hold)
    LOITER  5  keep station at a point: approach it when pushed outside LOIT_RADIUS
    AUTO   10  follow the mission; then HOLD or LOITER (MIS_DONE_BEHAVE)
    RTL    11  a leg straight to home, then keep station there (still RTL, as Rover's boats)
    GUIDED 15  go to a DO_REPOSITION / SET_POSITION_TARGET point, then keep station there

Every transition is returned as a :class:`Transition` for STATUSTEXT and the log.

Failsafes (:meth:`Vehicle.failsafes`, every control tick, armed only):
- navigation stale (FS_NAV_TOUT): thrusters stop at once (``stop_thrusters``) and the mode
  falls back to HOLD: the mission does not resume by itself when navigation returns;
- ESC status lost or a CAN bus fault (FS_ESC_TOUT): disarm;
- GCS heartbeat lost (FS_GCS_TOUT, only once a GCS has been seen): FS_GCS_ACT -- continue
  (report only), HOLD, or RTL (HOLD if there is no home);
- FS_OVR_BURST consecutive loop overruns: HOLD;
- battery low / critical (core.battery): BATT_FS_LOW_ACT / BATT_FS_CRT_ACT -- none (report
  only), RTL (HOLD if there is no home), HOLD;
- outside the geofence (core.geofence, FENCE_ENABLE): FENCE_ACTION -- report, RTL (HOLD if there
  is no home), HOLD, LOITER;
- non-finite controller output: HOLD and report.
- velocity over ground not measured (a DVL without bottom lock) for FS_DVL_TOUT: FS_DVL_ACT --
  crab (report; the mission goes on and the pilot's LOS learns the crab angle from the
  cross-track error, core.pilot), HOLD or LOITER (both keep station by position alone).
Each failsafe reports once when it starts and once when it clears.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from .battery import BatteryLevel


class Mode(IntEnum):
    MANUAL = 0
    HOLD = 4
    LOITER = 5
    AUTO = 10
    RTL = 11
    GUIDED = 15


NAV_MODES = frozenset({Mode.AUTO, Mode.GUIDED, Mode.RTL, Mode.LOITER})  # need a position to steer by


@dataclass(frozen=True)
class Health:
    """What the pre-arm and mode checks look at (filled by the runtime)."""

    nav_fresh: bool = False
    thrusters_ok: bool = False
    mission_ready: bool = False  # the mission has at least one waypoint
    home_set: bool = False
    inside_fence: bool = True  # the vehicle is inside the geofence (or none is enabled)


@dataclass(frozen=True)
class Transition:
    text: str
    armed: bool
    mode: Mode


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
    velocity_lost_s: float = 0.0  # how long velocity over ground has not been measured (bottom lock)


@dataclass(frozen=True)
class FailsafeSettings:
    gcs_timeout_s: float = 5.0
    gcs_action: str = "hold"  # continue | hold | rtl
    overrun_burst: int = 5
    battery_low_action: str = "none"  # none | rtl | hold
    battery_critical_action: str = "hold"
    fence_action: str = "rtl"  # report | rtl | hold | loiter
    velocity_timeout_s: float = 2.0
    velocity_action: str = "crab"  # crab | hold | loiter

    @classmethod
    def from_params(cls, p) -> "FailsafeSettings":
        return cls(p["FS_GCS_TOUT"], p.choice("FS_GCS_ACT"), int(p["FS_OVR_BURST"]), p.choice("BATT_FS_LOW_ACT"),
                   p.choice("BATT_FS_CRT_ACT"), p.choice("FENCE_ACTION"), p["FS_DVL_TOUT"], p.choice("FS_DVL_ACT"))


class Vehicle:
    def __init__(self, mode: Mode = Mode.HOLD):
        self.armed = False
        self.mode = mode
        self.active: set[str] = set()  # failsafes in force
        self.stop_thrusters = False  # this tick: zero thrust whatever the mode says

    def failsafes(self, f: FailsafeInputs, s: FailsafeSettings) -> list[Transition]:
        out: list[Transition] = []
        self.stop_thrusters = False

        def edge(name: str, on: bool, text: str) -> bool:
            if on and name not in self.active:
                self.active.add(name)
                out.append(self._moved(f"Failsafe: {text}"))
                return True
            if not on and name in self.active:
                self.active.discard(name)
                out.append(self._moved(f"Failsafe cleared: {name}"))
            return False

        if not self.armed:
            for name in sorted(self.active):
                edge(name, False, "")
            return out
        if not f.thrusters_ok:
            edge("esc", True, f"{f.thrusters_reason or 'ESC fault'}: disarming")
            out += self.disarm("ESC failsafe")
            self.stop_thrusters = True
            return out
        edge("esc", False, "")
        if edge("nav", not f.nav_fresh, "navigation stale, thrusters stopped"):
            out += self.fall_back(Mode.HOLD, "navigation failsafe")
        if not f.nav_fresh:
            self.stop_thrusters = True
        if edge("controller", not f.controller_ok, "controller output not finite, thrusters stopped"):
            out += self.fall_back(Mode.HOLD, "controller failsafe")
        if not f.controller_ok:
            self.stop_thrusters = True
        burst = s.overrun_burst > 0 and f.overruns_in_a_row >= s.overrun_burst
        if edge("overrun", burst, f"{f.overruns_in_a_row} loop overruns in a row"):
            out += self.fall_back(Mode.HOLD, "loop overrun failsafe")
        for name, level, action in (("battery low", BatteryLevel.LOW, s.battery_low_action),
                                    ("battery critical", BatteryLevel.CRITICAL, s.battery_critical_action)):
            if edge(name.replace(" ", "_"), f.battery >= level, f"{name}, action {action}"):
                out += self._safe_action(action, f.home_set, name)
        if edge("fence", f.fence_breached, f"outside the geofence, action {s.fence_action}"):
            if s.fence_action == "loiter":
                out += self.fall_back(Mode.LOITER, "geofence failsafe")
            elif s.fence_action != "report":
                out += self._safe_action(s.fence_action, f.home_set, "geofence")
        lost = f.nav_fresh and f.velocity_lost_s > s.velocity_timeout_s
        act = s.velocity_action
        what = "learning the crab angle from the cross-track error" if act == "crab" else f"action {act}"
        if edge("velocity", lost, f"bottom lock lost for {s.velocity_timeout_s:g} s, {what}"):
            if act in ("hold", "loiter") and self.mode in (Mode.AUTO, Mode.GUIDED, Mode.RTL):
                out += self.fall_back(Mode.HOLD if act == "hold" else Mode.LOITER, "bottom lock failsafe")
        gcs_lost = f.gcs_age_s is not None and f.gcs_age_s > s.gcs_timeout_s
        if edge("gcs", gcs_lost, f"no GCS heartbeat for {s.gcs_timeout_s:g} s, action {s.gcs_action}"):
            if s.gcs_action == "rtl" and f.home_set:
                out += self.fall_back(Mode.RTL, "GCS failsafe")
            elif s.gcs_action in ("hold", "rtl") and self.mode in (Mode.AUTO, Mode.GUIDED, Mode.MANUAL):
                out += self.fall_back(Mode.HOLD, "GCS failsafe")
        return out

    def _safe_action(self, action: str, home_set: bool, name: str) -> list[Transition]:
        """RTL (HOLD without a home) or HOLD, on behalf of failsafe ``name``."""
        if action == "rtl" and home_set:
            return self.fall_back(Mode.RTL, f"{name} failsafe")
        if action in ("rtl", "hold"):
            return self.fall_back(Mode.HOLD, f"{name} failsafe")
        return []

    def _moved(self, text: str) -> Transition:
        return Transition(text, self.armed, self.mode)

    def pre_arm_failure(self, health: Health) -> str | None:
        if not health.nav_fresh:
            return "navigation not fresh"
        if not health.thrusters_ok:
            return "thrusters not answering"
        if self.mode is Mode.AUTO and not health.mission_ready:
            return "no mission with a waypoint for AUTO"
        if self.mode is Mode.RTL and not health.home_set:
            return "no home position for RTL"
        if not health.inside_fence:
            return "outside the geofence"
        return None

    def arm(self, health: Health, force: bool = False) -> tuple[str | None, list[Transition]]:
        """Arm if the checks pass (``force`` skips them); returns (refusal or None, transitions)."""
        if self.armed:
            return None, []
        why = None if force else self.pre_arm_failure(health)
        if why:
            return f"Arm refused: {why}", []
        self.armed = True
        return None, [self._moved(f"Armed in {self.mode.name}" + (" (forced)" if force else ""))]

    def disarm(self, reason: str = "") -> list[Transition]:
        if not self.armed:
            return []
        self.armed = False
        return [self._moved("Disarmed" + (f": {reason}" if reason else ""))]

    def set_mode(self, mode: Mode, health: Health) -> tuple[str | None, list[Transition]]:
        if mode is self.mode:
            return None, []
        if mode is Mode.AUTO and not health.mission_ready:
            return "AUTO refused: no mission with a waypoint", []
        if mode is Mode.RTL and not health.home_set:
            return "RTL refused: no home position", []
        if mode in NAV_MODES and not health.nav_fresh:
            return f"{mode.name} refused: navigation not fresh", []
        self.mode = mode
        return None, [self._moved(f"Mode {mode.name}")]

    def fall_back(self, mode: Mode, reason: str) -> list[Transition]:
        """A change the vehicle makes itself (mission complete, failsafe): never refused."""
        if mode is self.mode:
            return []
        self.mode = mode
        return [self._moved(f"Mode {mode.name}: {reason}")]
