"""The systemd service: the shipped unit verifies, the notify protocol (READY, watchdog, STOPPING)."""

from __future__ import annotations

import shutil
import signal
import socket
import subprocess
import sys
import time

import pytest
from helpers import free_port

from autopilot.runtime.cli import main
from autopilot.runtime.sdnotify import SystemdNotifier


def notify_socket(tmp_path):
    path = str(tmp_path / "notify")
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(path)
    sock.settimeout(0.2)
    return sock, path


def received(sock, seconds):
    out, end = [], time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            out.append(sock.recv(4096).decode())
        except TimeoutError:
            pass
    return out


def test_the_notifier_speaks_the_protocol(tmp_path):
    sock, path = notify_socket(tmp_path)
    n = SystemdNotifier({"NOTIFY_SOCKET": path, "WATCHDOG_USEC": "2000000"})
    assert n.active and n.watchdog_s == 1.0  # half the watchdog period
    n.ready("loop 50 Hz")
    for t in (10.0, 10.5, 11.0, 11.2, 12.1):
        n.tick(t)
    n.stopping()
    assert received(sock, 0.3) == ["READY=1\nSTATUS=loop 50 Hz", "WATCHDOG=1", "WATCHDOG=1", "WATCHDOG=1", "STOPPING=1"]
    assert not SystemdNotifier({}).active  # outside systemd: nothing
    SystemdNotifier({}).tick(0.0)


def test_the_autopilot_tells_systemd_it_is_ready_alive_and_stopping(tmp_path):
    sock, path = notify_socket(tmp_path)
    env = {"NOTIFY_SOCKET": path, "WATCHDOG_USEC": "400000", "PATH": "/usr/bin:/bin"}
    ap = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "autopilot.runtime.cli",
            "--can",
            "virtual:sd-test",
            "--nav",
            f"udpin:127.0.0.1:{free_port()}",
            "--gcs",
            f"udpout:127.0.0.1:{free_port()}",
            "--state-dir",
            str(tmp_path / "s"),
            "--log-dir",
            str(tmp_path / "l"),
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        got: list[str] = []
        end = time.monotonic() + 120  # a busy machine takes seconds to start it: wait for what it says
        while time.monotonic() < end and ap.poll() is None and got.count("WATCHDOG=1") < 4:
            got += received(sock, 0.2)
        ap.send_signal(signal.SIGINT)
        ap.wait(20)
        got += received(sock, 0.5)
    finally:
        if ap.poll() is None:
            ap.kill()
            ap.wait()
        sock.close()
    assert got and got[0].startswith("READY=1")
    assert got.count("WATCHDOG=1") >= 4  # every 0.2 s from the control loop
    assert got[-1] == "STOPPING=1" and ap.returncode == 130


def test_the_written_unit_carries_this_installation_and_verifies(tmp_path, capsys):
    unit = tmp_path / "uuv-autopilot.service"
    assert main(["--write-service", str(unit), "--service-user", "uuv", "--service-can", "can1:250000"]) == 0
    text = unit.read_text()
    exec_line = next(ln for ln in text.splitlines() if ln.startswith("ExecStart="))
    exe = exec_line.split("=", 1)[1].split()[0]
    assert exe.startswith("/") and shutil.which(exe)  # the real, installed command: no hard-coded /usr/local
    for needle in (
        "Type=notify",
        "WatchdogSec=",
        "User=uuv",
        "StateDirectory=uuv",
        "LogsDirectory=uuv",
        "RestartPreventExitStatus=2",
        "bitrate 250000",
        "can1",
        "AmbientCapabilities=CAP_SYS_NICE",
        "ProtectHome=read-only",  # a venv under /home must stay readable
        "SuccessExitStatus=130 143 SIGINT SIGTERM",  # systemctl stop (SIGINT) and kill (SIGTERM) are clean exits
    ):
        assert needle in text, needle
    assert "@" not in exec_line and "@CAN@" not in text and "@USER@" not in text
    assert main(["--write-service", str(unit), "--service-can", "can 0"]) == 2
    assert "--service-can" in capsys.readouterr().err
    analyze = shutil.which("systemd-analyze")
    if analyze is None:
        pytest.skip("systemd-analyze is not installed here: the unit was checked by content only")
    run = subprocess.run([analyze, "verify", str(unit)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and run.stderr.strip() == "", run.stderr
