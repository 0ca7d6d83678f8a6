"""Arming and the mode: the state a GCS commands and the failsafes change, returning events. Pure.

What each mode requires and does is its class's (core.vehicle.modes); what each failsafe watches and
does is its row's (core.vehicle.failsafes). This is the state machine between them: arm (the pre-arm
checks, refusals as text), disarm, set_mode (a GCS's request, checked against the mode's
requirements) and fall_back (a change the vehicle makes itself: mission complete, a failsafe;
never refused). Every change is returned as an :class:`~autopilot.core.vehicle.events.Event` and told
to the :attr:`VehicleState.listener` (the vehicle's behaviour, which runs the modes' exit and enter
at once).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from autopilot.core.vehicle.arming import Check, DeviceStatus, Failure, device_failures, enabled
from autopilot.core.vehicle.events import Cause, Event, Kind
from autopilot.core.vehicle.modes import MODES, Mode


@dataclass(frozen=True)
class Health:
    """What the pre-arm and mode checks look at (filled by the runtime)."""

    nav_fresh: bool = False
    thrusters_ok: bool = False
    mission_ready: bool = False  # the mission has at least one waypoint
    home_set: bool = False
    inside_fence: bool = True  # the vehicle is inside the geofence (or none is enabled)
    position_known: bool = True  # the onboard estimator's uncertainty within FS_POS_SIGMA (or not reported)
    depth_ok: bool = False  # a depth measured within FS_DEPTH_TOUT
    mission_depth: bool = False  # the mission asks for a depth somewhere
    thrusters_why: str = ""  # why the ESCs are not answering
    arming_check: int = int(Check.ALL)  # ARMING_CHECK: the checks run (core.vehicle.arming)
    battery: str | None = None  # why the battery monitor forbids arming (None: fine, or no monitor)
    log_failure: str = ""  # why the log cannot be written ("": it can)
    parameters: str = ""  # what parameters disagree ("": none)
    devices: tuple[DeviceStatus, ...] = ()  # every configured device's health


class VehicleListener(Protocol):
    def mode_changed(self, old: Mode, new: Mode, cause: Cause | None = None) -> None: ...

    def disarmed(self) -> None: ...


class VehicleState:
    def __init__(self, mode: Mode = Mode.HOLD):
        self.armed = False
        self.mode = mode
        self.listener: VehicleListener | None = None
        self.locked = ""  # why the vehicle may not arm nor turn a thruster at all (a bring-up check runs)

    def _event(self, kind: Kind, cause: Cause | None = None, failsafe=None) -> Event:
        return Event(kind, self.armed, self.mode, cause, failsafe)

    def pre_arm_failures(self, health: Health) -> list[Failure]:
        """Every check failing now, in the order they are run (core.vehicle.arming)."""
        mask, out = health.arming_check, []

        def check(bit: Check, bad: bool, reason: str) -> None:
            if bad and enabled(mask, bit):
                out.append(Failure(bit, reason))

        check(Check.INS, not health.nav_fresh, "Navigation not fresh")
        uncertain = health.nav_fresh and not health.position_known
        check(Check.INS, uncertain, "Position uncertain (sigma above FS_POS_SIGMA)")
        check(Check.ESC, not health.thrusters_ok, f"ESCs not answering: {health.thrusters_why or 'no status'}")
        out += device_failures(health.devices, mask)
        check(Check.BATTERY, health.battery is not None, health.battery or "")
        check(Check.LOGGING, bool(health.log_failure), f"Logging failed: {health.log_failure}")
        check(Check.PARAMETERS, bool(health.parameters), f"Parameters: {health.parameters}")
        why = MODES[self.mode].pre_arm_failure(health)
        if why:
            out.append(Failure(None, why[0].upper() + why[1:]))
        if not health.inside_fence:
            out.append(Failure(None, "Outside the geofence"))
        return out

    def pre_arm_failure(self, health: Health) -> str | None:
        """The first failing check's reason, or None: the vehicle may arm."""
        failures = self.pre_arm_failures(health)
        return failures[0].reason if failures else None

    def arm(self, health: Health, force: bool = False) -> tuple[str | None, list[Event]]:
        """Arm if the checks pass (``force`` skips them); returns (refusal or None, events)."""
        if self.armed:
            return None, []
        if self.locked:
            return f"Arm: {self.locked}", []
        why = None if force else self.pre_arm_failure(health)
        if why:
            return f"Arm: {why}", []
        self.armed = True
        return None, [self._event(Kind.ARMED, Cause.FORCED if force else None)]

    def disarm(self, cause: Cause | None = None, failsafe=None) -> list[Event]:
        if not self.armed:
            return []
        self.armed = False
        if self.listener is not None:
            self.listener.disarmed()
        return [self._event(Kind.DISARMED, Cause.FAILSAFE if failsafe is not None else cause, failsafe)]

    def set_mode(self, mode: Mode, health: Health) -> tuple[str | None, list[Event]]:
        """A GCS's request: refused (text) when the mode's requirements are not met."""
        if mode is self.mode:
            return None, []
        why = MODES[mode].refusal(health)
        if why:
            return f"{mode.name} refused: {why}", []
        self._change(mode)
        return None, [self._event(Kind.MODE)]

    def fall_back(self, mode: Mode, cause: Cause | None = None, failsafe=None) -> list[Event]:
        """A change the vehicle makes itself (mission complete, a failsafe): never refused."""
        if mode is self.mode:
            return []
        cause = Cause.FAILSAFE if failsafe is not None else cause
        self._change(mode, cause)
        return [self._event(Kind.MODE, cause, failsafe)]

    def _change(self, mode: Mode, cause: Cause | None = None) -> None:
        old, self.mode = self.mode, mode
        if self.listener is not None:
            self.listener.mode_changed(old, mode, cause)
