"""MAVSDK's own FTP client and ComponentMetadata plugin against the vehicle (the test extra
installs MAVSDK): what it lists, downloads in bursts and fetches as parameter metadata.

MAVSDK's FTP client (mavlink_ftp_client.cpp) drops a burst reply whose sequence number it has
already seen and parses a listing as ``F<name>\\t<size>\\0`` / ``D<name>\\0`` entries, as
ArduPilot's GCS_FTP.cpp sends them.
"""

from __future__ import annotations

import asyncio
import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "runtime"))
from helpers import VehicleThread, free_port  # noqa: E402

from autopilot.protocol import metadata  # noqa: E402

pytest.importorskip("mavsdk.asyncio", reason="MAVSDK not installed (pip install -e '.[test]')")
from test_mavsdk_interop import vehicle_seen_by_mavsdk  # noqa: E402


def test_mavsdk_lists_the_vehicles_files_and_bursts_one_down_byte_for_byte(tmp_path):
    from mavsdk.asyncio.plugins.ftp import FtpAsync
    from mavsdk.plugins.ftp import FilesystemEntry, FtpResult

    port = free_port()

    async def gcs():
        async with vehicle_seen_by_mavsdk(port) as system:
            ftp = FtpAsync(system)
            root = await ftp.list_directory("/")
            meta = await ftp.list_directory("@META")
            async for result, _ in ftp.download("@META/parameter.json", str(tmp_path), True):
                if result != FtpResult.NEXT:
                    assert result == FtpResult.SUCCESS, result
            return root, meta

    with VehicleThread([f"udpout:127.0.0.1:{port}"], tmp_path / "state"):
        root, meta = asyncio.run(asyncio.wait_for(gcs(), 60))
    dirs = {e.name for e in root.entries if e.entry_type == FilesystemEntry.EntryType.DIRECTORY}
    assert dirs == {"@META", "@PARAM"}
    files = {e.name: e.size_bytes for e in meta.entries if e.entry_type == FilesystemEntry.EntryType.FILE}
    assert files == {n.split("/")[1]: len(f()) for n, f in metadata.FILES.items()}
    assert (tmp_path / "parameter.json").read_bytes() == metadata.parameter_json()  # 60+ packets, in bursts


def test_mavsdk_component_metadata_gets_every_parameters_metadata(tmp_path, monkeypatch):
    """Through FTP, not MAVSDK's cache: it keeps fetched files in $HOME/.cache/mavsdk (fs_utils.cpp
    get_cache_directory), here an empty HOME."""
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    from mavsdk.asyncio.plugins.component_metadata import ComponentMetadataAsync
    from mavsdk.plugins.component_metadata import MetadataType

    from autopilot.config import PARAMS

    port = free_port()

    async def gcs():
        async with vehicle_seen_by_mavsdk(port) as system:
            cm = ComponentMetadataAsync(system)
            await cm.request_autopilot_component()
            async for update in cm.subscribe_metadata_available():
                if update.type == MetadataType.PARAMETER:
                    return update

    with VehicleThread([f"udpout:127.0.0.1:{port}"], tmp_path / "state") as v:
        update = asyncio.run(asyncio.wait_for(gcs(), 60))
        assert v.endpoint.ftp.counters["opened"] >= 2  # the general file, then the parameter file
    got = json.loads(update.json_metadata)
    assert [p["name"] for p in got["parameters"]] == [s.name for s in PARAMS]
