"""The thrust that acted: the mixer's command through a model of the motors' lag. Pure.

DS-ADRC's observers are told the force and moment that acted since the previous step
(``applied``); whatever they are not told they estimate as disturbance. A thruster does not give
its commanded thrust at once: its RPM follows the command through a first-order lag, and real
ones spin down (or reverse) slower than they spin up. Told the command, the observers see every
turn's lag as a disturbance, and with a spin-down of 0.3 s against 0.1 s up the heading loop
reversed the thrusters 29 times a minute (bench/bench_thrusters.py).

:class:`ThrustLag` runs the motors' model on the commands: each thruster's RPM n follows its
command with THR_TAU_UP while |n| grows towards it (same sign), THR_TAU_DN while it falls or
reverses -- the lag ``uuv-identify`` fits, the law core.model.thruster_law writes once for this and SITL's
plant -- and the thrust
of the step is the mixer's curve (k n|n|, THR_ASTERN of it astern) at the step's mean RPM, the
mean of the exponential approach. THR_TAU_UP = 0 (the default) is the paper's reading: the
observers take the commanded thrust, and the model is not run.

Fields may be floats (one vehicle) or (N,) arrays (N vehicles).
"""

from __future__ import annotations

from dataclasses import replace

from autopilot.config import Params
from autopilot.core.lanes.elementwise import Value, where
from autopilot.core.model.mixer import Mixer, MixerOutput
from autopilot.core.model.thruster_law import lag_step, lag_weights, spinning_up


class ThrustLag:
    def __init__(self, params: Params, mixer: Mixer):
        self.rpm_port: Value = 0.0  # the model's motor RPM
        self.rpm_stbd: Value = 0.0
        self.set_params(params, mixer)

    def set_params(self, params: Params, mixer: Mixer) -> None:
        """New lags and ``mixer``'s thrust curve; the motors' state is kept (they go on turning)."""
        self.mixer = mixer
        self.tau_up = params["THR_TAU_UP"]
        self.tau_dn = params["THR_TAU_DN"] if params["THR_TAU_DN"] > 0.0 else self.tau_up
        self._w: tuple = (None,)  # (h, the up lag's step weights, the down lag's), computed once per h

    @property
    def enabled(self) -> bool:
        return self.tau_up > 0.0

    def applied(self, mix: MixerOutput, h: float) -> MixerOutput:
        """``mix`` with the thrust, force and moment the thrusters give over the next ``h`` s
        (N, N m) while they follow its RPM; the motors' state moves on by h."""
        if not self.enabled:
            return mix
        self.rpm_port, tp = self._one(mix.rpm_port, self.rpm_port, h)
        self.rpm_stbd, ts = self._one(mix.rpm_stbd, self.rpm_stbd, h)
        return replace(mix, thrust_port_n=tp, thrust_stbd_n=ts, tau_u_n=tp + ts, tau_r_nm=self.mixer.arm_m * (tp - ts))

    def _one(self, cmd: Value, rpm: Value, h: float) -> tuple[Value, Value]:
        if self._w[0] != h:
            self._w = (h, *lag_weights(self.tau_up, h), *lag_weights(self.tau_dn, h))
        _, up_decay, up_mean, dn_decay, dn_mean = self._w
        up = spinning_up(cmd, rpm)
        decay, mean_w = where(up, up_decay, dn_decay), where(up, up_mean, dn_mean)
        new, mean = lag_step(cmd, rpm, decay, mean_w)
        return new, self.mixer.thrust_n(mean)
