"""Heartbeat, commands, manual control and telemetry of the vehicle endpoint, back to back."""

import math
import struct

import pytest
from gcs_double import Gcs, events, of_type, sends, texts

from autopilot.core.geometry.geo import Home
from autopilot.core.mission.items import Mission, MissionItem
from autopilot.core.vehicle.events import Event
from autopilot.core.vehicle.modes import Mode
from autopilot.core.vehicle.vehicle_state import Health
from autopilot.protocol.common import MAV, Reply
from autopilot.protocol.endpoint import GuidedTarget, HomeSet, ManualInput, MissionStart, SpeedChange, VehicleEndpoint
from autopilot.protocol.mission import MissionStore
from autopilot.protocol.params import ParamStore
from autopilot.protocol.telemetry import Snapshot
from autopilot.types import NavState

HOME = Home(59.88, 10.65)
MISSION = Mission((MissionItem(16, 6, x=59.8801, y=10.65), MissionItem(16, 6, x=59.8802, y=10.651)))
GOOD = Health(nav_fresh=True, thrusters_ok=True, mission_ready=True, home_set=True)


def endpoint(health=GOOD, mission=MISSION):
    ep = VehicleEndpoint(ParamStore(), MissionStore(mission, HOME))
    ep.health = health
    return ep


def ack(out):
    (a,) = of_type(out, "COMMAND_ACK")
    return a


def test_heartbeat_identity_and_mode_flags():
    ep = endpoint()
    (hb,) = of_type(ep.tick(0.0), "HEARTBEAT")
    # ArduPilot Rover's identity: QGC's ArduRover plugin, MAVSDK's and pymavlink's Rover mode tables
    assert hb.type == MAV.MAV_TYPE_SURFACE_BOAT and hb.autopilot == MAV.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.custom_mode == 4 and hb.base_mode & MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED  # Rover HOLD
    assert not hb.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED and hb.system_status == MAV.MAV_STATE_STANDBY
    g = Gcs()
    ep.handle(g.command_long(MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1), g.peer, 0.1)
    ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_MODE, 1, 10), g.peer, 0.2)  # Rover AUTO
    (hb,) = of_type(ep.tick(1.0), "HEARTBEAT")
    assert hb.custom_mode == 10 and ep.vehicle.mode is Mode.AUTO
    for flag in (MAV.MAV_MODE_FLAG_SAFETY_ARMED, MAV.MAV_MODE_FLAG_AUTO_ENABLED, MAV.MAV_MODE_FLAG_GUIDED_ENABLED):
        assert hb.base_mode & flag
    ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_MODE, 1, 0), g.peer, 1.1)  # Rover MANUAL
    (hb,) = of_type(ep.tick(2.0), "HEARTBEAT")
    assert hb.base_mode & MAV.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED and not hb.base_mode & MAV.MAV_MODE_FLAG_AUTO_ENABLED


def test_heartbeat_is_1_hz():
    ep = endpoint()
    n = sum(len(of_type(ep.tick(k * 0.05), "HEARTBEAT")) for k in range(200))  # 10 s at 20 Hz
    assert n == 10


def test_arm_refused_with_the_reason_then_accepted():
    ep, g = endpoint(Health(nav_fresh=True, thrusters_ok=False)), Gcs(link=2)
    out = ep.handle(g.command_long(MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1), g.peer, 0.0)
    a = ack(out)
    assert a.result == MAV.MAV_RESULT_FAILED and a.command == MAV.MAV_CMD_COMPONENT_ARM_DISARM
    assert (a.target_system, a.target_component) == (255, 190) and sends(out)[0].link == 2
    assert texts(out)[0] == "Arm: ESCs not answering: no status" and not ep.vehicle.armed
    ep.health = GOOD
    out = ep.handle(g.command_long(MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1), g.peer, 0.1)
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED and ep.vehicle.armed
    assert events(out, Event) and "Armed" in texts(out)[0]


def test_no_nav_fails_as_ardupilot_and_force_arms_with_either_magic_value():
    """ArduPilot answers a refused arm FAILED with "Arm: <reason>" at CRITICAL; param2 2989
    (ArduPilot's, Mission Planner's and QGC's force) or 21196 (the MAVLink spec's) arms past the checks."""
    for magic in (2989, 21196):
        ep, g = endpoint(Health()), Gcs()
        out = ep.handle(g.command_long(400, 1), g.peer, 0.0)
        assert ack(out).result == MAV.MAV_RESULT_FAILED and not ep.vehicle.armed
        (text,) = [m for m in out.sends if m.msg.get_type() == "STATUSTEXT"]
        assert text.msg.text == "Arm: Navigation not fresh" and text.msg.severity == MAV.MAV_SEVERITY_CRITICAL
        assert ack(ep.handle(g.command_long(400, 1, magic), g.peer, 0.0)).result == MAV.MAV_RESULT_ACCEPTED
        assert ep.vehicle.armed
        assert ack(ep.handle(g.command_long(400, 0), g.peer, 0.0)).result == MAV.MAV_RESULT_ACCEPTED
        assert not ep.vehicle.armed


def test_auto_needs_a_mission_and_mission_start_needs_arming():
    ep, g = endpoint(mission=Mission()), Gcs()
    ep.health = Health(nav_fresh=True, thrusters_ok=True, mission_ready=False)
    out = ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_MODE, 1, 10), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_DENIED and "no mission" in texts(out)[0]
    ep = endpoint()
    out = ep.handle(g.command_long(MAV.MAV_CMD_MISSION_START, 0, 0), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_DENIED and "disarmed" in texts(out)[0]
    ep.handle(g.command_long(400, 1), g.peer, 0.0)
    out = ep.handle(g.command_long(MAV.MAV_CMD_MISSION_START, 1, 1), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED and ep.vehicle.mode is Mode.AUTO
    assert events(out, MissionStart)[0].first_index == 1  # the mission came without a home item: seq = index
    # 0 0 (QGC's Start Mission, MAVProxy): start or resume from the current item, as ArduPilot does
    ep.vehicle.set_mode(Mode.HOLD, GOOD)
    out = ep.handle(g.command_long(MAV.MAV_CMD_MISSION_START, 0, 0), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED and events(out, MissionStart)[0].first_index is None


def test_set_mode_message_and_unknown_modes():
    ep, g = endpoint(), Gcs()
    out = ep.handle(MAV.MAVLink_set_mode_message(1, 1, 0), g.peer, 0.0)
    assert ack(out).command == MAV.MAVLINK_MSG_ID_SET_MODE and ep.vehicle.mode is Mode.MANUAL
    out = ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_MODE, 1, 99), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_DENIED and "unknown mode" in texts(out)[0]
    out = ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_MODE, 1, 12), g.peer, 0.0)  # a Rover mode QGC's menu offers
    assert ack(out).result == MAV.MAV_RESULT_DENIED and "SMART_RTL is not available" in texts(out)[0]
    out = ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_MODE, 0, 10), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_DENIED
    for number, mode in ((4, Mode.HOLD), (5, Mode.LOITER), (11, Mode.RTL), (15, Mode.GUIDED), (10, Mode.AUTO)):
        assert (
            ack(ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_MODE, 1, number), g.peer, 0.0)).result
            == MAV.MAV_RESULT_ACCEPTED
        )
        assert ep.vehicle.mode is mode


def test_every_command_gets_one_ack_unknown_is_unsupported():
    ep, g = endpoint(), Gcs()
    out = ep.handle(g.command_long(31337, 1, 2, 3), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_UNSUPPORTED
    out = ep.handle(g.command_long(400, 0.5), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_DENIED
    assert ep.handle(Gcs(target=(9, 1)).command_long(400, 1), g.peer, 0.0) == Reply()  # not us: no ack


def test_mavsdk_style_autopilot_version_request_with_nan_params():
    ep, g = endpoint(), Gcs(link=1)
    nan = math.nan
    out = ep.handle(
        g.command_long(MAV.MAV_CMD_REQUEST_MESSAGE, MAV.MAVLINK_MSG_ID_AUTOPILOT_VERSION, nan, nan, nan, nan, nan, nan),
        g.peer,
        0.0,
    )
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED
    (v,) = of_type(out, "AUTOPILOT_VERSION")
    for bit in (
        MAV.MAV_PROTOCOL_CAPABILITY_MISSION_INT,
        MAV.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
        MAV.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT,
        MAV.MAV_PROTOCOL_CAPABILITY_MAVLINK2,
        MAV.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE,
    ):
        assert v.capabilities & bit
    assert not v.capabilities & MAV.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    out = ep.handle(g.command_long(MAV.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1), g.peer, 0.0)
    assert of_type(out, "AUTOPILOT_VERSION") and ack(out).result == MAV.MAV_RESULT_ACCEPTED


@pytest.mark.parametrize("how", ["request_message", "request_protocol_version"])
def test_protocol_version_is_answered_so_qgc_keeps_mavlink_2(how):
    """QGroundControl's connect sequence (InitialConnectStateMachine::_stateRequestProtocolVersion)
    sends REQUEST_MESSAGE(PROTOCOL_VERSION) and reads max_version; unanswered, it drops the link
    to MAVLink 1 (and with it signing). Older clients send MAV_CMD_REQUEST_PROTOCOL_VERSION."""
    ep, g = endpoint(), Gcs(link=1)
    cmd = (
        g.command_long(MAV.MAV_CMD_REQUEST_MESSAGE, 300)
        if how == "request_message"
        else g.command_long(MAV.MAV_CMD_REQUEST_PROTOCOL_VERSION, 1)
    )
    out = ep.handle(cmd, g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED
    (pv,) = of_type(out, "PROTOCOL_VERSION")
    assert (pv.version, pv.min_version, pv.max_version) == (200, 100, 200)
    assert all(s.link == 1 for s in out.sends if s.msg.get_type() == "PROTOCOL_VERSION")  # to the asker
    # on the wire as the MAVLink C library frames it: MAVLink 2, id 300, 22-byte payload, CRC extra 217
    from pymavlink.generator.mavcrc import x25crc

    frame = bytes(pv.pack(MAV.MAVLink(None, 1, 1)))
    assert frame[0] == 0xFD and int.from_bytes(frame[7:10], "little") == 300
    n = frame[1]
    payload = frame[10 : 10 + n]
    # MAVLink 2 trims the payload's trailing zeros; padded back it is the 22-byte layout
    assert payload + bytes(22 - n) == struct.pack("<HHH8s8s", 200, 100, 200, bytes(8), bytes(8))
    crc = x25crc(frame[1 : 10 + n])
    crc.accumulate(bytes([217]))
    assert int.from_bytes(frame[10 + n : 12 + n], "little") == crc.crc


def test_set_message_interval_changes_the_stream():
    ep, g = endpoint(), Gcs()
    ep.tick(0.0, Snapshot(nav=NavState(0, 1.0, 2.0, 0.1, 1.0, 0.0, 0.0), home=HOME))
    out = ep.handle(g.command_long(MAV.MAV_CMD_SET_MESSAGE_INTERVAL, MAV.MAVLINK_MSG_ID_ATTITUDE, 50000), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED
    n = sum(len(of_type(ep.tick(0.01 * k), "ATTITUDE")) for k in range(1, 101))  # 1 s
    assert 19 <= n <= 21
    ep.handle(g.command_long(MAV.MAV_CMD_SET_MESSAGE_INTERVAL, MAV.MAVLINK_MSG_ID_ATTITUDE, -1), g.peer, 1.0)
    assert not any(of_type(ep.tick(1.0 + 0.1 * k), "ATTITUDE") for k in range(1, 20))
    out = ep.handle(g.command_long(MAV.MAV_CMD_SET_MESSAGE_INTERVAL, MAV.MAVLINK_MSG_ID_HEARTBEAT, -1), g.peer, 3.0)
    assert ack(out).result == MAV.MAV_RESULT_DENIED


def test_home_reposition_and_position_telemetry():
    ep, g = endpoint(), Gcs()
    nav = NavState(0.0, 10.0, -5.0, math.radians(90), 1.0, 0.0, 0.0)
    ep.tick(0.0, Snapshot(nav=nav, home=HOME))
    gp = ep.telemetry.build(MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, ep.snapshot)[0]
    lat, lon = HOME.to_latlon(10.0, -5.0)
    assert gp.lat == round(lat * 1e7) and gp.lon == round(lon * 1e7) and gp.hdg == 9000 and gp.vy == 100
    out = ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_HOME, 1), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED
    assert events(out, HomeSet)[0].home.lat_deg == pytest.approx(lat)
    assert of_type(out, "HOME_POSITION")
    ep.handle(g.command_long(400, 1), g.peer, 0.0)
    tgt = ep.missions.store.home.to_latlon(30.0, 40.0)
    out = ep.handle(
        g.command_int(MAV.MAV_CMD_DO_REPOSITION, 6, (-1, 0, 0, 0), round(tgt[0] * 1e7), round(tgt[1] * 1e7)),
        g.peer,
        0.0,
    )
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED and ep.vehicle.mode is Mode.GUIDED
    (gt,) = events(out, GuidedTarget)
    assert gt.north_m == pytest.approx(30.0, abs=0.02) and gt.east_m == pytest.approx(40.0, abs=0.02)


def test_get_home_position_is_answered_as_ardupilot_does():
    """MAV_CMD_GET_HOME_POSITION (410, MAVProxy sends it at connect): ArduPilot's GCS_Common.cpp
    answers FAILED while no home is set, else ACCEPTED and HOME_POSITION."""
    ep, g = endpoint(), Gcs()
    ep.missions.store.home = None
    ep.tick(0.0, Snapshot(nav=None, home=None))
    out = ep.handle(g.command_long(MAV.MAV_CMD_GET_HOME_POSITION), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_FAILED and not of_type(out, "HOME_POSITION")
    ep.missions.store.home = HOME
    ep.tick(1.0, Snapshot(nav=NavState(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), home=HOME))
    out = ep.handle(g.command_long(MAV.MAV_CMD_GET_HOME_POSITION), g.peer, 1.0)
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED
    (hp,) = of_type(out, "HOME_POSITION")
    assert hp.latitude == round(HOME.lat_deg * 1e7) and hp.longitude == round(HOME.lon_deg * 1e7)


def test_manual_control_only_in_manual_and_gcs_heartbeats_tracked():
    ep, g = endpoint(), Gcs(link=4)
    mc = MAV.MAVLink_manual_control_message(1, 500, 0, 0, -250, 0)
    assert ep.handle(mc, g.peer, 0.0) == Reply()
    ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_MODE, 1, 0), g.peer, 0.0)
    (mi,) = events(ep.handle(mc, g.peer, 0.5), ManualInput)
    assert (mi.surge, mi.yaw) == (0.5, -0.25)
    ep.handle(MAV.MAVLink_heartbeat_message(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3), g.peer, 7.0)
    ep.handle(MAV.MAVLink_heartbeat_message(MAV.MAV_TYPE_SUBMARINE, 0, 0, 0, 0, 3), Gcs(link=5).peer, 8.0)
    assert ep.gcs_seen == {4: 7.0}


def _rc(steer, throttle, target=1):
    chans = [65535] * 18
    chans[0], chans[2] = steer, throttle
    return MAV.MAVLink_rc_channels_override_message(target, 1, *chans)


def test_rc_overrides_steer_in_manual_on_rovers_channel_map():
    """MAVProxy's `rc 3 1700` / `rc 1 1300`: channel 3 throttle, 1 steering, 400 us from 1500 = full
    stick; 65535 leaves a channel as it was, 0 releases it (centred)."""
    ep, g = endpoint(), Gcs()
    assert ep.handle(_rc(1300, 1700), g.peer, 0.0) == Reply()  # not in MANUAL
    ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_MODE, 1, 0), g.peer, 0.0)
    (mi,) = events(ep.handle(_rc(1300, 1700), g.peer, 1.0), ManualInput)
    assert (mi.surge, mi.yaw, mi.time_s) == (0.5, -0.5, 1.0)
    (mi,) = events(ep.handle(_rc(65535, 2100), g.peer, 1.1), ManualInput)
    assert (mi.surge, mi.yaw) == (1.0, -0.5)  # clamped; yaw kept
    (mi,) = events(ep.handle(_rc(0, 65535), g.peer, 1.2), ManualInput)
    assert (mi.surge, mi.yaw) == (1.0, 0.0)  # yaw released
    assert ep.handle(_rc(1300, 1700, target=9), g.peer, 1.3) == Reply()  # for another vehicle


def test_all_default_telemetry_packs():
    from pymavlink.dialects.v20 import common as m

    ep = endpoint()
    snap = Snapshot(
        nav=NavState(0, 1.0, 2.0, -3.0, 1.0, 0.1, 0.01),
        home=HOME,
        psi_d_rad=0.3,
        xtrack_m=0.2,
        wp_dist_m=12.0,
        rpm_port=900.0,
        rpm_stbd=-300.0,
    )
    out = ep.tick(0.0, snap).sends
    names = {s.msg.get_type() for s in out}
    for want in (
        "HEARTBEAT",
        "SYS_STATUS",
        "GLOBAL_POSITION_INT",
        "LOCAL_POSITION_NED",
        "ATTITUDE",
        "VFR_HUD",
        "HOME_POSITION",
        "NAV_CONTROLLER_OUTPUT",
        "MISSION_CURRENT",
        "SERVO_OUTPUT_RAW",
        "NAMED_VALUE_FLOAT",
    ):
        assert want in names
    mav = m.MAVLink(None, 1, 1)
    for s in out:
        s.msg.pack(mav)
    servo = [s.msg for s in out if s.msg.get_type() == "SERVO_OUTPUT_RAW"][0]
    assert servo.servo1_raw == 1680 and servo.servo2_raw == 1440


def test_item0_convention_follows_its_parameter():
    from autopilot.config import Params

    ep = VehicleEndpoint(ParamStore(Params().replace(MIS_ITEM0_HOME=1)), MissionStore(MISSION, HOME))
    assert ep.missions.offset == 1
    g = Gcs()
    set_ = MAV.MAVLink_param_set_message(1, 1, b"MIS_ITEM0_HOME", 0.0, MAV.MAV_PARAM_TYPE_INT32)
    ep.handle(set_, g.peer, 0.0)
    assert ep.missions.offset == 0
    assert of_type(ep.handle(g.request_list(), g.peer, 0.0), "MISSION_COUNT")[0].count == 2


@pytest.mark.parametrize("item0,offset", [(0, 0), (1, 1)])
def test_item_reached_and_mission_current_carry_the_wire_seq(item0, offset):
    store = MissionStore(MISSION, HOME)
    ep = VehicleEndpoint(ParamStore(), store, item0=item0)
    store.start(HOME, 0)
    assert store.advance(1) == (0, 1)  # the vehicle reached item 0; item 1 is current
    out = ep.item_reached(0)
    (r,) = of_type(out, "MISSION_ITEM_REACHED")
    (c,) = of_type(out, "MISSION_CURRENT")
    assert r.seq == 0 + offset and c.seq == 1 + offset and c.total == 2 + offset
    assert c.mission_state == MAV.MISSION_STATE_ACTIVE


FTP_CASES = [  # (request opcode, reply opcode, NAK error): pymavlink.mavftp_op numbers
    (1, 128, None),  # TerminateSession: ACK
    (2, 128, None),  # ResetSessions: ACK
    (4, 129, 10),  # OpenFileRO of a file that is not there: FileNotFound
    (3, 129, 10),  # ListDirectory: FileNotFound
    (6, 129, 10),  # CreateFile: FileNotFound
    (5, 129, 4),  # ReadFile, no open session: InvalidSession
    (15, 129, 4),  # BurstReadFile: InvalidSession
    (99, 129, 7),  # no such opcode: UnknownCommand
]


@pytest.mark.parametrize("opcode,reply,err", FTP_CASES)
def test_every_ftp_request_is_answered_at_once_as_the_spec_frames_it(opcode, reply, err):
    from pymavlink.mavftp_op import FTP_OP

    ep, g = endpoint(), Gcs(link=2)
    req = bytes(FTP_OP(41, 3, opcode, 16, 0, 0, 0, bytearray(b"@PARAM/paramX.pc")).pack())
    msg = MAV.MAVLink_file_transfer_protocol_message(0, 1, 1, req + bytes(251 - len(req)))
    out = ep.handle(msg, g.peer, 0.0)
    (r,) = of_type(out, "FILE_TRANSFER_PROTOCOL")
    assert (r.target_system, r.target_component) == (g.peer.sysid, g.peer.compid)
    assert all(s.link == 2 for s in out.sends)
    seq, session, op, size, req_op = struct.unpack_from("<HBBBB", bytes(r.payload))
    assert (seq, session, op, req_op) == (42, 3, reply, opcode)  # seq + 1, the same session
    assert (size, bytes(r.payload)[12] if size else None) == ((1, err) if err is not None else (0, None))
    r.pack(MAV.MAVLink(None, 1, 1))


def _ftp(ep, g, seq, session, opcode, size=0, offset=0, data=None):
    from pymavlink.mavftp_op import FTP_OP

    req = bytes(FTP_OP(seq, session, opcode, size, 0, 0, offset, bytearray(data) if data else None).pack())
    out = ep.handle(MAV.MAVLink_file_transfer_protocol_message(0, 1, 1, req + bytes(251 - len(req))), g.peer, 0.0)
    replies = []
    for r in of_type(out, "FILE_TRANSFER_PROTOCOL"):
        raw = bytes(r.payload)
        rseq, rsession, rop, rsize, rreq, burst, _, rofs = struct.unpack_from("<HBBBBBBI", raw)
        replies.append((rseq, rsession, rop, rreq, burst, rofs, raw[12 : 12 + rsize]))
    return replies


@pytest.mark.parametrize("with_defaults", [False, True])
def test_mavproxy_s_parameter_file_over_ftp_is_every_parameter_as_ardupilot_packs_it(with_defaults):
    """Open @PARAM/param.pck as MAVProxy does, burst-read it to the end, decode it with MAVProxy's
    own decoder (param_ftp.py): every parameter, its value (and its default)."""
    param_ftp = pytest.importorskip("MAVProxy.modules.lib.param_ftp")
    from autopilot.config import PARAMS

    ep, g = endpoint(), Gcs()
    ep.params.store.replace(ep.params.store.params.replace(LOS_DELTA=4.5, WP_FILLET=0))
    path = b"@PARAM/param.pck" + (b"?withdefaults=1" if with_defaults else b"")
    ((seq, session, opc, req, _, _, size),) = _ftp(ep, g, 7, 2, 4, len(path), 0, path)
    assert (seq, session, opc, req) == (8, 2, 128, 4)
    total = struct.unpack("<I", size)[0]
    got, offset, n = b"", 0, 9
    while True:
        replies = _ftp(ep, g, n, 2, 15, 239, offset)
        n += 1
        if replies[-1][2] == 129:  # NAK: the end of the file
            assert replies[-1][6] == bytes([6]) and len(replies) == 1
            break
        assert all(r[5] == offset + 239 * k for k, r in enumerate(replies)) and replies[-1][4] == 1
        got += b"".join(r[6] for r in replies)
        offset += sum(len(r[6]) for r in replies)
        if len(replies[-1][6]) < 239:
            break
    assert len(got) == total
    pdata = param_ftp.ftp_param_decode(got)
    values = {name.decode(): v for name, v, _ in pdata.params}
    assert list(values) == [s.name for s in PARAMS]
    assert values["LOS_DELTA"] == 4.5 and values["WP_FILLET"] == 0 and values["WP_RADIUS"] == 2.0
    if with_defaults:
        defaults = {name.decode(): v for name, v, _ in pdata.defaults}
        assert defaults["LOS_DELTA"] == 6.0 and defaults["WP_FILLET"] == 1 and defaults["WP_RADIUS"] == 2.0
    else:
        assert pdata.defaults is None
    # ReadFile reads the same; past the end: EOF; a closed session: InvalidSession
    (r,) = _ftp(ep, g, 50, 2, 5, 100, 10)
    assert r[2] == 128 and r[6] == got[10:110]
    assert _ftp(ep, g, 51, 2, 5, 100, total)[0][6] == bytes([6])
    _ftp(ep, g, 52, 2, 1)
    assert _ftp(ep, g, 53, 2, 5, 100, 0)[0][6] == bytes([4])


def _qgc_path(uri: str) -> str:
    """What QGC's FTPManager::_parseURI makes of an mftp:// URI: the scheme off with the slash
    kept, a leading [;comp=N] off."""
    import re

    p = "/" + uri[len("mftp://") :] if uri.lower().startswith("mftp://") else uri
    return re.sub(r"^/??\[;comp=\d+\]", "", p)


def _ftp_get(ep, g, path: str, session: int = 5) -> bytes:
    """A whole file as QGC's FTPManager reads it: open, burst-read to the end."""
    data = path.encode()
    ((_, _, opc, _, _, _, size),) = _ftp(ep, g, 1, session, 4, len(data), 0, data)
    assert opc == 128, f"open {path}: NAK"
    total, got, n = struct.unpack("<I", size)[0], b"", 2
    while len(got) < total:
        replies = _ftp(ep, g, n, session, 15, 239, len(got))
        n += 1
        got += b"".join(r[6] for r in replies if r[2] == 128)
        if replies[-1][2] == 129:
            break
    _ftp(ep, g, n, session, 1)
    return got


def test_qgc_finds_every_parameter_s_metadata_through_component_metadata_and_ftp():
    """QGC's ComponentInformationManager: REQUEST_MESSAGE(COMPONENT_METADATA) -> the general file's
    mftp:// URI and CRC -> its metadataTypes -> the parameter file (CompInfoParam's schema): every
    parameter of the table with its description, unit, range, default and group."""
    import json
    import zlib

    from autopilot.config import PARAMS

    ep, g = endpoint(), Gcs()
    out = ep.handle(g.command_long(MAV.MAV_CMD_REQUEST_MESSAGE, 397), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED
    (meta,) = [s.msg for s in out.sends if s.msg.get_msgId() == 397]
    from pymavlink.mavutil import x25crc

    frame = bytes(meta.pack(MAV.MAVLink(None, 1, 1)))  # MAVLink 2: trailing zeros of the 108 bytes cut
    n = frame[1]
    assert frame[0] == 0xFD and len(frame) == 10 + n + 2 and int.from_bytes(frame[7:10], "little") == 397
    crc = x25crc(frame[1 : 10 + n])
    crc.accumulate(bytes([182]))  # CRC extra of common.xml's COMPONENT_METADATA
    assert int.from_bytes(frame[10 + n : 12 + n], "little") == crc.crc
    assert frame[18 : 10 + n].rstrip(b"\0").decode() == meta.uri
    general = _ftp_get(ep, g, _qgc_path(meta.uri))
    assert zlib.crc32(general) == meta.file_crc
    doc = json.loads(general)
    assert doc["version"] == 1
    (ptype,) = [t for t in doc["metadataTypes"] if t["type"] == 1]
    params = _ftp_get(ep, g, _qgc_path(ptype["uri"]))
    assert zlib.crc32(params) == ptype["fileCrc"]
    pdoc = json.loads(params)
    assert pdoc["version"] == 1
    by_name = {p["name"]: p for p in pdoc["parameters"]}
    assert list(by_name) == [s.name for s in PARAMS]
    for s in PARAMS:
        p = by_name[s.name]
        assert p["type"] in ("Float", "Int32") and p["shortDesc"] and p["min"] == s.min and p["max"] == s.max
        assert p["default"] == s.default and p["group"] and p.get("units", "") == s.unit
    assert by_name["PILOT_CTRL"]["values"][0] == {"value": 0, "description": "ds-adrc"}
    assert by_name["LOS_DELTA"]["units"] == "m" and by_name["LOS_DELTA"]["group"] == "guidance"


def test_ftp_replies_and_requests_for_others_get_no_answer():
    from pymavlink.mavftp_op import FTP_OP

    ep, g = endpoint(), Gcs()
    ack = bytes(FTP_OP(1, 0, 128, 0, 4, 0, 0, None).pack())
    assert (
        ep.handle(MAV.MAVLink_file_transfer_protocol_message(0, 1, 1, ack + bytes(251 - len(ack))), g.peer, 0.0)
        == Reply()
    )
    req = bytes(FTP_OP(1, 0, 4, 0, 0, 0, 0, None).pack())
    assert (
        ep.handle(MAV.MAVLink_file_transfer_protocol_message(0, 7, 1, req + bytes(251 - len(req))), g.peer, 0.0)
        == Reply()
    )


def test_sys_status_reports_no_fence_and_no_breach():
    """No fence present or enabled, and the GEOFENCE health bit set (none breached), as ArduPilot
    reports it: MAVProxy's fence module starts healthy and announced "fence breach" otherwise."""
    ep = endpoint()
    (st,) = of_type(ep.tick(0.0, Snapshot(nav_ok=True, thrusters_ok=False)), "SYS_STATUS")
    fence, gps, motors = (
        MAV.MAV_SYS_STATUS_GEOFENCE,
        MAV.MAV_SYS_STATUS_SENSOR_GPS,
        MAV.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS,
    )
    assert not st.onboard_control_sensors_present & fence and not st.onboard_control_sensors_enabled & fence
    assert st.onboard_control_sensors_health & fence
    assert st.onboard_control_sensors_health & gps and not st.onboard_control_sensors_health & motors


def _position_target(lat, lon, frame=6, mask=0b110111111000, target=(1, 1)):
    return MAV.MAVLink_set_position_target_global_int_message(
        0, *target, frame, mask, int(lat * 1e7), int(lon * 1e7), 0.0, 0, 0, 0, 0, 0, 0, 0, 0
    )


def test_a_position_target_in_guided_is_a_go_to_and_elsewhere_refused_with_the_reason():
    ep, g = endpoint(), Gcs()
    ep.snapshot = Snapshot(origin=HOME)
    lat, lon = HOME.to_latlon(30.0, -40.0)
    out = ep.handle(_position_target(lat, lon), g.peer, 0.0)
    assert events(out) == [] and "only while armed in GUIDED" in texts(out)[0]
    ep.vehicle.arm(GOOD)
    ep.vehicle.set_mode(Mode.GUIDED, GOOD)
    (tgt,) = events(ep.handle(_position_target(lat, lon), g.peer, 0.0), GuidedTarget)
    assert (tgt.north_m, tgt.east_m) == (pytest.approx(30.0, abs=0.02), pytest.approx(-40.0, abs=0.02))
    assert tgt.speed_ms < 0  # the cruise speed
    velocity_only = 0b110111000111
    assert "no position" in texts(ep.handle(_position_target(lat, lon, mask=velocity_only), g.peer, 0.0))[0]
    assert "not global" in texts(ep.handle(_position_target(lat, lon, frame=1), g.peer, 0.0))[0]
    assert ep.handle(_position_target(lat, lon, target=(7, 1)), g.peer, 0.0) == Reply()  # not us


def test_change_speed_above_the_limit_is_clamped_with_a_statustext_as_ardupilot_does():
    ep, g = endpoint(), Gcs()
    out = ep.handle(g.command_long(MAV.MAV_CMD_DO_CHANGE_SPEED, 1, 10.0, -1, 0), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED and "clamped to 3" in texts(out)[0]
    assert events(out, SpeedChange)[0].speed_ms == 3.0
    out = ep.handle(g.command_long(MAV.MAV_CMD_DO_CHANGE_SPEED, 1, 0.0, -1, 0), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_DENIED


def test_qgc_go_to_location_on_ardupilot_is_a_guided_mission_item_with_current_2():
    """QGC's APMFirmwarePlugin::guidedModeGotoLocation: mode Guided, then writeArduPilotGuidedMissionItem
    (a MISSION_ITEM_INT, current = 2, frame GLOBAL_RELATIVE_ALT); it waits for MISSION_ACK."""
    ep, g = endpoint(), Gcs()
    lat, lon = HOME.to_latlon(30.0, 40.0)
    item = g.item_int(0, lat, lon, frame=3, current=2)
    out = ep.handle(item, g.peer, 0.0)
    (a,) = of_type(out, "MISSION_ACK")
    assert a.type == MAV.MAV_MISSION_ERROR and not events(out, GuidedTarget) and "GUIDED" in "".join(texts(out))
    ep.handle(g.command_long(400, 1), g.peer, 0.0)
    ep.handle(g.command_long(MAV.MAV_CMD_DO_SET_MODE, 1, 15), g.peer, 0.0)
    out = ep.handle(item, g.peer, 0.1)
    (a,) = of_type(out, "MISSION_ACK")
    (gt,) = events(out, GuidedTarget)
    assert a.type == MAV.MAV_MISSION_ACCEPTED and (a.target_system, a.target_component) == (255, 190)
    assert gt.north_m == pytest.approx(30.0, abs=0.02) and gt.east_m == pytest.approx(40.0, abs=0.02)
    assert ep.missions.store.mission == MISSION  # the mission untouched
    (a,) = of_type(ep.handle(g.item_int(0, lat, lon, frame=3, current=3), g.peer, 0.2), "MISSION_ACK")
    assert a.type == MAV.MAV_MISSION_ACCEPTED  # an altitude change: nothing to do in the horizontal plane


@pytest.mark.parametrize(
    "motor,port,stbd,vert", [(1, 1, 1, 0), (2, 1, -1, 0), (3, 1, 0, 0), (4, 0, 1, 0), (5, 0, 0, 1)]
)
def test_motor_test_numbers_the_motors_as_ardupilot_rover_and_is_bounded(motor, port, stbd, vert):
    """Rover's 1-4; 5 is the vertical thruster (Rover's mainsail), positive pushing down."""
    from autopilot.core.vehicle.requests import MotorTest

    ep, g = endpoint(), Gcs()
    out = ep.handle(g.command_long(MAV.MAV_CMD_DO_MOTOR_TEST, motor, 0, 20.0, 3.0, 1, 0), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_ACCEPTED
    (mt,) = events(out, MotorTest)
    assert (mt.port, mt.stbd, mt.vert, mt.duration_s) == (0.2 * port, 0.2 * stbd, 0.2 * vert, 3.0)
    out = ep.handle(
        g.command_long(MAV.MAV_CMD_DO_MOTOR_TEST, motor, 1, 1100.0, 60.0, 0, 0), g.peer, 0.0
    )  # PWM full astern
    (mt,) = events(out, MotorTest)
    assert (mt.port, mt.stbd, mt.duration_s) == (
        -0.3 * port,
        -0.3 * stbd,
        10.0,
    )  # MOT_TEST_MAX 30 %, MOT_TEST_TMAX 10 s
    assert "cut to -30 %" in "".join(texts(out)) and "cut to 10 s" in "".join(texts(out))


def test_motor_test_refused_armed_unknown_motor_or_type():
    ep, g = endpoint(), Gcs()
    for args, needle in (
        ((6, 0, 10, 1), "motor 6 does not exist"),
        ((1, 2, 10, 1), "throttle type 2"),
        ((1, 0, 10, 1, 4), "one motor at a time"),
    ):
        out = ep.handle(g.command_long(MAV.MAV_CMD_DO_MOTOR_TEST, *args), g.peer, 0.0)
        assert ack(out).result == MAV.MAV_RESULT_DENIED and needle in "".join(texts(out))
    ep.handle(g.command_long(400, 1), g.peer, 0.0)
    out = ep.handle(g.command_long(MAV.MAV_CMD_DO_MOTOR_TEST, 1, 0, 10, 1), g.peer, 0.0)
    assert ack(out).result == MAV.MAV_RESULT_DENIED and "disarmed" in "".join(texts(out))


def test_the_onboard_estimators_health_goes_out_as_ardupilot_sends_it():
    """EKF_STATUS_REPORT (ardupilotmega #193): flags per the estimator's state and the test ratios;
    SYS_STATUS names the AHRS and the DVL (a vision position source, as ArduSub's) in place of a GPS."""
    from pymavlink.dialects.v20 import ardupilotmega as apm

    from autopilot.core.navigation.estimator import EstimatorStatus

    ep = endpoint()
    assert not of_type(ep.tick(0.0, Snapshot(nav_ok=True)), "EKF_STATUS_REPORT")  # ODOMETRY: not ours to report
    lock = EstimatorStatus(True, True, True, 0.1, 0.4, 0.05, 1.0, gps=None)
    (r,) = of_type(ep.tick(10.0, Snapshot(nav_ok=True, estimator=lock)), "EKF_STATUS_REPORT")
    want = (
        apm.EKF_ATTITUDE
        | apm.EKF_VELOCITY_HORIZ
        | apm.EKF_POS_HORIZ_REL
        | apm.EKF_POS_HORIZ_ABS
        | apm.EKF_PRED_POS_HORIZ_REL
        | apm.EKF_PRED_POS_HORIZ_ABS
    )
    assert r.flags == want and (r.velocity_variance, r.pos_horiz_variance, r.compass_variance) == pytest.approx(
        (0.4, 0.05, 0.1)
    )
    r.pack(apm.MAVLink(None, 1, 1))
    lost = EstimatorStatus(True, False, True, 0.1, 0.4, 0.05, 1.0, gps=False)
    out = ep.tick(20.0, Snapshot(nav_ok=True, estimator=lost))
    (r,) = of_type(out, "EKF_STATUS_REPORT")
    assert not r.flags & apm.EKF_VELOCITY_HORIZ and r.flags & apm.EKF_POS_HORIZ_REL
    (st,) = of_type(out, "SYS_STATUS")
    ahrs, dvl, gps = MAV.MAV_SYS_STATUS_AHRS, MAV.MAV_SYS_STATUS_SENSOR_VISION_POSITION, MAV.MAV_SYS_STATUS_SENSOR_GPS
    assert st.onboard_control_sensors_present & (ahrs | dvl | gps) == ahrs | dvl | gps
    assert st.onboard_control_sensors_health & (ahrs | dvl | gps) == ahrs  # no lock, no recent fix


def test_the_acoustic_fix_goes_out_as_gps2_raw_and_the_current_as_named_values():
    """GPS2_RAW (common #124) carries the last acoustic fix where it put the vehicle, h_acc its
    sigma in mm, 2D fix while taken and recent, NO_FIX once refused; NAMED_VALUE_FLOAT cur_n,
    cur_e, cur_sd and pos_sd carry the estimator's current and sigmas."""
    from autopilot.core.navigation.estimator import AcousticReport, EstimatorStatus

    ep = endpoint()
    fix = AcousticReport(99.0, 100.0, -50.0, 1.2, True)
    st = EstimatorStatus(
        True,
        True,
        True,
        0.1,
        0.4,
        0.05,
        1.0,
        current_n_ms=0.25,
        current_e_ms=-0.1,
        current_sigma_ms=0.02,
        heading_bias_rad=math.radians(0.2),
        heading_bias_sigma_rad=math.radians(0.05),
        acoustic=fix,
    )
    out = ep.tick(100.0, Snapshot(time_s=100.0, nav_ok=True, origin=HOME, estimator=st))
    (g,) = of_type(out, "GPS2_RAW")
    lat, lon = HOME.to_latlon(100.0, -50.0)
    assert (g.lat, g.lon) == (round(lat * 1e7), round(lon * 1e7)) and g.h_acc == 1200 and g.time_usec == 99_000_000
    assert g.fix_type == MAV.GPS_FIX_TYPE_2D_FIX and g.eph == 65535  # HDOP means nothing acoustic: unknown
    g.pack(MAV.MAVLink(None, 1, 1))
    values = {m.name: m.value for m in of_type(out, "NAMED_VALUE_FLOAT")}
    named = ("cur_n", "cur_e", "cur_sd", "pos_sd", "hdg_bias", "hdg_sd")
    assert tuple(values[k] for k in named) == pytest.approx((0.25, -0.1, 0.02, 1.0, 0.2, 0.05))
    refused = EstimatorStatus(
        True, True, True, 0.1, 0.4, 0.05, 1.0, acoustic=AcousticReport(101.0, 0.0, 0.0, 1.0, False)
    )
    (g,) = of_type(ep.tick(102.0, Snapshot(time_s=102.0, nav_ok=True, origin=HOME, estimator=refused)), "GPS2_RAW")
    assert g.fix_type == MAV.GPS_FIX_TYPE_NO_FIX
    assert not of_type(
        ep.tick(
            110.0,
            Snapshot(
                time_s=110.0, nav_ok=True, origin=HOME, estimator=EstimatorStatus(True, True, True, 0.1, 0.4, 0.05, 1.0)
            ),
        ),
        "GPS2_RAW",
    )  # no acoustic positioning: no GPS2_RAW


def test_a_mission_uploaded_between_two_ticks_can_be_started_at_once():
    """MAVSDK sends the AUTO mode change as soon as its upload is acknowledged, before the next
    control tick refreshes the health: the endpoint checks the mission it has, not the tick's
    picture of it (CI saw `AUTO refused: no mission with a waypoint` once)."""
    ep = endpoint(
        health=Health(nav_fresh=True, thrusters_ok=True, mission_ready=False, home_set=True), mission=Mission(())
    )
    assert (
        ep.commands.target.cmd_set_mode(MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(Mode.AUTO)).result
        == MAV.MAV_RESULT_DENIED
    )
    ep.missions.store.replace(MISSION)  # the upload completes; no tick since
    assert (
        ep.commands.target.cmd_set_mode(MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(Mode.AUTO)).result
        == MAV.MAV_RESULT_ACCEPTED
    )


def test_each_packet_of_a_burst_has_its_own_sequence_number_as_ardupilot_counts_them():
    """ArduPilot's GCS_FTP.cpp: the first reply request seq + 1, then + 1 a packet (MAVSDK drops a
    burst reply whose number it has already seen)."""
    ep, g = endpoint(), Gcs()
    path = b"@META/parameter.json"
    _ftp(ep, g, 100, 3, 4, len(path), 0, path)
    replies = _ftp(ep, g, 200, 3, 15, 239, 0)
    assert len(replies) > 2 and [r[0] for r in replies] == [201 + k for k in range(len(replies))]
    assert [r[4] for r in replies] == [0] * (len(replies) - 1) + [1]  # burst_complete on the last only


def test_list_directory_as_ardupilot_lists_it_and_every_listed_file_opens_at_its_size():
    """ListDirectory (GCS_FTP.cpp list_dir): ``D<name>\\0`` and ``F<name>\\t<size>\\0`` entries, the
    request's offset entries skipped, NAK EndOfFile when none are left, FileNotFound for a
    path that is not a directory."""
    from autopilot.protocol import metadata

    ep, g = endpoint(), Gcs()

    def listing(path: bytes, offset: int = 0):
        (r,) = _ftp(ep, g, 10, 1, 3, len(path) + 1, offset, path + b"\0")
        return r

    root = listing(b"/")
    assert root[2] == 128 and root[3] == 3 and root[6] == b"D@META\0D@PARAM\0"
    assert listing(b"", 1)[6] == b"D@PARAM\0"  # the root without the slash too; one skipped
    eof = listing(b"/", 2)
    assert eof[2] == 129 and eof[6] == bytes([6])
    meta = listing(b"@META/")
    entries = [e for e in meta[6].split(b"\0") if e]
    assert [e.split(b"\t")[0] for e in entries] == [b"Fgeneral.json", b"Fparameter.json"]
    for e in entries:
        name, size = e[1:].split(b"\t")
        assert (
            int(size)
            == len(_ftp_get(ep, g, f"@META/{name.decode()}"))
            == len(metadata.FILES[f"@META/{name.decode()}"]())
        )
    (param,) = [e for e in listing(b"@PARAM")[6].split(b"\0") if e]
    assert param.split(b"\t")[0] == b"Fparam.pck" and int(param.split(b"\t")[1]) == len(
        _ftp_get(ep, g, "@PARAM/param.pck")
    )
    nope = listing(b"@NOPE")
    assert nope[2] == 129 and nope[6] == bytes([10])


def test_endpoint_refuses_a_disarmed_only_parameter_once_armed():
    ep, g = endpoint(), Gcs()
    set_rpm = MAV.MAVLink_param_set_message(1, 1, b"THR_MAX_RPM", 1500.0, MAV.MAV_PARAM_TYPE_REAL32)
    assert ack(ep.handle(g.command_long(400, 1), g.peer, 0.0)).result == MAV.MAV_RESULT_ACCEPTED
    out = ep.handle(set_rpm, g.peer, 0.1)
    assert "cannot change while armed" in texts(out)[0] and ep.params.store.params["THR_MAX_RPM"] == 2000.0
    ep.handle(g.command_long(400, 0), g.peer, 0.2)
    ep.handle(set_rpm, g.peer, 0.3)
    assert ep.params.store.params["THR_MAX_RPM"] == 1500.0


def test_sys_status_reports_the_depth_sensor_as_ardusub_does():
    """ABSOLUTE_PRESSURE present and enabled with a depth sensor configured, healthy while its
    depth is fresh (ArduSub's GCS_MAVLINK_Sub); absent without one."""
    ep, p = endpoint(), MAV.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    for k, (snap, present, healthy) in enumerate(
        (
            (Snapshot(), False, False),
            (Snapshot(depth_present=True), True, False),
            (Snapshot(depth_present=True, depth_ok=True), True, True),
        )
    ):
        (st,) = of_type(ep.tick(2.0 * k, snap), "SYS_STATUS")  # (once a second)
        assert bool(st.onboard_control_sensors_present & p) == present
        assert bool(st.onboard_control_sensors_enabled & p) == present
        assert bool(st.onboard_control_sensors_health & p) == healthy


def test_a_go_to_points_relative_altitude_is_its_depth_as_ardusub_reads_it():
    ep, g = endpoint(), Gcs()
    ep.snapshot = Snapshot(origin=HOME)
    ep.vehicle.arm(GOOD)
    ep.vehicle.set_mode(Mode.GUIDED, GOOD)
    lat, lon = HOME.to_latlon(30.0, -40.0)

    def target(alt, frame=6, mask=0b110111111000):
        msg = _position_target(lat, lon, frame=frame, mask=mask)
        msg.alt = alt
        return ep.handle(msg, g.peer, 0.0)

    assert events(target(-4.0), GuidedTarget)[0].depth_m == 4.0
    assert events(target(0.0), GuidedTarget)[0].depth_m is None  # 0 keeps the depth
    assert events(target(-4.0, frame=5), GuidedTarget)[0].depth_m is None  # AMSL: no depth
    assert events(target(-4.0, mask=0b110111111100), GuidedTarget)[0].depth_m is None  # Z ignored
    out = target(2.0)
    assert events(out) == [] and "altitude above home must be negative, got 2 m" in "".join(texts(out))
    out = target(-60.0)
    assert events(out) == [] and "beyond DEPTH_MAX (50 m)" in "".join(texts(out))
    # QGC's go-to (MISSION_ITEM_INT current = 2) the same
    (gt,) = events(ep.handle(g.item_int(0, lat, lon, frame=6, current=2, z=-3.0), g.peer, 0.0), GuidedTarget)
    assert gt.depth_m == 3.0
    (a,) = of_type(ep.handle(g.item_int(0, lat, lon, frame=6, current=2, z=5.0), g.peer, 0.0), "MISSION_ACK")
    assert a.type == MAV.MAV_MISSION_INVALID_PARAM7
