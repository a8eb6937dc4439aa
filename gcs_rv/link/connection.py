"""The link: one endpoint, its peers, and everything MAVLink over it, on one asyncio loop.

Why this exists: the ground station, the companion and the simulator all need the same
thing: open an endpoint, keep one codec per remote peer, feed the vehicle registry, route
inbound messages by type to handlers and bounded subscriptions, send our HEARTBEAT at 1 Hz,
and run commands with ack, timeout and retry. `Link.open` owns its three background tasks
(heartbeat, command timers, loss checks): it cancels and awaits them on exit and re-raises
the first that crashed; nothing is fire-and-forget. Decoding happens in the transport
callback and never raises: bad input is counted per peer (see codec.py), a failing handler
is counted too, and a new peer beyond `max_peers` is ignored.

The raw lane (`on_raw`): a type whose frames someone takes as bytes is not decoded into a
message while no one wants the message (no tap, no subscription for it, no handler of its
type): its frames are framed, CRC- and signing-checked, validated on the bytes and accounted
(conflicts, routes, registry, counters) one by one as any message, then handed over as their
payload. When a message is built for such a frame anyway, its payload is handed over too.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import time
from collections.abc import AsyncIterator, Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from gcs_rv.link import outbound
from gcs_rv.link.codec import PeerCodec, PeerCounters, RawCheck, RawFrame
from gcs_rv.link.commands import (
    CommandAck,
    CommandRejectedError,
    CommandRequest,
    CommandTracker,
    Expired,
    MavResult,
)
from gcs_rv.link.conflicts import OK, SourceConflict, SourceConflicts, Verdict
from gcs_rv.link.endpoint import parse_endpoint
from gcs_rv.link.outbound import Identity, VelocityFrame
from gcs_rv.link.registry import RegistryEvent, VehicleAppeared, VehicleRegistry
from gcs_rv.link.signing import SignatureChecker, SigningConfig
from gcs_rv.link.subscription import Subscription
from gcs_rv.link.transport import PeerId, Transport, open_transport
from gcs_rv.protocol import load_dialect
from gcs_rv.protocol.fastcodec import crc_available
from gcs_rv.protocol.validate import RAW_VALIDATORS, VALIDATORS

log = logging.getLogger(__name__)
Handler = Callable[["Received"], None]
# a raw lane's taker: (source system, source component, payload), in arrival order
RawSink = Callable[[int, int, bytes | bytearray], None]


@dataclass(frozen=True, slots=True)
class LinkConfig:
    endpoint: str
    identity: Identity = field(default_factory=Identity.ground_station)
    signing: SigningConfig | None = None
    lost_after_s: float = 5.0
    heartbeat_period_s: float | None = 1.0  # None: send no heartbeat
    command_timeout_s: float = 1.0
    command_retries: int = 3
    write_limit_bytes: int = 64 * 1024
    max_peers: int = 64


@dataclass(frozen=True, slots=True)
class Received:
    """A decoded, checked message, the peer it came from and our clock when it arrived."""

    peer: PeerId
    t_s: float
    msg: Any


def _any_payload(payload: bytes | bytearray) -> bool:
    return True


def _log_crash(task: asyncio.Task[None]) -> None:
    if not task.cancelled() and task.exception() is not None:
        log.error("link task %s crashed", task.get_name(), exc_info=task.exception())


class _Peer:
    __slots__ = ("codec", "systems")

    def __init__(self, codec: PeerCodec) -> None:
        self.codec = codec
        self.systems: set[int] = set()


class Link:
    """Use `async with Link.open(config) as link:`; see the module docstring."""

    def __init__(
        self, config: LinkConfig, clock: Callable[[], float], wall_clock: Callable[[], float]
    ) -> None:
        self.config = config
        self.endpoint = parse_endpoint(config.endpoint)
        self._clock, self._wall_clock = clock, wall_clock
        self._dialect = load_dialect()
        self.registry = VehicleRegistry(config.lost_after_s)
        self._commands = CommandTracker(config.command_timeout_s, config.command_retries)
        self._waiting: dict[int, asyncio.Future[CommandAck]] = {}
        self._wake = asyncio.Event()
        self._peers: dict[PeerId, _Peer] = {}
        self._routes: dict[int, PeerId] = {}
        self._component_routes: dict[tuple[int, int], PeerId] = {}
        # send_velocities' routed targets: system id -> the peer of its autopilot (component
        # 1, else the system's route) and its codec; emptied whenever a route or peer changes
        self._setpoint_routes: dict[int, tuple[PeerId, PeerCodec]] = {}
        self._handlers: dict[str, list[Handler]] = {}
        self._subs: list[tuple[frozenset[str] | None, Subscription[Received]]] = []
        self._taps: list[Callable[[str, Any], None]] = []
        self._event_subs: list[Subscription[RegistryEvent | SourceConflict]] = []
        self._transport: Transport | None = None
        self._closing = False
        self.refused_peers = 0
        self.handler_errors = 0
        self.sources = SourceConflicts()
        signing = config.signing
        self._checker = None if signing is None else SignatureChecker(signing.key)
        self._conflict_listeners: list[Callable[[SourceConflict], None]] = []
        self._raw_sinks: dict[int, tuple[str, RawSink]] = {}  # message id -> (type, taker)
        self._lane: dict[int, RawCheck] | None = None  # the ids kept as bytes now
        # velocity setpoints are framed without pymavlink where that gives the same bytes:
        # not when signing (the signature is pymavlink's), not without fastcrc
        packer = outbound.velocity_packer()
        unsigned = signing is None or not signing.sign_outgoing
        self._velocity_packer = packer if packer.available and unsigned else None

    @classmethod
    @contextlib.asynccontextmanager
    async def open(
        cls,
        config: LinkConfig,
        *,
        clock: Callable[[], float] = time.monotonic,
        wall_clock: Callable[[], float] = time.time,
    ) -> AsyncIterator[Link]:
        link = cls(config, clock, wall_clock)
        link._transport = await open_transport(link.endpoint, link, config.write_limit_bytes)
        for peer in link._transport.fixed_peers:
            link._peer(peer)
        loops = [link._command_timers(), link._loss_checks()]
        if config.heartbeat_period_s is not None:
            loops.append(link._heartbeats(config.heartbeat_period_s))
        tasks = [asyncio.create_task(loop) for loop in loops]
        for task in tasks:
            task.add_done_callback(_log_crash)
        try:
            yield link
        finally:
            link._closing = True
            for task in tasks:
                task.cancel()
            outcomes = await asyncio.gather(*tasks, return_exceptions=True)
            for fut in link._waiting.values():
                fut.cancel()
            await link._transport.close()
        crashed = [o for o in outcomes if isinstance(o, Exception)]
        if crashed:
            raise crashed[0]

    # ---- inbound -------------------------------------------------------------------------

    def _peer(self, peer: PeerId) -> _Peer | None:
        p = self._peers.get(peer)
        if p is None:
            if len(self._peers) >= self.config.max_peers:
                self.refused_peers += 1
                return None
            ident, transport = self.config.identity, self._transport
            assert transport is not None
            codec = PeerCodec(
                self._dialect,
                ident.system_id,
                ident.component_id,
                datagram=transport.datagram,
                signing=self.config.signing,
                wall_clock=self._wall_clock,
                checker=self._checker,
            )
            p = self._peers[peer] = _Peer(codec)
        return p

    def on_peer_new(self, peer: PeerId) -> None:
        """Transport callback: a stream peer connected (datagram peers appear by speaking)."""
        if self._transport is not None:
            self._peer(peer)

    def on_data(self, peer: PeerId, data: bytes) -> None:
        """Transport callback: decode, account, dispatch. Never raises."""
        p = self._peers.get(peer)
        if p is None and (p := self._peer(peer)) is None:
            return
        lane = self._lane
        if lane is not None:  # the usual datagram of the lane: one frame, as feed takes it
            frame = p.codec.feed_lane_frame(data, lane)
            if frame is not None:
                self._on_frame(peer, p, frame, self._clock())
                return
        msgs = p.codec.feed(data, lane)
        if not msgs:
            return
        now_s = self._clock()
        sources_observe, registry_observe = self.sources.observe, self.registry.observe
        component_routes = self._component_routes
        for msg in msgs:
            if type(msg) is tuple:  # a RawFrame of the raw lane
                self._on_frame(peer, p, msg, now_s)
                continue
            header = msg._header
            src, comp = header.srcSystem, header.srcComponent
            comp_key = (src, comp)
            verdict = sources_observe(comp_key, peer)
            if verdict is not OK and not self._on_conflict(verdict, comp_key, p):
                continue
            if src not in p.systems or component_routes.get(comp_key) != peer:
                self._learn_route(peer, p, comp_key)
            event = registry_observe(msg, now_s)
            if event is not None:
                if isinstance(event, VehicleAppeared) and self.sources.key_conflicted(comp_key):
                    self.registry.set_conflict(comp_key, True)  # in conflict before its beat
                self._publish_event(event)
            if msg._type == "COMMAND_ACK":
                self._on_command_ack(msg, now_s)
            for tap in self._taps:
                tap("in", msg)
            if self._subs or self._handlers.get(msg._type):  # else no one to build it for
                self._dispatch(Received(peer, now_s, msg))
            if self._raw_sinks:
                taker = self._raw_sinks.get(header.msgId)
                if taker is not None:  # built for someone else: the bytes go their way too
                    payload = msg._msgbuf[10 : 10 + header.mlen]
                    self._hand_raw(taker[1], src, comp, payload)

    def _on_frame(self, peer: PeerId, p: _Peer, frame: RawFrame, now_s: float) -> None:
        """A frame of the raw lane, accounted as a message of its type would be (conflicts,
        routes, the registry's sequence count: it reads nothing else of it), then handed
        over. Per frame at 1000 rovers: kept to plain steps."""
        src, comp, seq, msg_id, payload = frame
        key = (src, comp)
        verdict = self.sources.observe(key, peer)
        if verdict is not OK and not self._on_conflict(verdict, key, p):
            return
        if src not in p.systems or self._component_routes.get(key) != peer:
            self._learn_route(peer, p, key)
        self.registry.observe_frame(key, seq, now_s)
        self._hand_raw(self._raw_sinks[msg_id][1], src, comp, payload)

    def _learn_route(self, peer: PeerId, p: _Peer, key: tuple[int, int]) -> None:
        """A delivered frame of `key` came from `peer`: it routes the system, if the peer had
        not spoken for it, and the component. (Asked only when one of them is new: the
        usual frame changes nothing.) The setpoints' routes are made again."""
        src = key[0]
        if src not in p.systems:
            p.systems.add(src)
            self._routes[src] = peer
        self._component_routes[key] = peer
        self._setpoint_routes.clear()

    def _hand_raw(self, sink: RawSink, src: int, comp: int, payload: bytes | bytearray) -> None:
        try:
            sink(src, comp, payload)
        except Exception:
            self.handler_errors += 1
            log.exception("raw taker failed")

    def on_raw(self, msg_type: str, sink: RawSink) -> Callable[[], None]:
        """Hand `sink` the payload of every frame of this type (one taker per type), and keep
        its frames as bytes while no one wants their message (see the module docstring).
        The type must be a MAVLink 2 one whose fields the link can check on the bytes."""
        msg_id: int = getattr(self._dialect, f"MAVLINK_MSG_ID_{msg_type}")
        if msg_id in VALIDATORS and msg_id not in RAW_VALIDATORS:
            raise ValueError(f"{msg_type}: no check on the bytes for a raw lane")
        if self.registry.reads(msg_type):
            raise ValueError(f"{msg_type}: the vehicle registry reads its messages")
        if msg_id in self._raw_sinks:
            raise ValueError(f"{msg_type} has a raw taker already")
        self._raw_sinks[msg_id] = (msg_type, sink)
        self._refresh_lane()

        def remove() -> None:
            del self._raw_sinks[msg_id]
            self._refresh_lane()

        return remove

    def _refresh_lane(self) -> None:
        """The ids kept as bytes: those taken raw that no tap, subscription or handler wants
        as messages (and none without fastcrc, which the lane checks CRCs by)."""
        lane: dict[int, RawCheck] = {}
        if not self._taps and crc_available(self._dialect):
            wanted = [names for names, _ in self._subs]
            for msg_id, (name, _) in self._raw_sinks.items():
                if self._handlers.get(name) or any(w is None or name in w for w in wanted):
                    continue
                extra = bytes([self._dialect.mavlink_map[msg_id].crc_extra])
                lane[msg_id] = (extra, RAW_VALIDATORS.get(msg_id, _any_payload))
        self._lane = lane or None

    def _on_conflict(self, verdict: Verdict, key: tuple[int, int], p: _Peer) -> bool:
        """Account for a message that is not plainly OK; True if it is still delivered."""
        if verdict is Verdict.REFUSED:
            p.codec.counters.untrusted_source += 1
            p.codec.counters.frames_ok -= 1  # decoded, but not delivered
            return False
        self.registry.set_conflict(key, True)
        (conflict,) = (c for c in self.sources.conflicts() if c.key == key)
        log.warning("system id conflict: %s claimed by %s", key, conflict.peers)
        self._publish_event(conflict)
        for listener in self._conflict_listeners:
            listener(conflict)
        return True

    def on_conflict(self, listener: Callable[[SourceConflict], None]) -> Callable[[], None]:
        """Call `listener` when two sources are found to claim one (system, component)."""
        self._conflict_listeners.append(listener)
        return lambda: self._conflict_listeners.remove(listener)

    def conflicted(self, system_id: int) -> bool:
        """Do two sources claim (a component of) this system, unresolved?"""
        return self.sources.conflicted(system_id)

    def trust_source(self, system_id: int, component_id: int, peer: PeerId) -> None:
        """The operator resolves a conflict: only `peer` speaks for this key from now on."""
        key = (system_id, component_id)
        self.sources.trust(key, peer)
        self.registry.set_conflict(key, False)
        if peer in self._peers:
            self._setpoint_routes.clear()
            self._component_routes[key] = peer
            if not self.sources.conflicted(system_id):
                self._routes[system_id] = peer

    def on_peer_gone(self, peer: PeerId) -> None:
        gone = self._peers.pop(peer, None)
        if gone is not None:
            self._setpoint_routes.clear()
            # (every route to it: trust_source routes a system to a peer it never heard)
            for system in [s for s, v in self._routes.items() if v == peer]:
                del self._routes[system]
            for key in [k for k, v in self._component_routes.items() if v == peer]:
                del self._component_routes[key]

    def _dispatch(self, item: Received) -> None:
        name = item.msg._type
        for handler in self._handlers.get(name, ()):
            try:
                handler(item)
            except Exception:
                self.handler_errors += 1
                log.exception("handler for %s failed", name)
        for names, sub in self._subs:
            if names is None or name in names:
                sub.put(item)

    def _publish_event(self, event: RegistryEvent | SourceConflict) -> None:
        for sub in self._event_subs:
            sub.put(event)

    def has_route(self, system_id: int, component_id: int | None = None) -> bool:
        """Has this system (and component) spoken to us, so that `send` can reach it alone?"""
        if component_id is None:
            return system_id in self._routes
        return (system_id, component_id) in self._component_routes

    def add_tap(self, tap: Callable[[str, Any], None]) -> Callable[[], None]:
        """Call `tap("in"|"out", msg)` for every message received or sent (a recorder);
        returns the remover. A tap must be quick and must not raise."""
        self._taps.append(tap)
        self._refresh_lane()

        def remove() -> None:
            self._taps.remove(tap)
            self._refresh_lane()

        return remove

    def on(self, msg_type: str, handler: Handler) -> Callable[[], None]:
        """Call `handler` inline for every message of a type; returns the remover."""
        self._handlers.setdefault(msg_type, []).append(handler)
        self._refresh_lane()

        def remove() -> None:
            self._handlers[msg_type].remove(handler)
            self._refresh_lane()

        return remove

    def subscribe(self, *msg_types: str, maxsize: int = 1024) -> Subscription[Received]:
        """A bounded queue of received messages of these types (all types if none given)."""
        entry: tuple[frozenset[str] | None, Subscription[Received]]

        def remove(_: Subscription[Received]) -> None:
            self._subs.remove(entry)
            self._refresh_lane()

        sub: Subscription[Received] = Subscription(maxsize, remove)
        entry = (frozenset(msg_types) or None, sub)
        self._subs.append(entry)
        self._refresh_lane()
        return sub

    def events(self, maxsize: int = 256) -> Subscription[RegistryEvent | SourceConflict]:
        """A bounded queue of registry events: appeared, lost, back, and id conflicts."""
        sub: Subscription[RegistryEvent | SourceConflict] = Subscription(
            maxsize, self._event_subs.remove
        )
        self._event_subs.append(sub)
        return sub

    @property
    def local_address(self) -> tuple[str, int] | None:
        return None if self._transport is None else self._transport.local_address

    def peers(self) -> list[PeerId]:
        return list(self._peers)

    def peer_counters(self) -> dict[PeerId, PeerCounters]:
        return {peer: p.codec.counters.snapshot() for peer, p in self._peers.items()}

    # ---- outbound ------------------------------------------------------------------------

    def send(self, msg: Any, system_id: int | None = None, component_id: int | None = None) -> int:
        """Send to the peer that `system_id` (and `component_id`) talks through, else to all.

        A rover's autopilot and its companion share a system id but not a socket, so a
        message for one of them names its component. Returns how many peers took it; a
        congested peer drops it and counts it.
        """
        assert self._transport is not None
        peers = self._targets(system_id, component_id)
        sent = 0
        for peer in peers:
            p = self._peers[peer]
            if self._transport.write(peer, p.codec.pack(msg)):
                sent += 1
            else:
                p.codec.counters.dropped_out += 1
        if peers:  # after packing: the tap sees the bytes sent (to the last peer)
            for tap in self._taps:
                tap("out", msg)
        return sent

    def _targets(self, system_id: int | None, component_id: int | None) -> list[PeerId]:
        """The peers `send` writes to: the route of this system (component), else all."""
        route = self._route(system_id, component_id)
        return [route] if route is not None else list(self._peers)

    def _route(self, system_id: int | None, component_id: int | None) -> PeerId | None:
        """The peer this system (component) is reached by, if any is known."""
        if system_id is None:
            return None
        return (
            self._component_routes.get((system_id, component_id))
            if component_id is not None
            else None
        ) or self._routes.get(system_id)

    def send_velocity(
        self,
        system_id: int,
        vx_m_s: float,
        vy_m_s: float,
        frame: VelocityFrame = VelocityFrame.BODY_NED,
    ) -> int:
        """A velocity-only setpoint to one rover (target_system is never 0).

        Sent as `send(outbound.velocity_setpoint(...))` would send it, byte for byte; but
        where no tap wants the message object and no signature is due, the frame is packed
        straight from the fields (`outbound.velocity_payload`), without a pymavlink message.
        """
        t_ms = int(self._clock() * 1000)
        packer = self._velocity_packer
        if packer is None or self._taps:
            return self.send(
                outbound.velocity_setpoint(
                    system_id, vx_m_s, vy_m_s, frame=frame, time_boot_ms=t_ms
                ),
                system_id,
                1,
            )
        payload = outbound.velocity_payload(
            system_id, vx_m_s, vy_m_s, frame=frame, time_boot_ms=t_ms
        )
        transport = self._transport
        assert transport is not None
        sent = 0
        for peer in self._targets(system_id, 1):
            p = self._peers[peer]
            if transport.write(peer, p.codec.pack_payload(packer, payload)):
                sent += 1
            else:
                p.codec.counters.dropped_out += 1
        return sent

    def send_velocities(
        self,
        setpoints: Iterable[tuple[int, float, float]],
        frame: VelocityFrame = VelocityFrame.BODY_NED,
    ) -> int:
        """`send_velocity` of each (system_id, vx_m_s, vy_m_s) in turn, with the clock read
        once for all of them (one tick's setpoints carry one time): the same bytes to the
        same peers, the same counters, and a bad one raises as it would, after those before
        it went. Returns the frames written.

        Why this exists: at 1000 rovers a setpoint a rover was a fifth of the station's tick;
        here each is checked inline and framed in one struct pack (`VelocityFramer`)."""
        packer = self._velocity_packer
        if packer is None or self._taps:
            return sum([self.send_velocity(s, vx, vy, frame) for s, vx, vy in setpoints])
        framer = outbound.VelocityFramer(packer, frame, int(self._clock() * 1000))
        transport = self._transport
        assert transport is not None
        routed = self._setpoint_routes
        isfinite, check = math.isfinite, outbound.check_setpoint
        sent = 0
        for system_id, vx_m_s, vy_m_s in setpoints:
            if not (isfinite(vx_m_s) and isfinite(vy_m_s) and 1 <= system_id <= 250):
                check(system_id, vx_m_s, vy_m_s)  # (raises, as send_velocity would)
            hit = routed.get(system_id)
            for peer, codec in (hit,) if hit is not None else self._setpoint_targets(system_id):
                if transport.write(peer, codec.pack_setpoint(framer, system_id, vx_m_s, vy_m_s)):
                    sent += 1
                else:
                    codec.counters.dropped_out += 1
        return sent

    def _setpoint_targets(self, system_id: int) -> list[tuple[PeerId, PeerCodec]]:
        """Where `send_velocity` writes this system's setpoint, as (peer, codec): its route,
        kept in `_setpoint_routes` until a route or peer changes, else every peer (not kept:
        a new peer is one more)."""
        route = self._route(system_id, 1)
        if route is None:
            return [(peer, p.codec) for peer, p in self._peers.items()]
        hit = self._setpoint_routes[system_id] = (route, self._peers[route].codec)
        return [hit]

    async def command(self, request: CommandRequest) -> CommandAck:
        """COMMAND_LONG, awaiting its ack; raises CommandTimeoutError / CommandRejectedError."""
        ticket = self._commands.begin(request, self._clock())
        fut: asyncio.Future[CommandAck] = asyncio.get_running_loop().create_future()
        self._waiting[ticket] = fut
        try:
            self.send(
                outbound.command_long(request, 0), request.target_system, request.target_component
            )
            self._wake.set()
            ack = await fut
        finally:
            self._waiting.pop(ticket, None)
            self._commands.cancel(ticket)
        if ack.result is not MavResult.ACCEPTED:
            raise CommandRejectedError(ack)
        return ack

    async def set_mode(self, system_id: int, mode: str) -> CommandAck:
        return await self.command(outbound.set_mode_request(system_id, mode))

    async def arm(self, system_id: int, arm: bool = True, *, force: bool = False) -> CommandAck:
        return await self.command(outbound.arm_request(system_id, arm, force=force))

    async def set_message_interval(
        self, system_id: int, message: str | int, rate_hz: float | None
    ) -> CommandAck:
        msg_id = (
            message
            if isinstance(message, int)
            else getattr(self._dialect, f"MAVLINK_MSG_ID_{message.upper()}")
        )
        return await self.command(outbound.message_interval_request(system_id, msg_id, rate_hz))

    async def set_ekf_origin(
        self,
        system_id: int,
        lat_deg: float,
        lon_deg: float,
        alt_m: float,
        *,
        timeout_s: float = 1.0,
        attempts: int = 3,
    ) -> bool:
        """SET_GPS_GLOBAL_ORIGIN, resent until the rover echoes GPS_GLOBAL_ORIGIN."""
        msg = outbound.set_gps_global_origin(
            system_id, lat_deg, lon_deg, alt_m, int(self._wall_clock() * 1e6)
        )
        with self.subscribe("GPS_GLOBAL_ORIGIN") as echoes:
            for _ in range(attempts):
                self.send(msg, system_id, 1)
                deadline = self._clock() + timeout_s
                while (left := deadline - self._clock()) > 0:
                    try:
                        got = await echoes.get(left)
                    except TimeoutError:
                        break
                    if got.msg._header.srcSystem == system_id:
                        return True
        return False

    def _on_command_ack(self, msg: Any, now_s: float) -> None:
        if msg.target_system not in (0, self.config.identity.system_id):
            return  # an ack for another ground station
        h = msg._header
        done = self._commands.on_ack(
            h.srcSystem,
            h.srcComponent,
            msg.command,
            msg.result,
            msg.progress,
            msg.result_param2,
            now_s,
        )
        if done is not None:
            fut = self._waiting.get(done[0])
            if fut is not None and not fut.done():
                fut.set_result(done[1])
        self._wake.set()

    # ---- background tasks (owned by `open`: cancelled, awaited, a crash re-raised) ---------

    async def _heartbeats(self, period_s: float) -> None:
        beat = outbound.heartbeat(self.config.identity)
        while not self._closing:
            self.send(beat)
            await asyncio.sleep(period_s)

    async def _command_timers(self) -> None:
        while not self._closing:
            self._wake.clear()
            deadline = self._commands.next_deadline_s()
            timeout = None if deadline is None else max(0.0, deadline - self._clock())
            # asyncio.timeout, not wait_for: in 3.11 wait_for can swallow a cancellation
            # that races with the event being set, and this task would never end.
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(timeout):
                    await self._wake.wait()
            for action in self._commands.due(self._clock()):
                if isinstance(action, Expired):
                    fut = self._waiting.get(action.ticket)
                    if fut is not None and not fut.done():
                        fut.set_exception(action.error)
                else:
                    msg = outbound.command_long(action.request, action.confirmation)
                    self.send(msg, action.request.target_system, action.request.target_component)

    async def _loss_checks(self) -> None:
        period_s = min(0.5, self.config.lost_after_s / 5)
        while not self._closing:
            await asyncio.sleep(period_s)
            for event in self.registry.check(self._clock()):
                self._publish_event(event)
