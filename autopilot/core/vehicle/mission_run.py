"""AUTO's run through the mission: segments of legs between stops, stops kept, DO items timed. Pure.

As ArduPilot's AP_Mission: :meth:`MissionRunner.start` plans the legs from the store's current
item (core.mission.items.plan_legs: jumps unrolled, speeds and homes attached to the waypoints) and
begins; :meth:`MissionRunner.update` runs after each pilot step and moves the store's cursor as
waypoints are reached, keeps the stops (a waypoint's hold time, LOITER_TIME, NAV_DELAY) and fires
the DO items behind a CONDITION_DELAY; :meth:`MissionRunner.end` finishes the run or, left
mid-leg, pauses it at the start of that leg. The guidance follows one segment at a time: the legs
up to the next waypoint with stops (or the last).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from autopilot.core.geometry.geo import Home
from autopilot.core.mission.items import HomeChange, Legs, Stop, carry_depths
from autopilot.core.mission.store import MissionState, MissionStore
from autopilot.core.vehicle.events import Event, Kind
from autopilot.core.vehicle.tick import ItemReached, TickInput, TickOutput
from autopilot.types import NavState


@dataclass
class Run:
    """The run in progress: its legs, the segment of them followed, the stops being kept."""

    legs: Legs
    seg_first: int = 0  # first and last leg (0-based) of the segment being followed
    seg_last: int = 0
    stops: list = field(default_factory=list)  # Stop records left to keep, the first being kept
    stop_end_s: float = math.inf
    stop_at: tuple[float, float] = (0.0, 0.0)
    speed: np.ndarray | None = None  # the legs' speeds, with the delayed changes that have fired
    timers: list = field(default_factory=list)  # (due s, Delayed) of DO items behind a CONDITION_DELAY
    depth: np.ndarray | None = None  # each waypoint's depth, a 0 altitude keeping the one before (NaN: none yet)


class MissionRunner:
    def __init__(self, missions: MissionStore, origin: Home, pilot, vehicle):
        self.missions = missions
        self.origin = origin  # the nav frame's origin
        self.pilot = pilot
        self.vehicle = vehicle  # for the state an event reports
        self.run: Run | None = None
        self.end_point: tuple[float, float] = (0.0, 0.0)  # the last waypoint of the run (m N, E)

    def start(self, inp: TickInput, out: TickOutput) -> bool:
        """Begin a run from the current item (or resume the paused leg); False: no waypoint to follow."""
        store = self.missions
        resume = store.resume_leg_start
        if store.state is MissionState.COMPLETE:
            store.set_current(0)  # a finished mission starts again (ArduPilot's start_or_resume)
        legs = store.start(self.origin)
        if len(legs) == 0:
            return False
        self.run = run = Run(
            legs,
            speed=np.array(legs.speed, float),
            depth=carry_depths(legs.depth) if len(legs.depth) == len(legs) else np.full(len(legs), math.nan),
        )
        self._schedule(-1, inp.now)
        self.end_point = (float(legs.north[-1]), float(legs.east[-1]))
        self._change_home(legs.first_homes, inp.nav, out)
        start = resume if resume is not None else (float(inp.nav.x_m), float(inp.nav.y_m))
        if legs.first_stops:
            run.seg_last = -1
            self._keep_stops(list(legs.first_stops), start, inp)
        else:
            self._start_segment(0, start, inp.nav)
        return True

    def depth_target(self) -> float | None:
        """The depth (m) of the waypoint flown to, or kept station at; None: no waypoint so far
        asked one (keep the depth where the run began)."""
        run = self.run
        if run is None or run.depth is None or len(run.depth) == 0:
            return None
        j = run.seg_last if run.stops else run.seg_first + max(int(self.pilot.guidance.k), 1) - 1
        if j < 0:
            return None
        d = float(run.depth[min(j, len(run.depth) - 1)])
        return d if math.isfinite(d) else None

    def end(self, complete: bool) -> None:
        """The run is over: ``complete`` (it reached its end), else left mid-run (paused, to
        resume its leg) or replaced."""
        store = self.missions
        if complete or not store.running:
            store.finish(complete)
        else:
            store.pause(self.pilot.guidance.leg_start())
        self.run = None

    def update(self, inp: TickInput, out: TickOutput, k_before: int, g) -> bool:
        """After the pilot's step (``k_before``: the guidance's leg before it, ``g`` its info):
        True when the run is complete."""
        run = self.run
        self._fire_timers(inp, out)
        if run.stops:
            if inp.now < run.stop_end_s:
                return False
            stop: Stop = run.stops[0]
            nxt = self._next_item()
            waypoint_item = run.legs.item_seq[run.seg_last] if run.seg_last >= 0 else None
            if stop.item != waypoint_item:  # a NAV_DELAY is passed when it ends (a waypoint when it is reached)
                out.events.append(ItemReached(stop.item, nxt))
            if nxt is not None:
                self.missions.hold_at(nxt)
            if len(run.stops) > 1:
                self._keep_stops(run.stops[1:], run.stop_at, inp)
                return False
            if run.seg_last + 1 < len(run.legs):
                self._start_segment(run.seg_last + 1, run.stop_at, inp.nav)
                return False
            return True
        last_leg = run.seg_last == len(run.legs) - 1 and not run.legs.stops[run.seg_last]
        if g.switched:
            item, nxt = self.missions.advance(run.seg_first + k_before)
            out.events.append(ItemReached(item, None if g.complete and last_leg else nxt))
            self._change_home(run.legs.homes[run.seg_first + k_before - 1], inp.nav, out)
            self._schedule(run.seg_first + k_before - 1, inp.now)
        if not g.complete:
            return False
        j = run.seg_last
        at = (float(run.legs.north[j]), float(run.legs.east[j]))
        if run.legs.stops[j]:
            self._keep_stops(list(run.legs.stops[j]), at, inp)
            return False
        return True

    def _start_segment(self, first: int, start: tuple[float, float], nav: NavState) -> None:
        """Follow legs ``first`` .. the next waypoint with stops (or the last), the first leg from ``start``."""
        run = self.run
        legs = run.legs
        last = next((j for j in range(first, len(legs)) if legs.stops[j]), len(legs) - 1)
        run.seg_first, run.seg_last, run.stops = first, last, []
        sl = slice(first, last + 1)
        self.pilot.start_legs(nav, start[0], start[1], legs.north[sl], legs.east[sl], legs.radius[sl], run.speed[sl])

    def _keep_stops(self, stops: list, at: tuple[float, float], inp: TickInput) -> None:
        run = self.run
        run.stops, run.stop_at = stops, at
        self.missions.hold_at(stops[0].item)
        run.stop_end_s = inp.now + stops[0].seconds
        self.pilot.start_loiter(inp.nav, *at)

    def _next_item(self) -> int | None:
        """The item after the stops being kept: the next stop's, or the next waypoint's."""
        run = self.run
        if len(run.stops) > 1:
            return run.stops[1].item
        nxt = run.seg_last + 1
        return run.legs.item_seq[nxt] if nxt < len(run.legs) else None

    def _change_home(self, changes: tuple[HomeChange, ...], nav: NavState, out: TickOutput) -> None:
        for c in changes:
            lat, lon = c.lat_lon if c.lat_lon is not None else self.origin.to_latlon(float(nav.x_m), float(nav.y_m))
            alt = self.missions.home.alt_m if self.missions.home is not None else 0.0
            self.missions.home = Home(lat, lon, alt)
            v = self.vehicle
            out.events.append(
                Event(Kind.HOME_SET, v.armed, v.mode, detail=f"{lat:.7f}, {lon:.7f} (mission item {c.item})")
            )

    def _schedule(self, after: int, now: float) -> None:
        """Waypoint ``after`` was reached (-1: the run began): start the delays of the DO items behind it."""
        run = self.run
        run.timers += [(now + d.delay_s, d) for d in run.legs.delayed if d.after == after]

    def _fire_timers(self, inp: TickInput, out: TickOutput) -> None:
        run = self.run
        due = [d for t, d in run.timers if t <= inp.now]
        if not due:
            return
        run.timers = [(t, d) for t, d in run.timers if t > inp.now]
        for d in due:
            if d.home is not None:
                self._change_home((d.home,), inp.nav, out)
            if d.speed_ms is not None:
                first = d.after + 1
                planned = run.legs.speed
                end = first
                while end < len(planned) and np.array_equal(planned[end], planned[first], equal_nan=True):
                    end += 1  # up to the next DO_CHANGE_SPEED that was not delayed
                run.speed[first:end] = d.speed_ms
                self.pilot.guidance.set_speeds(run.speed[run.seg_first : run.seg_last + 1])
