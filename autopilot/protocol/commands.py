"""MAVLink command protocol, vehicle side (https://mavlink.io/en/services/command.html). Sans-I/O.

Rules of this file:
- COMMAND_LONG and COMMAND_INT are the same command; SET_MODE is treated as DO_SET_MODE.
- Every command addressed to us gets exactly one COMMAND_ACK, to the sender's sysid/compid on
  its link: ACCEPTED, DENIED (not allowed now, with a STATUSTEXT saying why), UNSUPPORTED
  (a command we do not implement), FAILED, or TEMPORARILY_REJECTED (try again later, e.g. no
  fresh navigation yet). A repeated COMMAND_LONG (confirmation > 0) is answered the same way.
- Unused parameters may be NaN (MAVSDK sends them so); a NaN where a value is needed is DENIED.
- What a command does is the :class:`CommandTarget`'s business (the endpoint); this file only
  reads the parameters and maps the answer onto a result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from autopilot.core.vehicle.arming import FORCE_ARM_MAGIC, FORCE_DISARM_MAGIC
from autopilot.protocol.common import MAV, MSG_ID_PROTOCOL_VERSION, Peer, Reply, Send, addressed_to_us, statustext

ACCEPTED = MAV.MAV_RESULT_ACCEPTED
DENIED = MAV.MAV_RESULT_DENIED
UNSUPPORTED = MAV.MAV_RESULT_UNSUPPORTED
FAILED = MAV.MAV_RESULT_FAILED
TEMPORARILY_REJECTED = MAV.MAV_RESULT_TEMPORARILY_REJECTED


@dataclass(frozen=True)
class Command:
    command: int
    params: tuple[float, ...]  # param1..param7; for COMMAND_INT, 5/6 are lat/lon in degrees
    frame: int | None = None

    def p(self, i: int) -> float:
        return self.params[i - 1]


@dataclass(frozen=True)
class Answer:
    result: int
    text: str = ""  # reason, sent as STATUSTEXT when not empty
    sends: tuple = ()  # extra messages (e.g. a requested message)
    events: tuple = ()
    severity: int | None = None  # the text's MAV_SEVERITY (None: INFO when accepted, else WARNING)


class CommandTarget(Protocol):
    def cmd_arm(self, arm: bool, force: bool) -> Answer: ...
    def cmd_set_mode(self, base_mode: int, custom_mode: int) -> Answer: ...
    def cmd_mission_start(self, first: int, last: int) -> Answer: ...
    def cmd_set_mission_current(self, seq: int) -> Answer: ...
    def cmd_set_home(self, use_current: bool, lat: float, lon: float, alt: float) -> Answer: ...
    def cmd_reposition(self, speed: float, lat: float, lon: float) -> Answer: ...
    def cmd_change_speed(self, speed: float) -> Answer: ...
    def cmd_rtl(self) -> Answer: ...
    def cmd_request_message(self, msg_id: int, peer: Peer) -> Answer: ...
    def cmd_get_home_position(self, peer: Peer) -> Answer: ...
    def cmd_set_message_interval(self, msg_id: int, interval_us: float) -> Answer: ...
    def cmd_motor_test(self, motor: int, throttle_type: int, value: float, timeout_s: float, count: int) -> Answer: ...


def _finite(*vals: float) -> bool:
    return all(math.isfinite(v) for v in vals)


def _int_param(v: float) -> int | None:
    return int(v) if math.isfinite(v) and v == int(v) else None


class CommandProtocol:
    def __init__(self, target: CommandTarget, sysid: int = 1, compid: int = 1):
        self.target = target
        self.sysid, self.compid = sysid, compid
        self.counters = {"commands": 0, "refused": 0}

    def handle(self, msg, peer: Peer, now: float) -> Reply:
        kind = msg.get_type()
        if kind == "COMMAND_LONG":
            if not addressed_to_us(msg, self.sysid, self.compid):
                return Reply()
            cmd = Command(
                msg.command, (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
            )
        elif kind == "COMMAND_INT":
            if not addressed_to_us(msg, self.sysid, self.compid):
                return Reply()
            cmd = Command(
                msg.command,
                (msg.param1, msg.param2, msg.param3, msg.param4, msg.x * 1e-7, msg.y * 1e-7, msg.z),
                msg.frame,
            )
        elif kind == "SET_MODE":
            if msg.target_system not in (0, self.sysid):
                return Reply()
            ans = self.target.cmd_set_mode(msg.base_mode, msg.custom_mode)
            return self._reply(MAV.MAVLINK_MSG_ID_SET_MODE, ans, peer)
        else:
            return Reply()
        self.counters["commands"] += 1
        try:
            ans = self._dispatch(cmd, peer)
        except (ValueError, OverflowError):
            ans = Answer(DENIED, f"command {cmd.command}: bad parameter")
        return self._reply(cmd.command, ans, peer)

    def _reply(self, command: int, ans: Answer, peer: Peer) -> Reply:
        if ans.result != ACCEPTED:
            self.counters["refused"] += 1
        out = [Send(MAV.MAVLink_command_ack_message(command, ans.result, 0, 0, peer.sysid, peer.compid), peer.link)]
        if ans.text:
            sev = MAV.MAV_SEVERITY_INFO if ans.result == ACCEPTED else MAV.MAV_SEVERITY_WARNING
            sev = sev if ans.severity is None else ans.severity
            out += statustext(sev, ans.text, peer.link)
        return Reply([*out, *ans.sends], list(ans.events))

    def _dispatch(self, c: Command, peer: Peer) -> Answer:
        handler = _COMMANDS.get(c.command)
        return Answer(UNSUPPORTED) if handler is None else handler(self.target, c, peer)


# -- one function a command: check its parameters, hand it to the target ---------------------
def _arm(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    if c.p(1) not in (0.0, 1.0):
        return Answer(DENIED, "arm: param1 must be 0 or 1")
    arm = c.p(1) == 1.0
    return t.cmd_arm(arm, c.p(2) in FORCE_ARM_MAGIC if arm else c.p(2) == FORCE_DISARM_MAGIC)


def _set_mode(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    base, custom = _int_param(c.p(1)), _int_param(c.p(2))
    if base is None or custom is None:
        return Answer(DENIED, "set mode: base and custom mode must be integers")
    return t.cmd_set_mode(base, custom)


def _mission_start(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    first = _int_param(c.p(1)) if math.isfinite(c.p(1)) else 0
    last = _int_param(c.p(2)) if math.isfinite(c.p(2)) else -1
    if first is None or last is None:
        return Answer(DENIED, "mission start: items must be integers")
    return t.cmd_mission_start(first, last)


def _set_mission_current(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    seq = _int_param(c.p(1))
    if seq is None or seq < 0:
        return Answer(DENIED, "set mission current: param1 must be an item number")
    return t.cmd_set_mission_current(seq)


def _lat_lon_ok(c: Command) -> bool:
    return _finite(c.p(5), c.p(6)) and abs(c.p(5)) <= 90 and abs(c.p(6)) <= 180


def _set_home(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    use_current = c.p(1) == 1.0
    if not use_current and not _lat_lon_ok(c):
        return Answer(DENIED, "set home: latitude/longitude missing or out of range")
    return t.cmd_set_home(use_current, c.p(5), c.p(6), c.p(7) if math.isfinite(c.p(7)) else 0.0)


def _reposition(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    if not _lat_lon_ok(c):
        return Answer(DENIED, "reposition: latitude/longitude missing or out of range")
    return t.cmd_reposition(c.p(1) if math.isfinite(c.p(1)) else -1.0, c.p(5), c.p(6))


def _change_speed(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    if not math.isfinite(c.p(2)):
        return Answer(DENIED, "change speed: param2 (m/s) missing")
    return t.cmd_change_speed(c.p(2))


def _rtl(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    return t.cmd_rtl()


def _request_message(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    msg_id = _int_param(c.p(1))
    if msg_id is None or msg_id < 0:
        return Answer(DENIED, "request message: param1 must be a message id")
    return t.cmd_request_message(msg_id, peer)


def _get_home_position(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    return t.cmd_get_home_position(peer)


def _request_capabilities(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    return t.cmd_request_message(MAV.MAVLINK_MSG_ID_AUTOPILOT_VERSION, peer)


def _request_protocol_version(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    return t.cmd_request_message(MSG_ID_PROTOCOL_VERSION, peer)


def _set_message_interval(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    msg_id = _int_param(c.p(1))
    if msg_id is None or not math.isfinite(c.p(2)):
        return Answer(DENIED, "message interval: param1 id and param2 interval (us) needed")
    return t.cmd_set_message_interval(msg_id, c.p(2))


def _motor_test(t: CommandTarget, c: Command, peer: Peer) -> Answer:
    motor, kind = _int_param(c.p(1)), _int_param(c.p(2))
    count = _int_param(c.p(5)) if math.isfinite(c.p(5)) else 0
    if motor is None or kind is None or count is None or not _finite(c.p(3), c.p(4)):
        return Answer(DENIED, "motor test: motor, throttle type, value and timeout must be numbers")
    return t.cmd_motor_test(motor, kind, c.p(3), c.p(4), count)


_COMMANDS = {
    MAV.MAV_CMD_COMPONENT_ARM_DISARM: _arm,
    MAV.MAV_CMD_DO_SET_MODE: _set_mode,
    MAV.MAV_CMD_MISSION_START: _mission_start,
    MAV.MAV_CMD_DO_SET_MISSION_CURRENT: _set_mission_current,
    MAV.MAV_CMD_DO_SET_HOME: _set_home,
    MAV.MAV_CMD_DO_REPOSITION: _reposition,
    MAV.MAV_CMD_DO_CHANGE_SPEED: _change_speed,
    MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH: _rtl,
    MAV.MAV_CMD_REQUEST_MESSAGE: _request_message,
    MAV.MAV_CMD_GET_HOME_POSITION: _get_home_position,
    MAV.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _request_capabilities,
    MAV.MAV_CMD_REQUEST_PROTOCOL_VERSION: _request_protocol_version,
    MAV.MAV_CMD_SET_MESSAGE_INTERVAL: _set_message_interval,
    MAV.MAV_CMD_DO_MOTOR_TEST: _motor_test,
}
