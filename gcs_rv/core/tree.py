"""The shortest-path tree T of G rooted at the leader D (Algorithm 1, line 3).

Dijkstra on the edge weights (so BFS when they are all equal), with ties between equally short
paths broken by the lowest system id of the parent: the tree depends only on the graph, never on
the order in which nodes or edges were inserted. Rovers that G does not connect to D are
reported as unreachable; the hierarchy never drives them.

Rebuilt while the rovers move, a tree of exact shortest paths flips between near-equal parents
as the ranges change, and every flip releases a parent that was waiting: it drives off, away
from the child that depended on it. So a rebuild may be told the previous parents (`keep`): a
rover keeps its previous parent while that is still a neighbour whose path is within
`keep_tolerance` (relative) of the shortest, and strictly nearer the root (so no loop can form).
Without `keep` the tree is the exact shortest-path tree.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np
import numpy.typing as npt
from scipy.sparse import csr_array
from scipy.sparse.csgraph import dijkstra

from gcs_rv.core.model import RoverId

# Weights below this are treated as this: keeps Dijkstra's pop order strict, so a tie can only
# be resolved before a node is final.
MIN_WEIGHT = 1e-6
_TIE_REL = 1e-9
I64 = npt.NDArray[np.int64]
F64 = npt.NDArray[np.float64]
_TABLE_MAX = 1 << 20  # rover ids below this are looked up in a table, others by bisection


@dataclass(frozen=True, slots=True)
class Tree:
    """A tree is a value: `parent` and `distance` are not changed after it is built (its
    members and children are indexed once, so that asking them is O(1) per rover)."""

    root: RoverId
    parent: Mapping[RoverId, RoverId]  # every reachable rover except the root
    distance: Mapping[RoverId, float]  # shortest-path length to the root, root included
    unreachable: frozenset[RoverId]
    _members: frozenset[RoverId] = field(init=False, repr=False, compare=False)
    # each parent's children, sorted, built on first use (the tree is rebuilt on most ticks
    # while rovers move, and only the display before a start asks for them)
    _children: dict[RoverId, tuple[RoverId, ...]] | None = field(
        init=False, repr=False, compare=False, default=None
    )
    # each member's (entry, exit) in a depth-first walk from the root, built once the climbs
    # of `on_path` have taken as many steps as there are members
    _spans: dict[RoverId, tuple[int, int]] | None = field(
        init=False, repr=False, compare=False, default=None
    )
    _climbed: int = field(init=False, repr=False, compare=False, default=0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_members", frozenset(self.distance))

    def children(self, rover: RoverId) -> tuple[RoverId, ...]:
        children = self._children
        if children is None:
            kids: dict[RoverId, list[RoverId]] = {}
            for c, p in self.parent.items():
                kids.setdefault(p, []).append(c)
            children = {p: tuple(sorted(cs)) for p, cs in kids.items()}
            object.__setattr__(self, "_children", children)
        return children.get(rover, ())

    def path_to_root(self, rover: RoverId) -> list[RoverId]:
        path = [rover]
        while path[-1] != self.root:
            path.append(self.parent[path[-1]])
        return path

    def on_path(self, rover: RoverId, start: RoverId) -> bool:
        """`rover in self.path_to_root(start)` (start itself included). KeyError if start is
        not a member, as path_to_root.

        A replan asks this of about one rover of a rebuilt tree (at 1000 rovers: 1.1 times a
        replan, some 30 steps up each), so it climbs from start; once the climbs on this tree
        have taken as many steps as it has members, a depth-first walk numbers the members
        and each answer is O(1): rover is on start's path when start's span lies within
        rover's."""
        if start == self.root:
            return rover == start
        spans = self._spans
        if spans is None:
            if start not in self._members:
                raise KeyError(start)
            budget = len(self._members) - self._climbed
            parent, root, node, steps = self.parent, self.root, start, 0
            while steps < budget:
                if node in (rover, root):
                    object.__setattr__(self, "_climbed", self._climbed + steps)
                    return node == rover
                node = parent[node]
                steps += 1
            spans = self._walk()
        enter, leave = spans[start]
        span = spans.get(rover)
        return span is not None and span[0] <= enter and leave <= span[1]

    def _walk(self) -> dict[RoverId, tuple[int, int]]:
        spans: dict[RoverId, tuple[int, int]] = {}
        if self.root in self._members:
            clock = 0
            enter = {self.root: 0}
            stack = [(self.root, iter(self.children(self.root)))]
            while stack:
                rover, kids = stack[-1]
                kid = next(kids, None)
                clock += 1
                if kid is None:
                    stack.pop()
                    spans[rover] = (enter[rover], clock)
                else:
                    enter[kid] = clock
                    stack.append((kid, iter(self.children(kid))))
        object.__setattr__(self, "_spans", spans)
        return spans

    def depth(self, rover: RoverId) -> int:
        return len(self.path_to_root(rover)) - 1

    @property
    def members(self) -> frozenset[RoverId]:
        return self._members


def shortest_path_tree(
    graph: nx.Graph[RoverId],
    root: RoverId,
    exclude: Iterable[RoverId] = (),
    keep: Mapping[RoverId, RoverId] | None = None,
    keep_tolerance: float = 0.0,
) -> Tree:
    """T rooted at `root` over `graph` without the rovers in `exclude`.

    If the root itself is excluded or absent, every rover is unreachable. (`tree_of_edges` of
    the graph's edges; tests/core/tree_reference.py is the same tree written plainly, which
    tests/core/test_tree_reference.py holds it equal to.)
    """
    return tree_of_edges(*edge_arrays(graph), root, exclude, keep, keep_tolerance)


def edge_arrays(graph: nx.Graph[RoverId]) -> tuple[I64, I64, I64, F64]:
    """G as `tree_of_edges` takes it: its rovers, and each edge once as (a, b, weight), the
    weight as G holds it (1 where it has none). A rover's loop to itself is left out: no path
    takes it."""
    adj = _adjacency(graph)
    a: list[RoverId] = []
    b: list[RoverId] = []
    w: list[float] = []
    for u, nbrs in adj.items():
        for v, data in nbrs.items():
            if u < v:
                a.append(u)
                b.append(v)
                w.append(float(data.get("weight", 1.0)))
    nodes = np.fromiter(adj, np.int64, len(adj))
    return nodes, np.array(a, np.int64), np.array(b, np.int64), np.array(w, np.float64)


def tree_of_edges(
    nodes: I64,
    a: I64,
    b: I64,
    weight: F64,
    root: RoverId,
    exclude: Iterable[RoverId] = (),
    keep: Mapping[RoverId, RoverId] | None = None,
    keep_tolerance: float = 0.0,
) -> Tree:
    """T rooted at `root` over the graph of rovers `nodes` (distinct) and edges (a[i], b[i])
    of `weight[i]` (each edge once; one with an end not among `nodes` is left out), without
    the rovers in `exclude`.

    - A path's length adds max(w, MIN_WEIGHT) of its edges (a NaN weight counts as
      MIN_WEIGHT); an infinite weight is no edge.
    - A rover's parent is the lowest id among its neighbours that come before it (nearer the
      root, or as near with a lower id) whose path through them is the shortest within
      `_TIE_REL` (relative): Dijkstra's choice, with ties to the lowest id.
    - With `keep`, a rover keeps its previous parent u while u is still a neighbour, strictly
      nearer the root (by more than a tie), and the path through it within `keep_tolerance`
      of the shortest.
    - `distance` is each rover's path length along its parents (with `keep`, a NaN weight
      counts as NaN there).

    Why this exists: the tree is rebuilt on most ticks while rovers move, and Dijkstra in
    Python over networkx's dicts was the largest single piece of a 1000-rover tick (1.9 ms of
    it); here scipy's Dijkstra finds the lengths, and the rest is array operations.
    """
    excluded = set(exclude)
    ids = np.sort(nodes)  # rover ids[k] is index k: the indices' order is the ids'
    n = len(ids)
    index_of = _indexer(ids)
    at = int(index_of(np.array([root], np.int64))[0]) if n else -1
    if at < 0 or root in excluded:
        gone = frozenset(r for r in nodes.tolist() if r not in excluded)
        return Tree(root=root, parent={}, distance={}, unreachable=gone)
    out = np.isin(ids, np.fromiter(excluded, np.int64, len(excluded))) if excluded else None
    ia, ib = index_of(a), index_of(b)
    w = np.asarray(weight, dtype=np.float64)
    w_min = np.where(w > MIN_WEIGHT, w, MIN_WEIGHT)  # (NaN > MIN_WEIGHT is False)
    # (an edge with an end not among `nodes`, index -1, is no edge)
    live = (w_min < math.inf) & (ia != ib) & (ia >= 0) & (ib >= 0)
    if out is not None:
        live &= ~out[ia] & ~out[ib]
    if not live.all():
        ia, ib, w, w_min = ia[live], ib[live], w[live], w_min[live]
    m = len(ia)
    src, dst = np.concatenate([ia, ib]), np.concatenate([ib, ia])  # each edge both ways
    w2 = np.concatenate([w_min, w_min])
    dist, pred = dijkstra(
        csr_array((w2, (src, dst)), shape=(n, n)),
        directed=True,
        indices=at,
        return_predecessors=True,
    )
    reached = dist < math.inf
    d_src, d_dst = dist[src], dist[dst]
    ties = np.flatnonzero(
        (d_dst < math.inf)
        & (d_src + w2 <= d_dst + _TIE_REL * d_dst)
        & ((d_src < d_dst) | ((d_src == d_dst) & (src < dst)))
    )
    # each rover's lowest-id tie, and its edge: the least of src * ways + the way's number
    ways = max(2 * m, 1)
    code = np.full(n, n * ways, dtype=np.int64)
    np.minimum.at(code, dst[ties], src[ties] * ways + ties)
    parent, way = np.divmod(code, ways)
    parent[at] = -1
    # (none, unless so far out that a MIN_WEIGHT edge adds nothing: scipy's predecessor is
    # among the ties, as near as its rover, which then may come first in order of distance)
    lost = np.flatnonzero(reached & (parent == n))
    for v in lost.tolist():
        parent[v] = pred[v]
        way[v] = np.flatnonzero((src == pred[v]) & (dst == v))[0]
    edge = way % max(m, 1)  # (way i and i + m are one edge)
    if keep:
        _keep(ids, index_of, dist, parent, edge, ia, ib, w, keep, 1.0 + keep_tolerance)
    members = np.flatnonzero(reached)
    members = members[np.lexsort((members, dist[members]))]  # parents before their children
    kids = members[1:]  # (the root is first: its distance is 0, every other's more)
    up, path_edge = parent[kids], edge[kids]
    path_w = np.maximum(w[path_edge], MIN_WEIGHT) if keep else w_min[path_edge]
    lengths = dist[kids]
    if not np.array_equal(dist[up] + path_w, lengths):  # a tie or a kept parent: walk them
        lengths = _path_lengths(at, kids, up, path_w, n, ordered=not len(lost))
    rovers = ids[kids].tolist()
    distance = {root: 0.0}
    distance.update(zip(rovers, lengths.tolist(), strict=True))
    return Tree(
        root=root,
        parent=dict(zip(rovers, ids[up].tolist(), strict=True)),
        distance=distance,
        unreachable=frozenset(ids[~reached if out is None else ~reached & ~out].tolist()),
    )


def _indexer(ids: I64) -> Callable[[I64], I64]:
    """Rover ids (sorted, distinct) -> their indices in `ids`, -1 for any other: by a table
    while the ids are small (system ids), else by bisection."""
    n = len(ids)
    if n and ids[0] >= 0 and ids[-1] < _TABLE_MAX:
        table = np.full(int(ids[-1]) + 2, -1, dtype=np.int64)  # (the last: any id past)
        table[ids] = np.arange(n)
        top = len(table) - 1

        def by_table(x: I64) -> I64:
            return table[np.clip(x, -1, top)]

        return by_table

    def by_bisection(x: I64) -> I64:
        at = np.minimum(np.searchsorted(ids, x), max(n - 1, 0))
        return np.where((ids[at] == x) if n else np.zeros(len(x), np.bool_), at, -1)

    return by_bisection


def _keep(
    ids: I64,
    index_of: Callable[[I64], I64],
    dist: F64,
    parent: I64,
    edge: I64,
    ia: I64,
    ib: I64,
    w: F64,
    keep: Mapping[RoverId, RoverId],
    slack: float,
) -> None:
    """A rover v keeps its previous parent u while u is still a neighbour, strictly nearer
    the root (by more than a tie), and the path through it within `slack` times the shortest
    (in `parent` and its `edge`, by index; edge i is (ia[i], ib[i]) of weight w[i])."""
    v = index_of(np.fromiter(keep.keys(), np.int64, len(keep)))
    u = index_of(np.fromiter(keep.values(), np.int64, len(keep)))
    asked = (v >= 0) & (u >= 0)  # (the root is never nearer than itself: never kept)
    v, u = v[asked], u[asked]
    v, u = v[parent[v] != u], u[parent[v] != u]  # (most keep the parent chosen again)
    d_u, d_v = dist[u], dist[v]
    nearer = d_u + _TIE_REL * d_v < d_v  # (by more than a tie; an unreached one: never)
    v, u = v[nearer], u[nearer]
    if not len(v):
        return  # (so there is an edge: with none, only the root is reached)
    # the edge of each pair (u, v), if any: its key looked up among the edges' keys, sorted
    n = len(ids)
    keys = np.minimum(ia, ib) * n + np.maximum(ia, ib)
    want = np.minimum(u, v) * n + np.maximum(u, v)
    by_key = np.argsort(keys)
    e = by_key[np.minimum(np.searchsorted(keys, want, sorter=by_key), len(keys) - 1)]
    found = keys[e] == want
    v, u, e = v[found], u[found], e[found]
    weight = np.maximum(w[e], MIN_WEIGHT)  # (NaN stays NaN: never kept)
    kept = dist[u] + weight <= dist[v] * slack + _TIE_REL
    parent[v[kept]] = u[kept]
    edge[v[kept]] = e[kept]


def _path_lengths(root: int, kids: I64, up: I64, weight: F64, n: int, ordered: bool) -> F64:
    """Each of `kids`' path length along its parent `up` to `root`, each the sum of its
    parent's and `weight` (its edge's). If `ordered`, every parent comes before its kids;
    else a parent that does not has its chain walked first."""
    rows = zip(kids.tolist(), up.tolist(), weight.tolist(), strict=True)
    length: list[float | None] = [None] * n
    length[root] = 0.0
    if ordered:
        for v, u, w in rows:
            length[v] = length[u] + w
    else:
        parent, edge_w = [-1] * n, [0.0] * n
        for v, u, w in rows:
            parent[v], edge_w[v] = u, w
        for v in kids.tolist():
            chain, u = [v], parent[v]
            while (d := length[u]) is None:
                chain.append(u)
                u = parent[u]
            for x in reversed(chain):
                d = length[x] = d + edge_w[x]
    return np.array([length[v] for v in kids.tolist()], dtype=np.float64)


Adjacency = dict[RoverId, dict[RoverId, dict[str, Any]]]


def _adjacency(graph: nx.Graph[RoverId]) -> Adjacency:
    """The plain dicts behind `graph.adj` (networkx's own algorithms read them so), to be read
    only: `graph.adj[u]` builds a view per node and iterates through it in Python."""
    return graph._adj  # type: ignore[attr-defined,no-any-return]
