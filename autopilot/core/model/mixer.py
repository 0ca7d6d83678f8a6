"""Skid-steer mixer: (tau_u, tau_r) -> port/starboard thrust -> RPM, yaw first.

Geometry (docs/method.md): tau_u = T_port + T_stbd, tau_r = arm (T_port - T_stbd), so positive
tau_r (more port thrust) turns to starboard. Each thruster gives |T| <= T_max at n_max rpm with
T = k n |n|, k = T_max / n_max^2.

When the request does not fit, steering wins, as in ArduPilot's skid-steer mixer
(AP_MotorsUGV::output_skid_steering, which scales throttle down to keep the steering): tau_r
is first limited to what the pair can give at zero surge (2 arm T_max); the surge force is
then limited to what is left, |tau_u| <= 2 T_max - |tau_r|/arm. The force and moment really
produced and the saturation flags go back to the controllers (anti-windup).

``reverse_max`` < 1 (a share of T_max; station keeping asks for a small one) bounds the astern
thrust of each thruster to reverse_max T_max and lets surge win instead: tau_u is limited to
[-2 reverse_max T_max, 2 T_max] first, then tau_r to what is left at that surge,
arm min(2 T_max - tau_u, tau_u + 2 reverse_max T_max). At rest the vehicle then pivots
gently (both thrusters within reverse_max T_max of zero) instead of being pushed ahead by a
turn it asked for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.config import Params
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import Value, all_finite, clip, minimum, on_lanes, where
from autopilot.core.model import thruster_law


@dataclass(slots=True)
class MixerOutput:
    rpm_port: Value
    rpm_stbd: Value
    thrust_port_n: Value
    thrust_stbd_n: Value
    tau_u_n: Value  # surge force the thrusters are commanded to give (N)
    tau_r_nm: Value  # yaw moment the thrusters are commanded to give (N m)
    surge_hi: Value  # the surge request was cut from above
    surge_lo: Value  # ... from below
    yaw_hi: Value
    yaw_lo: Value

    @property
    def saturated(self) -> Value:
        return self.surge_hi | self.surge_lo | self.yaw_hi | self.yaw_lo


class Mixer:
    def __init__(self, params: Params, lanes: LaneBackend = REFERENCE):
        self.lanes = lanes
        self.arm_m = params["MIX_ARM"]
        self.max_thrust_n = params["THR_MAX_N"]
        self.max_rpm = params["THR_MAX_RPM"]
        self.k = self.max_thrust_n / self.max_rpm**2  # N/rpm^2
        self.astern = params["THR_ASTERN"]  # thrust astern over ahead at the same RPM (1: symmetric; or one a lane)
        # the symmetric curve's shortcut: steering first with astern as strong is the general
        # case's arithmetic with tmin = -T_max, to the last bit (lanes of both kinds mix alike)
        self._symmetric = type(self.astern) is not np.ndarray and self.astern == 1.0

    def thrust_n(self, rpm: Value) -> Value:
        """The thrust (N) a thruster commanded to ``rpm`` gives: k n |n| ahead, THR_ASTERN of it
        astern (the inverse of the RPM below)."""
        return thruster_law.thrust_n(self.k, self.astern, rpm)

    def rpm(self, thrust_n: Value) -> Value:
        """The RPM that gives ``thrust_n`` (N): the inverse of :meth:`thrust_n`."""
        return thruster_law.rpm_for(self.k, self.astern, thrust_n)

    def forces(self, rpm_port: float, rpm_stbd: float) -> tuple[float, float]:
        """(tau_u N, tau_r N m) two thrusters turning at these RPM give: the inverse of :meth:`mix`'s sum."""
        tp, ts = self.thrust_n(rpm_port), self.thrust_n(rpm_stbd)
        return tp + ts, self.arm_m * (tp - ts)

    @property
    def max_moment_nm(self) -> float:
        """The largest yaw moment (N m): one thruster full ahead, the other full astern."""
        return self.arm_m * (1.0 + self.astern) * self.max_thrust_n

    def mix(self, tau_u: Value, tau_r: Value, reverse_max: float = 1.0) -> MixerOutput:
        if type(tau_u) is float and not self._symmetric and type(self.astern) is np.ndarray:
            tau_u, tau_r = tau_u + 0.0 * self.astern, tau_r + 0.0 * self.astern  # one request, curves a lane
        if self.lanes.mix is not None and on_lanes(tau_u):  # lanes, compiled
            return MixerOutput(
                *self.lanes.mix(tau_u, tau_r, self.arm_m, self.max_thrust_n, self.k, reverse_max, self.astern)
            )
        if type(tau_u) is float and type(tau_r) is float and reverse_max == 1.0 and self._symmetric:
            return self._mix_one(tau_u, tau_r)
        ok = all_finite(tau_u, tau_r, lanes=self.lanes)
        tau_u = where(ok, tau_u, 0.0)
        tau_r = where(ok, tau_r, 0.0)
        arm, tmax = self.arm_m, self.max_thrust_n
        tmin = -reverse_max * self.astern * tmax
        if reverse_max >= 1.0 and self._symmetric:  # steering first
            mmax = 2.0 * arm * tmax
            tr = clip(tau_r, -mmax, mmax)
            umax = 2.0 * tmax - abs(tr) / arm
            tu = clip(tau_u, -umax, umax)
        elif reverse_max >= 1.0:  # steering first, astern weaker: the moment within what both ends give
            mmax = arm * (tmax - tmin)
            tr = clip(tau_r, -mmax, mmax)
            d = abs(tr) / arm  # |T_port - T_stbd|
            tu = clip(tau_u, 2.0 * tmin + d, 2.0 * tmax - d)
        else:  # surge first, astern thrust bounded
            tu = clip(tau_u, 2.0 * tmin, 2.0 * tmax)
            mmax = arm * minimum(2.0 * tmax - tu, tu - 2.0 * tmin)
            tr = clip(tau_r, -mmax, mmax)
        tp = 0.5 * tu + 0.5 * tr / arm
        ts = 0.5 * tu - 0.5 * tr / arm
        # rounding can leave T a hair outside [tmin, T_max] at a corner
        tp = clip(tp, tmin, tmax)
        ts = clip(ts, tmin, tmax)
        return MixerOutput(
            rpm_port=self.rpm(tp),
            rpm_stbd=self.rpm(ts),
            thrust_port_n=tp,
            thrust_stbd_n=ts,
            tau_u_n=tp + ts,
            tau_r_nm=arm * (tp - ts),
            surge_hi=tau_u > tu,
            surge_lo=tau_u < tu,
            yaw_hi=tau_r > tr,
            yaw_lo=tau_r < tr,
        )

    def _mix_one(self, tau_u: float, tau_r: float) -> MixerOutput:
        """:meth:`mix` of one vehicle, steering first, astern as strong: its arithmetic without calls."""
        if not (math.isfinite(tau_u) and math.isfinite(tau_r)):
            tau_u = tau_r = 0.0
        arm, tmax = self.arm_m, self.max_thrust_n
        tmin = -1.0 * self.astern * tmax
        mmax = 2.0 * arm * tmax
        tr = -mmax if tau_r < -mmax else mmax if tau_r > mmax else tau_r
        umax = 2.0 * tmax - abs(tr) / arm
        tu = -umax if tau_u < -umax else umax if tau_u > umax else tau_u
        tp = 0.5 * tu + 0.5 * tr / arm
        ts = 0.5 * tu - 0.5 * tr / arm
        tp = tmin if tp < tmin else tmax if tp > tmax else tp
        ts = tmin if ts < tmin else tmax if ts > tmax else ts
        k = self.k
        rpm_port = ((tp > 0.0) - (tp < 0.0) + 0.0) * math.sqrt(abs(tp) / k)
        rpm_stbd = ((ts > 0.0) - (ts < 0.0) + 0.0) * math.sqrt(abs(ts) / k)
        return MixerOutput(
            rpm_port, rpm_stbd, tp, ts, tp + ts, arm * (tp - ts), tau_u > tu, tau_u < tu, tau_r > tr, tau_r < tr
        )
