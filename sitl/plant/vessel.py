"""The vehicle in the water, as SITL steps it: the hull's state, its heave, its thrusters, its
battery. Pure.

One :meth:`Vessel.step` of h seconds: the thrusters spin towards the commands (sitl.plant.thrusters:
lag, thrust curve), the live ESCs draw their current from the pack (sitl.plant.battery), the
hull (sitl.plant.model, RK4) moves under the thrust in the environment's current and yaw moment
(sitl.plant.environment), read at the scenario's times the caller gives, and the heave
(sitl.plant.heave) under the vertical thruster between the surface and the seabed. What the
devices make of it (ESC status, navigation, sensors) is theirs (sitl.devices).
"""

from __future__ import annotations

from autopilot.core.geometry.angles import ne_to_body
from autopilot.core.model.heave import Heave
from autopilot.core.model.hull import Hull
from sitl.plant.battery import Pack, PackSpec
from sitl.plant.environment import Environment
from sitl.plant.heave import heave_step
from sitl.plant.model import over_ground, rk4_step
from sitl.plant.thrusters import VERTICAL, ThrusterBank, ThrusterSpec, VerticalThruster

THRUSTERS = ("port", "stbd")


class Vessel:
    def __init__(
        self,
        hull: Hull,
        thrusters: ThrusterSpec,
        environment: Environment,
        start: tuple[float, float, float, float, float, float],
        pack: PackSpec,
        arm_m: float,
        heave: Heave | None = None,
        vertical: ThrusterSpec = VERTICAL,
        start_depth_m: float = 0.0,
    ):
        """``start``: x, y (m), psi (rad), u, v over ground (m/s), r (rad/s); ``arm_m``: each
        thruster's lever arm about the yaw axis (m); ``heave``: the vertical plane (default the
        MkII's, its mass the hull's), starting at rest ``start_depth_m`` below the surface."""
        self.hull, self.spec, self.environment, self.arm_m = hull, thrusters, environment, arm_m
        self.heave = heave or Heave(m=float(hull.m))
        self.vertical = VerticalThruster(vertical)
        self.w, self.depth_m = 0.0, float(start_depth_m)  # heave velocity (m/s, down), depth (m)
        self.bank = ThrusterBank(thrusters)
        self.pack = Pack(pack)
        self.esc_current = {"port": 0.0, "stbd": 0.0, "vert": 0.0}  # A, each ESC's draw in the last step
        x, y, psi, u, v, r = start
        cn, ce = environment.current_ne(0.0, x, y)
        u_c, v_c = ne_to_body(cn, ce, psi)
        self.state = (u - u_c, v - v_c, r, x, y, psi)  # u_r, v_r (through the water), r, x, y, psi

    def step(self, rpm: dict[str, float], alive: dict[str, bool], t_s: float, t_mid_s: float, h: float) -> None:
        """h seconds with the thrusters commanded ``rpm`` (``vert``, the vertical one's, 0 when
        absent); an ESC not ``alive`` draws nothing. The current is the environment's at scenario
        time t_s, the yaw moment at t_mid_s (the step's middle)."""
        tz = self.vertical.step(rpm.get("vert", 0.0), h)
        self.w, self.depth_m = heave_step(self.heave, self.w, self.depth_m, tz, h, self.environment.water_depth_m)
        tp, ts = self.bank.step(rpm["port"], rpm["stbd"], h)
        for name, n in (("port", self.bank.rpm_port), ("stbd", self.bank.rpm_stbd)):
            self.esc_current[name] = self.pack.esc_current_a(n, self.spec.max_rpm) if alive[name] else 0.0
        self.pack.step(sum(self.esc_current.values()), h)
        env, s = self.environment, self.state
        cn, ce = env.current_ne(t_s, s[3], s[4])
        tau_ext = env.yaw_moment(t_mid_s)
        self.state = rk4_step(self.hull, s, tp + ts, self.arm_m * (tp - ts) + tau_ext, cn, ce, h)

    def rpm(self, name: str) -> float:
        """A thruster's motor RPM now."""
        if name == "vert":
            return float(self.vertical.rpm)
        return self.bank.rpm_port if name == "port" else self.bank.rpm_stbd

    def over_ground(self, t_s: float) -> tuple[float, float, float, float, float, float]:
        """(x, y m, psi rad, u, v m/s over ground, r rad/s) with the current at scenario time t_s."""
        s = self.state
        cn, ce = self.environment.current_ne(t_s, s[3], s[4])
        u, v = over_ground(s, cn, ce)
        return s[3], s[4], s[5], u, v, s[2]
