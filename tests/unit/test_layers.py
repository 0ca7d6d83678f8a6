"""The layers import downwards only (docs/architecture.md): read from every module's own imports.

The autopilot and the drivers never import the simulator: SITL stands in for the hardware, so
it may use the autopilot's pieces (the hull, the pilot), never the reverse. The pure core
imports no protocol, runtime or driver module; the protocol layer no runtime or driver.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# layer -> the project's layers it may import (stdlib and third-party packages are not checked)
ALLOWED = {
    "autopilot.core": {"autopilot.config", "autopilot.types"},
    "autopilot.types": {"autopilot.core"},  # NavState's components are core.elementwise values
    "autopilot.config": set(),
    "autopilot.param_files": {"autopilot.config"},  # parameter sets as the files ground stations load
    "autopilot.reference": {"autopilot.config", "autopilot.core"},  # prints the generated docs tables
    "autopilot.resources": set(),
    "autopilot.protocol": {"autopilot.config", "autopilot.core", "autopilot.types"},
    "drivers": {"autopilot.config", "autopilot.core", "autopilot.resources", "autopilot.types"},
    "autopilot.runtime": {
        "autopilot.config",
        "autopilot.core",
        "autopilot.protocol",
        "autopilot.resources",
        "autopilot.types",
        "drivers",
    },
}


def _layer(module: str) -> str:
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] == "autopilot" and len(parts) > 1 else parts[0]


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
    for top in ("autopilot", "drivers"):
        yield from sorted((ROOT / top).rglob("*.py"))


def test_the_layer_check_sees_a_forbidden_import(tmp_path):
    """The checker itself: a relative import out of the core into runtime is caught (the probe
    is written to a copy of the package's place, never into the source tree)."""
    fake = tmp_path / "autopilot" / "core" / "_layer_probe.py"
    fake.parent.mkdir(parents=True)
    fake.write_text("from ..runtime import loop\nimport sitl.model\n")
    found = [name for _, name in _imports(fake, root=tmp_path)]
    assert found == ["autopilot.runtime", "sitl.model"]


def test_no_module_of_the_autopilot_or_the_drivers_imports_the_simulator_or_a_layer_above_it():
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
        path = ROOT / "autopilot" / "core" / f"{name}.py"
        tree = ast.parse(path.read_text())
        deferred = {
            id(n)
            for f in ast.walk(tree)
            if isinstance(f, (ast.FunctionDef, ast.If))
            for n in ast.walk(f)
            if isinstance(n, ast.ImportFrom)
        }  # TYPE_CHECKING and lazy imports
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1 and id(node) not in deferred:
                later = node.module in VEHICLE_ORDER[i + 1 :] or node.module == name
                if later:
                    bad.append(f"core/{name}.py:{node.lineno} imports core.{node.module}")
    assert not bad, "\n".join(bad)


def test_the_protocol_reads_the_mode_registry_not_the_behaviour():
    for path in sorted((ROOT / "autopilot" / "protocol").glob("*.py")):
        names = [name for _, name in _imports(path)]
        assert not any(n.startswith(("autopilot.core.behaviour", "autopilot.core.mission_run")) for n in names), path
