"""A rover that was not ready when the run started is engaged when it is (issue 9).

Over real UDP: rovers 2 (the leader), 3 and 4 send neighbour lists from their companions,
but only 2 and 3 have an autopilot at start -- as when 30 % loss on the ground-station link
had a rover's heartbeats missing for a moment just then (sim-60 under loss: three rovers
were never set to GUIDED, and the fault monitor called them faulty 30 s later). Rover 4's
autopilot appears after `start()`: the station sets it to GUIDED and arms it, says so, and
drives it. An autopilot that refuses is tried `ENGAGE_TRIES` times in all, then held.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Callable
from typing import Any

from gcs_rv.link import Identity, Link, LinkConfig, Received
from gcs_rv.station.station import ENGAGE_TRIES, STREAMS_HZ, Phase, Station, StationConfig
from tests.link.live import until
from tests.security.frames import UP_RSSI_CDBM, dialect, raw_page

LISTS = {2: [3, 4], 3: [2], 4: [2]}
DO_SET_MODE, ARM, MESSAGE_INTERVAL = 176, 400, 511


def _acker(link: Link, result: int, seen: list[tuple[int, int]]) -> None:
    d = dialect()

    def ack(item: Received) -> None:
        msg = item.msg
        seen.append((msg.target_system, msg.command))
        link.send(d.MAVLink_command_ack_message(msg.command, result, 0, 0, 255, 190), 255)

    def origin(item: Received) -> None:  # as ArduPilot does: the origin echoed back
        m = item.msg
        link.send(d.MAVLink_gps_global_origin_message(m.latitude, m.longitude, m.altitude), 255)

    link.on("COMMAND_LONG", ack)
    link.on("SET_GPS_GLOBAL_ORIGIN", origin)


@contextlib.asynccontextmanager
async def _fleet(
    port: int, late_result: int, seen: list[tuple[int, int]]
) -> AsyncIterator[Callable[[], Any]]:
    """The companions of 2-4 and the autopilots of 2 and 3; yields a coroutine function that
    brings rover 4's autopilot up (acking with `late_result`)."""
    async with contextlib.AsyncExitStack() as stack:

        async def link(ident: Identity) -> Link:
            cfg = LinkConfig(f"udpout:127.0.0.1:{port}", identity=ident, heartbeat_period_s=0.05)
            return await stack.enter_async_context(Link.open(cfg))

        companions = {r: await link(Identity.companion(r)) for r in LISTS}
        for rover in (2, 3):
            _acker(await link(Identity(rover, 1, 10)), 0, seen)

        async def feed() -> None:
            for seq in range(1, 2001):  # bounded: 100 s of lists at 20 a second
                for rover, neighbours in LISTS.items():
                    entries = [(n, 0, UP_RSSI_CDBM) for n in neighbours]
                    companions[rover].send(raw_page(rover, entries, list_seq=seq, t_ms=seq * 50))
                await asyncio.sleep(0.05)

        feeder = asyncio.create_task(feed())

        async def late() -> None:
            _acker(await link(Identity(4, 1, 10)), late_result, seen)

        try:
            yield late
        finally:
            feeder.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await feeder


Wait = Callable[[Station, list[tuple[int, int]], list[Any]], bool]


async def _run(
    late_result: int, wait: Wait, detect_faults: bool = True
) -> tuple[Station, list[tuple[int, int]], list[Any]]:
    """Start the run with 2 and 3, bring 4's autopilot up, wait until `wait(station, commands
    seen by the autopilots, frames the station sent)` holds."""
    seen: list[tuple[int, int]] = []
    out: list[Any] = []
    cfg = LinkConfig(
        "udpin:127.0.0.1:0", heartbeat_period_s=None, command_timeout_s=0.2, command_retries=1
    )
    async with Link.open(cfg) as link:
        link.add_tap(lambda direction, msg: out.append(msg) if direction == "out" else None)
        address = link.local_address
        assert address is not None
        station = Station(link, StationConfig(root=2, speedup=10.0, detect_faults=detect_faults))
        async with _fleet(address[1], late_result, seen) as late, station:
            await until(lambda: station.ready_rovers() == [2, 3], 10.0)
            await until(lambda: 4 in station.with_lists(), 10.0)
            assert await station.start() == [2, 3]
            assert station.phase is Phase.RUNNING
            assert not any(target == 4 for target, _ in seen)
            await late()
            await until(lambda: wait(station, seen, out), 20.0)
    return station, seen, out


def _velocities(out: list[Any], rover: int) -> int:
    return sum(
        m.get_type() == "SET_POSITION_TARGET_LOCAL_NED" and m.target_system == rover for m in out
    )


async def test_a_rover_that_appears_after_start_is_engaged_and_driven() -> None:
    def engaged_and_driven(st: Station, seen: list[tuple[int, int]], out: list[Any]) -> bool:
        return any(e.kind == "engaged" for e in st.events) and _velocities(out, 4) >= 3

    st, seen, _ = await _run(0, engaged_and_driven)
    assert (4, DO_SET_MODE) in seen and (4, ARM) in seen
    assert seen.index((4, DO_SET_MODE)) < seen.index((4, ARM))
    engaged = [e for e in st.events if e.kind == "engaged"]
    assert [e.rover_id for e in engaged] == [4]  # 2 and 3 were engaged at start
    assert "not ready at start" in engaged[0].detail
    assert 4 not in st._held
    # each rover was asked for the streams the station reads, once
    assert all(seen.count((r, MESSAGE_INTERVAL)) == len(STREAMS_HZ) for r in (2, 3, 4)), seen


async def test_a_late_rover_that_refuses_is_tried_a_bounded_number_of_times_and_held() -> None:
    denied = 2  # MAV_RESULT_DENIED

    def gave_up(st: Station, seen: list[tuple[int, int]], out: list[Any]) -> bool:
        return st._engage_tries.get(4, (0, 0.0))[0] >= ENGAGE_TRIES and 4 not in st._engaging

    # (no fault detection: the fake rovers never move, so the monitor would call them faulty)
    st, seen, out = await _run(denied, gave_up, detect_faults=False)
    await asyncio.sleep(0.7)  # 7 station seconds more: past another ENGAGE_RETRY_S
    tries = [c for c in seen if c == (4, DO_SET_MODE)]
    # each try: GUIDED denied, an EKF origin set (it may be a GPS-less rover), GUIDED again
    assert len(tries) == 2 * ENGAGE_TRIES
    refused = [e for e in st.events if e.kind == "command_refused" and e.rover_id == 4]
    assert len(refused) == ENGAGE_TRIES and all(e.warning for e in refused)
    assert not any(e.kind == "engaged" for e in st.events)
    streams = [e for e in st.events if e.kind == "streams_refused" and e.rover_id == 4]
    assert len(streams) == len(STREAMS_HZ)  # asked once (not per try), refused, said so
    assert 4 in st._held and _velocities(out, 4) == 0
