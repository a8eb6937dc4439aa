"""The core is pure: importing it must not pull in our I/O, UI or codec modules.

The standard library's `socket` is not checked here: networkx imports it by itself. That no
module of ours imports socket is checked statically by the import-linter contracts in
pyproject.toml (run by `make test`).
"""

from __future__ import annotations

import json
import subprocess
import sys

FORBIDDEN = (
    "textual",
    "pymavlink",
    "mcap",
    "asyncio",
    "gcs_rv.link",
    "gcs_rv.protocol",
    "gcs_rv.station",
    "gcs_rv.tui",
    "gcs_rv.log",
    "gcs_rv.cli",
    "companion",
    "sitl",
)

# Every module of the package, found on disk, so that a new one cannot escape the check.
PROBE = """
import importlib, json, pkgutil, sys
import gcs_rv.core
names = [m.name for m in pkgutil.iter_modules(gcs_rv.core.__path__, "gcs_rv.core.")]
for name in names:
    importlib.import_module(name)
print(json.dumps({"imported": names, "loaded": sorted(sys.modules)}))
"""


def test_importing_the_core_loads_no_io_or_ui_module() -> None:
    out = subprocess.run(
        [sys.executable, "-c", PROBE], check=True, capture_output=True, text=True
    ).stdout
    probe = json.loads(out)
    loaded = set(probe["loaded"])
    # the probe really imported the whole core, the modules that import no other one included
    assert {"gcs_rv.core.controller", "gcs_rv.core.linkstate", "gcs_rv.core.profile"} <= set(
        probe["imported"]
    )
    assert set(probe["imported"]) <= loaded
    leaked = sorted(m for m in loaded if any(m == f or m.startswith(f + ".") for f in FORBIDDEN))
    assert leaked == []


def test_the_probe_can_fail() -> None:
    """The same check sees a forbidden module when one is imported."""
    probe = PROBE.replace("import importlib,", "import asyncio, importlib,")
    out = subprocess.run(
        [sys.executable, "-c", probe], check=True, capture_output=True, text=True
    ).stdout
    assert "asyncio" in json.loads(out)["loaded"]
