"""NMEA 0183 (drivers.nmea, pynmea2): the standard's sample sentences, checksums, any split of the
stream, 10 000 fuzzed frames, and the UDP, TCP and serial (pyserial's loop://) links for real."""

import asyncio
import functools
import operator
import random
import socket

import pytest

from drivers.nmea import GpsFix, Heading, NmeaLink, NmeaParser, parse_sentence


def nmea(body: str) -> str:
    return f"${body}*{functools.reduce(operator.xor, body.encode(), 0):02X}"


GGA = (
    "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47"  # the classic example, 48 07.038 N 11 31.000 E
)
RMC = "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A"
HDT = nmea("HEHDT,274.07,T")
THS = nmea("INTHS,123.4,A")


def test_the_sample_sentences_parse_to_their_values():
    f = parse_sentence(GGA)
    assert isinstance(f, GpsFix) and f.valid and f.satellites == 8 and f.hdop == 0.9
    assert f.lat_deg == pytest.approx(48 + 7.038 / 60) and f.lon_deg == pytest.approx(11 + 31.0 / 60)
    assert f.utc_s == 12 * 3600 + 35 * 60 + 19
    r = parse_sentence(RMC)
    assert r.valid and r.lat_deg == pytest.approx(f.lat_deg)
    assert parse_sentence(HDT) == Heading(274.07, True, "HDT")
    assert parse_sentence(THS) == Heading(123.4, True, "THS")
    assert not parse_sentence(nmea("INTHS,123.4,V")).valid  # mode V: not valid
    assert not parse_sentence(nmea("GPGGA,,,,,,0,00,99.99,,,,,,")).valid  # no fix yet
    assert not parse_sentence(nmea("GPRMC,123519,V,4807.038,N,01131.000,E,0,0,230394,,")).valid


def test_checksums_splits_and_other_types():
    p = NmeaParser()
    stream = (GGA + "\r\n" + HDT.replace("*19", "*00") + "\r\n" + nmea("GPGSV,1,1,00") + "\r\n" + THS + "\r\n").encode()
    out = [x for b in stream for x in p.feed(bytes([b]))]
    assert [type(x) for x in out] == [GpsFix, Heading]
    assert p.counters["bad"] == 1 and "checksum" in p.last_error and p.counters["ignored"] == 1


def test_ten_thousand_fuzzed_frames_never_raise():
    rng = random.Random(150)
    good = [GGA, RMC, HDT, THS]
    p = NmeaParser()
    n_out = 0
    for _ in range(10_000):
        f = bytearray(rng.choice(good).encode())
        k = rng.randrange(5)
        if k == 0:
            f = bytearray(rng.randrange(256) for _ in range(rng.randrange(1, 100)))
        elif k == 1:
            f[rng.randrange(1, len(f))] = rng.randrange(256)
        elif k == 2:
            f = f[: rng.randrange(1, len(f))]
        elif k == 3:  # a field garbled but the checksum recomputed: the parser, not the checksum, must catch it
            body = f[1 : f.index(b"*")].decode().split(",")
            body[rng.randrange(1, len(body))] = rng.choice(["", "x", "99999", "-1", "1e999", "nan", "4807.0.38"])
            f = bytearray(nmea(",".join(body)).encode())
        n_out += len(p.feed(bytes(f) + b"\r\n"))
    assert p.counters["bad"] > 1000 and n_out > 1000


def test_the_udp_tcp_and_serial_links_deliver_with_arrival_times():
    async def run():
        got = {"udp": [], "tcp": [], "serial": []}
        udp_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        udp_sock.bind(("127.0.0.1", 0))
        udp_port = udp_sock.getsockname()[1]
        udp_sock.close()
        links = [NmeaLink(f"udp:127.0.0.1:{udp_port}", lambda x, t: got["udp"].append((x, t)))]

        async def serve(reader, writer):
            writer.write((GGA + "\r\n" + HDT[:10]).encode())
            await writer.drain()
            writer.write((HDT[10:] + "\r\n").encode())
            await writer.drain()
            await asyncio.sleep(0.5)
            writer.close()

        server = await asyncio.start_server(serve, "127.0.0.1", 0)
        links.append(
            NmeaLink(
                f"tcp:127.0.0.1:{server.sockets[0].getsockname()[1]}",
                lambda x, t: got["tcp"].append((x, t)),
                retry_s=0.05,
            )
        )
        links.append(NmeaLink("serial:loop://:4800", lambda x, t: got["serial"].append((x, t))))
        try:
            for link in links:
                await link.start()
            out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            out.sendto(RMC.encode(), ("127.0.0.1", udp_port))  # one sentence a datagram, no line end
            out.close()
            links[2].serial_port.write((THS + "\r\n").encode())  # pyserial's loop:// reads back what is written
            for _ in range(100):
                if got["udp"] and len(got["tcp"]) >= 2 and got["serial"]:
                    break
                await asyncio.sleep(0.02)
        finally:
            for link in links:
                await link.close()
            server.close()
            await server.wait_closed()
        return got

    got = asyncio.run(run())
    assert [type(x) for x, _ in got["udp"]] == [GpsFix]
    assert [type(x) for x, _ in got["tcp"][:2]] == [GpsFix, Heading]
    assert [x for x, _ in got["serial"]] == [Heading(123.4, True, "THS")]
    assert all(isinstance(t, float) for v in got.values() for _, t in v)


def test_bad_link_urls_are_refused_naming_the_form():
    with pytest.raises(ValueError, match="expected udp:HOST:PORT"):
        NmeaLink("rs232:/dev/ttyS0", lambda x, t: None)
