"""The vehicle side of MAVLink in one sans-I/O object: heartbeat, missions, parameters,
commands, manual control, telemetry. Messages, peers and time in; messages and events out.

What a command does to the vehicle is protocol.vehicle_commands'; this object routes the
messages to the protocols (missions, fence, parameters, commands, FTP, logs) and keeps the
telemetry. The runtime owns the sockets and the clock. It passes every decoded message from a GCS link
to :meth:`VehicleEndpoint.handle`, calls :meth:`tick` a few times a second (wall time) with
the latest :class:`~autopilot.protocol.telemetry.Snapshot` and ships the returned
:class:`~autopilot.protocol.common.Send` messages; the other returned objects are events for
the application (new mission, new parameters, mode and arming transitions, guided target,
manual input). The endpoint keeps the vehicle's arming/mode state machine and checks
commands against :attr:`health`, which the runtime keeps current.
"""

from __future__ import annotations

import math
from dataclasses import replace

from autopilot.core.mission.geofence import FenceStore
from autopilot.core.mission.store import MissionStore
from autopilot.core.vehicle.events import Event
from autopilot.core.vehicle.modes import STICK_MODES, TARGET_MODE
from autopilot.core.vehicle.requests import (
    GuidedTarget,
    HomeSet,
    ManualInput,
    MissionStart,
    ParamsChanged,
    SpeedChange,
)
from autopilot.core.vehicle.vehicle_state import Health, VehicleState
from autopilot.protocol import metadata
from autopilot.protocol.commands import (
    CommandProtocol,
)
from autopilot.protocol.common import (
    MAV,
    Peer,
    Reply,
    Send,
    addressed_to_us,
    statustext,
)
from autopilot.protocol.fence import TYPE_FENCE, FenceProtocol
from autopilot.protocol.ftp import FtpProtocol
from autopilot.protocol.logs import LogProtocol, LogSource, NoLogs
from autopilot.protocol.mission import MissionProtocol
from autopilot.protocol.param_pack import pack_params
from autopilot.protocol.params import ParamProtocol, ParamStore
from autopilot.protocol.telemetry import Snapshot, Telemetry
from autopilot.protocol.vehicle_commands import RC_CENTRE_US, RC_HALF_RANGE_US, VehicleCommands

# the global frames a go-to point may come in (a relative altitude is a depth: target_depth)
TARGET_FRAMES = frozenset(
    {
        MAV.MAV_FRAME_GLOBAL,
        MAV.MAV_FRAME_GLOBAL_INT,
        MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT,
        MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    }
)
PARAM_FILE = "@PARAM/param.pck"  # every parameter, packed as ArduPilot packs it (protocol.param_pack)
__all__ = ["GuidedTarget", "HomeSet", "ManualInput", "MissionStart", "SpeedChange", "VehicleEndpoint"]


RELATIVE_FRAMES = frozenset({MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})


def target_depth(frame: int, alt_m: float, max_depth_m: float) -> tuple[float | None, str]:
    """(depth m or None: keep the depth, why it is refused or "") of a go-to point's altitude,
    as a mission item's (core.mission.items): relative to home, negative is a depth, 0 keeps it;
    an AMSL or terrain altitude says nothing of depth and is ignored."""
    if frame not in RELATIVE_FRAMES:
        return None, ""
    if not math.isfinite(alt_m):
        return None, f"altitude {alt_m} is not a number"
    if alt_m > 0.0:
        return None, f"altitude above home must be negative, got {alt_m:g} m"
    if -alt_m > max_depth_m:
        return None, f"depth {-alt_m:g} m is beyond DEPTH_MAX ({max_depth_m:g} m)"
    return (None if alt_m == 0.0 else -alt_m), ""


class VehicleEndpoint:
    def __init__(
        self,
        params: ParamStore,
        missions: MissionStore,
        sysid: int = 1,
        compid: int = 1,
        item0: int | None = None,
        vehicle: VehicleState | None = None,
        fence: FenceStore | None = None,
        logs: LogSource | None = None,
    ):
        self.sysid, self.compid = sysid, compid
        self.vehicle = vehicle or VehicleState()
        self.params = ParamProtocol(params, sysid, compid)
        if item0 is None:
            item0 = int(params.params["MIS_ITEM0_HOME"])
        self.missions = MissionProtocol(
            missions, sysid, compid, item0, max_depth_m=lambda: self.params.store.params["DEPTH_MAX"]
        )
        self.fence = FenceProtocol(fence if fence is not None else FenceStore(), sysid, compid)
        self.commands = CommandProtocol(VehicleCommands(self), sysid, compid)
        self.ftp = FtpProtocol(sysid, compid, self._ftp_file, lambda: (PARAM_FILE, *metadata.FILES))
        self.logs = LogProtocol(logs if logs is not None else NoLogs(), sysid, compid)
        self.telemetry = Telemetry(sysid, compid)
        self.health = Health()
        self.snapshot = Snapshot()
        self.gcs_seen: dict[int, float] = {}  # link -> time of the last GCS heartbeat
        self._rc = [0.0, 0.0]  # the last sticks (surge, yaw), -1 .. 1, from MANUAL_CONTROL or RC overrides
        self._last_tick = -math.inf

    def _ftp_file(self, path: str) -> bytes | None:
        """The files MAVLink FTP serves (read-only, made when opened): ``@PARAM/param.pck`` (every
        parameter, ArduPilot's packing; ``?withdefaults=1``: with their defaults) and the component
        metadata files (protocol.metadata)."""
        name, _, query = path.lstrip("/").partition("?")
        if name == PARAM_FILE:
            return pack_params(self.params.store.params, "withdefaults=1" in query.split("&"))
        made = metadata.FILES.get(name)
        return made() if made is not None else None

    # -- messages in ------------------------------------------------------------------
    def handle(self, msg, peer: Peer, now: float) -> Reply:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.type == MAV.MAV_TYPE_GCS:
                self.gcs_seen[peer.link] = now
            return Reply()
        if kind == "MANUAL_CONTROL":
            if msg.target not in (0, self.sysid) or self.vehicle.mode not in STICK_MODES:
                return Reply()
            clamp = lambda v: max(-1.0, min(1.0, v / 1000.0))  # noqa: E731
            self._rc = [clamp(msg.x), clamp(msg.r)]
            return Reply(events=[ManualInput(*self._rc, now)])
        if kind == "RC_CHANNELS_OVERRIDE":
            return self._rc_override(msg, now)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and msg.current in (2, 3):
            return self._guided_item(msg, peer)
        if kind.startswith("MISSION_"):
            if getattr(msg, "mission_type", 0) == TYPE_FENCE:
                return self.fence.handle(msg, peer, now)
            return self.missions.handle(msg, peer, now)
        if kind.startswith("PARAM_"):
            self.params.armed = self.vehicle.armed
            out = self.params.handle(msg, peer, now)
            for ev in out.events:
                if isinstance(ev, ParamsChanged) and ev.name == "MIS_ITEM0_HOME":
                    self.missions.item0 = int(ev.params["MIS_ITEM0_HOME"])
            return out
        if kind in ("COMMAND_LONG", "COMMAND_INT", "SET_MODE"):
            return self.commands.handle(msg, peer, now)
        if kind == "FILE_TRANSFER_PROTOCOL":
            return self.ftp.handle(msg, peer, now)
        if kind.startswith("LOG_"):
            self.logs.armed = self.vehicle.armed
            return self.logs.handle(msg, peer, now)
        if kind == "SET_POSITION_TARGET_GLOBAL_INT":
            return self._position_target(msg, peer)
        return Reply()

    def _rc_override(self, msg, now: float) -> Reply:
        """RC_CHANNELS_OVERRIDE (MAVProxy's ``rc``) in MANUAL, on ArduPilot Rover's default channel
        map (RCMAP_ROLL 1 steering, RCMAP_THROTTLE 3 throttle), 1100-1900 us around 1500. A
        channel at 0 is released (centred); at 65535 it is left as it was (the spec's "ignore")."""
        if (
            not addressed_to_us(msg, self.sysid, self.compid, has_component=False)
            or self.vehicle.mode not in STICK_MODES
        ):
            return Reply()
        for i, pwm in enumerate((msg.chan3_raw, msg.chan1_raw)):  # surge, yaw
            if pwm == 0:
                self._rc[i] = 0.0
            elif pwm != 65535:
                self._rc[i] = max(-1.0, min(1.0, (pwm - RC_CENTRE_US) / RC_HALF_RANGE_US))
        return Reply(events=[ManualInput(*self._rc, now)])

    def _position_target(self, msg, peer: Peer) -> Reply:
        """SET_POSITION_TARGET_GLOBAL_INT as ArduPilot Rover takes it: in GUIDED, a new go-to point
        (velocity, acceleration and yaw fields ignored); its altitude, unless ignored by the type
        mask, is a depth as ArduSub reads one (:func:`target_depth`); anywhere else, or without a
        position, refused with a STATUSTEXT."""
        if not addressed_to_us(msg, self.sysid, self.compid):
            return Reply()
        warn = lambda text: Reply(statustext(MAV.MAV_SEVERITY_WARNING, f"Position target: {text}", peer.link))  # noqa: E731
        xy_ignored = MAV.POSITION_TARGET_TYPEMASK_X_IGNORE | MAV.POSITION_TARGET_TYPEMASK_Y_IGNORE
        if self.vehicle.mode is not TARGET_MODE or not self.vehicle.armed:
            return warn(f"only while armed in {TARGET_MODE.name}")
        if msg.type_mask & xy_ignored:
            return warn("no position, only velocity")
        if msg.coordinate_frame not in TARGET_FRAMES:
            return warn(f"frame {msg.coordinate_frame} is not global")
        lat, lon = msg.lat_int * 1e-7, msg.lon_int * 1e-7
        origin = self.snapshot.origin or self.missions.store.home
        if origin is None or not (abs(lat) <= 90.0 and abs(lon) <= 180.0):
            return warn("latitude/longitude out of range" if origin is not None else "no home position yet")
        depth = None
        if not msg.type_mask & MAV.POSITION_TARGET_TYPEMASK_Z_IGNORE:
            depth, why = target_depth(msg.coordinate_frame, msg.alt, self.params.store.params["DEPTH_MAX"])
            if why:
                return warn(why)
        n, e = origin.to_ne(lat, lon)
        return Reply(events=[GuidedTarget(n, e, -1.0, depth)])

    def _guided_item(self, msg, peer: Peer) -> Reply:
        """ArduPilot's guided go-to (QGroundControl's "Go to location" for an ArduPilot vehicle):
        a MISSION_ITEM(_INT) with current = 2 is a GUIDED target, answered with MISSION_ACK;
        current = 3 (change altitude only) is accepted and ignored (the vehicle steers in the
        horizontal plane). Refused outside GUIDED or without a position, as ArduPilot does."""
        if not addressed_to_us(msg, self.sysid, self.compid):
            return Reply()
        mt = getattr(msg, "mission_type", MAV.MAV_MISSION_TYPE_MISSION)

        def ack(result: int, text: str = "") -> Reply:
            out = [Send(MAV.MAVLink_mission_ack_message(peer.sysid, peer.compid, result, mt), peer.link)]
            return Reply(
                out + (statustext(MAV.MAV_SEVERITY_WARNING, f"Go-to refused: {text}", peer.link) if text else [])
            )

        if msg.current == 3:
            return ack(MAV.MAV_MISSION_ACCEPTED)
        if self.vehicle.mode is not TARGET_MODE or not self.vehicle.armed:
            return ack(MAV.MAV_MISSION_ERROR, f"only while armed in {TARGET_MODE.name}")
        scale = 1e-7 if msg.get_type() == "MISSION_ITEM_INT" else 1.0
        lat, lon = msg.x * scale, msg.y * scale
        origin = self.snapshot.origin or self.missions.store.home
        if msg.frame not in TARGET_FRAMES or origin is None or not (abs(lat) <= 90.0 and abs(lon) <= 180.0):
            return ack(MAV.MAV_MISSION_INVALID, "no home position yet" if origin is None else "not a global position")
        depth, why = target_depth(msg.frame, msg.z, self.params.store.params["DEPTH_MAX"])
        if why:
            return ack(MAV.MAV_MISSION_INVALID_PARAM7, why)
        n, e = origin.to_ne(lat, lon)
        return Reply(ack(MAV.MAV_MISSION_ACCEPTED).sends, [GuidedTarget(n, e, -1.0, depth)])

    def tick(self, now: float, snapshot: Snapshot | None = None) -> Reply:
        if snapshot is not None:
            self.snapshot = snapshot
        s = self.snapshot
        s.armed, s.mode = self.vehicle.armed, self.vehicle.mode
        self.logs.armed = self.vehicle.armed
        return (
            Reply([Send(m) for m in self.telemetry.due(now, s)])
            + self.missions.tick(now)
            + self.fence.tick(now)
            + self.params.tick(now)
            + self.logs.tick(now)
        )

    def item_reached(self, index: int) -> Reply:
        """The vehicle passed mission item ``index`` (the store has moved on): MISSION_ITEM_REACHED,
        then MISSION_CURRENT."""
        return Reply(
            [
                Send(MAV.MAVLink_mission_item_reached_message(index + self.missions.offset)),
                Send(self.missions.mission_current_message()),
            ]
        )

    def announce(self, transitions: list) -> Reply:
        """STATUSTEXT for every Event among ``transitions``."""
        out = []
        for it in transitions:
            if isinstance(it, Event):
                out += statustext(it.severity, it.text)
        return Reply(out)

    def live_health(self) -> Health:
        """:attr:`health` as of the last control tick, with what this endpoint itself knows now:
        a GCS that uploads a mission and starts it in the next breath (MAVSDK does) must not be
        refused "no mission" because the upload landed between two ticks."""
        store = self.missions.store
        return replace(self.health, mission_ready=store.mission.has_waypoints, home_set=store.home is not None)
