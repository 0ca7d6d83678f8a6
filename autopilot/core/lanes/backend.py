"""How a batch of vehicles runs the lane code it spends its time in (and uuv-sim's one vehicle its
usual ticks): an explicit backend.

The core is numpy only: on (N,) arrays its functions are the reference. A :class:`LaneBackend`
is handed to the objects that run lanes (the Pilot, which passes it on to its guidance,
controllers and mixer; ThrusterHealth): a field left None runs the numpy code, a field given
runs that function instead, of the *same arithmetic* (sitl.sim.compiled_pilot builds one with
numba kernels; its tests hold them equal to the reference). :data:`REFERENCE` has every field
None, and is every object's default. One vehicle on floats looks only at the ``*_tick``
fields, which only the fast simulator's one vehicle fills (sitl.sim.compiled_vehicle): the
vehicle flies the reference. Nothing is installed anywhere: two pilots in one process may run
two backends.

The fields (each as the function named, on arrays; times in s). A gain (beta, b0, k, r, tau,
an astern ratio, a bandwidth) may be one float or an (N,) array, one a lane: a batch may fly
several gain sets at once (autopilot.config.LaneParams).

- ``heading_catch_up(z1, z2, z3, y0, slope, t0, end, segments, beta1, beta2, beta3, b0, delta, n)``,
  ``surge_catch_up(z1, z2, y0, slope, t0, end, segments, beta1, beta2, b0, alpha, delta, n)``:
  an ESO's timed correction from t0 to end over ``segments`` (InputHistory.segments), as
  core.control.eso._catch_up; the new estimates.
- ``heading_update(z1, z2, z3, y_prev, psi, u, h, beta1, beta2, beta3, b0, delta, n)``,
  ``surge_update(z1, z2, y_prev, speed, u, h, beta1, beta2, b0, alpha, delta, n)``: an ESO's
  update over one tick, as HeadingESO.update, SurgeESO.update; the new estimates.
- ``predict_chain(x1, x2, accel, b0, t_from, t_to, segments)``: core.control.eso.predict_chain
  with t_from per lane over ``segments`` (InputHistory.segments); (x1, x2), x2 None if given None.
- ``heading_law(psi, r, v1, v2, alpha, z3, ok, k1, k2, tau, b0, decay, angular=True)``: the
  DS-ADRC heading law after its TD and ESO (core.control.ds_adrc.DsAdrcHeading.step; decay =
  exp(-h/tau)); ``angular`` False: the depth's (core.control.depth.DsAdrcDepth, nothing wrapped);
  (s1, s2, u0, out, alpha_new, ok & isfinite(out)).
- ``all_finite(xs)``: core.lanes.elementwise.all_finite of the tuple ``xs``.
- ``cos_sin(x)``: (cos x, sin x) of an (N,) array, core.lanes.elementwise.cos_sin (libm's both:
  a compiled loop pairs them into one sincos call, the same bits at ~0.6 of numpy's two passes).
- ``leg_check(x, y, xk, yk, x0, y0, radius, default_radius, complete, switch_passed)``:
  core.guidance.los.WaypointGuidance.step's leg test; (distance to the waypoint, reached).
- ``los_angle_parts(d, beta_i, atan, delta)``: the LOS law's (eps, clip(eps/Delta), |eps| <= Delta)
  from atan2 of the line of sight; ``los_tail(eps, inside, asin_q, atan_vu, u, beta_i, beta_f,
  beta_f1, a, order, u0, u1, speed_leg, cruise, complete)``: the rest of its step with the asin and
  the sideslip's atan2 given (WaypointGuidance._los_compiled); (alpha, beta, beta_f, beta_f1,
  psi_d, speed_d). The transcendental functions other than sin and cos stay numpy's.
- ``td_step(v1, v2, target, r, h0, h, angular, rate_max, rate_min=None)``: TrackingDifferentiator.step;
  (v1, v2).
- The heading observer's kernels serve the depth's too (HeadingESO with angular=False): the
  catch-up and the chain prediction wrap nothing; ``heading_update`` wraps, so an observer not of
  an angle runs numpy's update.
- ``mix(tau_u, tau_r, arm, max_thrust, k, reverse_max, astern)``: core.model.mixer.Mixer.mix
  (astern: THR_ASTERN); MixerOutput's ten fields in order.
- ``health_update(tp, ts, saturated, alive, limit, sat_limit, started, side, reversals, sq, last,
  sat_steps, steps)``: ThrusterHealth.update, its accumulators updated in place.
- ``channel_schedule(stats, y, t, ok, w_cfg, w_ref, density_ref, order, tau, tau_samples, scale,
  tau_now)``: core.navigation.nav_stats.ChannelStats.update on lanes, then bandwidth_scale and tau11's
  floor into ``scale`` / ``tau_now`` (arrays, in place) where a sample was taken; whether one was
  (core.control.ds_adrc._schedule).
- ``depth_step(target, v1, v2, r, h0, h, rate_min, rate_max, z1, z2, z3, x1, x2, b0, t_from, t, segments,
  lost, alpha, k1, k2, tau, decay, ok, run, max_n, k)``: core.control.depth.DsAdrcDepth.control_lanes's
  step once its observer took the sample: the TD, the prediction of (x1, x2) from t_from to t (the
  observer's (z1, z2) from its sample, or the last step's prediction carried on; z1, z2 where
  ``lost``), the law, zero where not ``run`` and the vertical thruster's law (VerticalThrusterLaw,
  T = k n|n|, |T| <= max_n); (f, b): f (12, m) the new v1, v2, alpha (kept where not valid), s1,
  s2, u0, the law's output, tau_z asked, the force allowed, rpm, the predicted depth and rate; b
  (3, m) valid, cut from above, cut from below.

One vehicle (floats), the usual tick of each controller and of the guidance in one call (the
core decides when a tick is usual: core.control.ds_adrc._usual_tick, WaypointGuidance._usual;
each passes its state in the kernel's order and its constants as one array, _tick_constants):

- ``heading_tick(...)``: DsAdrcHeading.step's TD, schedule, ESO update, prediction and law;
  (the new state, (out, s1, s2, u0, ok)).
- ``surge_tick(...)``: DsAdrcSurge.step's; (the new state, (out, s1, u0, ok)).
- ``guidance_tick(...)``: WaypointGuidance.step's on a leg it keeps, LOS with the measured crab
  and no corner paths (WaypointGuidance._tick); (reached, d, eps, alpha, beta_f, beta_f1, psi_d,
  speed_d), reached: the step's own code runs instead.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields


@dataclass(frozen=True)
class LaneBackend:
    """The compiled equals a batch (or uuv-sim's one vehicle) runs (None: the reference); see the module's text."""

    heading_catch_up: Callable | None = None
    surge_catch_up: Callable | None = None
    heading_update: Callable | None = None
    surge_update: Callable | None = None
    predict_chain: Callable | None = None
    heading_law: Callable | None = None
    td_step: Callable | None = None
    mix: Callable | None = None
    health_update: Callable | None = None
    all_finite: Callable | None = None
    cos_sin: Callable | None = None
    leg_check: Callable | None = None
    los_angle_parts: Callable | None = None
    los_tail: Callable | None = None
    channel_schedule: Callable | None = None
    depth_step: Callable | None = None
    heading_tick: Callable | None = None
    surge_tick: Callable | None = None
    guidance_tick: Callable | None = None

    TICKS = ("heading_tick", "surge_tick", "guidance_tick")  # one vehicle's, not lane code

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The lane kernels' fields (not the one-vehicle ticks)."""
        return tuple(f.name for f in fields(cls) if f.name not in cls.TICKS)


REFERENCE = LaneBackend()  # the numpy code everywhere
