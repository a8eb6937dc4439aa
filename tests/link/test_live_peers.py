"""One codec per remote peer, over real TCP on loopback: two clients of one `tcpin` station
keep their own partial-frame buffer (halves of their frames interleaved on the wire still
decode) and their own outgoing sequence numbers."""

from __future__ import annotations

import asyncio
import contextlib
import functools
from collections.abc import AsyncIterator
from typing import Any

from gcs_rv.link import Link, LinkConfig
from tests.link.helpers import marked, packer, rover_heartbeat
from tests.link.live import until

N_FRAMES = 20


@contextlib.asynccontextmanager
async def station_with_clients() -> AsyncIterator[
    tuple[Link, list[tuple[asyncio.StreamReader, asyncio.StreamWriter]]]
]:
    async with Link.open(LinkConfig("tcpin:127.0.0.1:0", heartbeat_period_s=None)) as station:
        address = station.local_address
        assert address is not None
        clients = [await asyncio.open_connection(*address) for _ in range(2)]
        try:
            await until(lambda: len(station.peers()) == 2)
            yield station, clients
        finally:
            for _, writer in clients:
                writer.close()


def has_read(station: Link, n_bytes: int) -> bool:
    return sum(c.bytes_in for c in station.peer_counters().values()) >= n_bytes


async def test_interleaved_halves_of_two_peers_frames_all_decode() -> None:
    async with station_with_clients() as (station, clients):
        got = station.subscribe(
            "HEARTBEAT",
            "NAMED_VALUE_INT",
            "GCSRV_RENDEZVOUS_STATUS",
            "GCSRV_NEIGHBOUR_LIST",
            maxsize=4 * N_FRAMES,
        )
        senders = [packer(4, 1), packer(5, 1)]
        frames = [[tx.pack(marked(i)) for i in range(N_FRAMES)] for tx in senders]
        sent = 0
        for i in range(N_FRAMES):
            halves = [(f[i][: len(f[i]) // 2], f[i][len(f[i]) // 2 :]) for f in frames]
            for part in (0, 1):
                for (_, writer), pieces in zip(clients, halves, strict=True):
                    writer.write(pieces[part])
                    await writer.drain()
                    sent += len(pieces[part])
                    await until(functools.partial(has_read, station, sent))  # on the wire in order
        items: list[Any] = []
        while (item := got.get_nowait()) is not None:
            items.append(item)
        for system_id, sent_frames in zip((4, 5), frames, strict=True):
            mine = [
                bytes(g.msg.get_msgbuf())
                for g in items
                if g.msg.get_header().srcSystem == system_id
            ]
            assert mine == sent_frames
        assert [c.rejected for c in station.peer_counters().values()] == [0, 0]


async def test_each_peer_gets_its_own_sequence_numbers() -> None:
    async with station_with_clients() as (station, clients):
        (reader_a, writer_a), (reader_b, _) = clients
        writer_a.write(packer(4, 1).pack(rover_heartbeat()))  # so that system 4 has a route
        await until(lambda: station.has_route(4))
        for _ in range(3):
            assert station.send(rover_heartbeat(), 4) == 1  # to peer A only
        for _ in range(2):
            assert station.send(rover_heartbeat()) == 2  # to both
        seqs = []
        for reader, n in ((reader_a, 5), (reader_b, 2)):
            decoder, msgs = packer(9, 1), list[Any]()
            async with asyncio.timeout(3.0):
                while len(msgs) < n:
                    msgs += decoder.feed(await reader.read(4096))
            seqs.append([m.get_header().seq for m in msgs])
        assert seqs == [[0, 1, 2, 3, 4], [0, 1]]
