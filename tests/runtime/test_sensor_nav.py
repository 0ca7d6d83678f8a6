"""The onboard-estimator nav source (drivers.sensor_nav) on real loopback sockets: the emulated
DVL A50 on TCP, NMEA GGA on UDP, ATTITUDE as MAVLink messages; freshness from the AHRS and the
uncertainty limit; and the ``navigation:`` YAML section's errors naming the field."""

import asyncio
import math
import socket

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.config import ConfigError
from autopilot.core.geometry.geo import Home
from autopilot.runtime.settings import load_app_config
from drivers.sensor_nav import SensorNavSettings, SensorNavSource
from drivers.timesync import NavClock
from sitl.devices.dvl_emulator import DvlEmulator, velocity_report
from sitl.devices.gps_emulator import GpsEmulator, gga

HOME = Home(59.88, 10.65)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def attitude(t_s, yaw):
    m = mavlink.MAVLink_attitude_message(int(round(t_s * 1e3)), 0.0, 0.0, yaw, 0.0, 0.0, 0.0)
    m._header = mavlink.MAVLink_header(m.id, srcSystem=1)
    return m


async def until(cond, timeout=5.0):
    end = asyncio.get_running_loop().time() + timeout
    while not cond():
        if asyncio.get_running_loop().time() > end:
            raise AssertionError("timed out")
        await asyncio.sleep(0.01)


def test_dvl_gps_and_ahrs_through_their_sockets_into_the_estimate():
    async def run():
        now = [0.0]
        dvl = DvlEmulator()
        port = await dvl.start()
        gps_port = free_udp_port()
        src = SensorNavSource(
            SensorNavSettings(
                dvl_host="127.0.0.1", dvl_port=port, gps_link=f"udp:127.0.0.1:{gps_port}", initial_sigma_m=1000.0
            ),
            HOME,
            timeout_s=0.5,
            max_sigma_m=20.0,
            nav_clock=NavClock("synced"),
            clock=lambda: now[0],
        )
        gps = GpsEmulator("127.0.0.1", gps_port)
        try:
            await src.start()
            assert src.latest(0.0).nav is None and not src.latest(0.0).fresh  # nothing heard yet
            src.on_message(attitude(0.0, 0.0), now=0.0)
            got = src.latest(0.0)
            assert got.fresh and got.sigma_m == pytest.approx(1000.0)  # heard; 1000 m uncertain (the failsafe's)
            await until(lambda: src.dvl.connected)
            # a fix 30 m north, 40 m east of the origin, HDOP 0.4 x 2.5 m = 1 m
            lat, lon = HOME.to_latlon(30.0, 40.0)
            gps.send(gga(0.0, lat, lon, 0.4))
            await until(lambda: src.counters["fixes"] == 1)
            sample = src.latest(0.0)
            assert sample.fresh and (sample.nav.x_m, sample.nav.y_m) == (
                pytest.approx(30.0, abs=0.01),
                pytest.approx(40.0, abs=0.01),
            )
            # 1 m/s ahead for 2 s, heading east; the DVL's samples at 5 Hz, stamped with their validity
            for k in range(1, 101):
                now[0] = t = 0.02 * k
                src.on_message(attitude(t, math.pi / 2), now=t)
                if k % 10 == 0:
                    dvl.publish(velocity_report(t, t, 1.0, 0.0, 0.0, 0.005, True, 12.0, 200.0))
                    await until(lambda: src.counters["dvl_used"] == k // 10)
            s = src.latest(2.0)
            assert s.fresh and s.nav.vel_ok and s.nav.t_s == pytest.approx(2.0)
            assert (s.nav.x_m, s.nav.y_m) == (pytest.approx(30.0, abs=0.01), pytest.approx(41.8, abs=0.01))
            assert (s.nav.u_ms, s.nav.v_ms) == (1.0, 0.0)
            dvl.publish(velocity_report(2.2, 2.2, 0.0, 0.0, 0.0, 2.0, False, -1.0, 200.0))  # lock lost
            await until(lambda: src.counters["dvl_refused"] == 1)
            st = src.status(2.2)
            assert st.attitude_ok and st.velocity_ok and st.gps  # lock_timeout_s (1 s) not over yet
            assert not src.status(3.5).velocity_ok
            assert not src.latest(2.6).fresh  # the AHRS last heard at 2.0 s: 0.6 s > FS_NAV_TOUT
        finally:
            gps.close()
            await src.close()
            await dvl.close()

    asyncio.run(run())


@pytest.mark.parametrize(
    "text, needle",
    [
        ("navigation: {source: dvl}", "navigation.source: expected one of odometry, sensors"),
        ("navigation: {source: sensors}", "navigation.dvl: source 'sensors' needs a DVL"),
        ("navigation: {dvl: {port: 16171}}", "navigation.dvl.host"),
        ("navigation: {dvl: {host: 10.0.0.2, mount_yaw_deg: 400}}", "navigation.dvl.mount_yaw_deg"),
        ("navigation: {gps: {link: /dev/ttyUSB0}}", "navigation.gps.link: expected udp:HOST:PORT"),
        ("navigation: {estimator: {heading_sigma: 1}}", "navigation.estimator: unknown key 'heading_sigma'"),
        ("navigation: {ahrs: {sysid: 300}}", "navigation.ahrs.sysid"),
        ("navigation: {ugps: {url: 192.168.2.94}}", "navigation.ugps.url: expected http://HOST[:PORT]"),
        ("navigation: {ugps: {url: 'http://10.0.0.3', latency_s: 30}}", "navigation.ugps.latency_s"),
        ("navigation: {ugps: {url: 'http://10.0.0.3', rate: 4}}", "navigation.ugps: unknown key 'rate'"),
        ("navigation: {usbl: {link: /dev/ttyUSB1}}", "navigation.usbl.link: expected udp:HOST:PORT"),
        ("navigation: {estimator: {water_sigma_ms: -0.1}}", "navigation.estimator.water_sigma_ms"),
        ("navigation: {estimator: {current_walk_ms: fast}}", "navigation.estimator.current_walk_ms"),
    ],
)
def test_the_navigation_section_names_what_is_wrong(tmp_path, text, needle):
    f = tmp_path / "c.yaml"
    f.write_text(text + "\n")
    with pytest.raises(ConfigError) as e:
        load_app_config(f)
    assert needle in str(e.value)


def test_a_sensor_configuration_loads_with_its_units_converted(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text(
        "origin: {lat: 59.9, lon: 10.7}\n"
        "navigation:\n  source: sensors\n  dvl: {host: 192.168.194.95, mount_yaw_deg: 45}\n"
        "  gps: {link: 'serial:/dev/ttyUSB0:9600', uere_m: 3}\n  ahrs: {sysid: 1, yaw_offset_deg: -90}\n"
    )
    cfg = load_app_config(f)
    s = cfg.sensors
    assert cfg.nav_source == "sensors" and s.dvl_host == "192.168.194.95" and s.dvl_port == 16171
    assert s.estimator.mount_yaw_rad == pytest.approx(math.pi / 4) and s.ahrs_yaw_offset_rad == pytest.approx(
        -math.pi / 2
    )
    assert s.gps_link == "serial:/dev/ttyUSB0:9600" and s.gps_uere_m == 3.0 and s.ahrs_sysid == 1


def test_the_shipped_configuration_states_the_estimators_defaults():
    """config/autopilot.yaml's estimator line is what the code defaults to: the file a user edits
    tells the truth about the values in force."""
    from dataclasses import replace

    from autopilot.core.navigation.estimator import EstimatorSettings
    from autopilot.resources import config_file

    got = load_app_config(config_file("autopilot.yaml")).sensors.estimator
    assert got == replace(EstimatorSettings(), mount_yaw_rad=got.mount_yaw_rad)


def test_acoustic_positioning_loads(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text(
        "origin: {lat: 59.9, lon: 10.7}\nnavigation:\n  source: sensors\n  dvl: {host: 192.168.194.95}\n"
        "  ugps: {url: 'http://192.168.2.94', latency_s: 1.2, depth_m: 8, temp_c: 6.5}\n"
        "  usbl: {link: 'udp:0.0.0.0:10120', sigma_m: 3}\n"
    )
    s = load_app_config(f).sensors
    assert (s.ugps_url, s.ugps_latency_s, s.ugps_depth_m, s.ugps_temp_c, s.ugps_rate_hz) == (
        "http://192.168.2.94",
        1.2,
        8.0,
        6.5,
        4.0,
    )
    # a stated depth without the temperature the API's depth carries beside it: an error naming both
    f.write_text(f.read_text().replace(", temp_c: 6.5", ""))
    with pytest.raises(ConfigError, match=r"navigation.ugps.depth_m: needs temp_c beside it"):
        load_app_config(f)
    assert (s.usbl_link, s.usbl_sigma_m, s.usbl_latency_s) == ("udp:0.0.0.0:10120", 3.0, 1.0)


def test_underwater_gps_fixes_reach_the_estimate_at_their_measurement_time_and_outliers_are_refused():
    from sitl.devices.ugps_emulator import UgpsEmulator

    async def run():
        now = [0.0]
        dvl = DvlEmulator()
        port = await dvl.start()
        emu = UgpsEmulator(HOME, rate_hz=2.0, latency_s=1.0, sigma_m=0.02)  # (equal answers are one fix)
        ugps_port = await emu.start()
        src = SensorNavSource(
            SensorNavSettings(
                dvl_host="127.0.0.1",
                dvl_port=port,
                ugps_url=f"http://127.0.0.1:{ugps_port}",
                ugps_rate_hz=50.0,
                ugps_latency_s=1.0,
                initial_sigma_m=2.0,
            ),
            HOME,
            timeout_s=0.5,
            nav_clock=NavClock("synced"),
            clock=lambda: now[0],
        )
        try:
            await src.start()
            src.on_message(attitude(0.0, 0.0), now=0.0)
            # at rest 3 m north, 1 m east of where the estimate starts (the origin): the fixes say so
            for k in range(1, 151):
                now[0] = t = 0.02 * k
                src.on_message(attitude(t, 0.0), now=t)
                emu.update(t, 3.0, 1.0)
                await asyncio.sleep(0.005)
            await until(lambda: src.counters["acoustic"] >= 2)
            fixes = src.counters["acoustic"]
            emu.update(3.5, 23.0, 1.0)  # the fix due at 3.5 s, a multipath outlier 20 m off ...
            now[0] = 4.5
            src.on_message(attitude(4.5, 0.0), now=4.5)
            emu.update(4.5, 3.0, 1.0)  # ... published a latency later
            await until(lambda: src.counters["acoustic_refused"] == 1)
            assert src.counters["acoustic"] == fixes
            est = src.est
            assert (est.x + est.corrections.pending_n, est.y + est.corrections.pending_e) == (
                pytest.approx(3.0, abs=0.1),
                pytest.approx(1.0, abs=0.1),
            )
        finally:
            await src.close()
            await emu.close()
            await dvl.close()

    asyncio.run(run())


def test_sitl_says_which_port_is_taken_when_its_dvl_cannot_listen():
    import can

    from sitl.devices.server import SensorPorts, SitlServer
    from sitl.scenarios.scenario import load_scenario

    async def run():
        taken = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        bus = can.Bus(interface="virtual", channel="dvl-taken")
        server = SitlServer(
            load_scenario("calm"),
            bus,
            f"udpout:127.0.0.1:{free_udp_port()}",
            sensors=SensorPorts(port, free_udp_port()),
            home=HOME,
        )
        try:
            with pytest.raises(ConfigError, match=f"127.0.0.1:{port}.*--instance"):
                await server.start()
        finally:
            await server.close()
            bus.shutdown()
            taken.close()

    asyncio.run(run())


def free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_each_configured_sensor_says_what_is_wrong_for_the_prearm_checks():
    """A DVL with nothing listening at its address, a GPS on a serial port that is not there, an
    Underwater GPS URL where nothing answers: each named, with the address and what failed; then
    the DVL and the GPS speak and are healthy, and go silent and say for how long."""
    from autopilot.core.vehicle.arming import Check

    async def run():
        now = [0.0]
        dvl_port, ugps_port, gps_port = free_tcp_port(), free_tcp_port(), free_udp_port()
        src = SensorNavSource(
            SensorNavSettings(
                dvl_host="127.0.0.1",
                dvl_port=dvl_port,
                gps_link="serial:/dev/nonexistent-uuv-gps:9600",
                ugps_url=f"http://127.0.0.1:{ugps_port}",
                usbl_link=f"udp:127.0.0.1:{gps_port}",
            ),
            HOME,
            nav_clock=NavClock("synced"),
            clock=lambda: now[0],
        )
        await src.start()
        try:
            await until(lambda: src.dvl.last_error and src.ugps.last_error)
            got = {d.name: d for d in src.devices(0.0)}
            assert [(d.check, d.healthy) for d in got.values()] == [
                (Check.DVL, False),
                (Check.GPS, False),
                (Check.ACOUSTIC, False),
                (Check.ACOUSTIC, False),
            ]
            assert got["DVL"].why == f"not connected to 127.0.0.1:{dvl_port} (Connection refused)"
            assert got["GPS 1"].why.startswith("cannot open /dev/nonexistent-uuv-gps (")
            assert got["Underwater GPS"].why.startswith(f"not connected to http://127.0.0.1:{ugps_port} (")
            assert got["USBL"].why == f"no NMEA position from udp:127.0.0.1:{gps_port} yet"
            dvl = DvlEmulator()
            src.dvl.port = await dvl.start()  # the DVL found at another port: connects on its next try
            try:
                await until(lambda: src.dvl.connected, timeout=10.0)
                dvl.publish(velocity_report(0.0, 0.0, 0.5, 0.0, 0.0, 0.002, True, 10.0, 200.0))
                await until(lambda: "dvl" in src.heard)
                assert {d.name: d.healthy for d in src.devices(now[0])}["DVL"]
                silent = {d.name: d for d in src.devices(now[0] + 5.0)}["DVL"]
                assert not silent.healthy and silent.why.endswith("no velocity report for 5 s")
            finally:
                await dvl.close()
        finally:
            await src.close()

    asyncio.run(run())


def test_one_link_configured_for_two_devices_is_refused_naming_both(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text(
        "origin: {lat: 59.9, lon: 10.7}\nnavigation:\n  source: sensors\n  dvl: {host: 192.168.194.95}\n"
        "  gps: {link: 'udp:0.0.0.0:10120'}\n  usbl: {link: 'udp:0.0.0.0:10120'}\n"
    )
    with pytest.raises(ConfigError, match=r"c.yaml: navigation.usbl.link: udp:0.0.0.0:10120 is navigation.gps.link's"):
        load_app_config(f)
