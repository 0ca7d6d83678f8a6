"""QGroundControl's connect sequence against a running vehicle, as its source does it, timed.

QGroundControl itself does not run here (no display); this replays what its
InitialConnectStateMachine sends to an ArduPilot vehicle, step by step, each step waiting for
the answer QGC waits for (src/Vehicle/InitialConnectStateMachine.cc):
  1. MAV_CMD_REQUEST_MESSAGE(AUTOPILOT_VERSION)      -> ACK + AUTOPILOT_VERSION (capability bits)
  2. MAV_CMD_REQUEST_MESSAGE(PROTOCOL_VERSION)       -> ACK + PROTOCOL_VERSION (else MAVLink 1)
  3. (AVAILABLE_MODES: daily builds only, skipped)
  4. MAV_CMD_REQUEST_MESSAGE(COMPONENT_METADATA 397) -> ACK + COMPONENT_METADATA; QGC's
     ComponentInformationManager then reads the general metadata file its URI names over MAVLink
     FTP, and the parameter metadata file that one names (here: how many parameters it describes)
  5. PARAM_REQUEST_LIST                              -> every PARAM_VALUE
  6. MISSION_REQUEST_LIST                            -> MISSION_COUNT (+ items; an ArduPilot's home at 0)
  7. MISSION_REQUEST_LIST(FENCE), since MISSION_FENCE is claimed -> MISSION_COUNT
  8. rally: skipped, MISSION_RALLY is not claimed.
Prints the time of each step and the total (the issue's bar: under 3 s, on MAVLink 2).

    python bench/bench_qgc_connect.py [--baseline REV]   # starts its own vehicle (in-process, loopback UDP)
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
import same_run  # noqa: E402

same_run.use_code()
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "runtime"))

from pymavlink import mavutil  # noqa: E402

M = mavutil.mavlink
MSG_PROTOCOL_VERSION, MSG_COMPONENT_METADATA = 300, 397


def _ack(conn, command, timeout=3.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.2)
        if m is not None and m.command == command:
            return m
    return None


def ftp_get(conn, path: str, session: int = 7, timeout: float = 3.0) -> bytes | None:
    """A file over MAVLink FTP as QGC's FTPManager reads it: OpenFileRO, BurstReadFile to the end."""
    import struct

    from pymavlink.mavftp_op import FTP_OP

    seq = [0]

    def send(opcode, size=0, offset=0, data=None):
        seq[0] += 1
        raw = bytes(FTP_OP(seq[0], session, opcode, size, 0, 0, offset, bytearray(data) if data else None).pack())
        conn.mav.file_transfer_protocol_send(0, 1, 1, list(raw + bytes(251 - len(raw))))

    def replies():
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = conn.recv_match(type="FILE_TRANSFER_PROTOCOL", blocking=True, timeout=0.2)
            if m is not None:
                raw = bytes(m.payload)
                _, sess, opc, size, req, burst, _, ofs = struct.unpack_from("<HBBBBBBI", raw)
                if sess == session:
                    yield opc, req, burst, ofs, raw[12 : 12 + size]

    send(4, len(path), 0, path.encode())
    opened = next((r for r in replies() if r[1] == 4), None)
    if opened is None or opened[0] != 128:
        return None
    total, got = struct.unpack("<I", opened[4][:4])[0], bytearray()
    while len(got) < total:
        send(15, 239, len(got))
        for opc, req, burst, ofs, data in replies():
            if req != 15:
                continue
            if opc == 129:
                break
            got[ofs : ofs + len(data)] = data
            if burst:
                break
        else:
            return None
        if opc == 129:
            break
    send(1)
    return bytes(got)


def connect_like_qgc(conn, timeout=10.0) -> dict:
    """Run the sequence on a connected pymavlink ``conn``; returns what each step got and took."""
    got: dict = {}
    t0 = time.monotonic()

    def request(msg_id):
        conn.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, 0, 0, 0, 0, 0, 0)

    request(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    a = _ack(conn, M.MAV_CMD_REQUEST_MESSAGE)
    v = conn.recv_match(type="AUTOPILOT_VERSION", blocking=True, timeout=3.0)
    got["autopilot_version"] = (a.result if a else None, v.capabilities if v else None, time.monotonic() - t0)
    request(MSG_PROTOCOL_VERSION)
    a = _ack(conn, M.MAV_CMD_REQUEST_MESSAGE)
    # pymavlink's dialects lack PROTOCOL_VERSION (minimal.xml): it arrives as UNKNOWN_300, payload
    # version, min_version, max_version (uint16 LE) then the two 8-byte hashes
    pv = (
        conn.recv_match(type=["PROTOCOL_VERSION", "UNKNOWN_300"], blocking=True, timeout=3.0)
        if a and a.result == 0
        else None
    )
    max_v = None
    if pv is not None:
        if hasattr(pv, "max_version"):
            max_v = pv.max_version
        else:  # .data is the whole MAVLink 2 frame: 10 header bytes, then the (zero-truncated) payload
            frame = bytes(pv.data)
            payload = frame[10 : 10 + frame[1]].ljust(22, b"\0")
            max_v = int.from_bytes(payload[4:6], "little")
    got["protocol_version"] = (a.result if a else None, max_v, time.monotonic() - t0)
    request(MSG_COMPONENT_METADATA)
    a = _ack(conn, M.MAV_CMD_REQUEST_MESSAGE)
    described = None
    meta = (
        conn.recv_match(type=["COMPONENT_METADATA", "UNKNOWN_397"], blocking=True, timeout=3.0)
        if a and a.result == 0
        else None
    )
    if meta is not None:  # not in pymavlink's dialect: the frame's payload, time_boot_ms u32, file_crc u32, uri
        import json
        import re

        frame = bytes(meta.data)
        uri = frame[10 : 10 + frame[1]].ljust(108, b"\0")[8:].rstrip(b"\0").decode()
        path = lambda u: re.sub(r"^/??\[;comp=\d+\]", "", "/" + u[len("mftp://") :])  # noqa: E731  FTPManager::_parseURI
        general = ftp_get(conn, path(uri))
        types = json.loads(general)["metadataTypes"] if general else []
        param = next((t for t in types if t["type"] == 1), None)
        data = ftp_get(conn, path(param["uri"])) if param else None
        described = len(json.loads(data)["parameters"]) if data else None
    got["component_metadata"] = (a.result if a else None, described, time.monotonic() - t0)
    conn.mav.param_request_list_send(1, 1)
    seen, total, end = set(), None, time.monotonic() + timeout
    while time.monotonic() < end and (total is None or len(seen) < total):
        p = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if p is not None:
            seen.add(p.param_index)
            total = p.param_count
    got["parameters"] = (len(seen), total, time.monotonic() - t0)
    for name, mtype in (("mission", M.MAV_MISSION_TYPE_MISSION), ("fence", M.MAV_MISSION_TYPE_FENCE)):
        conn.mav.mission_request_list_send(1, 1, mtype)
        c = conn.recv_match(type="MISSION_COUNT", blocking=True, timeout=3.0)
        for seq in range(c.count if c else 0):
            conn.mav.mission_request_int_send(1, 1, seq, mtype)
            conn.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=3.0)
        if c is not None:
            conn.mav.mission_ack_send(1, 1, 0, mtype)
        got[name] = (c.count if c else None, c.mission_type if c else None, time.monotonic() - t0)
    got["total_s"] = time.monotonic() - t0
    return got


def main(argv: list[str] | None = None) -> None:
    from helpers import VehicleThread, free_port, gcs, hello

    port = free_port()
    with tempfile.TemporaryDirectory() as tmp, VehicleThread([f"udpin:127.0.0.1:{port}"], Path(tmp)):
        conn = gcs(f"udpout:127.0.0.1:{port}")
        hello(conn)
        got = connect_like_qgc(conn)
        conn.close()
    for step, value in got.items():
        print(f"{step:20s} {value}")
    same_run.figure("QGC connect sequence", got["total_s"], "s", target=3.0)
    print(f"QGC connect sequence: {got['total_s']:.3f} s (bar: < 3 s)")


if __name__ == "__main__":
    same_run.main(main)
