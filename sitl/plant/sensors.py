"""Navigation as a real vehicle gets it: rate, latency, noise, bias, dropouts, bottom-lock loss. Pure.

Two channel groups reach the pilot, each sampled at its own rate and delivered after its own
latency, as an AHRS and a DVL do:

- *attitude*: heading psi and yaw rate r (AHRS / INS: fast, short latency);
- *velocity*: position x, y and velocity over ground u, v (DVL-aided INS: 4-15 Hz, tens of ms).

A sample is the true state at its measurement instant (linear interpolation between simulation
steps) plus Gaussian noise drawn once per sample, so a held sample is held, not redrawn. Heading
also carries a constant bias and a random walk. ``dropouts`` are windows with no navigation at
all; ``bottom_lock_lost`` windows deliver position but no velocity over ground (``vel_ok``
False, u and v hold their last good values). Measurement times go with the sample (the
:class:`~autopilot.types.NavState`'s ``t_s`` and ``att_t_s``), as MAVLink ODOMETRY's time_usec.

:class:`NavConditions` is the configuration (``nav:`` in a scenario, ``--nav`` presets);
:class:`NavSensor` turns the true state per simulation step into the held sample, for one vehicle
or N lanes (the Monte Carlo draws conditions per lane with :func:`draw_conditions`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np

from autopilot.config import ConfigError
from autopilot.core.geometry.angles import wrap_pi
from autopilot.core.lanes.elementwise import clip
from autopilot.schema import Section, convert, number
from autopilot.types import NavState
from sitl.plant import compiled_model
from sitl.plant.scenario_clock import ScenarioClock

# (x, y, psi, u, v, r) rows of the true-state history
_X, _Y, _PSI, _U, _V, _R = range(6)
_ATT_ROWS, _VEL_ROWS = np.array([_PSI, _R]), np.array([_X, _Y, _U, _V])  # (the rows a sample of each sets)
_WALK = 6  # the heading random walk's noise stream (LaneNoise)
_EPS_S = 1e-9  # a sample due at exactly a step's time is delivered at that step


@dataclass(frozen=True)
class NavConditions:
    """How navigation reaches the pilot. Rates in Hz, latencies in s, sigmas per sample."""

    name: str = "ideal"
    rate_hz: float = 50.0  # heading and yaw rate
    latency_s: float = 0.0
    velocity_rate_hz: float = 50.0  # position and velocity over ground
    velocity_latency_s: float = 0.0
    position_sigma_m: float = 0.0
    heading_sigma_deg: float = 0.0
    velocity_sigma_ms: float = 0.0  # u and v each
    yaw_rate_sigma_dps: float = 0.0
    heading_bias_deg: float = 0.0
    heading_walk_deg_per_sqrt_s: float = 0.0
    dropouts: tuple[tuple[float, float], ...] = ()  # [(start_s, duration_s)]: no navigation
    bottom_lock_lost: tuple[tuple[float, float], ...] = ()  # [(start_s, duration_s)]: no u, v
    surfaced: tuple[tuple[float, float], ...] = ()  # [(start_s, duration_s)]: at the surface, GPS fixes
    gps_rate_hz: float = 1.0
    gps_sigma_m: float = 1.5  # each fix, north and east each
    acoustic_rate_hz: float = (
        0.0  # acoustic positioning fixes underwater (uuv-sitl --sensors: an Underwater GPS); 0: none
    )
    acoustic_latency_s: float = 1.5  # from the fix's measurement to its publication
    acoustic_sigma_m: float = 1.0  # each fix, north and east each
    acoustic_outlier_rate: float = 0.0  # the share of fixes that are multipath outliers 5-20 m off
    seed: int = 1

    @property
    def is_ideal(self) -> bool:
        """What the paper assumes: the true state at every 50 Hz step, no latency, no noise."""
        d = asdict(self)
        return all(d[k] == v for k, v in asdict(IDEAL).items() if k not in ("name", "seed"))

    def describe(self) -> dict[str, Any]:
        d = asdict(self)
        for key in _WINDOWS:
            d[key] = [list(w) for w in getattr(self, key)]
        return d


IDEAL = NavConditions()
PRESETS: dict[str, NavConditions] = {
    "ideal": IDEAL,
    # a tactical INS with DVL aiding, fused at 50 Hz
    "ins": NavConditions("ins", 50.0, 0.02, 50.0, 0.02, 0.0, 0.2, 0.01, 0.2),
    # an AHRS at 50 Hz as `ins`, position and velocity straight from a DVL at 5 Hz
    "dvl": NavConditions("dvl", 50.0, 0.02, 5.0, 0.06, 0.0, 0.2, 0.02, 0.2),
}
_WINDOWS = ("dropouts", "bottom_lock_lost", "surfaced")
Hz = number(0.1, 1000.0, unit="Hz")
Latency = number(0.0, 5.0, unit="s")
Sigma = number(0.0)
Windows = list[tuple[number(), number(0.0)]]  # [start_s, duration_s >= 0]


class NavSection(Section):
    """``nav:`` as a file gives it: a preset and the fields that differ from it (NavConditions')."""

    preset: str | None = None
    name: str | None = None
    rate_hz: Hz | None = None
    latency_s: Latency | None = None
    velocity_rate_hz: Hz | None = None
    velocity_latency_s: Latency | None = None
    position_sigma_m: Sigma | None = None
    heading_sigma_deg: Sigma | None = None
    velocity_sigma_ms: Sigma | None = None
    yaw_rate_sigma_dps: Sigma | None = None
    heading_bias_deg: number() | None = None
    heading_walk_deg_per_sqrt_s: Sigma | None = None
    dropouts: Windows | None = None
    bottom_lock_lost: Windows | None = None
    surfaced: Windows | None = None
    gps_rate_hz: Hz | None = None
    gps_sigma_m: Sigma | None = None
    acoustic_rate_hz: number(0.0, 50.0, unit="Hz") | None = None
    acoustic_latency_s: Latency | None = None
    acoustic_sigma_m: Sigma | None = None
    acoustic_outlier_rate: number(0.0, 1.0) | None = None
    seed: int | None = None


def nav_conditions(value: Any, where: str = "nav") -> NavConditions:
    """A preset name, or a mapping ``{preset: NAME, <field>: value, ...}`` (or a NavSection a file's
    schema already made of it); errors name ``where`` and the field."""
    if value is None:
        return IDEAL
    if isinstance(value, str):
        return _preset(value, where)
    if isinstance(value, NavSection):
        nav = value
    elif isinstance(value, dict):
        nav = convert(value, NavSection, "", f"{where}.")
    else:
        raise ConfigError(f"{where}: expected a preset name ({', '.join(PRESETS)}) or a mapping")
    base = _preset(nav.preset, f"{where}.preset") if nav.preset is not None else IDEAL
    kw: dict[str, Any] = nav.given()
    kw.pop("preset", None)
    kw["name"] = nav.name or (base.name if nav.preset is not None else "custom")
    for key in _WINDOWS:
        if key in kw:
            kw[key] = tuple(kw[key])
    return replace(base, **kw)


def load_nav(arg: str, source: str = "--nav") -> NavConditions:
    """``--nav``: a preset name or a YAML file holding a nav mapping (or a scenario with ``nav:``)."""
    from pathlib import Path

    from autopilot.config import load_yaml

    if arg.strip().lower() in PRESETS:
        return PRESETS[arg.strip().lower()]
    if not Path(arg).exists():
        raise ConfigError(f"{source} {arg}: not a preset ({', '.join(PRESETS)}) nor a file")
    tree = load_yaml(arg)
    if isinstance(tree, dict) and "nav" in tree:
        tree = tree["nav"]
    return nav_conditions(tree, f"{arg}: nav")


def with_overrides(base: NavConditions, items: list[str], source: str = "--nav-set") -> NavConditions:
    """``FIELD=VALUE`` strings (VALUE in YAML: ``velocity_rate_hz=8``, ``dropouts=[[10, 2]]``) over ``base``."""
    import yaml

    if not items:
        return base
    tree: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"{source} {item!r}: expected FIELD=VALUE")
        try:
            tree[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ConfigError(f"{source} {item!r}: the value is not a number or a list") from None
    kw = {f.name: getattr(base, f.name) for f in fields(NavConditions)}
    kw["name"] = tree.pop("name", f"{base.name}+")
    return nav_conditions({**kw, **tree}, source)


def _preset(name: Any, where: str) -> NavConditions:
    key = str(name).strip().lower()
    if key not in PRESETS:
        raise ConfigError(f"{where}: unknown nav preset {name!r} (presets: {', '.join(PRESETS)})")
    return PRESETS[key]


DRAWN = (
    "latency_s",
    "velocity_rate_hz",
    "velocity_latency_s",
    "position_sigma_m",
    "heading_sigma_deg",
    "velocity_sigma_ms",
    "yaw_rate_sigma_dps",
)  # the fields drawn per lane, in drawing order


def conditions_from_uniforms(uniform, n: int, hi: NavConditions = PRESETS["dvl"]) -> dict[str, np.ndarray]:
    """Per-lane nav conditions between ``ideal`` and ``hi``: each latency and sigma uniform in
    [0, hi's], the velocity rate log-uniform in [hi's, 50 Hz], from ``uniform(field)`` (n values
    in [0, 1) per field of DRAWN, asked for in that order). Arrays of shape (n,)."""
    lo_rate = math.log(min(hi.velocity_rate_hz, 50.0))
    out = {"rate_hz": np.full(n, hi.rate_hz)}
    for name in DRAWN:
        u = uniform(name)
        out[name] = (
            np.exp(lo_rate + (math.log(50.0) - lo_rate) * u) if name == "velocity_rate_hz" else getattr(hi, name) * u
        )
    return out


def draw_conditions(n: int, rng: np.random.Generator, hi: NavConditions = PRESETS["dvl"]) -> dict[str, np.ndarray]:
    """:func:`conditions_from_uniforms` with the uniforms from ``rng``."""
    return conditions_from_uniforms(lambda name: rng.random(n), n, hi)


class _Group:
    """One channel group's schedule: sample instants phase + k / rate, delivered latency later."""

    def __init__(self, rate_hz, latency_s, n: int):
        self.period = 1.0 / np.broadcast_to(np.asarray(rate_hz, float), (n,))
        self.latency = np.broadcast_to(np.asarray(latency_s, float), (n,)).copy()
        self.k = np.full(n, -1, np.int64)  # index of the sample held now (-1: the initial state)

    def due(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(index, measurement instant) of the latest sample delivered by time t."""
        k = np.floor((t - self.latency) / self.period + _EPS_S).astype(np.int64)
        return k, k * self.period


class NavSensor:
    """The held nav sample per simulation step of h seconds, for ``n`` lanes (None: one vehicle).

    ``observe(t, x, y, psi, u, v, r, cur_n, cur_e)`` takes the true state at step time t (over-ground
    body velocities) and returns the NavState the pilot has at t. ``conditions`` may be overridden
    per lane with ``lanes`` (arrays from :func:`draw_conditions`).
    """

    def __init__(
        self,
        conditions: NavConditions,
        h: float,
        n: int | None = None,
        lanes: dict[str, np.ndarray] | None = None,
        seed: int | None = None,
        noise=None,
    ):
        c = conditions
        self.scalar = n is None
        self.n = m = 1 if n is None else n
        self.h = h
        per = {
            f: np.broadcast_to(np.asarray((lanes or {}).get(f, getattr(c, f)), float), (m,))
            for f in (
                "rate_hz",
                "latency_s",
                "velocity_rate_hz",
                "velocity_latency_s",
                "position_sigma_m",
                "heading_sigma_deg",
                "velocity_sigma_ms",
                "yaw_rate_sigma_dps",
            )
        }
        self.att = _Group(per["rate_hz"], per["latency_s"], m)
        self.vel = _Group(per["velocity_rate_hz"], per["velocity_latency_s"], m)
        self.sigma = np.stack(
            [
                per["position_sigma_m"],
                per["position_sigma_m"],
                np.radians(per["heading_sigma_deg"]),
                per["velocity_sigma_ms"],
                per["velocity_sigma_ms"],
                np.radians(per["yaw_rate_sigma_dps"]),
            ]
        )
        self.bias = math.radians(c.heading_bias_deg)
        self.walk_sigma = math.radians(c.heading_walk_deg_per_sqrt_s) * math.sqrt(h)
        self.walk = np.zeros(m)
        self._every_lane = np.arange(m)
        self.dropouts, self.bottom_lock_lost = c.dropouts, c.bottom_lock_lost
        self.clock = ScenarioClock()  # the windows' t = 0 (a simulator shares its own: sitl.devices.server)
        self.rng = np.random.default_rng(c.seed if seed is None else seed)
        self.noise = noise  # sitl.sim.counter_rng.LaneNoise: each lane's noise from its run index, not from rng
        oldest = float(np.max(self.vel.latency + self.vel.period)), float(np.max(self.att.latency + self.att.period))
        self.depth = int(math.ceil(max(oldest) / h)) + 3
        self.hist = np.zeros((self.depth, 6, m))
        self.steps = 0  # steps recorded; step j is at time j * h
        self.held = np.zeros((6, m))
        self.t_att = np.zeros(m)
        self.t_vel = np.zeros(m)
        self.vel_ok = np.ones(m, bool)
        self.delivered = {"attitude": 0, "velocity": 0}

    def _record(self, state: tuple) -> None:
        slot = self.hist[self.steps % self.depth]
        for row, value in enumerate(state):
            slot[row] = value
        if self.steps == 0:  # before the first step the vehicle sat in its initial state
            self.hist[:] = slot
            self.held[:] = slot
        if self.walk_sigma:
            if self.noise is None:
                z = self._standard_normals(1, self._every_lane)[0]
            else:
                z = self.noise.normal(_WALK, self.steps)
            self.walk += self.walk_sigma * z
        self.steps += 1

    def _take(self, got: np.ndarray, tg: np.ndarray, rows: np.ndarray, z: np.ndarray, lock) -> None:
        """The lanes ``got`` take the samples measured at tg: the true ``rows`` there plus their
        sigma times the standard normals z (len(rows), len(got)) into the held sample, the heading
        with bias and walk and wrapped; ``lock`` False (per lane of got; None: all True) keeps the
        velocity. With numba one compiled loop (sitl.plant.compiled_model.take_samples), the same
        numbers."""
        if compiled_model.AVAILABLE:
            compiled_model.take_samples(self.hist, self.steps, self.h, got, tg, rows, z, self.sigma, self.held,
                                        self.bias, self.walk, lock)  # fmt: skip
            return
        held = self.held
        noise = self.sigma[rows][:, got] * z
        truth = self._truth_at(tg, tuple(rows.tolist()), got)
        for q, r in enumerate(rows.tolist()):
            if r == _PSI:
                held[r, got] = wrap_pi(truth[q] + self.bias + self.walk[got] + noise[q])
            elif lock is None or r not in (_U, _V):
                held[r, got] = truth[q] + noise[q]
            else:
                held[r, got[lock]] = (truth[q] + noise[q])[lock]

    def _truth_at(self, ts: np.ndarray, rows: tuple[int, ...], lanes: np.ndarray) -> list[np.ndarray]:
        """The true state ``rows`` at instants ts (one per lane in ``lanes``), interpolated between
        steps; the heading the short way round. Only those lanes' values are gathered."""
        pos = clip(ts / self.h, self.steps - self.depth + 1, self.steps - 1)
        j = np.floor(pos).astype(np.int64)
        w = pos - j
        flat = self.hist.reshape(-1)
        stride = 6 * self.n
        at_a = (j % self.depth) * stride + lanes
        at_b = ((j + 1) % self.depth) * stride + lanes
        out = []
        for row in rows:
            a = flat.take(at_a + row * self.n)
            b = flat.take(at_b + row * self.n)
            out.append(a + w * (wrap_pi(b - a) if row == _PSI else b - a))
        return out

    def window_t(self, ts: np.ndarray) -> np.ndarray:
        """Sim times ts (s) on the windows' clock (``dropouts``, ``bottom_lock_lost``)."""
        return self.clock.at(ts)

    def sample(self, truth: NavState) -> NavState:
        """:meth:`observe` for a true NavState (its t_s is the step's time)."""
        return self.observe(
            truth.t_s,
            truth.x_m,
            truth.y_m,
            truth.psi_rad,
            truth.u_ms,
            truth.v_ms,
            truth.r_rads,
            truth.current_n_ms,
            truth.current_e_ms,
        )

    def observe(self, t: float, x, y, psi, u, v, r, cur_n=0.0, cur_e=0.0) -> NavState:
        if self.scalar and self.noise is None:
            return self._observe_one(t, x, y, psi, u, v, r, cur_n, cur_e)
        self._record((x, y, psi, u, v, r))
        held = self.held
        k, ts = self.att.due(t)
        new = (k != self.att.k) & (ts >= 0.0) & ~_inside(self.window_t(ts), self.dropouts)
        got = np.flatnonzero(new)  # the lanes with a new sample: only theirs are interpolated and noised
        if got.size:
            tg = ts[got]
            self._take(got, tg, _ATT_ROWS, self._noise((_PSI, _R), k, got), None)
            self.t_att[got] = tg
            self.att.k[got] = k[got]
            self.delivered["attitude"] += int(got.size)
        k, ts = self.vel.due(t)
        new = (k != self.vel.k) & (ts >= 0.0) & ~_inside(self.window_t(ts), self.dropouts)
        got = np.flatnonzero(new)
        if got.size:
            tg = ts[got]
            z = self._noise((_X, _Y, _U, _V), k, got)
            lock = ~_inside(self.window_t(tg), self.bottom_lock_lost)
            self._take(got, tg, _VEL_ROWS, z, lock)
            self.vel_ok[got] = lock
            self.t_vel[got] = tg
            self.vel.k[got] = k[got]
            self.delivered["velocity"] += int(got.size)
        if self.scalar:
            hx, hy, hp, hu, hv, hr = (float(a[0]) for a in held)
            return NavState(
                float(self.t_vel[0]), hx, hy, hp, hu, hv, hr, cur_n, cur_e, float(self.t_att[0]), bool(self.vel_ok[0])
            )
        return NavState(
            self.t_vel.copy(), *(a.copy() for a in held), cur_n, cur_e, self.t_att.copy(), self.vel_ok.copy()
        )

    def _observe_one(self, t: float, x, y, psi, u, v, r, cur_n, cur_e) -> NavState:
        """:meth:`observe` of one vehicle, on floats where the arrays had one element: the same
        numbers (the arrays' form of wrap_pi, the same draws from rng in the same order)."""
        self._record((x, y, psi, u, v, r))
        held, sig, att, vel = self.held, self.sigma, self.att, self.vel
        k, ts = _due_one(att, t)
        if k != att.k[0] and ts >= 0.0 and not _inside_one(self.clock.at(ts), self.dropouts):
            m_psi, m_r = self._truth_one(ts, (_PSI, _R))
            z = self.rng.standard_normal((2, 1))
            held[_PSI, 0] = _wrap_as_arrays(m_psi + self.bias + self.walk[0] + sig[_PSI, 0] * z[0, 0])
            held[_R, 0] = m_r + sig[_R, 0] * z[1, 0]
            self.t_att[0], att.k[0] = ts, k
            self.delivered["attitude"] += 1
        k, ts = _due_one(vel, t)
        if k != vel.k[0] and ts >= 0.0 and not _inside_one(tw := self.clock.at(ts), self.dropouts):
            m_x, m_y, m_u, m_v = self._truth_one(ts, (_X, _Y, _U, _V))
            z = self.rng.standard_normal((4, 1))
            lock = not _inside_one(tw, self.bottom_lock_lost)
            held[_X, 0] = m_x + sig[_X, 0] * z[0, 0]
            held[_Y, 0] = m_y + sig[_Y, 0] * z[1, 0]
            if lock:
                held[_U, 0] = m_u + sig[_U, 0] * z[2, 0]
                held[_V, 0] = m_v + sig[_V, 0] * z[3, 0]
            self.vel_ok[0], self.t_vel[0], vel.k[0] = lock, ts, k
            self.delivered["velocity"] += 1
        hx, hy, hp, hu, hv, hr = held[:, 0].tolist()
        return NavState(
            float(self.t_vel[0]), hx, hy, hp, hu, hv, hr, cur_n, cur_e, float(self.t_att[0]), bool(self.vel_ok[0])
        )

    def _truth_one(self, ts: float, rows: tuple[int, ...]) -> list:
        """:meth:`_truth_at` of the one lane at instant ts."""
        pos = float(min(max(ts / self.h, self.steps - self.depth + 1), self.steps - 1))  # (clip's)
        j = math.floor(pos)
        w = pos - j
        a_slot, b_slot = self.hist[j % self.depth, :, 0], self.hist[(j + 1) % self.depth, :, 0]
        out = []
        for row in rows:
            a, b = float(a_slot[row]), float(b_slot[row])
            out.append(a + w * (_wrap_as_arrays(b - a) if row == _PSI else b - a))
        return out

    def _noise(self, streams: tuple[int, ...], k: np.ndarray, lanes: np.ndarray) -> np.ndarray:
        """Standard normals (len(streams), len(lanes)) for sample k of the given lanes: from the
        campaign's counter noise, or from rng (drawn for every lane, so its stream does not depend
        on which lanes had a sample)."""
        if self.noise is None:
            return self._standard_normals(len(streams), lanes)
        return self.noise.normal(streams, k[lanes], lanes)

    def _standard_normals(self, rows: int, lanes: np.ndarray) -> np.ndarray:
        """rng.standard_normal((rows, n))[:, lanes]: with numba a compiled draw of the same values
        (sitl.plant.compiled_model.normals_kept)."""
        if compiled_model.AVAILABLE:
            return compiled_model.normals_kept(self.rng, rows, self.n, lanes)
        return self.rng.standard_normal((rows, self.n))[:, lanes]


def _due_one(group: _Group, t: float) -> tuple[int, float]:
    """_Group.due of its one lane."""
    period = float(group.period[0])
    k = math.floor((t - float(group.latency[0])) / period + _EPS_S)
    return k, k * period


def _inside_one(t: float, windows) -> bool:
    return any(start <= t < start + dur for start, dur in windows)


_TWO_PI = 2.0 * math.pi


def _wrap_as_arrays(a: float) -> float:
    """core.geometry.angles.wrap_pi's array form on a float (the lanes' numbers, not the float form's;
    np.ceil leaves inf and NaN as they are, math.ceil would raise)."""
    c = a * (1.0 / _TWO_PI) - 0.5
    return a - _TWO_PI * (math.ceil(c) if math.isfinite(c) else c)


def _inside(ts: np.ndarray, windows) -> np.ndarray:
    out = np.zeros(ts.shape, bool)
    for start, dur in windows:
        out |= (ts >= start) & (ts < start + dur)
    return out
