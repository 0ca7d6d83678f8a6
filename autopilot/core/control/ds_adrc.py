"""DS-ADRC heading and surge controllers (paper eq. 16-33).

Heading (eq. 32): the TD shapes psi_d into (v11, v12); the third-order ESO estimates the total
disturbance z13; two dynamic surfaces s11 = psi - v11 and s12 = r - alpha11, with alpha11 the
first-order filter (eq. 19, tau11) of the virtual control alpha_bar = v12 - k11 s11, give
u10 = d(alpha11)/dt - k12 s12 and the moment u1 = (u10 - z13)/b10 (eq. 31, second form).

Surge (eq. 33, typos read as docs/method.md says): the TD shapes the speed reference into
(v21, v22), the second-order ESO estimates z22, s21 = u - v21, u20 = v22 - k21 s21,
u2 = (u20 - z22)/b20. The regulated speed is surge over ground u (what a DVL or SITL's
ODOMETRY measures); the current's effect lands in the ESO's total disturbance.

Feedback uses the measured psi and r (x11, x12 of eq. 16-20); the ESO supplies z13.
Anti-windup: the ESO is fed the force/moment the mixer actually allowed (``applied``), not the
one asked for, so a saturated actuator never winds the disturbance estimate up.
A non-finite input in a lane gives 0 output there and leaves that lane's state untouched.

Real navigation (``NAV_PRED`` = 1; 0 is the paper's form, every tick's nav taken as new and
current): the ESOs assimilate each sample once, at its measurement time, with the inputs
applied since the previous one (:meth:`HeadingESO.correct`), and the feedback psi, r (u) is
the measurement carried forward to the control instant by the ESO's model -- the estimated
total disturbance plus the inputs already applied (:func:`predict_chain`), at most
``NAV_PRED_MAX`` seconds. So latency and slow samples never enter the observer loop, and a held
sample is not read as a vehicle standing still.

Observers scheduled by their samples (``NAV_SCHED`` = 1, timed use): each controller measures its
channel's sample interval and noise (core.navigation.nav_stats.ChannelStats) and lowers its ESO's bandwidth
where the noise density calls for it (ADH_ESO_WN, ADS_ESO_WN: bandwidth_scale); the heading's
tau11 spans at least ADH_TAU_SMP heading sample intervals. docs/navigation.md has the rule.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.config import Params
from autopilot.core.control.controller import ControllerInfo
from autopilot.core.control.eso import HeadingESO, SurgeESO, any_true, predict_chain
from autopilot.core.control.input_history import InputHistory
from autopilot.core.control.td import TrackingDifferentiator
from autopilot.core.geometry.angles import wrap_pi
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import Value, all_finite, all_true, isfinite, keep_good, maximum, on_lanes, where
from autopilot.core.model.mixer import MixerOutput
from autopilot.core.navigation.nav_stats import ChannelStats, bandwidth_scale
from autopilot.types import NavState

# The noise densities at which ADH_ESO_WN / ADS_ESO_WN give the observers' bandwidth (unit^2 s):
HEADING_NOISE_REF = 1e-5  # rad^2 s: 0.45 deg at 5 Hz, 0.14 deg at 50 Hz
SURGE_NOISE_REF = 1e-4  # (m/s)^2 s: 0.022 m/s at 5 Hz


def _one_if_uniform(scale: Value) -> Value:
    """A lanes' scale that is the same everywhere as one float (the gains then stay the configured ones' type)."""
    if type(scale) is float:
        return scale
    if np.ndim(scale) == 0:
        return float(scale)
    first = float(scale.flat[0]) if scale.size else 1.0
    if scale.size == 1 and first == first:  # (one lane: nothing to compare)
        return first
    return first if bool(np.all(scale == first)) else scale


def _held(x: Value) -> Value:
    return x if type(x) is float else x.copy()


def _schedule(
    ctl, y: Value, t_meas: Value, ok, order: int, noise_ref: float, tau: float = 0.0, tau_samples: float = 0.0
) -> None:
    """NAV_SCHED: the channel's measured interval and noise set the ESO's bandwidth scale and (heading)
    tau11's floor ``tau_samples`` x interval, when a new sample came."""
    eso, stats = ctl.eso, ctl.stats
    if ctl.lanes.channel_schedule is not None and on_lanes(y):  # lanes, compiled
        m = y.shape[0]
        if ctl._scale_lanes is None or ctl._scale_lanes[0].shape != (m,):
            ctl._scale_lanes = (np.ones(m), np.full(m, tau))
        scale, tau_now = ctl._scale_lanes
        if ctl.lanes.channel_schedule(
            stats, y, t_meas, ok, eso.bandwidth, ctl.w_noise, noise_ref, order, tau, tau_samples, scale, tau_now
        ):
            eso.scale = _held(_one_if_uniform(scale))  # (the kernel writes these arrays again next time)
            ctl.tau_now = _held(_one_if_uniform(tau_now))
        return
    if not stats.update(y, t_meas, ok):
        return
    if ctl.w_noise > 0.0:
        eso.scale = _one_if_uniform(bandwidth_scale(stats.density, eso.bandwidth, ctl.w_noise, noise_ref, order))
    dt = stats.interval_s  # (nan until two samples)
    if type(dt) is float:
        ctl.tau_now = max(tau, tau_samples * dt) if dt > 0.0 else tau
    else:
        ctl.tau_now = _one_if_uniform(where(dt > 0.0, maximum(tau, tau_samples * dt), tau))


def _take_sample(ctl, y: Value, applied: Value, ok, h: float, t: float, t_meas: Value, measured: Value = True):
    """For a timed controller (NAV_PRED = 1): record the input that acted since its last step and
    let its ESO take the sample y measured at t_meas (lanes with bad input, or ``measured``
    False, take none). Returns the lanes whose estimate coasts to t instead: no sample for more
    than NAV_PRED_MAX, or none measured."""
    eso, good = ctl.eso, all_true(ok)
    if ctl.t_prev is not None:
        ctl.inputs.record(ctl.t_prev, applied if good else where(ok, applied, 0.0))
    ctl.t_prev = t
    if (
        good
        and measured is True
        and type(t_meas) is float
        # (lanes engaged at different samples observe from different times)
        and (type(eso.t_obs) is float or np.ndim(eso.t_obs) == 0)
        and abs(t_meas - eso.t_obs - h) < 1e-9
        and ctl.inputs.last_start == eso.t_obs
    ):
        eso.update(y, applied, h)  # the sample one tick after the last, the input of that tick:
        eso.t_obs = t_meas  # exactly correct()'s integration, without the bookkeeping
    elif good:
        eso.correct(y, t_meas, ctl.inputs, measured)
    else:
        eso.correct(where(ok, y, eso.y_prev), where(ok, t_meas, eso.t_obs), ctl.inputs, measured)
    late = t - eso.t_obs > ctl.max_pred
    lost = late if measured is True else np.logical_or(np.logical_not(measured), late)
    if any_true(lost):
        eso.coast(t, ctl.inputs, lost)
    return lost


def _usual_tick(ctl, y: float, applied, h: float, t: float | None, t_meas) -> bool:
    """One vehicle, timed (NAV_PRED = 1): whether this tick of controller ``ctl`` is the usual one,
    the one a backend's compiled tick computes (core.lanes.backend): not its first since engaging,
    the sample ``y`` (finite) measured one tick after the last one taken, the input that acted
    (finite) the last one recorded when it was, the sample not older than NAV_PRED_MAX, and at
    most that one piece of input to predict over. Anything else takes the step's own code."""
    if not (ctl.timed and t is not None and ctl.t_prev is not None and type(t_meas) is float):
        return False
    if not (type(applied) is float and math.isfinite(y) and math.isfinite(applied)):
        return False
    eso = ctl.eso
    last = ctl.inputs.last_start_after(ctl.t_prev)
    return (
        type(eso.t_obs) is float
        and abs(t_meas - eso.t_obs - h) < 1e-9
        and last == eso.t_obs
        and not t - t_meas > ctl.max_pred
        and (t_meas >= t or t_meas >= last)
    )


def _tick_common(ctl, noise_ref: float, order: float) -> tuple:
    """The first seventeen of a compiled tick's constants, alike for both controllers: the TD's
    (r, h0, rate_max), the schedule's (NAV_SCHED, the noise bandwidth, the configured bandwidth,
    the noise reference, the observer's order), 2.0 (an exponent the kernel must not see as a
    constant), then ChannelStats.constants()."""
    td = ctl.td
    return (td.r, td.h0, td.rate_max, float(ctl.sched), ctl.w_noise, ctl.eso.bandwidth, noise_ref, order, 2.0) + (
        ctl.stats.constants()
    )


class DsAdrcHeading:
    """Heading DS-ADRC. ``step(psi_ref, psi, r, applied, h) -> tau_r`` (N m)."""

    def __init__(self, params: Params, lanes: LaneBackend = REFERENCE):
        self.lanes = lanes
        self.td = TrackingDifferentiator(
            params["ADH_TD_R"],
            params["ADH_TD_H"],
            angular=True,
            rate_max=math.radians(params["ADH_RATE_MAX"]),
            lanes=lanes,
        )
        self.eso = HeadingESO(
            params["ADH_BETA1"],
            params["ADH_BETA2"],
            params["ADH_BETA3"],
            params["ADH_B0"],
            params["ADH_DELTA"],
            int(params["ADH_ESO_SUB"]),
            lanes,
        )
        self.b0 = params["ADH_B0"]
        self.k1, self.k2, self.tau = params["ADH_K1"], params["ADH_K2"], params["ADH_TAU"]
        self.alpha: Value = 0.0
        self.info = ControllerInfo()
        self.timed = params["NAV_PRED"] >= 1
        self.max_pred = params["NAV_PRED_MAX"]
        self.fb_est = params["ADH_FB_EST"] >= 1
        self.inputs = InputHistory()
        self.t_prev: float | None = None
        self.w_noise = params["ADH_ESO_WN"]
        self.tau_samples = params["ADH_TAU_SMP"]
        self.sched = self.timed and params["NAV_SCHED"] >= 1
        self.stats = ChannelStats(angular=True)  # the heading samples' interval and noise (kept across resets)
        self.tau_now: Value = self.tau  # tau11 at the measured interval
        self._scale_lanes = None  # lanes, compiled: the scale and tau arrays the kernel writes
        self._constants: np.ndarray | None = None  # one vehicle, compiled: _tick_constants

    def reset(self, psi: Value, r: Value, t: Value = 0.0) -> None:
        """Bumpless engagement: references start at the vehicle's heading and rate (measured at t)."""
        self.td.reset(psi, r)
        self.eso.reset(psi, r, 0.0 * psi, t)
        self.alpha = r  # alpha_bar(0) with s11 = 0 and v12 = r: eq. 19's alpha11(0)
        self.inputs.clear(0.0 * psi)
        self.t_prev = None

    def step(
        self,
        psi_ref: Value,
        psi: Value,
        r: Value,
        applied: Value,
        h: float,
        t: float | None = None,
        t_meas: Value | None = None,
    ) -> Value:
        """``applied``: the moment (N m) that acted since the previous step; ``t``: this step's time,
        ``t_meas``: when psi and r were measured (s; used when NAV_PRED = 1)."""
        if (
            self.lanes.heading_tick is not None
            and type(psi) is float
            and type(psi_ref) is float
            and type(r) is float
            and math.isfinite(psi_ref)
            and math.isfinite(r)
            and _usual_tick(self, psi, applied, h, t, t_meas)
        ):
            return self._tick(psi_ref, psi, r, applied, h, t, t_meas)
        ok = all_finite(psi_ref, psi, r, applied, lanes=self.lanes)
        td, eso = self.td, self.eso
        old = (td.v1, td.v2, eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs, self.alpha)
        v1, v2 = td.step(psi_ref, h)
        if self.timed and t is not None:
            if self.sched:
                _schedule(self, psi, t_meas, ok, 3, HEADING_NOISE_REF, self.tau, self.tau_samples)
            lost = _take_sample(self, psi, applied, ok, h, t, t_meas)
            if self.fb_est:  # feedback from the observer's estimate, carried to t
                psi_p, r_p = predict_chain(eso.z1, eso.z2, eso.z3, self.b0, eso.t_obs, t, self.inputs, self.lanes)
                psi_p = wrap_pi(psi_p)
            else:
                psi_p, r_p = predict_chain(psi, r, eso.z3, self.b0, t_meas, t, self.inputs, self.lanes)
            psi, r = (psi_p, r_p) if lost is False else (where(lost, eso.z1, psi_p), where(lost, eso.z2, r_p))
        else:
            eso.update(psi, applied, h)
        tau = self.tau_now
        decay = math.exp(-h / tau) if type(tau) is float else np.exp(-h / tau)
        if self.lanes.heading_law is not None and on_lanes(psi):  # lanes, compiled
            s1, s2, u0, out, alpha_new, ok = self.lanes.heading_law(
                psi, r, v1, v2, self.alpha, eso.z3, ok, self.k1, self.k2, tau, self.b0, decay
            )
        else:
            s1 = wrap_pi(psi - v1)
            alpha_bar = v2 - self.k1 * s1
            alpha_dot = (alpha_bar - self.alpha) / tau
            s2 = r - self.alpha
            u0 = alpha_dot - self.k2 * s2
            out = (u0 - eso.z3) / self.b0
            alpha_new = alpha_bar + (self.alpha - alpha_bar) * decay
            ok = ok & isfinite(out)
        td.v1, td.v2, eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs, alpha_new = keep_good(
            ok, (td.v1, td.v2, eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs, alpha_new), old
        )
        out = out if all_true(ok) else where(ok, out, 0.0)
        self.alpha = alpha_new
        self._inform(psi_ref, s1, s2, u0, out, ok)
        return out

    def _inform(self, psi_ref, s1, s2, u0, out, ok) -> None:
        td, eso, i = self.td, self.eso, self.info
        i.ref, i.v1, i.v2, i.s1, i.s2, i.alpha = psi_ref, td.v1, td.v2, s1, s2, self.alpha
        i.z1, i.z2, i.z3, i.disturbance, i.u0, i.out, i.valid = eso.z1, eso.z2, eso.z3, eso.z3, u0, out, ok

    def _tick_constants(self) -> np.ndarray:
        """What a compiled tick needs of this controller that a step does not change, in the
        kernel's order (sitl.sim.compiled_vehicle): :func:`_tick_common`, then tau11's, the ESO's
        and the law's gains; flags as 0/1. Kept: a change of gains builds a new controller."""
        eso = self.eso
        self._constants = np.array(
            [
                *_tick_common(self, HEADING_NOISE_REF, 3.0),
                *(self.tau, self.tau_samples),
                *(eso.beta1, eso.beta2, eso.beta3, eso.b0, eso.delta, eso.lin5, eso.lin25, eso.substeps),
                *(float(self.fb_est), self.k1, self.k2),
            ],
            float,
        )
        return self._constants

    def _tick(self, psi_ref, psi, r, applied, h, t, t_meas) -> float:
        """:meth:`step`'s usual tick through the backend's compiled ``heading_tick``: the same numbers."""
        td, eso, st = self.td, self.eso, self.stats
        self.inputs.record(self.t_prev, applied)
        self.t_prev = t
        (td.v1, td.v2), stats, new, (out, s1, s2, u0, ok) = self.lanes.heading_tick(
            psi_ref,
            psi,
            r,
            applied,
            t,
            t_meas,
            h,
            td.v1,
            td.v2,
            st.state(),
            eso.scale,
            self.tau_now,
            eso.z1,
            eso.z2,
            eso.z3,
            eso.y_prev,
            eso.t_obs,
            self.alpha,
            self._constants if self._constants is not None else self._tick_constants(),
        )
        st.set_state(stats)
        eso.scale, self.tau_now, eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs, self.alpha = new
        self._inform(psi_ref, s1, s2, u0, out, ok)
        return out

    # -- the controller interface (core.control.Controller) --------------------------------
    def engage(self, nav: NavState) -> None:
        self.reset(nav.psi_rad, nav.r_rads, nav.att_time_s)

    def control(self, ref: Value, nav: NavState, applied: MixerOutput, h: float, t: float | None) -> Value:
        return self.step(ref, nav.psi_rad, nav.r_rads, applied.tau_r_nm, h, t, nav.att_time_s)


HOLD_TAU_S = 10.0


def hold_gain(h: float) -> float:
    """The per-step gain of a first-order low-pass of time constant HOLD_TAU_S at step ``h`` (s)."""
    return 1.0 - math.exp(-h / HOLD_TAU_S)


class DsAdrcSurge:
    """Surge-speed DS-ADRC. ``step(speed_ref, u, applied, h) -> tau_u`` (N)."""

    def __init__(self, params: Params, lanes: LaneBackend = REFERENCE):
        self.lanes = lanes
        self.td = TrackingDifferentiator(params["ADS_TD_R"], params["ADS_TD_H"], lanes=lanes)
        self.eso = SurgeESO(
            params["ADS_BETA1"],
            params["ADS_BETA2"],
            params["ADS_B0"],
            params["ADS_ALPHA"],
            params["ADS_DELTA"],
            int(params["ADS_ESO_SUB"]),
            lanes,
        )
        self.b0 = params["ADS_B0"]
        self.k1 = params["ADS_K1"]
        self.info = ControllerInfo()
        self.timed = params["NAV_PRED"] >= 1
        self.max_pred = params["NAV_PRED_MAX"]
        self.fb_est = params["ADS_FB_EST"] >= 1
        self.inputs = InputHistory()
        self.t_prev: float | None = None
        self.z2_avg: Value | None = None  # the ESO's disturbance low-passed over HOLD_TAU_S: held while coasting
        self.w_noise = params["ADS_ESO_WN"]
        self.sched = self.timed and params["NAV_SCHED"] >= 1 and self.w_noise > 0.0
        self.stats = ChannelStats()  # the speed samples' interval and noise (kept across resets)
        self.tau_now = 0.0  # (no DSC filter here: the schedule's tau output unused)
        self._scale_lanes = None
        self._constants: np.ndarray | None = None  # one vehicle, compiled: _tick_constants
        self._hold = (0.0, 0.0)  # (h, hold_gain(h)), computed once per step size

    def reset(self, u: Value, t: Value = 0.0) -> None:
        self.td.reset(u, 0.0 * u)
        self.eso.reset(u, 0.0 * u, t)
        self.inputs.clear(0.0 * u)
        self.t_prev = None
        self.z2_avg = None

    def step(
        self,
        speed_ref: Value,
        u: Value,
        applied: Value,
        h: float,
        t: float | None = None,
        t_meas: Value | None = None,
        u_ok: Value = True,
    ) -> Value:
        """``applied``: the force (N) that acted since the previous step; ``t``: this step's time,
        ``t_meas``: when u was measured, ``u_ok``: whether it was (DVL bottom lock; NAV_PRED = 1)."""
        if (
            self.lanes.surge_tick is not None
            and type(u) is float
            and u_ok is True
            and type(speed_ref) is float
            and math.isfinite(speed_ref)
            and _usual_tick(self, u, applied, h, t, t_meas)
        ):
            return self._tick(speed_ref, u, applied, h, t, t_meas)
        ok = all_finite(speed_ref, u, applied, lanes=self.lanes)
        td, eso = self.td, self.eso
        old = (td.v1, td.v2, eso.z1, eso.z2, eso.y_prev, eso.t_obs)
        v1, v2 = td.step(speed_ref, h)
        if self.timed and t is not None:
            if self.sched:
                _schedule(self, u, t_meas, ok & u_ok, 2, SURGE_NOISE_REF)
            lost = _take_sample(self, u, applied, ok, h, t, t_meas, u_ok)  # no bottom lock: coast too
            # Coasting (bottom lock lost, or no sample for NAV_PRED_MAX), the ESO keeps its last
            # disturbance estimate -- one noisy sample's -- and that would set the force for as
            # long as the loss lasts. It coasts on the estimate low-passed over HOLD_TAU_S instead:
            # the force, hence the speed through the water, stays what it was on average, which
            # is what dead reckoning assumes; when samples return the ESO goes on from there.
            if self._hold[0] != h:
                self._hold = (h, hold_gain(h))
            avg = eso.z2 if self.z2_avg is None else self.z2_avg
            grown = avg + self._hold[1] * (eso.z2 - avg)
            if lost is False:  # one vehicle, measured: the common case, kept free of where()
                self.z2_avg = grown
            else:
                self.z2_avg = where(lost, avg, grown)
                eso.z2 = where(lost, avg, eso.z2)
            if self.fb_est:
                u_p, _ = predict_chain(eso.z1, None, eso.z2, self.b0, eso.t_obs, t, self.inputs, self.lanes)
            else:
                u_p, _ = predict_chain(u, None, eso.z2, self.b0, t_meas, t, self.inputs, self.lanes)
            u = u_p if lost is False else where(lost, eso.z1, u_p)
        else:
            eso.update(u, applied, h)
        s1 = u - v1
        u0 = v2 - self.k1 * s1
        out = (u0 - eso.z2) / self.b0
        ok = ok & isfinite(out)
        td.v1, td.v2, eso.z1, eso.z2, eso.y_prev, eso.t_obs = keep_good(
            ok, (td.v1, td.v2, eso.z1, eso.z2, eso.y_prev, eso.t_obs), old
        )
        out = out if all_true(ok) else where(ok, out, 0.0)
        self._inform(speed_ref, s1, u0, out, ok)
        return out

    def _inform(self, speed_ref, s1, u0, out, ok) -> None:
        td, eso, i = self.td, self.eso, self.info
        i.ref, i.v1, i.v2, i.s1, i.z1, i.z2, i.disturbance = speed_ref, td.v1, td.v2, s1, eso.z1, eso.z2, eso.z2
        i.u0, i.out, i.valid = u0, out, ok

    def _tick_constants(self) -> np.ndarray:
        """As DsAdrcHeading._tick_constants, the surge's (sitl.sim.compiled_vehicle's order)."""
        eso = self.eso
        self._constants = np.array(
            [
                *_tick_common(self, SURGE_NOISE_REF, 2.0),
                *(eso.beta1, eso.beta2, eso.b0, eso.alpha, eso.delta, eso.lin, eso.substeps),
                *(float(self.fb_est), self.k1),
            ],
            float,
        )
        return self._constants

    def _tick(self, speed_ref, u, applied, h, t, t_meas) -> float:
        """:meth:`step`'s usual tick (_usual_tick, bottom lock) through the backend's compiled
        ``surge_tick``: the same numbers."""
        td, eso, st = self.td, self.eso, self.stats
        self.inputs.record(self.t_prev, applied)
        self.t_prev = t
        if self._hold[0] != h:
            self._hold = (h, hold_gain(h))
        (td.v1, td.v2), stats, new, (out, s1, u0, ok) = self.lanes.surge_tick(
            speed_ref,
            u,
            applied,
            t,
            t_meas,
            h,
            td.v1,
            td.v2,
            st.state(),
            eso.scale,
            self.tau_now,
            eso.z1,
            eso.z2,
            eso.y_prev,
            eso.t_obs,
            self.z2_avg is not None,
            0.0 if self.z2_avg is None else self.z2_avg,
            self._hold[1],
            self._constants if self._constants is not None else self._tick_constants(),
        )
        st.set_state(stats)
        eso.scale, self.tau_now, eso.z1, eso.z2, eso.y_prev, eso.t_obs, self.z2_avg = new
        self._inform(speed_ref, s1, u0, out, ok)
        return out

    # -- the controller interface (core.control.Controller) --------------------------------
    def engage(self, nav: NavState) -> None:
        self.reset(nav.u_ms, nav.t_s)

    def control(self, ref: Value, nav: NavState, applied: MixerOutput, h: float, t: float | None) -> Value:
        return self.step(ref, nav.u_ms, applied.tau_u_n, h, t, nav.t_s, nav.vel_ok)
