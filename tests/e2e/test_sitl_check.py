"""The bring-up check (uuv-autopilot --check) against SITL as real processes, each fault injected:
the ESCs without their power frames, an ESC that never answers; the drivers' sensors with a DVL
port nothing listens on, an Underwater GPS URL mistyped, a GPS serial device the user may not
open, a DVL without bottom lock; and a vehicle that is ready. Exit 1 when the vehicle would
refuse to arm, with the row that failed and its fix; 0 when every check passes. Nothing is armed
and nothing turns.

Instance 47 (ports and CAN offset by it), one run after the other."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest


def check(tmp_path, *extra) -> tuple[int, str]:
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--check",
            "3",
            "--instance",
            "47",
            "--quiet",
            "--speedup",
            "10",
            "--state-dir",
            str(tmp_path / "state"),
            "--log-dir",
            str(tmp_path / "logs"),
            *extra,
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    return run.returncode, run.stdout


def rows(out: str) -> dict[str, str]:
    """device -> verdict, from the table."""
    got = {}
    for line in out.splitlines():
        for verdict in ("ok", "FAIL"):
            if line.endswith("  " + verdict) and not line.startswith(("device", "-")):
                got[line.split("  ")[0]] = verdict
    return got


@pytest.mark.parametrize(
    "fault, row, fix",
    [
        (("--no-power-frames",), "Battery (the ESCs' supply)", "CAN_STATUS_1_2_3_4_5"),
        (("--esc-dead", "stbd", "0"), "ESC stbd (node 2)", "check its CAN ID is 2"),
    ],
)
def test_a_fault_fails_its_row_with_the_fix_and_exits_1(tmp_path, fault, row, fix):
    rc, out = check(tmp_path, *fault)
    assert rc == 1, out
    got = rows(out)
    assert got[row] == "FAIL" and got["Navigation (ODOMETRY)"] == "ok" and got["Logging"] == "ok", out
    assert fix in out and "the vehicle would refuse to arm:" in out


def test_a_ready_vehicle_passes_every_row_and_exits_0(tmp_path):
    rc, out = check(tmp_path, "--sensors")
    got = rows(out)
    assert rc == 0, out
    assert set(got.values()) == {"ok"} and {"AHRS", "DVL", "GPS 1", "Clock (TIMESYNC)"} <= set(got), out
    assert "every pre-arm check passes: the vehicle would arm" in out


def closed_port() -> int:
    """A loopback TCP port nothing listens on (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def unopenable(tmp_path) -> str:
    """A path open(O_RDWR) refuses with EACCES, as a serial device is for a user outside dialout.
    As root file modes do not refuse; a read-only sysfs attribute still does (kernfs: EACCES)."""
    if os.geteuid() == 0:
        return "/sys/devices/system/cpu/online"
    path = tmp_path / "ttyUSB0"
    path.touch(mode=0o000)
    return str(path)


@pytest.mark.parametrize(
    "overlay, row, fix",
    [
        (lambda tmp: "navigation: {dvl: {port: %d}}" % closed_port(), "DVL", "nothing listens on that port"),
        (
            lambda tmp: "navigation: {ugps: {url: 'http://127.0.0.1:%d'}}" % closed_port(),
            "Underwater GPS",
            "nothing listens on that port",
        ),
        (lambda tmp: "navigation: {gps: {link: 'serial:%s:9600'}}" % unopenable(tmp), "GPS 1", "dialout group"),
    ],
    ids=["dvl-port", "ugps-url", "gps-permission"],
)
def test_a_sensor_that_does_not_open_fails_its_row_with_the_fix(tmp_path, overlay, row, fix):
    """The driver's own error (the OS's words) through to the row and its hint."""
    bad = Path(tmp_path / "fault.yaml")
    bad.write_text(overlay(tmp_path) + "\n")
    rc, out = check(tmp_path, "--sensors", "--autopilot-config", str(bad))
    got = rows(out)
    assert rc == 1 and got[row] == "FAIL" and got["AHRS"] == "ok", out
    assert fix in out, out


def test_a_dvl_without_bottom_lock_is_named_in_its_row(tmp_path):
    """The DVL speaks but never locks (out of the water, or the seabed out of range): its row says
    so, and without velocity over ground the vehicle would not arm."""
    rc, out = check(tmp_path, "--sensors", "--scenario-clock", "sitl", "--nav-set", "bottom_lock_lost=[[0, 100000]]")
    assert "bottom lock 0 %" in out and "no bottom lock: out of the water this is expected" in out, out
