"""The navigation link at the autopilot's edge: where the nav samples come from, how their stamps
reach our clock, how the link is read.

- The source: ODOMETRY (drivers.nav.NavSource) or the vehicle's own AHRS, DVL and GPS into the
  onboard estimator (drivers.sensor_nav.SensorNavSource, ``nav_source: sensors``).
- The stamps: the senders' clocks onto ours (drivers.timesync.NavClock: MAVLink TIMESYNC with the
  nav peers by default). SITL's sensors keep clocks of their own, so this is the same path on
  the simulator's clock as on a vehicle.
- Depth: the configured pressure sensor (runtime.depth_input), SCALED_PRESSURE2 read here on
  the nav link or a Bar30 polled at the tick.
- The reading: on the wall clock a udpin nav link is read by the tick itself (:meth:`poll`, each
  datagram kept with its kernel arrival time): the sample is only used there, and a wake-up per
  datagram costs more CPU than the datagram. On SITL's clock (runtime.loop.SimClock) the nav
  messages drive the clock (SYSTEM_TIME advances it), so they are read at once.
"""

from __future__ import annotations

import math
import time
from collections import Counter

from autopilot.core.vehicle.arming import Check, DeviceStatus
from autopilot.runtime.depth_input import DepthInput
from autopilot.runtime.links import LinkManager, LinkSpec, PolledUdpIn
from autopilot.runtime.loop import Clock, SimClock
from autopilot.runtime.settings import AppConfig
from drivers.nav import NavSource
from drivers.sensor_nav import SensorNavSource
from drivers.timesync import NavClock


class NavInput:
    def __init__(self, cfg: AppConfig, clock: Clock, params, hull=None):
        self.clock = clock
        self.sim_clock = isinstance(clock, SimClock)
        self.nav_clock = NavClock(
            cfg.nav_time.mode, cfg.nav_time.max_rtt_s, epoch_offset=lambda: time.time() - clock.now()
        )
        if cfg.nav_source == "sensors":
            self.source = SensorNavSource(
                cfg.sensors,
                cfg.origin,
                params["FS_NAV_TOUT"],
                params["FS_POS_SIGMA"],
                nav_clock=self.nav_clock,
                clock=clock.now,
                hull=hull,
            )
        else:
            self.source = NavSource(params["FS_NAV_TOUT"], clock=self.nav_clock)
        self.depth = DepthInput(cfg.depth, params, self.nav_clock)
        self.kinds: Counter[str] = Counter()  # the nav link's messages by type (the bring-up check's rates)
        if isinstance(self.source, SensorNavSource):
            self.source.depth_source = self._measured_depth  # the Underwater GPS's locator takes it
            self.depth.on_depth = self.source.est.depth  # and the estimator's third axis
        spec = LinkSpec.parse(cfg.nav)
        self.poller = PolledUdpIn(spec, cfg.sysid, cfg.compid) if spec.kind == "udpin" and not self.sim_clock else None
        self.links = LinkManager([] if self.poller else [cfg.nav], cfg.sysid, cfg.compid, self._on_message)
        self._out = self.poller or self.links  # where TIMESYNC goes: the nav link, read either way

    async def start(self) -> None:
        await self.links.start()
        await self.source.start()
        if self.poller is not None:
            self.poller.start()

    async def close(self) -> None:
        await self.links.close()
        await self.source.close()
        if self.poller is not None:
            self.poller.close()

    def set_params(self, params) -> None:
        self.source.set_params(params)
        self.depth.set_params(params)

    def poll(self, now: float) -> None:
        """At the control tick: the datagrams the tick reads, and a TIMESYNC request when one is due."""
        if self.poller is not None:
            for msg, peer, arrival in self.poller.poll(now):
                self._message(msg, peer, arrival)
        self.depth.poll(now)
        request = self.nav_clock.request(now)
        if request is not None:
            self._out.send(request)

    def _measured_depth(self) -> tuple[float, float] | None:
        """(depth m, water temperature degC, NaN when the sensor gives none) if fresh now, else None."""
        st = self.depth.state(self.clock.now())
        return (st.depth_m, st.temperature_c) if st.fresh else None

    def latest(self, now: float):
        return self.source.latest(now)

    def devices(self, now: float) -> tuple[DeviceStatus, ...]:
        """Every configured device's health for the pre-arm checks: the sensors', the depth
        sensor's, the nav link's clock when navigation.time asks for TIMESYNC."""
        out = list(self.source.devices(now)) if isinstance(self.source, SensorNavSource) else []
        d = self.depth
        # a Bar30 is configured; a flight controller's pressure stream counts once heard (ArduPilot
        # probes its external barometer so: absent at boot, depth modes still refuse without it)
        if d.settings.source == "bar30" or (d.settings.source == "mavlink" and d.heard):
            st = self.depth.state(now)
            why = "" if st.fresh else st.why_not
            if why == "no pressure received" and self.depth.settings.source == "mavlink":
                why = f"no SCALED_PRESSURE{self.depth.settings.instance} on the nav link (navigation.depth)"
            out.append(DeviceStatus("Depth sensor", Check.BARO, st.fresh, why))
        clock = self.nav_clock
        if clock.mode == "timesync":
            synced = any(p.converged for p in clock.peers.values())
            why = "" if synced else "no TIMESYNC answer on the nav link (else navigation.time: synced or jitter)"
            out.append(DeviceStatus("Clock", Check.CLOCK, synced, why))
        return tuple(out)

    def altitude(self, now: float, max_age_s: float) -> float:
        """The DVL's altitude over the seabed (m) if measured within ``max_age_s``, else NaN
        (no DVL: ODOMETRY navigation, or no bottom)."""
        a = getattr(self.source, "altitude_sample", None)
        return a[1] if a is not None and now - a[0] <= max_age_s else math.nan

    def refusal_news(self, now: float) -> str | None:
        """What to tell the ground station of the position fixes the estimator refused (None: nothing now)."""
        return self.source.refusal_news(now) if isinstance(self.source, SensorNavSource) else None

    def thrust(self, now: float, tau_u_n: float, tau_r_nm: float) -> None:
        """The surge force (N) and yaw moment (N m) the thrusters give now (the estimator's water model)."""
        if isinstance(self.source, SensorNavSource):
            self.source.thrust(now, tau_u_n, tau_r_nm)

    def status(self, now: float):
        return self.source.status(now)

    def _on_message(self, msg, peer) -> None:
        if self.sim_clock and msg.get_type() == "SYSTEM_TIME":  # SITL: the simulator's time drives the loop
            self.clock.advance(msg.time_boot_ms * 1e-3)
        self._message(msg, peer, self.clock.now())

    def _message(self, msg, peer, arrival: float) -> None:
        self.kinds[msg.get_type()] += 1
        if msg.get_type() == "TIMESYNC":
            answer = self.nav_clock.on_timesync(msg, arrival)
            if answer is not None:
                self._out.send(answer)
            return
        self.depth.on_message(msg, arrival)
        self.source.on_message(msg, peer, arrival)
