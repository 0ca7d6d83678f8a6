"""Event-loop trace for the autopilot process, on when UUV_TRACE_DIR is set (bench use only).

Put this directory first on PYTHONPATH: Python imports ``sitecustomize`` at start-up in every
process, wraps asyncio's callback runner and the epoll wait with timers, and at exit the
uuv-autopilot process writes ``$UUV_TRACE_DIR/trace-PID.npz``:
  handles: (start s monotonic, wall s, thread CPU s, kind index) for every asyncio callback
  selects: (start s, wall s, timeout s (-1 none), thread CPU s) for every epoll wait
  gc: (start s, wall s, generation); kinds: callback names.
``bench/trace_lateness.py`` explains a control log's late ticks from it.
"""

import os

if os.environ.get("UUV_TRACE_DIR"):
    import array
    import asyncio.events
    import atexit
    import gc
    import selectors
    import sys
    import time

    _mono, _cpu = time.monotonic, time.thread_time
    _handles, _selects, _gcs = array.array("d"), array.array("d"), array.array("d")
    _kinds: dict = {}
    _run = asyncio.events.Handle._run

    def _timed_run(self):
        t, c = _mono(), _cpu()
        _run(self)
        cb = self._callback
        kind = getattr(cb, "__qualname__", None) or type(cb).__name__
        _handles.extend((t, _mono() - t, _cpu() - c, _kinds.setdefault(kind, len(_kinds))))

    asyncio.events.Handle._run = _timed_run
    _select = selectors.EpollSelector.select

    def _timed_select(self, timeout=None):
        t, c = _mono(), _cpu()
        ready = _select(self, timeout)
        _selects.extend((t, _mono() - t, -1.0 if timeout is None else timeout, _cpu() - c))
        return ready

    selectors.EpollSelector.select = _timed_select
    _gc_start = [0.0]

    def _on_gc(phase, info):
        if phase == "start":
            _gc_start[0] = _mono()
        else:
            _gcs.extend((_gc_start[0], _mono() - _gc_start[0], info["generation"]))

    gc.callbacks.append(_on_gc)

    def _dump():
        if not any(a.replace("\\", "/").endswith("runtime/cli.py") for a in sys.argv[:1]):
            return  # only the autopilot (python -m autopilot.runtime.cli)
        import numpy as np

        np.savez(
            os.path.join(os.environ["UUV_TRACE_DIR"], f"trace-{os.getpid()}.npz"),
            handles=np.frombuffer(_handles).reshape(-1, 4),
            selects=np.frombuffer(_selects).reshape(-1, 4),
            gc=np.frombuffer(_gcs).reshape(-1, 3),
            kinds=np.array(sorted(_kinds, key=_kinds.get)),
        )

    atexit.register(_dump)
