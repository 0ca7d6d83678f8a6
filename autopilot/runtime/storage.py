"""Persisted mission and parameters, written to disk atomically: the mission store's persistence
(core.mission.store.MissionPersistence) and the protocol's parameter store.

Each accepted mission or parameter set is written to a temporary file in the state directory,
flushed and fsynced, then renamed over the old file (POSIX rename is atomic), so a crash or a
full disk leaves the previous file whole. A write that fails raises StoreError and the protocol
keeps the old mission or value. The mission file is a QGroundControl .plan (readable and
editable by people and GCSs); the parameters file is YAML of the values that differ from the
defaults, keyed by MAVLink name.
"""

from __future__ import annotations

import json
import logging
import os
import tempfile
from pathlib import Path

import yaml

from autopilot.config import SPECS, ConfigError, Params, params_from_mapping
from autopilot.core.geometry.geo import Home
from autopilot.core.mission.files import MissionFileError, format_plan, load_mission_text
from autopilot.core.mission.geofence import FenceStore, fence_error
from autopilot.core.mission.items import Mission, MissionItem
from autopilot.core.mission.store import MissionStore, StoreError
from autopilot.protocol.params import ParamStore

LOG = logging.getLogger(__name__)

MISSION_FILE = "mission.plan"
PARAMS_FILE = "params.yaml"


def load_mission_file(path: str | Path) -> tuple[Home | None, Mission]:
    """(home or None, mission) from a .plan or .waypoints file; MissionFileError names the line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionFileError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    return load_mission_text(text, str(path))


def atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


class MissionFile:
    """The mission's persistence (core.mission.store.MissionPersistence): STATE_DIR/mission.plan."""

    deferred = True  # the GCS service writes on a worker thread; the control loop never waits for the disk

    def __init__(self, state_dir: str | Path):
        self.path = Path(state_dir) / MISSION_FILE

    def load(self) -> Mission:
        """The stored mission; an empty one (and one error line) if there is none or it is unreadable."""
        if not self.path.exists():
            return Mission()
        try:
            _home, mission = load_mission_text(self.path.read_text(encoding="utf-8"), str(self.path))
        except (OSError, MissionFileError) as exc:
            LOG.error("mission: %s unreadable, starting without a mission (%s)", self.path, exc)
            return Mission()
        LOG.info("mission: %d items from %s", len(mission), self.path)
        return mission

    def write(self, home: Home | None, mission: Mission) -> None:
        """Persist ``mission`` (any thread); StoreError when the disk refuses."""
        try:
            atomic_write(self.path, format_plan(home or Home(0.0, 0.0), mission))
        except OSError as exc:
            raise StoreError(f"cannot write {self.path.name} ({exc.strerror or exc})") from None


def file_mission_store(state_dir: str | Path, home: Home) -> MissionStore:
    """The vehicle's mission store, persisted in ``state_dir`` and loaded from it."""
    persistence = MissionFile(state_dir)
    return MissionStore(persistence.load(), home, persistence)


FENCE_FILE = "fence.json"


class FenceFile:
    """The geofence's persistence (core.mission.geofence.FencePersistence): STATE_DIR/fence.json, the items
    as uploaded (command, frame, params, x = latitude, y = longitude)."""

    def __init__(self, state_dir: str | Path):
        self.path = Path(state_dir) / FENCE_FILE

    def load(self) -> Mission:
        if not self.path.exists():
            return Mission()
        try:
            raw = json.loads(self.path.read_text(encoding="utf-8"))
            items = tuple(
                MissionItem(
                    int(d["command"]),
                    int(d["frame"]),
                    *(float(v) for v in d["params"]),
                    float(d["x"]),
                    float(d["y"]),
                    float(d.get("z", 0.0)),
                )
                for d in raw["items"]
            )
        except (OSError, ValueError, KeyError, TypeError) as exc:
            LOG.error("fence: %s unreadable, starting without a fence (%s)", self.path, exc)
            return Mission()
        if (err := fence_error(items)) is not None:
            LOG.error("fence: %s is not a fence, starting without one (%s)", self.path, err.text)
            return Mission()
        LOG.info("fence: %d items from %s", len(items), self.path)
        return Mission(items)

    def write(self, items: Mission) -> None:
        doc = {
            "items": [
                {
                    "command": it.command,
                    "frame": it.frame,
                    "params": [it.param1, it.param2, it.param3, it.param4],
                    "x": it.x,
                    "y": it.y,
                    "z": it.z,
                }
                for it in items.items
            ]
        }
        try:
            atomic_write(self.path, json.dumps(doc, indent=1) + "\n")
        except OSError as exc:
            raise StoreError(f"cannot write {self.path.name} ({exc.strerror or exc})") from None


def file_fence_store(state_dir: str | Path) -> FenceStore:
    persistence = FenceFile(state_dir)
    return FenceStore(persistence.load(), persistence)


class FileParamStore(ParamStore):
    def __init__(self, state_dir: str | Path, base: Params | None = None):
        self.path = Path(state_dir) / PARAMS_FILE
        params = base or Params()
        if self.path.exists():
            try:
                tree = yaml.safe_load(self.path.read_text(encoding="utf-8")) or {}
                params = params_from_mapping(tree, params, str(self.path))
                LOG.info("parameters: %d stored values from %s", len(tree), self.path)
            except (OSError, yaml.YAMLError, ConfigError) as exc:
                LOG.error("parameters: %s unreadable, using the config's values (%s)", self.path, exc)
        super().__init__(params)

    def replace(self, params: Params) -> None:
        changed = {k: v for k, v in params.items() if v != SPECS[k].default}
        try:
            atomic_write(self.path, yaml.safe_dump(changed, sort_keys=True))
        except OSError as exc:
            raise StoreError(f"cannot write {self.path.name} ({exc.strerror or exc})") from None
        super().replace(params)
