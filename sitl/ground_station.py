"""``uuv-sitl --auto``: a small GCS (pymavlink) that arms the vehicle, starts its mission and
follows it: leg k of n, cross-track error (computed here from GLOBAL_POSITION_INT against the
mission's path, not taken from the vehicle), distance to go. Blocking; run it in a thread.
"""

from __future__ import annotations

import math
import os
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from autopilot.config import Params
from autopilot.core.geometry.geo import Home
from autopilot.core.guidance.path import corners_for, path_error
from autopilot.core.mission.items import Mission, plan_legs
from autopilot.core.vehicle.modes import Mode
from sitl.sim.metrics import second_halves

os.environ.setdefault("MAVLINK20", "1")
AUTO_MODE = int(Mode.AUTO)  # ArduPilot Rover's number


@dataclass
class RunSummary:
    mission_complete: bool = False
    items_reached: int = 0
    xtrack_rms_m: float = math.nan
    xtrack_max_m: float = math.nan
    duration_sim_s: float = 0.0
    wall_s: float = 0.0
    reason: str = ""
    samples: int = 0
    xtrack_ss_m: float = math.nan  # RMS over the second half of every leg after the first
    true_xtrack_rms_m: float = math.nan  # the same figures for the true position (when SITL's truth is given)
    true_xtrack_ss_m: float = math.nan
    depth_rms_m: float = math.nan  # NAV_CONTROLLER_OUTPUT's alt_error (depth less its reference) in AUTO
    depth_max_m: float = math.nan  # the deepest GLOBAL_POSITION_INT said
    statustexts: list = field(default_factory=list)

    def as_dict(self) -> dict:
        def r(v):
            if isinstance(v, float):
                return round(v, 4) if math.isfinite(v) else None
            return v

        return {
            k: r(getattr(self, k))
            for k in (
                "mission_complete",
                "items_reached",
                "xtrack_rms_m",
                "xtrack_max_m",
                "xtrack_ss_m",
                "true_xtrack_rms_m",
                "true_xtrack_ss_m",
                "depth_rms_m",
                "depth_max_m",
                "duration_sim_s",
                "wall_s",
                "reason",
            )
        }


def steady_rms(values, legs, straight=None) -> float:
    """RMS of ``values`` over the second half of every leg after the first (``legs``: the leg of
    each sample) on its straight line (``straight``: per sample), as sitl.sim.metrics measures the
    steady state."""
    v, k = np.asarray(values, float), np.asarray(legs)
    sel = second_halves(k, np.unique(k[k > 0]), None if straight is None else np.asarray(straight, bool))
    return float(np.sqrt(np.mean(v[sel] ** 2))) if sel.any() else math.nan


PATH_PARAMS = ("WP_FILLET", "WP_RADIUS", "WP_SPEED", "ATC_STR_RAT_MAX", "WP_PIVOT_ANGLE")


def _fetch_params(conn, names, timeout_s: float = 3.0) -> Params:
    """The vehicle's values of ``names`` (PARAM_REQUEST_READ; one not answered keeps our default)."""
    values = {}
    for name in names:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and name not in values:
            conn.mav.param_request_read_send(1, 1, name.encode(), -1)
            msg = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
            if msg is not None:
                got = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode()
                values[got.rstrip("\x00")] = msg.param_value
    return Params().replace(**{k: v for k, v in values.items() if k in names})


class PlannedPath:
    """The path the vehicle means to fly (core.guidance.path: its legs and their corner arcs, from its own
    parameters), to measure a reported position against what its guidance follows."""

    def __init__(self, legs, start: np.ndarray, params: Params):
        self.px = np.concatenate(([start[0]], legs.north))
        self.py = np.concatenate(([start[1]], legs.east))
        rad = np.concatenate(([np.nan], legs.radius))
        spd = np.concatenate(([np.nan], legs.speed))
        stops = np.array([False] + [bool(s) for s in legs.stops] if legs.stops else [False] * len(self.px))
        self.corners = corners_for(self.px, self.py, rad, spd, params, stops)

    def cross_track(self, k: int, p: np.ndarray) -> float:
        """Signed distance (m, > 0 to starboard) of p from the path on leg k (0: the first)."""
        return self.error(k, p)[0]

    def error(self, k: int, p: np.ndarray) -> tuple[float, bool]:
        """(the cross-track error of p on leg k, whether p is on a corner's arc)."""
        eps, arc = path_error(self.px, self.py, self.corners, [k + 1], [p[0]], [p[1]])
        return float(eps[0]), bool(arc[0])


MISSION_STATE_COMPLETE = 5  # MAVLink MISSION_STATE
CONNECT_TIMEOUT_S = 120.0  # for the autopilot to listen, then for its heartbeat, then to arm (wall s each)
CONNECT_RETRY_S = 0.25  # between tries to open the link to an autopilot that is still starting (wall s)
RECONNECT_TRIES = 3  # pymavlink's tries to reopen a TCP link that was lost
SILENT_S = 10.0  # an autopilot that sends nothing for this long has gone (wall s; a busy machine stalls seconds)
LEFT_AUTO_WAIT_S = 2.0  # after the vehicle leaves AUTO, how long to wait for its MISSION_CURRENT (wall s)


def unhealthy(sys_status) -> str:
    """The sensors SYS_STATUS reports present and enabled but not healthy, by MAV_SYS_STATUS_SENSOR name."""
    from pymavlink import mavutil

    bad = sys_status.onboard_control_sensors_present & sys_status.onboard_control_sensors_enabled
    bad &= ~sys_status.onboard_control_sensors_health
    names = mavutil.mavlink.enums["MAV_SYS_STATUS_SENSOR"]
    return ", ".join(names[b].name.replace("MAV_SYS_STATUS_", "") for b in sorted(names) if b & bad and b in names)


def _why(health: str, texts: list) -> str:
    return (f" (unhealthy: {health})" if health else "") + (f"; last message: {texts[-1]}" if texts else "")


def gcs_link(
    url: str,
    key: bytes | None = None,
    timeout_s: float = CONNECT_TIMEOUT_S,
    stop: threading.Event | None = None,
    alive=None,
):
    """A GCS's link to the autopilot (system 254, signing with ``key`` when given), opened as a
    ground station opens one to a vehicle that is still starting: tried again every
    CONNECT_RETRY_S until ``timeout_s``, ``stop`` or ``alive()`` turning False ends the wait,
    each with an OSError that says which."""
    from pymavlink import mavutil

    end = time.monotonic() + timeout_s
    while True:
        try:
            conn = mavutil.mavlink_connection(
                url, source_system=254, source_component=190, dialect="common", autoreconnect=True, retries=0
            )  # one try each: the wait is ours
            break
        except OSError as exc:
            if stop is not None and stop.is_set():
                raise OSError("interrupted") from None
            if alive is not None and not alive():
                raise OSError(f"the autopilot exited before it accepted a link on {url}") from None
            if time.monotonic() >= end:
                raise OSError(
                    f"nothing accepted a link on {url} in {timeout_s:g} s "
                    f"({exc.strerror or exc}): is the autopilot running?"
                ) from None
            time.sleep(CONNECT_RETRY_S)
    conn.retries = RECONNECT_TRIES  # once up, a lost link is tried again as pymavlink does
    if key is not None:
        conn.setup_signing(key, sign_outgoing=True)
    return conn


@contextmanager
def _session(url: str, key: bytes | None, stop: threading.Event, out, connect_timeout_s: float, alive=None):
    """One run's link to the autopilot, or None with ``out.reason`` saying why there is none (it
    never listened, or exited first); an OSError in the run (the link lost, pymavlink's reconnect
    refused) ends it with that as ``out.reason``; ``out.wall_s`` is set and the link closed
    however the run ends."""
    wall0 = time.monotonic()
    try:
        conn = gcs_link(url, key, connect_timeout_s, stop, alive)
    except OSError as exc:
        conn = None
        out.reason = "interrupted" if stop.is_set() else str(exc)
    try:
        yield conn
    except OSError as exc:
        out.reason = "interrupted" if stop.is_set() else f"link to the autopilot lost ({exc.strerror or exc})"
    finally:
        out.wall_s = time.monotonic() - wall0
        try:
            if conn is not None:
                conn.close()
        except (AttributeError, OSError):  # pymavlink's tcp link after a failed reconnect has no socket
            pass


class _Stream:
    """The autopilot's (system 1's) messages, a GCS heartbeat sent at least every 0.5 s between
    them; the iteration ends when ``stop`` is set or the autopilot is silent for SILENT_S, ``ended``
    saying which ("" while it runs, or when the caller broke off)."""

    def __init__(self, conn, stop: threading.Event):
        self.conn, self.stop, self.ended = conn, stop, ""

    def __iter__(self):
        from pymavlink import mavutil

        m = mavutil.mavlink
        last_hb = 0.0
        silent_since = time.monotonic()
        while True:
            now = time.monotonic()
            if self.stop.is_set():
                self.ended = "interrupted"
                return
            if now - last_hb > 0.5:
                self.conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                last_hb = now
            msg = self.conn.recv_match(blocking=True, timeout=0.5)
            if msg is None:
                if time.monotonic() - silent_since > SILENT_S:
                    self.ended = "autopilot silent"
                    return
                continue
            silent_since = time.monotonic()
            if msg.get_srcSystem() == 1:
                yield msg


def connect_and_arm(conn, timeout_s: float, stop: threading.Event, before_arming=lambda: None):
    """Wait for the autopilot's heartbeat, run ``before_arming()``, then arm (the pre-arm checks
    pass once nav and ESC status flow); its result, or why not (a str)."""
    from pymavlink import mavutil

    m = mavutil.mavlink
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not stop.is_set():
        conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if hb is not None and hb.get_srcSystem() == 1:
            break
    else:
        return "interrupted" if stop.is_set() else "no heartbeat from the autopilot"
    got = before_arming()
    armed = False
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not armed and not stop.is_set():
        conn.mav.command_long_send(1, 1, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        armed = ack is not None and ack.command == 400 and ack.result == m.MAV_RESULT_ACCEPTED
        conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    if not armed:
        return "interrupted" if stop.is_set() else "arming refused"
    return got


@dataclass
class SysidSummary:
    complete: bool = False
    reason: str = ""
    duration_sim_s: float = 0.0  # in SYSID mode, on the vehicle's clock
    wall_s: float = 0.0
    statustexts: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {
            "sysid_complete": self.complete,
            "reason": self.reason,
            "duration_sim_s": round(self.duration_sim_s, 2),
            "wall_s": round(self.wall_s, 2),
        }


def run_sysid(
    url: str,
    connect_timeout_s: float = CONNECT_TIMEOUT_S,
    key: bytes | None = None,
    stop: threading.Event | None = None,
    progress=None,
    alive=None,
) -> SysidSummary:
    """Arm, switch to SYSID (DO_SET_MODE, custom mode 25) and wait until the vehicle leaves it:
    complete when its STATUSTEXT is the manoeuvre's completion event's (the text derived from
    Event(MODE, HOLD, SYSID_COMPLETE), as the vehicle derives it), else the reason it gave."""
    from pymavlink import mavutil

    from autopilot.core.guidance.sysid import TOTAL_S
    from autopilot.core.vehicle.events import Cause, Event, Kind

    done_text = Event(Kind.MODE, True, Mode.HOLD, Cause.SYSID_COMPLETE).text

    mavutil.set_dialect("common")
    m = mavutil.mavlink
    out = SysidSummary()
    stop = stop or threading.Event()
    with _session(url, key, stop, out, connect_timeout_s, alive) as conn:
        if conn is None:
            return out
        why = connect_and_arm(conn, connect_timeout_s, stop)
        if isinstance(why, str):
            out.reason = why
            return out
        conn.mav.command_long_send(
            1, 1, m.MAV_CMD_DO_SET_MODE, 0, m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(Mode.SYSID), 0, 0, 0, 0, 0
        )
        t0 = t_now = None
        stream = _Stream(conn, stop)
        for msg in stream:
            kind = msg.get_type()
            if kind == "STATUSTEXT":
                out.statustexts.append(msg.text)
            elif kind == "COMMAND_ACK" and msg.command == m.MAV_CMD_DO_SET_MODE and msg.result != m.MAV_RESULT_ACCEPTED:
                out.reason = "SYSID refused" + (f": {out.statustexts[-1]}" if out.statustexts else "")
                break
            elif kind == "GLOBAL_POSITION_INT":
                t_now = msg.time_boot_ms * 1e-3
                if progress is not None and t0 is not None:
                    progress(t_now - t0, TOTAL_S)
            elif kind == "HEARTBEAT":
                if msg.custom_mode == int(Mode.SYSID):
                    t0 = t_now if t0 is None else t0
                elif t0 is not None:  # it left SYSID (a heartbeat is a wall second: at 10x, 10 s late)
                    out.duration_sim_s = (t_now or t0) - t0
                    out.complete = done_text in out.statustexts
                    if not out.complete:
                        out.reason = "left SYSID" + (f": {out.statustexts[-1]}" if out.statustexts else "")
                    break
        out.reason = out.reason or stream.ended
        return out
    return out  # the link failed (_session says why)


class _Track:
    """What a GCS measures of a mission from the reported positions (GLOBAL_POSITION_INT): the
    cross-track error against the path the vehicle means to fly, per leg, and with SITL's
    ``truth()`` the true position's; the time since the first position (sim s)."""

    def __init__(self, legs, origin: Home, params: Params, truth=None):
        self.legs, self.origin, self.params, self.truth = legs, origin, params, truth
        self.path: PlannedPath | None = None  # planned from the first position
        self.t_sim = 0.0
        self.t_start: float | None = None
        self.xt: list[float] = []
        self.xt_true: list[float] = []
        self.ks: list[int] = []
        self.arcs: list[bool] = []  # on a corner arc (not steady state)

    @property
    def elapsed_s(self) -> float:
        """Sim s since the first position (0 before it; a first report at t = 0 counts too)."""
        return self.t_sim - self.t_start if self.t_start is not None else 0.0

    def add(self, msg, k: int) -> tuple[float, float]:
        """A position report on leg ``k``: (its cross-track error m, the distance to go to the leg's waypoint m)."""
        self.t_sim = msg.time_boot_ms * 1e-3
        n, e = self.origin.to_ne(msg.lat * 1e-7, msg.lon * 1e-7)
        p = np.array([n, e])
        if self.path is None:
            self.t_start = self.t_sim
            self.path = PlannedPath(self.legs, p, self.params)
        b = np.array([self.legs.north[k], self.legs.east[k]])
        e_x, arc = self.path.error(k, p)
        self.xt.append(e_x)
        self.ks.append(k)
        self.arcs.append(arc)
        if self.truth is not None:
            self.xt_true.append(self.path.cross_track(k, np.asarray(self.truth(), float)))
        return e_x, float(math.hypot(*(b - p)))

    def fill(self, out: RunSummary) -> None:
        """The summary's cross-track figures and duration."""
        xt, ks = self.xt, self.ks
        if xt:
            a = np.abs(np.array(xt))
            out.xtrack_rms_m, out.xtrack_max_m, out.samples = float(np.sqrt(np.mean(a**2))), float(a.max()), len(xt)
            out.xtrack_ss_m = steady_rms(xt, ks, ~np.array(self.arcs))
        if self.xt_true:
            out.true_xtrack_rms_m = float(np.sqrt(np.mean(np.square(self.xt_true))))
            out.true_xtrack_ss_m = steady_rms(self.xt_true, ks, ~np.array(self.arcs))
        out.duration_sim_s = self.elapsed_s


def run_mission(
    url: str,
    mission: Mission,
    origin: Home,
    max_sim_s: float,
    progress=None,
    connect_timeout_s: float = CONNECT_TIMEOUT_S,
    key: bytes | None = None,
    stop: threading.Event | None = None,
    truth=None,
    alive=None,
) -> RunSummary:
    """Fly ``mission``; returns within ~0.5 s of ``stop`` being set (reason "interrupted").
    ``truth()``: SITL's true (north, east) m, read beside each reported position, for the true
    cross-track error (the vehicle reports its estimate)."""
    from pymavlink import mavutil

    mavutil.set_dialect("common")
    m = mavutil.mavlink
    out = RunSummary()
    legs = plan_legs(mission, origin)
    n_wp = len(legs)
    stop = stop or threading.Event()
    with _session(url, key, stop, out, connect_timeout_s, alive) as conn:
        if conn is None:
            return out
        why = connect_and_arm(conn, connect_timeout_s, stop, lambda: _fetch_params(conn, PATH_PARAMS))
        if isinstance(why, str):
            out.reason = why
            return out
        params = why
        conn.mav.command_long_send(1, 1, m.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
        track = _Track(legs, origin, params, truth)
        reached = set()
        health = ""  # what the latest SYS_STATUS says is unhealthy
        in_auto = False
        armed_now = True
        left_auto_at = None  # (wall time, mode) the vehicle left AUTO: its MISSION_CURRENT says why
        depth_errors, depths = [], []
        stream = _Stream(conn, stop)
        for msg in stream:
            kind = msg.get_type()
            # judged by what MAVLink's own fields carry, as a ground station does; the STATUSTEXTs
            # are kept for the person reading the summary
            if kind == "STATUSTEXT":
                out.statustexts.append(msg.text)
            elif kind == "SYS_STATUS":
                health = unhealthy(msg)
            elif kind == "MISSION_CURRENT" and in_auto and getattr(msg, "mission_state", 0) == MISSION_STATE_COMPLETE:
                out.mission_complete = len(reached) >= n_wp
                break
            elif kind == "HEARTBEAT":
                was_armed, armed_now = armed_now, bool(msg.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED)
                if was_armed and not armed_now:
                    out.reason = "Disarmed" + _why(health, out.statustexts)
                    break
                if msg.custom_mode == AUTO_MODE:
                    in_auto = True
                elif in_auto and left_auto_at is None:  # ask for MISSION_CURRENT: complete, or left mid-run?
                    left_auto_at = (time.monotonic(), msg.custom_mode, msg.system_status)
                    conn.mav.command_long_send(
                        1, 1, m.MAV_CMD_REQUEST_MESSAGE, 0, m.MAVLINK_MSG_ID_MISSION_CURRENT, 0, 0, 0, 0, 0, 0
                    )
            if left_auto_at is not None and time.monotonic() - left_auto_at[0] > LEFT_AUTO_WAIT_S:
                _, mode, status = left_auto_at
                failsafe = " on a failsafe (system status CRITICAL)" if status == m.MAV_STATE_CRITICAL else ""
                out.reason = f"left AUTO for mode {mode}{failsafe}" + _why(health, out.statustexts)
                break
            elif kind == "MISSION_ITEM_REACHED":
                reached.add(msg.seq)
            elif kind == "NAV_CONTROLLER_OUTPUT" and in_auto:
                depth_errors.append(msg.alt_error)
            elif kind == "GLOBAL_POSITION_INT":
                depths.append(-msg.relative_alt * 1e-3)
                k = min(len(reached), n_wp - 1)
                e_x, to_go = track.add(msg, k)
                if progress is not None:
                    progress(k + 1, n_wp, e_x, to_go, track.elapsed_s)
                if track.elapsed_s > max_sim_s:
                    out.reason = f"mission not complete after {max_sim_s:g} s"
                    break
        out.reason = out.reason or stream.ended
        out.items_reached = len(reached)
        track.fill(out)
        if depth_errors:
            out.depth_rms_m = float(np.sqrt(np.mean(np.square(depth_errors))))
        if depths:
            out.depth_max_m = max(depths)
        if not out.mission_complete and not out.reason:
            out.reason = "mission not complete"
        return out
    return out  # the link failed (_session says why)
