"""MAVLink 2 signing: unsigned, wrong-key, replayed and forged-timestamp frames are refused."""

import time

import pytest
from helpers import VehicleThread, free_port, gcs, hello, mavutil, wait
from pymavlink.dialects.v20 import common as m

from autopilot.config import ConfigError
from autopilot.runtime.signing import VerifyingMAVLink, load_key, make_mavlink, signing_timestamp

KEY = bytes(range(32))
WRONG = bytes(32 * [7])


def signed_frame(key, msg, timestamp, sysid=255, compid=190, link_id=0):
    tx = m.MAVLink(None, sysid, compid)
    tx.signing.secret_key, tx.signing.sign_outgoing = key, True
    tx.signing.timestamp, tx.signing.link_id = timestamp, link_id
    return bytes(msg.pack(tx))


def receiver(cls):
    rx = cls(None, 1, 1)
    rx.robust_parsing = True
    rx.signing.secret_key = KEY
    rx.signing.timestamp = signing_timestamp()
    rx.signing.allow_unsigned_callback = lambda mav, mid: False
    return rx


def ping():
    return m.MAVLink_param_request_list_message(1, 1)


def test_forged_future_timestamp_does_not_lock_out_the_genuine_sender():
    now = signing_timestamp()
    forged = signed_frame(WRONG, ping(), now + 10**9)  # wrong key, far-future timestamp
    genuine = signed_frame(KEY, ping(), now + 10)
    # pymavlink 2.4.50 itself: the forged frame's timestamp is kept, the genuine one is then "old"
    stock = receiver(m.MAVLink)
    assert stock.parse_char(forged).get_type() == "BAD_DATA"
    assert stock.parse_char(genuine).get_type() == "BAD_DATA"
    # ours: the forgery changes nothing
    ours = receiver(VerifyingMAVLink)
    assert ours.parse_char(forged).get_type() == "BAD_DATA"
    assert ours.parse_char(genuine).get_type() == "PARAM_REQUEST_LIST"


def test_replay_and_old_streams_are_refused():
    now = signing_timestamp()
    rx = receiver(VerifyingMAVLink)
    frame = signed_frame(KEY, ping(), now + 5)
    assert rx.parse_char(frame).get_type() == "PARAM_REQUEST_LIST"
    assert rx.parse_char(frame).get_type() == "BAD_DATA"  # the same frame again
    stale = signed_frame(KEY, ping(), now - 10 * 6000 * 1000, sysid=200)  # a new stream 10 min old
    assert rx.parse_char(stale).get_type() == "BAD_DATA"


def test_unsigned_only_heartbeat_passes():
    rx = make_mavlink(1, 1, KEY)
    tx = m.MAVLink(None, 255, 190)
    hb = m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
    assert rx.parse_char(bytes(hb.pack(tx))).get_type() == "HEARTBEAT"
    assert rx.parse_char(bytes(ping().pack(tx))).get_type() == "BAD_DATA"


def test_key_loading(tmp_path):
    assert load_key(KEY.hex()) == KEY
    f = tmp_path / "key"
    f.write_text(KEY.hex().upper() + "\n")
    assert load_key(str(f)) == KEY
    with pytest.raises(ConfigError, match="64 hex"):
        load_key("abcd")
    f.write_text("zz" * 32)
    with pytest.raises(ConfigError, match="64 hex"):
        load_key(str(f))


def test_signed_vehicle_over_udp(tmp_path):
    port = free_port()
    with VehicleThread([f"udpin:127.0.0.1:{port}"], tmp_path, key=KEY) as v:
        plain = gcs(f"udpout:127.0.0.1:{port}")
        hb = hello(plain)  # the vehicle's heartbeat is signed; a GCS without the key still sees it
        assert hb.type == mavutil.mavlink.MAV_TYPE_SURFACE_BOAT
        assert v.endpoint.gcs_seen  # our unsigned heartbeat was let through
        before = v.endpoint.missions.store.mission
        for _kind, conn in (("unsigned", plain), ("wrong key", gcs(f"udpout:127.0.0.1:{port}", WRONG))):
            # every write path: parameter, command (int and long), mode, mission, manual control
            conn.mav.param_set_send(1, 1, b"WP_RADIUS", 3.0, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
            conn.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
            conn.mav.command_int_send(1, 1, 0, 176, 0, 0, 1, 0, 0, 0, 0, 0, 0)
            conn.mav.set_mode_send(1, 1, 0)
            conn.mav.mission_clear_all_send(1, 1, 0)
            conn.mav.mission_count_send(1, 1, 1, 0)
            conn.mav.manual_control_send(1, 1000, 0, 0, 0, 0)
        time.sleep(0.5)
        assert v.endpoint.params.store.params["WP_RADIUS"] == 2.0 and not v.endpoint.vehicle.armed
        assert v.endpoint.vehicle.mode == 4 and v.endpoint.missions.store.mission is before
        assert not v.endpoint.missions.upload_in_progress
        link = next(iter(v.service.links.links.values()))
        assert link.counters["rejected_signature"] >= 14
        good = gcs(f"udpout:127.0.0.1:{port}", KEY)
        hello(good)
        good.mav.param_set_send(1, 1, b"WP_RADIUS", 3.0, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
        pv = wait(good, "PARAM_VALUE", 3.0, lambda mm: mm.param_id == "WP_RADIUS" and mm.param_value == 3.0)
        assert pv is not None and pv.get_signed()
        for c in (plain, good):
            c.close()
