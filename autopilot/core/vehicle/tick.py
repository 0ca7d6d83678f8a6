"""One control tick's input and output, as the vehicle's behaviour takes and returns them. Pure."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from autopilot.core.control.depth import DepthSample
from autopilot.core.pilot import PilotOutput
from autopilot.types import NavState


@dataclass(frozen=True)
class TickInput:
    now: float  # the control loop's clock (s)
    nav: NavState | None  # the latest navigation sample
    nav_fresh: bool  # ... and it is recent enough to steer by (FS_NAV_TOUT)
    thrusters_ok: bool  # both ESCs answering, the bus working
    thrusters_reason: str = ""  # why not
    gcs_age_s: float | None = None  # since the last GCS heartbeat (None: none seen yet)
    overruns_in_a_row: int = 0
    battery_v: float | None = None  # pack voltage from the ESCs (None: not reported)
    battery_a: float | None = None  # pack current (A)
    position_sigma_m: float = math.nan  # the onboard estimator's position uncertainty (m; NaN: not reported)
    depth: DepthSample | None = None  # the latest depth (its measurement time; ok: usable); None: no sensor
    altitude_m: float = math.nan  # over the seabed, from the DVL (NaN: not measured)
    battery_monitored: bool = False  # a battery monitor is configured (battery.monitor), its checks apply
    log_failure: str = ""  # why the log cannot be written ("": it can)
    devices: tuple = ()  # every configured device's health (core.vehicle.arming.DeviceStatus)


@dataclass(frozen=True)
class ItemReached:
    index: int  # the mission item passed (index into mission.items)
    next_index: int | None  # the item now current, None at the end of the run


@dataclass
class TickOutput:
    rpm_port: float = 0.0
    rpm_stbd: float = 0.0
    tau_u_n: float = 0.0  # the surge force the thrusters are commanded to give (N)
    tau_r_nm: float = 0.0  # ... and the yaw moment (N m)
    thrust_port_n: float = 0.0  # the thrust of each commanded RPM (N)
    thrust_stbd_n: float = 0.0
    pilot: PilotOutput | None = None  # the pilot's step, when a route was followed
    rpm_vert: float = 0.0  # the vertical thruster (rpm, positive pushes down)
    thrust_vert_n: float = 0.0  # its thrust (N, down)
    vertical: object = None  # the depth keeping's command (core.vehicle.depth_keeping.VerticalCommand)
    events: list = field(default_factory=list)  # Event and ItemReached, in the order they happened

    def command(self, p: PilotOutput) -> None:
        """Send the pilot's step to the thrusters."""
        self.rpm_port, self.rpm_stbd = p.command.rpm_port, p.command.rpm_stbd
        self.tau_u_n, self.tau_r_nm = p.mix.tau_u_n, p.mix.tau_r_nm
