"""Reassembly of paged lists: exactly once, complete, and clean drops of everything else."""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv import protocol as p
from tests.protocol.wire_samples import ROVER, hundred_neighbours


def pages(
    seq: int, neighbours: tuple[p.NeighbourEntry, ...] = hundred_neighbours(), t_s: float = 1.0
) -> list[Any]:
    """Pages as received: packed and decoded, as the link layer hands them over."""
    mod = p.load_dialect()
    tx, rx = mod.MAVLink(None, ROVER, 191), mod.MAVLink(None)
    return [
        rx.decode(bytearray(m.pack(tx)))
        for m in p.encode_neighbour_list(ROVER, t_s, neighbours, list_seq=seq)
    ]


def feed(assembler: p.NeighbourListAssembler, msgs: list[Any], now_s: float = 0.0) -> list[int]:
    done = [assembler.add(m, now_s) for m in msgs]
    return [d.list_seq for d in done if d is not None]


def test_pages_in_any_order_make_one_list() -> None:
    a = p.NeighbourListAssembler()
    four = pages(5)
    assert feed(a, [four[2], four[0], four[3], four[1]]) == [5]
    assert a.stats.completed == 1


def test_duplicates_are_dropped_before_and_after_completion() -> None:
    a = p.NeighbourListAssembler()
    four = pages(5)
    assert feed(a, [four[0], four[0], four[1], four[2], four[3], four[3]]) == [5]
    assert a.stats.duplicate == 2


def test_a_newer_list_overtakes_an_incomplete_one() -> None:
    a = p.NeighbourListAssembler()
    old, new = pages(5), pages(6)
    assert feed(a, [*old[:3], *new, old[3]]) == [6]
    assert (a.stats.incomplete, a.stats.stale) == (1, 1)


def test_an_older_list_arriving_late_is_stale() -> None:
    a = p.NeighbourListAssembler()
    assert feed(a, [*pages(9), *pages(8)]) == [9]
    assert a.stats.stale == 4


def test_sequence_numbers_wrap() -> None:
    a = p.NeighbourListAssembler()
    assert feed(a, [*pages(65535), *pages(0)]) == [65535, 0]


def test_pages_that_disagree_with_their_set_drop_it() -> None:
    a = p.NeighbourListAssembler()
    first = pages(5, t_s=1.0)
    other_time = pages(5, t_s=2.0)
    assert feed(a, [first[0], other_time[1], first[2], first[3]]) == []
    assert a.stats.inconsistent == 1


def test_a_silent_sender_is_forgotten_so_a_reboot_is_heard() -> None:
    a = p.NeighbourListAssembler(forget_after_s=3.0)
    assert feed(a, pages(500), now_s=0.0) == [500]
    assert feed(a, pages(0), now_s=1.0) == []  # stale: 0 is before 500
    assert feed(a, pages(0), now_s=5.0) == [0]  # silent for 4 s: forgotten


def test_link_state_pages_from_two_forwarders_merge() -> None:
    advert = p.LinkStateAdvert(
        origin=4, seq=10, age_s=0.0, edges=tuple(p.LinkStateEdge(i + 1, 1.0) for i in range(60))
    )
    mod = p.load_dialect()
    tx, rx = mod.MAVLink(None, 4, 191), mod.MAVLink(None)
    young = [rx.decode(bytearray(m.pack(tx))) for m in p.encode_link_state(advert)]
    older = p.encode_link_state(p.LinkStateAdvert(4, 10, 2.5, advert.edges))
    a = p.LinkStateAssembler()
    assert a.add(young[0], 0.0) is None
    assert a.add(young[0], 0.0) is None
    got = a.add(rx.decode(bytearray(older[1].pack(tx))), 0.0)
    assert got == p.LinkStateAdvert(4, 10, 2.5, advert.edges)


neighbour = st.builds(
    p.NeighbourEntry,
    system_id=st.integers(1, 250),
    bearing_rad=st.floats(-10.0, 10.0),
    rssi_dbm=st.floats(-120.0, 0.0),
    range_m=st.none() | st.floats(0.0, 600.0),
    quality=st.floats(0.0, 1.0),
)


@settings(max_examples=40, deadline=None)
@given(st.lists(neighbour, max_size=130), st.integers(0, 65535), st.randoms())
def test_any_list_round_trips_in_any_page_order(
    entries: list[p.NeighbourEntry], seq: int, rnd: Any
) -> None:
    msgs = pages(seq, tuple(entries), t_s=3.0)
    rnd.shuffle(msgs)
    a = p.NeighbourListAssembler()
    done = [d for d in (a.add(m, 0.0) for m in msgs) if d is not None]
    assert len(done) == 1
    got = done[0].neighbours
    assert [g.system_id for g in got] == [e.system_id for e in entries]
    for g, e in zip(got, entries, strict=True):
        turn = math.remainder(g.bearing_rad - e.bearing_rad, math.tau)
        assert abs(turn) <= math.radians(0.006)
        assert -math.pi < g.bearing_rad <= math.pi
        assert g.rssi_dbm == pytest.approx(e.rssi_dbm, abs=0.006)
        assert (g.range_m is None) == (e.range_m is None)
        assert g.range_m is None or g.range_m == pytest.approx(e.range_m, abs=0.006)
        assert g.quality == pytest.approx(e.quality, abs=0.006)


# one page as the assembler sees it: (source, seq, index, count, meta), and the time it arrives
page_ref = st.tuples(
    st.sampled_from([1, 2]),
    st.integers(0, 6).map(lambda k: (k * 21_000) % (1 << 16)),  # wraps, both sides of half
    st.integers(0, 2),
    st.sampled_from([1, 1, 2, 3]),
    st.sampled_from([0, 1]),
    st.sampled_from([0.0, 0.5, 4.0]),
)


@settings(max_examples=400, deadline=None)
@given(refs=st.lists(page_ref, max_size=30))
def test_a_one_page_set_is_assembled_alike_by_add_and_add_whole(
    refs: list[tuple[int, int, int, int, int, float]],
) -> None:
    """`add_whole` (the usual one-page list, no PageRef) delivers, drops and counts exactly
    what `add` does, interleaved with sets of several pages, across forgetting."""
    from gcs_rv.protocol.paging import PageAssembler, PageRef

    plain: PageAssembler[str] = PageAssembler(1 << 16, forget_after_s=3.0)
    fast: PageAssembler[str] = PageAssembler(1 << 16, forget_after_s=3.0)
    now_s = 0.0
    for source, seq, index, count, meta, dt_s in refs:
        now_s += dt_s
        index = min(index, count - 1)
        ref = PageRef(source, seq, index, count, meta, f"{seq}/{index}")
        expected = plain.add(ref, now_s)
        if count == 1:
            got = [ref.page] if fast.add_whole(source, seq, now_s) else None
        else:
            got = fast.add(ref, now_s)
        assert got == expected
        assert fast.stats == plain.stats
