"""The fixed-rate control loop on asyncio, against absolute deadlines, with its own statistics.

Tick k is due at t0 + k h. The event loop's selector rounds timeouts up to whole milliseconds,
so a plain ``asyncio.sleep(h)`` loop wakes 1-2 ms late and drifts. :class:`WallClock` instead
arms a Linux timerfd at the absolute deadline (CLOCK_MONOTONIC, nanoseconds) and waits for it
to become readable in the event loop: the kernel wakes the loop on time, nothing spins. Where
timerfd is missing it sleeps until a little before the deadline and yields until the deadline
itself (the spin costs CPU: ~9 % of a core at 50 Hz on the development machine). A tick that starts more than
one period late, or whose step outlasts the period, is an overrun; missed deadlines are skipped,
not caught up in a burst. The clock is injected: :class:`WallClock` (monotonic) on a vehicle,
SITL's simulation clock in SITL.
"""

from __future__ import annotations

import asyncio
import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float: ...

    async def sleep_until(self, t: float) -> None: ...


class _TimerFd:
    """A Linux timerfd on CLOCK_MONOTONIC (time.monotonic's clock), armed at absolute times."""

    CLOCK_MONOTONIC, TFD_TIMER_ABSTIME = 1, 1
    TFD_NONBLOCK, TFD_CLOEXEC = 0o4000, 0o2000000

    def __init__(self):
        import ctypes
        import os

        class _Timespec(ctypes.Structure):
            _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]

        class _Itimerspec(ctypes.Structure):
            _fields_ = [("it_interval", _Timespec), ("it_value", _Timespec)]

        self._os = os
        self._libc = libc = ctypes.CDLL(None, use_errno=True)
        self._spec = _Itimerspec()
        self._ref = ctypes.byref(self._spec)
        fd = libc.timerfd_create(self.CLOCK_MONOTONIC, self.TFD_NONBLOCK | self.TFD_CLOEXEC)
        if fd < 0:
            raise OSError(ctypes.get_errno(), "timerfd_create failed")
        self.fd = fd

    def arm(self, t: float) -> None:
        sec = math.floor(t)
        self._spec.it_value.tv_sec, self._spec.it_value.tv_nsec = sec, max(1, int((t - sec) * 1e9))
        if self._libc.timerfd_settime(self.fd, self.TFD_TIMER_ABSTIME, self._ref, None) != 0:
            raise OSError("timerfd_settime failed")

    def drain(self) -> None:
        try:
            self._os.read(self.fd, 8)  # the expiration count
        except BlockingIOError:
            pass

    def close(self) -> None:
        self._os.close(self.fd)


class WallClock:
    """time.monotonic, with a sleep that lands on the deadline instead of after it.

    ``precise``: "timerfd" (default where Linux has it: the kernel wakes the loop
    ``timer_spin_s`` before the deadline, ~0.1-0.3 ms early enough for a VM's wake-up latency,
    and it yields the rest), or "spin" (asyncio's millisecond sleep to ``spin_s`` before the
    deadline, then yield until it).
    """

    def __init__(self, spin_s: float = 0.0015, precise: str = "timerfd", timer_spin_s: float = 0.0003):
        self.spin_s = spin_s
        self.timer_spin_s = timer_spin_s
        self._timer: _TimerFd | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._waiter: asyncio.Future | None = None
        self._target = -math.inf
        if precise == "timerfd":
            try:
                self._timer = _TimerFd()
            except (OSError, AttributeError):
                self._timer = None  # not Linux: spin instead
        self.method = "timerfd" if self._timer is not None else "spin"

    def now(self) -> float:
        return time.monotonic()

    async def sleep_until(self, t: float) -> None:
        if self._timer is not None:
            return await self._sleep_timerfd(t)
        delay = t - time.monotonic() - self.spin_s
        if delay > 0:
            await asyncio.sleep(delay)
        while time.monotonic() < t:
            await asyncio.sleep(0)  # yield to the links while we wait the last ~1 ms

    async def sleep_near(self, t: float) -> None:
        """Sleep until about t, without the final spin: for waits that need no precision."""
        if self._timer is None:
            delay = t - time.monotonic()
            if delay > 0:
                await asyncio.sleep(delay)
        elif time.monotonic() < t:
            await self._wait_timer(t)

    async def _sleep_timerfd(self, t: float) -> None:
        wake = t - self.timer_spin_s
        if time.monotonic() < wake:
            await self._wait_timer(wake)
        while time.monotonic() < t:
            await asyncio.sleep(0)  # the last fraction of a millisecond: yield to the links

    async def _wait_timer(self, t: float) -> None:
        loop = asyncio.get_running_loop()
        if self._loop is not loop:  # first use on this event loop: watch the timer's fd
            if self._loop is not None and not self._loop.is_closed():
                self._loop.remove_reader(self._timer.fd)
            loop.add_reader(self._timer.fd, self._fired)
            self._loop = loop
        self._timer.drain()  # an expiry left from an earlier, abandoned sleep
        self._waiter, self._target = loop.create_future(), t
        self._timer.arm(t)
        try:
            await self._waiter
        finally:
            self._waiter = None

    def _fired(self) -> None:
        self._timer.drain()
        w = self._waiter
        if w is not None and not w.done() and time.monotonic() >= self._target:
            w.set_result(None)

    def close(self) -> None:
        if self._timer is not None:
            if self._loop is not None and not self._loop.is_closed():
                self._loop.remove_reader(self._timer.fd)
            self._timer.close()
            self._timer = None


@dataclass
class LoopStats:
    ticks: int = 0
    overruns: int = 0
    overruns_in_a_row: int = 0
    skipped: int = 0
    last_period_s: float = math.nan  # start to start, this tick's during its step
    last_late_s: float = math.nan  # this tick's start after its deadline, during its step
    last_step_s: float = math.nan  # the previous step's duration
    max_lateness_s: float = 0.0

    def summary(self, window: deque) -> dict:
        if not window:
            return {"ticks": self.ticks, "overruns": self.overruns}
        lat = sorted(window)
        p = lambda q: lat[min(len(lat) - 1, int(q * len(lat)))]  # noqa: E731
        return {
            "ticks": self.ticks,
            "overruns": self.overruns,
            "skipped": self.skipped,
            "lateness_mean_ms": 1e3 * sum(lat) / len(lat),
            "lateness_p99_ms": 1e3 * p(0.99),
            "lateness_max_ms": 1e3 * lat[-1],
            "last_period_ms": 1e3 * self.last_period_s,
        }


class FixedRateLoop:
    """``step(t)`` every ``period_s`` of ``clock``.

    ``quiet(True)`` is called ``quiet_s`` before each deadline and ``quiet(False)`` after the
    step: the app pauses reading its GCS links in that window, so a flood of requests cannot
    run into the tick (the links get the rest of the period; nothing is lost, the kernel holds
    what arrives meanwhile). ``next_quiet`` is the clock time the next window starts, set
    before ``quiet(False)``, so the links can pause on time even if the loop wakes late.
    ``busy()`` (default: always) says whether the window needs the loop to wake for it: the
    app's links pause themselves on their first read from ``next_quiet`` on anyway, so with
    idle links the extra wake-up per tick only costs CPU; under a flood waking on time to pause
    them all at once keeps the tick's lateness lower (docs/reliability.md).
    """

    def __init__(
        self,
        clock: Clock,
        period_s: float,
        step: Callable[[float], None],
        window: int = 3000,
        quiet: Callable[[bool], None] | None = None,
        quiet_s: float = 0.003,
        busy: Callable[[], bool] | None = None,
    ):
        self.clock = clock
        self.period_s = period_s
        self.step = step
        self.quiet, self.quiet_s, self.busy = quiet, quiet_s, busy
        self.stats = LoopStats()
        self.lateness: deque = deque(maxlen=window)  # s after each deadline the step started
        self.next_quiet = math.inf
        self._stop = False
        self._task: asyncio.Task | None = None

    def stop(self) -> None:
        """End ``run`` now, even while it waits for a clock that no longer moves (a simulator that
        stopped ticking): the wait is cancelled; a step in progress is never interrupted."""
        self._stop = True
        task = self._task
        if task is not None and not task.done() and task is not asyncio.current_task():
            task.cancel()

    async def run(self, ticks: int | None = None) -> None:
        self._task = asyncio.current_task()
        try:
            await self._run(ticks)
        except asyncio.CancelledError:
            if not self._stop:  # cancelled by someone else: pass it on
                raise
            self._task.uncancel()  # our own stop(): the task goes on to close down cleanly
        finally:
            self._task = None

    async def _run(self, ticks: int | None) -> None:
        clock, h = self.clock, self.period_s
        t0 = clock.now()
        k = 0
        last_start = math.nan
        while not self._stop and (ticks is None or self.stats.ticks < ticks):
            deadline = t0 + k * h
            if self.quiet is not None and (self.busy is None or self.busy()):
                await getattr(clock, "sleep_near", clock.sleep_until)(deadline - self.quiet_s)
                self.quiet(True)
            await clock.sleep_until(deadline)
            start = clock.now()
            late = start - deadline
            skipped = late >= h
            if skipped:  # woke a whole period (or more) late: skip the missed ticks
                missed = int(late // h)
                self.stats.skipped += missed
                k += missed
                deadline = t0 + k * h
                late = start - deadline
            st = self.stats
            st.last_period_s = start - last_start
            st.last_late_s = late
            last_start = start
            try:
                self.step(start)
            finally:
                if self.quiet is not None:
                    self.next_quiet = deadline + h - self.quiet_s
                    self.quiet(False)
            end = clock.now()
            st.ticks += 1
            st.last_step_s = end - start
            st.max_lateness_s = max(st.max_lateness_s, late)
            self.lateness.append(late)
            if skipped or late + st.last_step_s > h:  # missed a deadline, or ran into the next one
                st.overruns += 1
                st.overruns_in_a_row += 1
            else:
                st.overruns_in_a_row = 0
            k += 1


class SimClock:
    """SITL's clock: time is what the simulator last said it is (ODOMETRY / SYSTEM_TIME).

    ``sleep_until(t)`` returns once the simulator's time has reached t, so the control loop
    runs at 50 Hz of simulated time however fast or slow the simulator goes. SYSTEM_TIME says
    whole milliseconds: a deadline within half of one is reached (t0 + k h in floating point
    is a hair above the step's k h ms for 5-12 % of k once t0 is not 0, and the tick waited a
    step: SITL's lockstep went on without the autopilot's answer, which a loaded machine, on
    which the simulator is ahead when the loop starts, made common).
    """

    RESOLUTION_S = 1e-3  # SYSTEM_TIME's time_boot_ms

    def __init__(self, start: float = 0.0):
        self.t = start
        self._event = asyncio.Event()

    def now(self) -> float:
        return self.t

    def advance(self, t: float) -> None:
        if t > self.t:
            self.t = t
            self._event.set()

    async def sleep_until(self, t: float) -> None:
        while self.t < t - 0.5 * self.RESOLUTION_S:
            self._event.clear()
            await self._event.wait()
