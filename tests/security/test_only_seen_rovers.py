"""The station drives only rovers whose autopilot it has heard, and names each one.

Over real UDP: rovers 2 (the leader) and 3 have an autopilot (heartbeats, acks) and a
companion; rover 4 has only a companion, whose lists put it in G beside 2, so the core plans
a velocity for it. Every motion command the station sends (velocity setpoints, and the
COMMAND_LONGs that set GUIDED, arm or HOLD) targets a system it heard a heartbeat from,
never system 0; rover 4 gets none, by any socket.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator
from typing import Any

from gcs_rv.link import Identity, Link, LinkConfig, Received
from gcs_rv.station.station import Phase, Station, StationConfig
from tests.link.live import until
from tests.security.frames import UP_RSSI_CDBM, dialect, raw_page

MOTION = frozenset({"SET_POSITION_TARGET_LOCAL_NED", "COMMAND_LONG"})
LISTS = {2: [3, 4], 3: [2], 4: [2]}
AUTOPILOTS = (2, 3)


def _acker(link: Link) -> None:
    d = dialect()

    def ack(item: Received) -> None:
        msg = item.msg
        reply = d.MAVLink_command_ack_message(msg.command, 0, 0, 0, 255, 190)
        link.send(reply, 255)

    link.on("COMMAND_LONG", ack)


@contextlib.asynccontextmanager
async def _peers(port: int) -> AsyncIterator[dict[tuple[int, int], Link]]:
    async with contextlib.AsyncExitStack() as stack:
        peers: dict[tuple[int, int], Link] = {}
        for rover in LISTS:
            ids = [Identity.companion(rover)]
            if rover in AUTOPILOTS:
                ids.append(Identity(rover, 1, 10))
            for ident in ids:
                cfg = LinkConfig(
                    f"udpout:127.0.0.1:{port}", identity=ident, heartbeat_period_s=0.05
                )
                peers[rover, ident.component_id] = await stack.enter_async_context(Link.open(cfg))
        for rover in AUTOPILOTS:
            _acker(peers[rover, 1])
        yield peers


async def test_motion_goes_only_to_rovers_heard_and_names_them() -> None:
    out: list[Any] = []
    cfg = LinkConfig("udpin:127.0.0.1:0", heartbeat_period_s=None, command_timeout_s=0.5)
    async with Link.open(cfg) as link:
        link.add_tap(lambda direction, msg: out.append(msg) if direction == "out" else None)
        address = link.local_address
        assert address is not None
        station = Station(link, StationConfig(root=2, speedup=10.0))
        async with _peers(address[1]) as peers, station:
            heard = {k: p.subscribe(*MOTION, maxsize=100_000) for k, p in peers.items()}
            seq = 0

            async def lists() -> None:
                nonlocal seq
                while True:  # until cancelled; paced at 20 lists per rover per wall second
                    seq += 1
                    for rover, neighbours in LISTS.items():
                        entries = [(n, 0, UP_RSSI_CDBM) for n in neighbours]
                        peers[rover, 191].send(
                            raw_page(rover, entries, list_seq=seq, t_ms=seq * 50)
                        )
                    await asyncio.sleep(0.05)

            feeder = asyncio.create_task(lists())
            try:
                await until(lambda: station.ready_rovers() == [2, 3], 10.0)
                await until(lambda: 4 in station.with_lists(), 10.0)
                assert await station.start() == [2, 3]
                assert station.phase is Phase.RUNNING
                await until(lambda: _velocities(out, 3) >= 10, 20.0)
                assert station.result is not None
                assert 4 in {c.rover_id for c in station.result.commands}  # planned for 4
            finally:
                feeder.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await feeder
            motion = [m for m in out if m.get_type() in MOTION]
            assert motion
            assert {m.target_system for m in motion} <= set(AUTOPILOTS)
            for (rover, _), sub in heard.items():
                while (item := sub.get_nowait()) is not None:
                    assert item.msg.target_system == rover != 4


def _velocities(out: list[Any], rover: int) -> int:
    return sum(
        1
        for m in out
        if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED" and m.target_system == rover
    )
