"""SITL's scenario clock: a scenario's times count from the first thrust command (the mission's
start, t = 0 as in uuv-sim), not from the simulator's start, which is wall time before a ground
station arms. Stepped by hand on a python-can virtual bus, commands arriving as CAN frames."""

from dataclasses import replace

import can
import pytest

from autopilot.config import ConfigError
from drivers.can_codec import ThrusterCodec
from sitl.devices.server import Faults, H, SitlServer
from sitl.plant.environment import Current
from sitl.scenarios.scenario import load_scenario

WAIT_S = 7.3  # the vehicle sits this long before the thrusters are asked to turn


def _run(clock: str, channel: str):
    """Steps a calm scenario with a 0.5 m/s current from 4 s and a nav dropout over [2, 3) s; the
    thrusters are commanded from WAIT_S. Returns per step (sim time, ODOMETRY sent?, current north)."""
    sc = load_scenario("calm")
    sc = replace(sc, environment=replace(sc.environment, currents=(Current(0.5, 0.0, start_s=4.0),)))
    bus = can.Bus(interface="virtual", channel=channel)
    server = SitlServer(
        sc, bus, "udpout:127.0.0.1:9", faults=Faults(nav_dropouts=[(2.0, 1.0)]), lockstep=False, scenario_clock=clock
    )
    codec = ThrusterCodec()
    rows = []
    try:
        for k in range(int(round((WAIT_S + 6.0) / H))):
            if k * H >= WAIT_S - 1e-9:
                for name in ("port", "stbd"):
                    arb, data, ext = codec.encode_command(name, 300.0)
                    server._handle_frame(can.Message(arbitration_id=arb, data=data, is_extended_id=ext))
            before = server.counters["odometry"]
            server.step()
            cn, _ = server.scenario.environment.current_ne(server.scenario_t(server.t))
            rows.append((server.t, server.counters["odometry"] > before, cn))
    finally:
        bus.shutdown()
    return server, rows


def _dropout(rows):
    gone = [t for t, sent, _ in rows if not sent]
    return (min(gone), max(gone)) if gone else None


def test_the_scenario_starts_with_the_first_thrust_command():
    server, rows = _run("thrust", "scenario-clock-thrust")
    assert server.scenario_clock.epoch_s == pytest.approx(WAIT_S, abs=H)
    t0 = server.scenario_clock.epoch_s
    first, last = _dropout(rows)
    assert first == pytest.approx(t0 + 2.0, abs=1.5 * H) and last == pytest.approx(t0 + 3.0 - H, abs=1.5 * H)
    on = [t for t, _, cn in rows if cn > 0.0]
    assert min(on) == pytest.approx(t0 + 4.0, abs=1.5 * H)
    before = [sent for t, sent, _ in rows if t < t0]
    assert all(before)  # waiting to start, the scenario stands at its t = 0: no dropout, no current yet


def test_the_simulators_clock_is_kept_on_request():
    server, rows = _run("sitl", "scenario-clock-sitl")
    assert server.scenario_clock.epoch_s == 0.0
    first, last = _dropout(rows)
    assert first == pytest.approx(2.0, abs=1.5 * H) and last == pytest.approx(3.0 - H, abs=1.5 * H)
    assert min(t for t, _, cn in rows if cn > 0.0) == pytest.approx(4.0, abs=1.5 * H)


def test_a_window_from_zero_is_in_force_while_the_vehicle_waits():
    """surfaced from 0 for 5 s: GPS fixes at the surface before the dive and 5 s into the mission."""
    from sitl.plant.sensors import NavConditions, NavSensor

    sensor = NavSensor(NavConditions("x", velocity_rate_hz=10.0, bottom_lock_lost=((0.0, 5.0),)), H)
    sensor.clock.epoch_s = None
    ok = [sensor.observe(k * H, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0).vel_ok for k in range(200)]
    assert not any(ok[10:])  # 4 s waiting: the window is in force
    sensor.clock.epoch_s = 4.0
    ok = [sensor.observe(4.0 + k * H, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0).vel_ok for k in range(1, 400)]
    t_back = 4.0 + H * (1 + ok.index(True))
    assert t_back == pytest.approx(4.0 + 5.0, abs=0.1 + 2 * H)  # ... and 5 s of the mission, then lock is back
    assert all(ok[ok.index(True) :])


def test_an_unknown_scenario_clock_is_named():
    bus = can.Bus(interface="virtual", channel="scenario-clock-bad")
    try:
        with pytest.raises(ConfigError, match="'mission'.*thrust, sitl"):
            SitlServer(load_scenario("calm"), bus, "udpout:127.0.0.1:9", scenario_clock="mission")
    finally:
        bus.shutdown()
