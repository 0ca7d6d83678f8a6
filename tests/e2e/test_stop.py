"""Stopping: one Ctrl-C (SIGINT) or SIGTERM ends uuv-sitl and the autopilot promptly in every mode,
with zero RPM on the bus, no traceback, exit 130 / 143; a second Ctrl-C kills at once.

Before: with --sim-clock the autopilot ignored signals once the simulator stopped ticking, and
uuv-sitl --auto could only be SIGKILLed. The deadline asserted is the issue's 2 s plus 1 s of
margin for this shared machine (measured: 0.1-1.0 s).
"""

from __future__ import annotations

import os
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_sitl_e2e import PLAN, CanSniffer

DEADLINE_S = 3.0


def children_of(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def alive(pid: int) -> bool:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return False
    return fields[0] != "Z"


def last_rpm_commands(frames) -> dict[int, int]:
    last = {}
    for _, arb, data in frames:
        if arb >> 8 == 3:
            last[arb & 0xFF] = struct.unpack(">i", data[:4])[0]
    return last


def start_sitl(tmp_path, instance, *extra):
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--instance",
            str(instance),
            "--mission",
            str(PLAN),
            "--state-dir",
            str(tmp_path / "s"),
            "--log-dir",
            str(tmp_path / "l"),
            *extra,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_thrust(sniff, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if any(v != 0 for v in last_rpm_commands(sniff.frames).values()):
            return
        time.sleep(0.2)
    raise AssertionError("the vehicle never moved")


@pytest.mark.parametrize(
    "sig,extra,instance",
    [
        (signal.SIGINT, ("--auto", "--speedup", "20"), 21),
        (signal.SIGTERM, ("--auto", "--speedup", "20"), 22),
        (signal.SIGINT, ("--auto", "--wall-clock"), 23),
    ],
)
def test_one_signal_stops_sitl_and_the_autopilot(tmp_path, sig, extra, instance):
    sniff = CanSniffer(instance)
    sniff.start()
    p = start_sitl(tmp_path, instance, *extra)
    kids = []
    try:
        wait_for_thrust(sniff)
        kids = children_of(p.pid)
        assert kids, "the autopilot child was not found"
        t0 = time.monotonic()
        p.send_signal(sig)
        out, err = p.communicate(timeout=30)
        took = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        for k in kids:
            if alive(k):
                os.kill(k, signal.SIGKILL)
        time.sleep(0.3)  # the last frames on the bus
        sniff.stop = True
        sniff.join(5)
    assert p.returncode == 128 + sig, (p.returncode, err[-1500:])
    assert took < DEADLINE_S, took
    assert "Traceback" not in err
    assert "uuv-autopilot: stopped after" in out  # the autopilot closed down itself, not SIGKILLed
    assert not any(alive(k) for k in kids)
    assert last_rpm_commands(sniff.frames) == {1: 0, 2: 0, 3: 0}  # zero RPM sent on exit, every ESC


def test_a_second_ctrl_c_kills_at_once(tmp_path):
    p = start_sitl(tmp_path, 24, "--auto", "--speedup", "20")
    kids = []
    try:
        end = time.monotonic() + 60
        while time.monotonic() < end and not kids:
            time.sleep(0.2)
            kids = children_of(p.pid)
        time.sleep(2.0)
        p.send_signal(signal.SIGINT)
        p.send_signal(signal.SIGINT)
        p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    time.sleep(0.2)
    assert p.returncode == 130
    assert not any(alive(k) for k in kids)
    for k in kids:
        if alive(k):
            os.kill(k, signal.SIGKILL)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_the_autopilot_stops_when_its_simulator_has_stalled(tmp_path, sig):
    """--sim-clock with nobody sending time: the loop waits for a clock that never moves."""
    import socket

    import can

    def free_port():
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.bind(("127.0.0.1", 0))
            return sock.getsockname()[1]

    port = 43113 + 25
    group = "239.74.163.2"
    bus = can.Bus(interface="udp_multicast", channel=group, port=port, hop_limit=0)
    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "can: {interface: udp_multicast, channel: '%s', options: {port: %d, hop_limit: 0}}\n" % (group, port)
    )
    ap = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "autopilot.runtime.cli",
            "--config",
            str(cfg),
            "--sim-clock",
            "--nav",
            f"udpin:127.0.0.1:{free_port()}",
            "--gcs",
            f"udpout:127.0.0.1:{free_port()}",
            "--state-dir",
            str(tmp_path / "s"),
            "--log-dir",
            str(tmp_path / "l"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        for _ in range(5):
            ap.stdout.readline()  # the start-up report: it is running
        time.sleep(1.0)
        t0 = time.monotonic()
        ap.send_signal(sig)
        out, err = ap.communicate(timeout=30)
        took = time.monotonic() - t0
        frames = []
        while (m := bus.recv(timeout=0.5)) is not None:
            frames.append((0.0, m.arbitration_id, bytes(m.data)))
    finally:
        if ap.poll() is None:
            ap.kill()
            ap.wait()
        bus.shutdown()
    assert ap.returncode == 128 + sig and took < DEADLINE_S and "Traceback" not in err
    assert "stopped after" in out
    assert last_rpm_commands(frames) == {1: 0, 2: 0, 3: 0}
