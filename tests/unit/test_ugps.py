"""The Water Linked Underwater GPS driver (drivers.ugps) against its published API: the bodies,
the fixes' dating, repeats, no fix yet, the locator's depth, and a topside that errs, stalls or
goes away -- over real loopback sockets against the emulated topside (sitl.devices.ugps_emulator)."""

import asyncio
import json
import math

import pytest

from autopilot.core.geometry.geo import Home
from drivers.ugps import UgpsClient, UgpsError, UgpsProtocol, parse_acoustic, parse_global, parse_url
from sitl.devices.ugps_emulator import UgpsEmulator

HOME = Home(59.88, 10.65)


def test_the_bodies_as_the_api_documents_them():
    g = parse_global(b'{"lat": 59.9, "lon": 10.7, "fix_quality": 1, "numsats": 9, "hdop": 0.9}')
    assert (g.lat_deg, g.lon_deg, g.fix_quality, g.numsats, g.hdop) == (59.9, 10.7, 1.0, 9.0, 0.9)
    a = parse_acoustic(
        b'{"x": 1.0, "y": -2.0, "z": 3.0, "std": 0.8, "position_valid": true, "receiver_valid": [1, 1, 0, 1]}'
    )
    assert (a.x_m, a.y_m, a.z_m, a.std_m, a.valid, a.receivers) == (1.0, -2.0, 3.0, 0.8, True, 3)
    # what the emulated topside serves parses the same (its media types are the API document's)
    emu = UgpsEmulator(HOME)
    emu.update(0.0, 10.0, 5.0)
    emu.update(2.0, 10.0, 5.0)
    status, kind, body = emu.answer("GET", "/api/v1/position/acoustic/filtered", b"")
    assert status == 200 and kind == "application/vnd.waterlinked.accoustic.position+json"
    assert parse_acoustic(_body(body)).receivers == 4
    status, kind, body = emu.answer("GET", "/api/v1/position/global", b"")
    assert kind == "application/vnd.wl.satellite.position+json" and parse_global(_body(body)).numsats == 11


@pytest.mark.parametrize(
    "body, needle",
    [
        (b"<html>", "not JSON"),
        (b"[1, 2]", "expected a JSON object"),
        (b'{"lat": "59.9", "lon": 10.7}', "lat '59.9' is not a number"),
        (b'{"lat": 59.9}', "lon None is not a number"),
        (b'{"lat": 95.0, "lon": 10.7}', "is not a position"),
    ],
)
def test_a_bad_global_body_is_an_error_naming_the_field(body, needle):
    with pytest.raises(UgpsError, match=needle):
        parse_global(body)


def test_a_global_position_of_0_0_is_none_yet_not_an_error():
    """The API's "no data": a poll whose global GET came before the first fix was placed."""
    assert parse_global(b'{"lat": 0, "lon": 0, "fix_quality": 0}') is None
    p = poll(UgpsProtocol("topside", latency_s=1.5), 10.0, {"lat": 0.0, "lon": 0.0})
    assert p.fix() is None and p.counters["invalid"] == 1 and p.counters["bad"] == 0


def test_a_bad_acoustic_body_names_the_field():
    with pytest.raises(UgpsError, match="position_valid 1 is not true or false"):
        parse_acoustic(b'{"std": 1.0, "position_valid": 1}')


@pytest.mark.parametrize(
    "url", ["https://10.0.0.2", "http://", "10.0.0.2", "http://h:port", "http://h:70000", "http://h/api"]
)
def test_a_url_that_is_not_http_host_port_is_refused(url):
    with pytest.raises(UgpsError, match="expected http://HOST"):
        parse_url(url)


def test_parse_url_defaults_to_port_80():
    assert parse_url("http://192.168.2.94") == ("192.168.2.94", 80)
    assert parse_url("http://127.0.0.1:16175/") == ("127.0.0.1", 16175)


def _body(obj) -> bytes:
    return json.dumps(obj).encode()


ACOUSTIC = {"x": 3.0, "y": 4.0, "z": 2.0, "std": 0.7, "position_valid": True, "receiver_valid": [1, 1, 1, 1]}
GLOBAL = {"lat": 59.88, "lon": 10.65, "fix_quality": 1, "numsats": 11, "hdop": 0.8}


def poll(p: UgpsProtocol, sent: float, glob: dict, acoustic: dict = ACOUSTIC, rtt: float = 0.02):
    """One poll through the protocol: the acoustic GET sent at ``sent`` and answered ``rtt`` later,
    the global GET after it (as the client sends them), the bodies given (HTTP not exercised here:
    a fresh connection each poll)."""
    p.connect()
    p.requests(sent)
    for path, obj in (("/api/v1/position/acoustic/filtered", acoustic), ("/api/v1/position/global", glob)):
        p.bodies[path] = _body(obj)
    p._arrived = {"/api/v1/position/acoustic/filtered": sent + rtt, "/api/v1/position/global": sent + 2 * rtt}
    return p


def test_a_fix_is_dated_latency_before_its_acoustic_answer_and_a_repeat_is_not_a_new_fix():
    p = UgpsProtocol("topside", latency_s=1.5, gnss_uere_m=0.5)
    fix = poll(p, 100.0, GLOBAL).fix()  # the first: dated by its own answer (100.01)
    assert (fix.t_s, fix.lat_deg, fix.lon_deg) == (pytest.approx(98.51), 59.88, 10.65)
    assert (fix.sigma_m, fix.shared_sigma_m) == (0.7, pytest.approx(0.8 * 0.5))  # acoustic std; topside GNSS
    assert poll(p, 100.25, GLOBAL).fix() is None and p.counters["repeats"] == 1
    # new since the answer at 100.26: published between the two acoustic answers, dated from their
    # midpoint; the depth PUT and the global GET after it do not move it
    moved = {**ACOUSTIC, "x": 3.2}
    assert poll(p, 100.5, {**GLOBAL, "lat": 59.881}, moved).fix().t_s == pytest.approx(100.385 - 1.5)
    assert poll(p, 101.0, GLOBAL, {**ACOUSTIC, "std": 0.0, "position_valid": False}).fix() is None
    assert p.counters["invalid"] == 1  # no acoustic position: not a fix, not an error
    # 4 s since the last answer (a stall): dated by its own answer
    assert poll(p, 105.0, {**GLOBAL, "lat": 59.882}).fix().t_s == pytest.approx(105.01 - 1.5)


def test_a_publication_between_the_two_gets_pairs_the_acoustic_answer_with_the_next_global_one():
    """The global GET of poll 2 already has a new fix that poll 2's acoustic GET did not: poll 2
    gives no fix (its acoustic answer is old), poll 3 gives one fix: the new acoustic answer with
    the global one that goes with it, dated from poll 3's acoustic answer."""
    p = UgpsProtocol("topside", latency_s=1.0)
    assert poll(p, 10.0, GLOBAL).fix() is not None
    new_global = {**GLOBAL, "lat": 59.8801}
    assert poll(p, 10.25, new_global).fix() is None
    fix = poll(p, 10.5, new_global, {**ACOUSTIC, "x": 3.3}).fix()
    assert fix.lat_deg == 59.8801 and fix.t_s == pytest.approx(0.5 * (10.26 + 10.51) - 1.0)
    assert poll(p, 10.75, new_global, {**ACOUSTIC, "x": 3.3}).fix() is None  # and not again


@pytest.mark.parametrize(
    "glob, acoustic, why",
    [
        ({**GLOBAL, "fix_quality": 0}, ACOUSTIC, "no GNSS fix (fix_quality 0)"),
        ({**GLOBAL, "numsats": 3}, ACOUSTIC, "3 satellites (fewer than 4)"),
        (GLOBAL, {**ACOUSTIC, "receiver_valid": [1, 0, 0, 1]}, "2 receivers hear the locator (fewer than 3)"),
    ],
)
def test_a_fix_the_topside_cannot_place_is_refused_with_the_reason(glob, acoustic, why):
    p = UgpsProtocol("topside", latency_s=1.0)
    assert poll(p, 1.0, glob, acoustic).fix() is None and why in p.why and p.counters["refused"] == 1
    assert poll(p, 1.25, glob, acoustic).fix() is None and p.counters["refused"] == 1  # once, not each poll


def test_a_fix_seen_before_a_reconnection_is_not_taken_again_after_it():
    """The topside drops the connection and comes back with the same answer: the same fix."""
    p = UgpsProtocol("topside", latency_s=1.0)
    assert poll(p, 1.0, GLOBAL).fix() is not None
    p.connect()
    assert poll(p, 3.0, GLOBAL).fix() is None and p.counters["repeats"] == 1


async def _until(cond, timeout_s=5.0):
    end = asyncio.get_running_loop().time() + timeout_s
    while not cond():
        assert asyncio.get_running_loop().time() < end, "timed out"
        await asyncio.sleep(0.005)


def test_over_loopback_every_published_fix_arrives_once_with_the_depth_told():
    async def run():
        emu = UgpsEmulator(HOME, rate_hz=5.0, latency_s=0.4, sigma_m=0.0, gnss_sigma_m=0.0)
        port = await emu.start()
        t, fixes = [0.0], []
        client = UgpsClient(
            f"http://127.0.0.1:{port}",
            fixes.append,
            lambda: t[0],
            rate_hz=50.0,
            latency_s=0.4,
            depth_m=12.5,
            temp_c=8.0,
        )
        await client.start()
        try:
            await _until(lambda: client.protocol is not None)
            for k in range(60):  # 3 s of sim, the vehicle 1 m/s north; the sim waits for two polls a step
                t[0] = 0.05 * k
                emu.update(t[0], t[0], 0.0)
                polls = client.protocol.counters["polls"]
                await _until(lambda: client.protocol.counters["polls"] >= polls + 2)
            assert len(fixes) == emu.counters["fixes"]
        finally:
            await client.close()
            await emu.close()
        assert len(fixes) == emu.counters["fixes"] >= 10 and emu.depth_m == 12.5
        for f in fixes:  # noiseless: the fix is where the vehicle was when it was measured
            north, _ = HOME.to_ne(f.lat_deg, f.lon_deg)
            assert north == pytest.approx(f.t_s, abs=0.051)  # seen within the step it was published
        assert client.counters["errors"] == 0 and client.counters["connects"] == 1

    asyncio.run(run())


def test_a_topside_that_stalls_times_out_without_holding_the_loop_and_one_that_returns_is_polled_again():
    async def run():
        stalled = []

        async def silent(reader, writer):  # accepts, reads the request, never answers
            stalled.append(writer)
            await reader.read(1000)

        server = await asyncio.start_server(silent, "127.0.0.1", 0)
        port = server.sockets[0].getsockname()[1]
        client = UgpsClient(
            f"http://127.0.0.1:{port}",
            lambda f: None,
            lambda: 0.0,
            rate_hz=10.0,
            timeout_s=0.2,
            retry_s=0.05,
            retry_max_s=0.05,
        )
        ticks = [0]

        async def control_loop():  # a 50 Hz loop beside it: it must keep ticking
            while True:
                ticks[0] += 1
                await asyncio.sleep(0.02)

        loop_task = asyncio.create_task(control_loop())
        await client.start()
        try:
            await _until(lambda: client.counters["timeouts"] >= 2)
            before = ticks[0]
            await asyncio.sleep(0.2)
            assert ticks[0] > before  # the loop ran while the topside stalled
            server.close()
            for w in stalled:
                w.close()
            await server.wait_closed()
            emu = UgpsEmulator(HOME)
            await emu.start("127.0.0.1", port)  # the topside is back, on the same port
            emu.update(0.0, 1.0, 2.0)
            emu.update(10.0, 1.0, 2.0)
            await _until(lambda: emu.counters["requests"] >= 4)
            await emu.close()
        finally:
            loop_task.cancel()
            await client.close()
        assert client.counters["connects"] >= 2

    asyncio.run(run())


def test_an_http_error_is_reported_and_the_connection_retried():
    async def run():
        emu = UgpsEmulator(HOME)
        emu.answer = lambda method, path, body: (500, "application/json", {"message": "internal"})
        port = await emu.start()
        client = UgpsClient(
            f"http://127.0.0.1:{port}", lambda f: None, lambda: 0.0, rate_hz=20.0, retry_s=0.02, retry_max_s=0.02
        )
        await client.start()
        try:
            await _until(lambda: client.counters["errors"] >= 2)
        finally:
            await client.close()
            await emu.close()
        assert "HTTP 500" in client.last_error

    asyncio.run(run())


def test_the_emulator_publishes_latency_later_and_makes_outliers_at_its_rate():
    emu = UgpsEmulator(HOME, rate_hz=1.0, latency_s=1.5, sigma_m=0.0, outlier_rate=0.25, seed=3, gnss_sigma_m=0.0)
    emu.update(0.0, 10.0, 0.0)
    assert emu.published is None  # measured at 0, published at 1.5
    emu.update(1.0, 11.0, 0.0)
    emu.update(1.5, 11.5, 0.0)
    assert emu.published == (10.0, 0.0) or emu.counters["outliers"] == 1
    for k in range(2, 2000):
        emu.update(float(k), 0.0, 0.0)
    assert 0.2 < emu.counters["outliers"] / emu.counters["fixes"] < 0.3
    status, _, body = emu.answer("GET", "/api/v1/nothing", b"")
    assert status == 404


def test_the_measured_depth_goes_to_the_locator_each_poll_the_stated_one_without_it_and_none_invented():
    """The vehicle's pressure depth and water temperature are PUT each poll; while the sensor has
    none fresh, the depth and temperature the user stated; a measured depth without a temperature
    takes the stated one; with nothing stated, nothing is sent."""
    c = UgpsClient("http://127.0.0.1:1", lambda fix: None, lambda: 0.0, depth=lambda: None)
    assert c.locator_depth() is None  # nothing measured, nothing stated
    c.depth = lambda: (4.0, math.nan)
    assert c.locator_depth() is None  # a depth without a temperature, none stated
    c.temp_c = 9.0
    assert c.locator_depth() == (4.0, 9.0)

    async def run():
        emu = UgpsEmulator(HOME, rate_hz=5.0, latency_s=0.4, sigma_m=0.0)
        port = await emu.start()
        measured = [None]
        client = UgpsClient(
            f"http://127.0.0.1:{port}",
            lambda fix: None,
            lambda: 0.0,
            rate_hz=50.0,
            depth_m=12.5,
            temp_c=8.0,
            depth=lambda: measured[0],
        )
        await client.start()
        try:
            await _until(lambda: (emu.depth_m, emu.temp_c) == (12.5, 8.0))
            measured[0] = (4.321, 15.0)
            await _until(lambda: (emu.depth_m, emu.temp_c) == (4.321, 15.0))
            measured[0] = None
            await _until(lambda: emu.depth_m == 12.5)
        finally:
            await client.close()
            await emu.close()
        assert emu.counters["bad_depth"] == 0

    asyncio.run(run())
