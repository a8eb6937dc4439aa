"""Two endpoints on loopback exchange every dialect message; the registry follows the rover."""

from __future__ import annotations

import pytest

from gcs_rv import protocol as p
from gcs_rv.link import VehicleAppeared, VehicleBack, VehicleLost
from tests.link.helpers import every_dialect_message, rover_heartbeat
from tests.link.live import ROVER_ID, collect, pair, until

DIALECT = (
    "GCSRV_NEIGHBOUR_LIST",
    "GCSRV_OBSTACLE_STATE",
    "GCSRV_LINK_STATE",
    "GCSRV_RENDEZVOUS_STATUS",
)


@pytest.mark.parametrize("transport", ["udp", "tcp"])
async def test_every_dialect_message_both_ways(transport: str) -> None:
    async with pair(transport) as (station, rover):
        at_station, at_rover = station.subscribe(*DIALECT), rover.subscribe(*DIALECT)
        rover.send(rover_heartbeat())
        await until(lambda: (ROVER_ID, 1) in station.registry)
        sent = every_dialect_message()
        for msg in sent:
            assert rover.send(msg) == 1
            assert station.send(msg, ROVER_ID) == 1
        for sub in (at_station, at_rover):
            got = await collect(sub, len(sent))
            assert [g.msg.get_type() for g in got] == [m.get_type() for m in sent]
            assembler = p.NeighbourListAssembler()
            lists = [
                nl
                for g in got
                if g.msg.get_type() == "GCSRV_NEIGHBOUR_LIST"
                if (nl := assembler.add(g.msg, g.t_s)) is not None
            ]
            assert [len(nl.neighbours) for nl in lists] == [3, 100]
        for link in (station, rover):
            (counters,) = link.peer_counters().values()
            assert counters.rejected == 0


async def test_registry_decodes_modes_and_marks_a_silent_rover_lost_then_back() -> None:
    async with pair("udp", lost_after_s=0.3) as (station, rover):
        events = station.events()
        rover.send(rover_heartbeat(15, armed=True))
        appeared = await events.get(2.0)
        assert isinstance(appeared, VehicleAppeared)
        assert (appeared.state.mode, appeared.state.armed) == ("GUIDED", True)
        rover.send(rover_heartbeat(4))
        await until(lambda: getattr(station.registry.get((ROVER_ID, 1)), "mode", None) == "HOLD")
        lost = await events.get(2.0)
        assert isinstance(lost, VehicleLost)
        assert lost.silent_s >= 0.3
        rover.send(rover_heartbeat(4))
        back = await events.get(2.0)
        assert isinstance(back, VehicleBack)
        assert back.key == (ROVER_ID, 1)


async def test_station_heartbeat_identifies_the_ground_station() -> None:
    async with pair("udp", station_heartbeat_s=0.05) as (_station, rover):
        beats = rover.subscribe("HEARTBEAT")
        rover.send(rover_heartbeat())
        got = await beats.get(2.0)
        h = got.msg.get_header()
        assert (h.srcSystem, h.srcComponent, got.msg.type) == (255, 190, 6)
