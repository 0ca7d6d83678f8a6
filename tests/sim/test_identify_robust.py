"""uuv-identify on logs as they come off a vehicle: it gives finite coefficients with finite standard
errors, or refuses the log with a message naming what was wrong; never NaN, never a vehicle file
with a non-finite value.

- The regression: the SYSID log SITL flew through the real autopilot on the survey pod
  (tests/fixtures/sysid-survey-pod-sitl.csv.gz, the columns the fit reads) on which the first
  instrumental-variable pass's hull ran away open loop (its N_rr below 0) and every coefficient
  came out NaN. It is a complete manoeuvre: it must fit, to the targets the e2e test asks.
- Why it ran away, on its own: a hull with negative quadratic damping simulated open loop.
- Properties over logs: flown in process (hulls drawn +/-40 % around the MkII's, navigation
  presets, seeds), then damaged as real logs are (gaps, rows that are not numbers, a clock that
  steps back, an ESC that falls silent, segments missing, extra noise).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from autopilot.config import Params
from autopilot.core.guidance.sysid import Segment
from autopilot.core.model.hull import Hull
from sitl.bringup.identify import (
    IV_RESET_S,
    UNKNOWNS,
    IdentifyError,
    Prior,
    departure_bounds,
    hull_of,
    identify,
    instrument_hull,
    manoeuvre_series,
    read_control_log,
    simulate_states,
)
from sitl.bringup.sysid_flight import fly_sysid
from sitl.cli.uuv_identify import main as identify_main
from sitl.plant.sensors import load_nav
from sitl.plant.thrusters import ThrusterSpec
from sitl.scenarios.scenario import load_scenario
from sitl.scenarios.vehicle import load_vehicle

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "sysid-survey-pod-sitl.csv.gz"


def finite_everywhere(ident) -> None:
    for n in UNKNOWNS:
        assert math.isfinite(ident.value(n)) and math.isfinite(ident.se(n)) and ident.se(n) > 0.0, n
    for name, (v, se) in {**ident.b0(), "d11": ident.d11(), "d66": ident.d66()}.items():
        assert math.isfinite(v) and math.isfinite(se) and se > 0.0, name
    h = ident.hull()
    assert h.m11 > 0 and h.m22 > 0 and h.m22 * h.m66 > h.m26**2  # a mass matrix, positive definite
    assert all(math.isfinite(x) for x in ident.validation.values())


def test_the_sitl_log_that_gave_nan_fits_the_survey_pod(tmp_path, capsys):
    out, res = tmp_path / "pod.yaml", tmp_path / "fit.json"
    assert identify_main([str(FIXTURE), "--prior", "mkii", "--out", str(out), "--json", str(res)]) == 0
    fitted, true = load_vehicle(str(out)), load_vehicle("survey-pod").hull  # the file is one the simulators fly
    h = fitted.hull
    assert h.b_surge == pytest.approx(true.b_surge, rel=0.05) and h.b_yaw == pytest.approx(true.b_yaw, rel=0.05)
    for name in ("m11", "m22", "m66"):
        assert getattr(h, name) == pytest.approx(getattr(true, name), rel=0.10), name
    assert h.X_u + h.X_uu == pytest.approx(true.X_u + true.X_uu, rel=0.10)
    assert fitted.thrusters.astern_ratio == pytest.approx(0.7, rel=0.05)
    assert "nan" not in out.read_text().lower() and "nan" not in res.read_text().lower()


def test_a_hull_that_runs_away_open_loop_is_restarted_from_the_measurement():
    """The failure on its own, with the hull the first pass gave on that log: its N_rr < 0 makes
    r' grow as r^2 once |r| > N_r / |N_rr| (0.6 rad/s), which going astern open loop it reaches,
    and r overflows within a second; bounded, the simulation restarts from the measured state
    each time it leaves it and stays finite; the instruments' hull is the dissipative one."""
    series = manoeuvre_series(read_control_log(FIXTURE))
    s = series[0]
    prior = Prior()
    first_pass = dict(
        m11=50.473,
        X_u=0.155,
        X_uu=11.469,
        astern_ratio=0.696,
        m22=78.592,
        m26=4.476,
        m66=23.033,
        Y_r=2.769,
        Y_v=5.114,
        Y_vv=279.399,
        N_v=50.367,
        N_r=10.225,
        N_rr=-16.545,
    )
    bad = hull_of(np.array([first_pass[n] for n in UNKNOWNS]), prior)
    with np.errstate(all="ignore"):
        free = simulate_states(s, bad, prior.k, prior.arm_m, 0.696, 0.0, IV_RESET_S)
    assert not np.isfinite(free.r).all()  # unbounded, it overflows (the NaN of the issue)
    bounds = departure_bounds(series)
    bounded = simulate_states(s, bad, prior.k, prior.arm_m, 0.696, 0.0, IV_RESET_S, bounds)
    assert np.isfinite(bounded.r).all() and len(bounded.departures) > 0
    assert (s.segment[bounded.departures] == Segment.SURGE).any()  # astern, where the controller held it
    assert np.abs(bounded.r - s.r).max() <= 2.0 * bounds[2]  # a tick's growth past the bound at most
    theta = prior.values()
    theta[UNKNOWNS.index("N_rr")] = -20.0
    assert instrument_hull(theta, prior, True).N_rr == 0.0
    theta[UNKNOWNS.index("m22")] = -1.0  # not a hull: the prior's instruments
    assert instrument_hull(theta, prior, True).m22 == pytest.approx(prior.hull.m22)


# -- properties over many logs ---------------------------------------------------------------------
FACTORS = ("X_udot", "Y_vdot", "Y_rdot", "N_rdot", "X_u", "X_uu", "Y_v", "Y_vv", "Y_r", "N_v", "N_r", "N_rr")


def draw_hull(rng: np.random.Generator) -> Hull:
    return Hull().scaled({k: float(rng.uniform(0.6, 1.4)) for k in FACTORS})


FLIGHTS = [  # (hull seed, scenario, nav preset, nav seed)
    (11, "paper-current", "dvl", 1),
    (12, "calm", "ins", 2),
    (13, "paper-current", "ideal", 3),
]


@pytest.fixture(scope="module")
def flights():
    out = []
    for hull_seed, scenario, nav, seed in FLIGHTS:
        true = draw_hull(np.random.default_rng(hull_seed))
        f = fly_sysid(
            load_scenario(scenario), hull=true, thrusters=ThrusterSpec(astern_ratio=0.75), nav=load_nav(nav), seed=seed
        )
        out.append((true, f.log))
    return out


def prior_for(true: Hull) -> Prior:
    return Prior.from_params(Params(), Hull(m=true.m))  # weighed: the dry mass; the rest the MkII's


@pytest.mark.parametrize("i", range(len(FLIGHTS)), ids=[f"{s}-{n}" for _, s, n, _ in FLIGHTS])
def test_drawn_hulls_under_each_navigation_meet_the_targets(flights, i):
    true, log = flights[i]
    ident = identify(log, prior_for(true))
    finite_everywhere(ident)
    b = ident.b0()
    assert b["surge"][0] == pytest.approx(true.b_surge, rel=0.05) and b["yaw"][0] == pytest.approx(true.b_yaw, rel=0.05)


def damaged(log: dict, rng: np.random.Generator, kinds: list[str]) -> dict:
    """A copy of a flown log with the damage a real one suffers."""
    log = {k: v.copy() for k, v in log.items()}
    n = len(log["t"])
    for kind in kinds:
        at = int(rng.integers(n // 10, n - n // 10))
        span = int(rng.integers(5, 400))
        if kind == "gap":  # rows lost (a stalled logger): the time jumps
            keep = np.ones(n, bool)
            keep[at : at + span] = False
            log = {k: v[keep] for k, v in log.items()}
            n = len(log["t"])
        elif kind == "nan":  # a state not a number (a navigation sample lost)
            col = str(rng.choice(["u", "v", "r", "psi", "rpm_port"]))
            log[col][rng.integers(0, n, size=int(rng.integers(1, 30)))] = np.nan
        elif kind == "clock_back":  # the clock steps back (a time sync that corrected it)
            log["t"][at:] -= float(rng.uniform(0.01, 5.0))
        elif kind == "silent_esc":  # an ESC stops reporting: no report, or its last one held
            col = str(rng.choice(["esc_rpm_port", "esc_rpm_stbd"]))
            log[col][at : at + span] = np.nan if rng.random() < 0.5 else log[col][at]
        elif kind == "segments":  # a manoeuvre cut short: some segments missing
            gone = rng.choice([int(s) for s in Segment], size=int(rng.integers(1, 5)), replace=False)
            log["sysid"][np.isin(log["sysid"], gone)] = 0
        elif kind == "noise":  # a noisier velocity sensor
            for c, sd in (("u", 0.02), ("v", 0.02), ("r", 0.01)):
                log[c] = log[c] + rng.normal(0.0, sd, n)
    return log


DAMAGE = st.lists(
    st.sampled_from(["gap", "nan", "clock_back", "silent_esc", "segments", "noise"]), min_size=1, max_size=4
)


@settings(max_examples=14, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(i=st.integers(0, len(FLIGHTS) - 1), kinds=DAMAGE, seed=st.integers(0, 2**31))
def test_a_damaged_log_fits_finite_or_is_refused_by_name(flights, i, kinds, seed):
    true, log = flights[i]
    bad = damaged(log, np.random.default_rng(seed), kinds)
    try:
        ident = identify(bad, prior_for(true))
    except IdentifyError as e:
        assert any(w in str(e) for w in ("segment", "manoeuvre", "SETTLE", "SURGE", "YAW", "ZIGZAG", "SPIN")), str(e)
        return
    finite_everywhere(ident)
    if "segments" not in kinds:  # every segment there: the damage costs accuracy, not the fit
        b = ident.b0()
        assert b["surge"][0] == pytest.approx(true.b_surge, rel=0.10)
        assert b["yaw"][0] == pytest.approx(true.b_yaw, rel=0.10)


def test_what_was_cut_from_a_log_is_said():
    t = np.arange(3000) * 0.02
    log = {
        "t": t,
        "psi": np.zeros(3000),
        "u": np.ones(3000),
        "v": np.zeros(3000),
        "r": np.zeros(3000),
        "rpm_port": np.full(3000, 800.0),
        "rpm_stbd": np.full(3000, 800.0),
        "sysid": np.full(3000, 2.0),
        "esc_rpm_port": np.full(3000, 790.0),
        "esc_rpm_stbd": np.full(3000, 790.0),
    }
    log["t"][1500:] -= 1.0  # the clock steps back a second
    log["esc_rpm_stbd"][2000:2100] = 100.0  # frozen while commanded 800
    log["u"][700] = np.nan
    notes: list[str] = []
    series = manoeuvre_series(log, notes=notes)
    text = " | ".join(notes)
    assert "does not move forward" in text and "SURGE" in text
    assert "ESC that stopped reporting" in text and "2.0 s" in text  # 100 ticks
    assert "not a number" in text
    assert sum(len(s.t) for s in series) == 3000 - 1 - 100
    assert all((np.diff(s.t) > 0).all() for s in series)


def test_a_log_with_nothing_excited_is_refused():
    n = 3000
    log = {
        "t": np.arange(n) * 0.02,
        "psi": np.zeros(n),
        "u": np.zeros(n),
        "v": np.zeros(n),
        "r": np.zeros(n),
        "rpm_port": np.zeros(n),
        "rpm_stbd": np.zeros(n),
        "sysid": np.full(n, 1.0),
    }
    with pytest.raises(IdentifyError, match="SETTLE"):
        identify(log, Prior())
