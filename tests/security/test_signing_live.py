"""MAVLink 2 signing over real UDP on 127.0.0.1, with the real codec.

With signing on, a neighbour list that is unsigned, signed with another key or replayed
(a captured signed frame sent again, even from another address) is rejected, counted under
its reason, and never changes the station's graph; a command that is unsigned, wrongly
signed or replayed never moves a simulated rover, while the same commands signed afresh do.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import socket
from collections.abc import AsyncIterator, Callable
from typing import Any

from gcs_rv.link import Link, LinkConfig, PeerCodec, SigningConfig, outbound
from gcs_rv.station.station import Station, StationConfig
from sitl.engine import Simulation
from sitl.ports import SimPorts
from sitl.scenario import paper_1
from sitl.service import SitlConfig, run
from tests.link.live import until
from tests.ports import sim_base
from tests.security.frames import UP_RSSI_CDBM, dialect, raw_page

KEY = SigningConfig.key_from_passphrase("field day")
WRONG = SigningConfig.key_from_passphrase("guess")


def _codec(system_id: int, component_id: int, key: bytes | None, link_id: int = 0) -> PeerCodec:
    signing = None if key is None else SigningConfig(key, link_id=link_id)
    return PeerCodec(dialect(), system_id, component_id, datagram=True, signing=signing)


def _udp(address: tuple[str, int]) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setblocking(False)
    sock.connect(address)
    return sock


async def test_unsigned_wrong_and_replayed_lists_never_reach_the_graph() -> None:
    now = [0.0]
    cfg = LinkConfig("udpin:127.0.0.1:0", signing=SigningConfig(KEY), heartbeat_period_s=None)
    async with Link.open(cfg) as link:
        station = Station(link, StationConfig(), clock=lambda: now[0])
        address = link.local_address
        assert address is not None
        senders = {  # system id -> (its codec, its socket)
            2: (_codec(2, 191, KEY), _udp(address)),
            3: (_codec(3, 191, KEY), _udp(address)),
            4: (_codec(4, 191, None), _udp(address)),  # unsigned
            5: (_codec(5, 191, WRONG), _udp(address)),  # another key
            6: (_codec(6, 191, KEY), _udp(address)),  # signed, but heard once only
            7: (_codec(7, 191, KEY), _udp(address)),
        }
        lists = {2: 3, 3: 2, 4: 5, 5: 4, 6: 7, 7: 6}
        replayer = _udp(address)
        captured: bytes | None = None
        sent = 0
        try:
            async with station:
                for second in range(8):
                    now[0] = float(second)
                    for rover, other in lists.items():
                        codec, sock = senders[rover]
                        page = raw_page(
                            rover, [(other, 0, UP_RSSI_CDBM)], list_seq=second, t_ms=1000 * second
                        )
                        frame = codec.pack(page)
                        if rover == 6:
                            captured = captured or frame
                            frame = captured
                            sock = sock if second == 0 else replayer
                        sent += sock.send(frame)
                    await until(functools.partial(_read, link, sent))
                    station.tick()
                edges = {tuple(sorted(e)) for e in station.controller.topology.graph.edges}
                assert edges == {(2, 3)}
                reasons = _reasons(link)
                assert reasons == {"unsigned_rejected": 8, "bad_signature": 8, "replayed": 7}
                assert station.inbound.lists.stats.completed == 3 * 8 + 1  # 2, 3, 7; 6 once
        finally:
            for _, sock in senders.values():
                sock.close()
            replayer.close()


def _read(link: Link, n_bytes: int) -> bool:
    return sum(c.bytes_in for c in link.peer_counters().values()) >= n_bytes


def _reasons(link: Link) -> dict[str, int]:
    out: dict[str, int] = {}
    for counters in link.peer_counters().values():
        for reason, n in counters.rejected_by_reason().items():
            out[reason] = out.get(reason, 0) + n
    return out


@contextlib.asynccontextmanager
async def _signed_sim() -> AsyncIterator[tuple[Link, Simulation, SimPorts]]:
    """rv-sitl in process, signing on, and the station's signed link watching it."""
    cfg_link = LinkConfig("udpin:127.0.0.1:0", signing=SigningConfig(KEY), command_timeout_s=0.5)
    async with Link.open(cfg_link) as station:
        address = station.local_address
        assert address is not None
        ports = SimPorts(sim_base())
        stop = asyncio.Event()
        sims: list[Simulation] = []
        cfg = SitlConfig(
            paper_1(),
            gcs=f"udpout:127.0.0.1:{address[1]}",
            speedup=5.0,
            ports=ports,
            duration_s=600.0,
            signing=SigningConfig(KEY),
        )

        def keep(sim: Simulation) -> None:
            if not sims:
                sims.append(sim)

        task = asyncio.create_task(run(cfg, stop, on_tick=keep))
        try:
            await until(lambda: len(station.registry.vehicles()) == 4 and bool(sims), 5.0)
            yield station, sims[0], ports
        finally:
            stop.set()
            await asyncio.wait_for(task, 5.0)


class _Operator:
    """Commands to one rover's autopilot port from one socket, packed by `codec`; `probe`
    waits for the ack of a command signed afresh, so that everything sent before it from
    this socket has been handled (one socket's datagrams stay in order on loopback)."""

    def __init__(self, ports: SimPorts, rover: int, codec: PeerCodec) -> None:
        self.rover, self.codec = rover, codec
        self.sock = _udp((ports.host, ports.autopilot_port(rover)))
        self.fresh = _codec(255, 190, KEY, link_id=9)
        self._rx = _codec(0, 0, None)

    def frames(self) -> list[bytes]:
        """GUIDED, arm, and 4 s of 0.8 m/s ahead: what would move it."""
        msgs: list[Any] = [
            outbound.command_long(outbound.set_mode_request(self.rover, "GUIDED"), 0),
            outbound.command_long(outbound.arm_request(self.rover, True), 0),
        ]
        msgs += [outbound.velocity_setpoint(self.rover, 0.8, 0.0) for _ in range(8)]
        return [self.codec.pack(m) for m in msgs]

    def send(self, frames: list[bytes]) -> None:
        for frame in frames:
            self.sock.send(frame)

    async def probe(self) -> None:
        self.sock.send(
            self.fresh.pack(outbound.command_long(outbound.set_mode_request(self.rover, "HOLD"), 0))
        )
        loop = asyncio.get_running_loop()
        async with asyncio.timeout(5.0):
            while True:
                data = await loop.sock_recv(self.sock, 65535)
                if any(m.get_type() == "COMMAND_ACK" for m in self._rx.feed(data)):
                    return

    def close(self) -> None:
        self.sock.close()


async def _still(sim: Simulation, rover: int, probe: Callable[[], Any]) -> None:
    await probe()
    ap = sim.rovers[rover].autopilot
    assert not ap.armed
    assert sim.rovers[rover].body.speed_m_s == 0.0


async def test_unsigned_wrong_and_replayed_commands_never_move_a_rover() -> None:
    async with _signed_sim() as (_, sim, ports):
        rover = 3
        for codec in (_codec(255, 190, None), _codec(255, 190, WRONG)):
            attacker = _Operator(ports, rover, codec)
            try:
                attacker.send(attacker.frames())
                await _still(sim, rover, attacker.probe)
            finally:
                attacker.close()
        # the real operator: signed, the rover obeys; then HOLD and disarm, signed too
        operator = _Operator(ports, rover, _codec(255, 190, KEY))
        replayer = _Operator(ports, rover, _codec(255, 190, None))
        try:
            captured = operator.frames()
            operator.send(captured[:2])
            await until(lambda: sim.rovers[rover].autopilot.armed, 5.0)
            operator.send(
                [operator.codec.pack(outbound.command_long(outbound.arm_request(rover, False), 0))]
            )
            await until(lambda: not sim.rovers[rover].autopilot.armed, 5.0)
            replayer.send(captured)  # the captured GUIDED, arm and velocities, again
            await _still(sim, rover, replayer.probe)
        finally:
            operator.close()
            replayer.close()
