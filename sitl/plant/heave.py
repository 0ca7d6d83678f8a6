"""The vehicle's heave in the water column, as the simulators step it: the autopilot's heave
model (core.model.heave) integrated by RK4 over a control step, between the surface and the
seabed. Pure; floats (one vehicle) or (N,) arrays (lanes), like sitl.plant.model.

Depth z and heave velocity w are positive down (m, m/s). The vehicle cannot rise above the
surface (z = 0): there it lies with w = 0 while the net force is upwards (the decoupled model
has no waterplane: a buoyant hull simply stays at the top), and the same at the seabed
(z = the scenario's water depth) while the force is downwards. The heave is decoupled from the
horizontal plane (the paper's simplification): the horizontal current does not move it, and the
scenarios' yaw disturbance has no vertical part.
"""

from __future__ import annotations

from autopilot.core.lanes.elementwise import Value, clip, where
from autopilot.core.model.heave import Heave, heave_acceleration
from sitl.plant import compiled_model
from sitl.plant.thrusters import VerticalThruster


def _rk4(hv: Heave, w: Value, tau_z: Value, h: float) -> tuple[Value, Value]:
    """(w after h, z travelled in h) under tau_z held over the step."""
    k1 = heave_acceleration(hv, w, tau_z)
    k2 = heave_acceleration(hv, w + 0.5 * h * k1, tau_z)
    k3 = heave_acceleration(hv, w + 0.5 * h * k2, tau_z)
    k4 = heave_acceleration(hv, w + h * k3, tau_z)
    w_new = w + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    dz = h / 6.0 * (w + 2.0 * (w + 0.5 * h * k1) + 2.0 * (w + 0.5 * h * k2) + (w + h * k3))
    return w_new, dz


def heave_step(hv: Heave, w: Value, z: Value, tau_z: Value, h: float, floor_m: Value) -> tuple[Value, Value]:
    """(w, z) after h seconds under the vertical force ``tau_z`` (N, down), the seabed at
    ``floor_m``. At the surface or the seabed the vehicle stays there, w = 0, as long as the
    force holds it there."""
    w_new, dz = _rk4(hv, w, tau_z, h)
    z_new = z + dz
    at_top = z_new <= 0.0
    at_bottom = z_new >= floor_m
    w_new = where(at_top, where(w_new < 0.0, 0.0, w_new), w_new)
    w_new = where(at_bottom, where(w_new > 0.0, 0.0, w_new), w_new)
    return w_new, clip(z_new, 0.0, floor_m)


def thrust_and_heave(
    thruster: VerticalThruster, hv: Heave, cmd: Value, w: Value, z: Value, h: float, floor_m: float
) -> tuple[Value, Value, Value]:
    """The vertical thruster commanded ``cmd`` (rpm) for h seconds and the heave it drives: (its
    thrust N down, w, z). Lanes of a symmetric thruster with numba here: one compiled loop
    (sitl.plant.compiled_model.vertical_lanes, the same numbers as the two steps it stands for)."""
    lag = thruster.uniform_lag(h) if compiled_model.AVAILABLE else None
    if lag is None:
        thrust = thruster.step(cmd, h)
        w, z = heave_step(hv, w, z, thrust, h, floor_m)
        return thrust, w, z
    spec = thruster.spec
    thruster.rpm, thrust, w, z = compiled_model.vertical_lanes(
        cmd, thruster.rpm, w, z, spec.max_rpm, *lag, spec.k, hv, h, floor_m
    )
    return thrust, w, z
