"""rv-sitl over loopback UDP: a real station link drives the simulated rovers."""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import AsyncIterator

import pytest

from gcs_rv.link import Link, LinkConfig, VelocityFrame
from gcs_rv.link.commands import CommandRejectedError, CommandRequest
from gcs_rv.protocol import load_dialect
from sitl.engine import Simulation
from sitl.scenario import paper_1
from sitl.service import SitlConfig, run
from tests.link.live import until

SPEEDUP = 5.0


@contextlib.asynccontextmanager
async def fleet() -> AsyncIterator[tuple[Link, list[Simulation]]]:
    """A station listening on a free port and rv-sitl (paper-1, no companions) sending to it."""
    async with Link.open(LinkConfig("udpin:127.0.0.1:0", command_timeout_s=0.3)) as station:
        addr = station.local_address
        assert addr is not None
        stop = asyncio.Event()
        sims: list[Simulation] = []
        cfg = SitlConfig(
            paper_1(),
            gcs=f"udpout:127.0.0.1:{addr[1]}",
            speedup=SPEEDUP,
            companions=False,
            duration_s=600.0,
        )

        def keep(sim: Simulation) -> None:
            if not sims:
                sims.append(sim)

        task = asyncio.create_task(run(cfg, stop, on_tick=keep))
        try:
            await until(lambda: len(station.registry.vehicles()) == 4, 5.0)
            yield station, sims
        finally:
            stop.set()
            await asyncio.wait_for(task, 5.0)


async def sim_sleep(seconds: float) -> None:
    await asyncio.sleep(seconds / SPEEDUP)


async def test_station_sees_four_rovers_in_hold_and_can_guide_and_arm_one() -> None:
    async with fleet() as (station, _):
        vehicles = {v.system_id: v for v in station.registry.vehicles()}
        assert sorted(vehicles) == [1, 2, 3, 4]
        assert {v.mode for v in vehicles.values()} == {"HOLD"}
        await station.set_mode(2, "GUIDED")
        await station.arm(2)
        await until(lambda: station.registry.get((2, 1)).mode == "GUIDED", 3.0)  # type: ignore[union-attr]
        await until(lambda: station.registry.get((2, 1)).armed, 3.0)  # type: ignore[union-attr]
        d = load_dialect()
        no_such_mode = CommandRequest(2, 1, d.MAV_CMD_DO_SET_MODE, (1.0, 2.0, 0, 0, 0, 0, 0))
        with pytest.raises(CommandRejectedError):
            await station.command(no_such_mode)  # Rover has no mode 2


async def test_velocity_moves_the_rover_then_the_guided_timeout_stops_it() -> None:
    async with fleet() as (station, sims):
        await station.set_mode(3, "GUIDED")
        await station.arm(3)
        sim = sims[0]
        start = sim.rovers[3].body.position
        yaw0 = sim.rovers[3].body.yaw_rad
        for _ in range(16):  # 4 s of simulated time at 4 Hz, straight ahead
            station.send_velocity(3, 0.8, 0.0, VelocityFrame.BODY_NED)
            await sim_sleep(0.25)
        body = sim.rovers[3].body
        moved = math.dist(start, body.position)
        assert body.speed_m_s == pytest.approx(0.8, abs=0.05)
        assert 2.0 < moved < 3.5
        direction = math.atan2(body.y_m - start[1], body.x_m - start[0])
        assert abs(math.remainder(direction - yaw0, math.tau)) < math.radians(5)
        await sim_sleep(5.0)
        assert body.speed_m_s == 0.0


async def test_a_rejected_frame_does_not_move_it_and_hold_stops_it() -> None:
    async with fleet() as (station, sims):
        d = load_dialect()
        await station.set_mode(4, "GUIDED")
        await station.arm(4)
        sim = sims[0]
        bad = d.MAVLink_set_position_target_local_ned_message(
            0, 4, 1, d.MAV_FRAME_GLOBAL, 3559, 0, 0, 0, 1.0, 0, 0, 0, 0, 0, 0, 0
        )
        for _ in range(8):
            station.send(bad, 4)
            await sim_sleep(0.25)
        assert sim.rovers[4].body.speed_m_s == 0.0
        for _ in range(12):
            station.send_velocity(4, 0.5, 0.0)
            await sim_sleep(0.25)
        assert sim.rovers[4].body.speed_m_s > 0.4
        await station.set_mode(4, "HOLD")
        station.send_velocity(4, 0.5, 0.0)
        await sim_sleep(1.5)
        assert sim.rovers[4].body.speed_m_s == 0.0
