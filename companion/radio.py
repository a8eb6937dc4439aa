"""The companion-to-companion radio for Algorithm 2: one UDP socket, MAVLink frames.

Why this exists: link-state adverts travel between companions, not through the ground
station. On real rovers that is UDP on the rovers' own Wi-Fi network, to a broadcast address
or a configured peer list; in the simulator it is the same UDP to the air relay, which hands
each frame to the companions whose radio link with the sender is up. Either way it is one
socket bound at `listen` that sends to `peers`, so the same code runs on both.

Frames of one round are packed back to back into datagrams of at most `max_datagram_bytes`
(one Wi-Fi frame's worth, so nothing is fragmented), all from this companion's system id
(the air relay routes by the first frame's sender). Received bytes go through one `PeerCodec`
per remote address (bounded), so junk, unknown ids and bad CRCs are counted, never raised.
Our own broadcasts, heard back, are left to the caller (it knows its system id).
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from types import ModuleType
from typing import Any

from gcs_rv.link import Endpoint, PeerCodec
from gcs_rv.protocol import load_dialect

MAX_DATAGRAM_BYTES = 1400
MAX_REMOTES = 256
Handler = Callable[[Any], None]


class _Protocol(asyncio.DatagramProtocol):
    def __init__(self, radio: MeshRadio) -> None:
        self.radio = radio

    def datagram_received(self, data: bytes, addr: tuple[str | int, int]) -> None:
        self.radio.on_datagram(data, (str(addr[0]), int(addr[1])))

    def error_received(self, exc: Exception) -> None:
        self.radio.send_errors += 1  # ICMP unreachable and the like: nobody there (yet)


class MeshRadio:
    """Use `await radio.open()`, `radio.send(msgs)`, `radio.close()`."""

    def __init__(
        self,
        rover_id: int,
        component_id: int,
        listen: Endpoint,
        peers: list[Endpoint],
        on_message: Handler,
        *,
        dialect: ModuleType | None = None,
        max_datagram_bytes: int = MAX_DATAGRAM_BYTES,
    ) -> None:
        self.listen, self.peers = listen, peers
        self.on_message = on_message
        self.max_datagram_bytes = max_datagram_bytes
        self._dialect = dialect or load_dialect()
        self._tx = PeerCodec(self._dialect, rover_id, component_id, datagram=True)
        self._rx: dict[tuple[str, int], PeerCodec] = {}
        self._transport: asyncio.DatagramTransport | None = None
        self.datagrams_out = self.datagrams_in = self.send_errors = self.refused = 0

    async def open(self) -> None:
        loop = asyncio.get_running_loop()
        transport, _ = await loop.create_datagram_endpoint(
            lambda: _Protocol(self),
            local_addr=(self.listen.host, self.listen.port),
            allow_broadcast=True,
        )
        self._transport = transport

    def close(self) -> None:
        if self._transport is not None:
            self._transport.close()
            self._transport = None

    @property
    def local_address(self) -> tuple[str, int] | None:
        if self._transport is None:
            return None
        name = self._transport.get_extra_info("sockname")
        return (str(name[0]), int(name[1])) if isinstance(name, tuple) else None

    def send(self, msgs: list[Any]) -> int:
        """Pack and send to every peer; returns the datagrams sent (0 when closed)."""
        transport = self._transport
        if transport is None or not msgs:
            return 0
        datagrams: list[bytes] = []
        current = bytearray()
        for msg in msgs:
            frame = self._tx.pack(msg)
            if current and len(current) + len(frame) > self.max_datagram_bytes:
                datagrams.append(bytes(current))
                current = bytearray()
            current += frame
        if current:
            datagrams.append(bytes(current))
        for peer in self.peers:
            for datagram in datagrams:
                try:
                    transport.sendto(datagram, (peer.host, peer.port))
                except OSError:
                    self.send_errors += 1
                    continue
                self.datagrams_out += 1
        return len(datagrams) * len(self.peers)

    def on_datagram(self, data: bytes, addr: tuple[str, int]) -> None:
        self.datagrams_in += 1
        codec = self._rx.get(addr)
        if codec is None:
            if len(self._rx) >= MAX_REMOTES:
                self.refused += 1
                return
            codec = self._rx[addr] = PeerCodec(self._dialect, 0, 0, datagram=True)
        for msg in codec.feed(data):
            self.on_message(msg)
