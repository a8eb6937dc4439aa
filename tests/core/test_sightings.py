"""`Topology.sensed_many` against `Topology.sensed`, pair by pair: lists given as reports, as
columns and as raw-lane blocks, in one flush and across several (so that some slots keep their
samples themselves), with rovers that fall silent, neighbours left out, unknown ranges, and
pairs of rovers never heard of."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.blocks import ListBlock
from gcs_rv.core.model import Neighbour, NeighbourReport, ReportColumns
from gcs_rv.core.topology import Topology, TopologyConfig

ROVERS = range(1, 7)
ASKED = range(0, 9)  # 0, 7 and 8 are never heard of

entry = st.tuples(
    st.sampled_from(list(ROVERS)),
    st.floats(-3.1, 3.1),
    st.floats(-95.0, -20.0),
    st.one_of(st.none(), st.floats(0.0, 60.0)),
    st.floats(0.0, 1.0),
)
a_list = st.tuples(
    st.sampled_from(list(ROVERS)),
    st.sampled_from(["report", "columns", "block"]),
    st.lists(entry, max_size=5, unique_by=lambda e: e[0]),
)
a_tick = st.tuples(st.floats(0.1, 4.0), st.lists(a_list, max_size=8))


Entry = tuple[int, float, float, float | None, float]


def feed(topo: Topology, t_s: float, lists: list[tuple[int, str, list[Entry]]]) -> None:
    block: list[tuple[int, list[Entry]]] = []
    for rover, form, entries in lists:
        entries = [e for e in entries if e[0] != rover]
        if form == "block":
            block.append((rover, entries))
            continue
        if form == "report":
            ns = tuple(Neighbour(*e) for e in entries)
            topo.add_report(NeighbourReport(rover, t_s, ns))
        else:
            cols = [tuple(c) for c in zip(*entries, strict=True)] if entries else [()] * 5
            topo.add_columns(ReportColumns(rover, t_s, *cols))
    if block:
        counts = [len(es) for _, es in block]
        flat = [e for _, es in block for e in es]
        topo.add_block(
            ListBlock(
                np.array([r for r, _ in block], dtype=np.int64),
                np.full(len(block), t_s),
                np.full(len(block), math.nan),
                np.concatenate(([0], np.cumsum(counts))).astype(np.int64),
                np.array([e[0] for e in flat], dtype=np.int64),
                np.array([e[1] for e in flat], dtype=np.float64),
                np.array([e[2] for e in flat], dtype=np.float64),
                np.array([math.nan if e[3] is None else e[3] for e in flat], dtype=np.float64),
                np.array([e[4] for e in flat], dtype=np.float64),
            )
        )


@settings(max_examples=200, deadline=None)
@given(st.lists(a_tick, min_size=1, max_size=8), st.data())
def test_sensed_many_equals_sensed_pair_by_pair(
    ticks: list[tuple[float, list[tuple[int, str, list[Entry]]]]], data: st.DataObject
) -> None:
    topo = Topology(TopologyConfig(stale_s=3.0, lost_s=6.0))
    t_s = 0.0
    for dt_s, lists in ticks:
        t_s += dt_s
        feed(topo, t_s, lists)
        now_s = t_s + data.draw(st.sampled_from([0.0, 1.0, 3.0, 5.0]))
        topo.update(now_s)
        pairs = data.draw(st.lists(st.tuples(st.sampled_from(ASKED), st.sampled_from(ASKED))))
        a, b = [p[0] for p in pairs], [p[1] for p in pairs]
        assert topo.sensed_many(a, b, now_s) == [topo.sensed(x, y, now_s) for x, y in pairs]


def test_sensed_many_reads_every_kind_of_sample() -> None:
    """The cases the property test must reach: a block's sample, a report's, and one whose
    batch is gone (kept by its slot), each fresh; and a stale one."""
    topo = Topology(TopologyConfig(stale_s=3.0, lost_s=60.0))
    feed(topo, 1.0, [(1, "report", [(2, 0.5, -40.0, None, 1.0)])])
    feed(topo, 1.0, [(2, "block", [(1, -0.5, -41.0, 3.0, 0.5)])])
    for k in range(3):  # newer flushes: 1's and 2's samples leave their batches
        feed(topo, 2.0 + k * 0.1, [(3, "columns", [(4, 0.1, -50.0, 2.0, 1.0)])])
        topo.update(2.0 + k * 0.1)
    feed(topo, 2.5, [(5, "block", [(6, 0.2, -45.0, None, 0.7)])])
    topo.update(2.5)
    pairs = [(1, 2), (2, 1), (3, 4), (5, 6), (6, 5), (9, 1)]
    got = topo.sensed_many([p[0] for p in pairs], [p[1] for p in pairs], 2.5)
    assert got == [topo.sensed(a, b, 2.5) for a, b in pairs]
    assert got[0] == Neighbour(2, 0.5, -40.0, None, 1.0)
    assert got[1] == Neighbour(1, -0.5, -41.0, 3.0, 0.5)
    assert got[3] == Neighbour(6, 0.2, -45.0, None, 0.7)
    assert got[4] is None and got[5] is None
    assert topo.sensed_many([5], [6], 6.0) == [None]  # stale
