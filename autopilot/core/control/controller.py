"""The one interface every heading and surge controller has (DS-ADRC, DSC, PID), and its info record.

The pilot (core.pilot) drives any of them the same way: ``engage(nav)`` once, bumplessly from
the vehicle's state, when a route starts or the gains change; then per step
``control(ref, nav, applied, h, t) -> tau`` with the reference (desired heading in rad or
speed in m/s), the nav sample, the mixer's output of the step before (the force and moment
really applied and the saturation flags) and the step's time; the output is the yaw moment
(N m) or surge force (N) asked for, 0 with ``info.valid`` False when the inputs were bad. Each
law takes from ``nav`` and ``applied`` what it needs; its ``step`` is the law itself, with
explicit signals, as the paper writes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from autopilot.core.lanes.elementwise import Value
from autopilot.core.model.mixer import MixerOutput
from autopilot.types import NavState


@dataclass(slots=True)
class ControllerInfo:
    """One step of a heading or surge controller, for logs and telemetry.

    Heading in rad, rad/s, rad/s^2 and N m; surge in m/s, m/s^2 and N. A law that has no such
    quantity leaves it 0 (the model-based DSC has no observer, the PID no TD or surfaces)."""

    ref: Value = 0.0  # reference into the law: desired heading / speed
    v1: Value = 0.0  # TD output: the shaped reference
    v2: Value = 0.0  # ... its rate
    s1: Value = 0.0  # first surface (error): psi - v1 / u - v1
    alpha: Value = 0.0  # heading: the virtual turn rate the second surface tracks (PID: the desired turn rate)
    s2: Value = 0.0  # heading: second surface r - alpha
    z1: Value = 0.0  # observer: the measured state's estimate (psi / u)
    z2: Value = 0.0  # heading: turn-rate estimate; surge: total disturbance
    z3: Value = 0.0  # heading: total disturbance
    disturbance: Value = 0.0  # the total disturbance estimate (rad/s^2 / m/s^2): heading z3, surge z2
    u0: Value = 0.0  # virtual control (rad/s^2 / m/s^2)
    out: Value = 0.0  # moment / force asked for (N m / N)
    valid: Value = True


class Controller(Protocol):
    info: ControllerInfo

    def engage(self, nav: NavState) -> None: ...

    def control(self, ref: Value, nav: NavState, applied: MixerOutput, h: float, t: float | None) -> Value: ...
