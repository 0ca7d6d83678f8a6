"""A driver's background task: stopped by cancelling it and waiting until it has ended; and
what a failed connection attempt is called in words a user can act on."""

from __future__ import annotations

import asyncio
import os


def os_reason(exc: OSError) -> str:
    """The OS's words for a socket error ("Connection refused", "No route to host"), not
    asyncio's "Connect call failed ('127.0.0.1', 16171)"; the exception's text without an errno."""
    return os.strerror(exc.errno) if exc.errno else str(exc) or type(exc).__name__


async def stop_task(task: asyncio.Task | None) -> None:
    """Cancel ``task`` (None: nothing) and wait for it to end; its cancellation is not re-raised."""
    if task is None:
        return
    task.cancel()
    try:
        await task
    except asyncio.CancelledError:
        pass
