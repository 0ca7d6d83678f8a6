"""What each MAVLink command does to this vehicle (protocol.commands.CommandTarget), as ArduPilot
Rover answers it: arming, modes, the mission's start and current item, home, go-to points,
speed, RTL, messages on request and their intervals, the motor test. Sans I/O: the answers
(result, text, events for the application, messages) go back through the endpoint.

protocol.commands decodes COMMAND_LONG / COMMAND_INT / SET_MODE into these calls; the
endpoint (protocol.endpoint.VehicleEndpoint) routes every other message.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from autopilot.core.geometry.geo import Home
from autopilot.core.mission.items import clamped_speed
from autopilot.core.vehicle.events import Cause
from autopilot.core.vehicle.modes import MODES, TARGET_MODE, Mode
from autopilot.core.vehicle.requests import GuidedTarget, HomeSet, MissionStart, MotorTest, SpeedChange
from autopilot.protocol import metadata
from autopilot.protocol.commands import ACCEPTED, DENIED, FAILED, TEMPORARILY_REJECTED, UNSUPPORTED, Answer
from autopilot.protocol.common import MAV, MSG_ID_COMPONENT_METADATA, ComponentMetadataMessage, Peer, Send
from autopilot.protocol.telemetry import BUILDERS, Snapshot

if TYPE_CHECKING:
    from autopilot.protocol.endpoint import VehicleEndpoint

MODE_NAMES = {int(m): m for m in MODES}  # custom_mode -> Mode, from the mode registry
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


class VehicleCommands:
    """The CommandTarget of one endpoint: its vehicle state, stores and telemetry."""

    def __init__(self, endpoint: VehicleEndpoint):
        self.ep = endpoint

    def _with_transitions(self, refusal: str | None, transitions: list, extra: tuple = ()) -> Answer:
        if refusal:
            return Answer(DENIED if self.ep.health.nav_fresh else TEMPORARILY_REJECTED, refusal)
        return Answer(ACCEPTED, events=tuple(transitions) + extra, sends=tuple(self.ep.announce(transitions).sends))

    def cmd_arm(self, arm: bool, force: bool) -> Answer:
        if arm:  # refused as ArduPilot refuses: FAILED, "Arm: <the first failing check>" at CRITICAL
            why, tr = self.ep.vehicle.arm(self.ep.live_health(), force)
            if why:
                return Answer(FAILED, why, severity=MAV.MAV_SEVERITY_CRITICAL)
            return self._with_transitions(why, tr)
        tr = self.ep.vehicle.disarm(Cause.COMMAND)
        return Answer(ACCEPTED, events=tuple(tr), sends=tuple(self.ep.announce(tr).sends))

    def cmd_set_mode(self, base_mode: int, custom_mode: int) -> Answer:
        if not base_mode & MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return Answer(DENIED, "set mode: only custom modes (base_mode bit 1) are supported")
        mode = MODE_NAMES.get(int(custom_mode))
        if mode is None:
            name = ROVER_ONLY_MODES.get(int(custom_mode))
            what = f"{name} is not available on this vehicle" if name else f"unknown mode {custom_mode}"
            return Answer(DENIED, f"set mode: {what} ({', '.join(f'{m.name} {m.value}' for m in MODES)})")
        why, tr = self.ep.vehicle.set_mode(mode, self.ep.live_health())
        if why:
            return Answer(DENIED, why)
        extra = (MissionStart(),) if mode is Mode.AUTO and tr else ()
        return Answer(ACCEPTED, events=tuple(tr) + extra, sends=tuple(self.ep.announce(tr).sends))

    def cmd_mission_start(self, first: int, last: int) -> Answer:
        """MAV_CMD_MISSION_START: AUTO from item ``first``; 0 0 (QGC, MAVProxy) starts or resumes
        from the current item, as ArduPilot does."""
        store = self.ep.missions.store
        index = None if first <= 0 and last <= 0 else first - self.ep.missions.offset
        if index is not None and not 0 <= index < len(store.mission):
            return Answer(DENIED, f"mission start: no item {first}")
        if not self.ep.vehicle.armed:
            return Answer(DENIED, "mission start: vehicle disarmed")
        why, tr = self.ep.vehicle.set_mode(Mode.AUTO, self.ep.live_health())
        if why:
            return Answer(DENIED, why)
        return Answer(ACCEPTED, events=(*tr, MissionStart(index)), sends=tuple(self.ep.announce(tr).sends))

    def cmd_set_mission_current(self, seq: int) -> Answer:
        out = self.ep.missions.set_current(seq, None)
        if not out.events:
            return Answer(DENIED, f"set mission current: no item {seq}")
        return Answer(ACCEPTED, sends=tuple(out.sends), events=tuple(out.events))

    def cmd_set_home(self, use_current: bool, lat: float, lon: float, alt: float) -> Answer:
        store = self.ep.missions.store
        if use_current:
            nav, origin = self.ep.snapshot.nav, self.ep.snapshot.origin or store.home
            if nav is None or origin is None or not self.ep.health.nav_fresh:
                return Answer(TEMPORARILY_REJECTED, "set home: no current position")
            lat, lon = origin.to_latlon(float(nav.x_m), float(nav.y_m))
        new = Home(lat, lon, alt)
        store.home = new
        return Answer(
            ACCEPTED,
            f"Home set to {lat:.7f}, {lon:.7f}",
            events=(HomeSet(new),),
            sends=tuple(Send(m) for m in self.ep.telemetry.build(MAV.MAVLINK_MSG_ID_HOME_POSITION, self._snap_home())),
        )

    def _snap_home(self) -> Snapshot:
        s = self.ep.snapshot
        s.home = self.ep.missions.store.home
        return s

    def cmd_reposition(self, speed: float, lat: float, lon: float) -> Answer:
        home = self.ep.snapshot.origin or self.ep.missions.store.home
        if home is None:
            return Answer(TEMPORARILY_REJECTED, "reposition: no home position yet")
        if not self.ep.vehicle.armed:
            return Answer(DENIED, "reposition: vehicle disarmed")
        why, tr = self.ep.vehicle.set_mode(TARGET_MODE, self.ep.live_health())
        if why:
            return Answer(DENIED, why)
        n, e = home.to_ne(lat, lon)
        return Answer(ACCEPTED, events=(*tr, GuidedTarget(n, e, speed)), sends=tuple(self.ep.announce(tr).sends))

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
        why, tr = self.ep.vehicle.set_mode(Mode.RTL, self.ep.live_health())
        if why:
            return Answer(DENIED, why)
        return Answer(ACCEPTED, events=tuple(tr), sends=tuple(self.ep.announce(tr).sends))

    def cmd_request_message(self, msg_id: int, peer: Peer) -> Answer:
        if msg_id == MSG_ID_COMPONENT_METADATA:  # where the metadata files are (QGC asks at connect)
            msg = ComponentMetadataMessage(
                int(self.ep.snapshot.time_s * 1e3),
                metadata.crc(metadata.general_json()),
                metadata.uri(metadata.GENERAL_PATH),
            )
            return Answer(ACCEPTED, sends=(Send(msg, peer.link),))
        if msg_id not in BUILDERS:
            return Answer(UNSUPPORTED, f"request message: {msg_id} not available")
        snap = self._snap_home()
        msgs = self.ep.telemetry.build(msg_id, snap)
        if msg_id == MAV.MAVLINK_MSG_ID_MISSION_CURRENT:
            msgs = [self.ep.missions.mission_current_message()]
        if not msgs:
            return Answer(TEMPORARILY_REJECTED, f"request message: {msg_id} has no data yet")
        return Answer(ACCEPTED, sends=tuple(Send(m, peer.link) for m in msgs))

    def cmd_get_home_position(self, peer: Peer) -> Answer:
        """MAV_CMD_GET_HOME_POSITION (deprecated for REQUEST_MESSAGE, still what MAVProxy sends at
        connect) as ArduPilot answers it (GCS_Common.cpp): FAILED while there is no home, else
        ACCEPTED with HOME_POSITION. (ArduPilot also sends GPS_GLOBAL_ORIGIN, its EKF's origin;
        this vehicle's positions are relative to the home: there is no other origin to send.)"""
        msgs = self.ep.telemetry.build(MAV.MAVLINK_MSG_ID_HOME_POSITION, self._snap_home())
        if not msgs:
            return Answer(FAILED, "home position: no home yet")
        return Answer(ACCEPTED, sends=tuple(Send(m, peer.link) for m in msgs))

    def cmd_set_message_interval(self, msg_id: int, interval_us: float) -> Answer:
        if not self.ep.telemetry.set_interval(msg_id, interval_us):
            return Answer(DENIED, f"message interval: {msg_id} is not streamed")
        return Answer(ACCEPTED)

    def cmd_motor_test(self, motor: int, throttle_type: int, value: float, timeout_s: float, count: int) -> Answer:
        """MAV_CMD_DO_MOTOR_TEST as ArduPilot Rover numbers the motors of a skid-steer vehicle:
        1 throttle (both thrusters), 2 steering (port ahead, starboard astern), 3 throttle left
        (port), 4 throttle right (starboard); 5 the vertical thruster, positive down (Rover's 5 is
        a mainsail; a UUV has none). Throttle as a percentage (type 0) or PWM (type 1,
        1100-1900 us around 1500). Disarmed only; bounded by MOT_TEST_MAX (% of full thrust) and
        MOT_TEST_TMAX (s), said in a STATUSTEXT when it is cut; timeout 0 stops a test."""
        if self.ep.vehicle.armed:
            return Answer(DENIED, "motor test: only while disarmed")
        if self.ep.vehicle.locked:
            return Answer(DENIED, f"motor test: {self.ep.vehicle.locked}")
        if count > 1:
            return Answer(DENIED, "motor test: one motor at a time (motor count 0 or 1)")
        if throttle_type == MAV.MOTOR_TEST_THROTTLE_PERCENT:
            pct = value
        elif throttle_type == MAV.MOTOR_TEST_THROTTLE_PWM:
            pct = (value - RC_CENTRE_US) / RC_HALF_RANGE_US * 100.0
        else:
            return Answer(DENIED, f"motor test: throttle type {throttle_type} not supported (0 percent, 1 PWM)")
        sides = {1: (1.0, 1.0, 0.0), 2: (1.0, -1.0, 0.0), 3: (1.0, 0.0, 0.0), 4: (0.0, 1.0, 0.0), 5: (0.0, 0.0, 1.0)}
        sides = sides.get(motor)
        if sides is None:
            return Answer(
                DENIED, f"motor test: motor {motor} does not exist (1 throttle, 2 steering, 3 port, 4 stbd, 5 vertical)"
            )
        p = self.ep.params.store.params
        cap, tmax = p["MOT_TEST_MAX"], p["MOT_TEST_TMAX"]
        used_pct, used_s = max(-cap, min(cap, pct)), max(0.0, min(tmax, timeout_s))
        note = []
        if used_pct != pct:
            note.append(f"{pct:g} % cut to {used_pct:g} % (MOT_TEST_MAX)")
        if used_s != timeout_s:
            note.append(f"{timeout_s:g} s cut to {used_s:g} s (MOT_TEST_TMAX)")
        frac = used_pct / 100.0
        test = MotorTest(sides[0] * frac, sides[1] * frac, used_s, sides[2] * frac)
        return Answer(ACCEPTED, "motor test: " + ", ".join(note) if note else "", events=(test,))
