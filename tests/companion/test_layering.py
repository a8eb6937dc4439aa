"""The companion's layering, checked: a pure core, and the simulator reached in one place.

- The DOA, the tracker, the obstacle state, the config and Algorithm 2's wire adapter load
  no asyncio, no mcap, no simulator and none of the service: they take values and time as
  arguments (probed in a fresh interpreter).
- Only the `sim` scan source imports `sitl` (its feed format and port map); nothing of the
  companion imports the ground station or its UI (read from the sources, so an import
  added anywhere later fails here).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

COMPANION = Path(__file__).resolve().parents[2] / "companion"
PURE = (
    "companion.sweep",
    "companion.doa",
    "companion.pattern",
    "companion.neighbours",
    "companion.obstacles",
    "companion.config",
    "companion.flooding",
    "companion.state",
    "companion.sources.iw_parse",
    "companion.core",
)
FORBIDDEN = (
    "asyncio",
    "mcap",
    "sitl",
    "textual",
    "gcs_rv.link",
    "gcs_rv.station",
    "gcs_rv.tui",
    "gcs_rv.log",
    "companion.service",
    "companion.host",
    "companion.radio",
    "companion.links",
    "companion.cli",
    "companion.sources.sim",
)

PROBE = """
import json, sys
for name in NAMES:
    __import__(name)
print(json.dumps(sorted(sys.modules)))
"""


def loaded_by(names: tuple[str, ...]) -> set[str]:
    code = PROBE.replace("NAMES", repr(names))
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True, timeout=60
    ).stdout
    return set(json.loads(out))


def test_the_pure_modules_load_no_io_simulator_or_service() -> None:
    loaded = loaded_by(PURE)
    assert set(PURE) <= loaded
    leaked = sorted(m for m in loaded if any(m == f or m.startswith(f + ".") for f in FORBIDDEN))
    assert leaked == []


def test_the_probe_sees_a_forbidden_module_when_one_is_loaded() -> None:
    assert "asyncio" in loaded_by(("companion.service",))


def imports_of(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_only_the_sim_source_imports_the_simulator_and_nothing_imports_the_station() -> None:
    importers = {}
    for path in sorted(COMPANION.rglob("*.py")):
        mods = imports_of(path)
        importers[path.relative_to(COMPANION).as_posix()] = mods
        assert not any(
            m.split(".")[0] == "textual"
            or m.startswith("gcs_rv.station")
            or m.startswith("gcs_rv.tui")
            for m in mods
        ), path
    uses_sitl = sorted(
        p
        for p, mods in importers.items()
        if any(m == "sitl" or m.startswith("sitl.") for m in mods)
    )
    assert uses_sitl == ["sources/sim.py"]
