"""The layers import downwards only (docs/architecture.md): read from every module's own imports.

The autopilot and the drivers never import the simulator: SITL stands in for the hardware, so
it may use the autopilot's pieces (the hull, the pilot), never the reverse. The pure core
imports no protocol, runtime or driver module; the protocol layer no runtime or driver.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# the core's packages bottom up: each may import those before it (and the config, the types)
CORE_ORDER = ("lanes", "geometry", "model", "navigation", "guidance", "control", "pilot", "mission", "vehicle")
CORE = tuple(f"autopilot.core.{name}" for name in CORE_ORDER)
# SITL's packages bottom up: each may import those before it and any layer of the autopilot and
# the drivers (it stands in for the hardware around the real autopilot)
SITL_ORDER = ("plant", "scenarios", "devices", "sim", "bringup", "ground_station", "cli")
SITL = tuple(f"sitl.{name}" for name in SITL_ORDER)
AUTOPILOT = {"autopilot.config", "autopilot.schema", "autopilot.types", *CORE}

# layer -> the project's layers it may import (stdlib and third-party packages are not checked)
ALLOWED = {
    **{layer: {"autopilot.config", "autopilot.schema", "autopilot.types", *CORE[:k]} for k, layer in enumerate(CORE)},
    "autopilot.types": {"autopilot.core.lanes"},  # NavState's components are elementwise values
    "autopilot.config": set(),
    "autopilot.schema": {"autopilot.config"},  # the YAML files' shapes are checked by one loader
    "autopilot.vehicle_file": {"autopilot.config", "autopilot.schema", "autopilot.resources", *CORE},
    "autopilot.param_files": {"autopilot.config"},  # parameter sets as the files ground stations load
    "autopilot.reference": {"autopilot.config", *CORE},  # prints the generated docs tables
    "autopilot.resources": set(),
    "autopilot.protocol": AUTOPILOT,
    "drivers": {*AUTOPILOT, "autopilot.resources"},
    "autopilot.runtime": {*AUTOPILOT, "autopilot.protocol", "autopilot.resources", "autopilot.vehicle_file", "drivers"},
}
ALLOWED["autopilot.core.lanes"] = set()  # below the types: floats and arrays only
EDGE = set(ALLOWED) | {"autopilot.param_files", "autopilot.reference", "autopilot.resources"}
ALLOWED |= {layer: EDGE | set(SITL[:k]) for k, layer in enumerate(SITL)}


def _layer(module: str) -> str:
    """The layer a module belongs to: a core or SITL package, else the top two names."""
    parts = module.split(".")
    if parts[:2] == ["autopilot", "core"] and len(parts) > 2:
        return ".".join(parts[:3])
    if parts[0] in ("autopilot", "sitl") and len(parts) > 1:
        return ".".join(parts[:2])
    return parts[0]


def _imports(path: Path, root: Path = ROOT) -> list[tuple[int, str]]:
    module = ".".join(path.relative_to(root).with_suffix("").parts)
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against this module's package
                base = package[: len(package) - node.level + 1]
                out.append((node.lineno, ".".join(base + ([node.module] if node.module else []))))
            else:
                out.append((node.lineno, node.module))
    return out


def _modules():
    for top in ("autopilot", "drivers", "sitl"):
        yield from sorted((ROOT / top).rglob("*.py"))


def test_the_layer_check_sees_a_forbidden_import(tmp_path):
    """The checker itself: a relative import out of the core into runtime is caught (the probe
    is written to a copy of the package's place, never into the source tree)."""
    fake = tmp_path / "autopilot" / "core" / "_layer_probe.py"
    fake.parent.mkdir(parents=True)
    fake.write_text("from ..runtime import loop\nimport sitl.plant.model\n")
    found = [name for _, name in _imports(fake, root=tmp_path)]
    assert found == ["autopilot.runtime", "sitl.plant.model"]


def test_every_module_imports_only_the_layers_below_its_own():
    """The autopilot and the drivers never the simulator; the core's and SITL's packages downwards."""
    bad = []
    for path in _modules():
        own = _layer(".".join(path.relative_to(ROOT).with_suffix("").parts))
        for line, name in _imports(path):
            layer = _layer(name)
            if not layer.startswith(("autopilot", "drivers", "sitl")) or layer == own:
                continue
            if layer not in ALLOWED[own]:
                bad.append(
                    f"{path.relative_to(ROOT)}:{line} imports {name} ({own} may import "
                    f"{', '.join(sorted(ALLOWED[own])) or 'nothing of the project'})"
                )
    assert not bad, "\n".join(bad)


FORBIDDEN_IN_CORE = (
    "open(",
    ".read_text(",
    ".write_text(",
    "import asyncio",
    "import socket",
    "time.monotonic",
    "time.time(",
    "print(",
)


def test_the_core_and_the_protocol_do_no_io_and_read_no_clock():
    """Files are read at the edge (runtime.storage), time is passed in: the pure layers never
    touch a file, a socket, the event loop or a clock."""
    bad = []
    for layer in ("core", "protocol"):
        for path in sorted((ROOT / "autopilot" / layer).rglob("*.py")):
            for n, line in enumerate(path.read_text().splitlines(), 1):
                code = line.split("#", 1)[0]
                bad += [f"{path.relative_to(ROOT)}:{n}: {w}" for w in FORBIDDEN_IN_CORE if w in code]
    assert not bad, "\n".join(bad)


# the vehicle's behaviour inside the core, bottom up: a module may import those before it, never
# one after (a mode does not know the behaviour that holds it; a failsafe row not the modes' code
# beyond their numbers; the protocol reads the registry, not the behaviour)
VEHICLE_ORDER = ("events", "modes", "failsafes", "vehicle_state", "tick", "mission_run", "behaviour")


def test_the_vehicle_modules_import_upwards_only():
    bad = []
    for i, name in enumerate(VEHICLE_ORDER):
        path = ROOT / "autopilot" / "core" / "vehicle" / f"{name}.py"
        tree = ast.parse(path.read_text())
        deferred = {
            id(n)
            for f in ast.walk(tree)
            if isinstance(f, (ast.FunctionDef, ast.If))
            for n in ast.walk(f)
            if isinstance(n, ast.ImportFrom)
        }  # TYPE_CHECKING and lazy imports
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and id(node) not in deferred:
                module = node.module.removeprefix("autopilot.core.vehicle.")
                if module in VEHICLE_ORDER[i + 1 :] or module == name:
                    bad.append(f"core/vehicle/{name}.py:{node.lineno} imports {node.module}")
    assert not bad, "\n".join(bad)


def test_the_protocol_reads_the_mode_registry_not_the_behaviour():
    for path in sorted((ROOT / "autopilot" / "protocol").glob("*.py")):
        names = [name for _, name in _imports(path)]
        assert not any(
            n.startswith(("autopilot.core.vehicle.behaviour", "autopilot.core.vehicle.mission_run")) for n in names
        ), path
