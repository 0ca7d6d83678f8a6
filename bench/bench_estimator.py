"""The onboard estimator's cost in the 50 Hz tick (issue target: <= 200 us a tick).

  python bench/bench_estimator.py [--seconds 600] [--baseline REV]

One vehicle's samples as the drivers hand them: the AHRS at 50 Hz, the DVL at 5 Hz, an acoustic
fix at 1 Hz 1.5 s late (so every fix is looked up in the 5 s history and shifts it), and the
pilot's nav() each tick. Prints the time of a tick's estimator work (median, p99, max) and of a
tick with a fix, and the ratio of the p99 to the target.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import same_run  # noqa: E402

same_run.use_code()

from autopilot.core.navigation.estimator import DeadReckoning, EstimatorSettings  # noqa: E402

TARGET_US = 200.0


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=600.0)
    args = ap.parse_args(argv)
    est = DeadReckoning(EstimatorSettings(), position_sigma_m=1.0)
    rng = np.random.default_rng(1)
    n = int(args.seconds * 50)
    plain, with_fix = [], []
    for i in range(n):
        t = i * 0.02
        psi = 0.3 * math.sin(0.01 * t)
        t0 = time.perf_counter()
        est.ahrs(t, psi, 0.003)
        if i % 10 == 0:
            est.dvl(t - 0.06, 1.0 + 0.02 * rng.standard_normal(), 0.02 * rng.standard_normal(), 0.02, True)
        fix = i % 50 == 0 and t > 2.0
        if fix:
            est.fix(t - 1.5, est.x - 1.5 * math.cos(psi) + rng.standard_normal(), est.y + rng.standard_normal(), 1.0)
        est.nav(t)
        (with_fix if fix else plain).append(time.perf_counter() - t0)
    p, f = np.array(plain) * 1e6, np.array(with_fix) * 1e6
    same_run.figure("a tick, median", np.median(p), "us")
    same_run.figure("a tick, p99", np.percentile(p, 99), "us", target=TARGET_US)
    same_run.figure("a tick with a fix, median", np.median(f), "us")
    same_run.figure("a tick with a fix, p99", np.percentile(f, 99), "us", target=TARGET_US)
    print(
        f"estimator per tick over {args.seconds:g} s: median {np.median(p):.1f} us, p99 {np.percentile(p, 99):.1f} us, "
        f"max {p.max():.1f} us"
    )
    print(
        f"a tick with an acoustic fix (history lookup and shift): median {np.median(f):.1f} us, "
        f"p99 {np.percentile(f, 99):.1f} us, max {f.max():.1f} us"
    )
    worst = max(np.percentile(p, 99), np.percentile(f, 99))
    print(
        f"p99 against the {TARGET_US:g} us target: {worst / TARGET_US:.2f}x of it "
        f"(fixes taken {est.counters['fixes']}, refused {est.counters['fixes_refused']})"
    )


if __name__ == "__main__":
    same_run.main(main)
