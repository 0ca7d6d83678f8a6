"""Model-based dynamic surface control: the paper's baseline (section 5), as docs/method.md reads it.

The same TD references and two-surface DSC as DS-ADRC, but the model's nominal dynamics
f(.) are cancelled instead of an ESO estimate: tau_r = (u10 - f1_nominal)/b1_nominal and
tau_u = (u20 - f2_nominal)/b2_nominal, with f and b from eq. 1-2 at the nominal Table 1
coefficients. A model-based design takes the current as known: with DSC_KNOW_CUR = 1 (the
default, what the paper's simulation must have done for DSC to converge in case 1) f is
evaluated at the water-relative velocities from the nav state's current; with 0 it assumes
still water. The external moment is never known. No integral action: what the model misses
stays as error.

The paper gives two gain sets (k11, tau, k12, k21): 0.8, 0.1, 1, 1 with current only, and
0.5, 0.4, 1, 2 with the extra disturbance; the scenario files select them.
"""

from __future__ import annotations

import math

from autopilot.config import Params
from autopilot.core.control.controller import ControllerInfo
from autopilot.core.control.td import TrackingDifferentiator
from autopilot.core.geometry.angles import ne_to_body, wrap_pi
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import Value, all_finite, isfinite, keep_good, where
from autopilot.core.model.hull import Hull, accelerations  # the hull's own equations, at nominal coefficients
from autopilot.core.model.mixer import MixerOutput
from autopilot.types import NavState


class DscHeading:
    """``step(psi_ref, psi, r, u, v, applied, h) -> tau_r`` (N m)."""

    def __init__(self, params: Params, hull: Hull, lanes: LaneBackend = REFERENCE):
        self.lanes = lanes
        self.td = TrackingDifferentiator(params["ADH_TD_R"], params["ADH_TD_H"], angular=True, lanes=lanes)
        self.k1, self.k2, self.tau = params["DSC_K11"], params["DSC_K12"], params["DSC_TAU"]
        self.hull = hull
        self.b = hull.b_yaw
        self.knows_current = params["DSC_KNOW_CUR"] >= 0.5
        self.alpha: Value = 0.0
        self.info = ControllerInfo()

    def reset(self, psi: Value, r: Value) -> None:
        self.td.reset(psi, r)
        self.alpha = r

    def step(
        self, psi_ref: Value, psi: Value, r: Value, u: Value, v: Value, cur_n: Value, cur_e: Value, h: float
    ) -> Value:
        """u, v: over-ground body velocity (m/s); cur_n, cur_e: the current (m/s, NED)."""
        ok = all_finite(psi_ref, psi, r, u, v, lanes=self.lanes)
        u_c = v_c = 0.0
        if self.knows_current:
            u_c, v_c = ne_to_body(cur_n, cur_e, psi)
        old = (self.td.v1, self.td.v2)
        v1, v2 = self.td.step(psi_ref, h)
        s1 = wrap_pi(psi - v1)
        alpha_bar = v2 - self.k1 * s1
        alpha_dot = (alpha_bar - self.alpha) / self.tau
        s2 = r - self.alpha
        u0 = alpha_dot - self.k2 * s2
        f1 = accelerations(self.hull, u - u_c, v - v_c, r, 0.0, 0.0, u_c)[2]
        out = (u0 - f1) / self.b
        alpha_new = alpha_bar + (self.alpha - alpha_bar) * math.exp(-h / self.tau)
        ok = ok & isfinite(out)
        self.td.v1, self.td.v2, alpha_new = keep_good(ok, (self.td.v1, self.td.v2, alpha_new), (*old, self.alpha))
        out = where(ok, out, 0.0)
        self.alpha = alpha_new
        i = self.info
        i.ref, i.v1, i.v2, i.s1, i.s2, i.alpha, i.z3, i.disturbance, i.u0, i.out, i.valid = (
            psi_ref,
            self.td.v1,
            self.td.v2,
            s1,
            s2,
            self.alpha,
            0.0 * s1,
            0.0 * s1,
            u0,
            out,
            ok,
        )
        return out

    def engage(self, nav: NavState) -> None:
        self.reset(nav.psi_rad, nav.r_rads)

    def control(self, ref: Value, nav: NavState, applied: MixerOutput, h: float, t: float | None) -> Value:
        return self.step(ref, nav.psi_rad, nav.r_rads, nav.u_ms, nav.v_ms, nav.current_n_ms, nav.current_e_ms, h)


class DscSurge:
    """``step(speed_ref, u, h) -> tau_u`` (N)."""

    def __init__(self, params: Params, hull: Hull, lanes: LaneBackend = REFERENCE):
        self.lanes = lanes
        self.td = TrackingDifferentiator(params["ADS_TD_R"], params["ADS_TD_H"], lanes=lanes)
        self.k1 = params["DSC_K21"]
        self.hull = hull
        self.b = hull.b_surge
        self.knows_current = params["DSC_KNOW_CUR"] >= 0.5
        self.info = ControllerInfo()

    def reset(self, u: Value) -> None:
        self.td.reset(u, 0.0 * u)

    def step(self, speed_ref: Value, u: Value, psi: Value, cur_n: Value, cur_e: Value, r: Value, h: float) -> Value:
        """u: over-ground surge (m/s); the current (m/s, NED) turns with the hull: du_c/dt = r v_c."""
        ok = all_finite(speed_ref, u, lanes=self.lanes)
        u_r, du_c = u, 0.0
        if self.knows_current:
            u_c, v_c = ne_to_body(cur_n, cur_e, psi)
            u_r = u - u_c
            du_c = r * v_c
        old = (self.td.v1, self.td.v2)
        v1, v2 = self.td.step(speed_ref, h)
        s1 = u - v1
        u0 = v2 - self.k1 * s1
        hull = self.hull
        f2 = du_c - (hull.X_u + hull.X_uu * abs(u_r)) * u_r / hull.m11  # d(u)/dt = d(u_r)/dt + d(u_c)/dt
        out = (u0 - f2) / self.b
        ok = ok & isfinite(out)
        self.td.v1, self.td.v2 = keep_good(ok, (self.td.v1, self.td.v2), old)
        out = where(ok, out, 0.0)
        i = self.info
        i.ref, i.v1, i.v2, i.s1, i.u0, i.out, i.valid = speed_ref, self.td.v1, self.td.v2, s1, u0, out, ok
        return out

    def engage(self, nav: NavState) -> None:
        self.reset(nav.u_ms)

    def control(self, ref: Value, nav: NavState, applied: MixerOutput, h: float, t: float | None) -> Value:
        return self.step(ref, nav.u_ms, nav.psi_rad, nav.current_n_ms, nav.current_e_ms, nav.r_rads, h)
