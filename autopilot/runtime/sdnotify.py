"""systemd's notify protocol, spoken directly: READY, the watchdog, STOPPING. No dependency.

Under ``Type=notify`` systemd passes ``NOTIFY_SOCKET`` (a unix datagram socket; "@" starts an
abstract name) and, with ``WatchdogSec=``, ``WATCHDOG_USEC``. The control loop calls
:meth:`SystemdNotifier.tick` every tick; it sends ``WATCHDOG=1`` at most every half watchdog
period, so a loop that stalls stops the pings and systemd restarts the service. Outside systemd
every call is a no-op.
"""

from __future__ import annotations

import logging
import os
import socket

LOG = logging.getLogger(__name__)


class SystemdNotifier:
    def __init__(self, environ=None):
        env = os.environ if environ is None else environ
        addr = env.get("NOTIFY_SOCKET", "")
        self._addr = ("\0" + addr[1:]) if addr.startswith("@") else addr
        self._sock: socket.socket | None = None
        usec = env.get("WATCHDOG_USEC", "")
        pid = env.get("WATCHDOG_PID", "")
        mine = not pid or pid == str(os.getpid())
        self.watchdog_s = int(usec) / 2e6 if usec.isdigit() and int(usec) > 0 and mine else 0.0
        self._last = -float("inf")
        if self._addr:
            try:
                self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
                self._sock.setblocking(False)
            except OSError as exc:
                LOG.warning("systemd notify: cannot open a socket (%s)", exc)

    @property
    def active(self) -> bool:
        return self._sock is not None

    def send(self, state: str) -> None:
        if self._sock is None:
            return
        try:
            self._sock.sendto(state.encode(), self._addr)
        except OSError as exc:  # systemd gone or socket full: never a reason to stop the loop
            LOG.debug("systemd notify %r failed: %s", state, exc)

    def ready(self, status: str = "") -> None:
        self.send("READY=1" + (f"\nSTATUS={status}" if status else ""))

    def tick(self, now: float) -> None:
        """From the control loop, every tick (``now``: a monotonic clock, s)."""
        if self.watchdog_s and now - self._last >= self.watchdog_s:
            self._last = now
            self.send("WATCHDOG=1")

    def stopping(self) -> None:
        self.send("STOPPING=1")
        if self._sock is not None:
            self._sock.close()
            self._sock = None
