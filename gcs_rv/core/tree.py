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

import heapq
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import networkx as nx

from gcs_rv.core.model import RoverId

# Weights below this are treated as this: keeps Dijkstra's pop order strict, so a tie can only
# be resolved before a node is final.
MIN_WEIGHT = 1e-6
_TIE_REL = 1e-9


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

    If the root itself is excluded or absent, every rover is unreachable. (Built for every
    change of G: it reads networkx's plain dicts, and tests/core/tree_reference.py is the same
    tree written plainly, which tests/core/test_tree_reference.py holds it equal to.)
    """
    excluded = set(exclude)
    adj = _adjacency(graph)
    if root not in adj or root in excluded:
        nodes = frozenset(n for n in adj if n not in excluded)
        return Tree(root=root, parent={}, distance={}, unreachable=nodes)
    dist, parent, weight, nan = _dijkstra(adj, root, excluded)
    if keep:
        _keep(adj, root, dist, parent, weight, keep, 1.0 + keep_tolerance)
        dist = _path_lengths(root, parent, _edge_weights(adj, parent) if nan else weight)
    return Tree(
        root=root, parent=parent, distance=dist, unreachable=_unreached(adj, dist, excluded)
    )


def _unreached(
    adj: Adjacency, dist: Mapping[RoverId, float], excluded: set[RoverId]
) -> frozenset[RoverId]:
    """G's rovers neither reached nor excluded (none, when the counts say so: dist holds only
    rovers of G that are not excluded)."""
    if len(dist) == len(adj) - sum(1 for n in excluded if n in adj):
        return frozenset()
    return frozenset(n for n in adj if n not in dist and n not in excluded)


Adjacency = dict[RoverId, dict[RoverId, dict[str, Any]]]


def _adjacency(graph: nx.Graph[RoverId]) -> Adjacency:
    """The plain dicts behind `graph.adj` (networkx's own algorithms read them so), to be read
    only: `graph.adj[u]` builds a view per node and iterates through it in Python."""
    return graph._adj  # type: ignore[attr-defined,no-any-return]


def _dijkstra(
    adj: Adjacency, root: RoverId, excluded: set[RoverId]
) -> tuple[dict[RoverId, float], dict[RoverId, RoverId], dict[RoverId, float], bool]:
    """Distances and parents, each rover's weight to its parent as `_path_lengths` adds it
    (max(w, MIN_WEIGHT)), and whether a NaN weight was read: it counts as MIN_WEIGHT here,
    but as NaN along a path, so then those weights are not the ones to add."""
    dist: dict[RoverId, float] = {root: 0.0}
    parent: dict[RoverId, RoverId] = {}
    weight: dict[RoverId, float] = {}
    closed = set(excluded)  # done, or never to be reached
    heap: list[tuple[float, RoverId]] = [(0.0, root)]
    pop, push, get, close = heapq.heappop, heapq.heappush, dist.get, closed.add
    nan = False
    while heap:
        d_u, u = pop(heap)
        if u in closed:
            continue
        close(u)
        for v, data in adj[u].items():
            if v in closed:
                continue
            w = data.get("weight", 1.0)  # (a NaN weight counts as MIN_WEIGHT here)
            if not w > MIN_WEIGHT:
                nan = nan or w != w
                w = MIN_WEIGHT
            d_v = d_u + w
            best = get(v)
            if best is None or d_v < best - _TIE_REL * best:
                dist[v] = d_v
                parent[v] = u
                weight[v] = w
                push(heap, (d_v, v))
            elif u < parent[v] and d_v <= best + _TIE_REL * best:
                parent[v] = u
                weight[v] = w
    return dist, parent, weight, nan


def _keep(
    adj: Adjacency,
    root: RoverId,
    dist: Mapping[RoverId, float],
    parent: dict[RoverId, RoverId],
    weight: dict[RoverId, float],
    keep: Mapping[RoverId, RoverId],
    slack: float,
) -> None:
    """A rover keeps its previous parent u while u is still a neighbour, strictly nearer the
    root, and the path through it within `slack` times the shortest."""
    get, now = dist.get, parent.get
    for v, u in keep.items():
        if now(v) == u:
            continue  # (kept already: Dijkstra chose it again)
        d_u, d_v = get(u), get(v)
        if v == root or d_u is None or d_v is None or not d_u < d_v:
            continue
        data = adj[u].get(v)
        if data is None:
            continue
        w = max(data.get("weight", 1.0), MIN_WEIGHT)  # (and as NaN here: never kept)
        if d_u + w <= d_v * slack + _TIE_REL:
            parent[v] = u
            weight[v] = w


def _path_lengths(
    root: RoverId, parent: Mapping[RoverId, RoverId], weight: Mapping[RoverId, float]
) -> dict[RoverId, float]:
    """Length of each rover's path to the root along `parent` (parents are nearer the root),
    in the order of `parent`, each the sum of its parent's and `weight` (its edge's)."""
    dist: dict[RoverId, float] = {root: 0.0}
    for v in parent:
        if v in dist:
            continue
        chain = []
        while v not in dist:
            chain.append(v)
            v = parent[v]
        d = dist[v]
        for w in reversed(chain):
            d = dist[w] = d + weight[w]
    return dist


def _edge_weights(adj: Adjacency, parent: Mapping[RoverId, RoverId]) -> dict[RoverId, float]:
    """Each rover's weight to its parent as G holds it, max(w, MIN_WEIGHT) (NaN stays NaN)."""
    return {v: max(float(adj[u][v].get("weight", 1.0)), MIN_WEIGHT) for v, u in parent.items()}
