"""Link-state flooding (Algorithm 2): the database rules, and convergence on random graphs.

The property tests predict, from hop distances in the physical graph, exactly which rover
holds which list after each round, so both "within diam(G) rounds" and "not sooner" are
checked, as is the number of adverts sent (each rover forwards each new advert once).
"""

from __future__ import annotations

import itertools
import math
import random
from collections.abc import Callable, Iterator
from typing import cast

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.linkstate import (
    SEQ_MODULUS,
    FloodingNetwork,
    LinkStateAdvert,
    LinkStateDb,
    mavlink_wire_bytes,
    seq_newer,
)

PERIOD_S = 1.0
SIDE_M = 100.0
PROPERTY_SETTINGS = settings(max_examples=8, deadline=None)

Distances = dict[int, dict[int, int]]


def geometric_graph(n: int, radius_factor: float, seed: int) -> nx.Graph[int]:
    """Random geometric graph on rovers 1..n, weights = range in m, made connected by joining
    each further component to the nearest rover of those already joined."""
    rng = random.Random(seed)
    pos = {i: (rng.uniform(0.0, SIDE_M), rng.uniform(0.0, SIDE_M)) for i in range(1, n + 1)}
    radius_m = SIDE_M * math.sqrt(radius_factor * math.log(n + 1) / (math.pi * n))
    graph: nx.Graph[int] = nx.Graph()
    graph.add_nodes_from(pos)
    for a, b in itertools.combinations(pos, 2):
        if (range_m := math.dist(pos[a], pos[b])) <= radius_m:
            graph.add_edge(a, b, weight=range_m)
    components = sorted(nx.connected_components(graph), key=min)
    joined = set(components[0])
    for component in components[1:]:
        a, b = min(
            itertools.product(component, joined), key=lambda e: math.dist(pos[e[0]], pos[e[1]])
        )
        graph.add_edge(a, b, weight=math.dist(pos[a], pos[b]))
        joined |= component
    return graph


@st.composite
def connected_graphs(draw: st.DrawFn, min_nodes: int = 2) -> nx.Graph[int]:
    n = draw(st.integers(min_nodes, 200))
    radius_factor = draw(st.floats(1.0, 3.0))
    return geometric_graph(n, radius_factor, draw(st.integers(0, 2**32 - 1)))


def hops(graph: nx.Graph[int]) -> Distances:
    return {v: dict(d) for v, d in nx.all_pairs_shortest_path_length(graph)}


def network(graph: nx.Graph[int], *, max_age_s: float = 1e6) -> FloodingNetwork:
    return FloodingNetwork(graph, max_age_s=max_age_s, refresh_s=max_age_s / 2.0)


def run(net: FloodingNetwork, rounds: int) -> None:
    for _ in range(rounds):
        net.round((net.rounds + 1) * PERIOD_S)


def believes_edge(db: LinkStateDb, a: int, b: int) -> bool:
    advert_a, advert_b = db.advert(a), db.advert(b)
    return (
        advert_a is not None
        and advert_b is not None
        and b in dict(advert_a.edges)
        and a in dict(advert_b.edges)
    )


# --- the database, one rule at a time ---


def make_db(rover_id: int = 1, max_age_s: float = 30.0, refresh_s: float = 10.0) -> LinkStateDb:
    return LinkStateDb(rover_id, max_age_s=max_age_s, refresh_s=refresh_s)


def advert(origin: int, seq: int, *edges: tuple[int, float], age_s: float = 0.0) -> LinkStateAdvert:
    return LinkStateAdvert(origin, seq, age_s, tuple(edges))


@given(st.integers(0, SEQ_MODULUS - 1), st.integers(1, SEQ_MODULUS // 2 - 1))
def test_seq_newer_is_serial_arithmetic(seq: int, step: int) -> None:
    later = (seq + step) % SEQ_MODULUS
    assert seq_newer(later, seq)
    assert not seq_newer(seq, later)
    assert not seq_newer(seq, seq)
    half = (seq + SEQ_MODULUS // 2) % SEQ_MODULUS
    assert seq_newer(half, seq) != seq_newer(seq, half)


def test_originate_only_on_change_beyond_tolerance_or_refresh() -> None:
    db = make_db()
    first = db.originate({3: 20.0, 2: 10.0}, 0.0)
    assert first == advert(1, 1, (2, 10.0), (3, 20.0))
    assert db.originate({2: 10.0, 3: 20.0}, 1.0) is None
    assert db.originate({2: 10.4, 3: 19.2}, 2.0) is None  # within 5 %
    assert db.originate({2: 10.3, 3: 20.0}, 3.0) is None
    drifted = db.originate({2: 10.6, 3: 20.0}, 4.0)  # 6 % from the last one sent, not the last seen
    assert drifted is not None and drifted.seq == 2
    removed = db.originate({2: 10.6}, 5.0)
    assert removed is not None and removed.edges == ((2, 10.6),) and removed.seq == 3
    assert db.originate({2: 10.6}, 14.9) is None
    refreshed = db.originate({2: 10.6}, 15.0)
    assert refreshed is not None and refreshed.seq == 4 and db.seq == 4


def test_receive_accepts_newer_drops_duplicates_stale_and_too_old() -> None:
    db = make_db()
    assert db.receive(advert(2, 5, (1, 1.0)), 0.0)
    assert not db.receive(advert(2, 5, (1, 1.0)), 0.0)
    assert not db.receive(advert(2, 4, (1, 1.0)), 0.0)
    assert not db.receive(advert(3, 1, age_s=30.5), 0.0)
    assert db.receive(advert(2, 6), 1.0)
    counters = db.counters
    assert (counters.received, counters.accepted, counters.duplicates) == (5, 2, 1)
    assert (counters.stale_dropped, counters.too_old_dropped) == (1, 1)
    assert db.origins == {2}


def test_stale_advert_is_answered_with_the_newer_copy() -> None:
    db = make_db()
    db.receive(advert(2, 5, (1, 1.0)), 0.0)
    db.take_outgoing(0.0)
    db.receive(advert(2, 3), 1.0)
    assert db.take_outgoing(1.0) == [advert(2, 5, (1, 1.0), age_s=1.0)]
    assert db.take_outgoing(1.0) == []


def test_forwarded_adverts_carry_their_current_age() -> None:
    db = make_db()
    db.receive(advert(2, 1, age_s=2.0), 10.0)
    db.originate({2: 5.0}, 11.0)
    assert db.take_outgoing(13.0) == [advert(2, 1, age_s=5.0), advert(1, 1, (2, 5.0), age_s=2.0)]


def test_expired_entry_counts_as_absent_and_expire_drops_it() -> None:
    db = make_db(max_age_s=30.0)
    db.originate({2: 1.0}, 0.0)
    db.receive(advert(2, 5, (1, 1.0), age_s=4.0), 0.0)
    assert not db.receive(advert(2, 3), 26.0)  # held copy is 30 s old: still there
    assert db.expire(26.0) == []
    assert set(db.graph().edges) == {(1, 2)}
    assert db.expire(26.5) == [2]
    assert set(db.graph()) == {1} and db.counters.expired == 1  # never our own
    db.receive(advert(2, 5, (1, 1.0), age_s=4.0), 0.0)
    assert db.receive(advert(2, 3), 27.0)  # a lower seq once the held copy aged out


def test_own_advert_newer_than_ours_makes_us_jump_and_reoriginate() -> None:
    db = make_db()
    db.originate({2: 1.0}, 0.0)
    db.take_outgoing(0.0)
    assert not db.receive(advert(1, 1, (2, 1.0)), 0.0)  # our own echo
    assert db.receive(advert(1, 41, (3, 2.0)), 1.0)  # before our restart, we had sent seq 41
    assert db.seq == 42 and db.counters.restarts == 1
    assert db.take_outgoing(1.0) == [advert(1, 42, (2, 1.0))]


def test_equal_seq_with_other_edges_is_ordered_the_same_everywhere() -> None:
    low, high = advert(2, 1, (1, 1.0)), advert(2, 1, (3, 1.0))
    db_a, db_b = make_db(1), make_db(3)
    db_a.receive(low, 0.0)
    db_b.receive(high, 0.0)
    assert db_a.receive(high, 0.0)
    assert not db_b.receive(low, 0.0)
    assert db_a.advert(2) == db_b.advert(2) == high


def test_seq_wraps_around_32_bits() -> None:
    db = make_db()
    db.receive(advert(2, SEQ_MODULUS - 1), 0.0)
    assert db.receive(advert(2, 0), 1.0)
    assert not db.receive(advert(2, SEQ_MODULUS - 1), 2.0)


def test_graph_needs_both_ends_and_averages_weights() -> None:
    db = make_db(1)
    db.originate({2: 10.0, 3: 4.0}, 0.0)
    db.receive(advert(2, 1, (1, 12.0), (3, 7.0)), 0.0)
    db.receive(advert(3, 1, (1, 6.0)), 0.0)
    graph = db.graph()
    assert set(graph.nodes) == {1, 2, 3}
    assert {frozenset(e) for e in graph.edges} == {frozenset((1, 2)), frozenset((1, 3))}
    assert graph.edges[1, 2]["weight"] == pytest.approx(11.0)
    assert graph.edges[1, 3]["weight"] == pytest.approx(5.0)
    db.receive(advert(3, 2), 1.0)  # a newer list from one end removes the edge at once
    assert set(db.graph().edges) == {(1, 2)}


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: LinkStateDb(0, max_age_s=30.0, refresh_s=10.0), "system id"),
        (lambda: LinkStateDb(251, max_age_s=30.0, refresh_s=10.0), "system id"),
        (lambda: LinkStateDb(1, max_age_s=10.0, refresh_s=10.0), "refresh_s < max_age_s"),
        (lambda: make_db().originate({1: 1.0}, 0.0), "its own neighbour"),
        (lambda: make_db().originate({2: -1.0}, 0.0), "not finite"),
        (lambda: make_db().originate({2: math.nan}, 0.0), "not finite"),
        (lambda: advert(2, SEQ_MODULUS), "32 bits"),
        (lambda: advert(2, 1, age_s=-1.0), "negative"),
        (lambda: advert(2, 1, (4, 1.0), (3, 1.0)), "sorted"),
        (lambda: advert(2, 1, (3, 1.0), (3, 2.0)), "sorted"),
    ],
)
def test_invalid_input_is_refused(build: Callable[[], object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        build()


def test_new_neighbour_or_restarted_neighbour_gets_everything_held() -> None:
    db = make_db(1)
    db.originate({2: 1.0}, 0.0)
    db.receive(advert(2, 3, (1, 1.0), (4, 1.0)), 0.0)
    db.receive(advert(4, 2, (2, 1.0)), 0.0)
    db.take_outgoing(0.0)
    db.originate({2: 1.0, 3: 1.0}, 1.0)  # 3 is new: it may know nothing
    assert {a.origin for a in db.take_outgoing(1.0)} == {1, 2, 4}
    db.originate({2: 1.0}, 2.0)  # 3 gone: only our own list changed
    assert [a.origin for a in db.take_outgoing(2.0)] == [1]
    db.receive(advert(4, 1), 3.0, sender=2)  # stale, relayed: answer with the newer copy only
    assert [a.origin for a in db.take_outgoing(3.0)] == [4]
    db.receive(advert(2, 1), 4.0, sender=2)  # 2 itself went back in seq: it restarted
    assert {a.origin for a in db.take_outgoing(4.0)} == {1, 2, 4}


def test_wire_bytes_estimate_pages_at_48_edges() -> None:
    def edges(n: int) -> LinkStateAdvert:
        return LinkStateAdvert(1, 1, 0.0, tuple((i, 1.0) for i in range(2, n + 2)))

    assert mavlink_wire_bytes(edges(0)) == 12 + 9
    assert mavlink_wire_bytes(edges(3)) == 12 + 9 + 3 * 5
    assert mavlink_wire_bytes(edges(48)) == 12 + 9 + 48 * 5
    assert mavlink_wire_bytes(edges(49)) == 2 * (12 + 9) + 49 * 5


# --- flooding over random connected geometric graphs ---


@PROPERTY_SETTINGS
@given(connected_graphs())
def test_every_rover_learns_g_in_exactly_diameter_rounds(graph: nx.Graph[int]) -> None:
    net, dist, diameter = network(graph), hops(graph), nx.diameter(graph)
    size = {o: mavlink_wire_bytes(advert(o, 1, *_weights(graph, o))) for o in graph}
    # a rover forwards each origin's advert once, the round after it first holds it; the
    # adverts learnt in round diam are still forwarded (as duplicates) in round diam + 1
    for k in range(1, diameter + 2):
        messages_before, bytes_before = net.messages, net.bytes
        sent_by = {v: [o for o in graph if dist[v][o] == k - 1] for v in graph}
        expected = sum(graph.degree[v] * len(sent_by[v]) for v in graph)
        assert net.round(k * PERIOD_S) == expected == net.messages - messages_before > 0
        assert net.bytes - bytes_before == sum(
            graph.degree[v] * sum(size[o] for o in sent_by[v]) for v in graph
        )
        for v in graph:
            assert net.db(v).origins == {o for o in graph if dist[v][o] <= k}
        if k == diameter - 1:
            assert not net.converged()
        if k == diameter:
            assert net.converged()
    assert net.rounds == diameter + 1 and net.bytes > net.messages
    assert net.round((diameter + 2) * PERIOD_S) == 0  # nothing new: nothing sent
    assert net.converged()
    for v in graph:
        counters = net.db(v).counters
        assert counters.received == graph.degree[v] * len(graph)  # one copy per neighbour each
        assert counters.accepted == len(graph) - 1
        assert counters.duplicates == counters.received - counters.accepted
        assert counters.stale_dropped == counters.too_old_dropped == counters.restarts == 0


def _weights(graph: nx.Graph[int], rover: int) -> list[tuple[int, float]]:
    return sorted((n, float(d["weight"])) for n, d in graph.adj[rover].items())


@st.composite
def graph_changes(draw: st.DrawFn) -> tuple[nx.Graph[int], nx.Graph[int], tuple[int, int]]:
    """A graph, the same with one edge moved (still connected), and the edge removed."""
    # connected and not a tree, so some edge lies on a cycle and is not a bridge
    graph = draw(connected_graphs(min_nodes=3).filter(lambda g: g.number_of_edges() >= len(g)))
    # types-networkx types bridges() as yielding nodes; it yields edges
    bridges = {frozenset(e) for e in cast("Iterator[tuple[int, int]]", nx.bridges(graph))}
    removable = sorted(
        (min(a, b), max(a, b)) for a, b in graph.edges if frozenset((a, b)) not in bridges
    )
    a, b = draw(st.sampled_from(removable))
    changed = nx.Graph(graph)
    changed.remove_edge(a, b)
    absent = sorted(e for e in itertools.combinations(sorted(graph), 2) if not graph.has_edge(*e))
    if absent:
        c, d = draw(st.sampled_from(absent))
        changed.add_edge(c, d, weight=draw(st.floats(0.0, SIDE_M)))
    return graph, changed, (a, b)


@PROPERTY_SETTINGS
@given(graph_changes())
def test_removed_edge_leaves_every_rover_within_new_diameter(
    change: tuple[nx.Graph[int], nx.Graph[int], tuple[int, int]],
) -> None:
    graph, changed, (a, b) = change
    net = network(graph)
    run(net, nx.diameter(graph))
    assert net.converged()
    net.set_graph(changed)
    dist = hops(changed)
    for k in range(1, nx.diameter(changed) + 1):
        run(net, 1)
        for v in changed:
            assert believes_edge(net.db(v), a, b) == (min(dist[v][a], dist[v][b]) > k)
    assert net.converged()


@PROPERTY_SETTINGS
@given(connected_graphs().filter(nx.has_bridges), st.data())
def test_joined_halves_learn_each_other_within_diameter_rounds(
    graph: nx.Graph[int], data: st.DataObject
) -> None:
    bridges = sorted(cast("Iterator[tuple[int, int]]", nx.bridges(graph)))
    a, b = data.draw(st.sampled_from(bridges))
    split = nx.Graph(graph)
    split.remove_edge(a, b)
    net = network(split)
    run(net, len(graph))  # each half learns itself
    net.set_graph(graph)  # a and b meet: each sends the other all it holds
    dist, half_a = hops(split), nx.node_connected_component(split, a)
    for k in range(1, nx.diameter(graph) + 1):
        run(net, 1)
        for v in graph:
            own_half, end = (half_a, a) if v in half_a else (set(graph) - half_a, b)
            other_half = set() if k < dist[v][end] + 1 else set(graph) - own_half
            assert net.db(v).origins == own_half | other_half
    assert net.converged()


@PROPERTY_SETTINGS
@given(connected_graphs(min_nodes=3), st.data())
def test_dead_rover_loses_its_edges_then_expires_everywhere(
    graph: nx.Graph[int], data: st.DataObject
) -> None:
    cut = set(nx.articulation_points(graph))
    dead = data.draw(st.sampled_from(sorted(set(graph) - cut)))
    survivors = nx.Graph(graph.subgraph(set(graph) - {dead}))
    diameter, after = nx.diameter(graph), nx.diameter(survivors)
    # long enough to outlast the checks below, and for refreshed lists to flood before they age
    max_age_s = 2.0 * (diameter + after + 2) * PERIOD_S
    net = network(graph, max_age_s=max_age_s)
    run(net, diameter)
    born_s = PERIOD_S  # round 1, when it originated its only advert
    net.kill(dead)
    dist = hops(survivors)
    for k in range(1, after + 1):
        run(net, 1)
        for v in survivors:
            for x in graph.adj[dead]:
                assert believes_edge(net.db(v), dead, x) == (dist[v][x] > k)
    assert all(dead in net.db(v).origins for v in survivors)
    while (net.rounds + 1) * PERIOD_S <= born_s + max_age_s:
        run(net, 1)
    assert all(dead in net.db(v).origins for v in survivors)  # not gone before max_age_s
    run(net, 1)
    assert all(dead not in net.db(v).origins for v in survivors)
    assert all(net.db(v).counters.expired == 1 for v in survivors)
    assert net.converged()


@PROPERTY_SETTINGS
@given(connected_graphs(min_nodes=2), st.data())
def test_restarted_rover_jumps_above_its_stale_seq(
    graph: nx.Graph[int], data: st.DataObject
) -> None:
    rover = data.draw(st.sampled_from(sorted(graph)))
    changes = data.draw(st.integers(1, 3))
    net = network(graph)
    run(net, 1)
    for step in range(1, changes + 1):  # its range grows: it re-originates, seq 1 + changes
        net.set_graph(_scaled(graph, rover, 1.5**step))
        run(net, 1)
    diameter = nx.diameter(graph)
    run(net, diameter)
    stale_seq = net.db(rover).seq
    assert stale_seq == 1 + changes and net.converged()
    net.restart(rover)  # seq 0 again, and its range is back to what it was at first
    net.set_graph(graph)
    # round 1: its seq-1 advert is stale to its neighbours, who answer with all they hold;
    # round 2: it learns its stale seq and jumps above it; then the jump floods
    run(net, max(nx.single_source_shortest_path_length(graph, rover).values()) + 1)
    assert not net.converged()
    run(net, 1)
    assert net.converged()
    assert net.db(rover).seq == stale_seq + 1 and net.db(rover).counters.restarts == 1
    for v in graph:
        held = net.db(v).advert(rover)
        assert held is not None and held.seq == stale_seq + 1


def _scaled(graph: nx.Graph[int], rover: int, factor: float) -> nx.Graph[int]:
    scaled = nx.Graph(graph)
    for n in scaled.adj[rover]:
        scaled.edges[rover, n]["weight"] = factor * graph.edges[rover, n]["weight"]
    return scaled


def test_shape_moves_with_origins_and_neighbour_ids_not_with_weights() -> None:
    db = make_db(1)
    start = db.shape
    db.originate({2: 1.0}, 0.0)
    assert db.shape != start  # our own entry came
    s = db.shape
    db.receive(advert(2, 1, (1, 1.0), (3, 2.0)), 0.0)
    assert db.shape != s  # a new origin
    s = db.shape
    db.receive(advert(2, 2, (1, 1.5), (3, 2.5)), 1.0)
    db.originate({2: 1.4}, 11.0)  # a refresh with another weight
    assert db.shape == s and db.edge_weights() == {(1, 2): pytest.approx(1.45)}
    db.receive(advert(2, 3, (1, 1.5)), 12.0)
    assert db.shape != s  # 2 dropped 3
    s = db.shape
    db.originate({2: 1.4}, 20.0)  # keeps our own entry alive past 2's
    db.expire(60.0)
    assert db.shape != s and db.origins == {1}


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.integers(2, 5),  # origin
            st.sets(st.integers(1, 5), max_size=4),  # its neighbour ids
            st.floats(0.5, 3.0),  # their weight
            st.floats(0.0, 20.0),  # seconds later
        ),
        max_size=25,
    )
)
def test_an_unchanged_shape_means_unchanged_nodes_and_edges(
    steps: list[tuple[int, set[int], float, float]],
) -> None:
    db = make_db(1, max_age_s=30.0, refresh_s=10.0)
    seqs: dict[int, int] = {}
    now_s = 0.0
    db.originate({2: 1.0, 3: 1.0}, now_s)
    for origin, ids, weight, later_s in steps:
        before = (db.shape, db.origins, frozenset(db.edge_weights()))
        now_s += later_s
        seqs[origin] = seqs.get(origin, 0) + 1
        edges = tuple((n, weight) for n in sorted(ids - {origin}))
        db.receive(advert(origin, seqs[origin], *edges), now_s)
        db.expire(now_s)
        after = (db.shape, db.origins, frozenset(db.edge_weights()))
        if after[0] == before[0]:
            assert after[1:] == before[1:]


def test_the_id_and_age_bounds_are_inclusive() -> None:
    """System ids 1 and 250 are rovers' (0 and 251 are refused above); an advert exactly
    max_age_s old is still taken; refresh_s must be above 0 as well as below max_age_s."""
    assert LinkStateDb(250, max_age_s=30.0, refresh_s=10.0).rover_id == 250
    db = make_db(1)
    assert db.receive(advert(250, 1, (1, 2.0)), 0.0)
    assert db.receive(advert(2, 1, age_s=30.0), 0.0)  # exactly max_age_s
    assert not db.receive(advert(3, 1, age_s=math.nextafter(30.0, 31.0)), 0.0)
    assert db.origins == {250, 2}
    for refresh_s in (0.0, -1.0):
        with pytest.raises(ValueError, match="refresh_s"):
            make_db(refresh_s=refresh_s)


def test_a_held_advert_counts_until_exactly_its_expiry() -> None:
    """Received at 0 s aged 4 s with max_age_s 30: it expires at 26 s. At 26 s it is still
    held (sent on, and a neighbour's cover), a moment later it is not."""
    for now_s, held in ((26.0, True), (math.nextafter(26.0, 27.0), False)):
        db = make_db(1)
        db.originate({2: 1.0}, 0.0)
        db.receive(advert(2, 5, (1, 1.0), age_s=4.0), 0.0)
        assert db.covers(2, now_s) is held, now_s  # 2 hears all of 1's neighbours: itself
        assert not db.covers(7, now_s)  # (nothing held of 7: unsure)
        assert [a.origin for a in db.take_outgoing(now_s)] == ([1, 2] if held else [1]), now_s
