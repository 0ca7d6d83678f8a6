"""The vehicle's own sensors -> the onboard estimator -> the nav samples the control loop uses.

The edge around :class:`autopilot.core.navigation.estimator.DeadReckoning`, with the same interface as
drivers.nav.NavSource (``on_message``, ``latest(now)``, ``timeout_s``), so the runtime takes
either. Sources (``navigation:`` in the autopilot's YAML, :class:`SensorNavSettings`):

- the AHRS over MAVLink on the nav link (drivers.ahrs: ATTITUDE / ATTITUDE_QUATERNION);
- a Water Linked DVL A50/A125 over TCP (drivers.dvl_a50): velocity reports, timed at their
  ``time_of_validity`` (the ping's centre) on our clock: the report's ``time_of_transmission``
  is mapped onto our clock by the jitter correction (the TCP hop is a few ms) and the DVL's own
  stated delay (transmission - validity, ~0.1-0.2 s) taken off
  (:meth:`drivers.timesync.NavClock.local_stated`); gated by figure of merit and bottom lock in
  the estimator;
- an NMEA 0183 GPS (drivers.nmea: GGA / RMC over UDP, TCP or serial), while surfaced: each valid
  fix is a position fix weighted by its uncertainty HDOP x ``gps_uere_m``, timed by arrival;
- acoustic positioning underwater: a Water Linked Underwater GPS polled over its HTTP API
  (drivers.ugps: the locator's position, its std, dated ``ugps_latency_s`` before the answer), or a
  USBL's fixes as NMEA GGA from any bridge (``usbl_link``, sigma ``usbl_sigma_m``, dated
  ``usbl_latency_s`` before arrival). The estimator places each fix at its measurement time and
  refuses outliers by its innovation gate (core.navigation.estimator).

A sample is fresh (the pilot may steer by it) when the AHRS was heard within ``timeout_s``
(FS_NAV_TOUT: no heading, no control -- the nav failsafe stops the thrusters); it carries the
position's uncertainty (``sigma_m``), which the position failsafe holds against FS_POS_SIGMA
(core.vehicle.failsafes: arming refused, FS_POS_ACT armed). Bottom lock lost is not
staleness: position goes on by dead reckoning and ``vel_ok`` says the velocity is not measured
(the pilot's crab-angle fallback, FS_DVL_*).
"""

from __future__ import annotations

import asyncio
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

from autopilot.core.geometry.geo import Home
from autopilot.core.model.hull import Hull
from autopilot.core.navigation.estimator import (
    AcousticReport,
    DeadReckoning,
    EstimatorHealth,
    EstimatorSettings,
    EstimatorStatus,
    RefusalNotice,
    estimator_status,
)
from autopilot.core.vehicle.arming import Check, DeviceStatus
from drivers.ahrs import AhrsReader
from drivers.dvl_a50 import PORT as DVL_PORT
from drivers.dvl_a50 import DvlClient, DvlVelocity
from drivers.nav import NavSample
from drivers.nmea import GpsFix, NmeaLink
from drivers.timesync import NavClock
from drivers.ugps import AcousticFix, UgpsClient

LOG = logging.getLogger(__name__)
DVL_PEER = (-1, 0)  # the DVL's clock, among the nav link's (system, component) keys


SILENT_S = {"dvl": 2.0, "usbl": 10.0, "ugps": 3.0}  # a device silent this long is not healthy (s); a GPS: never heard


def _silence(heard: float | None, now: float, limit_s: float, what: str) -> str:
    """ "" when heard within ``limit_s``, else ``what`` and for how long."""
    if heard is not None and now - heard <= limit_s:
        return ""
    return f"{what} yet" if heard is None else f"{what} for {now - heard:.0f} s"


def _no_clock() -> float:
    return asyncio.get_running_loop().time()


@dataclass(frozen=True)
class SensorNavSettings:
    ahrs_sysid: int = 0  # 0: any system's ATTITUDE on the nav link
    ahrs_yaw_offset_rad: float = 0.0  # the AHRS's x axis from the hull's, to starboard
    dvl_host: str | None = None  # None: no DVL
    dvl_port: int = DVL_PORT
    gps_link: str | None = None  # udp:HOST:PORT, tcp:HOST:PORT, serial:DEVICE[:BAUD]; None: no GPS
    gps_uere_m: float = 2.5  # one fix's error per unit of HDOP (m)
    initial_sigma_m: float = 0.0  # the start position's uncertainty (0: launched at the origin)
    ugps_url: str | None = None  # http://HOST[:PORT] of a Water Linked Underwater GPS topside; None: none
    ugps_rate_hz: float = 4.0  # how often it is polled (its filtered position updates at ~4 Hz)
    ugps_latency_s: float = 1.5  # how long before its answer a fix was measured (acoustics + its filter)
    ugps_depth_m: float | None = None  # a fixed locator depth the user states (with ugps_temp_c); None: the measured
    ugps_temp_c: float | None = None  # the water temperature the user states (degC), for a depth without one
    ugps_gnss_uere_m: float = 0.5  # the topside GNSS's error per unit of its HDOP (m), beyond the acoustic std
    usbl_link: str | None = None  # a USBL's fixes as NMEA GGA (udp:/tcp:/serial:, as gps_link); None: none
    usbl_sigma_m: float = 2.0  # one USBL fix's error (m)
    usbl_latency_s: float = 1.0  # how long before it arrives a USBL fix was measured (s)
    estimator: EstimatorSettings = EstimatorSettings()


class SensorNavSource:
    def __init__(
        self,
        settings: SensorNavSettings,
        origin: Home,
        timeout_s: float = 0.5,
        max_sigma_m: float = 0.0,
        nav_clock: NavClock | None = None,
        clock=None,
        hull: Hull | None = None,
    ):
        self.settings = s = settings
        self.origin = origin
        self.timeout_s, self.max_sigma_m = timeout_s, max_sigma_m
        self.est = DeadReckoning(s.estimator, position_sigma_m=s.initial_sigma_m, hull=hull or Hull())
        self.nav_clock = nav_clock or NavClock("jitter")
        self.ahrs = AhrsReader(s.ahrs_sysid, s.ahrs_yaw_offset_rad, self.nav_clock)
        self.clock = clock
        self.dvl = DvlClient(s.dvl_host, s.dvl_port, self._on_dvl, clock=clock) if s.dvl_host else None
        self.gps = NmeaLink(s.gps_link, self._on_gps, clock=clock) if s.gps_link else None
        self.ugps = (
            UgpsClient(
                s.ugps_url,
                self._on_acoustic,
                clock or _no_clock,
                s.ugps_rate_hz,
                s.ugps_latency_s,
                s.ugps_depth_m,
                depth=lambda: self.depth_source() if self.depth_source is not None else None,
                temp_c=s.ugps_temp_c,
                gnss_uere_m=s.ugps_gnss_uere_m,
            )
            if s.ugps_url
            else None
        )
        self.usbl = NmeaLink(s.usbl_link, self._on_usbl, clock=clock) if s.usbl_link else None
        self.counters = {"dvl_used": 0, "dvl_refused": 0, "fixes": 0, "no_fix": 0, "acoustic": 0, "acoustic_refused": 0}
        self.heard: dict[str, float] = {}  # device -> when it last sent anything (our clock)
        self.altitude_sample: tuple[float, float] | None = None  # (measured at s, m over the seabed): the DVL's
        self.acoustic: AcousticReport | None = None  # the last acoustic fix as it came
        self.refusals = RefusalNotice()
        self.nav = None
        self.gps_last_s = -math.inf if self.gps is not None else None
        self.sim_time_s: float | None = None
        self.depth_source: Callable[[], tuple[float, float] | None] | None = None  # the vehicle's depth, for the UGPS

    async def start(self) -> None:
        for part in (self.dvl, self.gps, self.ugps, self.usbl):
            if part is not None:
                await part.start()

    async def close(self) -> None:
        for part in (self.dvl, self.gps, self.ugps, self.usbl):
            if part is not None:
                await part.close()

    # -- samples in --------------------------------------------------------------------------
    def on_message(self, msg, peer=None, now: float = 0.0):
        sample = self.ahrs.on_message(msg, now)
        if sample is not None:
            self.est.ahrs(sample.t_s, sample.psi_rad, sample.r_rads)
        return None

    def _on_dvl(self, report, arrival_s: float) -> None:
        if not isinstance(report, DvlVelocity):
            return
        self.heard["dvl"] = arrival_s
        t = self.nav_clock.local_stated(
            DVL_PEER, "DVL velocity", report.time_of_validity_s, report.time_of_transmission_s, arrival_s
        )
        used = self.est.dvl(t, report.vx, report.vy, report.fom, report.valid, report.vz)
        if report.valid and report.altitude_m >= 0.0:  # -1: no bottom (Water Linked's protocol)
            self.altitude_sample = (t, report.altitude_m)
        self.counters["dvl_used" if used else "dvl_refused"] += 1

    def _on_gps(self, item, arrival_s: float) -> None:
        if not isinstance(item, GpsFix):
            return
        self.heard["gps"] = arrival_s
        if not item.valid:
            self.counters["no_fix"] += 1
            return
        north, east = self.origin.to_ne(item.lat_deg, item.lon_deg)
        hdop = item.hdop if item.hdop is not None and math.isfinite(item.hdop) and item.hdop > 0 else 1.0
        self.est.fix(arrival_s, north, east, hdop * self.settings.gps_uere_m)
        self.counters["fixes"] += 1
        self.gps_last_s = arrival_s

    def _on_acoustic(self, fix: AcousticFix) -> None:
        north, east = self.origin.to_ne(fix.lat_deg, fix.lon_deg)
        self._acoustic(fix.t_s, north, east, fix.sigma_m, fix.shared_sigma_m)

    def _on_usbl(self, item, arrival_s: float) -> None:
        if isinstance(item, GpsFix):
            self.heard["usbl"] = arrival_s
        if isinstance(item, GpsFix) and item.valid:
            north, east = self.origin.to_ne(item.lat_deg, item.lon_deg)
            self._acoustic(arrival_s - self.settings.usbl_latency_s, north, east, self.settings.usbl_sigma_m)

    def _acoustic(self, t: float, north: float, east: float, sigma_m: float, shared_sigma_m: float = 0.0) -> None:
        taken = self.est.fix(t, north, east, sigma_m, shared_sigma_m)
        self.acoustic = AcousticReport(t, north, east, math.hypot(sigma_m, shared_sigma_m), taken)
        self.counters["acoustic" if taken else "acoustic_refused"] += 1

    def devices(self, now: float) -> tuple[DeviceStatus, ...]:
        """Each configured sensor's health for the pre-arm checks: heard within its SILENT_S, or what
        is wrong and where to look."""
        out = []
        s = self.settings
        if self.dvl is not None:
            where = f"{s.dvl_host}:{s.dvl_port}"
            if not self.dvl.connected:
                why = f"not connected to {where}" + (f" ({self.dvl.last_error})" if self.dvl.last_error else "")
            else:
                why = _silence(self.heard.get("dvl"), now, SILENT_S["dvl"], f"connected to {where}, no velocity report")
            out.append(DeviceStatus("DVL", Check.DVL, not why, why))
        for key, link, name in (("gps", self.gps, "GPS 1"), ("usbl", self.usbl, "USBL")):
            if link is not None:
                # a GPS heard once and silent since is under water, as expected: its link is what can fail
                limit = SILENT_S.get(key, math.inf)
                why = (
                    f"{link.last_error}"
                    if link.last_error
                    else _silence(self.heard.get(key), now, limit, f"no NMEA position from {link.url}")
                )
                out.append(DeviceStatus(name, Check.GPS if key == "gps" else Check.ACOUSTIC, not why, why))
        if self.ugps is not None:
            u, err = self.ugps, f" ({self.ugps.last_error})" if self.ugps.last_error else ""
            if not u.connected:
                why = f"not connected to {s.ugps_url}{err}"
            elif now - u.last_answer_s > SILENT_S["ugps"]:
                why = f"connected to {s.ugps_url}, no whole answer for {SILENT_S['ugps']:g} s{err}"
            else:
                why = ""
            out.append(DeviceStatus("Underwater GPS", Check.ACOUSTIC, not why, why))
        return tuple(out)

    # -- the sample out ------------------------------------------------------------------------
    def set_params(self, params) -> None:
        """A parameter set was accepted: FS_NAV_TOUT, FS_POS_SIGMA."""
        self.timeout_s, self.max_sigma_m = params["FS_NAV_TOUT"], params["FS_POS_SIGMA"]

    def latest(self, now: float) -> NavSample:
        est = self.est
        if est.t is None:  # nothing heard from the AHRS yet
            return NavSample(None, False, math.inf)
        nav = self.nav = est.nav(now)
        age = now - est.att_t
        # a position known worse than FS_POS_SIGMA is the position failsafe's (core.vehicle.failsafes), not staleness
        return NavSample(nav, age <= self.timeout_s, age, est.position_sigma())

    def refusal_news(self, now: float) -> str | None:
        """A STATUSTEXT's detail when fixes were refused since the last one told (at most every 10 s)."""
        return self.refusals.news(now, self.est)

    def thrust(self, now: float, tau_u_n: float, tau_r_nm: float) -> None:
        """What the thrusters give from ``now`` on: the water model the estimator dead-reckons on
        without bottom lock, and learns the current against with it."""
        self.est.thrust(now, tau_u_n, tau_r_nm)

    def health(self, now: float) -> EstimatorHealth:
        return self.est.health(now)

    def status(self, now: float) -> EstimatorStatus:
        return estimator_status(self.est, now, self.timeout_s, self.max_sigma_m, self.gps_last_s, self.acoustic)
