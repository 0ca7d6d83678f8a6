"""The bring-up check (uuv-autopilot --check) against SITL as real processes, each fault injected:
the ESCs without their power frames, an ESC that never answers, the drivers' sensors; and a
vehicle that is ready. Exit 1 when the vehicle would refuse to arm, with the row that failed and
its fix; 0 when every check passes. Nothing is armed and nothing turns.

Instance 47 (ports and CAN offset by it), one run after the other."""

from __future__ import annotations

import subprocess
import sys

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
