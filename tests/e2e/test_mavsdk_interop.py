"""A real MAVSDK (C++ core, Python wrapper; the test extra installs it) against the endpoint.

MAVSDK asks for AUTOPILOT_VERSION on connect (unused params NaN) and refuses mission transfers
without the MISSION_INT capability. It sees an ArduPilot (the HEARTBEAT's autopilot): its
MissionRaw import puts the plan's home in front as item 0; its Mission plugin does not.
"""

from __future__ import annotations

import asyncio
import contextlib
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "runtime"))
from helpers import VehicleThread, free_port  # noqa: E402

from autopilot.resources import config_file  # noqa: E402
from autopilot.runtime.storage import load_mission_file  # noqa: E402

mavsdk = pytest.importorskip("mavsdk.asyncio", reason="MAVSDK not installed (pip install -e '.[test]')")


@contextlib.asynccontextmanager
async def vehicle_seen_by_mavsdk(port: int):
    """A MAVSDK ground station listening on ``port`` (UDP), with the autopilot it saw."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk

    async with Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION)) as m:
        await m.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await m.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK did not see the vehicle"
        yield system


def test_mavsdk_imports_the_plan_uploads_downloads_and_arms(tmp_path):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    plan = config_file("missions", "paper.plan")
    _, expected = load_mission_file(plan)
    port = free_port()

    async def gcs():
        async with vehicle_seen_by_mavsdk(port) as system:
            mission = MissionRawAsync(system)
            data = await mission.import_qgroundcontrol_mission(str(plan))
            await mission.upload_mission(data.mission_items)
            back = await mission.download_mission()
            await ActionAsync(system).arm()
            return data.mission_items, back

    with VehicleThread([f"udpout:127.0.0.1:{port}"], tmp_path / "state") as v:
        sent, back = asyncio.run(asyncio.wait_for(gcs(), 60))
        stored = v.endpoint.missions.store.mission
        # MAVSDK sees an ArduPilot and puts the plan's home in front (MAV_FRAME_GLOBAL_INT): the
        # vehicle takes it as the home (MIS_ITEM0_HOME auto) and gives it back at 0 on download
        assert len(sent) == len(back) == 9 and len(stored) == len(expected) == 8
        assert sent[0].frame == back[0].frame or back[0].command == 16
        back = back[1:]
        assert [i.command for i in back] == [it.command for it in expected.items]
        for got, want in zip(back, expected.items):
            if want.command == 16:
                assert got.x == round(want.x * 1e7) and got.y == round(want.y * 1e7)
        assert v.endpoint.vehicle.armed


@pytest.mark.parametrize("plugin", ["mission", "mission_raw"])
def test_mavsdk_clear_mission_leaves_an_empty_mission_that_downloads_empty(tmp_path, plugin):
    """MAVSDK's clear_mission for ArduPilot uploads one placeholder item at latitude 0 (what the
    vehicle once refused, keeping the old mission); both plugins' download is empty after it."""
    from mavsdk.asyncio.plugins.mission import MissionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    plan = config_file("missions", "paper.plan")
    port = free_port()

    async def gcs():
        async with vehicle_seen_by_mavsdk(port) as system:
            raw = MissionRawAsync(system)
            await raw.upload_mission((await raw.import_qgroundcontrol_mission(str(plan))).mission_items)
            before = len(v.endpoint.missions.store.mission)
            if plugin == "mission":
                await MissionAsync(system).clear_mission()
                after = (await MissionAsync(system).download_mission()).mission_items
            else:
                await raw.clear_mission()
                after = await raw.download_mission()
            return before, after

    with VehicleThread([f"udpout:127.0.0.1:{port}"], tmp_path / "state") as v:
        before, after = asyncio.run(asyncio.wait_for(gcs(), 60))
        assert before == 8 and len(v.endpoint.missions.store.mission) == 0
        # MissionRaw gives ArduPilot's home item 0 back (count 1); the Mission plugin drops it
        assert len(after) == (0 if plugin == "mission" else 1)
