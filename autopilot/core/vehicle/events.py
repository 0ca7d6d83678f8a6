"""What happens to the vehicle, as typed values: a kind, a cause, the state after. Pure.

An :class:`Event` is what the vehicle reports when it arms, disarms, changes mode, starts or
clears a failsafe, sets its home, reaches a GUIDED target or home, or ends a motor test. Its
STATUSTEXT is derived from it (:attr:`Event.text`), never the other way round: the tests, the
log and the SITL mission runner match kinds and causes, not wording. A ground station reads the
same facts from MAVLink's own fields (HEARTBEAT's mode and armed flag, MISSION_CURRENT's
mission_state, SYS_STATUS's health bits); the text is for the person watching.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from autopilot.core.vehicle.failsafes import Failsafe
    from autopilot.core.vehicle.modes import Mode


class Kind(Enum):
    ARMED = "armed"
    DISARMED = "disarmed"
    MODE = "mode"  # the mode changed (cause: who or what changed it; None: a GCS asked)
    FAILSAFE = "failsafe"  # a failsafe began (``failsafe`` says which, ``detail`` what it read)
    FAILSAFE_CLEARED = "failsafe cleared"
    HOME_SET = "home set"  # a mission's DO_SET_HOME took effect (``detail``: where, which item)
    ARRIVED = "arrived"  # RTL or GUIDED reached its point and keeps station there (cause says which)
    MOTOR_TEST_DONE = "motor test done"
    FIX_REFUSED = (
        "position fix refused"  # the estimator's innovation gate refused fixes (``detail``: how many, how far)
    )
    PRE_ARM = "pre-arm"  # a pre-arm check fails, told every 30 s while disarmed (``detail``: the reason)


CRITICAL, WARNING, NOTICE = 2, 4, 5  # MAVLink's MAV_SEVERITY of the texts


class Cause(Enum):
    """Why the vehicle did it itself (the value is the text's reason). A failsafe's cause is the
    :class:`~autopilot.core.vehicle.failsafes.Failsafe` in :attr:`Event.failsafe`."""

    COMMAND = "by command"  # a GCS's disarm command
    FORCED = "forced"  # armed past the pre-arm checks (param2 21196)
    FAILSAFE = "failsafe"
    MISSION_COMPLETE = "mission complete"
    MISSION_REPLACED = "mission replaced"
    NO_WAYPOINT = "no waypoint to follow"
    GUIDED_TARGET_REACHED = "guided target reached"
    HOME_REACHED = "home reached"
    SYSID_COMPLETE = "identification manoeuvre complete"
    SYSID_RADIUS = "identification manoeuvre left SID_RADIUS"
    SYSID_THRUSTERS = "identification manoeuvre stopped: the thrusters reversed more often than SID_REV_MAX"


@dataclass(frozen=True)
class Event:
    kind: Kind
    armed: bool  # the state after the event
    mode: Mode
    cause: Cause | None = None
    failsafe: Failsafe | None = None  # for FAILSAFE*, and a mode change or disarm a failsafe made
    detail: str = ""  # what the text says beyond kind and cause: a failsafe's reading, a position

    @property
    def severity(self) -> int:
        """The STATUSTEXT's MAV_SEVERITY: CRITICAL for a failing pre-arm check (as ArduPilot), WARNING
        when the navigation doubts itself, else NOTICE."""
        return {Kind.PRE_ARM: CRITICAL, Kind.FIX_REFUSED: WARNING}.get(self.kind, NOTICE)

    @property
    def reason(self) -> str:
        """The cause in words ("" when a GCS asked)."""
        if self.failsafe is not None and self.kind in (Kind.MODE, Kind.DISARMED):
            return f"{self.failsafe.label} failsafe"
        return self.cause.value if self.cause is not None else ""

    @property
    def mode_reason(self) -> int:
        """ArduPilot's ModeReason (AP_Vehicle/ModeReason.h) of a mode change: GCS_COMMAND 2 when a
        GCS asked, MISSION_END 8, the failsafe's own, else UNKNOWN 0. The DataFlash log's MODE.Rsn."""
        if self.failsafe is not None:
            return self.failsafe.mode_reason
        if self.cause is None:
            return 2
        return 8 if self.cause is Cause.MISSION_COMPLETE else 0

    @property
    def log_event(self) -> int | None:
        """ArduPilot's LogEvent id (AP_Logger.h) of this event, where it has one: ARMED 10,
        DISARMED 11, SET_HOME 25. The DataFlash log's EV.Id."""
        return {Kind.ARMED: 10, Kind.DISARMED: 11, Kind.HOME_SET: 25}.get(self.kind)

    @property
    def text(self) -> str:
        """The STATUSTEXT (and log line) for this event."""
        k, why = self.kind, self.reason
        if k is Kind.ARMED:
            return f"Armed in {self.mode.name}" + (" (forced)" if self.cause is Cause.FORCED else "")
        if k is Kind.DISARMED:
            return "Disarmed" + (f": {why}" if why else "")
        if k is Kind.MODE:
            return f"Mode {self.mode.name}" + (f": {why}" if why else "")
        if k is Kind.FAILSAFE:
            return f"Failsafe: {self.detail}"
        if k is Kind.FAILSAFE_CLEARED:
            return f"Failsafe cleared: {self.failsafe.value}"
        if k is Kind.HOME_SET:
            return f"Home set to {self.detail}"
        if k is Kind.ARRIVED:
            return f"{self.mode.name}: {why}, keeping station there"
        if k is Kind.FIX_REFUSED:
            return f"Fix refused: {self.detail}"
        if k is Kind.PRE_ARM:
            return f"PreArm: {self.detail}"
        return "Motor test finished"
