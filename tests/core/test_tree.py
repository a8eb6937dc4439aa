"""The shortest-path tree: spans D's component, paths are shortest, ties are deterministic."""

from __future__ import annotations

import itertools
import math
import random

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.tree import shortest_path_tree


def geometric_graph(n: int, seed: int, weighted: bool) -> nx.Graph[int]:
    """A random geometric graph on system ids 1..n, weights = distance or 1."""
    rng = random.Random(seed)
    radius = 1.6 / math.sqrt(n)
    pos = {i: (rng.random(), rng.random()) for i in range(1, n + 1)}
    g: nx.Graph[int] = nx.Graph()
    g.add_nodes_from(pos)
    for a in pos:
        for b in pos:
            d = math.dist(pos[a], pos[b])
            if a < b and d <= radius:
                g.add_edge(a, b, weight=d if weighted else 1.0)
    return g


graphs = st.builds(
    geometric_graph,
    n=st.integers(min_value=2, max_value=200),
    seed=st.integers(min_value=0, max_value=2**32),
    weighted=st.booleans(),
)


@settings(max_examples=60, deadline=None)
@given(g=graphs, data=st.data())
def test_tree_spans_the_component_of_the_root_with_shortest_paths(
    g: nx.Graph[int], data: st.DataObject
) -> None:
    root = data.draw(st.sampled_from(sorted(g.nodes)))
    tree = shortest_path_tree(g, root)
    component = nx.node_connected_component(g, root)
    assert tree.members == component
    assert tree.unreachable == set(g.nodes) - component
    assert len(tree.parent) == len(component) - 1
    lengths = nx.single_source_dijkstra_path_length(g, root, weight="weight")
    for rover in component - {root}:
        path = tree.path_to_root(rover)
        assert g.has_edge(rover, tree.parent[rover])
        length = sum(g.edges[a, b]["weight"] for a, b in itertools.pairwise(path))
        assert length == pytest.approx(lengths[rover], rel=1e-9, abs=1e-12)
        assert tree.distance[rover] == pytest.approx(lengths[rover], rel=1e-9, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(g=graphs, shuffle_seed=st.integers(min_value=0, max_value=2**32))
def test_tree_does_not_depend_on_insertion_order(g: nx.Graph[int], shuffle_seed: int) -> None:
    rng = random.Random(shuffle_seed)
    nodes, edges = list(g.nodes), list(g.edges(data=True))
    rng.shuffle(nodes)
    rng.shuffle(edges)
    relabelled: nx.Graph[int] = nx.Graph()
    relabelled.add_nodes_from(nodes)
    relabelled.add_edges_from((b, a, d) if rng.random() < 0.5 else (a, b, d) for a, b, d in edges)
    root = min(g.nodes)
    assert shortest_path_tree(relabelled, root) == shortest_path_tree(g, root)


def test_equal_weights_give_the_bfs_tree_with_lowest_id_parents() -> None:
    # The paper's field graph: R0-R1, R0-R3, R1-R2, R2-R3 (ids 1..4); R2 is two hops from R0
    # through R1 or R3, and the tie goes to R1 (id 2).
    g: nx.Graph[int] = nx.Graph([(1, 2), (1, 4), (2, 3), (3, 4)])
    tree = shortest_path_tree(g, 1)
    assert dict(tree.parent) == {2: 1, 4: 1, 3: 2}
    assert tree.children(1) == (2, 4)
    assert tree.depth(3) == 2


def test_excluded_and_disconnected_rovers_are_unreachable() -> None:
    g: nx.Graph[int] = nx.Graph([(1, 2), (2, 3), (4, 5)])
    tree = shortest_path_tree(g, 1, exclude={2})
    assert dict(tree.parent) == {}
    assert tree.unreachable == {3, 4, 5}
    assert shortest_path_tree(g, 9).unreachable == {1, 2, 3, 4, 5}


def test_a_rebuilt_tree_keeps_a_near_equal_parent_but_takes_a_much_shorter_path() -> None:
    g: nx.Graph[int] = nx.Graph()
    g.add_weighted_edges_from([(1, 2, 3.0), (1, 3, 3.1), (2, 4, 3.0), (3, 4, 3.0)])
    assert shortest_path_tree(g, 1).parent[4] == 2
    kept = shortest_path_tree(g, 1, keep={4: 3}, keep_tolerance=0.2)
    assert kept.parent[4] == 3
    assert kept.distance[4] == pytest.approx(6.1)
    g.edges[1, 3]["weight"] = 5.0  # via 3 is now 8 against 6: more than 20 % longer
    assert shortest_path_tree(g, 1, keep={4: 3}, keep_tolerance=0.2).parent[4] == 2


@settings(max_examples=40, deadline=None)
@given(g=graphs, seed=st.integers(min_value=0, max_value=2**32))
def test_kept_parents_never_make_a_loop(g: nx.Graph[int], seed: int) -> None:
    rng = random.Random(seed)
    root = min(g.nodes)
    keep = {v: rng.choice(sorted(g.adj[v])) for v in g.nodes if g.adj[v]}
    tree = shortest_path_tree(g, root, keep=keep, keep_tolerance=0.5)
    assert tree.members == nx.node_connected_component(g, root)
    for rover in tree.parent:
        r, steps = rover, 0
        while r != root and steps <= len(g):
            r, steps = tree.parent[r], steps + 1
        assert r == root, f"no way from {rover} to the root: a loop"
        assert g.has_edge(rover, tree.parent[rover])


@settings(max_examples=40, deadline=None)
@given(g=graphs, data=st.data())
def test_children_are_the_rovers_whose_parent_it_is(g: nx.Graph[int], data: st.DataObject) -> None:
    """The tree indexes its children once; the index says what a scan of `parent` says."""
    root = data.draw(st.sampled_from(sorted(g.nodes)))
    tree = shortest_path_tree(g, root)
    for rover in g.nodes:
        scan = tuple(sorted(c for c, p in tree.parent.items() if p == rover))
        assert tree.children(rover) == scan
    assert tree.children(max(g.nodes) + 1) == ()
    assert sum(len(tree.children(r)) for r in g.nodes) == len(tree.parent)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(min_value=2, max_value=200),
    seed=st.integers(min_value=0, max_value=2**32),
    data=st.data(),
)
def test_ties_go_to_the_lowest_id_parent(n: int, seed: int, data: st.DataObject) -> None:
    """Equal weights (the BFS tree) make many equally short paths: each rover's parent is the
    lowest id among its neighbours one hop nearer the root."""
    g = geometric_graph(n, seed, weighted=False)
    root = data.draw(st.sampled_from(sorted(g.nodes)))
    tree = shortest_path_tree(g, root)
    hops = nx.single_source_shortest_path_length(g, root)
    for rover, parent in tree.parent.items():
        nearer = [u for u in g.adj[rover] if hops[u] == hops[rover] - 1]
        assert parent == min(nearer)


@settings(max_examples=40, deadline=None)
@given(g=graphs, data=st.data())
def test_on_path_is_being_on_the_path_to_the_root(g: nx.Graph[int], data: st.DataObject) -> None:
    """`on_path(rover, start)`: rover is on start's path to the root, start included. The
    first questions climb from start, the later ones (once the climbs have taken as many steps
    as the tree has members) read the spans of one walk: both must say what the path says."""
    root = data.draw(st.sampled_from(sorted(g.nodes)))
    tree = shortest_path_tree(g, root)
    members = sorted(tree.members)
    stranger = max(g.nodes) + 1
    rng = random.Random(data.draw(st.integers(0, 2**32)))
    starts = members * 2
    rng.shuffle(starts)
    for start in starts:
        path = tree.path_to_root(start)
        for rover in {root, start, tree.parent.get(start, root), rng.choice(members), stranger}:
            assert tree.on_path(rover, start) == (rover in path), (rover, start)
    assert tree.on_path(root, root) and not tree.on_path(stranger, root)
    with pytest.raises(KeyError):
        tree.on_path(root, stranger)  # (start not a member: as path_to_root)
