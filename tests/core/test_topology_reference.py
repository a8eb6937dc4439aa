"""The topology agrees with its plain reference implementation, tick by tick.

gcs_rv/core/topology.py is written for speed (the station runs it every tick over every
directed link of the fleet); tests/core/topology_reference.py is the same machine written
plainly. Random fleets send random lists -- rovers falling silent and coming back, neighbours
left out, RSSI either side of both thresholds, late (older) lists, unknown ranges, flooded
edges -- and after every update both must say the same: the change, G with its weights, what
each rover senses of each other, which rovers each is linked with, G's edges as the tree reads
them, and every link's hysteresis state.
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.links import F64, I64
from gcs_rv.core.model import Neighbour, NeighbourReport
from gcs_rv.core.topology import Topology, TopologyChange, TopologyConfig
from gcs_rv.core.tree import edge_arrays
from tests.core import topology_reference as ref

CFG = dict(sense_up_dbm=-70.0, sense_down_dbm=-80.0, debounce_s=0.3, stale_s=0.5, lost_s=0.8)
ROVERS = range(1, 8)
RSSI = st.sampled_from([-60.0, -69.9, -70.0, -75.0, -80.0, -80.1, -90.0, math.nan, math.inf])

sighting = st.tuples(
    st.sampled_from(ROVERS),
    RSSI,
    st.one_of(st.none(), st.sampled_from([0.5, 2.0, 7.5, -1.0, math.nan])),
)
# one tick: which rovers send a list (and what it holds, how late), which edges are flooded
tick = st.tuples(
    st.dictionaries(
        st.sampled_from(ROVERS),
        st.tuples(st.lists(sighting, max_size=5), st.sampled_from([0.0, 0.0, 0.0, -0.25])),
        max_size=len(ROVERS),
    ),
    st.dictionaries(
        st.tuples(st.sampled_from(ROVERS), st.sampled_from(ROVERS)).filter(lambda e: e[0] < e[1]),
        st.sampled_from([1.0, 3.5]),
        max_size=3,
    ),
    st.sets(st.sampled_from(ROVERS), max_size=2),  # heartbeats only
)


def state(topo: Topology | ref.Topology, now_s: float) -> object:
    g = topo.graph
    return (
        sorted(g.nodes),
        sorted((min(a, b), max(a, b), d["weight"]) for a, b, d in g.edges(data=True)),
        topo._link_states(),
        {(a, b): topo.sensed(a, b, now_s) for a in ROVERS for b in ROVERS},
        {a: sorted(s) for a, s in topo._heard_sets().items()},
        dict(topo._alive_t_s),
        dict(topo._reported_t_s),
    )


def same_change(change: TopologyChange, expected: ref.TopologyChange) -> bool:
    return (change.edges_up, change.edges_down, change.joined, change.lost) == (
        expected.edges_up,
        expected.edges_down,
        expected.joined,
        expected.lost,
    )


Tick = tuple[
    dict[int, tuple[list[tuple[int, float, float | None]], float]],
    dict[tuple[int, int], float],
    set[int],
]


def run_both(ticks: list[Tick], period: float) -> None:
    fast, plain = Topology(TopologyConfig(**CFG)), ref.Topology(ref.TopologyConfig(**CFG))
    for i, (lists, flooded, beats) in enumerate(ticks):
        now = i * period
        for rover, (seen, late) in sorted(lists.items()):
            neighbours = tuple(Neighbour(b, 0.25, rssi, r) for b, rssi, r in seen)
            report = NeighbourReport(rover, now + late, neighbours)
            fast.add_report(report)
            plain.add_report(report)
        for rover in sorted(beats):
            fast.note_alive(rover, now)
            plain.note_alive(rover, now)
        if flooded:
            fast.set_forwarded(dict(flooded))
            plain.set_forwarded(dict(flooded))
        change, expected = fast.update(now), plain.update(now)
        assert same_change(change, expected), f"tick {i}"
        assert state(fast, now) == state(plain, now), f"tick {i}"
        heard = plain._heard_sets()
        for a in ROVERS:  # every rover a list named it in, or that its lists named
            either_way = heard.get(a, set()) | {b for b, s in heard.items() if a in s}
            assert fast.linked(a) == either_way, f"tick {i}, rover {a}"
        assert as_edges(fast.edge_arrays()) == as_edges(edge_arrays(fast.graph)), f"tick {i}"


def as_edges(arrays: tuple[I64, I64, I64, F64]) -> tuple[list[int], list[tuple[int, int, str]]]:
    """G's rovers, sorted, and its edges, each (lower id, higher id, repr of the weight)."""
    nodes, a, b, w = (x.tolist() for x in arrays)
    edges = [(min(x, y), max(x, y), repr(float(z))) for x, y, z in zip(a, b, w, strict=True)]
    return sorted(nodes), sorted(edges)


@settings(max_examples=300, deadline=None)
@given(ticks=st.lists(tick, min_size=1, max_size=25), period=st.sampled_from([0.1, 0.25]))
def test_fast_topology_says_what_the_reference_says(ticks: list[Tick], period: float) -> None:
    run_both(ticks, period)


def test_a_silent_end_goes_down_even_while_its_peer_still_hears_it() -> None:
    """1 and 2 are up; 2 falls silent (heartbeats only) past stale_s while 1 still lists it:
    2's direction goes DOWN, and after a silence longer than lost_s a sample between the
    thresholds does not bring it back (after a shorter one it would: test_topology.py)."""

    def tick(rssi_2: float | None, beats: set[int]) -> Tick:
        lists: dict[int, tuple[list[tuple[int, float, float | None]], float]] = {
            1: ([(2, -60.0, None)], 0.0)
        }
        if rssi_2 is not None:
            lists[2] = ([(1, rssi_2, None)], 0.0)
        return (lists, {}, beats)

    ticks = [tick(-60.0, set())] * 5 + [tick(None, {2})] * 9 + [tick(-75.0, set())] * 3
    run_both(ticks, 0.1)
    fast = Topology(TopologyConfig(**CFG))
    for i, (lists, _, beats) in enumerate(ticks):
        for rover, (seen, _late) in lists.items():
            fast.add_report(
                NeighbourReport(rover, i * 0.1, tuple(Neighbour(b, 0.25, r) for b, r, _ in seen))
            )
        for rover in beats:
            fast.note_alive(rover, i * 0.1)
        fast.update(i * 0.1)
        if i == 4:
            assert fast.graph.has_edge(1, 2)
    assert not fast.graph.has_edge(1, 2)
