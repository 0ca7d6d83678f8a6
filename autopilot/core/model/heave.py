"""The MkII's heave, decoupled from the horizontal plane (Fossen's form). Pure, no I/O.

    (m - Z_wdot) w_dot = -(Z_w + Z_ww |w|) w - B_net + tau_z,      z_dot = w

NED: depth z and heave velocity w positive down (m, m/s), tau_z the vertical thruster's force
positive down (N), B_net = B - W the net buoyancy (N, > 0: the vehicle floats up unpowered, as
vehicles are ballasted). Added mass Z_wdot as Table 1 prints added masses (negative), damping
Z_w, Z_ww as Table 1 prints damping (positive).

The paper gives no vertical-plane coefficient. The defaults are assumptions (``assumed``), to be
replaced by identification: the MkII is a slender body of revolution, so heave is taken equal
to sway, Table 1's Y_vdot, Y_v, Y_vv (the sway added mass, 38.4 kg, is the displaced mass of a
slender body, as potential theory gives for both transverse axes); net buoyancy +2 N (0.5 % of
the weight, a usual trim). Published for comparison, the BlueROV2 Heavy's identified heave
(von Benzon et al. 2022, Table A1 as transcribed by two open projects): 13.5 kg, added mass
18.7 kg, 33 N s/m, 190 N s^2/m^2 -- an open frame, bluffer per metre than a hull of revolution.
docs/method.md, "Heave", gives the figures these imply (terminal speeds, the passive ascent).

Any coefficient may be an (N,) array (one perturbed vehicle per lane), like the hull's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from autopilot.config import ConfigError
from autopilot.core.lanes.elementwise import Value
from autopilot.schema import Section, number

HEAVE_COEFFICIENTS = ("Z_wdot", "Z_w", "Z_ww", "net_buoyancy_n")  # what a campaign perturbs per lane


@dataclass(frozen=True)
class Heave:
    m: Value = 40.0  # kg, the hull's mass (Table 1)
    Z_wdot: Value = -38.4  # kg, added mass (assumed: Table 1's Y_vdot)
    Z_w: Value = 10.0  # N s/m, linear damping (assumed: Y_v)
    Z_ww: Value = 200.0  # N s^2/m^2, quadratic damping (assumed: Y_vv)
    net_buoyancy_n: Value = 2.0  # N, B - W (assumed: a usual positive trim)
    assumed: bool = True  # the coefficients are estimates, not identified on this vehicle

    @property
    def m33(self) -> Value:
        return self.m - self.Z_wdot

    @property
    def b_heave(self) -> Value:
        """d(w_dot)/d(tau_z) = 1/m33 (the true b0 of a heave observer), 1/kg."""
        return 1.0 / self.m33

    def scaled(self, factors: dict[str, Value]) -> Heave:
        """A copy with coefficients multiplied by ``factors`` (e.g. 1 +/- 0.3 per lane)."""
        return replace(self, **{k: getattr(self, k) * f for k, f in factors.items()})

    @classmethod
    def from_section(cls, h: HeaveSection | None, m: float, source: str = "vehicle file") -> Heave:
        """From a ``heave:`` section (what it does not give defaults) and the hull's mass ``m``."""
        kw = h.given() if h is not None else {}
        heave = cls(m=m, **kw)
        if not heave.m33 > 0:
            raise ConfigError(f"{source}: heave.Z_wdot: m - Z_wdot must be positive, got {heave.m33:g} kg")
        return heave


class HeaveSection(Section):
    """A vehicle file's ``heave:`` section."""

    KEY_NOUN = "coefficient"

    Z_wdot: number(-1e4, 0.0, unit="kg") | None = None
    Z_w: number(0.0, 1e5, unit="N s/m") | None = None
    Z_ww: number(0.0, 1e6, unit="N s^2/m^2") | None = None
    net_buoyancy_n: number(-1e4, 1e4, unit="N") | None = None
    assumed: bool | None = None


def heave_acceleration(hv: Heave, w: Value, tau_z: Value) -> Value:
    """w_dot (m/s^2, down) at heave velocity ``w`` under the vertical force ``tau_z`` (N, down)."""
    return (tau_z - hv.net_buoyancy_n - (hv.Z_w + hv.Z_ww * abs(w)) * w) / hv.m33


def terminal_speed(hv: Heave, force_n: float) -> float:
    """The steady |w| (m/s) under a constant net vertical force of magnitude ``force_n`` (N):
    the root of Z_ww w^2 + Z_w w = F (floats)."""
    f, a, b = abs(force_n), float(hv.Z_ww), float(hv.Z_w)
    if a == 0.0:
        return f / b if b > 0 else math.inf
    return (-b + math.sqrt(b * b + 4.0 * a * f)) / (2.0 * a)
