"""Navigation input: MAVLink ODOMETRY (and ATTITUDE) on its own link -> NavState, with staleness.

Expected (docs/architecture.md, "Processes and wires"): ``frame_id`` MAV_FRAME_LOCAL_NED (x north, y east, m,
from the home point), ``child_frame_id`` MAV_FRAME_BODY_FRD (vx = surge u, vy = sway v over ground, m/s),
yaw in the quaternion, ``yawspeed`` = r (rad/s), ``time_usec`` the time of validity. Velocities
given in MAV_FRAME_LOCAL_NED instead are rotated into the body. A frame with a non-finite field
or another frame convention is refused and counted, never passed on.

``latest(now)`` gives the last good state and whether it is fresh (younger than the timeout on
the caller's clock).

Velocity NaN in an ODOMETRY (vx and vy both) means position without velocity over ground
(a DVL that lost bottom lock): accepted, NavState.vel_ok False, u and v the last measured.

Times. ``time_usec`` is when the sample was *measured*, on the sender's clock; the pilot needs it
on its own clock to know the sample's age. :class:`drivers.timesync.NavClock` maps it (by the
sender's TIMESYNC answers, as synchronised clocks, or by ArduPilot's jitter correction: that
module says when each is right). A bridge that leaves ``time_usec`` at 0 (or repeats it) gets
its samples timed by arrival.

An AHRS beside the position/velocity source (a 50 Hz heading with a 5 Hz DVL) sends ATTITUDE
on the same link: once one has been seen, heading and yaw rate come from ATTITUDE
(``time_boot_ms`` its measurement time, ``yaw``, ``yawspeed``) and position and velocity from
ODOMETRY, each with its own time (NavState.att_t_s and t_s). The sample is fresh while both
have been heard within the timeout: a heading that stopped is no heading to steer by.

Each stream is read from one sender (drivers.sender: the first system and component heard):
another process's ATTITUDE sent to this port (a second vehicle's GCS stream) is refused and
counted ("other_sender"), never taken for the AHRS.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace

from pymavlink.dialects.v20 import common as mavlink

from autopilot.core.geometry.angles import ne_to_body
from autopilot.types import NavState
from drivers.sender import StreamSender
from drivers.timesync import NavClock

LOG = logging.getLogger(__name__)


def yaw_from_quaternion(w: float, x: float, y: float, z: float) -> float:
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(psi: float) -> list[float]:
    return [math.cos(psi / 2.0), 0.0, 0.0, math.sin(psi / 2.0)]


@dataclass(frozen=True)
class NavSample:
    nav: NavState | None
    fresh: bool  # heard within FS_NAV_TOUT: recent enough to steer by
    age_s: float
    sigma_m: float = math.nan  # the onboard estimator's position uncertainty (m; NaN: ODOMETRY, not reported)


class NavSource:
    """ODOMETRY (and ATTITUDE) from the nav link; ``clock`` maps the senders' stamps (default: jitter correction)."""

    def __init__(self, timeout_s: float = 0.5, clock: NavClock | None = None):
        self.timeout_s = timeout_s
        self.clock = clock or NavClock("jitter")
        self.nav: NavState | None = None
        self.received_at = -math.inf  # the last ODOMETRY's arrival (s, ours)
        self.attitude_at = -math.inf  # the last ATTITUDE's (s, ours)
        self.counters = {"odometry": 0, "attitude": 0, "refused": 0, "other_sender": 0}
        self.senders = {"ODOMETRY": StreamSender("the navigator"), "ATTITUDE": StreamSender("the AHRS")}
        self._warned = False
        self._warned_sender = False
        self._att: tuple[float, float, float] | None = None  # psi (rad), r (rad/s), measured at (s, ours)
        self._last_stamp: float | None = None  # the last ODOMETRY time_usec (s, the sender's)

    def on_message(self, msg, peer=None, now: float = 0.0) -> NavState | None:
        kind = msg.get_type()
        if kind not in self.senders:
            return None
        if not self.senders[kind].admits(msg):
            self.counters["other_sender"] += 1
            if not self._warned_sender:
                LOG.warning("nav: %s", self.senders[kind].last_refusal)
                self._warned_sender = True
            return None
        if kind == "ATTITUDE":
            return self._on_attitude(msg, now)
        nav = odometry_to_nav(msg)
        if nav is None:
            self.counters["refused"] += 1
            if not self._warned:
                LOG.warning(
                    "nav: refused an ODOMETRY (frame %s/%s or a non-finite field)", msg.frame_id, msg.child_frame_id
                )
                self._warned = True
            return None
        self.counters["odometry"] += 1
        stamp = msg.time_usec * 1e-6
        if msg.time_usec == 0 or (self._last_stamp is not None and stamp <= self._last_stamp):
            t = now  # no usable stamp (0, or not advancing): the sample is as old as its arrival
            self.counters["unstamped"] = self.counters.get("unstamped", 0) + 1
        else:
            t = self.clock.local(_sender(msg), "ODOMETRY", stamp, now)
        self._last_stamp = stamp if msg.time_usec else self._last_stamp
        nav.t_s = nav.att_t_s = t  # a fresh object of ours: set in place
        if not nav.vel_ok:  # hold the last velocity measured (the pilot knows it is not new)
            last = self.nav
            nav.u_ms, nav.v_ms = (last.u_ms, last.v_ms) if last else (0.0, 0.0)
            self.counters["no_velocity"] = self.counters.get("no_velocity", 0) + 1
        if self._att is not None:
            nav.psi_rad, nav.r_rads, nav.att_t_s = self._att
        self.nav = nav
        self.received_at = now
        return nav

    def _on_attitude(self, msg, now: float) -> NavState | None:
        vals = (msg.yaw, msg.yawspeed)
        if not all(math.isfinite(v) for v in vals):
            self.counters["refused"] += 1
            return None
        self.counters["attitude"] += 1
        self.attitude_at = now
        t = self.clock.local(_sender(msg), "ATTITUDE", msg.time_boot_ms * 1e-3, now)
        self._att = (math.remainder(float(msg.yaw), 2.0 * math.pi), float(msg.yawspeed), t)
        if self.nav is not None:
            self.nav = replace(self.nav, psi_rad=self._att[0], r_rads=self._att[1], att_t_s=t)
        return self.nav

    def set_params(self, params) -> None:
        """A parameter set was accepted: FS_NAV_TOUT."""
        self.timeout_s = params["FS_NAV_TOUT"]

    def latest(self, now: float) -> NavSample:
        """The last state; its age that of the older stream (ODOMETRY, and ATTITUDE once heard)."""
        age = now - min(self.received_at, self.attitude_at if self._att is not None else math.inf)
        return NavSample(self.nav, self.nav is not None and age <= self.timeout_s, age)

    # what drivers.sensor_nav.SensorNavSource has too: no sockets of its own (the runtime owns the
    # nav link), and no estimator to report (EKF_STATUS_REPORT is the external estimator's to send)
    async def start(self) -> None:
        pass

    async def close(self) -> None:
        pass

    def status(self, now: float) -> None:
        return None


def _sender(msg) -> tuple[int, int]:
    return msg.get_srcSystem(), msg.get_srcComponent()


def odometry_to_nav(msg) -> NavState | None:
    if msg.frame_id != mavlink.MAV_FRAME_LOCAL_NED:
        return None
    q = msg.q
    psi = yaw_from_quaternion(*q)
    vx, vy = msg.vx, msg.vy
    if msg.child_frame_id == mavlink.MAV_FRAME_LOCAL_NED:
        vx, vy = ne_to_body(vx, vy, psi)
    elif msg.child_frame_id != mavlink.MAV_FRAME_BODY_FRD:
        return None
    # velocity NaN (both): position good, no velocity over ground (a DVL without bottom lock)
    vel_ok = not (math.isnan(msg.vx) and math.isnan(msg.vy))
    if not vel_ok:
        vx = vy = 0.0
    vals = (msg.x, msg.y, psi, vx, vy, msg.yawspeed)
    if not all(math.isfinite(v) for v in vals) or not all(math.isfinite(v) for v in q):
        return None
    return NavState(
        msg.time_usec * 1e-6, float(msg.x), float(msg.y), psi, float(vx), float(vy), float(msg.yawspeed), vel_ok=vel_ok
    )


def attitude_message(t_s: float, psi: float, r: float):
    """An ATTITUDE from an AHRS: heading ``psi`` and yaw rate ``r`` measured at ``t_s`` (s)."""
    return mavlink.MAVLink_attitude_message(int(round(t_s * 1e3)), 0.0, 0.0, psi, 0.0, 0.0, r)


def odometry_message(t_s: float, x: float, y: float, psi: float, u: float, v: float, r: float):
    """An ODOMETRY as docs/architecture.md specifies it (what SITL sends; what an INS/DVL bridge should send)."""
    nan9 = [math.nan] * 21
    return mavlink.MAVLink_odometry_message(
        int(t_s * 1e6),
        mavlink.MAV_FRAME_LOCAL_NED,
        mavlink.MAV_FRAME_BODY_FRD,
        x,
        y,
        0.0,
        quaternion_from_yaw(psi),
        u,
        v,
        0.0,
        0.0,
        0.0,
        r,
        nan9,
        nan9,
        0,
        mavlink.MAV_ESTIMATOR_TYPE_VIO,
        100,
    )
