"""The real link layer on loopback with pymavlink as the GCS, over UDP and TCP."""

import math
import time

import pytest
from helpers import HOME, VehicleThread, download, free_port, gcs, hello, mavutil, upload, wait

from autopilot.config import SPECS, ConfigError
from autopilot.runtime.links import LinkSpec

PTS = [HOME.to_latlon(5.0 * k, 3.0 * math.sin(k)) for k in range(1, 101)]


@pytest.mark.parametrize("transport", ["udp", "tcp"])
def test_mission_params_and_commands_over_loopback(tmp_path, transport):
    if transport == "udp":
        port = free_port()
        vehicle_url, gcs_url = f"udpout:127.0.0.1:{port}", f"udpin:127.0.0.1:{port}"  # QGC style
    else:
        port = free_port(mavutil.socket.SOCK_STREAM) if hasattr(mavutil, "socket") else free_port(1)
        vehicle_url, gcs_url = f"tcpin:127.0.0.1:{port}", f"tcp:127.0.0.1:{port}"
    with VehicleThread([vehicle_url], tmp_path):
        conn = gcs(gcs_url)
        hb = hello(conn)
        assert hb.type == mavutil.mavlink.MAV_TYPE_SURFACE_BOAT and hb.get_srcComponent() == 1
        t0 = time.monotonic()
        assert upload(conn, PTS) == mavutil.mavlink.MAV_MISSION_ACCEPTED
        upload_s = time.monotonic() - t0
        items = download(conn)
        assert len(items) == 100
        assert [(i.x, i.y) for i in items] == [(round(a * 1e7), round(b * 1e7)) for a, b in PTS]
        conn.mav.param_request_list_send(1, 1)
        names = set()
        end = time.monotonic() + 5
        while len(names) < len(SPECS) and time.monotonic() < end:
            m = wait(conn, "PARAM_VALUE", 1.0)
            if m is not None:
                names.add(m.param_id)
        assert names == set(SPECS)
        conn.mav.param_set_send(1, 1, b"LOS_DELTA", 4.5, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
        pv = wait(conn, "PARAM_VALUE", 3.0, lambda m: m.param_id == "LOS_DELTA")
        assert pv.param_value == 4.5
        conn.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = wait(conn, "COMMAND_ACK", 3.0)
        assert ack.command == 400 and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED
        assert (ack.target_system, ack.target_component) == (255, 190)
        conn.close()
    print(f"\n{transport}: 100-item upload took {upload_s * 1000:.0f} ms")
    # a restart finds the mission and the parameter where they were
    with VehicleThread([vehicle_url], tmp_path) as v:
        assert len(v.endpoint.missions.store.mission) == 100
        assert v.endpoint.params.store.params["LOS_DELTA"] == 4.5


def test_mavproxy_style_gcs_that_answers_only_legacy_requests(tmp_path):
    port = free_port()
    with VehicleThread([f"udpin:127.0.0.1:{port}"], tmp_path) as v:
        conn = gcs(f"udpout:127.0.0.1:{port}")
        hello(conn)
        assert upload(conn, PTS[:3], timeout=6.0, legacy=True) == mavutil.mavlink.MAV_MISSION_ACCEPTED
        assert len(v.endpoint.missions.store.mission) == 3
        conn.close()


def test_read_only_link_streams_but_does_not_write(tmp_path):
    port = free_port()
    with VehicleThread([f"udpin:127.0.0.1:{port},ro"], tmp_path) as v:
        conn = gcs(f"udpout:127.0.0.1:{port}")
        hello(conn)
        conn.mav.param_set_send(1, 1, b"LOS_DELTA", 4.5, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
        conn.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        assert wait(conn, ["PARAM_VALUE", "COMMAND_ACK"], 1.0) is None
        conn.mav.param_request_read_send(1, 1, b"LOS_DELTA", -1)
        assert wait(conn, "PARAM_VALUE", 2.0).param_value == SPECS["LOS_DELTA"].default
        link = next(iter(v.service.links.links.values()))
        assert link.counters["rejected_readonly"] == 2 and not v.endpoint.vehicle.armed
        conn.close()


@pytest.mark.parametrize(
    "url,needle",
    [
        ("udp:1.2.3.4:5", "expected udpout"),
        ("tcpin:127.0.0.1:x", "not a number"),
        ("udpout:127.0.0.1:99999", "out of range"),
        ("udpin:127.0.0.1:14550,rw", "unknown option"),
        ("/dev/ttyACM0,115200,rw", "expected serial:DEVICE:BAUD"),
        ("serial:/dev/ttyUSB0:10", "baud rate 10 out of range"),
    ],
)
def test_bad_link_strings(url, needle):
    with pytest.raises(ConfigError, match=needle):
        LinkSpec.parse(url)


def test_a_broadcast_is_tapped_once_however_many_links():
    """The .tlog records what the vehicle said, not how many links it said it on."""
    import asyncio

    from pymavlink.dialects.v20 import common as m

    from autopilot.runtime.links import LinkManager

    frames = []

    async def run():
        mgr = LinkManager(
            [f"udpout:127.0.0.1:{free_port()}", f"udpout:127.0.0.1:{free_port()}"],
            1,
            1,
            lambda msg, peer: None,
            tap=frames.append,
        )
        await mgr.start()
        try:
            mgr.send(m.MAVLink_heartbeat_message(12, 3, 0, 0, 3, 3))
            assert len(frames) == 1
            first = next(iter(mgr.links))
            mgr.send(m.MAVLink_heartbeat_message(12, 3, 0, 0, 3, 3), link=first)  # to one link: tapped too
            assert len(frames) == 2
            assert all(lk.counters["tx"] >= 1 for lk in mgr.links.values())  # but sent on both
        finally:
            await mgr.close()

    asyncio.run(run())


def test_a_polled_nav_link_hands_each_datagram_over_at_the_tick_with_its_kernel_arrival_time():
    """PolledUdpIn: nothing is read until poll(); then every ODOMETRY, in order, each stamped with
    when the kernel received it (after it was sent, not later than the poll), at most
    max_datagrams a poll."""
    import socket as _socket
    import time as _time

    from pymavlink.dialects.v20 import common as mavlink

    from autopilot.runtime.links import LinkSpec, PolledUdpIn
    from drivers.nav import odometry_message

    port = free_port()
    link = PolledUdpIn(LinkSpec.parse(f"udpin:127.0.0.1:{port}"), 1, 1, max_datagrams=5)
    link.start()
    # Linux turns receive timestamps on a moment after the first socket asks (a deferred static
    # key): a datagram received before that is stamped when it is read. Let it settle.
    _time.sleep(0.2)
    tx = _socket.socket(_socket.AF_INET, _socket.SOCK_DGRAM)
    mav = mavlink.MAVLink(None, 1, 197)
    try:
        sent = []
        for k in range(7):
            sent.append(_time.monotonic())
            tx.sendto(
                bytes(odometry_message(0.1 * k, float(k), 0.0, 0.0, 0.0, 0.0, 0.0).pack(mav)), ("127.0.0.1", port)
            )
            _time.sleep(0.01)
        _time.sleep(0.05)
        now = _time.monotonic()
        first = link.poll(now)
        rest = link.poll(_time.monotonic())
        assert link.poll(_time.monotonic()) == []
    finally:
        tx.close()
        link.close()
    got = first + rest
    assert len(first) == 5 and len(rest) == 2
    assert [m.get_type() for m, _, _ in got] == ["ODOMETRY"] * 7 and [m.x for m, _, _ in got] == [
        float(k) for k in range(7)
    ]
    arrivals = [t for _, _, t in got]
    # each stamped between its send and the poll (the realtime -> monotonic mapping: 5 ms slack)
    assert all(s - 0.005 <= t <= now + 1e-6 for s, t in zip(sent, arrivals[:5])), (sent, arrivals, now)
    # in order and spread as sent (six gaps of >= 10 ms), not bunched at the poll
    assert arrivals == sorted(arrivals) and arrivals[-1] - arrivals[0] >= 0.04, arrivals


@pytest.mark.parametrize(
    "url,want",
    [
        ("serial:/dev/ttyUSB0:57600", ("/dev/ttyUSB0", 57600, False)),
        ("/dev/ttyACM0,115200", ("/dev/ttyACM0", 115200, False)),  # pymavlink's (and MAVProxy's --master) form
        ("/dev/ttyACM0,115200,ro", ("/dev/ttyACM0", 115200, True)),
        ("serial:/dev/serial/by-id/usb-3DR_Radio-if00:57600,ro", ("/dev/serial/by-id/usb-3DR_Radio-if00", 57600, True)),
    ],
)
def test_serial_link_strings(url, want):
    spec = LinkSpec.parse(url)
    assert spec.kind == "serial" and (spec.host, spec.port, spec.readonly) == want


def test_a_serial_link_carries_mavlink_both_ways_over_a_pseudo_terminal(tmp_path):
    """A Pixhawk on USB or a telemetry radio, as a pty pair: the vehicle opens the slave by its
    name; the far end speaks pymavlink on the master. Parameters, a command and a mission go over it."""
    import os
    import select

    master, slave = os.openpty()
    name = os.ttyname(slave)
    far = mavutil.mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    far.robust_parsing = True

    def send(msg):
        os.write(master, msg.pack(far))

    def expect(kind, timeout_s=3.0, cond=lambda m: True):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            r, _, _ = select.select([master], [], [], 0.1)
            if r:
                for m in far.parse_buffer(os.read(master, 4096)) or []:
                    if m.get_type() == kind and cond(m):
                        return m
        return None

    try:
        with VehicleThread([f"serial:{name}:115200"], tmp_path) as v:
            send(mavutil.mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3))
            assert expect("HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1) is not None
            send(
                mavutil.mavlink.MAVLink_param_set_message(
                    1, 1, b"LOS_DELTA", 4.5, mavutil.mavlink.MAV_PARAM_TYPE_REAL32
                )
            )
            pv = expect("PARAM_VALUE", cond=lambda m: m.param_id == "LOS_DELTA")
            assert pv is not None and pv.param_value == 4.5
            send(mavutil.mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0))
            ack = expect("COMMAND_ACK", cond=lambda m: m.command == 400)
            assert ack is not None and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED
            send(mavutil.mavlink.MAVLink_mission_count_message(1, 1, 2, 0))
            for seq in range(2):
                req = expect("MISSION_REQUEST_INT", cond=lambda m: m.seq == seq)
                assert req is not None, f"item {seq} not asked for"
                lat, lon = PTS[seq]
                send(
                    mavutil.mavlink.MAVLink_mission_item_int_message(
                        1,
                        1,
                        seq,
                        mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                        16,
                        0,
                        1,
                        0,
                        0,
                        0,
                        0,
                        round(lat * 1e7),
                        round(lon * 1e7),
                        0.0,
                        0,
                    )
                )
            ack = expect("MISSION_ACK")
            assert ack is not None and ack.type == mavutil.mavlink.MAV_MISSION_ACCEPTED
            assert len(v.endpoint.missions.store.mission) == 2
    finally:
        os.close(master)
        os.close(slave)


def test_a_serial_port_that_is_not_there_is_a_clear_error():
    import asyncio

    from autopilot.runtime.links import LinkManager

    async def run():
        mgr = LinkManager(["serial:/dev/nonexistent-uuv-port:57600"], 1, 1, lambda msg, peer: None)
        try:
            with pytest.raises(ConfigError, match="serial:/dev/nonexistent-uuv-port:57600: cannot open"):
                await mgr.start()
        finally:
            await mgr.close()

    asyncio.run(run())
