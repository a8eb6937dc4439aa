"""The `sim` scan source: rv-sitl's sensor feed, and where rv-sitl's companion ports are.

Why this exists: in the simulator the antenna's sweeps arrive as JSON datagrams on the
companion's feed port instead of from `iw` and a servo. This is the only module of the
companion that imports `sitl`, and only its wire contract (`sitl.ports`: the feed format and
the port map), so the port numbers and the feed format are defined once, by the simulator.
A companion never reads positions: the feed carries pan angles, RSSI and yaw (and ranges in
range-sensor scenarios), nothing else.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import AsyncGenerator
from dataclasses import dataclass

from companion.sweep import Sweep, SweepStep
from sitl import sensors
from sitl.ports import FeedError, SimPorts, sweep_from_json

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class SimEndpoints:
    """One rover's companion-side endpoints in rv-sitl (see sitl/ports.py)."""

    autopilot: str  # the companion connects to the simulated flight controller here
    feed_host: str
    feed_port: int  # the companion listens for its sweeps here
    air_listen: str  # what the air delivers to this companion
    air_send: str  # where this companion transmits (the air relay)


def sim_endpoints(rover_id: int, base_port: int, host: str = "127.0.0.1") -> SimEndpoints:
    ports = SimPorts(base_port, host)
    return SimEndpoints(
        autopilot=f"udpout:{host}:{ports.autopilot_port(rover_id)}",
        feed_host=host,
        feed_port=ports.feed_port(rover_id),
        air_listen=f"udpin:{host}:{ports.air_out_port(rover_id)}",
        air_send=f"udpout:{host}:{ports.air_port()}",
    )


def from_sitl(sweep: sensors.Sweep) -> Sweep:
    return Sweep(
        rover_id=sweep.rover_id,
        t_start_s=sweep.t_start_s,
        t_end_s=sweep.t_end_s,
        steps=tuple(SweepStep(s.t_s, s.pan_rad, s.rssi_dbm) for s in sweep.steps),
        yaw_start_rad=sweep.yaw_start_rad,
        yaw_end_rad=sweep.yaw_end_rad,
        ranges_m=sweep.ranges_m,
        bearings_rad=sweep.bearings_rad,
    )


class _Feed(asyncio.DatagramProtocol):
    def __init__(self, rover_id: int, queue: asyncio.Queue[Sweep]) -> None:
        self.rover_id, self.queue = rover_id, queue
        self.malformed = self.foreign = self.dropped = 0

    def datagram_received(self, data: bytes, addr: tuple[str | int, int]) -> None:
        try:
            sweep = from_sitl(sweep_from_json(data))
        except FeedError:
            self.malformed += 1
            return
        if sweep.rover_id != self.rover_id:
            self.foreign += 1
            return
        if self.queue.full():  # a slow consumer loses the oldest sweep, not the newest
            self.queue.get_nowait()
            self.dropped += 1
        self.queue.put_nowait(sweep)

    def error_received(self, exc: Exception) -> None:
        pass


class SimFeedSource:
    """Sweeps from rv-sitl's feed port (UDP, one JSON datagram per sweep)."""

    def __init__(self, rover_id: int, host: str, port: int, queue_size: int = 4) -> None:
        self.rover_id, self.host, self.port = rover_id, host, port
        self.queue_size = queue_size

    async def sweeps(self) -> AsyncGenerator[Sweep, None]:
        queue: asyncio.Queue[Sweep] = asyncio.Queue(self.queue_size)
        loop = asyncio.get_running_loop()
        transport, proto = await loop.create_datagram_endpoint(
            lambda: _Feed(self.rover_id, queue), local_addr=(self.host, self.port)
        )
        try:
            while True:
                yield await queue.get()
        finally:
            transport.close()
            if proto.malformed or proto.dropped:
                log.info(
                    "rover %d feed: %d malformed, %d dropped",
                    self.rover_id,
                    proto.malformed,
                    proto.dropped,
                )
