"""Mission items and their meaning for the pilot: validation, legs, the item behind each leg.

A :class:`Mission` is the list of MAVLink mission items as a GCS sent them (spec convention:
index 0 is the first item; the home position is kept apart). It is immutable: an accepted upload
replaces the whole mission at once. :func:`plan_legs` turns it into the waypoint arrays the
guidance follows, relative to home.

Depth, as ArduSub reads a mission: a place's altitude relative to home is minus its depth
(GLOBAL_RELATIVE_ALT, _INT: z = -2 is 2 m down; LOCAL_NED: z is down, the depth itself); 0 keeps
the depth the vehicle has when it gets there (every 2-D mission flies as before); an altitude
above home (z > 0; LOCAL_NED z < 0) is refused, as is a depth beyond DEPTH_MAX. An AMSL
altitude (GLOBAL, GLOBAL_INT) says nothing of depth here: its z must be 0 or it is refused
(:meth:`MissionItem.depth_m`).

Supported items:
- MAV_CMD_NAV_WAYPOINT (16): param2 = acceptance radius (m, 0: use WP_RADIUS); param1 = hold
  time (s): keep station there (core.guidance.station_keeping) that long before going on;
- MAV_CMD_NAV_LOITER_UNLIM (17): go there and keep station until the GCS says otherwise;
- MAV_CMD_NAV_LOITER_TIME (19): go there and keep station param1 s;
- MAV_CMD_NAV_DELAY (93): keep station where the vehicle is (the waypoint before) param1 s;
  the time-of-day form (param1 = -1) is refused;
- MAV_CMD_NAV_RETURN_TO_LAUNCH (20): a last leg to home; items after it are never reached;
- MAV_CMD_DO_CHANGE_SPEED (178): param2 = speed (m/s, -1: no change) for the legs after it; a
  speed above SPEED_MAX_MS is accepted and clamped (``clamped_speed``), as ArduPilot does;
- MAV_CMD_DO_SET_HOME (179): param1 = 1 the position where the run passes it, else x, y; takes
  effect when the vehicle reaches the waypoint before it (as DO_CHANGE_SPEED does);
- MAV_CMD_CONDITION_DELAY (112): the DO items after it (up to the next place to go) take effect
  param1 s later than they would (ArduPilot's condition commands gate the DO commands after them);
- MAV_CMD_DO_JUMP (177): param1 = item index to jump to, param2 = repeat count (unrolled, at
  most MAX_LEGS legs in all).
Anything else is refused with the item's index and command named. Each command's check and its
part in the legs live together in :data:`COMMANDS` (one :class:`CommandSpec` a command).
Frames: GLOBAL (0), GLOBAL_INT (5), GLOBAL_RELATIVE_ALT (3), GLOBAL_RELATIVE_ALT_INT (6)
(x, y = latitude, longitude in degrees), LOCAL_NED (1) (x, y = north, east in m from home);
MISSION (2) and any of those for DO_ items.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from autopilot.core.geometry.geo import Home

MAX_ITEMS = 500
MAX_LEGS = 2000
SPEED_MAX_MS = 3.0  # the cruise speed's range (WP_SPEED); DO_CHANGE_SPEED above it is clamped
HOLD_MAX_S = 86400.0


class Cmd(IntEnum):
    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_DELAY = 93
    CONDITION_DELAY = 112
    DO_JUMP = 177
    DO_CHANGE_SPEED = 178
    DO_SET_HOME = 179


POSITION_CMDS = frozenset({Cmd.NAV_WAYPOINT, Cmd.NAV_LOITER_UNLIM, Cmd.NAV_LOITER_TIME})


class Frame(IntEnum):
    GLOBAL = 0
    LOCAL_NED = 1
    MISSION = 2
    GLOBAL_RELATIVE_ALT = 3
    GLOBAL_INT = 5
    GLOBAL_RELATIVE_ALT_INT = 6


GLOBAL_FRAMES = frozenset({Frame.GLOBAL, Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_INT, Frame.GLOBAL_RELATIVE_ALT_INT})
NAV_FRAMES = GLOBAL_FRAMES | {Frame.LOCAL_NED}


class Result(IntEnum):
    """MAV_MISSION_RESULT values."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM1 = 6
    INVALID_PARAM2 = 7
    INVALID_PARAM3 = 8
    INVALID_PARAM4 = 9
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_PARAM7 = 12
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


@dataclass(frozen=True)
class MissionItem:
    command: int
    frame: int
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float = 0.0  # latitude (deg) in global frames, north (m) in LOCAL_NED
    y: float = 0.0  # longitude (deg) / east (m)
    z: float = 0.0  # altitude (m): relative to home, minus the depth (module docstring)
    autocontinue: int = 1

    @property
    def depth_m(self) -> float | None:
        """The depth (m, down) this place asks; None: keep the depth (z = 0, or no place)."""
        if self.z == 0.0 or self.command not in POSITION_CMDS:
            return None
        return self.z if self.frame == Frame.LOCAL_NED else -self.z

    @property
    def is_nav(self) -> bool:
        """A place to go (a DELAY is a stop, not a place)."""
        return self.command in POSITION_CMDS or self.command == Cmd.NAV_RETURN_TO_LAUNCH


@dataclass(frozen=True)
class ItemError:
    result: Result
    text: str


def check_item(item: MissionItem, index: int, count: int, max_depth_m: float = math.inf) -> ItemError | None:
    """Why ``item`` (at ``index`` of ``count``) can't be accepted, or None. ``max_depth_m``: the
    deepest a place may ask (DEPTH_MAX)."""
    spec = COMMANDS.get(item.command)
    if spec is None:
        return ItemError(Result.UNSUPPORTED, f"item {index}: command {item.command} not supported")
    return spec.check(item, index, count, f"item {index}") or _check_depth(item, f"item {index}", max_depth_m)


def _check_depth(item: MissionItem, name: str, max_depth_m: float) -> ItemError | None:
    if item.command not in POSITION_CMDS or item.z == 0.0:
        return None
    if not math.isfinite(item.z):
        return ItemError(Result.INVALID_PARAM7, f"{name}: altitude {item.z:g} m is not a number")
    if item.frame in (Frame.GLOBAL, Frame.GLOBAL_INT):
        return ItemError(
            Result.INVALID_PARAM7,
            f"{name}: an AMSL altitude ({item.z:g} m) gives no depth: use a relative-altitude frame (negative: depth)",
        )
    depth = item.depth_m
    if depth < 0.0:
        return ItemError(Result.INVALID_PARAM7, f"{name}: altitude above home must be negative, got {-depth:g} m")
    if depth > max_depth_m:
        return ItemError(Result.INVALID_PARAM7, f"{name}: depth {depth:g} m is beyond DEPTH_MAX ({max_depth_m:g} m)")
    return None


def _check_seconds(
    value: float, name: str, what: str, param: Result = Result.INVALID_PARAM1, extra: str = ""
) -> ItemError | None:
    if math.isfinite(value) and 0.0 <= value <= HOLD_MAX_S:
        return None
    return ItemError(param, f"{name}: {what} {value:g} s outside 0-{HOLD_MAX_S:g}{extra}")


def _check_place(item: MissionItem, index: int, count: int, name: str) -> ItemError | None:
    """A place to go: WAYPOINT (param2 acceptance radius), LOITER_TIME, LOITER_UNLIM; param1 a hold time."""
    cmd = Cmd(item.command)
    what = cmd.name.lower().replace("nav_", "").replace("_", " ")
    if item.frame not in NAV_FRAMES:
        return ItemError(Result.UNSUPPORTED_FRAME, f"{name}: frame {item.frame} not supported for a {what}")
    if cmd is not Cmd.NAV_LOITER_UNLIM and (err := _check_seconds(item.param1, name, "hold time")):
        return err
    if cmd is Cmd.NAV_WAYPOINT and not (math.isfinite(item.param2) and 0.0 <= item.param2 <= 100.0):
        return ItemError(Result.INVALID_PARAM2, f"{name}: acceptance radius {item.param2:g} m outside 0-100")
    return _check_position(item, name)


def _check_delay(item: MissionItem, index: int, count: int, name: str) -> ItemError | None:
    return _check_seconds(item.param1, name, "delay", extra=" (the time-of-day form is not supported)")


def _check_condition_delay(item: MissionItem, index: int, count: int, name: str) -> ItemError | None:
    return _check_seconds(item.param1, name, "condition delay")


def _check_nothing(item: MissionItem, index: int, count: int, name: str) -> ItemError | None:
    return None


def _check_change_speed(item: MissionItem, index: int, count: int, name: str) -> ItemError | None:
    if not math.isfinite(item.param2) or not (item.param2 == -1.0 or item.param2 > 0.0):
        return ItemError(Result.INVALID_PARAM2, f"{name}: speed {item.param2:g} m/s must be > 0 (or -1)")
    return None


def _check_set_home(item: MissionItem, index: int, count: int, name: str) -> ItemError | None:
    if item.param1 == 1.0:
        return None
    if item.frame not in GLOBAL_FRAMES:
        return ItemError(Result.UNSUPPORTED_FRAME, f"{name}: set home needs a global frame, not {item.frame}")
    return _check_position(item, name)


def _check_jump(item: MissionItem, index: int, count: int, name: str) -> ItemError | None:
    target, repeat = item.param1, item.param2
    if not math.isfinite(target) or target != int(target) or not 0 <= target < count or target == index:
        return ItemError(Result.INVALID_PARAM1, f"{name}: jump target {target:g} is not another item of 0-{count - 1}")
    if not math.isfinite(repeat) or repeat != int(repeat) or not 0 <= repeat <= 100:
        return ItemError(Result.INVALID_PARAM2, f"{name}: repeat count {repeat:g} outside 0-100")
    return None


def clamped_speed(speed: float) -> float:
    """A DO_CHANGE_SPEED's speed within the cruise speed's range (m/s)."""
    return min(speed, SPEED_MAX_MS)


def _check_position(item: MissionItem, name: str) -> ItemError | None:
    if item.frame in GLOBAL_FRAMES:
        if not (math.isfinite(item.x) and -90.0 <= item.x <= 90.0) or (item.x == 0.0 and item.y == 0.0):
            return ItemError(Result.INVALID_PARAM5_X, f"{name}: latitude {item.x:g} is not a position")
        if not (math.isfinite(item.y) and -180.0 <= item.y <= 180.0):
            return ItemError(Result.INVALID_PARAM6_Y, f"{name}: longitude {item.y:g} is not a position")
    else:
        if not (math.isfinite(item.x) and abs(item.x) <= 1e5):
            return ItemError(Result.INVALID_PARAM5_X, f"{name}: north {item.x:g} m is not a position within 100 km")
        if not (math.isfinite(item.y) and abs(item.y) <= 1e5):
            return ItemError(Result.INVALID_PARAM6_Y, f"{name}: east {item.y:g} m is not a position within 100 km")
    return None


@dataclass(frozen=True)
class Mission:
    items: tuple[MissionItem, ...] = ()
    # the uploader sent the home as item 0 (ArduPilot's convention): downloads give it back there;
    # False: it did not (a spec-convention upload, or a clear without a home item: an empty
    # mission downloads as count 0); None: not known (ArduPilot's when empty)
    home_item0: bool | None = None

    def __len__(self) -> int:
        return len(self.items)

    def errors(self) -> list[ItemError]:
        n = len(self.items)
        return [e for i, it in enumerate(self.items) if (e := check_item(it, i, n)) is not None]

    @property
    def has_waypoints(self) -> bool:
        return any(it.is_nav for it in self.items)

    @property
    def asks_depth(self) -> bool:
        """Some place of it is below the surface (its altitude not 0)."""
        return any(it.depth_m is not None for it in self.items)


@dataclass(frozen=True)
class Stop:
    """Keep station for ``seconds`` (inf: until told otherwise) on behalf of mission item ``item``."""

    item: int
    seconds: float


@dataclass(frozen=True)
class HomeChange:
    """DO_SET_HOME item ``item``: home to (lat, lon), or None: where the vehicle is."""

    item: int
    lat_lon: tuple[float, float] | None


@dataclass(frozen=True)
class Delayed:
    """A DO item behind a CONDITION_DELAY: it takes effect ``delay_s`` after the vehicle reaches
    waypoint ``after`` (-1: after the run starts). ``speed_ms`` for a DO_CHANGE_SPEED (to the legs
    after that waypoint), ``home`` for a DO_SET_HOME."""

    item: int
    after: int
    delay_s: float
    speed_ms: float | None = None
    home: HomeChange | None = None


@dataclass(frozen=True)
class Legs:
    """What the guidance follows: waypoint i at (north[i], east[i]) m from home.

    ``stops[i]`` are kept in order on reaching waypoint i (its own hold time, a LOITER_TIME, the
    NAV_DELAYs after it), ``homes[i]`` the DO_SET_HOMEs that take effect there; index -1 of
    ``first_stops``/``first_homes``: before the first waypoint, where the run begins."""

    north: np.ndarray
    east: np.ndarray
    radius: np.ndarray  # m, NaN: WP_RADIUS
    speed: np.ndarray  # m/s, NaN: WP_SPEED
    depth: np.ndarray = field(default_factory=lambda: np.zeros(0))  # m down, NaN: keep the depth
    item_seq: tuple[int, ...] = field(default=())  # mission item behind each waypoint
    stops: tuple[tuple[Stop, ...], ...] = field(default=())
    homes: tuple[tuple[HomeChange, ...], ...] = field(default=())
    first_stops: tuple[Stop, ...] = ()
    first_homes: tuple[HomeChange, ...] = ()
    speed_clamped: tuple[int, ...] = ()  # DO_CHANGE_SPEED items whose speed was above SPEED_MAX_MS
    delayed: tuple[Delayed, ...] = ()  # DO items behind a CONDITION_DELAY, in mission order

    def __len__(self) -> int:
        return len(self.north)


class _Planner:
    """plan_legs' state while it walks the items: the legs so far and what applies to the next."""

    END = -1  # a command's plan() returns this to end the walk (a return to launch)

    def __init__(self, home: Home):
        self.home = home
        self.north: list[float] = []
        self.east: list[float] = []
        self.radius: list[float] = []
        self.speed: list[float] = []
        self.depth: list[float] = []
        self.seqs: list[int] = []
        self.stops: list[list[Stop]] = []
        self.homes: list[list[HomeChange]] = []
        self.first_stops: list[Stop] = []
        self.first_homes: list[HomeChange] = []
        self.clamped: list[int] = []
        self.delayed: list[Delayed] = []
        self.gate: float | None = None  # a CONDITION_DELAY's seconds, for the DO items after it
        self.jumps_left: dict[int, int] = {}
        self.current_speed = math.nan

    @property
    def here_stops(self) -> list[Stop]:
        """The stops kept at the waypoint reached last (before the first: where the run begins)."""
        return self.stops[-1] if self.stops else self.first_stops

    @property
    def here_homes(self) -> list[HomeChange]:
        return self.homes[-1] if self.homes else self.first_homes

    def add_leg(self, i: int, n: float, e: float, radius: float, stops: list[Stop], depth: float | None = None) -> None:
        self.depth.append(math.nan if depth is None else depth)
        self.north.append(n)
        self.east.append(e)
        self.radius.append(radius)
        self.speed.append(self.current_speed)
        self.seqs.append(i)
        self.stops.append(stops)
        self.homes.append([])

    def legs(self) -> Legs:
        return Legs(
            np.array(self.north),
            np.array(self.east),
            np.array(self.radius),
            np.array(self.speed),
            np.array(self.depth),
            tuple(self.seqs),
            tuple(tuple(x) for x in self.stops),
            tuple(tuple(x) for x in self.homes),
            tuple(self.first_stops),
            tuple(self.first_homes),
            tuple(dict.fromkeys(self.clamped)),
            tuple(self.delayed),
        )


def _plan_place(pl: _Planner, it: MissionItem, i: int) -> int | None:
    n, e = pl.home.to_ne(it.x, it.y) if it.frame in GLOBAL_FRAMES else (it.x, it.y)
    hold = math.inf if it.command == Cmd.NAV_LOITER_UNLIM else it.param1
    pl.add_leg(
        i,
        n,
        e,
        it.param2 if it.command == Cmd.NAV_WAYPOINT and it.param2 > 0.0 else math.nan,
        [Stop(i, hold)] if hold > 0.0 else [],
        it.depth_m,
    )
    return None


def _plan_delay(pl: _Planner, it: MissionItem, i: int) -> int | None:
    pl.here_stops.append(Stop(i, it.param1))
    return None


def _plan_rtl(pl: _Planner, it: MissionItem, i: int) -> int | None:
    pl.add_leg(i, 0.0, 0.0, math.nan, [])
    return _Planner.END


def _plan_condition_delay(pl: _Planner, it: MissionItem, i: int) -> int | None:
    pl.gate = it.param1
    return None


def _plan_change_speed(pl: _Planner, it: MissionItem, i: int) -> int | None:
    if it.param2 > 0.0:
        speed = clamped_speed(it.param2)
        if speed < it.param2:
            pl.clamped.append(i)
        if pl.gate is None:
            pl.current_speed = speed
        else:
            pl.delayed.append(Delayed(i, len(pl.north) - 1, pl.gate, speed_ms=speed))
    return None


def _plan_set_home(pl: _Planner, it: MissionItem, i: int) -> int | None:
    change = HomeChange(i, None if it.param1 == 1.0 else (it.x, it.y))
    if pl.gate is None:
        pl.here_homes.append(change)
    else:
        pl.delayed.append(Delayed(i, len(pl.north) - 1, pl.gate, home=change))
    return None


def _plan_jump(pl: _Planner, it: MissionItem, i: int) -> int | None:
    left = pl.jumps_left.setdefault(i, int(it.param2))
    if left > 0:
        pl.jumps_left[i] = left - 1
        return int(it.param1)
    return None


@dataclass(frozen=True)
class CommandSpec:
    """One mission command: whether an item of it can be accepted, and what it adds to the legs
    (``plan`` returns the next item to walk to, None for the one after, or _Planner.END)."""

    check: Callable[[MissionItem, int, int, str], ItemError | None]
    plan: Callable[[_Planner, MissionItem, int], int | None]


COMMANDS: dict[int, CommandSpec] = {
    Cmd.NAV_WAYPOINT: CommandSpec(_check_place, _plan_place),
    Cmd.NAV_LOITER_UNLIM: CommandSpec(_check_place, _plan_place),
    Cmd.NAV_LOITER_TIME: CommandSpec(_check_place, _plan_place),
    Cmd.NAV_RETURN_TO_LAUNCH: CommandSpec(_check_nothing, _plan_rtl),
    Cmd.NAV_DELAY: CommandSpec(_check_delay, _plan_delay),
    Cmd.CONDITION_DELAY: CommandSpec(_check_condition_delay, _plan_condition_delay),
    Cmd.DO_JUMP: CommandSpec(_check_jump, _plan_jump),
    Cmd.DO_CHANGE_SPEED: CommandSpec(_check_change_speed, _plan_change_speed),
    Cmd.DO_SET_HOME: CommandSpec(_check_set_home, _plan_set_home),
}


def carry_depths(depth: np.ndarray) -> np.ndarray:
    """Each waypoint's depth (m) with a NaN (altitude 0: keep the depth) carried from the one before;
    NaN until one asks a depth."""
    out = np.array(depth, float)
    for j in range(1, len(out)):
        if not math.isfinite(out[j]):
            out[j] = out[j - 1]
    return out


def plan_legs(mission: Mission, home: Home, first_item: int = 0) -> Legs:
    """Waypoints from ``first_item`` on, with DO_JUMPs unrolled, DO_CHANGE_SPEED applied and the
    stops and home changes attached to the waypoint they follow."""
    items = mission.items
    pl = _Planner(home)
    i = first_item
    while 0 <= i < len(items) and len(pl.north) < MAX_LEGS:
        it = items[i]
        if it.is_nav or it.command == Cmd.NAV_DELAY:
            pl.gate = None  # a condition gates only the DO items up to the next NAV item
        spec = COMMANDS.get(it.command)
        nxt = spec.plan(pl, it, i) if spec is not None else None
        if nxt == _Planner.END:
            break
        i = i + 1 if nxt is None else nxt
    return pl.legs()
