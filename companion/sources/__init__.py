"""Scan sources: where a companion's antenna sweeps come from, behind one interface.

Why this exists: the DOA, the neighbour tracking and everything downstream must not know
whether the sweeps come from the simulator (`sim`, sim.py), from `iw` stepping a pan servo on
a real rover (`iw:IFACE`, iw.py) or from a recording (`replay:FILE.mcap`, replay.py). Each
source is an object with `sweeps()`, an async generator of `companion.sweep.Sweep` that
cleans up its sockets, processes or files in `finally`. What a source needs from the
companion (its clock, its yaw, a way to command the flight controller) comes in a
`SourceContext`, so sources can be tested with fakes.
"""

from __future__ import annotations

from collections.abc import AsyncGenerator, Awaitable, Callable
from dataclasses import dataclass
from typing import Any, Protocol

from companion.sweep import Sweep


@dataclass(frozen=True, slots=True)
class SourceContext:
    rover_id: int
    clock: Callable[[], float]  # the companion's time (speedup applied), s
    speedup: float
    yaw_rad: Callable[[], float | None]  # the rover's yaw from ATTITUDE, None if not known
    command: Callable[[Any], Awaitable[Any]]  # COMMAND_LONG to the flight controller (ack)


class ScanSource(Protocol):
    def sweeps(self) -> AsyncGenerator[Sweep, None]: ...


SourceFactory = Callable[[SourceContext], ScanSource]
