"""The Water Linked Underwater GPS driver (drivers.ugps) against its published API: the bodies,
the fixes' dating, repeats, no fix yet, the locator's depth, and a topside that errs, stalls or
goes away -- over real loopback sockets against the emulated topside (sitl.devices.ugps_emulator)."""

import asyncio
import json

import pytest

from autopilot.core.geometry.geo import Home
from drivers.ugps import UgpsClient, UgpsError, UgpsProtocol, parse_acoustic, parse_global, parse_url
from sitl.devices.ugps_emulator import UgpsEmulator

HOME = Home(59.88, 10.65)


def test_the_bodies_as_the_api_documents_them():
    assert parse_global(b'{"lat": 59.9, "lon": 10.7, "fix_quality": 1, "numsats": 9, "hdop": 0.9}') == (59.9, 10.7)
    assert parse_acoustic(b'{"x": 1.0, "y": -2.0, "z": 3.0, "std": 0.8, "position_valid": true}') == (0.8, True)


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
    """The API's "no data": a poll whose global GET came just before the first fix was published
    and whose acoustic GET just after saw it (the loopback test caught the client reconnecting)."""
    assert parse_global(b'{"lat": 0, "lon": 0, "fix_quality": 0}') is None
    p = UgpsProtocol("topside", latency_s=1.5)
    p.bodies = {
        "/api/v1/position/global": _body({"lat": 0.0, "lon": 0.0}),
        "/api/v1/position/acoustic/filtered": _body({"std": 0.7, "position_valid": True}),
    }
    assert p.fix(10.0) is None and p.counters["invalid"] == 1 and p.counters["bad"] == 0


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


def test_a_fix_is_dated_latency_before_it_arrived_and_a_repeat_is_not_a_new_fix():
    p = UgpsProtocol("topside", latency_s=1.5)
    p.bodies = {
        "/api/v1/position/global": _body({"lat": 59.88, "lon": 10.65}),
        "/api/v1/position/acoustic/filtered": _body({"std": 0.7, "position_valid": True}),
    }
    fix = p.fix(100.0)
    assert (fix.t_s, fix.lat_deg, fix.lon_deg, fix.sigma_m) == (98.5, 59.88, 10.65, 0.7)
    assert p.fix(100.25) is None and p.counters["repeats"] == 1
    p.bodies["/api/v1/position/global"] = _body({"lat": 59.881, "lon": 10.65})
    # new since the poll at 100.25: published between the two answers, so dated from their midpoint
    assert p.fix(100.5).t_s == pytest.approx(100.375 - 1.5)
    p.bodies["/api/v1/position/acoustic/filtered"] = _body({"std": 0.0, "position_valid": False})
    assert p.fix(101.0) is None and p.counters["invalid"] == 1  # no acoustic position: not a fix, not an error
    p.bodies["/api/v1/position/acoustic/filtered"] = _body({"std": 0.7, "position_valid": True})
    p.bodies["/api/v1/position/global"] = _body({"lat": 59.882, "lon": 10.65})
    assert p.fix(105.0).t_s == pytest.approx(105.0 - 1.5)  # 4 s since the last poll (a stall): by its arrival


async def _until(cond, timeout_s=5.0):
    end = asyncio.get_running_loop().time() + timeout_s
    while not cond():
        assert asyncio.get_running_loop().time() < end, "timed out"
        await asyncio.sleep(0.005)


def test_over_loopback_every_published_fix_arrives_once_with_the_depth_told():
    async def run():
        emu = UgpsEmulator(HOME, rate_hz=5.0, latency_s=0.4, sigma_m=0.0)
        port = await emu.start()
        t, fixes = [0.0], []
        client = UgpsClient(
            f"http://127.0.0.1:{port}", fixes.append, lambda: t[0], rate_hz=50.0, latency_s=0.4, depth_m=12.5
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
        emu.answer = lambda method, path, body: (500, {"message": "internal"})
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
    emu = UgpsEmulator(HOME, rate_hz=1.0, latency_s=1.5, sigma_m=0.0, outlier_rate=0.25, seed=3)
    emu.update(0.0, 10.0, 0.0)
    assert emu.published is None  # measured at 0, published at 1.5
    emu.update(1.0, 11.0, 0.0)
    emu.update(1.5, 11.5, 0.0)
    assert emu.published == (10.0, 0.0) or emu.counters["outliers"] == 1
    for k in range(2, 2000):
        emu.update(float(k), 0.0, 0.0)
    assert 0.2 < emu.counters["outliers"] / emu.counters["fixes"] < 0.3
    status, body = emu.answer("GET", "/api/v1/nothing", b"")
    assert status == 404


def test_the_measured_depth_goes_to_the_locator_each_poll_the_fixed_one_without_it():
    """The vehicle's pressure depth (and water temperature) is PUT each poll; while the sensor has
    none fresh, the configured fixed depth is."""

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
            depth=lambda: measured[0],
        )
        await client.start()
        try:
            await _until(lambda: emu.depth_m == 12.5)
            measured[0] = (4.321, 15.0)
            await _until(lambda: emu.depth_m == 4.321)
            measured[0] = None
            await _until(lambda: emu.depth_m == 12.5)
        finally:
            await client.close()
            await emu.close()

    asyncio.run(run())
