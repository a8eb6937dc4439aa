"""Real links on 127.0.0.1 for the integration tests: a station and a fake rover.

The fake rover is a real peer: a `Link` with the rover's identity, speaking the same codec.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Callable
from typing import Any

from gcs_rv.link import Identity, Link, LinkConfig, SigningConfig

ROVER_ID = 3
ROVER = Identity(ROVER_ID, 1, 10)  # MAV_TYPE_GROUND_ROVER


@contextlib.asynccontextmanager
async def pair(
    transport: str = "udp",
    *,
    station_signing: SigningConfig | None = None,
    rover_signing: SigningConfig | None = None,
    lost_after_s: float = 5.0,
    station_heartbeat_s: float | None = None,
    command_timeout_s: float = 0.15,
) -> AsyncIterator[tuple[Link, Link]]:
    """(station, rover): UDP has the station listen (udpin) and the rover send (udpout);
    TCP has the rover listen (tcpin, as SITL does on 5760) and the station connect (tcp)."""

    def station_config(endpoint: str) -> LinkConfig:
        return LinkConfig(
            endpoint,
            signing=station_signing,
            lost_after_s=lost_after_s,
            heartbeat_period_s=station_heartbeat_s,
            command_timeout_s=command_timeout_s,
            command_retries=2,
        )

    if transport == "udp":
        async with Link.open(station_config("udpin:127.0.0.1:0")) as station:
            port = _port(station)
            async with Link.open(
                LinkConfig(
                    f"udpout:127.0.0.1:{port}",
                    identity=ROVER,
                    signing=rover_signing,
                    heartbeat_period_s=None,
                )
            ) as rover:
                yield station, rover
    else:
        async with Link.open(
            LinkConfig(
                "tcpin:127.0.0.1:0", identity=ROVER, signing=rover_signing, heartbeat_period_s=None
            )
        ) as rover:
            port = _port(rover)
            async with Link.open(station_config(f"tcp:127.0.0.1:{port}")) as station:
                await until(lambda: bool(rover.peers()))
                yield station, rover


def _port(link: Link) -> int:
    address = link.local_address
    assert address is not None
    return address[1]


async def until(condition: Callable[[], bool], timeout_s: float = 3.0) -> None:
    """Wait (bounded) until condition() holds; fail the test if it never does."""
    async with asyncio.timeout(timeout_s):
        while not condition():  # noqa: ASYNC110 - polls plain state that has no event
            await asyncio.sleep(0.005)


async def collect(sub: Any, n: int, timeout_s: float = 3.0) -> list[Any]:
    return [await sub.get(timeout_s) for _ in range(n)]
