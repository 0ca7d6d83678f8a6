"""The MkII hull: Table 1 of the paper and the accelerations of eq. 1-2. Pure, no I/O.

Relative (through-water) velocities in the body frame: surge u_r and sway v_r (m/s), yaw rate
r (rad/s, positive to starboard); inputs surge force tau_u (N) and yaw moment tau_r (N m); u_c
the current's body-x component (m/s). Both the controllers (the DSC's model terms, the ESOs'
nominal gains) and the simulator (sitl.plant.model integrates these with the kinematics) read the
hull from here: the autopilot owns its model of the vehicle, the simulator borrows it.

Every coefficient may be a float (one vehicle) or an (N,) numpy array (one perturbed vehicle
per Monte Carlo lane); the equations are written once for both.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Literal

from autopilot.config import ConfigError
from autopilot.core.lanes.elementwise import Value
from autopilot.schema import Section, convert, number

COEFFICIENTS = ("X_udot", "Y_vdot", "Y_rdot", "N_rdot", "X_u", "X_uu", "Y_v", "Y_vv", "Y_r", "N_v", "N_r", "N_rr")


@dataclass(frozen=True)
class Hull:
    """Table 1 of the paper. Any field may be an (N,) array for N differently built vehicles."""

    m: Value = 40.0
    Iz: Value = 8.0
    X_udot: Value = -1.42
    Y_vdot: Value = -38.4
    Y_rdot: Value = -2.5
    N_rdot: Value = -8.9
    N_vdot: Value = 2.2  # printed in Table 1; eq. 2 does not use it
    X_u: Value = 0.1
    X_uu: Value = 8.2
    Y_v: Value = 10.0
    Y_vv: Value = 200.0
    Y_r: Value = 5.0
    N_v: Value = 36.0
    N_r: Value = 5.0
    N_rr: Value = 15.0
    paper_current_term: bool = True  # keep A's -m*u_c*r as printed (docs/method.md, "The -m u_c r term")

    # eq. 2
    @property
    def m11(self) -> Value:
        return self.m - self.X_udot

    @property
    def m22(self) -> Value:
        return self.m - self.Y_vdot

    @property
    def m26(self) -> Value:
        return -self.Y_rdot

    @property
    def m66(self) -> Value:
        return self.Iz - self.N_rdot

    @property
    def c26(self) -> Value:
        return self.m - self.X_udot

    @property
    def c62(self) -> Value:
        return self.X_udot - self.Y_vdot

    @property
    def b_surge(self) -> Value:
        """d(u_dot)/d(tau_u) = 1/m11 (the true b20)."""
        return 1.0 / self.m11

    @property
    def b_yaw(self) -> Value:
        """d(r_dot)/d(tau_r) = m22/(m22 m66 - m26^2) (the true b10)."""
        return self.m22 / (self.m22 * self.m66 - self.m26 * self.m26)

    def __post_init__(self) -> None:
        # derived constants of eq. 1-2, computed once (the hull is immutable)
        det = self.m22 * self.m66 - self.m26 * self.m26
        object.__setattr__(self, "_k", (1.0 / self.m11, self.m66 / det, self.m26 / det, self.m22 / det))
        object.__setattr__(self, "_c26", self.m - self.X_udot)
        object.__setattr__(self, "_c62", self.X_udot - self.Y_vdot)

    def scaled(self, factors: dict[str, Value]) -> Hull:
        """A copy with coefficients multiplied by ``factors`` (e.g. 1 +/- 0.3 per lane)."""
        return replace(self, **{k: getattr(self, k) * f for k, f in factors.items()})

    @classmethod
    def from_mapping(cls, d: Any, source: str = "vehicle file", prefix: str = "hull.") -> Hull:
        """From a ``hull:`` section (Table 1's names, ``current_coriolis: paper|textbook``);
        ConfigError naming ``source`` and the key."""
        return cls.from_section(convert(d, HullSection, source, prefix), source, prefix)

    @classmethod
    def from_section(cls, h: HullSection, source: str = "vehicle file", prefix: str = "hull.") -> Hull:
        kw: dict[str, Any] = h.given()
        if "current_coriolis" in kw:
            kw["paper_current_term"] = kw.pop("current_coriolis") == "paper"
        hull = cls(**kw)
        for key in ("m", "Iz"):
            if not getattr(hull, key) > 0:
                raise ConfigError(f"{source}: {prefix}{key}: must be positive")
        return hull


class HullSection(Section):
    """A ``hull:`` section as a file gives it: any of Table 1's coefficients (the rest default)."""

    KEY_NOUN = "coefficient"

    m: number() | None = None
    Iz: number() | None = None
    X_udot: number() | None = None
    Y_vdot: number() | None = None
    Y_rdot: number() | None = None
    N_rdot: number() | None = None
    N_vdot: number() | None = None
    X_u: number() | None = None
    X_uu: number() | None = None
    Y_v: number() | None = None
    Y_vv: number() | None = None
    Y_r: number() | None = None
    N_v: number() | None = None
    N_r: number() | None = None
    N_rr: number() | None = None
    current_coriolis: Literal["paper", "textbook"] | None = None


def accelerations(
    hull: Hull, u_r: Value, v_r: Value, r: Value, tau_u: Value, tau_r: Value, u_c: Value
) -> tuple[Value, Value, Value]:
    """Paper eq. 1-2: (u_r_dot, v_r_dot, r_dot) for relative velocities and body-x current u_c."""
    inv_m11, m66_det, m26_det, m22_det = hull._k
    d11 = hull.X_u + hull.X_uu * abs(u_r)
    d22 = hull.Y_v + hull.Y_vv * abs(v_r)
    d66 = hull.N_r + hull.N_rr * abs(r)
    a_coef = hull.Y_r - u_r * hull._c26
    if hull.paper_current_term:
        a_coef = a_coef - hull.m * u_c
    A = a_coef * r - d22 * v_r
    B = (hull.N_v - u_r * hull._c62) * v_r - d66 * r + tau_r
    return (tau_u - d11 * u_r) * inv_m11, A * m66_det - B * m26_det, B * m22_det - A * m26_det
