"""Mission files (WPL 110, .plan) and what the pilot makes of a mission (plan_legs)."""

import json
import math

import pytest

from autopilot.core.geometry.geo import Home
from autopilot.core.mission.files import (
    MissionFileError,
    format_plan,
    format_wpl,
    load_mission_text,
    parse_plan,
    parse_wpl,
)
from autopilot.core.mission.items import Cmd, Frame, Mission, MissionItem, plan_legs
from autopilot.resources import config_file
from autopilot.runtime.storage import load_mission_file

HOME = Home(59.88, 10.65)


def test_shipped_paper_mission_is_the_papers_path_in_both_formats():
    pts = [(5, 0), (50, 50), (50, 100), (5, 150), (5, 200), (50, 200), (50, 250)]
    for name in ("paper.plan", "paper.waypoints"):
        home, mission = load_mission_file(config_file("missions", name))
        legs = plan_legs(mission, home)
        assert [(round(n, 3), round(e, 3)) for n, e in zip(legs.north, legs.east)] == pts
        assert list(legs.speed) == [1.0] * 7 and legs.item_seq == tuple(range(1, 8))


def test_round_trip_both_formats():
    m = Mission(
        (
            MissionItem(Cmd.NAV_WAYPOINT, Frame.GLOBAL_RELATIVE_ALT, 0, 3.0, 0, 0, 59.881, 10.652, 0.0),
            MissionItem(Cmd.DO_CHANGE_SPEED, Frame.MISSION, 1, 0.7, -1, 0),
            MissionItem(Cmd.NAV_WAYPOINT, Frame.LOCAL_NED, 0, 0, 0, 0, 12.5, -3.0, 0.0),
            MissionItem(Cmd.NAV_RETURN_TO_LAUNCH, Frame.MISSION),
        )
    )
    for fmt, parse in ((format_wpl, parse_wpl), (format_plan, parse_plan)):
        home, back = parse(fmt(HOME, m))
        assert home == HOME and len(back) == 4
        for a, b in zip(m.items, back.items):
            assert (a.command, a.frame) == (b.command, b.frame)
            assert a.x == pytest.approx(b.x, abs=1e-8) and a.param2 == pytest.approx(b.param2)


@pytest.mark.parametrize(
    "text,needle",
    [
        ("QGC WPL 100\n", "line 1"),
        (
            "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t59.9\t10.7\t0\t1\n1\t0\t3\t16\t0\t0\t0\n",
            "line 3: expected 12 fields",
        ),
        (
            "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t59.9\t10.7\t0\t1\n2\t0\t3\t16\t0\t0\t0\t0\t59.9\t10.7\t0\t1\n",
            "index 2, expected 1",
        ),
        (
            "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t59.9\t10.7\t0\t1\n1\t0\t3\t16\tx\t0\t0\t0\t59.9\t10.7\t0\t1\n",
            "not a number",
        ),
        (
            "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t59.9\t10.7\t0\t1\n1\t0\t3\t22\t0\t0\t0\t0\t59.9\t10.7\t0\t1\n",
            "item 1: command 22",
        ),
        (
            '{"fileType": "Plan", "mission": {"items": [{"type": "ComplexItem"}]}}',
            "mission.items[0]: type 'ComplexItem'",
        ),
        (
            '{"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "command": 16, "params": [0]}]}}',
            "7 values",
        ),
        ('{"fileType": "Plan",\n "mission": {,}}', "line 2"),
        ('{"fileType": "Nope"}', "fileType"),
        ("hello", "not a mission file"),
    ],
)
def test_malformed_files_name_the_line_or_item(text, needle):
    with pytest.raises(MissionFileError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        load_mission_text(text, "m")


def test_qgc_null_params_are_accepted():
    doc = {
        "fileType": "Plan",
        "mission": {
            "plannedHomePosition": [59.88, 10.65, 0],
            "items": [
                {"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, None, 59.8801, 10.6501, -5]}
            ],
        },
    }
    home, m = parse_plan(json.dumps(doc))
    assert m.items[0].param4 == 0.0 and home.lat_deg == 59.88
    assert m.items[0].depth_m == 5.0  # 5 m below home


def test_a_waypoint_above_home_is_refused_as_ardusub_does():
    doc = {
        "fileType": "Plan",
        "mission": {
            "plannedHomePosition": [59.88, 10.65, 0],
            "items": [{"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, 0, 59.8801, 10.6501, 5]}],
        },
    }
    with pytest.raises(MissionFileError, match="mission.items 0: altitude above home must be negative, got 5 m"):
        parse_plan(json.dumps(doc))


def test_do_jump_is_unrolled_and_rtl_ends_the_route():
    wp = lambda n, e: MissionItem(Cmd.NAV_WAYPOINT, Frame.LOCAL_NED, x=n, y=e)  # noqa: E731
    m = Mission(
        (
            wp(10, 0),
            wp(10, 10),
            MissionItem(Cmd.DO_JUMP, Frame.MISSION, 0, 2),
            wp(0, 10),
            MissionItem(Cmd.NAV_RETURN_TO_LAUNCH, Frame.MISSION),
            wp(99, 99),
        )
    )
    assert not m.errors()
    legs = plan_legs(m, HOME)
    assert list(zip(legs.north, legs.east)) == [(10, 0), (10, 10)] * 3 + [(0, 10), (0, 0)]
    assert legs.item_seq == (0, 1, 0, 1, 0, 1, 3, 4)
    legs = plan_legs(m, HOME, first_item=3)
    assert list(zip(legs.north, legs.east)) == [(0, 10), (0, 0)]


def test_acceptance_radius_from_param2_and_speed_changes():
    m = Mission(
        (
            MissionItem(Cmd.NAV_WAYPOINT, Frame.LOCAL_NED, 0, 4.0, x=10, y=0),
            MissionItem(Cmd.DO_CHANGE_SPEED, Frame.MISSION, 1, 0.5),
            MissionItem(Cmd.NAV_WAYPOINT, Frame.LOCAL_NED, 0, 0.0, x=20, y=0),
        )
    )
    legs = plan_legs(m, HOME)
    assert legs.radius[0] == 4.0 and math.isnan(legs.radius[1])
    assert math.isnan(legs.speed[0]) and legs.speed[1] == 0.5
