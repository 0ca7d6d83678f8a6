"""PID baseline in the shape of ArduPilot Rover's controllers (AR_AttitudeControl).

Heading: the heading error (wrapped) times PID_HDG_P gives a desired turn rate, limited to
PID_RATE_MAX; a turn-rate PID with feed-forward gives the yaw moment. Speed: a speed PID with
feed-forward gives the surge force. Like ArduPilot's ``motor_limit`` handling, an integrator
does not grow in the direction the mixer reports saturated (``limit_hi`` / ``limit_lo``).
"""

from __future__ import annotations

import math

from autopilot.config import Params
from autopilot.core.control.controller import ControllerInfo
from autopilot.core.geometry.angles import wrap_pi
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import Value, all_finite, clip, where
from autopilot.core.model.mixer import MixerOutput
from autopilot.types import NavState


def _integrate(i_term, gain_err_h, imax, limit_hi, limit_lo):
    """Grow the integrator unless that pushes further into a saturated direction."""
    blocked = (limit_hi & (gain_err_h > 0.0)) | (limit_lo & (gain_err_h < 0.0))
    return clip(where(blocked, i_term, i_term + gain_err_h), -imax, imax)


class PidHeading:
    """``step(psi_ref, psi, r, limit_hi, limit_lo, h) -> tau_r`` (N m)."""

    def __init__(self, params: Params, lanes: LaneBackend = REFERENCE):
        self.lanes = lanes
        self.hdg_p = params["PID_HDG_P"]
        self.rate_max = math.radians(params["PID_RATE_MAX"])
        self.ff, self.p, self.i, self.d = (
            params["PID_STR_FF"],
            params["PID_STR_P"],
            params["PID_STR_I"],
            params["PID_STR_D"],
        )
        self.imax = params["PID_STR_IMAX"]
        self.i_term: Value = 0.0
        self.prev_err: Value = 0.0
        self.info = ControllerInfo()

    def reset(self, psi: Value, r: Value) -> None:
        self.i_term = 0.0 * psi
        self.prev_err = 0.0 * psi

    def step(self, psi_ref: Value, psi: Value, r: Value, limit_hi, limit_lo, h: float) -> Value:
        ok = all_finite(psi_ref, psi, r, lanes=self.lanes)
        err_psi = wrap_pi(psi_ref - psi)
        rate_ref = clip(self.hdg_p * err_psi, -self.rate_max, self.rate_max)
        err = rate_ref - r
        i_new = _integrate(self.i_term, self.i * err * h, self.imax, limit_hi, limit_lo)
        out = self.ff * rate_ref + self.p * err + i_new + self.d * (err - self.prev_err) / h
        self.i_term = where(ok, i_new, self.i_term)
        self.prev_err = where(ok, err, self.prev_err)
        out = where(ok, out, 0.0)
        i = self.info  # no TD, observer or virtual acceleration: the errors and the desired turn rate
        i.ref, i.v1, i.s1, i.alpha, i.s2, i.out, i.valid = psi_ref, psi_ref, -err_psi, rate_ref, -err, out, ok
        return out

    def engage(self, nav: NavState) -> None:
        self.reset(nav.psi_rad, nav.r_rads)

    def control(self, ref: Value, nav: NavState, applied: MixerOutput, h: float, t: float | None) -> Value:
        return self.step(ref, nav.psi_rad, nav.r_rads, applied.yaw_hi, applied.yaw_lo, h)


class PidSurge:
    """``step(speed_ref, u, limit_hi, limit_lo, h) -> tau_u`` (N)."""

    def __init__(self, params: Params, lanes: LaneBackend = REFERENCE):
        self.lanes = lanes
        self.ff, self.p, self.i = params["PID_SPD_FF"], params["PID_SPD_P"], params["PID_SPD_I"]
        self.imax = params["PID_SPD_IMAX"]
        self.i_term: Value = 0.0
        self.info = ControllerInfo()

    def reset(self, u: Value) -> None:
        self.i_term = 0.0 * u

    def step(self, speed_ref: Value, u: Value, limit_hi, limit_lo, h: float) -> Value:
        ok = all_finite(speed_ref, u, lanes=self.lanes)
        err = speed_ref - u
        i_new = _integrate(self.i_term, self.i * err * h, self.imax, limit_hi, limit_lo)
        out = self.ff * speed_ref + self.p * err + i_new
        self.i_term = where(ok, i_new, self.i_term)
        out = where(ok, out, 0.0)
        i = self.info
        i.ref, i.v1, i.s1, i.out, i.valid = speed_ref, speed_ref, -err, out, ok
        return out

    def engage(self, nav: NavState) -> None:
        self.reset(nav.u_ms)

    def control(self, ref: Value, nav: NavState, applied: MixerOutput, h: float, t: float | None) -> Value:
        return self.step(ref, nav.u_ms, applied.surge_hi, applied.surge_lo, h)
