"""What the GCS side asks of the vehicle, as plain records. Pure.

The MAVLink layer (autopilot.protocol) decodes messages and commands into these; the vehicle's
behaviour (autopilot.core.vehicle.behaviour) acts on them at its next tick. Defined in the core so the
core never imports the protocol that produces them.
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.config import Params
from autopilot.core.geometry.geo import Home
from autopilot.core.mission.items import Mission


@dataclass(frozen=True)
class ParamsChanged:
    """A parameter set was accepted (``name``: the one that changed)."""

    params: Params
    name: str


@dataclass(frozen=True)
class MissionReplaced:
    """A new mission was accepted (uploaded or cleared) and is now the store's."""

    mission: Mission
    source: object  # the protocol's Peer that sent it


@dataclass(frozen=True)
class CurrentItemSet:
    """The next run starts at item ``index`` (index into mission.items)."""

    index: int


@dataclass(frozen=True)
class MissionStart:
    """Run the mission from item ``first_index`` (MAV_CMD_MISSION_START with a first item);
    None: start or resume from the current item (AUTO selected, MISSION_START 0 0)."""

    first_index: int | None = None


@dataclass(frozen=True)
class GuidedTarget:
    """GUIDED: go to (north, east) m from the origin (MAV_CMD_DO_REPOSITION)."""

    north_m: float
    east_m: float
    speed_ms: float  # <= 0: the cruise speed
    depth_m: float | None = None  # the depth to go at (m, down); None: keep the depth


@dataclass(frozen=True)
class SpeedChange:
    speed_ms: float  # the new cruise speed (MAV_CMD_DO_CHANGE_SPEED), m/s


@dataclass(frozen=True)
class HomeSet:
    home: Home


@dataclass(frozen=True)
class ManualInput:
    """MANUAL_CONTROL sticks."""

    surge: float  # -1 .. 1 (x / 1000)
    yaw: float  # -1 .. 1 (r / 1000), positive to starboard
    time_s: float  # when it came, on the clock of whoever stamped it


@dataclass(frozen=True)
class MotorTest:
    """MAV_CMD_DO_MOTOR_TEST, disarmed: each thruster at a share of full thrust (-1 .. 1,
    positive forward) for ``duration_s`` (0 stops a test); already bounded by the endpoint."""

    port: float
    stbd: float
    duration_s: float
    vert: float = 0.0  # the vertical thruster's share (positive pushes down)
