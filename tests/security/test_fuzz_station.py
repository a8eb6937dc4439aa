"""The station's decode path under hostile neighbour lists: no edge of G from a bad list.

Each example runs ten seconds of a small world through a real Link's transport callback
and a real Station: rovers 2 and 3 list each other honestly, their pages shuffled and
repeated (the edge 2-3 must come up: the test is not vacuous); rover 5 lists rover 4
honestly, and "rover 4" sends a list that names 5 but is malformed in one of many ways. Were
any of those lists believed, even in part, the edge 4-5 would come up. Nothing may raise, and
the drop must be counted under its reason, by the link (bad_value: a field out of range) or
by the station (lists_itself, duplicate_neighbour, absurd_rssi, wrong_source; a list whose
pages never all arrive is never delivered at all).
"""

from __future__ import annotations

import asyncio
import enum
import math
from collections.abc import Callable
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcs_rv.link import PeerCodec
from tests.security.frames import UP_RSSI_CDBM, Bench, dialect, raw_page, sender


class Bad(enum.Enum):
    LISTS_ITSELF = "lists_itself"
    DUPLICATE = "duplicate_neighbour"
    DUPLICATE_ACROSS_PAGES = "duplicate_neighbour "
    RSSI_PLUS_100_DBM = "absurd_rssi"
    RSSI_MINUS_300_DBM = "absurd_rssi "
    NEIGHBOUR_ID_0 = "bad_value"
    NEIGHBOUR_ID_255 = "bad_value "
    ROVER_ID_0 = "bad_value  "
    ROVER_ID_255 = "bad_value   "
    COUNT_ABOVE_30 = "bad_value    "
    PAGE_NOT_BELOW_COUNT = "bad_value     "
    BEARING_OUT_OF_RANGE = "bad_value      "
    SPOOFED_SENDER = "wrong_source"  # rover_id 4, sent from system id 6
    SENDER_ID_0 = "wrong_source "
    SENDER_ID_255 = "wrong_source  "
    PAGE_MISSING = "incomplete"
    TEN_THOUSAND_NEIGHBOURS = "duplicate_neighbour  "  # 334 pages of 30, indices repeating

    @property
    def reason(self) -> str:
        return self.value.strip()


def _peer(system_id: int) -> tuple[str, int]:
    return (f"10.0.0.{system_id}", 14550)


def _fillers(first: int, n: int) -> list[tuple[int, int, int]]:
    """Rovers that are listed but never list back (never an edge): padding for pages."""
    return [(first + i, 100 * i, -6000) for i in range(n)]


def _pages(rover: int, entries: list[tuple[int, int, int]], seq: int, t_ms: int) -> list[Any]:
    chunks = [entries[i : i + 30] for i in range(0, len(entries), 30)] or [[]]
    return [
        raw_page(rover, c, list_seq=seq, page=i, page_count=len(chunks), t_ms=t_ms)
        for i, c in enumerate(chunks)
    ]


def _bad_list(bad: Bad, seq: int, t_ms: int) -> tuple[int, list[Any]]:
    """(system id it is sent from, pages) of rover 4's malformed list naming rover 5."""
    five = (5, 1000, UP_RSSI_CDBM)
    pages: Callable[[list[tuple[int, int, int]]], list[Any]] = lambda e: _pages(4, e, seq, t_ms)  # noqa: E731
    match bad:
        case Bad.LISTS_ITSELF:
            return 4, pages([five, (4, 0, UP_RSSI_CDBM)])
        case Bad.DUPLICATE:
            return 4, pages([five, five])
        case Bad.DUPLICATE_ACROSS_PAGES:
            return 4, pages([five, *_fillers(100, 40), five])
        case Bad.RSSI_PLUS_100_DBM:
            return 4, pages([five, (6, 0, 10000)])
        case Bad.RSSI_MINUS_300_DBM:
            return 4, pages([five, *_fillers(100, 31), (6, 0, -30000)])
        case Bad.NEIGHBOUR_ID_0:
            return 4, pages([five, (0, 0, UP_RSSI_CDBM)])
        case Bad.NEIGHBOUR_ID_255:
            return 4, pages([five, (255, 0, UP_RSSI_CDBM)])
        case Bad.ROVER_ID_0 | Bad.ROVER_ID_255:
            # rover_id out of range on one page of two: the other page alone never completes
            rover_id = 0 if bad is Bad.ROVER_ID_0 else 255
            two = pages([five, *_fillers(100, 30)])
            two[1].rover_id = rover_id
            return 4, two
        case Bad.COUNT_ABOVE_30:
            return 4, [raw_page(4, [five], list_seq=seq, t_ms=t_ms, count=31)]
        case Bad.PAGE_NOT_BELOW_COUNT:
            return 4, [raw_page(4, [five], list_seq=seq, t_ms=t_ms, page=1, page_count=1)]
        case Bad.BEARING_OUT_OF_RANGE:
            return 4, pages([five, (6, 18001, UP_RSSI_CDBM)])
        case Bad.SPOOFED_SENDER:
            return 6, pages([five])
        case Bad.SENDER_ID_0:
            return 0, pages([five])
        case Bad.SENDER_ID_255:
            return 255, pages([five])
        case Bad.PAGE_MISSING:
            return 4, pages([*_fillers(100, 30), five, *_fillers(140, 30)])[1:]
        case Bad.TEN_THOUSAND_NEIGHBOURS:
            ids = [(5 + i % 240, 0, UP_RSSI_CDBM) for i in range(10_000)]
            out = []
            for k in range(0, 10_000, 30):
                page = raw_page(
                    4,
                    ids[k : k + 30],
                    list_seq=seq,
                    t_ms=t_ms,
                    page=(k // 30) % 255,
                    page_count=255,
                )
                out.append(page)
            return 4, out
    raise AssertionError(bad)


def _send(bench: Bench, codecs: dict[int, PeerCodec], system_id: int, msgs: list[Any]) -> None:
    codec = codecs.setdefault(system_id, sender(system_id))
    for msg in msgs:
        bench.datagram(_peer(system_id), codec.pack(msg))


async def _run(bad: Bad, shuffles: list[int], repeats: list[int]) -> None:
    bench = Bench()
    codecs: dict[int, PeerCodec] = {}
    async with bench:
        for second in range(10):
            bench.t_s = float(second)
            t_ms, seq = second * 1000, second
            for rover, other in ((2, 3), (3, 2)):
                honest = _pages(rover, [(other, 0, UP_RSSI_CDBM), *_fillers(200, 45)], seq, t_ms)
                order = sorted(range(len(honest)), key=lambda i: shuffles[(second + i) % 8])
                dup = repeats[second % 8] % len(honest)
                _send(bench, codecs, rover, [honest[i] for i in order] + [honest[dup]])
            _send(bench, codecs, 5, _pages(5, [(4, -1000, UP_RSSI_CDBM)], seq, t_ms))
            src, pages = _bad_list(bad, seq, t_ms)
            _send(bench, codecs, src, pages)
            bench.step()
            bench.t_s += 0.5
            bench.step()
        edges = bench.edges()
        assert (2, 3) in edges  # honest lists, in any page order, with repeats, get through
        assert (4, 5) not in edges, bad
        assert not any(4 in e for e in edges)
        drops = bench.station.inbound.drops
        rejected = bench.rejected_by_reason()
        stats = bench.station.inbound.lists.stats
        if bad.reason == "bad_value":
            assert rejected.get("bad_value", 0) >= 10, rejected
        elif bad.reason == "incomplete":
            assert stats.incomplete >= 9, stats
        else:
            assert drops[bad.reason] >= 9, (bad, drops)
        assert stats.duplicate >= 10  # the repeated honest pages, dropped once each


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    bad=st.sampled_from(Bad),
    shuffles=st.lists(st.integers(0, 100), min_size=8, max_size=8),
    repeats=st.lists(st.integers(0, 10), min_size=8, max_size=8),
)
def test_no_edge_from_a_malformed_list(bad: Bad, shuffles: list[int], repeats: list[int]) -> None:
    asyncio.run(_run(bad, shuffles, repeats))


def test_every_kind_of_bad_list_once() -> None:
    """Each malformation at least once whatever hypothesis draws (and a quick failure)."""
    for bad in Bad:
        asyncio.run(_run(bad, list(range(8)), [1] * 8))


u8, i16, u16 = st.integers(0, 255), st.integers(-32768, 32767), st.integers(0, 65535)
floats = st.floats(allow_nan=True, allow_infinity=True, width=32)


@st.composite
def any_message(draw: st.DrawFn) -> tuple[int, int, Any]:
    """(system id, component id, message) with every field drawn from its whole wire range."""
    d = dialect()
    kind = draw(st.sampled_from(["list", "advert", "obstacle", "status", "attitude", "hud"]))
    system, component = draw(u8), draw(st.sampled_from([1, 191, 0, 255]))
    if kind == "list":
        n = draw(st.integers(0, 30))
        msg = raw_page(
            draw(u8),
            [(draw(u8), draw(i16), draw(i16)) for _ in range(n)],
            list_seq=draw(u16),
            page=draw(u8),
            page_count=draw(u8),
            count=draw(st.one_of(st.just(n), u8)),
        )
    elif kind == "advert":
        n = draw(st.integers(0, 49))
        msg = d.MAVLink_gcsrv_link_state_message(
            draw(st.integers(0, 2**32 - 1)),
            draw(u16),
            draw(u8),
            draw(u8),
            draw(u8),
            draw(st.one_of(st.just(n), u8)),
            [draw(u8) for _ in range(n)] + [0] * (49 - n),
            [draw(floats) for _ in range(n)] + [0.0] * (49 - n),
        )
    elif kind == "obstacle":
        msg = d.MAVLink_gcsrv_obstacle_state_message(
            draw(u16), draw(u8), draw(u8), draw(i16), draw(u16), draw(i16)
        )
    elif kind == "status":
        msg = d.MAVLink_gcsrv_rendezvous_status_message(
            draw(u16), draw(u8), draw(u8), draw(u8), draw(u8), draw(u8), draw(u8)
        )
    elif kind == "attitude":
        msg = d.MAVLink_attitude_message(draw(u16), *(draw(floats) for _ in range(6)))
    else:
        msg = d.MAVLink_vfr_hud_message(
            draw(floats), draw(floats), draw(i16), draw(u16), draw(floats), draw(floats)
        )
    return system, component, msg


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(script=st.lists(any_message(), min_size=1, max_size=40))
def test_any_field_values_never_break_the_station(script: list[tuple[int, int, Any]]) -> None:
    asyncio.run(_any(script))


async def _any(script: list[tuple[int, int, Any]]) -> None:
    bench = Bench()
    codecs: dict[tuple[int, int], PeerCodec] = {}
    async with bench:
        for k, (system, component, msg) in enumerate(script):
            bench.t_s = k * 0.25
            codec = codecs.setdefault((system, component), sender(system, component))
            bench.datagram(_peer(system), codec.pack(msg))
            bench.step()
        assert bench.link.handler_errors == 0
        graph = bench.station.controller.topology.graph
        assert all(1 <= r <= 250 for r in graph.nodes)
        for a, b, data in graph.edges(data=True):
            assert a != b and math.isfinite(float(data["weight"]))
        inputs = bench.station.inbound.rovers.values()
        assert all(i.yaw_rad is None or math.isfinite(i.yaw_rad) for i in inputs)
        assert all(i.ground_speed_m_s is None or math.isfinite(i.ground_speed_m_s) for i in inputs)
