"""Asyncio transports for the endpoint kinds: UDP in/out, TCP client/server, serial.

Why this exists: this is the only module of the link layer that touches sockets or file
descriptors. Each transport delivers (peer, bytes) to a receiver and writes bytes to a peer;
it never decodes. Writes never block or buffer without bound: when a peer's transport holds
more than `write_limit_bytes` unsent, the frame is dropped and the caller counts it, so a
stalled TCP client or serial line cannot stall the loop or the other peers. Serial lines use
the loop's pipe transports on the tty (non-blocking), so no thread is needed.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import socket
import termios
import tty
from collections.abc import Hashable
from typing import Protocol, cast

from gcs_rv.link.endpoint import Endpoint, EndpointKind

PeerId = Hashable


class LinkOpenError(OSError):
    """The endpoint could not be opened (bind, connect or device failure)."""


class Receiver(Protocol):
    def on_peer_new(self, peer: PeerId) -> None: ...

    def on_data(self, peer: PeerId, data: bytes) -> None: ...

    def on_peer_gone(self, peer: PeerId) -> None: ...


class Transport:
    """Base: a set of peers we can write to; subclasses fill `_writers`."""

    def __init__(self, datagram: bool, write_limit_bytes: int) -> None:
        self.datagram = datagram
        self.write_limit_bytes = write_limit_bytes
        self._writers: dict[PeerId, asyncio.BaseTransport] = {}
        self._closers: list[asyncio.BaseTransport | asyncio.AbstractServer] = []
        self.fixed_peers: list[PeerId] = []  # peers known before they speak (udpout, tcp)

    @property
    def local_address(self) -> tuple[str, int] | None:
        """The bound address of a socket endpoint (to learn the port chosen for port 0)."""
        for c in self._closers:
            if isinstance(c, asyncio.Server):
                name = c.sockets[0].getsockname() if c.sockets else None
                return None if name is None else (str(name[0]), int(name[1]))
            if isinstance(c, asyncio.AbstractServer):
                continue
            name = c.get_extra_info("sockname")
            if isinstance(name, tuple):
                return (str(name[0]), int(name[1]))
        return None

    def write(self, peer: PeerId, data: bytes) -> bool:
        """Send now if the peer's transport is not congested; False if dropped."""
        w = self._writers.get(peer)
        if w is None or w.is_closing():
            return False
        if self.datagram:
            # (the selector's datagram transport is not a DatagramTransport subclass, and it
            # buffers too, though typeshed does not say so)
            d = cast(asyncio.DatagramTransport, w)
            if getattr(d, "get_write_buffer_size", lambda: 0)() > self.write_limit_bytes:
                return False
            d.sendto(data, None if peer in self.fixed_peers else peer)  # type: ignore[arg-type]
            return True
        s = cast(asyncio.WriteTransport, w)
        if s.get_write_buffer_size() > self.write_limit_bytes:
            return False
        s.write(data)
        return True

    async def close(self) -> None:
        for c in self._closers:
            c.close()
        # the connections a tcpin server accepted: Server.close leaves them open (before
        # Python 3.13), and a client would never see its station go away
        for w in list(self._writers.values()):
            if not w.is_closing():
                w.close()
        for c in self._closers:
            if isinstance(c, asyncio.AbstractServer):
                with contextlib.suppress(Exception):
                    await asyncio.wait_for(c.wait_closed(), 1.0)
        await asyncio.sleep(0)  # let transports run their connection_lost


class _UdpSocket:
    """A UDP socket read to empty on every wakeup (asyncio's datagram transport reads one
    datagram per turn of the loop, so a busy loop lets the kernel buffer overflow and drop).
    It quacks like a datagram transport for `Transport.write`, `local_address` and `close`.
    """

    MAX_PER_WAKEUP = 512  # then let the loop run other work before reading on
    RCVBUF_BYTES = 4 << 20

    def __init__(
        self, owner: Transport, receiver: Receiver, sock: socket.socket, connected: bool
    ) -> None:
        self._owner, self._receiver, self._sock = owner, receiver, sock
        self._connected = connected
        self._closed = False
        for option in ("SO_RCVBUFFORCE", "SO_RCVBUF"):  # FORCE may exceed rmem_max (root)
            with contextlib.suppress(OSError, AttributeError):
                sock.setsockopt(socket.SOL_SOCKET, getattr(socket, option), self.RCVBUF_BYTES)
                break
        self._loop = asyncio.get_running_loop()
        self._loop.add_reader(sock.fileno(), self._readable)

    def _readable(self) -> None:
        for _ in range(self.MAX_PER_WAKEUP):
            try:
                data, addr = self._sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return  # ICMP port unreachable and the like: the peer is not there (yet)
            if self._owner.fixed_peers:
                peer = self._owner.fixed_peers[0]
            else:
                peer = addr
                self._owner._writers.setdefault(peer, self)  # type: ignore[arg-type]
            self._receiver.on_data(peer, data)

    def sendto(self, data: bytes, addr: object = None) -> None:
        with contextlib.suppress(BlockingIOError, InterruptedError, OSError):
            if self._connected or addr is None:
                self._sock.send(data)
            else:
                self._sock.sendto(data, cast(tuple[str, int], addr))

    def get_write_buffer_size(self) -> int:
        return 0  # nothing is buffered: a full kernel buffer drops (UDP)

    def get_extra_info(self, name: str, default: object = None) -> object:
        return self._sock.getsockname() if name == "sockname" else default

    def is_closing(self) -> bool:
        return self._closed

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._loop.remove_reader(self._sock.fileno())
            self._sock.close()


class _Stream(asyncio.Protocol):
    def __init__(self, owner: Transport, receiver: Receiver, peer: PeerId | None) -> None:
        self._owner, self._receiver, self._peer = owner, receiver, peer

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        if self._peer is None:
            self._peer = transport.get_extra_info("peername")
        self._owner._writers[self._peer] = transport
        self._receiver.on_peer_new(self._peer)

    def data_received(self, data: bytes) -> None:
        self._receiver.on_data(self._peer, data)

    def connection_lost(self, exc: Exception | None) -> None:
        self._owner._writers.pop(self._peer, None)
        self._receiver.on_peer_gone(self._peer)


async def _open_udp(ep: Endpoint, t: Transport, receiver: Receiver) -> None:
    loop = asyncio.get_running_loop()
    infos = await loop.getaddrinfo(ep.host, ep.port, type=socket.SOCK_DGRAM)
    family, _, _, _, address = infos[0]
    sock = socket.socket(family, socket.SOCK_DGRAM)
    try:
        sock.setblocking(False)
        if ep.kind is EndpointKind.UDP_IN:
            sock.bind(address)
        else:
            sock.connect(address)
    except OSError:
        sock.close()
        raise
    endpoint = _UdpSocket(t, receiver, sock, connected=ep.kind is not EndpointKind.UDP_IN)
    if ep.kind is not EndpointKind.UDP_IN:
        peer = ("udpout", ep.host, ep.port)
        t.fixed_peers.append(peer)
        t._writers[peer] = endpoint  # type: ignore[assignment]
    t._closers.append(endpoint)  # type: ignore[arg-type]


async def _open_tcp(ep: Endpoint, t: Transport, receiver: Receiver) -> None:
    loop = asyncio.get_running_loop()
    if ep.kind is EndpointKind.TCP:
        peer = ("tcp", ep.host, ep.port)
        t.fixed_peers.append(peer)
        transport, _ = await loop.create_connection(
            lambda: _Stream(t, receiver, peer), ep.host, ep.port
        )
        t._closers.append(transport)
    else:
        server = await loop.create_server(lambda: _Stream(t, receiver, None), ep.host, ep.port)
        t._closers.append(server)


async def _open_serial(ep: Endpoint, t: Transport, receiver: Receiver) -> None:
    speed = getattr(termios, f"B{ep.port}", None)
    if speed is None:
        raise LinkOpenError(f"unsupported baud rate {ep.port}")
    fd = os.open(ep.host, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        tty.setraw(fd)
        attrs = termios.tcgetattr(fd)
        attrs[4] = attrs[5] = speed
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
        write_fd = os.dup(fd)
    except OSError:
        os.close(fd)
        raise
    loop = asyncio.get_running_loop()
    peer = ("serial", ep.host)
    t.fixed_peers.append(peer)
    reader, _ = await loop.connect_read_pipe(
        lambda: _Stream(t, receiver, peer), os.fdopen(fd, "rb", buffering=0)
    )
    writer, _ = await loop.connect_write_pipe(asyncio.Protocol, os.fdopen(write_fd, "wb", 0))
    t._writers[peer] = writer
    t._closers += [reader, writer]


async def open_transport(
    ep: Endpoint, receiver: Receiver, write_limit_bytes: int = 64 * 1024
) -> Transport:
    """Open the endpoint; raises LinkOpenError if it cannot be opened."""
    t = Transport(ep.is_datagram, write_limit_bytes)
    try:
        if ep.is_datagram:
            await _open_udp(ep, t, receiver)
        elif ep.kind is EndpointKind.SERIAL:
            await _open_serial(ep, t, receiver)
        else:
            await _open_tcp(ep, t, receiver)
    except OSError as exc:
        await t.close()
        raise LinkOpenError(f"cannot open {ep}: {exc}") from exc
    return t
