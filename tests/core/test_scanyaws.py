"""`ScanYaws` answers as the dict of pairs it replaced: (rover, neighbour) -> the yaw of the
last list that named the neighbour, updated list by list in arrival order.

Lists come one by one (`note`, the per-message way) or many at once (`note_block`, the raw
lane), a rover's lists naming the same neighbours again (the usual tick, taken as arrays),
others, none, one twice, or a rover twice in one block; the yaw unknown now and then.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.blocks import ListBlock
from gcs_rv.core.scanyaws import ScanYaws

ROVERS = st.integers(1, 5)
IDS = st.lists(st.integers(1, 8), max_size=5)
YAWS = st.one_of(st.none(), st.floats(-math.pi, math.pi))
LIST = st.tuples(ROVERS, IDS, YAWS)
STEP = st.one_of(
    st.tuples(st.just("list"), LIST),
    st.tuples(st.just("block"), st.lists(LIST, max_size=6)),
    st.tuples(st.just("again"), YAWS),
)


def block_of(lists: list[tuple[int, list[int], float | None]]) -> ListBlock:
    ids = [n for _, named, _ in lists for n in named]
    starts = np.zeros(len(lists) + 1, dtype=np.int64)
    np.cumsum([len(named) for _, named, _ in lists], out=starts[1:])
    zeros = np.zeros(len(ids))
    return ListBlock(
        np.array([r for r, _, _ in lists], dtype=np.int64),
        np.zeros(len(lists)),
        np.array([math.nan if y is None else y for _, _, y in lists], dtype=np.float64),
        starts,
        np.array(ids, dtype=np.int64),
        zeros,
        zeros,
        zeros,
        zeros,
    )


def replay(steps: list[Any], far: int = 5) -> Iterator[tuple[ScanYaws, dict[Any, Any]]]:
    """The steps into a `ScanYaws` and into the dict of pairs (rover 5 named `far`), both
    after each step. "again": the last block's lists again, at other yaws (the usual tick)."""
    scan = ScanYaws()
    pairs: dict[tuple[int, int], float | None] = {}
    last: list[Any] = []
    for kind, what in steps:
        if kind == "list":
            lists = [what]
        elif kind == "again":
            lists = [(r, named, what) for r, named, _ in last]
        else:
            lists = last = what
        lists = [(far if r == 5 else r, named, y) for r, named, y in lists]
        if kind == "list":
            scan.note(*lists[0])
        else:
            scan.note_block(block_of(lists))
        for rover, named, yaw in lists:
            pairs.update(((rover, n), yaw) for n in named)
        yield scan, pairs


@settings(max_examples=300, deadline=None)
@given(steps=st.lists(STEP, max_size=12))
def test_scan_yaws_answer_as_the_dict_of_pairs(steps: list[Any]) -> None:
    for scan, pairs in replay(steps):
        for a in range(7):
            for b in range(10):
                assert scan.get(a, b) == pairs.get((a, b)), (a, b)
        assert scan.as_dict() == pairs


def test_a_steady_block_keeps_the_pins_of_older_lists() -> None:
    scan = ScanYaws()
    scan.note_block(block_of([(1, [2, 3], 0.5), (2, [1], 0.25)]))
    scan.note_block(block_of([(1, [2], 0.75), (2, [1], None)]))  # 3 left out: pinned at 0.5
    scan.note_block(block_of([(1, [2], 1.0), (2, [1], 0.125)]))  # the usual tick
    assert (scan.get(1, 2), scan.get(1, 3), scan.get(2, 1), scan.get(3, 1)) == (
        1.0,
        0.5,
        0.125,
        None,
    )


@settings(max_examples=100, deadline=None)
@given(steps=st.lists(STEP, max_size=10), far=st.sampled_from([0, 1 << 16, 1 << 40]))
def test_rover_ids_beyond_the_rows_go_list_by_list(steps: list[Any], far: int) -> None:
    """Rover 5 renamed `far`: id 0, or past the rows kept for blocks."""
    for scan, pairs in replay(steps, far):
        assert scan.as_dict() == pairs
        assert all(scan.get(a, b) == y for (a, b), y in pairs.items())
