"""The heave plant against Fossen's decoupled heave equation: analytic solutions, the surface and
the seabed, lanes as single vehicles, the vertical thruster, the vessel SITL steps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.config import ConfigError
from autopilot.core.model.heave import Heave, heave_acceleration, terminal_speed
from autopilot.vehicle_file import vehicle_file
from sitl.plant.heave import heave_step
from sitl.plant.thrusters import VERTICAL, VerticalThruster

H = 0.02
DEEP = 1e4  # a seabed never reached


def run(hv, tau_z, seconds, w=0.0, z=50.0, floor=DEEP):
    for _ in range(round(seconds / H)):
        w, z = heave_step(hv, w, z, tau_z, H, floor)
    return w, z


def test_linear_damping_matches_the_exponential_solution():
    """Z_ww = 0: m33 w' = F - Z_w w has w = F/Z_w (1 - e^(-t/T)), z = z0 + F/Z_w (t - T (1 - e^(-t/T))), T = m33/Z_w."""
    hv = Heave(Z_ww=0.0, net_buoyancy_n=0.0)
    f, t = 12.0, 10.0
    w, z = run(hv, f, t)
    big_t = float(hv.m33 / hv.Z_w)
    assert w == pytest.approx(f / hv.Z_w * (1 - math.exp(-t / big_t)), rel=1e-9)
    assert z - 50.0 == pytest.approx(f / hv.Z_w * (t - big_t * (1 - math.exp(-t / big_t))), rel=1e-9)


def test_full_thrust_down_reaches_the_terminal_speed_of_the_quadratic_damping():
    hv = Heave()  # 20 N down against 2 N of buoyancy
    w, _ = run(hv, 20.0, 60.0)
    wt = terminal_speed(hv, 18.0)
    assert w == pytest.approx(wt, rel=1e-9)
    assert hv.Z_ww * wt**2 + hv.Z_w * wt == pytest.approx(18.0)
    assert heave_acceleration(hv, wt, 20.0) == pytest.approx(0.0, abs=1e-12)
    assert 0.27 < wt < 0.28  # the MkII's assumed coefficients: 0.276 m/s (docs/method.md)


def test_a_buoyant_vehicle_rises_to_the_surface_and_lies_there():
    hv = Heave()  # +2 N
    w, z = 0.0, 1.0
    surfaced_at = None
    for k in range(round(40.0 / H)):
        w, z = heave_step(hv, w, z, 0.0, H, DEEP)
        assert z >= 0.0
        if z == 0.0 and surfaced_at is None:
            surfaced_at = k * H
        if surfaced_at is not None:
            assert (z, w) == (0.0, 0.0)
    # the ascent at the terminal speed of 2 N (0.078 m/s) takes 12.8 s for 1 m, a little more from rest
    assert 12.8 < surfaced_at < 16.0
    w, z = run(hv, 20.0, 5.0, w=0.0, z=0.0)  # full thrust down takes it under again
    assert z > 0.5 and w > 0.0


def test_a_heavy_vehicle_sinks_to_the_seabed_and_lies_there():
    hv = Heave(net_buoyancy_n=-5.0)
    w, z = run(hv, 0.0, 120.0, z=0.0, floor=8.0)
    assert (w, z) == (0.0, 8.0)
    w, z = run(hv, -20.0, 5.0, w=0.0, z=8.0, floor=8.0)  # full thrust up lifts it off
    assert z < 7.5 and w < 0.0


def test_lanes_step_as_single_vehicles():
    hv_lanes = Heave(Z_w=np.array([8.0, 10.0, 12.0]), net_buoyancy_n=np.array([2.0, -1.0, 0.5]))
    tau = np.array([20.0, -20.0, 0.0])
    w, z = np.zeros(3), np.array([1.0, 3.0, 0.0])
    singles = [(0.0, 1.0), (0.0, 3.0), (0.0, 0.0)]
    for _ in range(500):
        w, z = heave_step(hv_lanes, w, z, tau, H, 10.0)
        singles = [
            heave_step(Heave(Z_w=zw, net_buoyancy_n=nb), sw, sz, float(t), H, 10.0)
            for (sw, sz), zw, nb, t in zip(singles, (8.0, 10.0, 12.0), (2.0, -1.0, 0.5), tau)
        ]
    assert np.array_equal(w, [s[0] for s in singles]) and np.array_equal(z, [s[1] for s in singles])


def test_the_vertical_thruster_gives_20_n_at_100_rpm_through_its_lag():
    v = VerticalThruster()
    assert (VERTICAL.max_rpm, VERTICAL.max_thrust_n) == (100.0, 20.0)
    thrusts = [v.step(500.0, H) for _ in range(100)]  # clipped to 100 rpm
    assert v.rpm == pytest.approx(100.0, rel=1e-6) and thrusts[-1] == pytest.approx(20.0, rel=1e-6)
    v = VerticalThruster()
    for _ in range(5):  # one time constant (0.1 s): 63 % of the RPM
        v.step(-100.0, H)
    assert v.rpm == pytest.approx(-100.0 * (1 - math.exp(-1.0)), rel=1e-9)


def test_the_vessel_floats_at_the_surface_and_dives_on_its_vertical_thruster():
    from autopilot.core.model.hull import Hull
    from sitl.plant.battery import PackSpec
    from sitl.plant.environment import Environment
    from sitl.plant.thrusters import ThrusterSpec
    from sitl.plant.vessel import Vessel

    def vessel(depth):
        env = Environment(water_depth_m=30.0)
        return Vessel(Hull(), ThrusterSpec(), env, (0.0,) * 6, PackSpec(), 0.2, start_depth_m=depth)

    alive = {"port": True, "stbd": True}
    v = vessel(0.0)
    for k in range(500):
        v.step({"port": 0.0, "stbd": 0.0}, alive, k * H, (k + 0.5) * H, H)  # the 2-D vehicle: no vertical command
    assert v.depth_m == 0.0
    v = vessel(3.0)
    for k in range(3000):
        v.step({"port": 0.0, "stbd": 0.0}, alive, k * H, (k + 0.5) * H, H)
    assert v.depth_m == 0.0  # unpowered, it floats up
    for k in range(3000):
        v.step({"port": 0.0, "stbd": 0.0, "vert": 100.0}, alive, k * H, (k + 0.5) * H, H)
    assert v.w == pytest.approx(terminal_speed(v.heave, 18.0), rel=1e-6) and 15.0 < v.depth_m < 17.0


def test_a_vehicle_files_heave_section_is_read_and_its_errors_named():
    hull = {"m": 40.0, "Iz": 8.0}
    v = vehicle_file({"hull": hull, "heave": {"Z_w": 12.0, "assumed": False}}, "my.yaml")
    assert (v.heave.Z_w, v.heave.Z_wdot, v.heave.assumed, v.heave.m) == (12.0, -38.4, False, 40.0)
    assert vehicle_file({"hull": hull}, "my.yaml").heave.assumed  # no section: the MkII's assumptions
    for bad, needle in (
        ({"Z_wdot": 5.0}, "my.yaml: heave.Z_wdot: 5 is outside"),
        ({"Z_ww": -1.0}, "heave.Z_ww"),
        ({"z_w": 1.0}, "unknown coefficient 'z_w'"),
        ({"net_buoyancy_n": "lots"}, "heave.net_buoyancy_n"),
    ):
        with pytest.raises(ConfigError, match=needle):
            vehicle_file({"hull": hull, "heave": bad}, "my.yaml")
    with pytest.raises(ConfigError, match="vertical_thruster.max_rpm"):
        vehicle_file({"hull": hull, "vertical_thruster": {"max_rpm": "fast"}}, "my.yaml")


def test_the_compiled_vertical_plant_is_the_thruster_and_heave_steps_bitwise():
    """thrust_and_heave on lanes (one compiled loop when numba is here) against the thruster's
    and the heave's own steps: the same thrust, w, z and RPM to the bit, through the surface,
    the seabed and a NaN command."""
    pytest.importorskip("numba")
    from sitl.plant.heave import heave_step, thrust_and_heave
    from sitl.plant.thrusters import VerticalThruster

    rng = np.random.default_rng(2)
    n = 200
    hv = Heave().scaled({"Z_w": rng.uniform(0.7, 1.3, n), "net_buoyancy_n": rng.uniform(0.5, 1.5, n)})
    ref, fast = VerticalThruster(n=n), VerticalThruster(n=n)
    assert fast.uniform_lag(0.02) is not None
    w_a = w_b = np.zeros(n)
    z_a = z_b = np.full(n, 0.5)
    top = bottom = 0
    for i in range(3000):
        cmd = rng.uniform(-40.0, 40.0, n) + 130.0 * math.sin(i / 300.0)
        if i == 50:
            cmd[3] = np.nan
        t_a = ref.step(cmd, 0.02)
        w_a, z_a = heave_step(hv, w_a, z_a, t_a, 0.02, 1.0)
        t_b, w_b, z_b = thrust_and_heave(fast, hv, cmd, w_b, z_b, 0.02, 1.0)
        for a, b in ((t_a, t_b), (w_a, w_b), (z_a, z_b), (ref.rpm, fast.rpm)):
            assert np.array_equal(a, b, equal_nan=True), i
        top, bottom = top + int((z_a == 0.0).sum()), bottom + int((z_a == 1.0).sum())
    assert top > 0 and bottom > 0
