"""A nav sample carried to the control instant by kinematics: the guidance and the model-free laws' view.

A sample measured at ``t_s`` (position, velocity) and ``att_t_s`` (heading, rate) is used at the
control time t, 0 to a few hundred ms later (latency; a 5 Hz DVL held between samples). Heading
is advanced at the measured yaw rate, position dead-reckoned with the measured velocity over
ground rotated at the mean heading over the interval; velocities and rate are held. Ages are
clipped to [0, max_s]: beyond that the sample is too old to extrapolate (the runtime's nav
timeout acts first on the vehicle). The DS-ADRC controllers do better for their own states:
they carry them with their observers' disturbance estimate and the inputs applied
(:func:`autopilot.core.control.eso.predict_chain`).
"""

from __future__ import annotations

from autopilot.core.geometry.angles import body_to_ne, heading_cs, wrap_pi
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.lanes.elementwise import clip
from autopilot.types import NavState


def sample_ages(nav: NavState, t: float, max_s: float):
    """(age of x, y, u, v; age of psi, r) at time t (s), clipped to [0, max_s]."""
    t_att = nav.att_time_s
    return clip(t - nav.t_s, 0.0, max_s), clip(t - t_att, 0.0, max_s)


def predict_nav(nav: NavState, t: float, max_s: float, lanes: LaneBackend = REFERENCE) -> NavState:
    """``nav`` as it would read at time t (s); its times become t (``lanes``: a batch's backend)."""
    age_p, age_a = sample_ages(nav, t, max_s)
    psi = wrap_pi(nav.psi_rad + nav.r_rads * age_a)
    mid = psi - 0.5 * nav.r_rads * age_p
    dn, de = body_to_ne(nav.u_ms, nav.v_ms, mid, heading_cs(mid, lanes))
    return NavState(
        t,
        nav.x_m + dn * age_p,
        nav.y_m + de * age_p,
        psi,
        nav.u_ms,
        nav.v_ms,
        nav.r_rads,
        nav.current_n_ms,
        nav.current_e_ms,
        t,
        nav.vel_ok,
    )
