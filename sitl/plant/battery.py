"""A Li-ion pack for SITL: the voltage sags with the current drawn and falls as it discharges. Pure.

    V = cells * ocv(soc) - R_int I            soc falls by I dt / capacity
    ocv(soc): a typical Li-ion cell's open-circuit curve (3.0 V empty .. 4.15 V full, flat
              around 3.6-3.9 V), linear between the points below

Each thruster's ESC draws from it what its motor needs: the propeller's shaft power grows with
the cube of the RPM, P = P_full (|n| / n_max)^3 / efficiency, so I = P / V (default: 20 A at full
RPM on a 4S pack, the order of a Blue Robotics T200 at 16 V), plus an idle draw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OCV_SOC = np.array([0.0, 0.05, 0.1, 0.2, 0.4, 0.6, 0.8, 0.9, 1.0])
OCV_CELL_V = np.array([3.0, 3.3, 3.45, 3.6, 3.72, 3.82, 3.95, 4.05, 4.15])


@dataclass(frozen=True)
class PackSpec:
    cells: int = 4
    capacity_ah: float = 18.0
    soc: float = 1.0  # state of charge at the start, 0-1
    r_internal_ohm: float = 0.04
    full_power_w: float = 300.0  # electrical power of one thruster at full RPM
    idle_a: float = 0.05  # one ESC with its motor stopped


class Pack:
    def __init__(self, spec: PackSpec = PackSpec()):
        self.spec = spec
        self.soc = float(min(max(spec.soc, 0.0), 1.0))
        self.current_a = 0.0

    def open_circuit_v(self) -> float:
        return self.spec.cells * float(np.interp(self.soc, OCV_SOC, OCV_CELL_V))

    def voltage_v(self) -> float:
        """Terminal voltage under the last step's current (V)."""
        return max(0.0, self.open_circuit_v() - self.spec.r_internal_ohm * self.current_a)

    def esc_current_a(self, rpm: float, max_rpm: float) -> float:
        """What one ESC draws to turn its motor at ``rpm`` (A)."""
        frac = min(abs(rpm) / max_rpm, 1.0) if max_rpm > 0 else 0.0
        return self.spec.idle_a + self.spec.full_power_w * frac**3 / max(self.open_circuit_v(), 1.0)

    def step(self, current_a: float, dt_s: float) -> None:
        """Draw ``current_a`` (A) for ``dt_s`` (s)."""
        self.current_a = max(0.0, current_a)
        if self.spec.capacity_ah > 0:
            self.soc = max(0.0, self.soc - self.current_a * dt_s / 3600.0 / self.spec.capacity_ah)
