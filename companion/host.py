"""Hosting one or many companions in one process, on one asyncio loop.

Why this exists: on a rover there is one companion per process; in simulation 60 of them
must fit a 2-core machine, which 60 Python processes (each with its own interpreter, numpy
and pymavlink) do not. The same `Companion` code runs either way, each with its own sockets;
`serve` runs them in one TaskGroup, owns the optional sweep recorder (one writer, a channel
per rover, finished in `finally`), and stops them all on SIGINT/SIGTERM or `stop`.
"""

from __future__ import annotations

import asyncio
import contextlib
import signal
from collections.abc import Callable, Sequence
from pathlib import Path

from companion.clock import Clock, clock_for
from companion.config import Settings
from companion.record import SweepRecorder
from companion.service import Companion, Endpoints
from companion.sources import SourceFactory

Build = Callable[[Settings], tuple[Endpoints, SourceFactory]]


def build_companions(
    fleet: Sequence[Settings],
    build: Build,
    clock: Clock,
    recorder: SweepRecorder | None = None,
) -> list[Companion]:
    companions = []
    for settings in fleet:
        endpoints, source = build(settings)
        companions.append(Companion(settings, endpoints, source, clock=clock, recorder=recorder))
    return companions


async def run_all(companions: Sequence[Companion], stop: asyncio.Event) -> None:
    """Run every companion until `stop` is set; a crash in one ends them all (it is a bug)."""
    async with asyncio.TaskGroup() as tg:
        for companion in companions:
            tg.create_task(companion.run(stop), name=f"companion-{companion.rover_id}")


async def serve(
    fleet: Sequence[Settings],
    build: Build,
    stop: asyncio.Event | None = None,
    on_start: Callable[[list[Companion]], None] | None = None,
) -> list[Companion]:
    """The process: companions for every settings of `fleet`, until a signal or `stop`."""
    stop = stop or asyncio.Event()
    loop = asyncio.get_running_loop()
    with contextlib.suppress(NotImplementedError, RuntimeError):
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, stop.set)
    first = fleet[0]
    clock = clock_for(first.source, first.speedup)  # one clock: aligned flooding rounds
    stream = await asyncio.to_thread(Path(first.record).open, "wb") if first.record else None
    recorder = None if stream is None else SweepRecorder(stream)
    try:
        if recorder is not None:
            recorder.start()
        companions = build_companions(fleet, build, clock, recorder)
        if on_start is not None:
            on_start(companions)
        await run_all(companions, stop)
    finally:
        if recorder is not None:
            recorder.finish()
        if stream is not None:
            stream.close()
        with contextlib.suppress(NotImplementedError, RuntimeError):
            for sig in (signal.SIGINT, signal.SIGTERM):
                loop.remove_signal_handler(sig)
    return companions
