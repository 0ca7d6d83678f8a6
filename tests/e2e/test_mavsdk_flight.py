"""A real MAVSDK flies the vehicle through uuv-sitl (the MkII in 0.5 m/s of current): mission
with MAVSDK's default MissionItems, pause and resume, set_current_mission_item, return to
launch, go-to and hold, with MAVSDK's flight_mode read at every step.

What MAVSDK does was read from its source (cpp/src/mavsdk/core/system_impl.cpp,
plugins/mission/mission_impl.cpp, plugins/action/action_impl.cpp): for an ArduPilot
MAV_TYPE_SURFACE_BOAT it sets Rover's mode numbers with DO_SET_MODE (Mission 10, Hold 4, RTL 11,
Offboard = Guided 15), start_mission = Mission, pause_mission = Hold, goto_location = Guided then
DO_REPOSITION, is_mission_finished from MISSION_CURRENT.mission_state, and a default MissionItem
is a NAV_WAYPOINT with a 0.5 s hold and a 1 m acceptance radius.
"""

from __future__ import annotations

import asyncio
import csv
import math
import subprocess
import sys

import pytest

sys.path.insert(0, __file__.rsplit("/", 2)[0] + "/runtime")
from helpers import free_port, stop  # noqa: E402

pytest.importorskip("mavsdk.asyncio", reason="MAVSDK not installed (pip install -e '.[test]')")

INSTANCE = 19
SPEEDUP = 10
HOME = (59.88, 10.65)
PAUSE_S = 60.0  # of simulated time, paused in 0.5 m/s of current


def ne_to_latlon(n: float, e: float) -> tuple[float, float]:
    return HOME[0] + n / 111_320.0, HOME[1] + e / (111_320.0 * math.cos(math.radians(HOME[0])))


def dist_m(a, b) -> float:
    dn = (a[0] - b[0]) * 111_320.0
    de = (a[1] - b[1]) * 111_320.0 * math.cos(math.radians(HOME[0]))
    return math.hypot(dn, de)


async def wait_for(pred, timeout_s, every_s=0.1):
    end = asyncio.get_running_loop().time() + timeout_s
    while asyncio.get_running_loop().time() < end:
        if await pred():
            return True
        await asyncio.sleep(every_s)
    return False


def pause_worst_m(log_dir) -> float:
    """Farthest the vehicle went, in the PAUSE_S after the mission was paused, from where it was paused.

    Read from the vehicle's own control log (x, y NED in m, t its clock): where the GCS saw it is
    up to a telemetry period plus a command's round trip late, which at 10x speed-up on a loaded
    machine is metres of travel, not the vehicle's behaviour.
    """
    rows = [r for f in sorted(log_dir.glob("control_*.csv")) for r in csv.DictReader(f.open())]
    start = next(i for i in range(1, len(rows)) if rows[i - 1]["mode"] == "AUTO" and rows[i]["mode"] == "HOLD")
    t0, x0, y0 = (float(rows[start][c]) for c in ("t", "x", "y"))
    pause = [r for r in rows[start:] if float(r["t"]) <= t0 + PAUSE_S]
    assert float(pause[-1]["t"]) >= t0 + PAUSE_S - 1.0, "the pause was shorter than PAUSE_S"
    assert all(r["mode"] == "HOLD" for r in pause), "the vehicle left HOLD during the pause"
    return max(math.hypot(float(r["x"]) - x0, float(r["y"]) - y0) for r in pause)


def test_mavsdk_flies_pauses_resumes_returns_and_goes_to(tmp_path):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission import MissionAsync, MissionItem, MissionPlan
    from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync

    port = free_port()
    sitl = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl.cli.uuv_sitl",
            "--autopilot",
            "--instance",
            str(INSTANCE),
            "--scenario",
            "paper-current",
            "--speedup",
            str(SPEEDUP),
            "--gcs",
            f"udpout:127.0.0.1:{port}",
            "--state-dir",
            str(tmp_path / "state"),
            "--log-dir",
            str(tmp_path / "logs"),
            "--quiet",
        ]
    )
    seen = {}

    async def gcs():
        async with Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION)) as m:
            await m.add_any_connection(f"udpin://127.0.0.1:{port}")
            system = await m.first_autopilot(timeout_s=30.0)
            assert system is not None, "MAVSDK did not see the vehicle"
            mission, action, tel = MissionAsync(system), ActionAsync(system), TelemetryAsync(system)

            async def mode():
                return await tel.flight_mode()

            async def vehicle_s():
                return (await tel.attitude_euler()).timestamp_us * 1e-6

            async def here():
                p = await tel.position()
                return p.latitude_deg, p.longitude_deg

            seen["initial"] = await mode()
            legs = [(40.0, 0.0), (40.0, 40.0), (0.0, 40.0), (0.0, 80.0)]
            items = [MissionItem(*ne_to_latlon(n, e), relative_altitude_m=0.0) for n, e in legs]
            await mission.upload_mission(MissionPlan(items))
            assert await wait_for(lambda: _arm(action), 20.0, 0.5), "the vehicle would not arm"
            await mission.start_mission()
            assert await wait_for(lambda: _is(mode, FlightMode.MISSION), 5.0)
            seen["mission"] = FlightMode.MISSION

            async def progress_at(k):
                p = await mission.mission_progress()
                return p.current >= k

            assert await wait_for(lambda: progress_at(2), 120.0), "no progress to item 2"
            await mission.pause_mission()
            assert await wait_for(lambda: _is(mode, FlightMode.HOLD), 5.0)
            seen["paused"] = FlightMode.HOLD
            # the pause, on the vehicle's clock (ATTITUDE's time_boot_ms): measured from its log after
            paused_s = await vehicle_s()

            async def paused_long_enough():
                return await vehicle_s() >= paused_s + PAUSE_S + 2.0

            assert await wait_for(paused_long_enough, 10 * PAUSE_S / SPEEDUP), "the vehicle's clock stalled"
            await mission.start_mission()  # resume
            assert await wait_for(lambda: _is(mode, FlightMode.MISSION), 5.0)
            assert await wait_for(lambda: _finished(mission), 200.0), "the mission did not finish"
            p = await mission.mission_progress()
            seen["progress"] = (p.current, p.total)
            seen["after_mission"] = await mode()

            await mission.set_current_mission_item(1)
            p = await mission.mission_progress()
            seen["set_current"] = p.current

            await action.return_to_launch()
            assert await wait_for(lambda: _is(mode, FlightMode.RETURN_TO_LAUNCH), 5.0)
            assert await wait_for(lambda: _near(here, HOME, 3.0), 200.0), "did not get home"
            d = []
            for _ in range(int(30.0 / SPEEDUP / 0.2)):  # and stays there for 30 s, in the current
                d.append(dist_m(await here(), HOME))
                await asyncio.sleep(0.2)
            seen["rtl_end_m"] = math.sqrt(sum(x * x for x in d) / len(d))  # RMS
            seen["rtl_mode"] = await mode()

            target = ne_to_latlon(-30.0, 10.0)
            await action.goto_location(*target, 0.0, float("nan"))
            assert await wait_for(lambda: _is(mode, FlightMode.OFFBOARD), 5.0)  # MAVSDK's name for Rover's GUIDED
            seen["goto_mode"] = FlightMode.OFFBOARD
            assert await wait_for(lambda: _near(here, target, 3.0), 200.0), "go-to did not get there"
            await action.hold()
            assert await wait_for(lambda: _is(mode, FlightMode.HOLD), 5.0)
            seen["held"] = FlightMode.HOLD

    try:
        asyncio.run(asyncio.wait_for(gcs(), 400))
    finally:
        stop(sitl)
    seen["pause_worst_m"] = pause_worst_m(tmp_path / "logs")
    print(seen)
    assert seen["initial"].name == "HOLD"
    assert seen["pause_worst_m"] <= 5.0  # the bar: within 5 m of the pause point for 60 s in 0.5 m/s
    assert seen["progress"] == (4, 4) and seen["after_mission"].name == "HOLD"  # MIS_DONE_BEHAVE 0
    assert seen["set_current"] == 1
    assert seen["rtl_end_m"] <= 3.0 and seen["rtl_mode"].name == "RETURN_TO_LAUNCH"
    assert seen["goto_mode"].name == "OFFBOARD"  # MAVSDK's name for ArduPilot Rover's GUIDED


async def _arm(action) -> bool:
    from mavsdk.asyncio.plugins.action import ActionError

    try:
        await action.arm()
        return True
    except ActionError:
        return False


async def _is(mode, want) -> bool:
    return await mode() == want


async def _finished(mission) -> bool:
    return await mission.is_mission_finished()


async def _near(here, point, radius_m) -> bool:
    return dist_m(await here(), point) <= radius_m
