"""Where the late control ticks' time went: a control log matched against an event-loop trace.

  python bench/trace_lateness.py TRACE.npz CONTROL.csv [--over-ms 1]

TRACE.npz from ``bench/trace/sitecustomize.py`` (``bench_mission_load.py --trace`` makes one).
For every tick that started more than --over-ms after its deadline, the span deadline..start is
split into: inside epoll waits (with the CPU they used: little CPU = the kernel ran us late),
inside each kind of asyncio callback, inside garbage collection, and the rest (the loop's own
bookkeeping, or preempted between callbacks). Prints the shares of the summed lateness.
"""

from __future__ import annotations

import argparse
from collections import Counter

import numpy as np


def overlap(a0, a1, b0, b1):
    return np.clip(np.minimum(a1, b1) - np.maximum(a0, b0), 0.0, None)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("trace")
    ap.add_argument("control_log")
    ap.add_argument("--over-ms", type=float, default=1.0)
    args = ap.parse_args()
    tr = np.load(args.trace)
    handles, selects, gcs, kinds = tr["handles"], tr["selects"], tr["gc"], tr["kinds"]
    log = np.genfromtxt(args.control_log, delimiter=",", names=True, dtype=None, encoding="ascii")
    late_s, start = log["loop_late_ms"] * 1e-3, log["t"]
    late_idx = np.where(late_s > args.over_ms * 1e-3)[0]
    shares: Counter = Counter()
    in_select = select_cpu = in_gc = 0.0
    for i in late_idx:
        w0, w1 = start[i] - late_s[i], start[i]
        h = handles[(handles[:, 0] < w1) & (handles[:, 0] + handles[:, 1] > w0)]
        for row in h:
            shares[str(kinds[int(row[3])])] += float(overlap(row[0], row[0] + row[1], w0, w1))
        s = selects[(selects[:, 0] < w1) & (selects[:, 0] + selects[:, 1] > w0)]
        o = overlap(s[:, 0], s[:, 0] + s[:, 1], w0, w1)
        in_select += o.sum()
        select_cpu += (o * np.where(s[:, 1] > 0, s[:, 3] / np.maximum(s[:, 1], 1e-12), 0)).sum()
        if len(gcs):
            g = gcs[(gcs[:, 0] < w1) & (gcs[:, 0] + gcs[:, 1] > w0)]
            in_gc += overlap(g[:, 0], g[:, 0] + g[:, 1], w0, w1).sum()
    total = late_s[late_idx].sum()
    print(
        f"{len(late_idx)} of {len(late_s)} ticks more than {args.over_ms:g} ms late; summed lateness "
        f"{total * 1e3:.0f} ms"
    )
    if total <= 0:
        return 0
    rest = total - in_select - sum(shares.values())
    print(f"  {in_select / total:6.1%} inside epoll waits (CPU used there: {select_cpu / max(in_select, 1e-12):.1%})")
    for kind, t in shares.most_common(8):
        print(f"  {t / total:6.1%} in {kind}")
    print(f"  {in_gc / total:6.1%} in garbage collection (inside the callbacks above)")
    print(f"  {rest / total:6.1%} elsewhere (event-loop bookkeeping, or preempted between callbacks)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
