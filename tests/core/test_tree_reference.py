"""The shortest-path tree equals its plain reference (tests/core/tree_reference.py) exactly:
the same parents, distances and unreachable rovers, bit for bit (in whatever order each finds
them), with ties, tiny, missing, NaN and infinite weights, excluded rovers and the `keep`
rule."""

from __future__ import annotations

import math
import random

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.tree import MIN_WEIGHT, Tree, edge_arrays, shortest_path_tree, tree_of_edges
from tests.core import tree_reference

WEIGHTS = ("range", "equal", "ticks", "tiny", "int", "missing", "nan", "inf")


def random_graph(n: int, seed: int, kind: str) -> nx.Graph[int]:
    """A random geometric graph on 1..n whose weights are of one kind: ranges, all equal,
    rounded to a coarse tick (many ties), some below MIN_WEIGHT, ints, some missing, some NaN
    (Dijkstra reads NaN as MIN_WEIGHT, a path's length with `keep` as NaN), or some infinite
    (no edge)."""
    rng = random.Random(seed)
    radius = 1.8 / math.sqrt(n)
    pos = {i: (rng.random(), rng.random()) for i in rng.sample(range(1, n + 1), n)}
    g: nx.Graph[int] = nx.Graph()
    g.add_nodes_from(pos)
    for a in pos:
        for b in pos:
            d = math.dist(pos[a], pos[b])
            if a < b and d <= radius:
                if kind == "missing" and rng.random() < 0.5:
                    g.add_edge(a, b)
                    continue
                w: float = {
                    "range": d,
                    "equal": 1.0,
                    "ticks": round(d * 10.0) / 10.0,
                    "tiny": d if rng.random() < 0.7 else MIN_WEIGHT * rng.random(),
                    "int": float(rng.randint(1, 3)),
                    "missing": d,
                    "nan": d if rng.random() < 0.8 else math.nan,
                    "inf": d if rng.random() < 0.8 else math.inf,
                }[kind]
                g.add_edge(a, b, weight=int(w) if kind == "int" else w)
    return g


def same(a: Tree, b: Tree) -> None:
    assert a.root == b.root
    assert sorted(a.parent.items()) == sorted(b.parent.items())
    assert sorted((k, repr(v)) for k, v in a.distance.items()) == sorted(
        (k, repr(v)) for k, v in b.distance.items()
    )
    assert a.unreachable == b.unreachable
    assert a.members == b.members
    for rover in list(a.members)[:20]:
        assert a.children(rover) == b.children(rover)


def equal_but_other(g: nx.Graph[int], tree: Tree) -> dict[int, int]:
    """Each rover's highest-id neighbour nearer the root with a path as short within rounding
    (equal sums of ticks, added in another order): where `keep` meets its tie slack."""
    dist = tree.distance
    out = {}
    for v in dist:
        ties = [
            u
            for u, d in g.adj[v].items()
            if u in dist
            and dist[u] < dist[v]
            and abs(dist[u] + max(float(d.get("weight", 1.0)), MIN_WEIGHT) - dist[v])
            <= 1e-9 * dist[v]
        ]
        if ties:
            out[v] = max(ties)
    return out


@settings(max_examples=150, deadline=None)
@given(
    n=st.integers(1, 120),
    seed=st.integers(0, 2**32 - 1),
    kind=st.sampled_from(WEIGHTS),
    data=st.data(),
)
def test_the_tree_equals_the_plain_reference(
    n: int, seed: int, kind: str, data: st.DataObject
) -> None:
    g = random_graph(n, seed, kind)
    rng = random.Random(seed + 1)
    nodes = sorted(g.nodes)
    root = data.draw(st.sampled_from([*nodes, n + 1]))  # the root may be absent from G
    exclude = {r for r in nodes if rng.random() < data.draw(st.sampled_from([0.0, 0.05, 0.3]))}
    tolerance = data.draw(st.sampled_from([0.0, 0.2, 0.5, 3.0]))
    keeps: list[dict[int, int] | None] = [None, {}]
    # the previous tree's parents, after the weights changed a little
    before = tree_reference.shortest_path_tree(g, root, exclude=exclude)
    keeps.append(dict(before.parent))
    # any neighbour, or any rover at all (not a neighbour)
    keeps.append({v: rng.choice(sorted(g.adj[v])) for v in nodes if g.adj[v]})
    keeps.append({v: rng.choice([*nodes, n + 2]) for v in nodes})
    for _, _, d in g.edges(data=True):
        if "weight" in d and rng.random() < 0.2:
            d["weight"] = d["weight"] * (1.0 + rng.uniform(-0.3, 0.3))
    keeps.append(equal_but_other(g, tree_reference.shortest_path_tree(g, root, exclude)))
    for keep in keeps:
        fast = shortest_path_tree(g, root, exclude, keep, tolerance)
        plain = tree_reference.shortest_path_tree(g, root, exclude, keep, tolerance)
        same(fast, plain)


def test_ties_far_out_go_only_to_rovers_found_first() -> None:
    """Past 1000 (units of weight) a MIN_WEIGHT edge is within a tie: two rovers as far from
    the root, joined by one, tie each other. Only the one Dijkstra finds first (the lower id)
    may be the other's parent, or the two would be each other's."""
    g: nx.Graph[int] = nx.Graph()
    g.add_edge(9, 1, weight=1e6)
    g.add_edge(9, 2, weight=1e6)
    g.add_edge(1, 2, weight=MIN_WEIGHT / 10)
    tree = shortest_path_tree(g, 9)
    assert dict(tree.parent) == {1: 9, 2: 1}
    same(tree, tree_reference.shortest_path_tree(g, 9))


def test_a_rover_as_far_as_its_parent_by_rounding_still_has_it() -> None:
    """So far out that a MIN_WEIGHT edge adds nothing (1e12 + 1e-6 is 1e12), rover 2 is as far
    as rover 3, through which alone it is reached: 3 is its parent, though 2 has the lower id."""
    g: nx.Graph[int] = nx.Graph()
    g.add_edge(1, 3, weight=1e12)
    g.add_edge(3, 2, weight=MIN_WEIGHT)
    tree = shortest_path_tree(g, 1)
    assert dict(tree.parent) == {3: 1, 2: 3}
    assert tree.distance[2] == tree.distance[3] == 1e12
    same(tree, tree_reference.shortest_path_tree(g, 1))
    # and walked along the parents (a kept parent makes 5's path longer than the shortest),
    # where 2 comes before its parent in order of distance
    g.add_edge(1, 5, weight=1.0)
    g.add_edge(1, 6, weight=0.5)
    g.add_edge(6, 5, weight=0.6)
    tree = shortest_path_tree(g, 1, keep={5: 6}, keep_tolerance=0.2)
    assert dict(tree.parent) == {3: 1, 2: 3, 6: 1, 5: 6}
    assert tree.distance[2] == 1e12 and tree.distance[5] == 0.5 + 0.6
    same(tree, tree_reference.shortest_path_tree(g, 1, keep={5: 6}, keep_tolerance=0.2))


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(1, 60),
    seed=st.integers(0, 2**32 - 1),
    kind=st.sampled_from(WEIGHTS),
    shift=st.sampled_from([2**40, -(2**40), -30]),
)
def test_ids_too_big_for_a_table_make_the_same_tree(
    n: int, seed: int, kind: str, shift: int
) -> None:
    """Rover ids past the table's (or below 0) are looked up by bisection: the tree is the
    reference's, as with small ids."""
    g = nx.relabel_nodes(random_graph(n, seed, kind), lambda r: r + shift)
    nodes = sorted(g.nodes)
    absent = nodes[-1] + 1
    keep = {v: min(g.adj[v]) for v in nodes if g.adj[v]}
    keep.update({absent: nodes[0], nodes[0]: absent})  # ids not in G: never kept
    for root in (nodes[seed % len(nodes)], absent):
        for k in (None, keep):
            same(
                shortest_path_tree(g, root, {nodes[-1]}, k, 0.2),
                tree_reference.shortest_path_tree(g, root, {nodes[-1]}, k, 0.2),
            )


def test_an_edge_to_a_rover_not_in_g_is_no_edge() -> None:
    """Edges given with an end that is not among the rovers are left out: the tree is the
    one without them."""
    g = random_graph(40, 7, "range")
    nodes, a, b, w = edge_arrays(g)
    stray = np.array([1, 41, 99], dtype=np.int64)  # (41 and 99 are not rovers of G)
    with_stray = tree_of_edges(
        nodes,
        np.concatenate([a, stray]),
        np.concatenate([b, [41, 2, 3]]),
        np.concatenate([w, [0.01, 0.01, 0.01]]),
        1,
    )
    same(with_stray, tree_of_edges(nodes, a, b, w, 1))


@pytest.mark.parametrize("root", [1, 17])
def test_edges_given_either_way_round_make_the_same_tree(root: int) -> None:
    """An edge is (a, b) or (b, a) alike: with every edge turned round (so that the lowest
    id, index 0, is now a second end), the tree is the same."""
    g = random_graph(40, 3, "range")
    nodes, a, b, w = edge_arrays(g)
    assert (a == 1).any() and not (b == 1).any()  # (as G gives them: 1 first)
    same(tree_of_edges(nodes, b, a, w, root), tree_of_edges(nodes, a, b, w, root))
    assert 1 in tree_of_edges(nodes, b, a, w, root).members
