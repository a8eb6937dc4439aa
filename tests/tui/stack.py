"""A live fleet for the TUI tests: rv-sitl in-process, the companions as one child process,
the station and its Textual app on this loop, all on 127.0.0.1."""

from __future__ import annotations

import asyncio
import contextlib
import sys
from collections.abc import AsyncIterator
from dataclasses import dataclass

from gcs_rv.link import Link, LinkConfig
from gcs_rv.station.profiles import FIELD
from gcs_rv.station.station import Station, StationConfig
from sitl.engine import Simulation
from sitl.ports import SimPorts
from sitl.scenario import paper_1
from sitl.service import SitlConfig, run
from tests.link.live import until
from tests.ports import sim_base

SPEEDUP = 10.0


@dataclass
class Stack:
    station: Station
    sim: Simulation


@contextlib.asynccontextmanager
async def fleet() -> AsyncIterator[Stack]:
    base = sim_base()
    async with Link.open(LinkConfig("udpin:127.0.0.1:0", max_peers=64)) as link:
        addr = link.local_address
        assert addr is not None
        held: list[Simulation] = []
        stop = asyncio.Event()
        cfg = SitlConfig(
            paper_1(), gcs=f"udpout:127.0.0.1:{addr[1]}", speedup=SPEEDUP, ports=SimPorts(base)
        )

        def keep(sim: Simulation) -> None:
            if not held:
                held.append(sim)

        sitl = asyncio.create_task(run(cfg, stop, on_tick=keep))
        companions = await asyncio.create_subprocess_exec(
            sys.executable,
            "-m",
            "companion.cli",
            "--sim",
            "--rovers",
            "1-4",
            "--base-port",
            str(base),
            "--gcs",
            f"udpout:127.0.0.1:{addr[1]}",
            "--speedup",
            str(SPEEDUP),
            "--profile",
            "field",
            stdout=asyncio.subprocess.DEVNULL,
            stderr=asyncio.subprocess.DEVNULL,
        )
        station_cfg = StationConfig(root=1, profile=FIELD, speedup=SPEEDUP, vehicle_clock=True)
        try:
            async with Station(link, station_cfg) as station:
                await until(lambda: len(station.ready_rovers()) == 4 and bool(held), 30.0)
                await until(
                    lambda: station.result is not None and len(station.result.tree.members) == 4,
                    30.0,
                )
                yield Stack(station, held[0])
        finally:
            companions.terminate()
            try:
                await asyncio.wait_for(companions.wait(), 5.0)
            except TimeoutError:
                companions.kill()
                await companions.wait()
            stop.set()
            await sitl
