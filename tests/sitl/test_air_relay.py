"""The air between companions (Algorithm 2's traffic): rv-sitl's relay delivers a frame to a
companion only while the radio model has its link with the sender up. Real UDP on 127.0.0.1,
frames packed by the real codec; rover 3 stands behind a wall that blocks line of sight."""

from __future__ import annotations

import asyncio
import socket

from gcs_rv.link.codec import PeerCodec
from gcs_rv.protocol import load_dialect
from sitl.engine import Simulation
from sitl.ports import SimPorts
from sitl.scenario import FIELD_RADIO, RoverSpec, Scenario
from sitl.service import AirRelay
from sitl.world import Polygon
from tests.ports import sim_base

D = load_dialect()
WALL = Polygon(((-12.0, -3.0), (-10.0, -3.0), (-10.0, 3.0), (-12.0, 3.0)))


def world() -> Simulation:
    scenario = Scenario(
        name="air",
        description="",
        rovers=(RoverSpec(1, 0.0, 0.0), RoverSpec(2, 10.0, 0.0), RoverSpec(3, -20.0, 0.0)),
        leader=1,
        sensing_range_m=40.0,
        encounter_m=2.0,
        max_speed_m_s=0.2,
        radio=FIELD_RADIO,
        obstacles=(WALL,),
    )
    return Simulation(scenario, D, seed=0)


def heard(sock: socket.socket) -> list[bytes]:
    out = []
    while True:
        try:
            out.append(sock.recv(2048))
        except BlockingIOError:
            return out


async def test_a_frame_reaches_only_the_companions_whose_link_is_up() -> None:
    sim = world()
    sim.step(0.05)
    assert sim.link_up(1, 2) and not sim.link_up(1, 3)  # 20 m apart, but through the wall
    ports = SimPorts(sim_base(rovers=3))
    inbox = {}
    for r in (2, 3):
        inbox[r] = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        inbox[r].bind((ports.host, ports.air_out_port(r)))
        inbox[r].setblocking(False)
    loop = asyncio.get_running_loop()
    relay = AirRelay(sim, ports)
    transport, _ = await loop.create_datagram_endpoint(
        lambda: relay, local_addr=(ports.host, ports.air_port())
    )
    companion_1 = PeerCodec(D, 1, 191, datagram=True)
    frame = companion_1.pack(
        D.MAVLink_heartbeat_message(D.MAV_TYPE_ONBOARD_CONTROLLER, 8, 0, 0, 4, 3)
    )
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:

        async def send_and_listen() -> dict[int, list[bytes]]:
            sender.sendto(frame, (ports.host, ports.air_port()))
            await asyncio.sleep(0.3)
            return {r: heard(s) for r, s in inbox.items()}

        assert await send_and_listen() == {2: [frame], 3: []}
        sim.set_pose(2, 60.0, 0.0, 0.0, 0.0)  # out past R_m: rover 2's link goes down
        sim.step(0.05)
        assert not sim.link_up(1, 2)
        assert await send_and_listen() == {2: [], 3: []}
        sim.set_pose(3, -20.0, 8.0, 0.0, 0.0)  # out from behind the wall: line of sight
        sim.step(0.05)
        assert sim.link_up(1, 3)
        assert await send_and_listen() == {2: [], 3: [frame]}
        assert (relay.delivered, relay.blocked) == (2, 4)
    finally:
        transport.close()
        sender.close()
        for s in inbox.values():
            s.close()
