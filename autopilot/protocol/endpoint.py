"""The vehicle side of MAVLink in one sans-I/O object: heartbeat, missions, parameters,
commands, manual control, telemetry. Messages, peers and time in; messages and events out.

The runtime owns the sockets and the clock. It passes every decoded message from a GCS link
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

from autopilot.core.geometry.geo import Home
from autopilot.core.mission.geofence import FenceStore
from autopilot.core.mission.items import clamped_speed
from autopilot.core.mission.store import MissionStore
from autopilot.core.vehicle.events import Cause, Event
from autopilot.core.vehicle.modes import MODES, STICKS_MODE, TARGET_MODE, Mode
from autopilot.core.vehicle.requests import (
    GuidedTarget,
    HomeSet,
    ManualInput,
    MissionStart,
    MotorTest,
    ParamsChanged,
    SpeedChange,
)
from autopilot.core.vehicle.vehicle_state import Health, VehicleState
from autopilot.protocol import metadata
from autopilot.protocol.commands import (
    ACCEPTED,
    DENIED,
    FAILED,
    TEMPORARILY_REJECTED,
    UNSUPPORTED,
    Answer,
    CommandProtocol,
)
from autopilot.protocol.common import (
    MAV,
    MSG_ID_COMPONENT_METADATA,
    ComponentMetadataMessage,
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
from autopilot.protocol.telemetry import BUILDERS, Snapshot, Telemetry

MODE_NAMES = {int(m): m for m in MODES}  # custom_mode -> Mode, from the mode registry
# the global frames a go-to point may come in (its altitude is ignored: the vehicle steers in the plane)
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
# ArduPilot Rover's other modes, offered by a GCS's mode menu for this MAV_TYPE: refused by name
ROVER_ONLY_MODES = {
    1: "ACRO",
    3: "STEERING",
    6: "FOLLOW",
    7: "SIMPLE",
    8: "DOCK",
    9: "CIRCLE",
    12: "SMART_RTL",
    16: "INITIALISING",
}
RC_CENTRE_US, RC_HALF_RANGE_US = 1500.0, 400.0  # ArduPilot's default RC range, 1100-1900 us
__all__ = ["GuidedTarget", "HomeSet", "ManualInput", "MissionStart", "SpeedChange", "VehicleEndpoint"]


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
        self.missions = MissionProtocol(missions, sysid, compid, item0)
        self.fence = FenceProtocol(fence if fence is not None else FenceStore(), sysid, compid)
        self.commands = CommandProtocol(self, sysid, compid)
        self.ftp = FtpProtocol(sysid, compid, self._ftp_file)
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
        if name == "@PARAM/param.pck":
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
            if msg.target not in (0, self.sysid) or self.vehicle.mode is not STICKS_MODE:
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
            or self.vehicle.mode is not STICKS_MODE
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
        (altitude, velocity, acceleration and yaw fields ignored: the vehicle steers in the
        horizontal plane); anywhere else, or without a position, refused with a STATUSTEXT."""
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
        n, e = origin.to_ne(lat, lon)
        return Reply(events=[GuidedTarget(n, e, -1.0)])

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
        n, e = origin.to_ne(lat, lon)
        return Reply(ack(MAV.MAV_MISSION_ACCEPTED).sends, [GuidedTarget(n, e, -1.0)])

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
                out += statustext(MAV.MAV_SEVERITY_WARNING if it.warning else MAV.MAV_SEVERITY_NOTICE, it.text)
        return Reply(out)

    def _live_health(self) -> Health:
        """:attr:`health` as of the last control tick, with what this endpoint itself knows now:
        a GCS that uploads a mission and starts it in the next breath (MAVSDK does) must not be
        refused "no mission" because the upload landed between two ticks."""
        store = self.missions.store
        return replace(self.health, mission_ready=store.mission.has_waypoints, home_set=store.home is not None)

    # -- CommandTarget ------------------------------------------------------------------
    def _with_transitions(self, refusal: str | None, transitions: list, extra: tuple = ()) -> Answer:
        if refusal:
            return Answer(DENIED if self.health.nav_fresh else TEMPORARILY_REJECTED, refusal)
        return Answer(ACCEPTED, events=tuple(transitions) + extra, sends=tuple(self.announce(transitions).sends))

    def cmd_arm(self, arm: bool, force: bool) -> Answer:
        if arm:
            why, tr = self.vehicle.arm(self._live_health(), force)
            return self._with_transitions(why, tr)
        tr = self.vehicle.disarm(Cause.COMMAND)
        return Answer(ACCEPTED, events=tuple(tr), sends=tuple(self.announce(tr).sends))

    def cmd_set_mode(self, base_mode: int, custom_mode: int) -> Answer:
        if not base_mode & MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return Answer(DENIED, "set mode: only custom modes (base_mode bit 1) are supported")
        mode = MODE_NAMES.get(int(custom_mode))
        if mode is None:
            name = ROVER_ONLY_MODES.get(int(custom_mode))
            what = f"{name} is not available on this vehicle" if name else f"unknown mode {custom_mode}"
            return Answer(DENIED, f"set mode: {what} ({', '.join(f'{m.name} {m.value}' for m in MODES)})")
        why, tr = self.vehicle.set_mode(mode, self._live_health())
        if why:
            return Answer(DENIED, why)
        extra = (MissionStart(),) if mode is Mode.AUTO and tr else ()
        return Answer(ACCEPTED, events=tuple(tr) + extra, sends=tuple(self.announce(tr).sends))

    def cmd_mission_start(self, first: int, last: int) -> Answer:
        """MAV_CMD_MISSION_START: AUTO from item ``first``; 0 0 (QGC, MAVProxy) starts or resumes
        from the current item, as ArduPilot does."""
        store = self.missions.store
        index = None if first <= 0 and last <= 0 else first - self.missions.offset
        if index is not None and not 0 <= index < len(store.mission):
            return Answer(DENIED, f"mission start: no item {first}")
        if not self.vehicle.armed:
            return Answer(DENIED, "mission start: vehicle disarmed")
        why, tr = self.vehicle.set_mode(Mode.AUTO, self._live_health())
        if why:
            return Answer(DENIED, why)
        return Answer(ACCEPTED, events=(*tr, MissionStart(index)), sends=tuple(self.announce(tr).sends))

    def cmd_set_mission_current(self, seq: int) -> Answer:
        out = self.missions.set_current(seq, None)
        if not out.events:
            return Answer(DENIED, f"set mission current: no item {seq}")
        return Answer(ACCEPTED, sends=tuple(out.sends), events=tuple(out.events))

    def cmd_set_home(self, use_current: bool, lat: float, lon: float, alt: float) -> Answer:
        store = self.missions.store
        if use_current:
            nav, origin = self.snapshot.nav, self.snapshot.origin or store.home
            if nav is None or origin is None or not self.health.nav_fresh:
                return Answer(TEMPORARILY_REJECTED, "set home: no current position")
            lat, lon = origin.to_latlon(float(nav.x_m), float(nav.y_m))
        new = Home(lat, lon, alt)
        store.home = new
        return Answer(
            ACCEPTED,
            f"Home set to {lat:.7f}, {lon:.7f}",
            events=(HomeSet(new),),
            sends=tuple(Send(m) for m in self.telemetry.build(MAV.MAVLINK_MSG_ID_HOME_POSITION, self._snap_home())),
        )

    def _snap_home(self) -> Snapshot:
        s = self.snapshot
        s.home = self.missions.store.home
        return s

    def cmd_reposition(self, speed: float, lat: float, lon: float) -> Answer:
        home = self.snapshot.origin or self.missions.store.home
        if home is None:
            return Answer(TEMPORARILY_REJECTED, "reposition: no home position yet")
        if not self.vehicle.armed:
            return Answer(DENIED, "reposition: vehicle disarmed")
        why, tr = self.vehicle.set_mode(TARGET_MODE, self._live_health())
        if why:
            return Answer(DENIED, why)
        n, e = home.to_ne(lat, lon)
        return Answer(ACCEPTED, events=(*tr, GuidedTarget(n, e, speed)), sends=tuple(self.announce(tr).sends))

    def cmd_change_speed(self, speed: float) -> Answer:
        if speed == -1.0:
            return Answer(ACCEPTED)
        if not speed > 0.0:
            return Answer(DENIED, f"change speed: {speed:g} m/s must be > 0")
        used = clamped_speed(speed)
        return Answer(
            ACCEPTED,
            f"change speed: {speed:g} m/s clamped to {used:g}" if used < speed else "",
            events=(SpeedChange(used),),
        )

    def cmd_rtl(self) -> Answer:
        why, tr = self.vehicle.set_mode(Mode.RTL, self._live_health())
        if why:
            return Answer(DENIED, why)
        return Answer(ACCEPTED, events=tuple(tr), sends=tuple(self.announce(tr).sends))

    def cmd_request_message(self, msg_id: int, peer: Peer) -> Answer:
        if msg_id == MSG_ID_COMPONENT_METADATA:  # where the metadata files are (QGC asks at connect)
            msg = ComponentMetadataMessage(
                int(self.snapshot.time_s * 1e3),
                metadata.crc(metadata.general_json()),
                metadata.uri(metadata.GENERAL_PATH),
            )
            return Answer(ACCEPTED, sends=(Send(msg, peer.link),))
        if msg_id not in BUILDERS:
            return Answer(UNSUPPORTED, f"request message: {msg_id} not available")
        snap = self._snap_home()
        msgs = self.telemetry.build(msg_id, snap)
        if msg_id == MAV.MAVLINK_MSG_ID_MISSION_CURRENT:
            msgs = [self.missions.mission_current_message()]
        if not msgs:
            return Answer(TEMPORARILY_REJECTED, f"request message: {msg_id} has no data yet")
        return Answer(ACCEPTED, sends=tuple(Send(m, peer.link) for m in msgs))

    def cmd_get_home_position(self, peer: Peer) -> Answer:
        """MAV_CMD_GET_HOME_POSITION (deprecated for REQUEST_MESSAGE, still what MAVProxy sends at
        connect) as ArduPilot answers it (GCS_Common.cpp): FAILED while there is no home, else
        ACCEPTED with HOME_POSITION. (ArduPilot also sends GPS_GLOBAL_ORIGIN, its EKF's origin;
        this vehicle's positions are relative to the home: there is no other origin to send.)"""
        msgs = self.telemetry.build(MAV.MAVLINK_MSG_ID_HOME_POSITION, self._snap_home())
        if not msgs:
            return Answer(FAILED, "home position: no home yet")
        return Answer(ACCEPTED, sends=tuple(Send(m, peer.link) for m in msgs))

    def cmd_set_message_interval(self, msg_id: int, interval_us: float) -> Answer:
        if not self.telemetry.set_interval(msg_id, interval_us):
            return Answer(DENIED, f"message interval: {msg_id} is not streamed")
        return Answer(ACCEPTED)

    def cmd_motor_test(self, motor: int, throttle_type: int, value: float, timeout_s: float, count: int) -> Answer:
        """MAV_CMD_DO_MOTOR_TEST as ArduPilot Rover numbers the motors of a skid-steer vehicle:
        1 throttle (both thrusters), 2 steering (port ahead, starboard astern), 3 throttle left
        (port), 4 throttle right (starboard). Throttle as a percentage (type 0) or PWM (type 1,
        1100-1900 us around 1500). Disarmed only; bounded by MOT_TEST_MAX (% of full thrust) and
        MOT_TEST_TMAX (s), said in a STATUSTEXT when it is cut; timeout 0 stops a test."""
        if self.vehicle.armed:
            return Answer(DENIED, "motor test: only while disarmed")
        if count > 1:
            return Answer(DENIED, "motor test: one motor at a time (motor count 0 or 1)")
        if throttle_type == MAV.MOTOR_TEST_THROTTLE_PERCENT:
            pct = value
        elif throttle_type == MAV.MOTOR_TEST_THROTTLE_PWM:
            pct = (value - RC_CENTRE_US) / RC_HALF_RANGE_US * 100.0
        else:
            return Answer(DENIED, f"motor test: throttle type {throttle_type} not supported (0 percent, 1 PWM)")
        sides = {1: (1.0, 1.0), 2: (1.0, -1.0), 3: (1.0, 0.0), 4: (0.0, 1.0)}.get(motor)
        if sides is None:
            return Answer(DENIED, f"motor test: motor {motor} does not exist (1 throttle, 2 steering, 3 port, 4 stbd)")
        p = self.params.store.params
        cap, tmax = p["MOT_TEST_MAX"], p["MOT_TEST_TMAX"]
        used_pct, used_s = max(-cap, min(cap, pct)), max(0.0, min(tmax, timeout_s))
        note = []
        if used_pct != pct:
            note.append(f"{pct:g} % cut to {used_pct:g} % (MOT_TEST_MAX)")
        if used_s != timeout_s:
            note.append(f"{timeout_s:g} s cut to {used_s:g} s (MOT_TEST_TMAX)")
        frac = used_pct / 100.0
        test = MotorTest(sides[0] * frac, sides[1] * frac, used_s)
        return Answer(ACCEPTED, "motor test: " + ", ".join(note) if note else "", events=(test,))
