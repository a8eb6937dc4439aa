"""rv-sitl --vehicles: external autopilots drive the rovers of our radio world.

The simulator's own rovers stand in for ArduPilot SITL: a first rv-sitl (no companions)
listens on tcp 5760-style ports, one per rover ten apart; a second one takes them as external
vehicles, routes the station's commands to them and their telemetry back, and moves its radio
world with their GLOBAL_POSITION_INT.
"""

from __future__ import annotations

import asyncio
import math

import pytest

from gcs_rv.link import Link, LinkConfig
from sitl.engine import Simulation
from sitl.external import parse_vehicles
from sitl.ports import SimPorts
from sitl.scenario import paper_1
from sitl.service import SitlConfig, run
from tests.link.live import until
from tests.ports import sim_base


def test_vehicle_specs_are_checked() -> None:
    assert [
        e.port for e in parse_vehicles("ardupilot:tcp:127.0.0.1:5760,ardupilot:tcp:127.0.0.1:5770")
    ] == [5760, 5770]
    with pytest.raises(ValueError, match="ardupilot:"):
        parse_vehicles("tcp:127.0.0.1:5760")


async def test_external_vehicles_stand_in_for_the_builtin_kinematics() -> None:
    base = sim_base(extra=(700, 710, 720, 730))
    stand_in_port = base + 700
    held: dict[str, Simulation] = {}

    def keep(name: str):  # type: ignore[no-untyped-def]
        def store(sim: Simulation) -> None:
            held.setdefault(name, sim)

        return store

    stop = asyncio.Event()
    ardupilot = SitlConfig(
        paper_1(), gcs=f"tcpin:127.0.0.1:{stand_in_port}", speedup=4.0, companions=False
    )
    tasks = [asyncio.create_task(run(ardupilot, stop, on_tick=keep("ardupilot")))]
    await until(lambda: "ardupilot" in held, 5.0)  # its ports are open once it ticks
    async with Link.open(LinkConfig("udpin:127.0.0.1:0", command_timeout_s=0.5)) as station:
        addr = station.local_address
        assert addr is not None
        vehicles = ",".join(f"ardupilot:tcp:127.0.0.1:{stand_in_port + 10 * k}" for k in range(4))
        world = SitlConfig(
            paper_1(),
            gcs=f"udpout:127.0.0.1:{addr[1]}",
            speedup=4.0,
            ports=SimPorts(base),
            vehicles=vehicles,
        )
        tasks.append(asyncio.create_task(run(world, stop, on_tick=keep("world"))))
        try:
            await until(lambda: len(station.registry.vehicles()) == 4, 5.0)
            await station.set_mode(2, "GUIDED")
            await station.arm(2)
            start = held["world"].rovers[2].body.position
            for _ in range(12):
                station.send_velocity(2, 0.8, 0.0)
                await asyncio.sleep(0.25 / 4.0)
            await asyncio.sleep(0.3)
            real = held["ardupilot"].rovers[2].body
            mirrored = held["world"].rovers[2].body
            assert held["ardupilot"].rovers[2].autopilot.mode == 15  # the command reached it
            assert math.dist(start, mirrored.position) > 1.0  # our world moved with it
            assert mirrored.position == pytest.approx(real.position, abs=0.3)
            assert held["world"].rovers[2].external
        finally:
            stop.set()
            await asyncio.gather(*tasks)
