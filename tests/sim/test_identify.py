"""Identification (sitl.bringup.identify) of a hull flown through the SYSID manoeuvre in process: against the
hull it was really flown with, not against what the fit printed before.

- Ideal navigation on the MkII: the equations are the simulator's, so the fit must give back
  Table 1 itself (to a fraction of a percent) and the thrusters' lag.
- The issue's unknown vehicle (every coefficient off the MkII's by up to 40 %, thrust astern
  70 %, a slower spin-down) under a 5 Hz DVL's noise in 0.5 m/s of current, with the MkII as
  the prior: the issue's targets (b0 within 5 %, m11 m22 m66 d11 d66 within 10 %, the astern
  ratio within 5 %), and standard errors that cover the truth.
"""

import dataclasses
import math

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.model.hull import Hull
from sitl.bringup.identify import IdentifyError, Prior, identify, manoeuvre_series, read_control_log
from sitl.bringup.sysid_flight import fly_sysid
from sitl.plant.sensors import load_nav
from sitl.plant.thrusters import ThrusterSpec
from sitl.scenarios.scenario import load_scenario

UNKNOWN = {
    "m": 1.2,
    "Iz": 1.3,
    "X_udot": 1.3,
    "Y_vdot": 0.7,
    "Y_rdot": 1.4,
    "N_rdot": 1.35,
    "X_u": 1.2,
    "X_uu": 1.4,
    "Y_v": 0.6,
    "Y_vv": 1.3,
    "Y_r": 0.8,
    "N_v": 1.3,
    "N_r": 0.7,
    "N_rr": 1.4,
}


@pytest.fixture(scope="module")
def mkii_ideal():
    flight = fly_sysid(load_scenario("calm"))
    return flight, identify(flight.log, Prior.from_params(Params()))


@pytest.fixture(scope="module")
def unknown_dvl():
    true = Hull().scaled(UNKNOWN)
    spec = ThrusterSpec(astern_ratio=0.7, spin_down_s=0.2)
    flight = fly_sysid(load_scenario("paper-current"), hull=true, thrusters=spec, nav=load_nav("dvl"))
    return true, flight, identify(flight.log, Prior(Hull(m=true.m)))  # weighed: the dry mass; the rest the MkII's


def test_the_manoeuvre_stays_bounded_and_gentle_on_the_thrusters(mkii_ideal):
    flight, _ = mkii_ideal
    assert flight.complete and flight.log["t"][-1] <= 600.0
    assert flight.max_speed_ms < 1.6  # SID_SPEED 1 m/s; the largest surge step x 2.2 of its force
    assert flight.max_distance_m < 300.0  # SID_RADIUS
    assert flight.health.worst_reversals_per_min <= 3.0 and flight.health.saturation_fraction < 0.01


def test_ideal_navigation_gives_back_table_1(mkii_ideal):
    _, ident = mkii_ideal
    h = Hull()
    for name, true in (
        ("m11", h.m11),
        ("m22", h.m22),
        ("m26", h.m26),
        ("m66", h.m66),
        ("X_uu", h.X_uu),
        ("Y_v", h.Y_v),
        ("Y_vv", h.Y_vv),
        ("Y_r", h.Y_r),
        ("N_v", h.N_v),
        ("N_r", h.N_r),
        ("N_rr", h.N_rr),
    ):
        assert ident.value(name) == pytest.approx(true, rel=0.01), name
    assert ident.value("astern_ratio") == pytest.approx(1.0, abs=0.005)
    assert ident.fit.dead_band_rpm == 0.0
    assert ident.tau_up_s == pytest.approx(0.1, rel=0.02) and ident.tau_down_s == pytest.approx(0.1, rel=0.02)
    b = ident.b0()
    assert b["surge"][0] == pytest.approx(h.b_surge, rel=0.002) and b["yaw"][0] == pytest.approx(h.b_yaw, rel=0.002)
    v = ident.validation
    assert v["rms_u"] < 0.005 and v["rms_v"] < 0.005 and v["rms_r"] < math.radians(0.5)


def test_an_unknown_hull_under_dvl_noise_meets_the_targets(unknown_dvl):
    true, _, ident = unknown_dvl
    b = ident.b0()
    checks = [
        ("b0 surge", b["surge"], true.b_surge, 0.05),
        ("b0 yaw", b["yaw"], true.b_yaw, 0.05),
        ("m11", (ident.value("m11"), ident.se("m11")), true.m11, 0.10),
        ("m22", (ident.value("m22"), ident.se("m22")), true.m22, 0.10),
        ("m66", (ident.value("m66"), ident.se("m66")), true.m66, 0.10),
        ("d11", ident.d11(1.0), true.X_u + true.X_uu * 1.0, 0.10),
        ("d66", ident.d66(0.2), true.N_r + true.N_rr * 0.2, 0.10),
        ("astern", (ident.value("astern_ratio"), ident.se("astern_ratio")), 0.7, 0.05),
    ]
    for name, (value, se), truth, rel in checks:
        assert value == pytest.approx(truth, rel=rel), name
        assert abs(value - truth) <= 3.0 * se, f"{name}: {value:.4g} +/- {se:.2g} does not cover {truth:.4g}"
    for name in ("m11", "m22", "m66", "X_uu", "astern_ratio"):
        assert ident.identified(name), name
    assert ident.tau_down_s == pytest.approx(0.2, rel=0.05) and ident.tau_up_s == pytest.approx(0.1, rel=0.05)
    assert ident.validation["rms_u"] < 0.03 and ident.validation["rms_r"] < math.radians(1.0)


def test_the_identified_hull_is_the_vehicle_the_file_describes(unknown_dvl):
    true, _, ident = unknown_dvl
    h = ident.hull()
    assert h.m == true.m and h.m11 == pytest.approx(ident.value("m11"))
    assert h.b_yaw == pytest.approx(ident.b0()["yaw"][0])


def test_the_current_term_is_the_one_the_manoeuvre_shows(unknown_dvl, mkii_ideal):
    """In 0.5 m/s of current the fit tells the paper's -m u_c r from the textbook's none (the
    unknown hull is flown with the paper's, the prior is the MkII's, also the paper's); a hull
    flown with the textbook term in the same water is found textbook against that prior; in
    still water the two are the same equations and the prior's is kept."""
    _, _, ident = unknown_dvl
    assert ident.current_term["term"] == "paper" and ident.current_term["from"] == "manoeuvre"
    assert ident.current_term["chi2_textbook"] > ident.current_term["chi2_paper"] + 100
    assert mkii_ideal[1].current_term["from"] == "prior" and mkii_ideal[1].paper_term
    true = dataclasses.replace(Hull().scaled(UNKNOWN), paper_current_term=False)
    flight = fly_sysid(
        load_scenario("paper-current"), hull=true, thrusters=ThrusterSpec(astern_ratio=0.7), nav=load_nav("dvl")
    )
    ident = identify(flight.log, Prior(Hull(m=true.m)))
    assert ident.current_term["term"] == "textbook" and not ident.hull().paper_current_term
    assert ident.b0()["yaw"][0] == pytest.approx(true.b_yaw, rel=0.05)


def test_a_log_without_the_manoeuvre_is_refused_by_name(tmp_path):
    log = tmp_path / "control.csv"
    log.write_text(
        "t,psi,u,v,r,rpm_port,rpm_stbd,sysid\n" + "".join(f"{i * 0.02},0,1,0,0,500,500,0\n" for i in range(600))
    )
    with pytest.raises(IdentifyError, match="no identification manoeuvre"):
        manoeuvre_series(read_control_log(log))
    bad = tmp_path / "other.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(IdentifyError, match="missing t, psi"):
        read_control_log(bad)
    with pytest.raises(IdentifyError, match="nothing.csv"):
        read_control_log(tmp_path / "nothing.csv")


def test_the_manoeuvre_series_takes_velocity_at_its_measurement_time():
    """A 5 Hz velocity repeated on the ticks between samples is placed at the time it was measured."""
    n = 600
    t = np.arange(n) * 0.02
    meas = np.floor(t / 0.2) * 0.2 - 0.06  # 5 Hz, 60 ms late
    true_u = lambda x: 0.5 + 0.1 * x  # noqa: E731
    log = {
        "t": t,
        "psi": np.zeros(n),
        "u": true_u(meas),
        "v": np.zeros(n),
        "r": np.zeros(n),
        "rpm_port": np.zeros(n),
        "rpm_stbd": np.zeros(n),
        "sysid": np.ones(n),
        "nav_meas_age_ms": (t - meas) * 1e3,
    }
    s = manoeuvre_series(log)[0]
    inside = (t > 0.3) & (t <= meas[-1])  # beyond the last sample nothing is known: held
    assert np.allclose(s.u[inside], true_u(t[inside]), atol=1e-9)  # linear in time: interpolation is exact


def test_in_process_the_manoeuvre_ends_beyond_sid_radius_as_the_vehicle_ends_it():
    """SYSID mode ends the manoeuvre once the vehicle is farther than SID_RADIUS from where it
    began (core.vehicle.modes.SysidRun.outside); the in-process flight is the same run and stops
    there too, not 30 % beyond it."""
    from sitl.bringup.sysid_flight import fly_sysid

    f = fly_sysid(load_scenario("calm"), Params().replace(SID_RADIUS=100.0))
    assert f.left_radius and not f.complete and "left SID_RADIUS" in f.summary()
    assert 99.0 <= f.max_distance_m <= 100.0 + 0.05  # one tick past the line at 1.5 m/s
    whole = fly_sysid(load_scenario("calm"), Params())
    assert whole.complete and not whole.left_radius and whole.max_distance_m < 300.0


def _untuned_hull():
    """A hull the MkII's gains do not know: 54 kg, Iz 6.4, yaw added inertia and damping a quarter
    of the MkII's: its true yaw b is 2x ADH_B0 (a b0 below the true one makes the loop chatter)."""
    import yaml

    from autopilot.resources import config_file
    from sitl.scenarios.vehicle import vehicle_from_mapping

    v = yaml.safe_load(config_file("vehicle", "mkii.yaml").read_text())
    v["hull"].update(m=54.0, Iz=6.4, N_rdot=-2.0, N_r=1.0, N_rr=3.0)
    return vehicle_from_mapping(v, "untuned")


def test_on_an_untuned_hull_the_manoeuvre_holds_gently_or_stops_saying_why():
    """The closed-loop segments' b0 x SID_B0_SCALE (2): SETTLE and the surge steps with at most 6
    hard reversals a minute (with the MkII's b0 as they are, 102 and 106); with SID_B0_SCALE 1 the
    thrusters reverse beyond SID_REV_MAX and the manoeuvre stops, as SYSID mode stops it, saying so."""
    from autopilot.core.guidance.sysid import Segment
    from autopilot.core.vehicle.events import Cause
    from autopilot.core.vehicle.thruster_health import ThrusterHealth
    from sitl.plant.sensors import nav_conditions

    sc = _untuned_hull().fly_in(load_scenario("paper-current"))
    f = fly_sysid(sc, Params(), nav=nav_conditions("dvl"))
    assert f.complete and f.stopped is None
    seg, log = f.log["sysid"], f.log
    for s in (Segment.SETTLE, Segment.SURGE):
        m = seg == int(s)
        h = ThrusterHealth.from_series(np.c_[log["thrust_port"][m], log["thrust_stbd"][m]], 80.0, 0.02)
        assert max(h.reversals_per_min) <= 6.0, (s.name, h.reversals_per_min)
    raw = fly_sysid(sc, Params().replace(SID_B0_SCALE=1.0), nav=nav_conditions("dvl"))
    assert raw.stopped is Cause.SYSID_THRUSTERS and not raw.complete
    assert raw.log["t"][-1] < 60.0 and "SID_REV_MAX" in raw.summary()
