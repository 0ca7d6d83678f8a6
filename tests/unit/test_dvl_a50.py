"""Water Linked DVL A50 JSON API (drivers.dvl_a50): the documented reports, any split of the
stream, bad lines named and counted, 10 000 fuzzed frames, and the asyncio client against a real
TCP server on loopback (reports, a command, a reconnect)."""

import asyncio
import json
import random

import pytest

from drivers.dvl_a50 import (
    DvlClient,
    DvlDeadReckoning,
    DvlParser,
    DvlResponse,
    DvlVelocity,
    encode_command,
    parse_report,
)

# the samples of Water Linked's documentation (docs.waterlinked.com/dvl/dvl-json-protocol), as
# waterlinked/waterlinked_dvl's tests quote them
VELOCITY = {
    "time": 106.3935775756836,
    "vx": -3.713480691658333e-05,
    "vy": 5.703703573090024e-05,
    "vz": 2.4990416932269e-05,
    "fom": 0.00016016385052353144,
    "covariance": [
        [2.4471841442164077e-08, -3.3937477272871774e-09, -1.6659699175747278e-09],
        [-3.3937477272871774e-09, 1.4654466085062268e-08, 4.0409570134514183e-10],
        [-1.6659699175747278e-09, 4.0409570134514183e-10, 1.5971971523143225e-09],
    ],
    "altitude": 0.4949815273284912,
    "transducers": [
        {"id": i, "velocity": 0.0001, "distance": 0.55, "rssi": -30.5, "nsd": -88.7, "beam_valid": i != 3}
        for i in range(4)
    ],
    "velocity_valid": True,
    "status": 0,
    "format": "json_v3.1",
    "type": "velocity",
    "time_of_validity": 1638191471563017,
    "time_of_transmission": 1638191471752336,
}
DEAD_RECKONING = {
    "ts": 49056.809,
    "x": 12.43563613697886467,
    "y": 64.617631152402609587,
    "z": 1.767641898933798075,
    "std": 0.001959984190762043,
    "roll": 0.6173566579818726,
    "pitch": 0.6173566579818726,
    "yaw": 0.6173566579818726,
    "type": "position_local",
    "status": 0,
    "format": "json_v3.1",
}
RESPONSE = {
    "response_to": "get_config",
    "success": True,
    "error_message": "",
    "result": {
        "speed_of_sound": 1475.00,
        "acoustic_enabled": True,
        "dark_mode_enabled": False,
        "mounting_rotation_offset": 20.00,
        "range_mode": "auto",
        "periodic_cycling_enabled": True,
    },
    "format": "json_v3.1",
    "type": "response",
}


def line(obj) -> bytes:
    return (json.dumps(obj) + "\r\n").encode()


def test_the_documented_reports_parse_to_their_values():
    v = parse_report(VELOCITY)
    assert isinstance(v, DvlVelocity) and v.vx == VELOCITY["vx"] and v.fom == VELOCITY["fom"] and v.valid
    assert v.time_of_validity_s == pytest.approx(1638191471.563017) and v.beams_valid == 3
    assert v.covariance[0][1] == VELOCITY["covariance"][0][1] and v.altitude_m == VELOCITY["altitude"]
    d = parse_report(DEAD_RECKONING)
    assert isinstance(d, DvlDeadReckoning) and (d.x_m, d.std_m, d.yaw_deg) == (
        DEAD_RECKONING["x"],
        DEAD_RECKONING["std"],
        DEAD_RECKONING["yaw"],
    )
    r = parse_report(RESPONSE)
    assert isinstance(r, DvlResponse) and r.success and r.result["range_mode"] == "auto"


def test_any_split_of_the_stream_gives_the_same_reports():
    stream = line(VELOCITY) + line(DEAD_RECKONING) + b"\r\n" + line(RESPONSE)
    whole = DvlParser().feed(stream)
    p = DvlParser()
    bytewise = [r for b in stream for r in p.feed(bytes([b]))]
    assert whole == bytewise and [type(r) for r in whole] == [DvlVelocity, DvlDeadReckoning, DvlResponse]
    assert p.counters == {"lines": 3, "velocity": 1, "dead_reckoning": 1, "responses": 1, "bad": 0}


@pytest.mark.parametrize(
    "mutate,needle",
    [
        (lambda o: o.pop("vx"), "field 'vx' missing"),
        (lambda o: o.update(fom="high"), "field 'fom' is not a finite number"),
        (lambda o: o.update(velocity_valid=1), "'velocity_valid' is not true/false"),
        (lambda o: o.update(covariance=[[1, 2], [3, 4]]), "3x3"),
        (lambda o: o.update(type="bogus"), "unknown report type 'bogus'"),
    ],
)
def test_a_bad_line_is_counted_with_the_field_named_and_the_stream_goes_on(mutate, needle):
    bad = json.loads(json.dumps(VELOCITY))
    mutate(bad)
    p = DvlParser()
    out = p.feed(line(bad) + line(DEAD_RECKONING))
    assert [type(r) for r in out] == [DvlDeadReckoning]
    assert p.counters["bad"] == 1 and needle in p.last_error


def test_ten_thousand_fuzzed_frames_never_raise():
    rng = random.Random(15)
    samples = [line(VELOCITY), line(DEAD_RECKONING), line(RESPONSE)]
    p = DvlParser()
    good = 0
    for _ in range(10_000):
        kind = rng.randrange(5)
        f = bytearray(rng.choice(samples))
        if kind == 0:
            f = bytearray(rng.randrange(256) for _ in range(rng.randrange(1, 200)))
        elif kind == 1:
            for _ in range(rng.randrange(1, 5)):
                f[rng.randrange(len(f) - 2)] = rng.randrange(256)
        elif kind == 2:
            f = f[: rng.randrange(1, len(f))]
        elif kind == 3:
            obj = json.loads(f)
            key = rng.choice(list(obj))
            obj[key] = rng.choice([None, "x", [], {}, 1e400, -1, True, [[1]] * 3])
            f = bytearray(json.dumps(obj).encode() + b"\n")
        out = p.feed(bytes(f) + (b"\n" if rng.random() < 0.5 else b""))
        good += len(out)
    assert p.counters["bad"] > 1000 and good > 1000  # both kinds were exercised
    assert sum(p.counters[k] for k in ("velocity", "dead_reckoning", "responses", "bad")) >= p.counters["lines"] - 1
    assert DvlParser().feed(b"x" * 70_000) == []  # no line end: dropped, not kept for ever


def test_commands_are_json_lines_and_unknown_ones_refused():
    assert json.loads(encode_command("set_config", {"acoustic_enabled": False})) == {
        "command": "set_config",
        "parameters": {"acoustic_enabled": False},
    }
    assert encode_command("reset_dead_reckoning").endswith(b"\n")
    with pytest.raises(ValueError, match="unknown"):
        encode_command("self_destruct")


def test_the_client_reads_reports_sends_commands_and_reconnects():
    async def run():
        got, commands, writers = [], [], []

        async def serve(reader, writer):
            writers.append(writer)
            writer.write(line(VELOCITY)[:40])
            await writer.drain()
            writer.write(line(VELOCITY)[40:] + line(DEAD_RECKONING))
            await writer.drain()
            commands.append(await reader.readline())
            writer.close()  # the DVL drops the link: the client must come back

        server = await asyncio.start_server(serve, "127.0.0.1", 0)
        port = server.sockets[0].getsockname()[1]
        client = DvlClient("127.0.0.1", port, lambda r, t: got.append((r, t)), retry_s=0.05)
        await client.start()
        try:
            for _ in range(100):
                if len(got) >= 2 and client.connected:
                    break
                await asyncio.sleep(0.02)
            assert client.send("reset_dead_reckoning")
            for _ in range(200):
                if client.counters["connects"] >= 2 and len(got) >= 4:
                    break
                await asyncio.sleep(0.02)
        finally:
            await client.close()
            server.close()
            await server.wait_closed()
        return got, commands, client

    got, commands, client = asyncio.run(run())
    assert [type(r) for r, _ in got[:2]] == [DvlVelocity, DvlDeadReckoning]
    assert json.loads(commands[0]) == {"command": "reset_dead_reckoning"}
    assert client.counters["connects"] >= 2 and len(got) >= 4 and not client.connected


def test_sitls_emulated_dvl_talks_the_protocol_the_driver_reads():
    from sitl.devices.dvl_emulator import DvlEmulator, dead_reckoning_report, velocity_report

    async def run():
        emu = DvlEmulator()
        port = await emu.start()
        got, responses = [], []

        def on(rep, t):
            (responses if isinstance(rep, DvlResponse) else got).append(rep)

        client = DvlClient("127.0.0.1", port, on, retry_s=0.05)
        await client.start()
        try:
            for _ in range(100):
                if client.connected and emu._clients:
                    break
                await asyncio.sleep(0.02)
            emu.publish(velocity_report(100.0, 100.06, 0.5, 0.02, 0.0, 0.01, True, 3.2, 200.0))
            emu.publish(velocity_report(100.2, 100.26, 0.0, 0.0, 0.0, 0.01, False, 3.2, 200.0))  # bottom lock lost
            emu.publish(dead_reckoning_report(100.2, 1.0, 2.0, 3.0, 0.1, 0.0, 0.0, 90.0))
            client.send("set_config", {"mounting_rotation_offset": 45.0})
            client.send("reset_dead_reckoning")
            client.send("get_config")
            for _ in range(100):
                if len(got) >= 3 and len(responses) >= 3:
                    break
                await asyncio.sleep(0.02)
        finally:
            await client.close()
            await emu.close()
        return got, responses, emu

    got, responses, emu = asyncio.run(run())
    v1, v2, dr = got
    assert (v1.vx, v1.valid, v1.time_of_validity_s) == (0.5, True, pytest.approx(100.0))
    assert not v2.valid and isinstance(dr, DvlDeadReckoning) and dr.yaw_deg == 90.0
    assert [r.success for r in responses] == [True, True, True]
    assert responses[2].result["mounting_rotation_offset"] == 45.0 and emu.dead_reckoning_resets == 1


def test_the_emulated_dvl_refuses_what_the_real_one_refuses():
    from sitl.devices.dvl_emulator import DvlEmulator

    emu = DvlEmulator()
    assert emu._answer(b'{"command": "self_destruct"}')["success"] is False
    assert emu._answer(b"not json")["error_message"] == "could not parse the command"
    assert emu._answer(b'{"command": "set_config", "parameters": {"warp": 9}}')["success"] is False
    assert emu.config["mounting_rotation_offset"] == 0.0
