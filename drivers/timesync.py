"""Nav sample times on our clock, from the clocks of the senders: TIMESYNC, synchronised clocks, jitter. Pure.

A vehicle's nav samples are stamped on their sender's clock: a flight controller's boot clock in
ATTITUDE.time_boot_ms, an INS's in ODOMETRY.time_usec. The pilot needs each sample's *measurement*
time on our clock to know its age. :class:`NavClock` gives it, in one of three ways
(``navigation.time`` in the autopilot's YAML, :data:`TIME_MODES`):

- ``timesync`` (default): MAVLink's time synchronisation with each sender on the nav link, the
  protocol ArduPilot and PX4 run with companion computers. We send TIMESYNC requests (tc1 = 0,
  ts1 = our time in ns); a peer answers with tc1 = its own time (ns) and ts1 mirrored. The
  round trip gives the peer's clock offset (:class:`TimeSync`), and a stamp then maps to our
  clock with its true age, a constant latency included. Until a peer has answered, and for a
  peer that never does, its stamps go through the jitter correction (below) and a warning says
  once that a constant latency cannot be seen. A stamp that maps into the future or further back
  than ``max_age_s`` is not on the clock the peer answers TIMESYNC with: that stream falls back
  to the jitter correction, counted and warned once.
- ``synced``: the senders' clocks are ours already (NTP or PTP on the vehicle's network). Stamps
  are taken as they are, a Unix-time stamp (> 1e9 s) moved onto our clock by ``epoch_offset()``
  (Unix time minus our clock), and checked the same way: a stamp in the future or too old is
  refused as a time and the sample is timed by its arrival (counted, warned once).
- ``jitter``: ArduPilot's JitterCorrection only (:class:`StampMapper`): the offset is the
  smallest arrival - stamp seen, so a constant transport delay is absorbed and the sample is
  taken as fresh when it arrives. Right for a link of a few ms; wrong for a sender that states
  no processing delay and has one.

The wire (mavlink.io "Time Synchronization Protocol"; pymavlink's dialects carry version 1 of
the message, without target fields): responses are told from requests by tc1 != 0, and ours
from other systems' by their ts1, which must be one we sent (as ArduPilot filters them).
"""

from __future__ import annotations

import logging
import math
from collections import deque
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

LOG = logging.getLogger(__name__)

TIME_MODES = ("timesync", "synced", "jitter")
UNIX_AFTER_S = 1e9  # a stamp beyond this is Unix time (2001 on), below it time since boot (MAVLink's convention)


class StampMapper:
    """Sender timestamps (s) -> our clock (s), as ArduPilot's JitterCorrection. Pure.

    The offset is the smallest (arrival - stamp) seen, re-taken every ``convergence`` samples for
    drift; an estimate more than ``max_lag_s`` in the past is clamped there."""

    def __init__(self, max_lag_s: float = 0.5, convergence: int = 100):
        self.max_lag_s, self.convergence = max_lag_s, convergence
        self.offset: float | None = None
        self._min = math.inf
        self._count = 0

    def local(self, stamp_s: float, arrival_s: float) -> float:
        diff = arrival_s - stamp_s
        if self.offset is None or diff < self.offset:  # a stamp "from the future": the offset was too large
            self.offset = diff
        estimate = stamp_s + self.offset
        if estimate + self.max_lag_s < arrival_s:  # too far in the past: assume the largest lag
            estimate = arrival_s - self.max_lag_s
            self.offset = estimate - stamp_s
        self._min = min(self._min, diff) if self._count else diff
        self._count += 1
        if self._count == self.convergence:  # re-take the offset now and then: the clocks drift
            self.offset, self._count = self._min, 0
        return estimate


class TimeSync:
    """One peer's clock against ours from TIMESYNC round trips. Pure; times in s.

    Each answered request gives the peer's offset (its clock minus ours) at the middle of the
    round trip, within half the round-trip time. Samples with a round trip over ``max_rtt_s``
    are dropped (a queue on the link, not the clocks); the estimate is a straight line through
    the last ``window`` samples, weighted by 1/rtt^2 (a short round trip bounds the error best),
    its slope the drift (held within ``max_drift`` of 1). Once converged, a sample off the line by
    more than ``max_jump_s`` is refused; ``jump_count`` of them in a row mean the peer's clock
    jumped (a reboot) and the estimate starts again from them."""

    def __init__(
        self,
        max_rtt_s: float = 0.05,
        window: int = 20,
        converged_after: int = 3,
        max_drift: float = 500e-6,
        max_jump_s: float = 0.1,
        jump_count: int = 5,
    ):
        self.max_rtt_s, self.window, self.converged_after = max_rtt_s, window, converged_after
        self.max_drift, self.max_jump_s, self.jump_count = max_drift, max_jump_s, jump_count
        self.samples: deque[tuple[float, float, float]] = deque(maxlen=window)  # (our mid time, offset, rtt)
        self.counters = {"samples": 0, "slow": 0, "off_line": 0, "resets": 0}
        self._off_line: list[tuple[float, float, float]] = []
        self._fit = (0.0, 0.0, 0.0)  # t_ref (ours), offset at t_ref, drift (s/s)
        self.last_rtt_s = math.nan

    @property
    def converged(self) -> bool:
        return len(self.samples) >= self.converged_after

    @property
    def drift(self) -> float:
        """How much faster the peer's clock runs than ours (s/s)."""
        return self._fit[2]

    def offset_at(self, t_s: float) -> float:
        """The peer's clock minus ours at our time ``t_s``."""
        t_ref, off, drift = self._fit
        return off + drift * (t_s - t_ref)

    def to_local(self, peer_s: float) -> float:
        """A time on the peer's clock as ours."""
        t_ref, off, drift = self._fit
        return t_ref + (peer_s - off - t_ref) / (1.0 + drift)

    def add(self, sent_s: float, peer_s: float, received_s: float) -> bool:
        """One round trip: our request sent at ``sent_s``, the peer's clock ``peer_s`` in the answer,
        the answer received at ``received_s``. True when the sample was taken into the estimate."""
        rtt = received_s - sent_s
        self.last_rtt_s = rtt
        if not (0.0 <= rtt <= self.max_rtt_s) or not math.isfinite(peer_s):
            self.counters["slow"] += 1
            return False
        mid = sent_s + 0.5 * rtt
        sample = (mid, peer_s - mid, rtt)
        if self.converged and abs(sample[1] - self.offset_at(mid)) > self.max_jump_s:
            self.counters["off_line"] += 1
            self._off_line.append(sample)
            if len(self._off_line) < self.jump_count:
                return False
            LOG.warning(
                "timesync: the peer's clock jumped by %+.3f s; estimate started again", sample[1] - self.offset_at(mid)
            )
            self.samples.clear()
            self.samples.extend(self._off_line)
            self.counters["resets"] += 1
        else:
            self.samples.append(sample)
        self._off_line.clear()
        self.counters["samples"] += 1
        self._refit()
        return True

    def _refit(self) -> None:
        ts = [s[0] for s in self.samples]
        offs = [s[1] for s in self.samples]
        ws = [1.0 / (s[2] + 1e-4) ** 2 for s in self.samples]
        wsum = sum(ws)
        t_ref = sum(w * t for w, t in zip(ws, ts)) / wsum
        o_ref = offs[-1] + sum(w * (o - offs[-1]) for w, o in zip(ws, offs)) / wsum  # (large offsets: no cancellation)
        stt = sum(w * (t - t_ref) ** 2 for w, t in zip(ws, ts))
        drift = 0.0
        if ts[-1] - ts[0] >= 1.0 and stt > 0.0:  # a slope needs samples spread in time
            drift = sum(w * (t - t_ref) * (o - o_ref) for w, t, o in zip(ws, ts, offs)) / stt
            drift = min(max(drift, -self.max_drift), self.max_drift)
        self._fit = (t_ref, o_ref, drift)


@dataclass
class _Stream:
    jitter: StampMapper
    warned: bool = False  # its bad stamps have been warned of
    no_timesync: bool = False  # its stamps proved not to be on the peer's TIMESYNC clock


class NavClock:
    """Measurement stamps of the nav link's messages -> our clock, per sender and stream. Pure.

    ``request(now)`` gives the TIMESYNC request to send now, if one is due (every
    ``fast_interval_s`` until a peer's estimate has converged, then every ``interval_s``);
    ``on_timesync(msg, now)`` takes answers (and returns our answer to a peer's request);
    ``local(peer, stream, stamp_s, arrival_s)`` maps one stamp. ``epoch_offset()``: Unix time
    minus our clock (``synced`` stamps in Unix time)."""

    def __init__(
        self,
        mode: str = "timesync",
        max_rtt_s: float = 0.05,
        max_age_s: float = 5.0,
        epoch_offset=lambda: 0.0,
        interval_s: float = 1.0,
        fast_interval_s: float = 0.1,
        future_tolerance_s: float = 0.05,
        warn_after_s: float = 5.0,
    ):
        if mode not in TIME_MODES:
            raise ValueError(f"navigation time {mode!r}: expected one of {', '.join(TIME_MODES)}")
        self.mode = mode
        self.max_rtt_s, self.max_age_s, self.epoch_offset = max_rtt_s, max_age_s, epoch_offset
        self.interval_s, self.fast_interval_s = interval_s, fast_interval_s
        self.future_tolerance_s, self.warn_after_s = future_tolerance_s, warn_after_s
        self.peers: dict[tuple[int, int], TimeSync] = {}
        self.counters = {
            "requests": 0,
            "answers": 0,
            "not_ours": 0,
            "answered_peer": 0,
            "by_timesync": 0,
            "by_jitter": 0,
            "synced": 0,
            "by_stated_delay": 0,
            "bad_stamp": 0,
        }
        self._streams: dict[tuple, _Stream] = {}
        self._sent: deque[tuple[int, float]] = deque(maxlen=16)  # (ts1 ns, our send time s)
        self._next_request = -math.inf
        self._first_request: float | None = None
        self._warned_silent = False

    # -- TIMESYNC ------------------------------------------------------------------------------
    def request(self, now: float):
        """The TIMESYNC request due at ``now``, or None (modes other than timesync send none)."""
        if self.mode != "timesync" or now < self._next_request - 1e-6:  # (a tick grid in floats)
            return None
        fast = not any(p.converged for p in self.peers.values())
        self._next_request = now + (self.fast_interval_s if fast else self.interval_s)
        if self._first_request is None:
            self._first_request = now
        elif (
            not self.peers
            and not self._warned_silent
            and self.counters["by_jitter"]
            and now - self._first_request >= self.warn_after_s
        ):  # a sender is there and does not answer
            self._warned_silent = True
            LOG.warning(
                "nav: no TIMESYNC answer on the nav link in %.0f s: sample ages come from the jitter "
                "correction, so a constant latency of the senders is not seen (navigation.time: synced "
                "if their clocks are ours)",
                now - self._first_request,
            )
        ts1 = int(round(now * 1e9))
        self._sent.append((ts1, now))
        self.counters["requests"] += 1
        return mavlink.MAVLink_timesync_message(0, ts1)

    def on_timesync(self, msg, now: float):
        """A TIMESYNC from the nav link: a peer's answer to ours (taken; None), or a peer's request
        (our answer to send back, tc1 our time, as ArduPilot and PX4 answer)."""
        if msg.tc1 == 0:
            self.counters["answered_peer"] += 1
            return mavlink.MAVLink_timesync_message(max(1, int(round(now * 1e9))), msg.ts1)
        sent = next((t for ts1, t in self._sent if ts1 == msg.ts1), None)
        if sent is None:  # another system's round trip, or one too old to remember
            self.counters["not_ours"] += 1
            return None
        key = (msg.get_srcSystem(), msg.get_srcComponent())
        sync = self.peers.get(key)
        if sync is None:
            sync = self.peers[key] = TimeSync(self.max_rtt_s)
            LOG.info("nav: TIMESYNC with system %d component %d", *key)
        self.counters["answers"] += 1
        sync.add(sent, msg.tc1 * 1e-9, now)
        return None

    # -- stamps --------------------------------------------------------------------------------
    def local(self, peer: tuple[int, int], stream: str, stamp_s: float, arrival_s: float) -> float:
        """Our time of a sample stamped ``stamp_s`` on ``peer``'s clock that arrived at ``arrival_s``."""
        st = self._stream(peer, stream)
        if self.mode == "synced":
            t = stamp_s - self.epoch_offset() if stamp_s > UNIX_AFTER_S else stamp_s
            if self._plausible(t, arrival_s):
                self.counters["synced"] += 1
                return t
            self._bad(
                st,
                peer,
                stream,
                f"are not on the vehicle's clock (one is {t - arrival_s:+.3f} s from its arrival)",
                "taken at their arrival",
            )
            return arrival_s
        sync = self.peers.get(peer)
        if self.mode == "timesync" and sync is not None and sync.converged and not st.no_timesync:
            t = sync.to_local(stamp_s)
            if self._plausible(t, arrival_s):
                self.counters["by_timesync"] += 1
                return t
            st.no_timesync = True
            self._bad(
                st,
                peer,
                stream,
                f"are not on the clock it answers TIMESYNC with (one mapped {t - arrival_s:+.3f} s from its arrival)",
                "timed by the jitter correction from now on",
            )
        self.counters["by_jitter"] += 1
        return st.jitter.local(stamp_s, arrival_s)

    def local_stated(
        self, peer, stream: str, valid_s: float, sent_s: float, arrival_s: float, max_delay_s: float = 2.0
    ) -> float:
        """Our time of a sample from a sender that states its own delay: valid at ``valid_s``, sent at
        ``sent_s``, both on its clock (a Water Linked DVL's time_of_validity and time_of_transmission).
        The transmission is mapped by the jitter correction (the hop from the sender is a few ms:
        its floor is right to absorb) and the stated delay taken off; ``synced``: the validity as it is.
        A delay outside [0, ``max_delay_s``] is not believed: the validity is mapped instead (warned once)."""
        if self.mode == "synced":
            return self.local(peer, stream, valid_s, arrival_s)
        delay = sent_s - valid_s
        st = self._stream(peer, stream)
        if not 0.0 <= delay <= max_delay_s:
            self._bad(
                st,
                peer,
                stream,
                f"state a delay of {delay:.3f} s (outside [0, {max_delay_s:g}] s)",
                "the delay is not believed: the validity time is mapped by the jitter correction",
            )
            delay = 0.0
            sent_s = valid_s
        self.counters["by_stated_delay"] += 1
        return st.jitter.local(sent_s, arrival_s) - delay

    def _stream(self, peer, stream: str) -> _Stream:
        st = self._streams.get((peer, stream))
        if st is None:
            st = self._streams[(peer, stream)] = _Stream(StampMapper())
        return st

    def restart(self, peer: tuple[int, int]) -> None:
        """The peer's clock started again (it rebooted): forget its offset and its streams' jitter."""
        self.peers.pop(peer, None)
        for key in [k for k in self._streams if k[0] == peer]:
            del self._streams[key]

    def _plausible(self, t: float, arrival_s: float) -> bool:
        return arrival_s - self.max_age_s <= t <= arrival_s + self.future_tolerance_s

    def _bad(self, st: _Stream, peer, stream: str, problem: str, then: str) -> None:
        self.counters["bad_stamp"] += 1
        if not st.warned:
            st.warned = True
            LOG.warning("nav: %s stamps of system %d component %d %s: %s", stream, peer[0], peer[1], problem, then)

    def summary(self) -> str:
        """One line: the mode, each peer's offset, drift and last round trip, how stamps were mapped."""
        peers = "; ".join(
            f"system {k[0]} component {k[1]}: offset {p.offset_at(p.samples[-1][0]) if p.samples else math.nan:+.6f} "
            "s, drift "
            f"{p.drift * 1e6:+.1f} ppm, rtt {p.last_rtt_s * 1e3:.2f} ms" + ("" if p.converged else " (not converged)")
            for k, p in self.peers.items()
        )
        c = self.counters
        return (
            f"{self.mode}; {peers or 'no TIMESYNC peer'}; stamps by TIMESYNC {c['by_timesync']}, by jitter "
            f"correction {c['by_jitter']}, synced {c['synced']}, by stated delay {c['by_stated_delay']}, "
            f"refused {c['bad_stamp']}"
        )
