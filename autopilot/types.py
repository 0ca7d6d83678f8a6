"""Values passed between the parts of the autopilot. SI units, NED frame, radians.

Fields are Python floats for one vehicle, or numpy arrays of shape (N,) for a batch of N
vehicles stepped together (the Monte Carlo); the control core handles both the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.core.lanes.elementwise import Value


@dataclass(slots=True)
class NavState:
    """Navigation solution: position in the local north-east frame, body velocity over ground.

    Times are the instants the values were *measured* (time of validity, the caller's clock), not
    when they arrived: the pilot compares them with the control instant to know each sample's age
    and whether it is new. ``t_s`` is the time of position and velocity (a DVL-aided INS);
    ``att_t_s`` that of heading and yaw rate (an AHRS), the same instant when None.
    """

    t_s: Value  # time of validity of x, y, u, v (s)
    x_m: Value  # north (m)
    y_m: Value  # east (m)
    psi_rad: Value  # heading, from north clockwise (rad)
    u_ms: Value  # surge velocity over ground, body x (m/s)
    v_ms: Value  # sway velocity over ground, body y, starboard positive (m/s)
    r_rads: Value  # yaw rate (rad/s)
    current_n_ms: Value = 0.0  # water current towards north, if known (the onboard estimator's; SITL truth)
    current_e_ms: Value = 0.0  # ... towards east (m/s); only the model-based DSC baseline uses it
    att_t_s: Value | None = None  # time of validity of psi, r (s); None: t_s
    vel_ok: Value = True  # u, v measured (False: DVL bottom lock lost; u, v are the last good values)

    @property
    def att_time_s(self) -> Value:
        """When psi and r were measured (s)."""
        return self.t_s if self.att_t_s is None else self.att_t_s


@dataclass(slots=True)
class ThrusterCommand:
    """Thruster speeds; positive is forward thrust on both sides (mirroring is the driver's job)."""

    rpm_port: Value
    rpm_stbd: Value
