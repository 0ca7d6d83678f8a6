"""The real link layer fed random and corrupted bytes over UDP and TCP: it keeps answering."""

from __future__ import annotations

import random
import socket
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "runtime"))
from helpers import VehicleThread, free_port, gcs, hello, wait  # noqa: E402
from pymavlink.dialects.v20 import common as m  # noqa: E402


def garbage(rng: random.Random, n: int) -> list[bytes]:
    """Random bytes, and real frames with bytes flipped, truncated or run together."""
    tx = m.MAVLink(None, 255, 190)
    good = [
        bytes(x.pack(tx))
        for x in (
            m.MAVLink_param_request_list_message(1, 1),
            m.MAVLink_mission_count_message(1, 1, 3, 0),
            m.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0),
        )
    ]
    out = []
    for _ in range(n):
        kind = rng.randrange(4)
        if kind == 0:
            out.append(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300))))
        elif kind == 1:
            f = bytearray(rng.choice(good))
            for _ in range(rng.randrange(1, 4)):
                f[rng.randrange(len(f))] = rng.randrange(256)
            out.append(bytes(f))
        elif kind == 2:
            f = rng.choice(good)
            out.append(f[: rng.randrange(1, len(f))])
        else:
            out.append(b"\xfd" * rng.randrange(1, 40) + rng.choice(good)[3:])
    return out


def still_answers(conn, attempts=5):
    """A parameter read is answered. Asked again every 3 s: on a loaded machine the vehicle may
    still be parsing the thousands of garbage datagrams queued before the request (CI saw a
    single 3 s wait run out); the property is that it answers, not how fast under load."""
    for _ in range(attempts):
        conn.mav.param_request_read_send(1, 1, b"WP_RADIUS", -1)
        if wait(conn, "PARAM_VALUE", 3.0) is not None:
            return True
    return False


def test_udp_garbage(tmp_path):
    port = free_port()
    rng = random.Random(7)
    with VehicleThread([f"udpin:127.0.0.1:{port}"], tmp_path) as v:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        for chunk in garbage(rng, 3000):
            s.sendto(chunk, ("127.0.0.1", port))
        s.close()
        conn = gcs(f"udpout:127.0.0.1:{port}")
        hello(conn)
        assert still_answers(conn)
        assert v.endpoint.missions.store.mission.items == ()  # nothing got through as a mission
        conn.close()


def test_tcp_garbage_then_a_real_client(tmp_path):
    port = free_port(socket.SOCK_STREAM)
    rng = random.Random(11)
    with VehicleThread([f"tcpin:127.0.0.1:{port}"], tmp_path):
        for _ in range(5):
            s = socket.create_connection(("127.0.0.1", port))
            s.sendall(b"".join(garbage(rng, 400)))
            time.sleep(0.05)
            s.close()
        conn = gcs(f"tcp:127.0.0.1:{port}")
        hello(conn)
        assert still_answers(conn)
        conn.close()
