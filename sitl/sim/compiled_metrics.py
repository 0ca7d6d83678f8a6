"""A batch's run metrics compiled by numba: sitl.sim.metrics._block_metrics lane by lane, the same numbers.

The numpy reference forms each figure over a block of 64 lanes as whole-array operations, some 60
passes over the (rows, 64) records per leg and figure, ~50 ns a lane-row: a tenth of a 20 s batch
of 10 000 lanes. This kernel reads each lane's records once per figure, in registers. The same
numbers bitwise: numpy sums a (rows, lanes) block along its rows one row after the other (for
blocks of two lanes or more; a one-lane block it sums pairwise, so those stay on numpy), the
chatter row by row over the thrusters' pair, and every other figure is a count, a maximum, a
median of the same values or one division. tests/unit/test_compiled_metrics.py holds the two
equal on batches of every shape the reference meets.
"""

from __future__ import annotations

import math

import numpy as np

from sitl.plant.compiled_model import AVAILABLE, numba

_NAN = math.nan


def _median(values, count):
    """np.median of values[:count] (none NaN): the middle value, or the mean of the two middle ones."""
    s = np.sort(values[:count])
    lo = s[(count - 1) // 2]
    hi = s[count // 2]
    return lo if count % 2 == 1 else (lo + hi) / 2.0


def _lane_metrics(
    dt, eps, k, tau_u, tau_r, thrust, saturated, length, n_waypoints, arc, leg, band, chat_step, f, settle
):
    """Per lane j of the block: f[:, j] = (xtrack_rms, xtrack_max, xtrack_ss, tau_u_overshoot,
    tau_r_overshoot, saturation_fraction, chatter_n, chatter_fraction, legs_reached, turn_rms,
    leg_rms), settle[:, j] the settling time of legs 1..n_waypoints-1 (NaN: none)."""
    rows, n = eps.shape
    second = np.zeros(rows, np.bool_)
    buf = np.empty(rows)
    for j in range(n):
        L = length[j]
        count = L if L > 1 else 1
        # the whole run's figures
        s2 = 0.0
        a_max = 0.0  # (|e| >= 0: the reference's zeros past the run leave its maximum as it is)
        s_leg = 0.0
        n_sat = 0
        n_arc = 0
        s_arc = 0.0
        top_k = -32768
        for i in range(L):
            e = np.float64(eps[i, j])
            s2 = s2 + e * e
            a = abs(e)
            if a != a or a > a_max:  # (a NaN stays: numpy's maximum propagates it)
                a_max = a
            lg = np.float64(leg[i, j])
            s_leg = s_leg + lg * lg
            if saturated[i, j]:
                n_sat += 1
            if arc[i, j]:
                n_arc += 1
                s_arc = s_arc + e * e
            if k[i, j] > top_k:
                top_k = k[i, j]
        # the legs: settling, and each leg's straight second half (the steady state)
        for i in range(rows):
            second[i] = False
        for leg_k in range(1, n_waypoints):
            first, last, l_first, l_last = -1, -1, -1, -1
            for i in range(L):
                if k[i, j] == leg_k:
                    if first < 0:
                        first = i
                    last = i
                    if not arc[i, j]:
                        if l_first < 0:
                            l_first = i
                        l_last = i
            if l_first >= 0:
                l_end = l_last + 1
                for i in range(l_first + (l_end - l_first) // 2, l_end):
                    second[i] = True
            if first < 0:
                settle[leg_k - 1, j] = _NAN
                continue
            end = last + 1
            last_out = -1
            for i in range(first, end):
                if abs(np.float64(eps[i, j])) >= band:
                    last_out = i
            if last_out < 0:
                settle[leg_k - 1, j] = 0.0
            elif last_out == end - 1:
                settle[leg_k - 1, j] = _NAN
            else:
                settle[leg_k - 1, j] = np.float64(last_out - first + 1) * dt
        n_second = 0
        s_ss = 0.0
        s_r = 0.0
        nan_u = False
        for i in range(L):
            if second[i]:
                e = np.float64(eps[i, j])
                s_ss = s_ss + e * e
                r = np.float64(tau_r[i, j])
                s_r = s_r + r * r
                u = np.float64(tau_u[i, j])
                nan_u = nan_u or u != u
                buf[n_second] = u
                n_second += 1
        if n_second > 0:
            ss = math.sqrt(s_ss / n_second)
            steady_r = math.sqrt(s_r / n_second)
            steady_u = _NAN if nan_u else _median(buf, n_second)
        else:
            ss = steady_r = steady_u = _NAN
        max_u = -math.inf
        r_max = 0.0
        for i in range(L):
            u = np.float64(tau_u[i, j])
            if u != u or u > max_u:
                max_u = u
            r = abs(np.float64(tau_r[i, j]))
            if r != r or r > r_max:
                r_max = r
        over_u = (max_u - steady_u) / abs(steady_u) if steady_u != 0.0 else _NAN
        over_r = r_max - steady_r
        # thrust: second differences inside the run, and saw-tooth steps
        chat = 0.0
        saw = 0
        for i in range(L - 2 if L > 2 else 0):
            pair = 0.0
            tooth = False
            for c in range(2):
                t0 = np.float64(thrust[i, j, c])
                t1 = np.float64(thrust[i + 1, j, c])
                t2 = np.float64(thrust[i + 2, j, c])
                d0, d1 = t1 - t0, t2 - t1
                d2 = d1 - d0
                pair = d2 * d2 if c == 0 else pair + d2 * d2
                if d1 * d0 < 0.0 and abs(d1) > chat_step and abs(d0) > chat_step:
                    tooth = True
            chat = pair if i == 0 else chat + pair
            if tooth:
                saw += 1
        long = L > 2
        f[0, j] = math.sqrt(s2 / count)
        f[1, j] = a_max
        f[2, j] = ss
        f[3, j] = over_u
        f[4, j] = over_r
        f[5, j] = n_sat / count
        f[6, j] = math.sqrt(chat / max(2 * (L - 2), 1)) if long else 0.0
        f[7, j] = saw / max(L - 2, 1) if long else 0.0
        f[8, j] = top_k
        f[9, j] = math.sqrt(s_arc / max(n_arc, 1)) if n_arc > 0 else _NAN
        f[10, j] = math.sqrt(s_leg / count)


if AVAILABLE:
    _median = numba.njit(cache=True)(_median)
    _lane_metrics = numba.njit(cache=True)(_lane_metrics)


def block_metrics(dt, eps, k, tau_u, tau_r, thrust, saturated, length, complete, n_waypoints, arc, leg, band, step):
    """sitl.sim.metrics._block_metrics's dict of lists for a block of two lanes or more."""
    n = eps.shape[1]
    f = np.empty((11, n))
    settle = np.empty((max(n_waypoints - 1, 0), n))
    _lane_metrics(
        float(dt),
        eps,
        k,
        tau_u,
        tau_r,
        thrust,
        saturated,
        np.asarray(length, np.int64),
        int(n_waypoints),
        arc,
        leg,
        float(band),
        float(step),
        f,
        settle,
    )
    length = np.asarray(length, np.int64)
    complete = np.asarray(complete, bool)
    per_leg = settle.T.tolist()  # a leg never settled (NaN) is None; most lanes have none
    for j in np.flatnonzero(np.isnan(settle).any(axis=0)).tolist():
        per_leg[j] = [None if v != v else v for v in per_leg[j]]
    return {
        "mission_complete": complete.tolist(),
        "duration_s": (length * dt).tolist(),
        "xtrack_rms_m": f[0].tolist(),
        "xtrack_max_m": f[1].tolist(),
        "xtrack_ss_m": f[2].tolist(),
        "settle_s": per_leg,
        "tau_u_overshoot": f[3].tolist(),
        "tau_r_overshoot_nm": f[4].tolist(),
        "saturation_fraction": f[5].tolist(),
        "chatter_n": f[6].tolist(),
        "chatter_fraction": f[7].tolist(),
        "legs_reached": (f[8].astype(np.int64) + complete).tolist(),
        "xtrack_turn_rms_m": f[9].tolist(),
        "xtrack_leg_rms_m": f[10].tolist(),
    }
