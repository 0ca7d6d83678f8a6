"""The fixed-rate loop against a fake clock: deadlines, skipped ticks, overrun counting."""

import asyncio

import pytest

from autopilot.runtime.loop import FixedRateLoop


class FakeClock:
    """Time moves only when someone sleeps or a step 'takes' time."""

    def __init__(self):
        self.t = 100.0

    def now(self):
        return self.t

    async def sleep_until(self, t):
        self.t = max(self.t, t)
        await asyncio.sleep(0)


def test_ticks_land_on_the_deadlines():
    clock = FakeClock()
    seen = []
    loop = FixedRateLoop(clock, 0.02, seen.append)
    asyncio.run(loop.run(ticks=50))
    assert seen == [100.0 + 0.02 * k for k in range(50)]
    assert loop.stats.overruns == 0 and loop.stats.skipped == 0 and max(loop.lateness) == 0.0


def test_a_slow_step_is_an_overrun_and_missed_ticks_are_skipped_not_bunched():
    clock = FakeClock()
    seen = []

    def step(t):
        seen.append(round(t - 100.0, 6))
        if len(seen) == 3:
            clock.t += 0.065  # this step takes 3+ periods

    loop = FixedRateLoop(clock, 0.02, step)
    asyncio.run(loop.run(ticks=6))
    assert seen[:3] == [0.0, 0.02, 0.04]
    # the 4th tick starts late at 0.105, inside the slot of 0.10; then back on the 0.02 grid
    assert seen[3] == 0.105 and seen[4:] == [0.12, 0.14]
    assert loop.stats.skipped == 2 and loop.stats.overruns == 2 and loop.stats.overruns_in_a_row == 0


def test_links_are_quiet_from_just_before_each_deadline_until_the_step_is_done():
    clock = FakeClock()
    events = []

    def step(t):
        events.append(("step", round(t - 100.0, 6)))
        if len(events) == 5:
            raise RuntimeError("a step that fails")

    loop = FixedRateLoop(
        clock, 0.02, step, quiet=lambda on: events.append((on, round(clock.t - 100.0, 6))), quiet_s=0.003
    )
    try:
        asyncio.run(loop.run(ticks=3))
    except RuntimeError:
        pass
    # tick 0 is due at once (its window starts in the past); then 3 ms before each deadline
    assert events[:6] == [(True, 0.0), ("step", 0.0), (False, 0.0), (True, 0.017), ("step", 0.02), (False, 0.02)]
    assert events[-1][0] is False  # a step that raises still ends the quiet window


def test_a_paused_tcp_link_loses_nothing(tmp_path):
    """pause_reading holds a GCS's frames in the kernel; resuming delivers every one, in order."""
    from helpers import free_port
    from pymavlink.dialects.v20 import common as mavlink

    from autopilot.runtime.links import LinkManager

    async def main():
        got = []
        port = free_port(1)
        lm = LinkManager([f"tcpin:127.0.0.1:{port}"], 1, 1, lambda m, p: got.append(m.seq))
        await lm.start()
        reader, writer = await asyncio.open_connection("127.0.0.1", port)
        sender = mavlink.MAVLink(None, 255, 190)
        while not lm._tcp:
            await asyncio.sleep(0.01)
        lm.pause_reading(True)
        for k in range(300):
            writer.write(bytes(mavlink.MAVLink_mission_item_reached_message(k).pack(sender)))
        await writer.drain()
        await asyncio.sleep(0.2)
        paused_got = len(got)
        lm.pause_reading(False)
        for _ in range(100):
            if len(got) == 300:
                break
            await asyncio.sleep(0.02)
        writer.close()
        await lm.close()
        return paused_got, got

    paused_got, got = asyncio.run(main())
    assert paused_got == 0
    assert got == list(range(300))


def test_a_read_already_queued_when_the_pause_came_is_parsed_only_after_the_resume():
    """The event loop may run a read it queued before the pause; its frames wait, unparsed, and
    come out after the resume, before anything read later, in order."""
    from pymavlink.dialects.v20 import common as mavlink

    from autopilot.runtime.links import LinkManager, LinkSpec, _Tcp

    sender = mavlink.MAVLink(None, 255, 190)

    def frame(k):
        return bytes(mavlink.MAVLink_mission_item_reached_message(k).pack(sender))

    async def main():
        got = []
        lm = LinkManager([], 1, 1, lambda m, p: got.append(m.seq))
        proto = _Tcp(lm, LinkSpec.parse("tcpin:127.0.0.1:5760"))
        proto.link = lm._new_link(proto.spec, lambda data: None)
        lm.pause_reading(True)
        for k in range(3):  # three reads the loop had queued
            data = frame(k)
            proto._buf[: len(data)] = data
            proto.buffer_updated(len(data))
        during = list(got)
        lm.pause_reading(False)
        right_after = list(got)  # the resume itself parses nothing (it runs inside the tick)
        await asyncio.sleep(0)
        data = frame(3)
        proto._buf[: len(data)] = data
        proto.buffer_updated(len(data))
        return during, right_after, got

    during, right_after, got = asyncio.run(main())
    assert during == [] and right_after == []
    assert got == [0, 1, 2, 3]


def test_the_step_sees_its_own_ticks_lateness_and_period():
    """The control log writes these from inside the step: they must be this tick's, not the last."""

    class LateClock(FakeClock):
        async def sleep_until(self, t):
            late = 0.004 if abs(t - 100.06) < 1e-9 else 0.0  # tick 3 wakes 4 ms late
            self.t = max(self.t, t + late)
            await asyncio.sleep(0)

    clock = LateClock()
    seen = []
    loop = FixedRateLoop(clock, 0.02, lambda t: seen.append((loop.stats.last_late_s, loop.stats.last_period_s)))
    asyncio.run(loop.run(ticks=5))
    late = [round(x * 1e3, 6) for x, _ in seen]
    period = [round(p * 1e3, 6) for _, p in seen[1:]]
    assert late == [0.0, 0.0, 0.0, 4.0, 0.0]
    assert period == [20.0, 20.0, 24.0, 16.0]


def test_reads_from_the_next_quiet_window_on_wait_even_before_the_loop_wakes_to_pause():
    """The loop task may wake late, behind the very reads it should pause; those reads see the
    time themselves: from ``hold_from`` on they are held, and come out after the resume."""
    from pymavlink.dialects.v20 import common as mavlink

    from autopilot.runtime.links import LinkManager, LinkSpec, _Tcp

    sender = mavlink.MAVLink(None, 255, 190)
    now = [5.0]

    def read(proto, k):
        data = bytes(mavlink.MAVLink_mission_item_reached_message(k).pack(sender))
        proto._buf[: len(data)] = data
        proto.buffer_updated(len(data))

    async def main():
        got = []
        lm = LinkManager([], 1, 1, lambda m, p: got.append(m.seq), clock=lambda: now[0])
        proto = _Tcp(lm, LinkSpec.parse("tcpin:127.0.0.1:5760"))
        proto.link = lm._new_link(proto.spec, lambda data: None)
        lm.hold_from = 10.0
        read(proto, 0)  # before the window: parsed at once
        now[0] = 10.0
        read(proto, 1)  # the window has begun; nobody has paused yet
        read(proto, 2)
        before_resume = list(got)
        lm.hold_from = 30.0  # what the loop sets after its step, then resumes
        lm.pause_reading(True)
        lm.pause_reading(False)
        await asyncio.sleep(0)
        read(proto, 3)
        return before_resume, got

    before_resume, got = asyncio.run(main())
    assert before_resume == [0]
    assert got == [0, 1, 2, 3]


def test_the_loop_tells_when_the_next_quiet_window_starts():
    clock = FakeClock()
    seen = []
    loop = FixedRateLoop(clock, 0.02, lambda t: None, quiet=lambda q: seen.append((q, loop.next_quiet)))
    asyncio.run(loop.run(ticks=3))
    resumes = [round(t - 100.0, 6) for q, t in seen if q is False]
    assert resumes == [0.017, 0.037, 0.057]  # each deadline + 20 ms - 3 ms


@pytest.mark.parametrize("precise", ["timerfd", "spin"])
def test_the_wall_clock_never_wakes_before_the_deadline(precise):
    """timerfd (the kernel wakes the loop 0.3 ms early, it yields the rest) or the millisecond
    sleep plus a spin: either way a deadline is never missed on the early side."""
    import time

    from autopilot.runtime.loop import WallClock

    clock = WallClock(precise=precise)
    assert clock.method == precise or (precise == "timerfd" and clock.method == "spin")  # no timerfd: spin

    async def run():
        early = []
        t0 = time.monotonic() + 0.01
        for k in range(50):
            d = t0 + k * 0.0037  # deadlines off any millisecond grid
            await clock.sleep_until(d)
            early.append(time.monotonic() - d)
            await clock.sleep_near(d + 0.002)
        return early

    lateness = asyncio.run(run())
    clock.close()
    assert min(lateness) >= 0.0


def test_a_loop_on_the_wall_clock_stops_while_it_sleeps():
    from autopilot.runtime.loop import FixedRateLoop, WallClock

    clock = WallClock()

    async def run():
        loop = FixedRateLoop(clock, 10.0, lambda t: None)  # a tick every 10 s: it is asleep
        task = asyncio.create_task(loop.run())
        await asyncio.sleep(0.05)
        loop.stop()
        await asyncio.wait_for(task, 2.0)
        return loop.stats.ticks

    assert asyncio.run(run()) == 1
    clock.close()


def test_the_loop_wakes_for_the_quiet_window_only_after_a_busy_period():
    clock = FakeClock()
    events = []
    busy = iter([False, True, False])
    loop = FixedRateLoop(
        clock,
        0.02,
        lambda t: events.append(("step", round(t - 100.0, 6))),
        quiet=lambda on: events.append((on, round(clock.t - 100.0, 6))),
        quiet_s=0.003,
        busy=lambda: next(busy),
    )
    asyncio.run(loop.run(ticks=3))
    # idle: no wake 3 ms ahead, the window still ends after the step (links resume, GCS tick)
    assert events == [
        ("step", 0.0),
        (False, 0.0),
        (True, 0.017),
        ("step", 0.02),
        (False, 0.02),
        ("step", 0.04),
        (False, 0.04),
    ]


@pytest.mark.parametrize("start_ms", [0, 10760, 123456])
def test_on_sitls_clock_each_step_is_answered_in_that_step(start_ms):
    """SITL's lockstep: the simulator says its time in whole ms (SYSTEM_TIME) and waits for the
    tick of that step. Started after the simulator (t0 not 0), t0 + k h lies a hair above
    k h ms for 5-12 % of k: the tick must still come in the step, not one step later."""
    from autopilot.runtime.loop import SimClock

    clock = SimClock()
    clock.advance(start_ms * 1e-3)  # the simulator was ahead when the loop started
    ticked = []
    loop = FixedRateLoop(clock, 0.02, ticked.append)
    late = []

    async def simulator():
        task = asyncio.ensure_future(loop.run())
        await asyncio.sleep(0)
        for k in range(1, 2001):
            n = len(ticked)
            clock.advance((start_ms + 20 * k) * 1e-3)
            for _ in range(5):  # the loop's tick runs within a few passes of the event loop
                await asyncio.sleep(0)
            if len(ticked) != n + 1:
                late.append(k)
        loop.stop()
        await task

    asyncio.run(simulator())
    assert late == [] and loop.stats.skipped == 0
