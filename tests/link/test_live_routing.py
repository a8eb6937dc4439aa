"""A rover's autopilot and its companion share a system id but not a socket: the station
routes each message to the right one."""

from __future__ import annotations

import asyncio

from gcs_rv.link import Identity, Link, LinkConfig
from gcs_rv.protocol import load_dialect
from tests.link.live import collect, until


async def test_velocity_goes_to_the_autopilot_and_status_to_the_companion() -> None:
    d = load_dialect()
    async with Link.open(LinkConfig("udpin:127.0.0.1:0", heartbeat_period_s=None)) as station:
        addr = station.local_address
        assert addr is not None
        target = f"udpout:127.0.0.1:{addr[1]}"
        async with (
            Link.open(
                LinkConfig(target, identity=Identity(5, 1, 10), heartbeat_period_s=0.05)
            ) as ap,
            Link.open(
                LinkConfig(target, identity=Identity.companion(5), heartbeat_period_s=0.05)
            ) as comp,
        ):
            await until(lambda: len(station.peers()) == 2)
            await asyncio.sleep(0.1)
            at_ap = ap.subscribe("SET_POSITION_TARGET_LOCAL_NED", "NAMED_VALUE_INT")
            at_comp = comp.subscribe("SET_POSITION_TARGET_LOCAL_NED", "NAMED_VALUE_INT")
            assert station.send_velocity(5, 0.3, 0.0) == 1
            assert station.send(d.MAVLink_named_value_int_message(0, b"x", 7), 5, 191) == 1
            got_ap = await collect(at_ap, 1)
            got_comp = await collect(at_comp, 1)
            assert [g.msg.get_type() for g in got_ap] == ["SET_POSITION_TARGET_LOCAL_NED"]
            assert [g.msg.get_type() for g in got_comp] == ["NAMED_VALUE_INT"]
