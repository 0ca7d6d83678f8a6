"""Minesniper MkII 3-DOF horizontal-plane dynamics: the hull's eq. 1-2 (autopilot.core.model.hull) with
the kinematics and the current, integrated by RK4. Pure, no I/O.

State per vehicle: ``[u_r, v_r, r, x, y, psi]`` -- surge and sway velocity through the water
(m/s, body frame), yaw rate (rad/s), north and east position (m), heading (rad, from north
clockwise). Inputs: surge force tau_u (N), yaw moment tau_r (N m, positive to starboard), the
current's north/east velocity (m/s) and an external yaw moment (N m).

The equations are written once over components that are Python floats (one vehicle, fast) or
numpy arrays (N vehicles, shape (N,)); :meth:`MkIIModel.step` takes the (N, 6) array form.
Hull coefficients may be arrays too: one perturbed vehicle per lane (the Monte Carlo).
:func:`rk4_components` is the reference; :func:`rk4_step`, what the simulators call, runs the same
operations compiled (sitl.plant.compiled_model) when numba is installed.

Integration is classic RK4 at the control step h = 0.02 s with the input held over the step
(the fastest closed-loop mode, ~8 rad/s of the ESO-compensated heading loop, gives
h*lambda ~ 0.16, far inside RK4's stability region; halving h changes the paper mission's
cross-track figures by < 1e-4 m).
"""

from __future__ import annotations

import numpy as np

from autopilot.core.geometry.angles import body_to_ne, heading_cs, ne_to_body
from autopilot.core.lanes.elementwise import Value
from autopilot.core.model.hull import Hull, accelerations  # the autopilot's model of the hull, Table 1 and eq. 1-2
from sitl.plant import compiled_model

STATE_FIELDS = ("u_r", "v_r", "r", "x", "y", "psi")


def _derivative(hull, s, tau_u, tau_r, cur_n, cur_e, cs=None):
    u_r, v_r, r, _x, _y, psi = s
    cs = cs or heading_cs(psi)
    u_c, v_c = ne_to_body(cur_n, cur_e, psi, cs)  # current in body axes
    du, dv, dr = accelerations(hull, u_r, v_r, r, tau_u, tau_r, u_c)
    u, v = u_r + u_c, v_r + v_c  # over ground
    dx, dy = body_to_ne(u, v, psi, cs)
    return du, dv, dr, dx, dy, r


def _ahead(s: tuple, k: tuple, c: float) -> tuple:
    """s + c k, component by component (written out: this runs four times a step)."""
    return (s[0] + c * k[0], s[1] + c * k[1], s[2] + c * k[2], s[3] + c * k[3], s[4] + c * k[4], s[5] + c * k[5])


def rk4_components(hull: Hull, s: tuple, tau_u, tau_r, cur_n, cur_e, h: float, cs=None) -> tuple:
    """One RK4 step of the state components ``s`` (6 floats or 6 arrays); inputs held. ``cs``:
    (cos, sin) of s's heading when the caller has them already (heading_cs)."""
    k1 = _derivative(hull, s, tau_u, tau_r, cur_n, cur_e, cs)
    k2 = _derivative(hull, _ahead(s, k1, 0.5 * h), tau_u, tau_r, cur_n, cur_e)
    k3 = _derivative(hull, _ahead(s, k2, 0.5 * h), tau_u, tau_r, cur_n, cur_e)
    k4 = _derivative(hull, _ahead(s, k3, h), tau_u, tau_r, cur_n, cur_e)
    h6 = h / 6.0
    return tuple(a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4))


_packed: tuple = (None, 0, None)  # (hull, lanes, its packed coefficients): the last hull stepped


def rk4_step(hull: Hull, s: tuple, tau_u, tau_r, cur_n, cur_e, h: float, cs=None) -> tuple:
    """:func:`rk4_components`, compiled when numba is installed (sitl.plant.compiled_model: the same
    operations, one loop over the lanes); ``cs``: (cos, sin) of s's heading when the caller has
    them (heading_cs: the same numbers)."""
    if not compiled_model.AVAILABLE:
        return rk4_components(hull, s, tau_u, tau_r, cur_n, cur_e, h, cs)
    global _packed
    one = type(s[0]) is float or np.ndim(s[0]) == 0
    n = 0 if one else len(s[0])  # 0: one vehicle on floats
    if _packed[0] is not hull or _packed[1] != n:
        _packed = (hull, n, compiled_model.pack(hull, 1)[0].copy() if one else compiled_model.pack(hull, n))
    k = _packed[2]
    if one:
        if not (type(s[0]) is float and type(tau_u) is float and type(tau_r) is float and type(cur_n) is float):
            s, tau_u, tau_r, cur_n = tuple(map(float, s)), float(tau_u), float(tau_r), float(cur_n)
        return compiled_model.rk4_one(k, hull.paper_current_term, s, tau_u, tau_r, cur_n, float(cur_e), h)
    return compiled_model.rk4_lanes(k, hull.paper_current_term, s, tau_u, tau_r, cur_n, cur_e, h, cs)


def over_ground(s: tuple, cur_n: Value, cur_e: Value, cs=None) -> tuple[Value, Value]:
    """Body-frame velocity over ground (u, v) from state components and the current (``cs``: as
    for rk4_components)."""
    u_r, v_r, _r, _x, _y, psi = s
    u_c, v_c = ne_to_body(cur_n, cur_e, psi, cs)
    return u_r + u_c, v_r + v_c


class MkIIModel:
    """The MkII plant for N vehicles: ``step(state (N, 6), tau_u, tau_r, current, h)``."""

    def __init__(self, hull: Hull | None = None):
        self.hull = hull or Hull()

    def step(
        self, state: np.ndarray, tau_u, tau_r, current_ne=(0.0, 0.0), tau_r_ext=0.0, h: float = 0.02
    ) -> np.ndarray:
        """Advance (N, 6) ``state`` by h seconds; inputs broadcast over the N vehicles."""
        state = np.asarray(state, dtype=float)
        s = tuple(state[:, i] for i in range(6))
        out = rk4_components(
            self.hull,
            s,
            np.asarray(tau_u, float),
            np.asarray(tau_r, float) + tau_r_ext,
            current_ne[0],
            current_ne[1],
            h,
        )
        return np.stack(out, axis=1)

    def derivative(self, state: np.ndarray, tau_u, tau_r, current_ne=(0.0, 0.0), tau_r_ext=0.0) -> np.ndarray:
        state = np.asarray(state, dtype=float)
        s = tuple(state[:, i] for i in range(6))
        d = _derivative(
            self.hull, s, np.asarray(tau_u, float), np.asarray(tau_r, float) + tau_r_ext, current_ne[0], current_ne[1]
        )
        return np.stack(np.broadcast_arrays(*d), axis=1)
