"""Current segments and the environment section of a scenario (sitl/plant/environment.py)."""

import math

import numpy as np
import pytest

from autopilot.config import ConfigError
from sitl.plant.environment import Current, Environment


def test_current_is_active_on_its_half_open_interval_only():
    c = Current(0.3, math.radians(90.0), start_s=100.0, end_s=300.0)
    assert c.ne(99.99) == (0.0, 0.0)
    n, e = c.ne(100.0)
    assert n == pytest.approx(0.0, abs=1e-12) and e == pytest.approx(0.3)
    assert c.ne(300.0) == (0.0, 0.0)


def test_segments_step_the_current_instead_of_adding_up():
    env = Environment.from_mapping(
        {
            "current": [
                {"speed_ms": 0.2, "direction_deg": 0.0, "end_s": 200.0},
                {"speed_ms": 0.4, "direction_deg": 180.0, "start_s": 200.0, "end_s": 400.0},
            ]
        }
    )
    assert env.current_ne(199.0) == pytest.approx((0.2, 0.0))
    assert env.current_ne(200.0) == pytest.approx((-0.4, 0.0), abs=1e-12)
    assert env.current_ne(400.0) == (0.0, 0.0)
    assert env.describe()["current"][1]["end_s"] == 400.0
    assert "end_s" not in Environment.from_mapping({"current": {"speed_ms": 0.1}}).describe()["current"][0]


@pytest.mark.parametrize(
    "bad, needle",
    [
        ({"current": {"speed_ms": 0.1, "end_s": "later"}}, "current[0].end_s"),
        ({"current": {"speed_ms": 0.1, "end_s": -1}}, "must be >= 0"),
        ({"current": {"speed_ms": 0.1, "until": 5}}, "unknown key 'until'"),
    ],
)
def test_bad_current_names_the_field(bad, needle):
    with pytest.raises(ConfigError, match=r".*" + needle.replace("[", r"\[").replace("]", r"\]")):
        Environment.from_mapping(bad)


def test_a_current_with_a_gradient_changes_speed_across_the_area_never_below_zero():
    env = Environment.from_mapping(
        {"current": {"speed_ms": 0.3, "direction_deg": 90.0, "gradient_ms_per_km": 0.5, "gradient_direction_deg": 0.0}}
    )
    assert env.current_ne(0.0) == pytest.approx((0.0, 0.3), abs=1e-12)
    assert env.current_ne(0.0, 200.0, 50.0) == pytest.approx((0.0, 0.4), abs=1e-12)  # 0.2 km north: +0.1 m/s
    assert env.current_ne(0.0, -1000.0, 0.0) == pytest.approx((0.0, 0.0), abs=1e-12)  # 0.3 - 0.5: none, not reversed
    n, e = env.current_ne(0.0, np.array([0.0, 200.0]), np.array([0.0, 0.0]))  # lanes
    assert e == pytest.approx([0.3, 0.4])
    assert Environment.from_mapping(env.describe()) == env  # the summary reads back as the scenario
    with pytest.raises(ConfigError, match="gradient_ms_per_km"):
        Environment.from_mapping({"current": {"speed_ms": 0.3, "gradient_ms_per_km": "steep"}})
