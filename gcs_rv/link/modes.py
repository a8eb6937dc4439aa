"""ArduPilot Rover flight modes by name, taken from the dialect's ROVER_MODE enum.

Why this exists: operators and the station say "GUIDED" and "HOLD"; the wire says 15 and 4.
The table comes from the generated dialect, so it follows ardupilotmega.xml, not a copy.
"""

from __future__ import annotations

from functools import cache

from gcs_rv.protocol import load_dialect

ROVER_TYPES = frozenset({10, 11})  # MAV_TYPE_GROUND_ROVER, MAV_TYPE_SURFACE_BOAT
AUTOPILOT_ARDUPILOTMEGA = 3


class UnknownModeError(ValueError):
    """A mode name that ArduPilot Rover does not have."""


@cache
def rover_modes() -> dict[str, int]:
    """{"MANUAL": 0, ..., "HOLD": 4, ..., "GUIDED": 15, ...}"""
    entries = load_dialect().enums["ROVER_MODE"]
    return {
        e.name.removeprefix("ROVER_MODE_"): value
        for value, e in entries.items()
        if not e.name.endswith("_ENUM_END")
    }


@cache
def _names() -> dict[int, str]:
    return {value: name for name, value in rover_modes().items()}


def rover_mode_number(name: str) -> int:
    try:
        return rover_modes()[name.upper()]
    except KeyError:
        raise UnknownModeError(f"Rover has no mode {name!r}") from None


def mode_name(mav_type: int, autopilot: int, custom_mode: int) -> str | None:
    """The mode name of a heartbeat, for ArduPilot rovers and boats; None for others."""
    if autopilot != AUTOPILOT_ARDUPILOTMEGA or mav_type not in ROVER_TYPES:
        return None
    return _names().get(custom_mode, f"MODE_{custom_mode}")
