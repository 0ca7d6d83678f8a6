"""The depth loop: the paper's DS-ADRC structure in heave, and a PID peer (DEPTH_CTRL).

The vertical plane is designed apart from the horizontal one, the same way (docs/method.md,
"Depth"). In heave, z_dot = w and w_dot = f + b0 tau_z (NED: depth z and heave rate w positive
down, tau_z the vertical thruster's force, N, positive down), f the total disturbance: net
buoyancy, damping, whatever the model misses. The law is the heading's, with depth for heading:

- TD (eq. 12-13) on the depth command: v1 the shaped depth, v2 its rate, |dv2/dt| <= ADZ_TD_R
  and -DEPTH_SPD_UP <= v2 <= DEPTH_SPD_DN, so a step in the target becomes a dive or a climb at
  the allowed vertical speeds;
- third-order ESO (eq. 14) on the measured depth: z1 ~ z, z2 ~ w, z3 ~ f; the pressure sensor
  measures no rate, so the law's w is the observer's z2 (carried to the control instant);
- two surfaces: s1 = z - v1, alpha_bar = v2 - k1 s1 through the first-order filter tau
  (alpha), s2 = w - alpha, u0 = d(alpha)/dt - k2 s2, tau_z = (u0 - z3) / b0.

Anti-windup: the observer is fed the force the thruster was allowed (``applied``), not the one
asked for. Timed use (NAV_PRED = 1): each depth sample is taken once at its measurement time, as
the heading's (core.control.ds_adrc). A depth older than ``stale_s`` (FS_DEPTH_TOUT) gives no
thrust at all: the vehicle never pushes down on a depth it no longer measures.

One vehicle (floats) or lanes ((N,) arrays; a batch's compiled kernels are the heading
observer's and the TD's, core.lanes.backend).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.config import Params
from autopilot.core.control.controller import ControllerInfo
from autopilot.core.control.ds_adrc import _take_sample
from autopilot.core.control.eso import HeadingESO, _span, predict_chain
from autopilot.core.control.input_history import InputHistory
from autopilot.core.control.pid import _integrate
from autopilot.core.control.td import TrackingDifferentiator
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import Value, all_finite, all_true, clip, isfinite, keep_good, on_lanes, where
from autopilot.core.model import thruster_law


@dataclass(slots=True)
class DepthSample:
    """The depth measured (m, down) at ``t_s`` (s, our clock); ``ok`` False: none is measured."""

    depth_m: Value
    t_s: Value
    ok: Value = True


@dataclass(slots=True)
class Applied:
    """What the vertical thruster was allowed to give the step before: force (N, down), limit flags."""

    tau_z_n: Value = 0.0
    hi: Value = False  # the request was cut from above (more down-force asked than there is)
    lo: Value = False


class DsAdrcDepth:
    """``control(target, sample, applied, h, t) -> tau_z`` (N, down)."""

    def __init__(self, params: Params, lanes: LaneBackend = REFERENCE):
        self.td = TrackingDifferentiator(
            params["ADZ_TD_R"],
            params["ADZ_TD_H"],
            rate_max=params["DEPTH_SPD_DN"],
            rate_min=-params["DEPTH_SPD_UP"],
            lanes=lanes,
        )
        self.eso = HeadingESO(
            params["ADZ_BETA1"],
            params["ADZ_BETA2"],
            params["ADZ_BETA3"],
            params["ADZ_B0"],
            params["ADZ_DELTA"],
            int(params["ADZ_ESO_SUB"]),
            lanes=lanes,
            angular=False,
        )
        self.b0 = params["ADZ_B0"]
        self.k1, self.k2, self.tau = params["ADZ_K1"], params["ADZ_K2"], params["ADZ_TAU"]
        self.timed = params["NAV_PRED"] >= 1
        self.max_pred = params["NAV_PRED_MAX"]
        self.inputs = InputHistory()
        self.t_prev: float | None = None
        self.alpha: Value = 0.0
        self.info = ControllerInfo()
        self._carry: tuple | None = None  # lanes: the last step's prediction (control_lanes)

    def engage(self, sample: DepthSample, w: Value = 0.0) -> None:
        """Bumpless: the reference starts at the measured depth, at rest (or at heave rate ``w``)."""
        self._carry = None
        z = sample.depth_m
        self.td.reset(z, w)
        self.eso.reset(z, w, 0.0 * z, sample.t_s)
        self.alpha = w
        self.inputs.clear(0.0 * z)
        self.t_prev = None

    def engage_where(self, mask, sample: DepthSample) -> None:
        """Lanes: those in ``mask`` engaged afresh, as :meth:`engage`; the others untouched (the
        inputs they applied stay in the history: an engaged lane's were 0, as after a clear)."""
        z, td, eso = sample.depth_m, self.td, self.eso
        self._carry = None
        td.v1, td.v2 = where(mask, z, td.v1), where(mask, 0.0, td.v2)
        eso.z1, eso.z2, eso.z3 = where(mask, z, eso.z1), where(mask, 0.0, eso.z2), where(mask, 0.0, eso.z3)
        eso.y_prev, eso.t_obs = where(mask, z, eso.y_prev), where(mask, sample.t_s, eso.t_obs)
        self.alpha = where(mask, 0.0, self.alpha)

    def control(self, target: Value, sample: DepthSample, applied: Applied, h: float, t: float | None) -> Value:
        z, t_meas = sample.depth_m, sample.t_s
        td, eso = self.td, self.eso
        ok = all_finite(target, z, applied.tau_z_n, lanes=eso.lanes)
        old = (td.v1, td.v2, eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs, self.alpha)
        v1, v2 = td.step(target, h)
        if self.timed and t is not None:
            lost = _take_sample(self, z, applied.tau_z_n, ok, h, t, t_meas, sample.ok)
            z_p, w_p = predict_chain(eso.z1, eso.z2, eso.z3, self.b0, eso.t_obs, t, self.inputs, eso.lanes)
            z_now, w = (z_p, w_p) if lost is False else (where(lost, eso.z1, z_p), where(lost, eso.z2, w_p))
        else:
            eso.update(z, applied.tau_z_n, h)
            z_now, w = z, eso.z2
        decay = math.exp(-h / self.tau)
        if eso.lanes.heading_law is not None and on_lanes(z_now):  # lanes, compiled: the heading's law unwrapped
            s1, s2, u0, out, alpha_new, ok = eso.lanes.heading_law(
                z_now, w, v1, v2, self.alpha, eso.z3, ok, self.k1, self.k2, self.tau, self.b0, decay, False
            )
        else:
            s1 = z_now - v1
            alpha_bar = v2 - self.k1 * s1
            alpha_dot = (alpha_bar - self.alpha) / self.tau
            s2 = w - self.alpha
            u0 = alpha_dot - self.k2 * s2
            out = (u0 - eso.z3) / self.b0
            alpha_new = alpha_bar + (self.alpha - alpha_bar) * decay
            ok = ok & isfinite(out)
        td.v1, td.v2, eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs, self.alpha = keep_good(
            ok, (td.v1, td.v2, eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs, alpha_new), old
        )
        out = out if all_true(ok) else where(ok, out, 0.0)
        self._inform(target, s1, s2, u0, out, ok)
        return out

    def _inform(self, target, s1, s2, u0, out, ok) -> None:
        td, eso, i = self.td, self.eso, self.info
        i.ref, i.v1, i.v2, i.s1, i.alpha, i.s2 = target, td.v1, td.v2, s1, self.alpha, s2
        i.z1, i.z2, i.z3, i.disturbance, i.u0, i.out, i.valid = eso.z1, eso.z2, eso.z3, eso.z3, u0, out, ok

    def control_lanes(self, target, sample: DepthSample, applied: Applied, h: float, t: float, run, law) -> tuple:
        """DepthLoop.step_lanes's control: :meth:`control` where ``run``, 0 elsewhere, through the
        thruster's ``law`` (VerticalThrusterLaw); (tau_z asked, rpm, Applied). Timed, with the
        backend's ``depth_step``: everything after the observer took its sample in one kernel
        (the TD, the prediction, the law, the thruster's), the same numbers."""
        td, eso = self.td, self.eso
        if eso.lanes.depth_step is None or not self.timed:
            return _thrust_where(law, run, self.control(target, sample, applied, h, t))
        z = sample.depth_m
        ok = all_finite(target, z, applied.tau_z_n, lanes=eso.lanes)
        old = (eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs)
        lost = _take_sample(self, z, applied.tau_z_n, ok, h, t, sample.t_s, sample.ok)
        # Between samples the prediction from the observer's sample to t is the last step's carried
        # over the one input since (each lane's pieces in the same order: the same numbers); the
        # observer's arrays are replaced, never changed in place, so holding them tells whether it moved.
        key, c = (eso.z1, eso.z2, eso.z3, eso.t_obs), self._carry
        carried = c is not None and all(a is k for a, k in zip(c[0], key)) and self.inputs.last_start == c[1] < t
        x1, x2, t_from = (c[2], c[3], c[1]) if carried else (eso.z1, eso.z2, eso.t_obs)
        f, b = eso.lanes.depth_step(
            target, td.v1, td.v2, td.r, td.h0, h, td.rate_min, td.rate_max, eso.z1, eso.z2, eso.z3, x1, x2,
            self.b0, t_from, t, self.inputs.segments(*_span(t_from, t)), lost,
            self.alpha, self.k1, self.k2, self.tau, math.exp(-h / self.tau), ok, run, law.max_n, law.k,
        )  # fmt: skip
        td.v1, td.v2, self.alpha = f[0], f[1], f[2]
        ok = b[0]
        self._carry = (key, t, f[10], f[11])
        if not all_true(ok):  # the observer's sample undone where the law's input or output was not finite
            eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs = keep_good(
                ok, (eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs), old
            )
            self._carry = None
        self._inform(target, f[3], f[4], f[5], f[6], ok)
        return f[7], f[9], Applied(f[8], b[1], b[2])


class PidDepth:
    """ArduSub's shape (AC_PosControl's z axis): the depth error times PIDZ_POS_P is a heave
    rate, limited to the descent and ascent speeds; a rate PI (the integrator holds the net
    buoyancy) gives the force, its integrator held where the thruster is at a limit. The rate is
    the depth samples differenced, low-passed over PIDZ_VEL_TAU. The target is ramped at the
    same speeds as the DS-ADRC's TD, so both see the same reference."""

    def __init__(self, params: Params):
        self.kp_pos = params["PIDZ_POS_P"]
        self.kp, self.ki, self.imax = params["PIDZ_VEL_P"], params["PIDZ_VEL_I"], params["PIDZ_IMAX"]
        self.w_tau = params["PIDZ_VEL_TAU"]
        self.down, self.up = params["DEPTH_SPD_DN"], params["DEPTH_SPD_UP"]
        self.ref: Value = 0.0
        self.i_term: Value = 0.0
        self.w: Value = 0.0
        self._last: tuple[Value, Value] | None = None  # (depth, its time) of the last sample taken
        self.info = ControllerInfo()

    def engage(self, sample: DepthSample, w: Value = 0.0) -> None:
        self.ref = sample.depth_m
        self.i_term = 0.0 * sample.depth_m
        self.w = w
        self._last = (sample.depth_m, sample.t_s)

    def engage_where(self, mask, sample: DepthSample) -> None:
        """Lanes: those in ``mask`` engaged afresh, as :meth:`engage`; the others untouched."""
        z, ts = sample.depth_m, sample.t_s
        self.ref, self.i_term, self.w = (
            where(mask, z, self.ref),
            where(mask, 0.0, self.i_term),
            where(mask, 0.0, self.w),
        )
        z0, t0 = self._last if self._last is not None else (z, ts)
        self._last = (where(mask, z, z0), where(mask, ts, t0))

    def control(self, target: Value, sample: DepthSample, applied: Applied, h: float, t: float | None) -> Value:
        z, ts = sample.depth_m, sample.t_s
        ok = all_finite(target, z, ts) & sample.ok
        self.ref = where(ok, self.ref + clip(target - self.ref, -self.up * h, self.down * h), self.ref)
        z0, t0 = self._last if self._last is not None else (z, ts)
        dt = ts - t0
        new = ok & (dt > 1e-9)
        w_raw = where(new, (z - z0) / where(new, dt, 1.0), self.w)
        gain = where(new, 1.0 - math.e ** (-where(new, dt, 0.0) / self.w_tau) if self.w_tau > 0 else 1.0, 0.0)
        self.w = where(ok, self.w + gain * (w_raw - self.w), self.w)
        self._last = (where(new, z, z0), where(new, ts, t0))
        err = self.ref - z
        w_ref = clip(self.kp_pos * err, -self.up, self.down)
        e_w = w_ref - self.w
        i_new = _integrate(self.i_term, self.ki * e_w * h, self.imax, applied.hi, applied.lo)
        out = self.kp * e_w + i_new
        self.i_term = where(ok, i_new, self.i_term)
        out = where(ok, out, 0.0)
        i = self.info
        i.ref, i.v1, i.s1, i.alpha, i.s2, i.z2, i.out, i.valid = target, self.ref, -err, w_ref, -e_w, self.w, out, ok
        return out

    def control_lanes(self, target, sample: DepthSample, applied: Applied, h: float, t: float, run, law) -> tuple:
        """As DsAdrcDepth.control_lanes."""
        return _thrust_where(law, run, self.control(target, sample, applied, h, t))


def _thrust_where(law, run, out) -> tuple:
    """(tau_z, rpm, Applied): the law's output ``out`` (N, down) where ``run``, 0 elsewhere, through
    the thruster's ``law``."""
    tau = where(run, out, 0.0)
    rpm, applied = law.command(tau)
    return tau, rpm, applied


@dataclass(slots=True)
class DepthOutput:
    rpm: Value  # the vertical thruster's command (rpm, positive pushes down)
    tau_z_cmd: Value  # the force the controller asked for (N, down)
    applied: Applied  # what the thruster is commanded to give and its limit flags
    info: ControllerInfo
    active: Value  # the loop holds a depth this step (False: zero thrust)


def fresh(sample: DepthSample | None, now: float, stale_s: float) -> bool:
    """A depth measured, and within ``stale_s`` (FS_DEPTH_TOUT) of ``now``. One vehicle."""
    return sample is not None and bool(sample.ok) and math.isfinite(sample.depth_m) and now - sample.t_s <= stale_s


class VerticalThrusterLaw:
    """Force (N, down) to the vertical thruster's RPM (core.model.thruster_law: T = k n|n|),
    |T| <= THR_V_MAX_N."""

    def __init__(self, params: Params):
        self.max_n = params["THR_V_MAX_N"]
        self.k = self.max_n / params["THR_V_MAX_RPM"] ** 2

    def command(self, tau_z: Value) -> tuple[Value, Applied]:
        f = clip(tau_z, -self.max_n, self.max_n)
        return thruster_law.rpm_for(self.k, 1.0, f), Applied(f, tau_z > f, tau_z < f)


class DepthLoop:
    """The depth channel's control step: a target and a depth sample in, the vertical thruster's
    RPM out. ``step(None, ...)`` (no depth held: a surface vehicle, disarmed) commands 0."""

    def __init__(self, params: Params, lanes: LaneBackend = REFERENCE):
        """``lanes``: how a batch runs its lane code (core.lanes.backend; one vehicle: the reference)."""
        self.lanes = lanes
        self.set_params(params)

    def set_params(self, params: Params) -> None:
        self.params = params
        self.stale_s = params["FS_DEPTH_TOUT"]
        self.kind = params.choice("DEPTH_CTRL")
        self.ctl = DsAdrcDepth(params, self.lanes) if self.kind == "ds-adrc" else PidDepth(params)
        self.thruster = VerticalThrusterLaw(params)
        self.engaged = False
        self.last = Applied()

    def engage(self, sample: DepthSample) -> None:
        self.ctl.engage(sample)
        self.last = Applied()
        self.engaged = True

    def disengage(self) -> None:
        self.engaged = False

    def step(
        self, target_m: Value | None, sample: DepthSample, t: float, h: float, extra_n: float = 0.0
    ) -> DepthOutput:
        """``extra_n``: a force (N, down) added to the law's before the thruster's limit; the
        observer is told the sum, as every force that acted."""
        if target_m is None or not fresh(sample, t, self.stale_s):
            self.engaged = False  # engaged afresh, from the depth measured, when there is one again
            self.last = Applied()
            return DepthOutput(0.0, 0.0, self.last, self.ctl.info, False)
        if not self.engaged:
            self.engage(sample)
        tau = self.ctl.control(target_m, sample, self.last, h, t) + extra_n
        rpm, applied = self.thruster.command(tau)
        self.last = applied
        return DepthOutput(rpm, tau, applied, self.ctl.info, True)

    def step_lanes(self, target_m: np.ndarray, sample: DepthSample, t: float, h: float, run) -> DepthOutput:
        """N vehicles at once, the sample's time common to all (one sensor schedule): the loop
        holds ``target_m`` where ``run`` ((N,), or True for all) is True; elsewhere it commands 0 and the lane is
        engaged afresh, from its depth measured, at its next running step (as :meth:`step`).
        The caller keeps the samples fresh (a simulator's sensor does not fail)."""
        if not self.engaged:
            self.engage(sample)
            self._on = True
        on = self._on  # (True: every lane ran the step before, as ``run`` True: every lane runs)
        newly = False if on is True else ~on if run is True else run & ~on
        if newly is not False and newly.any():
            self.ctl.engage_where(newly, sample)
        self._on = run
        tau, rpm, applied = self.ctl.control_lanes(target_m, sample, self.last, h, t, run, self.thruster)
        self.last = applied
        return DepthOutput(rpm, tau, applied, self.ctl.info, run)
