"""How the operator reads a rover's name: one convention for the station, its TUI, and the
replay and reports of its logs."""

from __future__ import annotations

from collections.abc import Mapping


def rover_label(rover_id: int, names: Mapping[int, str] | None = None) -> str:
    """A rover as the operator reads it: its system id, after its name where one is known
    (the simulator calls the paper's rovers R0-R3, system ids 1-4): `R1#2`, else `#2`."""
    name = (names or {}).get(rover_id, "")
    return f"{name}#{rover_id}" if name else f"#{rover_id}"
