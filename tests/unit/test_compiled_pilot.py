"""sitl.sim.compiled_pilot (numba) against the core's numpy lane code, the reference, to 1e-12.

Each field of a LaneBackend (autopilot.core.lanes.backend) is driven through the core object that
uses it (an ESO, a TD, the mixer, the thruster health), once handed the reference backend and
once the compiled one; a counter proves the compiled function really ran. Edge lanes: no new
sample, a NaN sample, samples between input records, inputs beyond the thrusters' limits,
non-finite requests, finished lanes.
"""

from dataclasses import asdict, replace

import numpy as np
import pytest

from autopilot.config import Params
from autopilot.core.control.eso import HeadingESO, SurgeESO, predict_chain
from autopilot.core.control.input_history import InputHistory
from autopilot.core.control.td import TrackingDifferentiator
from autopilot.core.lanes.backend import REFERENCE, LaneBackend
from autopilot.core.model.mixer import Mixer
from autopilot.core.vehicle.thruster_health import ThrusterHealth
from sitl.plant import compiled_model
from sitl.sim import compiled_pilot

pytestmark = pytest.mark.skipif(not compiled_model.AVAILABLE, reason="numba not installed (pip install .[jit])")
H = 0.02
N = 67  # odd, more than 64 (clip changes method there)


def counting() -> tuple[LaneBackend, dict[str, int]]:
    """The compiled backend with each kernel wrapped to count its calls, and the counts."""
    calls = dict.fromkeys(LaneBackend.names(), 0)

    def counted(name, fn):
        def call(*args):
            calls[name] += 1
            return fn(*args)

        return call

    compiled = compiled_pilot.lane_backend()
    return LaneBackend(**{k: counted(k, getattr(compiled, k)) for k in LaneBackend.names()}), calls


def both(run, *slots: str):
    """run(lanes) with the reference backend, then with the compiled one (``slots`` must be called)."""
    ref = run(REFERENCE)
    lanes, calls = counting()
    got = run(lanes)
    for slot in slots:
        assert calls[slot] > 0, f"{slot} was not used"
    return ref, got


def close(ref, got):
    assert len(ref) == len(got)
    for a, b in zip(ref, got):
        np.testing.assert_allclose(np.asarray(b, float), np.asarray(a, float), rtol=1e-12, atol=1e-12, equal_nan=True)


def history(rng, ticks: int) -> InputHistory:
    h = InputHistory(depth=16)
    for i in range(ticks):
        h.record(i * H, rng.uniform(-30.0, 30.0, N))
    return h


def timed_samples(rng, t: float):
    """Per lane: a measurement time between 0.13 s before t and t, some lanes with none newer."""
    t_meas = t - rng.uniform(0.0, 0.13, N)
    t_meas[:5] = 0.0  # no sample since the reset
    return t_meas


def test_heading_eso_timed_correction_equals_the_reference():
    def run(lanes):
        rng = np.random.default_rng(1)
        eso = HeadingESO(60.0, 900.0, 3000.0, 0.8, 0.02, 4, lanes)
        eso.reset(rng.uniform(-3.1, 3.1, N), rng.uniform(-0.3, 0.3, N), rng.uniform(-1, 1, N), 0.0)
        inputs = history(rng, 12)
        psi = rng.uniform(-3.14, 3.14, N)  # far from the estimate: fal outside its linear band too
        psi[7] = np.nan
        ok = rng.uniform(size=N) > 0.1
        eso.correct(psi, timed_samples(rng, 11 * H), inputs, ok)
        eso.correct(psi + 0.01, np.full(N, 11.5 * H), inputs)  # a second sample, inside one input piece
        return eso.z1, eso.z2, eso.z3, eso.y_prev, eso.t_obs

    close(*both(run, "heading_catch_up"))


def test_surge_eso_timed_correction_equals_the_reference_for_any_fal_exponent():
    for alpha in (0.5, 0.25, 0.7):

        def run(lanes):
            rng = np.random.default_rng(2)
            eso = SurgeESO(8.0, 25.0, 0.02, alpha, 0.05, 4, lanes)
            eso.reset(rng.uniform(0.0, 2.0, N), rng.uniform(-1, 1, N), 0.0)
            inputs = history(rng, 12)
            speed = rng.uniform(0.0, 2.5, N)
            speed[3] = np.nan
            eso.correct(speed, timed_samples(rng, 11 * H), inputs)
            return eso.z1, eso.z2, eso.y_prev, eso.t_obs

        close(*both(run, "surge_catch_up"))


def few_samples(rng, t: float, share: float):
    """Per lane: a measurement time within the last 0.13 s for ``share`` of the lanes, the rest
    none newer than the observer (drawn rates: most lanes take no sample at a given step)."""
    t_meas = np.zeros(N)
    took = rng.uniform(size=N) < share
    t_meas[took] = t - rng.uniform(0.0, 0.13, int(took.sum()))
    return t_meas


@pytest.mark.parametrize("share", [0.1, 0.6])
def test_a_catch_up_where_few_lanes_took_a_sample_equals_the_reference(share):
    """Under a quarter of the lanes taking a sample, the catch-up runs lane by lane: the reference's
    numbers all the same, heading and surge, with per-lane gains too."""

    def run(lanes):
        rng = np.random.default_rng(4)
        heading = HeadingESO(rng.uniform(40.0, 80.0, N), 900.0, 3000.0, 0.8, 0.02, 4, lanes)
        heading.reset(rng.uniform(-3.1, 3.1, N), rng.uniform(-0.3, 0.3, N), rng.uniform(-1, 1, N), 0.0)
        surge = SurgeESO(8.0, rng.uniform(20.0, 30.0, N), 0.02, 0.5, 0.05, 4, lanes)
        surge.reset(rng.uniform(0.0, 2.0, N), rng.uniform(-1, 1, N), 0.0)
        inputs = history(rng, 12)
        psi = rng.uniform(-3.14, 3.14, N)
        psi[2] = np.nan
        heading.correct(psi, few_samples(rng, 11 * H, share), inputs)
        surge.correct(rng.uniform(0.0, 2.5, N), few_samples(rng, 11 * H, share), inputs)
        return heading.z1, heading.z2, heading.z3, heading.t_obs, surge.z1, surge.z2, surge.t_obs

    close(*both(run, "heading_catch_up", "surge_catch_up"))


@pytest.mark.parametrize("share", [0.0, 0.3, 1.0])
def test_a_catch_up_on_the_lanes_taking_a_sample_gives_the_kernels_numbers_over_all_lanes_bitwise(share):
    """The catch-up gathers the lanes that took a sample and runs the kernel on them alone: every
    lane bitwise what the kernel gives over all lanes (the others unmoved), a NaN time, pieces a
    lane's interval only partly overlaps."""
    rng = np.random.default_rng(5)
    m, pieces, n = 41, 9, 4
    seg_a = np.arange(pieces) * H
    seg_b, seg_u = (
        np.arange(1, pieces + 1) * H,
        rng.uniform(-30.0, 30.0, (pieces, m)),
    )  # (each ends where the next begins)
    segments = [(a, b, u) for a, b, u in zip(seg_a, seg_b, seg_u)]
    t0 = rng.uniform(0.0, pieces * H, m)
    end = np.where(rng.uniform(size=m) < share, t0 + rng.uniform(0.0, 0.1, m), t0)
    t0[3] = np.nan
    z = [rng.uniform(-1.0, 1.0, m) for _ in range(3)]
    y0, slope = rng.uniform(-1.0, 1.0, m), rng.uniform(-2.0, 2.0, m)
    gains = [rng.uniform(10.0, 60.0, m), rng.uniform(100.0, 900.0, m), rng.uniform(500.0, 3000.0, m)]
    b0 = rng.uniform(0.5, 1.0, m)
    rows, lanes = np.arange(pieces), np.arange(m)
    every = compiled_pilot._heading_lanes(
        *z, y0, slope, t0, end, seg_a, seg_b, seg_u, rows, lanes, *gains, b0, 0.02, 0.02**-0.5, 0.02**-0.75, n
    )
    every_surge = compiled_pilot._surge_lanes(
        *z[:2], y0, slope, t0, end, seg_a, seg_b, seg_u, rows, lanes, *gains[:2], b0, 0.5, 0.02, 0.02**-0.5, n
    )
    small = InputHistory(depth=5)  # a ring smaller than the pieces wraps round: the last 5 kept
    for a, u in zip(seg_a, seg_u):
        small.record(float(a), u)
    last = small.segments(float(seg_a[-5]), float(seg_b[-1]))
    assert [tuple(last.buf[r]) for r in last.rows] == [tuple(u) for u in seg_u[-5:]]
    kept = InputHistory(depth=pieces)
    for a, u in zip(seg_a, seg_u):
        kept.record(float(a), u)
    ring = kept.segments(float(seg_a[0]), float(seg_b[-1]))
    assert ring.rows is not None and [p[:2] for p in ring] == [p[:2] for p in segments]
    for pieces_given in (segments, ring):  # copied into (K, m), and read from the history's ring
        got = compiled_pilot.heading_catch_up(*z, y0, slope, t0, end, pieces_given, *gains, b0, 0.02, n)
        got_surge = compiled_pilot.surge_catch_up(
            *z[:2], y0, slope, t0, end, pieces_given, *gains[:2], b0, 0.5, 0.02, n
        )
        for x, y in zip((*every, *every_surge), (*got, *got_surge)):
            assert np.array_equal(x, y, equal_nan=True)
    moved = ~np.isclose(got[0], z[0]) | ~np.isclose(got_surge[0], z[0])
    assert np.array_equal(moved, end > t0)  # the lanes with a sample moved, the others not


def test_the_per_tick_eso_updates_equal_the_reference():
    def run(lanes):
        rng = np.random.default_rng(3)
        heading = HeadingESO(60.0, 900.0, 3000.0, 0.8, 0.02, 4, lanes)
        surge = SurgeESO(8.0, 25.0, 0.02, 0.5, 0.05, 4, lanes)
        heading.reset(rng.uniform(-3.1, 3.1, N), 0.0 * np.ones(N))
        surge.reset(rng.uniform(0.0, 2.0, N))
        psi, u = heading.z1.copy(), surge.z1.copy()
        for _ in range(200):  # the heading crosses +/-pi in some lanes
            psi = psi + rng.normal(0.0, 0.05, N)
            psi = np.where(psi > np.pi, psi - 2 * np.pi, psi)
            u = u + rng.normal(0.0, 0.02, N)
            heading.update(psi, rng.uniform(-20, 20, N), H)
            surge.update(u, rng.uniform(-100, 100, N), H)
        return heading.z1, heading.z2, heading.z3, heading.y_prev, surge.z1, surge.z2, surge.y_prev

    ref, got = both(run, "heading_update")
    close(ref, got)


@pytest.mark.parametrize("second", [True, False])
def test_the_prediction_to_the_control_instant_equals_the_reference(second):
    def run(lanes):
        rng = np.random.default_rng(9)
        inputs = history(rng, 12)
        t_from = timed_samples(rng, 11 * H)
        t_from[2] = np.nan  # a lane never measured
        x2 = rng.uniform(-0.4, 0.4, N) if second else None
        return [
            v
            for v in predict_chain(
                rng.uniform(-3, 3, N), x2, rng.uniform(-2, 2, N), 0.7, t_from, 11.3 * H, inputs, lanes
            )
            if v is not None
        ]

    ref, got = both(run, "predict_chain")
    assert len(ref) == (2 if second else 1)
    close(ref, got)


@pytest.mark.parametrize("angular, rate_max", [(True, 0.35), (False, 0.0), (True, 0.0)])
def test_the_tracking_differentiator_equals_the_reference(angular, rate_max):
    def run(lanes):
        rng = np.random.default_rng(4)
        td = TrackingDifferentiator(2.0, 0.05, angular=angular, rate_max=rate_max, lanes=lanes)
        td.reset(rng.uniform(-3.1, 3.1, N), rng.uniform(-0.5, 0.5, N))
        out, target = [], None
        for i in range(300):  # targets that jump across +/-pi, then a scalar target
            if i % 50 == 0:
                target = rng.uniform(-3.14, 3.14, N)
            out.extend(td.step(3.1 if i > 250 else target, H))
        return out

    close(*both(run, "td_step"))


@pytest.mark.parametrize(
    "settings", [{}, {"LOS_SS_ORDER": 2}, {"LOS_SS_TAU": 0.0, "WP_PASS": 0}, {"LOS_SS_U0": 0.5, "LOS_SS_U1": 0.5}]
)
def test_los_guidance_on_lanes_equals_the_reference(settings):
    """Lanes crossing waypoints (switching, completing the mission), a waypoint with its own
    radius and speed, others NaN (the parameters), a sideslip filter time per lane. The kernels
    are the straight legs' (WP_FILLET = 0): corner arcs run the reference's numpy code."""
    from autopilot.core.guidance.los import WaypointGuidance

    params = Params().replace(WP_FILLET=0, **settings)
    wps_x, wps_y = np.array([20.0, 40.0, 40.0]), np.array([0.0, 15.0, 40.0])

    def run(lanes):
        rng = np.random.default_rng(10)
        g = WaypointGuidance(params, lanes)
        x, y = rng.uniform(-5, 35, N), rng.uniform(-12, 12, N)  # off the first leg, inside and outside Delta
        g.start(
            np.zeros(N),
            np.zeros(N),
            wps_x,
            wps_y,
            radius=np.array([np.nan, 4.0, np.nan]),
            speed=np.array([1.2, np.nan, 0.8]),
        )
        out = []
        for i in range(400):
            u, v = rng.uniform(-0.2, 1.5, N), rng.uniform(-0.3, 0.3, N)
            u[:4] = params["LOS_SS_U1"]  # at the end of the fade exactly
            info = g.step(x, y, u, v, H, rng.uniform(0.5, 2.0, N) if i % 2 else None)
            out += [
                info.psi_d,
                info.speed_d,
                info.xtrack_m,
                info.dist_m,
                info.alpha,
                info.beta,
                info.wp_index,
                info.complete,
                info.switched,
            ]
            heading = info.psi_d + rng.normal(0, 0.2, N)
            x, y = x + 0.3 * np.cos(heading), y + 0.3 * np.sin(heading)
        return out + [g.k, g.complete, g.beta_f, g.beta_f1, g.beta_hat]

    ref, got = both(run, "leg_check", "los_angle_parts", "los_tail")
    close(ref, got)
    eps = np.abs(np.array(ref[2:-5:9]))
    assert ((eps > 0.9 * params["LOS_DELTA"]) & (eps < params["LOS_DELTA"])).any()  # both sides of Delta seen
    assert ref[-5].max() > 2 and ref[-4].any()  # waypoints were switched and missions completed


def test_the_heading_law_and_the_finite_test_equal_the_reference():
    from autopilot.core.control.ds_adrc import DsAdrcHeading

    def run(lanes):
        rng = np.random.default_rng(12)
        ctl = DsAdrcHeading(Params().replace(NAV_PRED=0), lanes)
        psi = rng.uniform(-3.1, 3.1, N)
        ctl.reset(psi, rng.uniform(-0.2, 0.2, N))
        out = []
        target = rng.uniform(-3.14, 3.14, N)
        for i in range(200):
            psi = psi + rng.normal(0.0, 0.02, N)
            psi = np.where(psi > np.pi, psi - 2 * np.pi, psi)
            r = rng.normal(0.0, 0.1, N)
            if i == 50:
                r[4], psi[5] = np.nan, np.inf  # lanes with bad input: 0 out, state kept
            with np.errstate(invalid="ignore"):
                tau = ctl.step(target, psi, r, rng.uniform(-20, 20, N), H)
            i_ = ctl.info
            out += [tau, i_.s1, i_.s2, i_.u0, i_.alpha, i_.valid, i_.z3]
            psi[5] = 0.0 if i == 50 else psi[5]
        return out

    ref, got = both(run, "heading_law", "all_finite", "heading_update", "td_step")
    close(ref, got)
    assert not ref[5 + 7 * 50][4] and ref[5 + 7 * 51][4]  # the bad lane was invalid for that step only


def test_the_depth_law_on_lanes_equals_the_reference():
    """DsAdrcDepth on lanes takes the heading's law unwrapped (a depth far from any multiple of pi
    would wrap): the reference's numbers, lanes with a bad depth or a bad target at one step."""
    from autopilot.core.control.depth import Applied, DepthSample, DsAdrcDepth

    def run(lanes):
        rng = np.random.default_rng(14)
        ctl = DsAdrcDepth(Params(), lanes)
        z = rng.uniform(0.0, 12.0, N)
        ctl.engage(DepthSample(z, 0.0))
        target = rng.uniform(0.0, 12.0, N)
        out = []
        for i in range(1, 200):
            z = z + rng.normal(0.0, 0.01, N) + (5.0 if i == 60 else 0.0)  # a 5 m jump: s1 past pi
            sample = DepthSample(z.copy(), i * H)
            if i == 40:
                sample.depth_m[3], target[6] = np.nan, np.inf
            with np.errstate(invalid="ignore"):
                tau = ctl.control(target, sample, Applied(rng.uniform(-20.0, 20.0, N)), H, i * H)
            j = ctl.info
            out += [tau, j.s1, j.s2, j.u0, j.alpha, j.valid, j.z3]
            target[6] = 5.0
        return out

    ref, got = both(run, "heading_law", "all_finite")
    close(ref, got)
    assert not ref[5 + 7 * 39][3] and ref[5 + 7 * 40][3]  # the bad lane was invalid for that step only
    assert max(np.nanmax(np.abs(ref[1 + 7 * k])) for k in range(199)) > np.pi  # where a wrap would show


def test_the_finite_test_of_lanes_equals_the_reference():
    from autopilot.core.lanes.elementwise import all_finite

    rng = np.random.default_rng(13)
    xs = [rng.normal(size=N) for _ in range(5)]
    xs[0][1], xs[2][3], xs[4][5], xs[1][6] = np.nan, np.inf, -np.inf, np.nan
    for args in (xs, xs[:1], (xs[0], 2.0, xs[1]), (xs[0], np.nan)):
        ref, got = both(lambda lanes: [all_finite(*args, lanes=lanes)], "all_finite")
        assert ref[0].dtype == got[0].dtype == bool and np.array_equal(ref[0], got[0])


@pytest.mark.parametrize("reverse_max", [1.0, 0.2])
def test_the_mixer_equals_the_reference(reverse_max):
    def run(lanes):
        rng = np.random.default_rng(5)
        mixer = Mixer(Params(), lanes)
        tau_u, tau_r = rng.uniform(-250, 250, N), rng.uniform(-90, 90, N)
        tau_u[:3], tau_r[3:6] = (np.nan, np.inf, -np.inf), (np.nan, np.inf, 0.0)
        tau_u[6:9] = 0.0
        m = mixer.mix(tau_u, tau_r, reverse_max)
        return list(asdict(m).values())

    ref, got = both(run, "mix")
    close(ref, got)
    assert all(a.dtype == b.dtype for a, b in zip(ref, got))


@pytest.mark.parametrize("given", [True, False])
@pytest.mark.parametrize("one_stbd, thrusters", [(False, 2), (True, 2), (True, 1)])
def test_the_thruster_health_equals_the_reference(given, one_stbd, thrusters):
    """Both thrusters on lanes, one value for every lane's second, and a lone thruster (the depth's)."""

    def run(lanes):
        rng = np.random.default_rng(6)
        health = ThrusterHealth(80.0, H, N, lanes=lanes, thrusters=thrusters)
        alive = np.ones(N, bool)
        for i in range(400):
            tp = rng.uniform(-85, 85, N) * (1 + np.sin(i / 20.0)) / 2
            ts = 0.0 if one_stbd else np.clip(rng.normal(0, 40, N), -80, 80)
            if i == 100:
                alive[:10] = False  # lanes whose mission completed
            sat = (np.abs(tp) >= 79.9) | (np.abs(ts) >= 79.9) if given else None
            health.update(tp, ts, sat, alive if i >= 100 else True)
        return health.side, health.reversals, health.sq, health.last, health.sat_steps, health.steps

    ref, got = both(run, "health_update")
    close(ref, got)
    assert all(np.array_equal(a, b) for a, b in zip(ref, got) if a.dtype.kind == "i")


def test_a_batch_of_vehicles_with_ideal_and_drawn_nav_equals_the_reference():
    """Ideal nav takes the per-tick ESO updates, drawn nav the timed corrections, the depth its
    own step: every slot runs. The depth's figures to the bit."""
    from sitl.plant.sensors import draw_conditions
    from sitl.scenarios.scenario import load_scenario
    from sitl.sim.closed_loop import monte_carlo_inputs, simulate_batch

    sc = replace(load_scenario("paper-dive"), max_time_s=12.0)
    speed, direction, factors = monte_carlo_inputs(12, 7)
    drawn = draw_conditions(12, np.random.default_rng(8))
    depths = {}

    def run(lanes):
        out = []
        for kw in ({}, {"nav_lanes": drawn}):
            b = simulate_batch(sc, "ds-adrc", speed, direction, factors, lanes=lanes, **kw)
            depths.setdefault(lanes is REFERENCE, []).append(b.depth)
            out.append([asdict(m) for m in b.metrics])
        return out

    ref = run(REFERENCE)
    lanes, calls = counting()
    got = run(lanes)
    assert all(n > 0 for n in calls.values()), calls
    assert depths[True] == depths[False] and all(d is not None for d in depths[True])
    for a, b in zip(sum(ref, []), sum(got, [])):
        assert a.keys() == b.keys()
        for key in a:
            if isinstance(a[key], float):
                assert b[key] == pytest.approx(a[key], rel=1e-9, abs=1e-12, nan_ok=True), key
            else:
                assert a[key] == b[key], key


def test_the_depth_loops_step_on_lanes_is_the_references_to_the_bit():
    """DepthLoop.step_lanes through the compiled depth_step against the reference: samples at
    10 Hz 50 ms late with noise, a lane not running for a while (engaged afresh),
    a NaN sample on one lane and a NaN target on another (the step undone there), a lane asked
    far beyond the thruster's limit, and every lane's samples stopping for longer than
    NAV_PRED_MAX (the estimates coast). Every output, the limit flags and the state bitwise."""
    from autopilot.core.control.depth import DepthLoop, DepthSample

    def run(lanes):
        rng = np.random.default_rng(11)
        p = Params().replace(NAV_PRED_MAX=0.5)
        loop = DepthLoop(p, lanes)
        z = rng.uniform(1.0, 5.0, N)
        sample = DepthSample(z.copy(), 0.0)
        rows = []
        for i in range(400):
            t = i * H
            if i % 5 == 0 and not 200 <= i < 260:  # a sample every 0.1 s, none for 1.2 s at 4 s
                sample = DepthSample(z + rng.normal(0.0, 0.002, N), max(t - 0.05, 0.0))
            target = np.full(N, 3.0)
            target[7] = 40.0 if i > 50 else 3.0  # far below: the thruster at its limit
            y = sample.depth_m.copy()
            if i == 120:
                y[3], target[4] = np.nan, np.nan
            run = np.ones(N, bool)
            run[9] = not 80 <= i < 150
            out = loop.step_lanes(target, DepthSample(y, sample.t_s), t, H, run)
            z = z + H * 0.05 * np.tanh(np.asarray(out.applied.tau_z_n, float))
            c = loop.ctl
            rows.append((out.rpm, out.tau_z_cmd, out.applied.tau_z_n, out.applied.hi, out.applied.lo,
                         out.info.s1, out.info.s2, out.info.u0, out.info.out, out.info.valid,
                         c.td.v1, c.td.v2, c.eso.z1, c.eso.z2, c.eso.z3, c.eso.t_obs, c.alpha))  # fmt: skip
        return rows

    ref, got = both(run, "depth_step")
    for i, (a, b) in enumerate(zip(ref, got)):
        for x, y in zip(a, b):
            assert np.array_equal(np.broadcast_to(x, (N,)), np.broadcast_to(y, (N,)), equal_nan=True), i
    assert np.any(ref[300][3]) and not np.all(ref[120][9]) and np.all(ref[121][9])  # (a limit hit, a step undone)


def test_cos_sin_on_lanes_is_numpys_to_the_bit():
    """The paired loop against np.cos and np.sin: headings, angles far out (range reduction),
    zeros of either sign, infinities and NaN; and through the rotation that uses it."""
    from autopilot.core.geometry.angles import body_to_ne, heading_cs

    rng = np.random.default_rng(12)
    x = np.concatenate(
        [rng.uniform(-np.pi, np.pi, 2000), rng.uniform(-1e6, 1e6, 500), [0.0, -0.0, np.inf, -np.inf, np.nan, 1e300]]
    )
    lanes, calls = counting()
    c, s = heading_cs(x, lanes)
    assert calls["cos_sin"] == 1
    u, v = rng.uniform(-2.0, 2.0, (2, x.size))
    with np.errstate(invalid="ignore"):  # (cos and sin of an infinity)
        assert np.array_equal(c, np.cos(x), equal_nan=True) and np.array_equal(s, np.sin(x), equal_nan=True)
        assert np.array_equal(np.signbit(s), np.signbit(np.sin(x)))  # (sin -0.0 is -0.0)
        for a, b in zip(body_to_ne(u, v, x, heading_cs(x, lanes)), body_to_ne(u, v, x)):
            assert np.array_equal(a, b, equal_nan=True)


def test_the_compiled_backend_fills_every_field_and_the_reference_none():
    assert all(getattr(compiled_pilot.lane_backend(), k) is not None for k in LaneBackend.names())
    assert all(getattr(REFERENCE, k) is None for k in LaneBackend.names())
    assert set(compiled_pilot.KERNELS) == set(LaneBackend.names())


def test_importing_the_simulator_installs_nothing():
    """A pilot built without a backend runs the reference even after the simulator is imported:
    no kernel reaches it by a side effect (two pilots in a process may run two backends)."""
    import sitl.sim.closed_loop  # noqa: F401
    from autopilot.core.pilot import Pilot

    pilot = Pilot()
    assert pilot.lanes is REFERENCE and pilot.mixer.lanes is REFERENCE
    assert pilot.heading_ctl.lanes is REFERENCE and pilot.heading_ctl.eso.lanes is REFERENCE


def test_the_observer_schedule_on_lanes():
    """DS-ADRC's NAV_SCHED on lanes: the channel statistics (interval, noise) and the bandwidth
    scale and tau11 they give, lanes at 5, 10 and 50 Hz with noise, a gap, a lane never ok."""
    from autopilot.core.control.ds_adrc import DsAdrcHeading, DsAdrcSurge

    rng = np.random.default_rng(7)
    rate = np.where(np.arange(N) % 3 == 0, 5.0, np.where(np.arange(N) % 3 == 1, 10.0, 50.0))
    sigma = rng.uniform(0.0, 0.02, N)

    def run(lanes):
        heading, surge = DsAdrcHeading(Params(), lanes), DsAdrcSurge(Params(), lanes)
        heading.reset(np.zeros(N), np.zeros(N), np.zeros(N))
        surge.reset(np.zeros(N), np.zeros(N))
        noise = np.random.default_rng(8)
        t_meas = np.zeros(N)
        tau_r = tau_u = np.zeros(N)
        for k in range(1, 400):
            t = k * H
            due = (np.floor(t * rate + 1e-9) > np.floor((t - H) * rate + 1e-9)) & ~(
                (t > 3.0) & (t < 4.5) & (rate == 5.0)
            )
            t_meas = np.where(due, t, t_meas)
            y = 0.2 * np.sin(0.3 * t_meas) + sigma * noise.normal(size=N)
            u = 1.0 + 0.5 * sigma * noise.normal(size=N)
            ok = np.arange(N) != 5
            tau_r = heading.step(np.full(N, 0.1), np.where(ok, y, np.nan), np.zeros(N), tau_r, H, t, t_meas)
            tau_u = surge.step(np.full(N, 1.0), u, tau_u, H, t, t_meas)
        hs, ss = heading.stats, surge.stats
        return (
            hs.interval_s,
            hs.abs_d,
            hs.n_d,
            np.broadcast_to(heading.eso.scale, (N,)),
            np.broadcast_to(heading.tau_now, (N,)),
            ss.interval_s,
            ss.abs_d,
            np.broadcast_to(surge.eso.scale, (N,)),
            tau_r,
            tau_u,
        )

    ref, got = both(run, "channel_schedule")
    close(ref, got)
    assert np.ptp(ref[3]) > 0.1 and np.ptp(ref[4]) > 0.05  # the lanes really were scheduled apart
