"""Algorithm 2 between companions on the wire: conversions, rounds, echoes, bad pages."""

from __future__ import annotations

from typing import Any

import networkx as nx

from companion.flooding import FloodConfig, Flooder, from_wire, to_wire
from gcs_rv.core import linkstate as core
from gcs_rv.link import PeerCodec
from gcs_rv.protocol import LinkStateAdvert, LinkStateEdge, encode_link_state, load_dialect

CFG = FloodConfig(period_s=1.0, refresh_s=5.0, max_age_s=15.0)


def test_adverts_convert_both_ways_and_sort_the_edges() -> None:
    advert = core.LinkStateAdvert(3, 7, 1.5, ((2, 1.0), (9, 4.25)))
    assert from_wire(to_wire(advert)) == advert
    shuffled = LinkStateAdvert(3, 7, 1.5, (LinkStateEdge(9, 4.25), LinkStateEdge(2, 1.0)))
    assert from_wire(shuffled) == advert
    twice = LinkStateAdvert(3, 7, 1.5, (LinkStateEdge(2, 1.0), LinkStateEdge(2, 2.0)))
    assert from_wire(twice) is None


def over_the_wire(pages: list[Any], sender: int) -> list[Any]:
    """Pack with the sender's codec and decode with a receiver's, as the radio does."""
    d = load_dialect()
    tx, rx = PeerCodec(d, sender, 191, datagram=True), PeerCodec(d, 0, 0, datagram=True)
    return rx.feed(b"".join(tx.pack(p) for p in pages))


def run_rounds(graph: nx.Graph[int], rounds: int) -> dict[int, Flooder]:
    """Flooders on a physical graph, exchanging real frames, one synchronous round at a time."""
    flooders = {n: Flooder(n, CFG) for n in graph}
    for k in range(rounds):
        sent = {
            n: f.round({m: 1.0 for m in graph.adj[n]}, float(k), k) for n, f in flooders.items()
        }
        for n, pages in sent.items():
            for m in graph.adj[n]:
                for msg in over_the_wire(pages, n):
                    flooders[m].receive(msg, n, float(k) + 0.5)
    return flooders


def test_a_path_converges_in_diameter_rounds_and_records_when() -> None:
    graph: nx.Graph[int] = nx.path_graph([1, 2, 3, 4, 5])
    diameter = nx.diameter(graph)
    flooders = run_rounds(graph, diameter + 2)
    truth = {(a, b) for a, b in graph.edges}
    for f in flooders.values():
        assert f.edges == truth and f.nodes == set(graph)
        assert f.own_changed_round == 0
        assert f.graph_changed_round is not None and f.graph_changed_round <= diameter - 1
    assert max(f.graph_changed_round or 0 for f in flooders.values()) == diameter - 1


def test_not_sooner_than_the_diameter_allows() -> None:
    graph: nx.Graph[int] = nx.path_graph([1, 2, 3, 4, 5])
    flooders = run_rounds(graph, nx.diameter(graph) - 1)
    assert flooders[1].edges != {(a, b) for a, b in graph.edges}


def test_own_echoes_and_bad_pages_are_counted_not_believed() -> None:
    f = Flooder(2, CFG)
    own = encode_link_state(LinkStateAdvert(2, 99, 0.0, (LinkStateEdge(3, 1.0),)))
    for msg in over_the_wire(own, 2):
        f.receive(msg, 2, 0.0)
    assert f.counters.own_echoes == 1 and f.nodes == frozenset()
    bad = encode_link_state(LinkStateAdvert(4, 1, 0.0, (LinkStateEdge(3, 1.0),)))[0]
    bad.page, bad.page_count = 3, 2
    f.receive(bad, 4, 0.0)
    assert f.counters.bad_pages == 1
    dup = encode_link_state(LinkStateAdvert(4, 1, 0.0, (LinkStateEdge(3, 1.0),) * 2))
    for msg in over_the_wire(dup, 4):
        f.receive(msg, 4, 0.0)
    assert f.counters.malformed_adverts == 1 and f.nodes == frozenset()


def test_a_silent_origin_expires_from_the_graph() -> None:
    a, b = Flooder(1, CFG), Flooder(2, CFG)
    for msg in over_the_wire(b.round({1: 1.0}, 0.0, 0), 2):
        a.receive(msg, 2, 0.0)
    a.round({2: 1.0}, 0.5, 1)
    assert a.edges == {(1, 2)}
    a.round({2: 1.0}, CFG.max_age_s + 1.0, 16)
    assert a.nodes == {1} and a.edges == frozenset()


def raw_payload(advert: LinkStateAdvert) -> bytes:
    """The payload bytes of a one-page advert's frame, as the radio's prefilter sees them."""
    frame = PeerCodec(load_dialect(), advert.origin, 191, datagram=True).pack(
        encode_link_state(advert)[0]
    )
    return frame[10:-2]


def test_copies_and_older_copies_are_skipped_undecoded_but_a_restart_is_not() -> None:
    f = Flooder(1, CFG)
    held = LinkStateAdvert(4, 7, 0.0, (LinkStateEdge(3, 1.0),))
    for msg in over_the_wire(encode_link_state(held), 4):
        f.receive(msg, 4, 0.0)
    assert f.already_held(3, raw_payload(held))  # the same advert, from another neighbour
    older = LinkStateAdvert(4, 6, 0.0, (LinkStateEdge(3, 1.0),))
    assert f.already_held(3, raw_payload(older))  # passed on late by a third rover
    assert not f.already_held(4, raw_payload(older))  # its origin restarted: must be answered
    newer = LinkStateAdvert(4, 8, 0.0, ())
    assert not f.already_held(3, raw_payload(newer))
    unknown = LinkStateAdvert(9, 1, 0.0, ())
    assert not f.already_held(3, raw_payload(unknown))
    assert not f.already_held(3, b"\x01\x02")  # too short to be one
    assert f.counters.copies_skipped == 2
