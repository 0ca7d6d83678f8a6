"""The operating area: inclusion / exclusion polygons and circles, as GCSs upload them. Pure.

A fence is a list of MAVLink fence items (MISSION_TYPE_FENCE, https://mavlink.io/en/services/geofence.html):
- MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION (5001) / _EXCLUSION (5002): one item per vertex,
  param1 = the polygon's vertex count (>= 3), consecutive items of one polygon;
- MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION (5003) / _EXCLUSION (5004): param1 = radius (m);
- MAV_CMD_NAV_FENCE_RETURN_POINT (5000): accepted and kept (RTL goes home, not there).
x, y = latitude, longitude in a global frame. As ArduPilot's polyfence does, the vehicle is
inside the fence when it is inside every inclusion zone and outside every exclusion zone.
Geometry in the horizontal plane, north/east metres from a reference (core.geometry.geo.Home); a
polygon edge is a straight line there (fine over the few km a fence spans).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Protocol

from autopilot.core.geometry.geo import Home
from autopilot.core.mission.items import GLOBAL_FRAMES, ItemError, Mission, MissionItem, Result
from autopilot.core.mission.store import StoreError

MAX_FENCE_ITEMS = 200


class FenceCmd(IntEnum):
    RETURN_POINT = 5000
    POLYGON_INCLUSION = 5001
    POLYGON_EXCLUSION = 5002
    CIRCLE_INCLUSION = 5003
    CIRCLE_EXCLUSION = 5004


@dataclass(frozen=True)
class Zone:
    inclusion: bool
    vertices: tuple[tuple[float, float], ...] = ()  # polygon: (lat, lon) in order
    centre: tuple[float, float] | None = None  # circle
    radius_m: float = 0.0

    def in_frame(self, ref: Home) -> _ZoneNE:
        """This zone in north/east metres from ``ref``."""
        if self.centre is not None:
            return _ZoneNE(self.inclusion, (), ref.to_ne(*self.centre), self.radius_m)
        return _ZoneNE(self.inclusion, tuple(ref.to_ne(la, lo) for la, lo in self.vertices))


@dataclass(frozen=True)
class _ZoneNE:
    inclusion: bool
    vertices: tuple[tuple[float, float], ...]
    centre: tuple[float, float] | None = None
    radius_m: float = 0.0

    def contains(self, n: float, e: float) -> bool:
        if self.centre is not None:
            return math.hypot(n - self.centre[0], e - self.centre[1]) <= self.radius_m
        pts = self.vertices
        inside = False
        j = len(pts) - 1
        for i in range(len(pts)):  # even-odd ray casting towards +east
            (ni, ei), (nj, ej) = pts[i], pts[j]
            if (ni > n) != (nj > n) and e < (ej - ei) * (n - ni) / (nj - ni) + ei:
                inside = not inside
            j = i
        return inside


@dataclass(frozen=True)
class FenceNE:
    """A fence in the north/east metres of one frame (the nav origin): what the control tick
    checks, the lat/lon conversions done once."""

    zones: tuple[_ZoneNE, ...] = ()

    def contains(self, n: float, e: float) -> bool:
        """Inside every inclusion zone and outside every exclusion zone (True with no zones)."""
        return all(z.contains(n, e) == z.inclusion for z in self.zones)


@dataclass(frozen=True)
class Fence:
    zones: tuple[Zone, ...] = ()

    @property
    def empty(self) -> bool:
        return not self.zones

    def in_frame(self, ref: Home) -> FenceNE:
        return FenceNE(tuple(z.in_frame(ref) for z in self.zones))

    def contains(self, lat: float, lon: float) -> bool:
        """Inside every inclusion zone and outside every exclusion zone (True with no zones)."""
        return self.in_frame(Home(lat, lon)).contains(0.0, 0.0)


def fence_error(items: tuple[MissionItem, ...]) -> ItemError | None:
    """Why these fence items are not a fence, or None."""
    if len(items) > MAX_FENCE_ITEMS:
        return ItemError(Result.NO_SPACE, f"fence of {len(items)} items: at most {MAX_FENCE_ITEMS}")
    i = 0
    while i < len(items):
        it, name = items[i], f"fence item {i}"
        try:
            cmd = FenceCmd(it.command)
        except ValueError:
            return ItemError(Result.UNSUPPORTED, f"{name}: command {it.command} is not a fence item")
        if it.frame not in GLOBAL_FRAMES:
            return ItemError(Result.UNSUPPORTED_FRAME, f"{name}: frame {it.frame} is not global")
        if not (math.isfinite(it.x) and -90.0 <= it.x <= 90.0 and math.isfinite(it.y) and -180.0 <= it.y <= 180.0) or (
            it.x == 0.0 and it.y == 0.0
        ):
            return ItemError(Result.INVALID_PARAM5_X, f"{name}: {it.x:g}, {it.y:g} is not a position")
        if cmd in (FenceCmd.CIRCLE_INCLUSION, FenceCmd.CIRCLE_EXCLUSION):
            if not (math.isfinite(it.param1) and it.param1 > 0.0):
                return ItemError(Result.INVALID_PARAM1, f"{name}: circle radius {it.param1:g} m must be > 0")
        elif cmd in (FenceCmd.POLYGON_INCLUSION, FenceCmd.POLYGON_EXCLUSION):
            n = it.param1
            if not (math.isfinite(n) and n == int(n) and n >= 3):
                return ItemError(Result.INVALID_PARAM1, f"{name}: polygon vertex count {n:g} must be an integer >= 3")
            group = items[i : i + int(n)]
            if len(group) < n or any(g.command != it.command or g.param1 != n for g in group):
                return ItemError(
                    Result.INVALID_PARAM1,
                    f"{name}: polygon of {int(n)} vertices is not {int(n)} consecutive items of one kind",
                )
            for k, g in enumerate(group[1:], 1):
                if g.frame not in GLOBAL_FRAMES or not (math.isfinite(g.x) and math.isfinite(g.y)):
                    return ItemError(Result.INVALID_PARAM5_X, f"fence item {i + k}: not a global position")
            i += int(n)
            continue
        i += 1
    return None


def fence_from_items(items: tuple[MissionItem, ...]) -> Fence:
    """The fence of items that passed :func:`fence_error`."""
    zones = []
    i = 0
    while i < len(items):
        it = items[i]
        if it.command in (FenceCmd.CIRCLE_INCLUSION, FenceCmd.CIRCLE_EXCLUSION):
            zones.append(Zone(it.command == FenceCmd.CIRCLE_INCLUSION, centre=(it.x, it.y), radius_m=it.param1))
        elif it.command in (FenceCmd.POLYGON_INCLUSION, FenceCmd.POLYGON_EXCLUSION):
            n = int(it.param1)
            zones.append(Zone(it.command == FenceCmd.POLYGON_INCLUSION, tuple((g.x, g.y) for g in items[i : i + n])))
            i += n
            continue
        i += 1
    return Fence(tuple(zones))


class FencePersistence(Protocol):
    def write(self, items: Mission) -> None:
        """Keep the fence items; StoreError when it cannot."""


class FenceStore:
    """The accepted fence, as the mission protocol's store for MISSION_TYPE_FENCE: the items as
    uploaded (a Mission record holds them) and the fence they make."""

    deferred = False  # a fence is a few hundred bytes: written on the loop
    home = None
    current = -1  # no fence item is ever "current"

    def __init__(self, items: Mission | None = None, persistence: FencePersistence | None = None):
        self.persistence = persistence
        self._items = items or Mission()
        self.fence = fence_from_items(self._items.items)

    @property
    def mission(self) -> Mission:
        return self._items

    def check(self, item: MissionItem, index: int, count: int) -> ItemError | None:
        """An item on its own (the polygon groups are checked when the upload is complete)."""
        return (
            fence_error((item,))
            if item.command not in (FenceCmd.POLYGON_INCLUSION, FenceCmd.POLYGON_EXCLUSION)
            else None
        )

    def replace(self, items: Mission) -> None:
        err = fence_error(items.items)
        if err is not None:
            raise StoreError(err.text)
        if self.persistence is not None:
            self.persistence.write(items)
        self._items = items
        self.fence = fence_from_items(items.items)

    commit = replace
