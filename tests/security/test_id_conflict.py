"""Two sources, one system id, over real UDP: a conflict the station reports and distrusts.

Companion 2 (socket A) and companion 3 list each other: the edge 2-3 comes up. Then an
impostor (socket B) speaks as companion 2 too, listing rover 9 (which lists 2 back). The
station must say so (an `id_conflict` event, the registry's flag), believe neither source's
lists (2-3 goes down, 2-9 never comes up) and not drive rover 2, until the operator trusts
socket A: then A's lists count again and B's frames are refused, counted. A companion that
restarts on a new socket (the old one silent) is no conflict.
"""

from __future__ import annotations

import functools
import socket
from collections.abc import Callable

from gcs_rv.link import Link, LinkConfig, PeerCodec
from gcs_rv.station.station import Station, StationConfig
from tests.link.helpers import rover_heartbeat
from tests.link.live import until
from tests.security.frames import UP_RSSI_CDBM, raw_page, sender


class _Source:
    """One socket speaking as one companion."""

    def __init__(self, address: tuple[str, int], system_id: int, neighbour: int) -> None:
        self.system_id, self.neighbour = system_id, neighbour
        self.codec: PeerCodec = sender(system_id)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect(address)
        self.seq = 0

    @property
    def peer(self) -> tuple[str, int]:
        host, port = self.sock.getsockname()
        return (str(host), int(port))

    def speak(self, t_s: float) -> int:
        self.seq += 1
        page = raw_page(
            self.system_id,
            [(self.neighbour, 0, UP_RSSI_CDBM)],
            list_seq=self.seq,
            t_ms=round(t_s * 1000),
        )
        return sum(self.sock.send(self.codec.pack(m)) for m in (rover_heartbeat(), page))

    def close(self) -> None:
        self.sock.close()


def _read(link: Link, n_bytes: int) -> bool:
    return sum(c.bytes_in for c in link.peer_counters().values()) >= n_bytes


def _edges(station: Station) -> set[tuple[int, int]]:
    return {(min(a, b), max(a, b)) for a, b in station.controller.topology.graph.edges}


async def _run(
    seconds: range,
    link: Link,
    station: Station,
    now: list[float],
    speakers: Callable[[int], list[_Source]],
    sent: list[int],
) -> list[set[tuple[int, int]]]:
    seen = []
    for second in seconds:
        now[0] = float(second)
        for source in speakers(second):
            sent[0] += source.speak(now[0])
        await until(functools.partial(_read, link, sent[0]))
        station.tick()
        seen.append(_edges(station))
    return seen


async def test_a_claimed_id_is_a_conflict_until_the_operator_trusts_one_source() -> None:
    now, sent = [0.0], [0]
    async with Link.open(LinkConfig("udpin:127.0.0.1:0", heartbeat_period_s=None)) as link:
        station = Station(link, StationConfig(), clock=lambda: now[0])
        address = link.local_address
        assert address is not None
        real, three = _Source(address, 2, 3), _Source(address, 3, 2)
        impostor, nine = _Source(address, 2, 9), _Source(address, 9, 2)
        try:
            async with station:
                before = await _run(
                    range(0, 6), link, station, now, lambda s: [real, three, nine], sent
                )
                assert (2, 3) in before[-1]
                assert not link.conflicted(2)
                during = await _run(
                    range(6, 16), link, station, now, lambda s: [real, impostor, three, nine], sent
                )
                assert link.conflicted(2)
                state = link.registry.get((2, 191))
                assert state is not None and state.conflict
                (event,) = [e for e in station.events if e.kind == "id_conflict"]
                assert event.rover_id == 2 and event.warning
                assert station.inbound.drops["untrusted_source"] >= 9
                assert (2, 3) not in during[-1]  # neither source is believed
                assert all((2, 9) not in edges for edges in before + during)

                station.trust_source(2, real.peer)
                after = await _run(
                    range(16, 24), link, station, now, lambda s: [real, impostor, three, nine], sent
                )
                assert not link.conflicted(2)
                state = link.registry.get((2, 191))
                assert state is not None and not state.conflict
                assert (2, 3) in after[-1]
                assert all((2, 9) not in edges for edges in after)
                refused = link.peer_counters()[impostor.peer].untrusted_source
                assert refused == 2 * 8  # its heartbeats and lists, every second since
        finally:
            for s in (real, three, impostor, nine):
                s.close()


async def test_a_companion_restarted_on_a_new_socket_is_no_conflict() -> None:
    now, sent = [0.0], [0]
    async with Link.open(LinkConfig("udpin:127.0.0.1:0", heartbeat_period_s=None)) as link:
        station = Station(link, StationConfig(), clock=lambda: now[0])
        address = link.local_address
        assert address is not None
        first, three = _Source(address, 2, 3), _Source(address, 3, 2)
        second = _Source(address, 2, 3)
        try:
            async with station:
                # silent for 4 s (a restart takes time; its list numbers start again)
                seen = await _run(
                    range(0, 20),
                    link,
                    station,
                    now,
                    lambda s: [*([first] if s < 6 else [second] if s >= 10 else []), three],
                    sent,
                )
                assert not link.conflicted(2)
                assert not [e for e in station.events if e.kind == "id_conflict"]
                assert (2, 3) in seen[-1]
        finally:
            for s in (first, three, second):
                s.close()


def test_the_tracker_tells_a_restart_from_a_conflict() -> None:
    """The rule by itself: the older source heard again after the newer one first spoke."""
    from gcs_rv.link.conflicts import SourceConflicts, Verdict

    key = (2, 191)
    restart = SourceConflicts()
    assert [restart.observe(key, p) for p in "AAABBB"] == [Verdict.OK] * 6
    clash = SourceConflicts()
    verdicts = [clash.observe(key, p) for p in "AABA"]
    assert verdicts == [Verdict.OK, Verdict.OK, Verdict.OK, Verdict.NEW_CONFLICT]
    assert clash.key_conflicted(key) and clash.conflicted(2) and not clash.conflicted(3)
    clash.trust(key, "A")
    assert [clash.observe(key, p) for p in "AB"] == [Verdict.OK, Verdict.REFUSED]
    assert not clash.conflicted(2)
