"""The identification manoeuvre (core.guidance.sysid) and SYSID mode (core.vehicle.modes.SysidMode): the schedule
against its table, the excitation each segment gives, and how the mode ends."""

import math
from dataclasses import replace

import pytest
from test_behaviour import ARM, MAX_N, Sim, said

from autopilot.config import Params
from autopilot.core.guidance.sysid import (
    DURATION_S,
    HEAVE_SEGMENTS,
    PRBS_S,
    SETTLE_MEAN_S,
    SETTLE_S,
    SURGE_LEVELS,
    SURGE_STEP_S,
    TOTAL_S,
    Manoeuvre,
    Segment,
    SysidSettings,
    prbs_switches,
)
from autopilot.core.vehicle.events import Cause, Kind
from autopilot.core.vehicle.failsafes import Failsafe as F
from autopilot.core.vehicle.modes import Mode

S = SysidSettings.from_params(Params())


def test_the_settings_come_from_the_parameters():
    p = Params().replace(SID_MOMENT=25.0, SID_SPEED=0.7, SID_ZZ_DEG=20.0, SID_RADIUS=50.0)
    s = SysidSettings.from_params(p)
    assert s.moment_nm == pytest.approx(0.25 * 2.0 * ARM * MAX_N)  # a quarter of the pair's full moment
    assert (s.speed_ms, s.radius_m) == (0.7, 50.0) and s.zigzag_rad == pytest.approx(math.radians(20.0))


def test_the_segments_follow_each_other_for_their_durations_then_it_is_done():
    m = Manoeuvre(S, 10.0, 0.3)
    t, seen = 10.0, []
    while t < 10.0 + TOTAL_S + 1.0:
        ex = m.step(t, 0.3, 8.0)
        if ex.done:
            break
        if not seen or seen[-1][0] is not ex.segment:
            seen.append((ex.segment, t))
        t += 0.02
    horizontal = [s for s in Segment if s not in HEAVE_SEGMENTS]  # no depth measured: no heave segments
    assert [s for s, _ in seen] == horizontal
    starts = [t0 - 10.0 for _, t0 in seen]
    expected = [sum(DURATION_S[s] for s in horizontal[:i]) for i in range(len(horizontal))]
    assert starts == pytest.approx(expected, abs=0.021)
    assert t - 10.0 == pytest.approx(TOTAL_S, abs=0.021) and TOTAL_S <= 600.0  # the ten minutes


def test_with_a_depth_the_heave_segments_come_last_dive_then_steps_with_a_force_prbs():
    m = Manoeuvre(S, 0.0, 0.3, heave=True)
    dive = m.step(TOTAL_S + 1.0, 0.3, 0.0)
    assert dive.segment is Segment.DIVE and dive.depth_d == S.heave_depth_m and dive.tau_z == 0.0
    assert (dive.psi_d, dive.speed_d) == (0.3, 0.0)  # heading held at rest
    t0 = TOTAL_S + DURATION_S[Segment.DIVE]
    heave = [m.step(t0 + k * 0.02, 0.3, 0.0) for k in range(int(DURATION_S[Segment.HEAVE] / 0.02))]
    assert {ex.segment for ex in heave} == {Segment.HEAVE}
    assert {ex.depth_d for ex in heave} == {S.heave_depth_m + 1.0, S.heave_depth_m - 1.0}
    assert {abs(ex.tau_z) for ex in heave} == {S.heave_force_n} and len({ex.tau_z for ex in heave}) == 2
    assert m.step(t0 + DURATION_S[Segment.HEAVE] + 0.1, 0.3, 0.0).done
    assert Manoeuvre(replace(S, heave_depth_m=0.0), 0.0, 0.3, heave=True).step(TOTAL_S + 1.0, 0.3, 0.0).done


def test_surge_steps_are_multiples_of_the_force_that_held_the_speed():
    m = Manoeuvre(S, 0.0, 0.0)
    t = 0.0
    while t < SETTLE_S:  # the settle holds heading 0 and SID_SPEED; what it took is averaged at its end
        ex = m.step(t, 0.0, 4.0 if t < SETTLE_S - SETTLE_MEAN_S else 8.0)
        assert (ex.psi_d, ex.speed_d, ex.tau_u, ex.tau_r) == (0.0, S.speed_ms, None, None)
        t += 0.02
    for k, level in enumerate(SURGE_LEVELS):
        ex = m.step(SETTLE_S + (k + 0.5) * SURGE_STEP_S, 0.1, 0.0)
        assert ex.segment is Segment.SURGE and ex.psi_d == 0.0  # heading held at the start's
        assert ex.tau_u == pytest.approx(level * 8.0) and ex.tau_r is None and math.isnan(ex.speed_d)
    assert min(SURGE_LEVELS) < 0.0 < max(SURGE_LEVELS)  # astern too: the astern ratio shows


def test_the_prbs_switches_after_one_to_four_seconds_and_is_the_same_every_flight():
    a = prbs_switches(60.0, 7)
    assert a == prbs_switches(60.0, 7) and len(a) > 10
    gaps = [b - c for b, c in zip(a[1:], a)] + [a[0]]
    assert set(gaps) <= set(PRBS_S) and len(set(gaps)) > 1


def test_yaw_segments_give_the_moment_open_loop_and_hold_their_speeds():
    m = Manoeuvre(S, 0.0, 0.0)
    m.step(0.0, 0.0, 8.0)
    start = SETTLE_S + DURATION_S[Segment.SURGE]
    slow = m.step(start + 0.5, 1.0, 0.0)
    fast = m.step(start + DURATION_S[Segment.YAW_SLOW] + 0.5, 1.0, 0.0)
    assert slow.segment is Segment.YAW_SLOW and fast.segment is Segment.YAW
    for ex, speed in ((slow, 0.5 * S.speed_ms), (fast, S.speed_ms)):
        assert abs(ex.tau_r) == pytest.approx(S.moment_nm) and ex.tau_u is None and ex.speed_d == speed
        assert math.isnan(ex.psi_d)  # the heading loop is open


def test_the_zigzag_reverses_the_moment_when_the_heading_passes_the_switch_angle():
    m = Manoeuvre(S, 0.0, 0.0)
    t0 = sum(DURATION_S[s] for s in (Segment.SETTLE, Segment.SURGE, Segment.YAW_SLOW, Segment.YAW))
    psi0 = 1.0
    zz = S.zigzag_rad
    signs = [
        math.copysign(1.0, m.step(t0 + 0.02 * i, psi, 0.0).tau_r)
        for i, psi in enumerate(
            [psi0, psi0 + 0.5 * zz, psi0 + 1.01 * zz, psi0 + 0.5 * zz, psi0 - 0.5 * zz, psi0 - 1.01 * zz, psi0]
        )
    ]
    assert signs == [1, 1, -1, -1, -1, 1, 1]


def test_the_spin_gives_no_surge_force_only_the_moment():
    m = Manoeuvre(S, 0.0, 0.0)
    ex = m.step(TOTAL_S - 1.0, 0.0, 0.0)
    assert ex.segment is Segment.SPIN and ex.tau_u == 0.0 and abs(ex.tau_r) == pytest.approx(S.moment_nm)


# -- the mode -------------------------------------------------------------------------------
def sysid_sim(**params):
    s = Sim(params=Params().replace(**params))
    return s.armed_in(Mode.SYSID)


def test_sysid_flies_the_manoeuvre_with_the_pilots_mixer_and_logs_its_segment():
    s = sysid_sim()
    s.t += 1.0  # the heading loop's first tick may ask for a moment; a second in, it holds 0 at heading 0
    inp_t = s.t + 0.02
    out = s.tick()
    assert out.pilot is not None and out.pilot.guidance.segment is Segment.SETTLE
    assert out.rpm_port > 0.0 and out.rpm_stbd > 0.0  # holding SID_SPEED from rest: both ahead
    from autopilot.core.vehicle.tick import TickInput

    rec = s.b.record(TickInput(inp_t, s.nav(), True, True), out)
    assert (rec.mode, rec.sysid) == ("SYSID", int(Segment.SETTLE))


def test_sysid_ends_in_hold_when_it_is_complete():
    s = sysid_sim()
    s.tick()
    s.t += TOTAL_S  # the schedule is over at the next tick
    out = s.tick()
    assert s.b.vehicle.mode is Mode.HOLD and (Kind.MODE, Cause.SYSID_COMPLETE, Mode.HOLD) in said(out)


def test_sysid_ends_in_hold_beyond_sid_radius():
    s = sysid_sim(SID_RADIUS=20.0)
    s.tick()
    s.x = 19.0
    s.tick()
    assert s.b.vehicle.mode is Mode.SYSID
    s.x = 21.0
    out = s.tick()
    assert s.b.vehicle.mode is Mode.HOLD and (Kind.MODE, Cause.SYSID_RADIUS, Mode.HOLD) in said(out)


def test_sysid_ends_in_hold_on_a_failsafe_even_one_that_only_reports():
    s = sysid_sim(FS_GCS_ACT=0)  # continue: in AUTO the mission would go on
    s.tick(gcs_age_s=0.0)
    out = s.tick(gcs_age_s=60.0)
    assert s.b.vehicle.mode is Mode.HOLD and (Kind.MODE, F.GCS, Mode.HOLD) in said(out)


def test_sysid_needs_a_position():
    s = Sim()
    s.tick()
    assert s.b.vehicle.set_mode(Mode.SYSID, s.b.health)[0] is None
    s = Sim()
    s.nav_fresh = False
    s.tick()
    assert s.b.vehicle.set_mode(Mode.SYSID, s.b.health)[0] == "SYSID refused: navigation not fresh"
