"""A thruster's physics, written once: its thrust curve and its motor's first-order lag. Pure.

The autopilot's mixer and thrust-lag model (core.model.mixer, core.model.thrust_lag) and SITL's
thruster plant (sitl.plant.thrusters) all use these; sitl.plant.compiled_model holds a numba
copy of the symmetric case for lanes, tested equal to them. Values may be floats (one vehicle)
or (N,) arrays (N vehicles), the astern ratio too (one a lane: autopilot.config.LaneParams).

- Thrust T = k n|n| (k = T_max / n_max^2, N/rpm^2), ``astern`` of it when n < 0 (a propeller
  shaped for ahead gives 0.6-0.8 astern).
- The motor's RPM n follows its command c through a first-order lag, integrated exactly over a
  step h: n' = c + (n - c) e^(-h/tau). The thrust of the step is the one at the step's mean RPM,
  c + (n - c) tau/h (1 - e^(-h/tau)), so a slow lag and a fast one both give the right impulse.
- Real motors spin up (|n| growing towards the command, same sign) faster than they spin down
  or reverse: :func:`spinning_up` says which lag applies.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.core.lanes.elementwise import Value, sign, sqrt, where


def thrust_n(k: float, astern: float, rpm: Value) -> Value:
    """Static thrust (N) at ``rpm``: k n|n| ahead, ``astern`` of it astern."""
    t = k * rpm * abs(rpm)
    return t if type(astern) is not np.ndarray and astern == 1.0 else where(rpm < 0.0, astern * t, t)


def rpm_for(k: float, astern: float, thrust: Value) -> Value:
    """The RPM that gives ``thrust`` (N): the inverse of :func:`thrust_n`."""
    if type(astern) is not np.ndarray and astern == 1.0:  # (an astern ratio a lane: the general form,
        return sign(thrust) * sqrt(abs(thrust) / k)  # the same numbers where it is 1)
    return sign(thrust) * sqrt(abs(thrust) / where(thrust < 0.0, astern * k, k))


def lag_weights(tau_s: float, h_s: float) -> tuple[float, float]:
    """(e^(-h/tau), the mean of e^(-t/tau) over the step): the lag's exact step over h."""
    decay = math.exp(-h_s / tau_s)
    return decay, tau_s / h_s * (1.0 - decay)


def lag_step(cmd: Value, rpm: Value, decay: Value, mean_w: Value) -> tuple[Value, Value]:
    """(the RPM after the step, the step's mean RPM) for a motor at ``rpm`` commanded ``cmd``."""
    return cmd + (rpm - cmd) * decay, cmd + (rpm - cmd) * mean_w


def spinning_up(cmd: Value, rpm: Value) -> Value:
    """True where the motor spins up: |n| grows towards a command of the same sign."""
    return (cmd * rpm >= 0.0) & (abs(cmd) > abs(rpm))
