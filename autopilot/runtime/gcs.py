"""The GCS side of the running vehicle: the endpoint wired to the links, ticked on wall time.

``GcsService`` owns a :class:`~autopilot.runtime.links.LinkManager` and a
:class:`~autopilot.protocol.endpoint.VehicleEndpoint`. Every decoded message goes to the
endpoint; what it returns (a ``Reply``) is sent, and its events handed to ``on_event``. A task ticks the
endpoint at 20 Hz of the injected wall clock with the snapshot ``snapshot()`` returns.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable

from autopilot.protocol.common import Reply
from autopilot.protocol.endpoint import VehicleEndpoint
from autopilot.protocol.mission import PersistMission
from autopilot.protocol.telemetry import Snapshot
from autopilot.runtime.links import LinkManager

LOG = logging.getLogger(__name__)
TICK_S = 0.05


class GcsService:
    def __init__(
        self,
        endpoint: VehicleEndpoint,
        urls: list[str],
        key: bytes | None = None,
        snapshot: Callable[[], Snapshot] | None = None,
        on_event: Callable[[object], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
        tap: Callable[[bytes], None] | None = None,
    ):
        self.endpoint = endpoint
        self.links = LinkManager(urls, endpoint.sysid, endpoint.compid, self._on_message, key, tap)
        self.snapshot = snapshot or (lambda: endpoint.snapshot)
        self.on_event = on_event or (lambda ev: None)
        self.clock = clock
        self._task: asyncio.Task | None = None

    async def start(self, own_timer: bool = True) -> None:
        """Open the links; with ``own_timer`` tick every TICK_S by itself, else the owner calls
        :meth:`tick` (the app does, right after a control step, so the two never collide)."""
        await self.links.start()
        if own_timer:
            self._task = asyncio.create_task(self._run())

    def tick(self) -> None:
        try:
            self.dispatch(self.endpoint.tick(self.clock(), self.snapshot()))
        except Exception:
            LOG.exception("endpoint tick failed")

    async def close(self) -> None:
        if self._task:
            self._task.cancel()
            try:
                await self._task
            except asyncio.CancelledError:
                pass
        await self.links.close()

    def _on_message(self, msg, peer) -> None:
        try:
            out = self.endpoint.handle(msg, peer, self.clock())
        except Exception:  # a bug of ours must not take the links down with it
            LOG.exception("endpoint failed on %s from %s", msg.get_type(), peer)
            return
        self.dispatch(out)

    def dispatch(self, out: Reply) -> None:
        """Send the reply's messages, then act on its events (a mission to persist; the rest to ``on_event``)."""
        for s in out.sends:
            self.links.send(s.msg, s.link)
        for ev in out.events:
            if isinstance(ev, PersistMission):
                asyncio.get_running_loop().create_task(self._persist(ev))
            else:
                self.on_event(ev)

    async def _persist(self, req: PersistMission) -> None:
        error = None
        try:
            await asyncio.to_thread(self.endpoint.missions.store.write, req.mission)
        except Exception as exc:  # StoreError, or anything the disk throws
            error = exc
        self.dispatch(self.endpoint.missions.persisted(req, error))

    async def _run(self) -> None:
        while True:
            self.tick()
            await asyncio.sleep(TICK_S)
