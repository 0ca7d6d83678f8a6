"""THE control step: nav state + time in, thruster RPM + telemetry info out (docs/architecture.md).

One :class:`Pilot` runs in the in-process simulator, in SITL and on the vehicle. Per step of
h = 0.02 s: waypoint guidance (LOS, eq. 3-5) gives psi_d and the speed reference; the heading
and surge controllers (DS-ADRC, or the DSC / PID baselines, PILOT_CTRL) give tau_r and tau_u;
the mixer turns them into port/starboard RPM, giving up surge before yaw, and its saturation
and the force/moment it really allowed feed back to the controllers on the next step (through
the motors' lag when THR_TAU_UP > 0: core.model.thrust_lag).

The step uses the nominal h whatever the caller's clock says: the discrete TD and ESO gains
are tuned for it, and the runtime keeps the rate. Navigation is a *sample* with measurement
times (NavState.t_s, att_t_s); the step's own time t comes from the caller. With NAV_PRED = 1
guidance and the model-free laws see the sample carried to t by kinematics (core.navigation.nav_predict)
and the DS-ADRC observers take each sample once at its measurement time and predict their
states to t; with NAV_PRED = 0 every step's nav is taken as new and current (the paper).
New parameters (``set_params``) take effect
at the start of the next step; a change of controller or of controller gains re-engages the
controllers bumplessly from the current nav state.

Fields may be floats (one vehicle) or (N,) arrays (N vehicles in one call).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.config import Params
from autopilot.core.control.controller import Controller, ControllerInfo
from autopilot.core.control.ds_adrc import DsAdrcHeading, DsAdrcSurge
from autopilot.core.control.dsc import DscHeading, DscSurge
from autopilot.core.control.pid import PidHeading, PidSurge
from autopilot.core.guidance.los import GuidanceInfo, WaypointGuidance
from autopilot.core.guidance.station_keeping import LoiterInfo, StationKeeping
from autopilot.core.guidance.sysid import Excitation
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import Value, all_finite, all_true, clip, maximum, where
from autopilot.core.model.hull import Hull
from autopilot.core.model.mixer import Mixer, MixerOutput
from autopilot.core.model.thrust_lag import ThrustLag
from autopilot.core.navigation.bottom_lock import BottomLockTimer, crab_after_s
from autopilot.core.navigation.nav_predict import predict_nav
from autopilot.types import NavState, ThrusterCommand

CONTROL_STEP_S = 0.02
# station keeping pivots and brakes gently: at most this share of full thrust astern per thruster
# (a slow turn on the spot costs nothing while loitering; thrust swung hard both ways does)
LOITER_REVERSE_MAX = 0.2

_CONTROLLER_PARAMS = ("PILOT_CTRL", "ADH_", "ADS_", "DSC_", "PID_", "NAV_")


@dataclass(slots=True)
class PilotOutput:
    command: ThrusterCommand
    tau_u_cmd: Value  # surge force the controller asked for (N)
    tau_r_cmd: Value  # yaw moment the controller asked for (N m)
    mix: MixerOutput  # what the thrusters are commanded to give, and saturation flags
    guidance: GuidanceInfo | LoiterInfo | Excitation  # the waypoint guidance's, station keeping's, or the manoeuvre's
    heading: ControllerInfo
    surge: ControllerInfo
    active: Value  # a mission is followed with a valid nav state (False: zero thrust this step)


def _zero_mix(mixer: Mixer, like: Value) -> MixerOutput:
    z = 0.0 * like
    return mixer.mix(z, z)


class Pilot:
    def __init__(
        self,
        params: Params | None = None,
        hull: Hull | None = None,
        h: float = CONTROL_STEP_S,
        lanes: LaneBackend = REFERENCE,
    ):
        self.h = h
        self.lanes = lanes  # how a batch runs its lane code (core.lanes.backend); one vehicle ignores it
        self.hull = hull or Hull()  # nominal model, used only by the DSC baseline
        self.params = params or Params()
        self._reengage = False  # controllers rebuilt by a parameter change: engaged at the next step
        self.guidance = WaypointGuidance(self.params, lanes)
        self.station = StationKeeping(self.params)
        self.loitering = False  # keeping station (start_loiter) instead of following waypoints
        self.mixer = Mixer(self.params, lanes)
        self.thrust_lag = ThrustLag(
            self.params, self.mixer
        )  # what the controllers are told acted: the command through the motors' lag
        self._cache_params()
        self._build_controllers()
        self.active: Value = False
        self._last = _zero_mix(self.mixer, 0.0)
        self._vel_t: Value = -1e308  # time of the last new velocity sample (s)
        self._vel_dt: Value = h  # the interval between the last two (s)
        self.bottom_lock = BottomLockTimer()  # how long velocity over ground has not been measured
        self._lock_t: float | None = None  # the tick the timer last took (observe_bottom_lock)

    # -- configuration ---------------------------------------------------------------
    def set_params(self, params: Params) -> None:
        """Use ``params`` at once, armed or not (the mixer a motor test or the sticks use, the
        guidance, the caches); controllers a change rebuilds are engaged at the next step, on its
        navigation sample."""
        changed = {k for k in params if params[k] != self.params[k]}
        self.params = params
        self.guidance.set_params(params)
        self.station.set_params(params)
        self.mixer = Mixer(params, self.lanes)
        self.thrust_lag.set_params(params, self.mixer)
        self._cache_params()
        if any(k.startswith(_CONTROLLER_PARAMS) for k in changed):
            self._build_controllers()
            self._reengage = True

    def _engage_rebuilt(self, nav: NavState) -> None:
        self._reengage = False
        self._engage(nav)

    def _cache_params(self) -> None:
        p = self.params  # read once per parameter change, not per step
        self._timed = p["NAV_PRED"] >= 1
        self._pred_max = p["NAV_PRED_MAX"]
        # at 50 Hz the schedule is moot (LOS_SS_TAU may differ lane by lane: autopilot.config.LaneParams)
        self._ss_one_tick = bool(np.all(p["LOS_SS_SAMPLES"] * self.h <= p["LOS_SS_TAU"]))
        self._crab_after = crab_after_s(p)

    def _build_controllers(self) -> None:
        p = self.params
        kind = p.choice("PILOT_CTRL")
        self.controller = kind
        if kind == "ds-adrc":
            hc, sc = DsAdrcHeading(p, self.lanes), DsAdrcSurge(p, self.lanes)
        elif kind == "dsc":
            hc, sc = DscHeading(p, self.hull, self.lanes), DscSurge(p, self.hull, self.lanes)
        else:
            hc, sc = PidHeading(p, self.lanes), PidSurge(p, self.lanes)
        self.heading_ctl: Controller = hc
        self.surge_ctl: Controller = sc

    def _engage(self, nav: NavState) -> None:
        self.heading_ctl.engage(nav)
        self.surge_ctl.engage(nav)
        self._last = _zero_mix(self.mixer, nav.x_m)

    # -- mission ---------------------------------------------------------------------
    def start_mission(self, nav: NavState, wps_x, wps_y, radius=None, speed=None) -> None:
        """Follow waypoints (north, east in m) from where the vehicle is now."""
        self.start_legs(nav, nav.x_m, nav.y_m, wps_x, wps_y, radius, speed)

    def start_legs(self, nav: NavState, start_x, start_y, wps_x, wps_y, radius=None, speed=None) -> None:
        """Follow waypoints whose first leg begins at (start_x, start_y), not necessarily where
        the vehicle is (a resumed leg: the line from the waypoint before)."""
        self.loitering = False
        self.guidance.start(start_x, start_y, wps_x, wps_y, radius, speed)
        self._engage(nav)
        self.active = True if type(nav.x_m) is float else (0.0 * nav.x_m == 0.0)
        self._vel_t, self._vel_dt = -1e308 + 0.0 * nav.x_m, self.h + 0.0 * nav.x_m

    def start_loiter(self, nav: NavState, x_p: float, y_p: float) -> None:
        """Keep station at (x_p, y_p) m north/east (core.guidance.station_keeping). One vehicle."""
        self.loitering = True
        self.station.start(x_p, y_p)
        self._engage(nav)
        self.active = True

    def start_excite(self, nav: NavState) -> None:
        """Fly the identification manoeuvre (core.guidance.sysid) from now on: :meth:`excite` each step. One vehicle."""
        self.loitering = False
        self._engage(nav)
        self.active = True

    def stop(self) -> None:
        self.active = False

    @property
    def complete(self) -> Value:
        return self.guidance.complete

    def _sideslip_tau(self, nav: NavState) -> Value:
        """LOS_SS_TAU, or LOS_SS_SAMPLES velocity sample intervals if longer: a 5 Hz DVL's sideslip
        is averaged over as many samples as a 50 Hz INS's (the interval is measured from t_s)."""
        t_prev, dt = self._vel_t, self._vel_dt
        new = nav.t_s > t_prev + 1e-9
        self._vel_dt = dt = where(new & (t_prev > -1e300), clip(nav.t_s - t_prev, self.h, 1.0), dt)
        self._vel_t = where(new, nav.t_s, t_prev)
        p = self.params
        return maximum(p["LOS_SS_TAU"], p["LOS_SS_SAMPLES"] * dt)

    def _finite(self, nav: NavState, tau_u: Value, tau_r: Value) -> Value:
        """Per lane: the nav state and the controllers' outputs all finite (else zero thrust)."""
        if type(nav.x_m) is float and type(nav.psi_rad) is float and type(tau_u) is float and type(tau_r) is float:
            f = math.isfinite  # one vehicle: all_finite's arithmetic without its calls
            return (
                f(nav.x_m) and f(nav.y_m) and f(nav.psi_rad) and f(nav.u_ms) and f(nav.v_ms) and f(nav.r_rads)
            ) and (f(tau_u) and f(tau_r))
        return all_finite(nav.x_m, nav.y_m, nav.psi_rad, nav.u_ms, nav.v_ms, nav.r_rads, tau_u, tau_r, lanes=self.lanes)

    def _learn_crab(self, nav: NavState, t: float) -> Value:
        """True (per lane) once velocity has not been measured for FS_DVL_TOUT with FS_DVL_ACT
        crab: the guidance learns the crab angle from the cross-track error instead."""
        self.observe_bottom_lock(t, nav.vel_ok)
        return False if self._crab_after is None else self.bottom_lock.lost_s(t) > self._crab_after

    def observe_bottom_lock(self, t: float, vel_ok) -> None:
        """The tick at ``t`` (s) into the bottom-lock timer, once: the vehicle's behaviour gives it
        every tick (the failsafe needs it in every mode), a simulator's step gives it here."""
        if t != self._lock_t:
            self._lock_t = t
            self.bottom_lock.update(t, vel_ok)

    # -- the step --------------------------------------------------------------------
    def step(self, nav: NavState, t_s: float | None = None) -> PilotOutput:
        """One control step at time ``t_s`` (default: ``nav.t_s``) with the latest nav sample ``nav``."""
        if self._reengage:
            self._engage_rebuilt(nav)
        h = self.h
        t = nav.t_s if t_s is None else t_s
        timed = self._timed
        if self.loitering:
            return self._loiter_step(nav, t)
        if self.guidance.n_waypoints == 0:  # no mission yet: hold the thrusters at zero
            mix = _zero_mix(self.mixer, nav.x_m)
            self._last = self.thrust_lag.applied(mix, h)
            return PilotOutput(
                ThrusterCommand(mix.rpm_port, mix.rpm_stbd),
                mix.tau_u_n,
                mix.tau_r_nm,
                mix,
                self.guidance.info,
                self.heading_ctl.info,
                self.surge_ctl.info,
                False,
            )
        ss_tau = None
        if timed:
            fresh = type(nav.t_s) is float and nav.t_s == t and nav.att_time_s == t
            now = nav if fresh else predict_nav(nav, t, self._pred_max, self.lanes)
            ss_tau = None if fresh and self._ss_one_tick else self._sideslip_tau(nav)
        else:
            now = nav
        g = self.guidance.step(
            now.x_m,
            now.y_m,
            now.u_ms,
            now.v_ms,
            h,
            ss_tau,
            self._learn_crab(nav, t),
            now.psi_rad,
            now.current_n_ms,
            now.current_e_ms,
        )
        last = self._last
        seen = nav if timed and self.controller == "ds-adrc" else now  # DS-ADRC predicts its own states
        tau_r = self.heading_ctl.control(g.psi_d, seen, last, h, t if timed else None)
        tau_u = self.surge_ctl.control(g.speed_d, seen, last, h, t if timed else None)
        # a nav state with a non-finite field, or a controller that could not answer, stops both
        # thrusters for this step (the runtime's failsafes decide what happens next)
        valid = self._finite(nav, tau_u, tau_r)
        if type(g.complete) is bool:
            run = self.active is True and valid and not g.complete
        else:
            run = self.active & valid & ~g.complete
        mix = (
            self.mixer.mix(tau_u, tau_r)
            if all_true(run)
            else self.mixer.mix(where(run, tau_u, 0.0), where(run, tau_r, 0.0))
        )
        self._last = self.thrust_lag.applied(mix, h)
        return PilotOutput(
            ThrusterCommand(mix.rpm_port, mix.rpm_stbd),
            tau_u,
            tau_r,
            mix,
            g,
            self.heading_ctl.info,
            self.surge_ctl.info,
            run,
        )

    def excite(self, nav: NavState, t: float, ex: Excitation) -> PilotOutput:
        """One step of the identification manoeuvre: the controllers hold ``ex.psi_d`` and
        ``ex.speed_d``, and an open-loop ``ex.tau_r`` / ``ex.tau_u`` replaces a controller's
        output. Both controllers run every step, their observers fed what the thrusters were
        given, so a loop closes again without a bump. One vehicle."""
        if self._reengage:
            self._engage_rebuilt(nav)
        h, timed = self.h, self._timed
        now = predict_nav(nav, t, self._pred_max, self.lanes) if timed else nav
        seen = nav if timed and self.controller == "ds-adrc" else now
        psi_ref = float(now.psi_rad) if ex.tau_r is not None else ex.psi_d
        speed_ref = float(now.u_ms) if ex.tau_u is not None else ex.speed_d
        tau_r = self.heading_ctl.control(psi_ref, seen, self._last, h, t if timed else None)
        tau_u = self.surge_ctl.control(speed_ref, seen, self._last, h, t if timed else None)
        tau_r = tau_r if ex.tau_r is None else ex.tau_r
        tau_u = tau_u if ex.tau_u is None else ex.tau_u
        valid = self._finite(nav, tau_u, tau_r)
        run = self.active is True and valid and not ex.done
        mix = self.mixer.mix(tau_u if run else 0.0, tau_r if run else 0.0)
        self._last = self.thrust_lag.applied(mix, h)
        return PilotOutput(
            ThrusterCommand(mix.rpm_port, mix.rpm_stbd),
            tau_u,
            tau_r,
            mix,
            ex,
            self.heading_ctl.info,
            self.surge_ctl.info,
            run,
        )

    def _loiter_step(self, nav: NavState, t: float) -> PilotOutput:
        """Station keeping: the controllers run only while approaching the point; drifting, the
        thrusters are off and the controllers are engaged afresh at the next approach."""
        h = self.h
        timed = self._timed
        now = predict_nav(nav, t, self._pred_max, self.lanes) if timed else nav
        g = self.station.step(now.x_m, now.y_m, now.psi_rad, now.u_ms)
        if g.started:
            self._engage(nav)
        if not g.approach:
            mix = _zero_mix(self.mixer, 0.0)
            self._last = self.thrust_lag.applied(mix, h)
            return PilotOutput(
                ThrusterCommand(mix.rpm_port, mix.rpm_stbd),
                0.0,
                0.0,
                mix,
                g,
                self.heading_ctl.info,
                self.surge_ctl.info,
                False,
            )
        seen = nav if timed and self.controller == "ds-adrc" else now
        tau_r = self.heading_ctl.control(g.psi_d, seen, self._last, h, t if timed else None)
        tau_u = self.surge_ctl.control(g.speed_d, seen, self._last, h, t if timed else None)
        valid = self._finite(nav, tau_u, tau_r)
        run = self.active is True and valid
        mix = self.mixer.mix(tau_u if run else 0.0, tau_r if run else 0.0, LOITER_REVERSE_MAX)
        self._last = self.thrust_lag.applied(mix, h)
        return PilotOutput(
            ThrusterCommand(mix.rpm_port, mix.rpm_stbd),
            tau_u,
            tau_r,
            mix,
            g,
            self.heading_ctl.info,
            self.surge_ctl.info,
            run,
        )
