"""The core's mission store: the only writer of the current item, runs through DO_JUMPs, and the
persistence interface (a refused write keeps the old mission whole)."""

import pytest

from autopilot.core.geometry.geo import Home
from autopilot.core.mission.items import Mission, MissionItem
from autopilot.core.mission.store import MissionStore, StoreError

HOME = Home(59.88, 10.65)


def wp(n):
    return MissionItem(16, 1, x=float(n), y=0.0)  # local frame: x m north


# 0: wp 10, 1: wp 20, 2: DO_JUMP to 0 once, 3: wp 30
MISSION = Mission((wp(10), wp(20), MissionItem(177, 2, param1=0, param2=1), wp(30)))


def test_current_has_no_setter_outside_the_store():
    s = MissionStore(MISSION, HOME)
    with pytest.raises(AttributeError):
        s.current = 3


def test_a_run_follows_the_jump_and_moves_current_with_each_waypoint_reached():
    s = MissionStore(MISSION, HOME)
    legs = s.start(HOME)
    assert list(legs.north) == [10.0, 20.0, 10.0, 20.0, 30.0] and legs.item_seq == (0, 1, 0, 1, 3)
    assert s.running and s.current == 0
    assert [s.advance(k) for k in (1, 2, 3, 4)] == [(0, 1), (1, 0), (0, 1), (1, 3)]
    assert s.current == 3
    assert s.advance(5) == (3, None) and s.current == 3  # the end: current stays on the last
    s.finish()
    assert not s.running and s.current == 3


def test_a_run_starts_at_the_current_item_and_set_current_ends_a_run():
    s = MissionStore(MISSION, HOME)
    assert s.set_current(3) and s.current == 3
    assert s.start(HOME).item_seq == (3,) and s.running
    assert s.set_current(1) and not s.running and s.current == 1
    assert not s.set_current(4) and not s.set_current(-1) and s.current == 1  # no such item: unchanged


def test_a_start_with_no_waypoint_ahead_begins_no_run():
    s = MissionStore(Mission((wp(10), MissionItem(178, 2, param2=1.0))), HOME)
    s.set_current(1)
    assert len(s.start(HOME)) == 0 and not s.running and s.current == 1


class Disk:
    deferred = False

    def __init__(self, fail=False):
        self.fail, self.written = fail, []

    def write(self, home, mission):
        if self.fail:
            raise StoreError("disk full")
        self.written.append((home, mission))


def test_replace_persists_then_commits_and_a_refused_write_keeps_the_old_mission():
    disk = Disk()
    s = MissionStore(MISSION, HOME, disk)
    s.start(HOME)
    new = Mission((wp(5),))
    s.replace(new)
    assert disk.written == [(HOME, new)] and s.mission is new and s.current == 0 and not s.running
    disk.fail = True
    with pytest.raises(StoreError):
        s.replace(MISSION)
    assert s.mission is new


def test_deferred_persistence_is_written_apart_from_the_commit():
    disk = Disk()
    disk.deferred = True
    s = MissionStore(MISSION, HOME, disk)
    assert s.deferred and not MissionStore(MISSION, HOME).deferred
    new = Mission((wp(5),))
    s.write(new)  # the runtime's worker thread
    assert s.mission is MISSION and disk.written == [(HOME, new)]
    s.commit(new)  # back on the loop
    assert s.mission is new
