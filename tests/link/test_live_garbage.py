"""Garbage over real sockets: every valid message still arrives, nothing raises, and a noisy
peer does not hold up a quiet one."""

from __future__ import annotations

import asyncio
import functools
import os
import random
import socket
import termios
import tty

from gcs_rv.link import Link, LinkConfig
from tests.link.helpers import garbage, mark_of, marked, packer, rover_heartbeat
from tests.link.live import collect, pair, until

N_VALID, N_GARBAGE = 1000, 10_000
MARKED = ("HEARTBEAT", "NAMED_VALUE_INT", "GCSRV_RENDEZVOUS_STATUS", "GCSRV_NEIGHBOUR_LIST")
# MAVLink's 16-bit CRC passes a corrupted frame about once in 65,536 candidates, and such a
# frame can swallow the valid one behind it. The seeds below are ones where none of the
# 10,000 garbage datagrams does, so that any loss is the codec's fault and the test exact.
# (Seeds 11 and 12 hit such a collision once the neighbour list grew its yaw field.)
UDP_SEED, TCP_SEED = 14, 15


def mixed(seed: int) -> tuple[list[bytes], list[bytes]]:
    """(valid frames, datagrams): each datagram is garbage, some with a valid frame after it."""
    rnd, tx = random.Random(seed), packer(7, 191)
    valid = [tx.pack(marked(i)) for i in range(N_VALID)]
    slots = sorted(rnd.sample(range(N_GARBAGE), N_VALID))
    grams, k = [], 0
    for i in range(N_GARBAGE):
        gram = garbage(rnd, valid)
        if k < N_VALID and slots[k] == i:
            gram += valid[k]
            k += 1
        grams.append(gram)
    return valid, grams


async def test_udp_garbage_with_a_quiet_peer_beside_it() -> None:
    valid, grams = mixed(seed=UDP_SEED)
    async with pair("udp") as (station, quiet):
        marks = station.subscribe(*MARKED, maxsize=4 * N_VALID)
        address = station.local_address
        assert address is not None
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as noisy:
            noisy.connect(address)
            noisy_peer = noisy.getsockname()
            sent = 0
            for start in range(0, len(grams), 50):  # paced so loopback buffers never drop
                for gram in grams[start : start + 50]:
                    sent += noisy.send(gram)
                quiet.send(rover_heartbeat(custom_mode=5000 + start))
                await until(functools.partial(_has_read, station, sent, noisy_peer))
        got = []
        while (item := marks.get_nowait()) is not None:
            got.append(item)
        wanted = set(valid)
        from_noisy = [
            mark_of(g.msg)
            for g in got
            if g.msg.get_header().srcSystem == 7 and bytes(g.msg.get_msgbuf()) in wanted
        ]
        assert from_noisy == list(range(N_VALID))
        from_quiet = [g for g in got if g.msg.get_header().srcSystem == 3]
        assert len(from_quiet) == len(range(0, len(grams), 50))
        counters = station.peer_counters()
        assert counters[noisy_peer].rejected > 5000
        (quiet_counters,) = (c for peer, c in counters.items() if peer != noisy_peer)
        assert quiet_counters.rejected == 0


async def test_tcp_stream_of_garbage_loses_no_valid_message() -> None:
    valid, grams = mixed(seed=TCP_SEED)
    stream = b"".join(grams)

    async def serve(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        writer.write(stream)
        await writer.drain()
        await reader.read()  # until the station hangs up
        writer.close()

    server = await asyncio.start_server(serve, "127.0.0.1", 0)
    port = server.sockets[0].getsockname()[1]
    async with (
        server,
        Link.open(LinkConfig(f"tcp:127.0.0.1:{port}", heartbeat_period_s=None)) as station,
    ):
        marks = station.subscribe(*MARKED, maxsize=4 * N_VALID)
        await until(
            lambda: sum(c.bytes_in for c in station.peer_counters().values()) >= len(stream),
            timeout_s=10.0,
        )
        got = []
        while (item := marks.get_nowait()) is not None:
            got.append(item)
        wanted = set(valid)
        assert [mark_of(g.msg) for g in got if bytes(g.msg.get_msgbuf()) in wanted] == list(
            range(N_VALID)
        )


async def test_serial_line_on_a_pty() -> None:
    master, slave = os.openpty()
    tty.setraw(master)
    path = os.ttyname(slave)
    try:
        cfg = LinkConfig(f"{path}:115200", heartbeat_period_s=0.05)
        async with Link.open(cfg) as station:
            attrs = termios.tcgetattr(slave)
            assert attrs[4] == termios.B115200
            beats = station.subscribe("HEARTBEAT")
            rover = packer(3, 1)
            os.write(master, b"\x00junk" + rover.pack(rover_heartbeat()) + b"\xfd\x09")
            (got,) = await collect(beats, 1)
            assert got.msg.get_header().srcSystem == 3
            os.set_blocking(master, False)
            await until(lambda: len(_read(master)) > 0)
    finally:
        os.close(master)
        os.close(slave)


def _has_read(station: Link, n_bytes: int, peer: object = None) -> bool:
    """Has the station read n_bytes (from `peer`, or from all peers together)?"""
    counters = station.peer_counters()
    if peer is not None:
        return peer in counters and counters[peer].bytes_in >= n_bytes
    return sum(c.bytes_in for c in counters.values()) >= n_bytes


def _read(fd: int) -> bytes:
    try:
        return os.read(fd, 4096)
    except BlockingIOError:
        return b""
