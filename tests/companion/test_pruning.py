"""Self-pruned flooding (`FloodConfig.prune`): an advert heard from a rover that is a two-way
neighbour of all of ours is not passed on over the radio. On lossless synchronous rounds every
rover must learn exactly what it learns without pruning, round for round, while the radio
carries fewer adverts (in a complete graph only each advert's origin sends it), and the
station still gets every advert from every companion."""

from __future__ import annotations

import dataclasses

import networkx as nx
from hypothesis import given, settings

from companion.flooding import FloodConfig, Flooder
from tests.companion.test_flooding import over_the_wire
from tests.core.test_linkstate import connected_graphs

CFG = FloodConfig(period_s=1.0, refresh_s=5.0, max_age_s=15.0)


@dataclasses.dataclass
class Run:
    flooders: dict[int, Flooder]
    views: list[dict[int, tuple[frozenset[int], frozenset[tuple[int, int]]]]]  # per round
    radio: list[int]  # adverts broadcast per round, over all rovers
    station: list[set[tuple[int, int, int]]]  # (companion, origin, seq) the station heard


def weights(graph: nx.Graph[int], rover: int) -> dict[int, float]:
    """Ranges as float64, as the tracker has them (this harness decodes every copy: no
    raw-payload prefilter as the service's radio has)."""
    return {m: float(graph.edges[rover, m].get("weight", 1.0)) for m in graph.adj[rover]}


def flood(graph: nx.Graph[int], rounds: int, prune: bool) -> Run:
    cfg = dataclasses.replace(CFG, prune=prune)
    flooders = {n: Flooder(n, cfg) for n in graph}
    run = Run(flooders, [], [], [])
    for k in range(rounds):
        sent_before = sum(f.counters.adverts_sent for f in flooders.values())
        pages = {n: f.round(weights(graph, n), float(k), k) for n, f in flooders.items()}
        run.radio.append(sum(f.counters.adverts_sent for f in flooders.values()) - sent_before)
        heard = set()
        for n, f in flooders.items():
            for msg in pages[n] + f.take_station_only():
                if msg.page == 0:
                    heard.add((n, msg.origin, msg.seq))
        run.station.append(heard)
        for n in graph:
            for m in graph.adj[n]:
                for msg in over_the_wire(pages[n], n):
                    flooders[m].receive(msg, n, float(k) + 0.5)
        run.views.append({n: (f.nodes, f.edges) for n, f in flooders.items()})
    return run


def test_in_a_complete_graph_only_the_origin_broadcasts_a_refresh() -> None:
    graph: nx.Graph[int] = nx.complete_graph(range(1, 9))
    plain, pruned = flood(graph, 12, prune=False), flood(graph, 12, prune=True)
    assert plain.views == pruned.views
    # round 0: every rover its own advert; round 1: without pruning each passes on the 7 it
    # heard; with pruning fewer (covered by the adverts that had come in before)
    assert plain.radio[:2] == [8, 8 * 7] and pruned.radio[0] == 8 and pruned.radio[1] < 56
    # refreshes at t = 5 and 10: 8 own adverts, then 8 x 7 passed on, or none
    assert plain.radio[5:7] == plain.radio[10:12] == [8, 56]
    assert pruned.radio[5:7] == pruned.radio[10:12] == [8, 0]
    pruned_total = sum(f.counters.adverts_pruned for f in pruned.flooders.values())
    assert pruned_total == (56 - pruned.radio[1]) + 2 * 56
    assert heard(plain) == heard(pruned)  # the station hears every advert all the same


def heard(run: Run) -> set[tuple[int, int, int]]:
    """(companion, origin, seq) of every advert the station heard in the run (without pruning
    a rover also sends its own advert again after hearing it echoed: same advert)."""
    return set().union(*run.station)


def test_on_a_path_only_the_two_ends_prune() -> None:
    graph: nx.Graph[int] = nx.path_graph(range(1, 7))
    plain, pruned = flood(graph, 12, prune=False), flood(graph, 12, prune=True)
    assert plain.views == pruned.views
    # an end's one neighbour is the sender of all it hears: sending back tells it nothing
    pruning = {n for n, f in pruned.flooders.items() if f.counters.adverts_pruned}
    assert pruning == {1, 6}
    assert heard(plain) == heard(pruned)


@settings(max_examples=15, deadline=None)
@given(graph=connected_graphs(min_nodes=3))
def test_every_rover_learns_the_same_graph_in_the_same_round_with_fewer_broadcasts(
    graph: nx.Graph[int],
) -> None:
    if len(graph) > 30:  # the first 30 rovers' largest component: time, not coverage
        graph = nx.Graph(graph.subgraph(sorted(graph)[:30]))
        if not nx.is_connected(graph):
            graph = nx.Graph(graph.subgraph(max(nx.connected_components(graph), key=len)))
    rounds = nx.diameter(graph) + 8  # past convergence and a refresh
    plain, pruned = flood(graph, rounds, prune=False), flood(graph, rounds, prune=True)
    assert pruned.views == plain.views
    truth = (frozenset(graph), frozenset((min(a, b), max(a, b)) for a, b in graph.edges))
    assert all(view == truth for view in pruned.views[-1].values())
    assert all(p <= q for p, q in zip(pruned.radio, plain.radio, strict=True))
    assert heard(pruned) == heard(plain)


def test_float64_ranges_passed_back_by_a_neighbour_are_not_taken_for_a_newer_advert() -> None:
    """Before the Flooder rounded its ranges to float32 (what the wire carries), the copy of
    its own advert that a neighbour passed back compared unequal to the one it held and made
    it re-originate, round after round, when nothing filtered the copies out."""
    graph: nx.Graph[int] = nx.Graph()
    graph.add_weighted_edges_from([(1, 2, 16.81877973285877), (1, 3, 34.321845071911824)])
    run = flood(graph, 9, prune=False)
    for f in run.flooders.values():
        assert f.db.counters.restarts == 0
        assert f.db.seq == 2  # round 0 and the refresh at t = 5 s
    assert run.radio[3:5] == [0, 0]  # settled (diameter 2, passed back in 2): nothing sent
