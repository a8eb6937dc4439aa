"""rv-sitl's sockets: every simulated rover on the wire, paced at `speedup` x real time.

One asyncio loop. Each tick steps the engine by `dt_s` of simulated time and flushes what the
rovers produced: autopilot MAVLink to the ground station and to the companions, antenna sweeps
to the companions' sensor feeds, ground truth to `truth` (JSON datagrams). Inbound MAVLink is
decoded by the link layer's `PeerCodec` (one per peer) and handed to the engine. Faults on the
ground-station link (packet loss, latency) are applied here, to the bytes.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import functools
import json
import logging
import signal
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcs_rv.link.codec import PeerCodec
from gcs_rv.link.endpoint import Endpoint, EndpointKind, parse_endpoint
from gcs_rv.link.signing import SignatureChecker, SigningConfig
from gcs_rv.link.transport import LinkOpenError, PeerId, Transport, open_transport
from gcs_rv.protocol import load_dialect
from sitl.autopilot import AutopilotConfig
from sitl.engine import Simulation
from sitl.external import ExternalVehicle, parse_vehicles
from sitl.ports import SimPorts, sweep_to_json
from sitl.scenario import Scenario

log = logging.getLogger("rv-sitl")


@dataclass(frozen=True, slots=True)
class SitlConfig:
    scenario: Scenario
    gcs: str = "udpout:127.0.0.1:14550"
    seed: int = 0
    speedup: float = 1.0
    dt_s: float = 0.05
    ports: SimPorts = field(default_factory=SimPorts)
    truth: str | None = None  # udpout:HOST:PORT for ground-truth JSON
    truth_rate_hz: float = 2.0  # simulated Hz; at --speedup X, X times that in wall time
    duration_s: float | None = None  # simulated seconds; None: until stopped
    autopilot: AutopilotConfig | None = None
    companions: bool = True  # open the companion-side sockets
    vehicles: str | None = None  # ardupilot:tcp:HOST:PORT,... external autopilots
    signing: SigningConfig | None = None  # MAVLink 2 signing on every rover port


@dataclass(slots=True)
class LinkFault:
    """Loss and latency on one rover's ground-station link, from `from_s` simulated time."""

    loss: float = 0.0
    latency_s: float = 0.0
    from_s: float = 0.0


class RoverPort:
    """One rover's MAVLink endpoint (to the ground station or to its companion)."""

    def __init__(
        self,
        sim: Simulation,
        system_id: int,
        endpoint: Endpoint,
        fault: LinkFault | None = None,
        rng: np.random.Generator | None = None,
        speedup: float = 1.0,
        signing: SigningConfig | None = None,
    ) -> None:
        self.sim, self.system_id, self.endpoint = sim, system_id, endpoint
        self.signing = signing
        # one signature checker for every peer: a frame replayed from another address is a
        # replay too
        self._checker = None if signing is None else SignatureChecker(signing.key)
        self.fault, self.rng, self.speedup = fault, rng, speedup
        self._dialect = load_dialect()
        self._codecs: dict[PeerId, PeerCodec] = {}
        self.transport: Transport | None = None
        self.dropped = 0
        # For an external vehicle: what arrives here is passed on to it, as raw frames.
        self.forward: Callable[[bytes], None] | None = None

    async def open(self) -> None:
        self.transport = await open_transport(self.endpoint, self)
        for peer in self.transport.fixed_peers:
            self.on_peer_new(peer)

    def _codec(self, peer: PeerId) -> PeerCodec:
        codec = self._codecs.get(peer)
        if codec is None:
            codec = self._codecs[peer] = PeerCodec(
                self._dialect,
                self.system_id,
                1,
                datagram=self.endpoint.is_datagram,
                signing=self.signing,
                checker=self._checker,
            )
        return codec

    def on_peer_new(self, peer: PeerId) -> None:
        self._codec(peer)

    def on_peer_gone(self, peer: PeerId) -> None:
        self._codecs.pop(peer, None)

    def on_data(self, peer: PeerId, data: bytes) -> None:
        if self._lost():
            return
        for msg in self._codec(peer).feed(data):
            self._later(functools.partial(self._deliver, peer, msg))

    def _deliver(self, peer: PeerId, msg: Any) -> None:
        if self.forward is not None:
            self.forward(bytes(msg.get_msgbuf()))
            return
        for reply in self.sim.deliver(self.system_id, msg):
            self._write(peer, self._codec(peer).pack(reply))

    def send(self, msgs: list[Any]) -> None:
        if not msgs or self.transport is None:
            return
        for peer, codec in list(self._codecs.items()):
            for msg in msgs:
                if not self._lost():
                    self._later(functools.partial(self._write, peer, codec.pack(msg)))

    def send_raw(self, data: bytes) -> None:
        """Frames of an external vehicle, passed on as they are (its own sequence numbers)."""
        for peer in list(self._codecs):
            if not self._lost():
                self._later(functools.partial(self._write, peer, data))

    def _write(self, peer: PeerId, data: bytes) -> None:
        if self.transport is not None:
            self.transport.write(peer, data)

    def _active(self) -> LinkFault | None:
        f = self.fault
        return f if f is not None and self.sim.now_s >= f.from_s else None

    def _lost(self) -> bool:
        f = self._active()
        if f is None or f.loss <= 0 or self.rng is None:
            return False
        lost = bool(self.rng.random() < f.loss)
        self.dropped += lost
        return lost

    def _later(self, fn: Callable[[], None]) -> None:
        f = self._active()
        delay = f.latency_s / self.speedup if f else 0.0
        if delay > 0:
            asyncio.get_running_loop().call_later(delay, fn)
        else:
            fn()

    async def close(self) -> None:
        if self.transport is not None:
            await self.transport.close()


class AirRelay(asyncio.DatagramProtocol):
    """The radio between companions: a frame reaches every companion whose link is up."""

    def __init__(self, sim: Simulation, ports: SimPorts) -> None:
        self.sim, self.ports = sim, ports
        self.transport: asyncio.DatagramTransport | None = None
        self.delivered = 0
        self.blocked = 0

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = transport  # type: ignore[assignment]

    def datagram_received(self, data: bytes, addr: tuple[str | Any, int]) -> None:
        src = _source_system(data)
        if src is None or src not in self.sim.rovers or not self.sim.rovers[src].powered:
            return
        assert self.transport is not None
        rovers = self.sim.rovers
        sent = 0
        for dst in self.sim.radio_peers(src):
            if rovers[dst].powered:
                self.transport.sendto(data, (self.ports.host, self.ports.air_out_port(dst)))
                sent += 1
        self.delivered += sent
        self.blocked += len(rovers) - 1 - sent  # out of reach, or powered off


def _source_system(frame: bytes) -> int | None:
    if len(frame) >= 10 and frame[0] == 0xFD:
        return frame[5]
    if len(frame) >= 8 and frame[0] == 0xFE:
        return frame[3]
    return None


async def run(
    cfg: SitlConfig,
    stop: asyncio.Event | None = None,
    on_tick: Callable[[Simulation], None] | None = None,
) -> Simulation:
    """Run until `stop` is set, a signal arrives or `duration_s` of simulated time passed."""
    stop = stop or asyncio.Event()
    sim = Simulation(cfg.scenario, load_dialect(), cfg.seed, cfg.autopilot)
    rng = np.random.default_rng(np.random.SeedSequence(cfg.seed).spawn(4)[3])
    gcs_ep = parse_endpoint(cfg.gcs)
    gcs_ports = [
        RoverPort(
            sim,
            r,
            _instance(gcs_ep, k),
            gcs_fault(cfg.scenario, r),
            rng,
            cfg.speedup,
            signing=cfg.signing,
        )
        for k, r in enumerate(sim.rovers)
    ]
    comp_ports: list[RoverPort] = []
    if cfg.companions:
        comp_ports = [
            RoverPort(
                sim,
                r,
                Endpoint(EndpointKind.UDP_IN, cfg.ports.host, cfg.ports.autopilot_port(r)),
                signing=cfg.signing,
            )
            for r in sim.rovers
        ]
    loop = asyncio.get_running_loop()
    with contextlib.suppress(NotImplementedError, RuntimeError):
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, stop.set)
    feed = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    feed.setblocking(False)
    truth_addr = None
    if cfg.truth:
        t_ep = parse_endpoint(cfg.truth)
        truth_addr = (t_ep.host, t_ep.port)
    air: asyncio.DatagramTransport | None = None
    opened: list[RoverPort | ExternalVehicle] = []
    externals = _externals(cfg, sim, gcs_ports, comp_ports)
    try:
        endpoints: list[RoverPort | ExternalVehicle] = [*gcs_ports, *comp_ports, *externals]
        for port in endpoints:
            await port.open()
            opened.append(port)
        if cfg.companions:
            air, _ = await loop.create_datagram_endpoint(
                lambda: AirRelay(sim, cfg.ports), local_addr=(cfg.ports.host, cfg.ports.air_port())
            )
        await _tick_loop(cfg, sim, stop, gcs_ports, comp_ports, feed, truth_addr, on_tick)
    except OSError as exc:
        raise LinkOpenError(str(exc)) from exc
    finally:
        for port in opened:
            await port.close()
        if air is not None:
            air.close()
        feed.close()
    return sim


def _instance(ep: Endpoint, k: int) -> Endpoint:
    """A listening endpoint is per rover, ten ports apart (as ArduPilot SITL's -I instances);
    an outgoing one is shared (each rover still has its own socket)."""
    if ep.kind in (EndpointKind.UDP_IN, EndpointKind.TCP_IN):
        return dataclasses.replace(ep, port=ep.port + 10 * k)
    return ep


def _externals(
    cfg: SitlConfig, sim: Simulation, gcs_ports: list[RoverPort], comp_ports: list[RoverPort]
) -> list[ExternalVehicle]:
    if not cfg.vehicles:
        return []
    endpoints = parse_vehicles(cfg.vehicles)
    if len(endpoints) > len(gcs_ports):
        raise ValueError(f"--vehicles: {len(endpoints)} vehicles for {len(gcs_ports)} rovers")
    comp = {p.system_id: p for p in comp_ports}
    out = []
    for ep, gcs_port in zip(endpoints, gcs_ports, strict=False):
        ext = ExternalVehicle(sim, gcs_port.system_id, ep)
        ext.routes.append(gcs_port)
        gcs_port.forward = ext.write
        if (cport := comp.get(gcs_port.system_id)) is not None:
            ext.routes.append(cport)
            cport.forward = ext.write
        out.append(ext)
    return out


def gcs_fault(scenario: Scenario, system_id: int) -> LinkFault | None:
    """The scenario's `gcs_link` fault on this rover's link (`rover` 0: every rover), if any.
    It starts at `at_s` (or at once); the later of two for one rover wins."""
    found = None
    for f in scenario.faults:
        if f.kind == "gcs_link" and f.rover in (0, system_id):
            found = LinkFault(f.loss, f.latency_s, float(f.at_s or 0.0))
    return found


async def _tick_loop(
    cfg: SitlConfig,
    sim: Simulation,
    stop: asyncio.Event,
    gcs_ports: list[RoverPort],
    comp_ports: list[RoverPort],
    feed: socket.socket,
    truth_addr: tuple[str, int] | None,
    on_tick: Callable[[Simulation], None] | None,
) -> None:
    period = cfg.dt_s / cfg.speedup
    deadline = time.monotonic()
    next_truth = 0.0
    comp = {p.system_id: p for p in comp_ports}
    while not stop.is_set():
        if cfg.duration_s is not None and sim.now_s >= cfg.duration_s:
            break
        sim.step(cfg.dt_s)
        for port in gcs_ports:
            rover = sim.rovers[port.system_id]
            port.send(list(rover.to_gcs))
            rover.to_gcs.clear()
            cport = comp.get(port.system_id)
            if cport is not None:
                cport.send(list(rover.to_companion))
                for sweep in rover.sweeps:
                    with contextlib.suppress(OSError):
                        feed.sendto(
                            sweep_to_json(sweep),
                            (cfg.ports.host, cfg.ports.feed_port(port.system_id)),
                        )
            rover.to_companion.clear()
            rover.sweeps.clear()
        if truth_addr is not None and sim.now_s >= next_truth:
            next_truth = sim.now_s + 1.0 / cfg.truth_rate_hz
            with contextlib.suppress(OSError):
                feed.sendto(json.dumps(sim.truth(), separators=(",", ":")).encode(), truth_addr)
        if on_tick is not None:
            on_tick(sim)
        deadline += period
        delay = deadline - time.monotonic()
        if delay < -1.0:
            deadline = time.monotonic()  # far behind: do not try to catch up a backlog
            delay = 0.0
        await asyncio.sleep(max(delay, 0.0))
