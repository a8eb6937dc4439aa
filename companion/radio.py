"""The companion-to-companion radio for Algorithm 2: one UDP socket, MAVLink frames.

Why this exists: link-state adverts travel between companions, not through the ground
station. On real rovers that is UDP on the rovers' own Wi-Fi network, to a broadcast address
or a configured peer list; in the simulator it is the same UDP to the air relay, which hands
each frame to the companions whose radio link with the sender is up. Either way it is one
socket bound at `listen` that sends to `peers`, so the same code runs on both. This module
owns the socket (non-blocking, read until empty at every wakeup, see `_drain`), so a busy
loop does not lose a dense fleet's adverts to a full socket buffer.

Frames of one round are packed back to back into datagrams of at most `max_datagram_bytes`
(one Wi-Fi frame's worth, so nothing is fragmented), all from this companion's system id
(the air relay routes by the first frame's sender). Received bytes go through one `PeerCodec`
per remote address (bounded), so junk, unknown ids and bad CRCs are counted, never raised; a
`prefilter` may first drop frames it recognises from their raw payload (the companion drops
copies of adverts it holds: decoding is what flooding costs).
Our own broadcasts, heard back, are left to the caller (it knows its system id).
"""

from __future__ import annotations

import asyncio
import contextlib
import socket
from collections.abc import Callable
from types import ModuleType
from typing import Any

from gcs_rv.link import Endpoint, PeerCodec, SigningConfig
from gcs_rv.link.signing import SignatureChecker
from gcs_rv.protocol import load_dialect

MAX_DATAGRAM_BYTES = 1400
MAX_REMOTES = 256
MAX_READS_PER_WAKEUP = 512
RECEIVE_BUFFER_BYTES = 1 << 20
Handler = Callable[[Any], None]
Prefilter = Callable[[int, int, bytes], bool]  # (message id, sender, payload) -> drop it


def _drop_known(data: bytes, prefilter: Prefilter) -> bytes:
    """The datagram without the frames the prefilter drops. Only MAVLink 2 frames laid end to
    end, as MeshRadio sends them, are looked into (signed ones too: a frame dropped here is
    never accepted, so its signature need not be checked); anything else is passed on whole,
    for the codec to frame, check and count."""
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        if data[i] != 0xFD or n - i < 12 or data[i + 2] > 1:
            return data
        payload_end = i + 10 + data[i + 1]
        end = payload_end + 2 + (13 if data[i + 2] else 0)
        if end > n:
            return data
        msg_id = data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16
        if not prefilter(msg_id, data[i + 5], data[i + 10 : payload_end]):
            out += data[i:end]
        i = end
    return bytes(out)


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
        prefilter: Prefilter | None = None,
        signing: SigningConfig | None = None,
    ) -> None:
        self.listen, self.peers = listen, peers
        self.on_message = on_message
        self.prefilter = prefilter
        self.max_datagram_bytes = max_datagram_bytes
        self._dialect = dialect or load_dialect()
        self.signing = signing
        self._checker = None if signing is None else SignatureChecker(signing.key)
        self._tx = PeerCodec(self._dialect, rover_id, component_id, datagram=True, signing=signing)
        self._rx: dict[tuple[str, int], PeerCodec] = {}
        self._sock: socket.socket | None = None
        self.datagrams_out = self.datagrams_in = self.send_errors = self.refused = 0

    async def open(self) -> None:
        """Bind the socket (OSError if it cannot be) and start reading it."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.setblocking(False)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
            with contextlib.suppress(OSError):  # best effort: the kernel may cap it
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
            sock.bind((self.listen.host, self.listen.port))
        except OSError:
            sock.close()
            raise
        asyncio.get_running_loop().add_reader(sock.fileno(), self._drain)
        self._sock = sock

    def close(self) -> None:
        sock, self._sock = self._sock, None
        if sock is not None:
            with contextlib.suppress(RuntimeError):  # the loop may be closing already
                asyncio.get_running_loop().remove_reader(sock.fileno())
            sock.close()

    @property
    def local_address(self) -> tuple[str, int] | None:
        if self._sock is None:
            return None
        name = self._sock.getsockname()
        return (str(name[0]), int(name[1]))

    def _drain(self) -> None:
        """Read every datagram waiting, not one per turn of the loop (asyncio's datagram
        transports read one per wakeup: a busy loop then loses most of a dense fleet's
        adverts to a full socket buffer)."""
        sock = self._sock
        for _ in range(MAX_READS_PER_WAKEUP):
            if sock is None:
                return
            try:
                data, addr = sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                self.send_errors += 1  # ICMP unreachable and the like, reported on reads
                continue
            self.on_datagram(data, (str(addr[0]), int(addr[1])))
            sock = self._sock

    def send(self, msgs: list[Any]) -> int:
        """Pack and send to every peer; returns the datagrams sent (0 when closed). A full
        socket buffer drops the datagram (and counts it): a radio never blocks the loop."""
        sock = self._sock
        if sock is None or not msgs:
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
        sent = 0
        for peer in self.peers:
            for datagram in datagrams:
                try:
                    sock.sendto(datagram, (peer.host, peer.port))
                except OSError:
                    self.send_errors += 1
                    continue
                sent += 1
        self.datagrams_out += sent
        return sent

    def on_datagram(self, data: bytes, addr: tuple[str, int]) -> None:
        self.datagrams_in += 1
        if self.prefilter is not None:
            data = _drop_known(data, self.prefilter)
            if not data:
                return
        codec = self._rx.get(addr)
        if codec is None:
            if len(self._rx) >= MAX_REMOTES:
                self.refused += 1
                return
            codec = self._rx[addr] = PeerCodec(
                self._dialect, 0, 0, datagram=True, signing=self.signing, checker=self._checker
            )
        for msg in codec.feed(data):
            self.on_message(msg)
