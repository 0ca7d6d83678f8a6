"""The vehicle's mission: the accepted items, home, the current item and the run through them. Pure.

As ArduPilot keeps ``AP_Mission`` apart from its transfer protocol, this store knows nothing of
MAVLink: the mission protocol (autopilot.protocol.mission) asks it to replace the mission or
set the current item, the vehicle's behaviour (autopilot.core.vehicle.behaviour) starts, advances and
ends a run. It is the only writer of ``current``.

A run: :meth:`start` plans the legs from an item on (DO_JUMPs unrolled, DO_CHANGE_SPEED applied:
core.mission.items.plan_legs) and makes the first waypoint's item current; :meth:`advance` moves to
the waypoint of leg k as the pilot reaches them; :meth:`finish` ends the run (complete,
replaced), :meth:`pause` when the vehicle leaves AUTO mid-run, keeping the start of the leg
it was on so the next run resumes that leg. ``current`` stays where the run left it, so AUTO
resumes there, and a GCS's MISSION_SET_CURRENT picks where the next run starts (and forgets
the pause). :attr:`state` is MISSION_CURRENT's mission_state.

Persistence is an interface (:class:`MissionPersistence`), implemented by the runtime's file
(autopilot.runtime.storage); a store without one keeps the mission in memory only.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Protocol

from autopilot.core.geometry.geo import Home
from autopilot.core.mission.items import Legs, Mission, plan_legs


class MissionState(IntEnum):
    """MAVLink MISSION_STATE (MISSION_CURRENT.mission_state)."""

    NO_MISSION = 1
    NOT_STARTED = 2
    ACTIVE = 3
    PAUSED = 4
    COMPLETE = 5


class StoreError(Exception):
    """A mission or parameter set could not be kept (e.g. the disk refused it)."""


class MissionPersistence(Protocol):
    """Keeps accepted missions across restarts."""

    deferred: bool  # True: write() may block on a disk; the caller runs it off the control loop

    def write(self, home: Home | None, mission: Mission) -> None:
        """Keep ``mission`` (any thread); StoreError when it cannot."""


class MissionStore:
    def __init__(
        self, mission: Mission | None = None, home: Home | None = None, persistence: MissionPersistence | None = None
    ):
        self._mission = mission or Mission()
        self.home = home
        self.persistence = persistence
        self._current = 0  # index into mission.items
        self._run: tuple[int, ...] | None = None  # the item behind each leg of the run in progress
        self._complete = False  # the last run reached the end of the mission
        self.resume_leg_start: tuple[float, float] | None = None  # paused: where the interrupted leg began (m N, E)

    @property
    def mission(self) -> Mission:
        return self._mission

    @property
    def current(self) -> int:
        """Index into ``mission.items`` of the active item (0 with no mission)."""
        return self._current

    @property
    def running(self) -> bool:
        """A run is in progress (the vehicle follows this mission)."""
        return self._run is not None

    @property
    def state(self) -> MissionState:
        if not self._mission.items:
            return MissionState.NO_MISSION
        if self._run is not None:
            return MissionState.ACTIVE
        if self.resume_leg_start is not None:
            return MissionState.PAUSED
        return MissionState.COMPLETE if self._complete else MissionState.NOT_STARTED

    # -- the accepted mission --------------------------------------------------------------
    @property
    def deferred(self) -> bool:
        """Persisting may block: write() on a worker thread, then commit() on the loop."""
        return self.persistence is not None and bool(getattr(self.persistence, "deferred", False))

    def write(self, mission: Mission) -> None:
        """Persist ``mission`` without making it current (any thread); StoreError if refused."""
        if self.persistence is not None:
            self.persistence.write(self.home, mission)

    def commit(self, mission: Mission) -> None:
        """Make an already persisted ``mission`` the mission: current item 0, any run ended."""
        self._mission = mission
        self._current = 0
        self._run = None
        self._complete = False
        self.resume_leg_start = None

    def replace(self, mission: Mission) -> None:
        """Persist and commit ``mission``; on StoreError the old mission stays, whole."""
        self.write(mission)
        self.commit(mission)

    def set_current(self, index: int) -> bool:
        """Make item ``index`` current (the next run starts there); False if it does not exist."""
        if not 0 <= index < len(self._mission):
            return False
        self._current = index
        self._run = None
        self._complete = False
        self.resume_leg_start = None
        return True

    # -- a run through it --------------------------------------------------------------------
    def start(self, origin: Home, first_index: int | None = None) -> Legs:
        """Plan the legs from item ``first_index`` (default: the current one) and begin the run.

        Returns the legs (empty when there is no waypoint from there on: no run begins)."""
        legs = plan_legs(self._mission, origin, self._current if first_index is None else first_index)
        self._complete = False
        self.resume_leg_start = None
        if len(legs) == 0:
            self._run = None
            return legs
        self._run = tuple(legs.item_seq)
        self._current = self._run[0]
        return legs

    def advance(self, reached_leg: int) -> tuple[int, int | None]:
        """Leg ``reached_leg`` (1-based, as the guidance counts) is done: (its item, the next
        waypoint's item or None at the end of the run), and that next item becomes current."""
        run = self._run or ()
        item = run[reached_leg - 1]
        nxt = run[reached_leg] if reached_leg < len(run) else None
        if nxt is not None:
            self._current = nxt
        return item, nxt

    def hold_at(self, index: int) -> None:
        """During a run: item ``index`` is current (a stop on its behalf: a hold, a delay)."""
        if self._run is not None:
            self._current = index

    def finish(self, complete: bool = False) -> None:
        """End the run (``complete``: it reached the end); ``current`` stays."""
        self._run = None
        self._complete = complete
        self.resume_leg_start = None

    def pause(self, leg_start: tuple[float, float]) -> None:
        """End the run mid-leg (the vehicle left AUTO): the next run from ``current`` begins
        its first leg at ``leg_start`` (m north, east), the start of the interrupted leg."""
        if self._run is not None:
            self._run = None
            self.resume_leg_start = leg_start
