"""External vehicles (rv-sitl --vehicles): real ArduPilot SITL rovers in our radio world.

Each external vehicle replaces the built-in kinematics of one scenario rover (in order). The
simulator connects to the vehicle's MAVLink endpoint (e.g. ArduPilot SITL's tcp 5760, 5770,
...), routes its frames, as they are, to the ground station and to the rover's companion, and
routes what those send back to the vehicle. The radio world (links, antenna sweeps, sonar)
takes the rover's position from the vehicle's GLOBAL_POSITION_INT (placed so that its first fix
is the scenario's starting point) and its heading from ATTITUDE.
"""

from __future__ import annotations

import math
from typing import Any

from gcs_rv.link.codec import PeerCodec
from gcs_rv.link.endpoint import Endpoint, parse_endpoint
from gcs_rv.link.transport import PeerId, Transport, open_transport
from gcs_rv.protocol import load_dialect
from sitl.autopilot import EARTH_RADIUS_M
from sitl.engine import Simulation

PREFIX = "ardupilot:"


def parse_vehicles(spec: str) -> list[Endpoint]:
    """`ardupilot:tcp:HOST:PORT,ardupilot:udpin:HOST:PORT,...` -> endpoints."""
    out = []
    for item in (s.strip() for s in spec.split(",") if s.strip()):
        if not item.startswith(PREFIX):
            raise ValueError(f"--vehicles: {item!r} should start with {PREFIX}")
        out.append(parse_endpoint(item[len(PREFIX) :]))
    return out


class ExternalVehicle:
    """The link to one external autopilot (a transport receiver)."""

    def __init__(self, sim: Simulation, system_id: int, endpoint: Endpoint) -> None:
        self.sim, self.system_id, self.endpoint = sim, system_id, endpoint
        self.codec = PeerCodec(load_dialect(), 255, 190, datagram=endpoint.is_datagram)
        self.transport: Transport | None = None
        self.routes: list[Any] = []  # RoverPorts the vehicle's frames go to
        self._origin: tuple[float, float, float, float] | None = None  # lat0, lon0, x0, y0
        self._yaw, self._speed = sim.rovers[system_id].body.yaw_rad, 0.0
        self.frames = 0
        self.seen_system: int | None = None
        sim.rovers[system_id].external = True

    async def open(self) -> None:
        self.transport = await open_transport(self.endpoint, self)

    def on_peer_new(self, peer: PeerId) -> None:
        pass

    def on_peer_gone(self, peer: PeerId) -> None:
        pass

    def on_data(self, peer: PeerId, data: bytes) -> None:
        for msg in self.codec.feed(data):
            self.frames += 1
            self.seen_system = msg.get_srcSystem()
            self._observe(msg)
            raw = bytes(msg.get_msgbuf())
            for port in self.routes:
                port.send_raw(raw)

    def _observe(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "ATTITUDE":
            self._yaw = float(msg.yaw)
        elif kind == "VFR_HUD":
            self._speed = float(msg.groundspeed)
        elif kind == "GLOBAL_POSITION_INT":
            lat, lon = msg.lat / 1e7, msg.lon / 1e7
            if self._origin is None:
                body = self.sim.rovers[self.system_id].body
                self._origin = (lat, lon, body.x_m, body.y_m)
            lat0, lon0, x0, y0 = self._origin
            north = math.radians(lat - lat0) * EARTH_RADIUS_M
            east = math.radians(lon - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
            self.sim.set_pose(self.system_id, x0 + north, y0 + east, self._yaw, self._speed)

    def write(self, data: bytes) -> None:
        if self.transport is not None:
            for peer in self.transport.fixed_peers or list(self.transport._writers):
                self.transport.write(peer, data)

    async def close(self) -> None:
        if self.transport is not None:
            await self.transport.close()
