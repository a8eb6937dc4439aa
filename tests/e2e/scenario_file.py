"""A built-in scenario with its faults changed, written as the TOML file that
`gcs-rv demo --scenario-file` hands to rv-sitl (sitl.scenario.load_toml reads it back)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from sitl.scenario import FaultSpec, Scenario, load_toml
from sitl.world import Circle, Polygon


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string is a JSON string
    if isinstance(v, tuple | list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"no TOML for {v!r}")


def _table(obj: Any) -> dict[str, Any]:
    return {
        f.name: getattr(obj, f.name)
        for f in dataclasses.fields(obj)
        if getattr(obj, f.name) is not None
    }


def _obstacle(o: Circle | Polygon) -> dict[str, Any]:
    if isinstance(o, Circle):
        return {"centre": list(o.centre), "radius_m": o.radius_m, "blocks_los": o.blocks_los}
    return {"vertices": [list(v) for v in o.vertices], "blocks_los": o.blocks_los}


def to_toml(s: Scenario) -> str:
    lines: list[str] = []
    nested = {"rovers", "radio", "obstacles", "faults", "scan", "sonar", "kinematics"}
    for key, v in _table(s).items():
        if key not in nested:
            lines.append(f"{key} = {_value(v)}")
    for key in ("radio", "scan", "sonar", "kinematics"):
        lines.append(f"\n[{key}]")
        lines += [f"{k} = {_value(v)}" for k, v in _table(getattr(s, key)).items()]
    arrays: list[tuple[str, list[dict[str, Any]]]] = [
        ("rovers", [_table(r) for r in s.rovers]),
        ("obstacles", [_obstacle(o) for o in s.obstacles]),
        ("faults", [_table(f) for f in s.faults]),
    ]
    for key, rows in arrays:
        for row in rows:
            lines.append(f"\n[[{key}]]")
            lines += [f"{k} = {_value(v)}" for k, v in row.items()]
    return "\n".join(lines) + "\n"


def write(path: Path, scenario: Scenario, *faults: FaultSpec) -> Path:
    """`scenario` with these faults in place of its own, as TOML at `path` (checked to read
    back as the same scenario)."""
    s = dataclasses.replace(scenario, faults=tuple(faults))
    path.write_text(to_toml(s))
    assert load_toml(path) == s, "the scenario file does not read back as written"
    return path
