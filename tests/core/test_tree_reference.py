"""The shortest-path tree equals its plain reference (tests/core/tree_reference.py) exactly:
the same parents, distances and unreachable rovers, bit for bit and in the same order, with
ties, tiny, missing and NaN weights, excluded rovers and the `keep` rule."""

from __future__ import annotations

import math
import random

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.tree import MIN_WEIGHT, Tree, shortest_path_tree
from tests.core import tree_reference

WEIGHTS = ("range", "equal", "ticks", "tiny", "int", "missing", "nan")


def random_graph(n: int, seed: int, kind: str) -> nx.Graph[int]:
    """A random geometric graph on 1..n whose weights are of one kind: ranges, all equal,
    rounded to a coarse tick (many ties), some below MIN_WEIGHT, ints, some missing, or some NaN
    (Dijkstra reads NaN as MIN_WEIGHT, a path's length as NaN)."""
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
                }[kind]
                g.add_edge(a, b, weight=int(w) if kind == "int" else w)
    return g


def same(a: Tree, b: Tree) -> None:
    assert a.root == b.root
    assert [(k, v) for k, v in a.parent.items()] == [(k, v) for k, v in b.parent.items()]
    assert [(k, repr(v)) for k, v in a.distance.items()] == [
        (k, repr(v)) for k, v in b.distance.items()
    ]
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
