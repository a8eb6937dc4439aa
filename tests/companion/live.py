"""rv-sitl, the companions and a test station on 127.0.0.1, all in this test's event loop.

The simulator runs in-process (`sitl.service.run`) on its own block of ports; the companions
are the real service (`companion.service.Companion`, built as the CLI builds them) with real
sockets, one task each so that a test can kill one; the station is a real `Link` listening on
a free port that collects what the companions send it. Every wait is bounded, and waits for
the world are in simulated time (the simulator may lag its speedup on a loaded machine).
"""

from __future__ import annotations

import asyncio
import contextlib
from collections import defaultdict
from collections.abc import AsyncIterator, Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from companion import cli
from companion.clock import SimClock
from companion.config import Settings, check, combine
from companion.host import build_companions
from companion.service import Companion
from gcs_rv.link import Link, LinkConfig, LinkOpenError, Received
from gcs_rv.protocol import (
    LinkStateAssembler,
    NeighbourList,
    NeighbourListAssembler,
    ObstacleState,
    decode_obstacle_state,
)
from sitl.engine import Simulation
from sitl.ports import SimPorts
from sitl.scenario import Scenario
from sitl.service import SitlConfig
from sitl.service import run as run_sitl
from tests.ports import sim_base


def free_base_port() -> int:
    """A block of ports for the simulator and up to 8 companions (and base + 999, where the
    autopilots' own telemetry goes), checked free and split by xdist worker (tests/ports.py,
    as every other test that runs a simulator takes its ports)."""
    return sim_base(rovers=8, extra=(999,))


@dataclass(slots=True)
class Heard:
    """What the test station received from the companions (component 191)."""

    lists: dict[int, NeighbourList] = field(default_factory=dict)
    obstacles: dict[int, list[ObstacleState]] = field(default_factory=lambda: defaultdict(list))
    forwarded: set[tuple[int, int]] = field(default_factory=set)  # (origin, sender) of adverts
    list_assembler: NeighbourListAssembler = field(default_factory=NeighbourListAssembler)
    advert_pages: dict[int, LinkStateAssembler] = field(default_factory=dict)

    def on_list(self, r: Received) -> None:
        done = self.list_assembler.add(r.msg, r.t_s)
        if done is not None:
            self.lists[done.rover_id] = done

    def on_obstacle(self, r: Received) -> None:
        state = decode_obstacle_state(r.msg)
        self.obstacles[state.rover_id].append(state)

    def on_link_state(self, r: Received) -> None:
        sender = r.msg.get_srcSystem()
        pages = self.advert_pages.setdefault(sender, LinkStateAssembler())
        advert = pages.add(r.msg, r.t_s)
        if advert is not None:
            self.forwarded.add((advert.origin, sender))


@dataclass(slots=True)
class World:
    station: Link
    heard: Heard
    sims: list[Simulation]
    companions: dict[int, Companion]
    tasks: dict[int, asyncio.Task[None]]
    speedup: float

    @property
    def sim(self) -> Simulation:
        return self.sims[0]

    def true_neighbours(self, rover: int) -> set[int]:
        return {
            b if a == rover else a
            for (a, b), lk in self.sim.links.items()
            if lk.up and rover in (a, b)
        }

    def true_edges(self, alive: set[int] | None = None) -> set[tuple[int, int]]:
        return {
            (a, b)
            for (a, b), lk in self.sim.links.items()
            if lk.up and (alive is None or {a, b} <= alive)
        }

    async def kill(self, rover: int) -> None:
        task = self.tasks.pop(rover)
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task

    async def sim_advance(self, sim_s: float, timeout_s: float = 10.0) -> None:
        """Wait until the simulated world has moved on by sim_s (it may lag its speedup)."""
        end = self.sim.now_s + sim_s
        await until(lambda: self.sim.now_s >= end, timeout_s, f"{sim_s} s of simulated time")


async def until(condition: Callable[[], bool], timeout_s: float, what: str) -> None:
    try:
        async with asyncio.timeout(timeout_s):
            while not condition():  # noqa: ASYNC110 - polls plain state that has no event
                await asyncio.sleep(0.01)
    except TimeoutError:
        raise AssertionError(f"not within {timeout_s} s: {what}") from None


def fleet_settings(
    scenario: Scenario, base: int, gcs_port: int, speedup: float, overrides: Mapping[str, Any]
) -> list[Settings]:
    flags = {
        "source": "sim",
        "sim.base_port": base,
        "gcs": f"udpout:127.0.0.1:{gcs_port}",
        "speedup": speedup,
        **overrides,
    }
    return [check(combine({}, {**flags, "rover_id": r.system_id})) for r in scenario.rovers]


def _started(sims: list[Simulation], task: asyncio.Task[Simulation]) -> Callable[[], bool]:
    return lambda: bool(sims) or task.done()


async def _start_simulator(
    scenario: Scenario, speedup: float, stop: asyncio.Event, sims: list[Simulation]
) -> tuple[int, asyncio.Task[Simulation]]:
    """rv-sitl on a free block of ports (another block if something holds one of them)."""
    for _ in range(5):
        base = free_base_port()
        # the autopilots' own telemetry for a ground station goes to a port nobody reads: the
        # test station is there for the companions, and on a loaded machine thousands of
        # telemetry datagrams a second would crowd them out of its socket
        sitl = SitlConfig(
            scenario,
            gcs=f"udpout:127.0.0.1:{base + 999}",
            speedup=speedup,
            ports=SimPorts(base),
            duration_s=3600.0,
        )
        task = asyncio.create_task(
            run_sitl(sitl, stop, on_tick=lambda s: None if sims else sims.append(s))
        )
        await until(_started(sims, task), 10.0, "the simulator started")
        if not task.done():
            return base, task
        with contextlib.suppress(LinkOpenError):
            task.result()
    raise AssertionError("no free block of ports for the simulator")


@contextlib.asynccontextmanager
async def world(
    scenario: Scenario, *, speedup: float, overrides: Mapping[str, Any] | None = None
) -> AsyncIterator[World]:
    heard = Heard()
    async with Link.open(LinkConfig("udpin:127.0.0.1:0", heartbeat_period_s=None)) as station:
        station.on("GCSRV_NEIGHBOUR_LIST", heard.on_list)
        station.on("GCSRV_OBSTACLE_STATE", heard.on_obstacle)
        station.on("GCSRV_LINK_STATE", heard.on_link_state)
        address = station.local_address
        assert address is not None
        stop = asyncio.Event()
        sims: list[Simulation] = []
        base, sim_task = await _start_simulator(scenario, speedup, stop, sims)
        fleet = fleet_settings(scenario, base, address[1], speedup, overrides or {})
        companions = build_companions(fleet, cli.resolve, SimClock(speedup))
        companion_stop = asyncio.Event()
        tasks = {c.rover_id: asyncio.create_task(c.run(companion_stop)) for c in companions}
        try:
            yield World(station, heard, sims, {c.rover_id: c for c in companions}, tasks, speedup)
        finally:
            companion_stop.set()
            for task in tasks.values():
                await asyncio.wait_for(task, 5.0)
            stop.set()
            await asyncio.wait_for(sim_task, 5.0)
