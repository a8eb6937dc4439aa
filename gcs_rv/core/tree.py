"""The shortest-path tree T of G rooted at the leader D (Algorithm 1, line 3).

Dijkstra on the edge weights (so BFS when they are all equal), with ties between equally short
paths broken by the lowest system id of the parent: the tree depends only on the graph, never on
the order in which nodes or edges were inserted. Rovers that G does not connect to D are
reported as unreachable; the hierarchy never drives them.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import networkx as nx

from gcs_rv.core.model import RoverId

# Weights below this are treated as this: keeps Dijkstra's pop order strict, so a tie can only
# be resolved before a node is final.
MIN_WEIGHT = 1e-6
_TIE_REL = 1e-9


@dataclass(frozen=True, slots=True)
class Tree:
    root: RoverId
    parent: Mapping[RoverId, RoverId]  # every reachable rover except the root
    distance: Mapping[RoverId, float]  # shortest-path length to the root, root included
    unreachable: frozenset[RoverId]

    def children(self, rover: RoverId) -> tuple[RoverId, ...]:
        return tuple(sorted(c for c, p in self.parent.items() if p == rover))

    def path_to_root(self, rover: RoverId) -> list[RoverId]:
        path = [rover]
        while path[-1] != self.root:
            path.append(self.parent[path[-1]])
        return path

    def depth(self, rover: RoverId) -> int:
        return len(self.path_to_root(rover)) - 1

    @property
    def members(self) -> frozenset[RoverId]:
        return frozenset(self.distance)


def shortest_path_tree(
    graph: nx.Graph[RoverId], root: RoverId, exclude: Iterable[RoverId] = ()
) -> Tree:
    """T rooted at `root` over `graph` without the rovers in `exclude`.

    If the root itself is excluded or absent, every rover is unreachable.
    """
    excluded = set(exclude)
    nodes = {n for n in graph.nodes if n not in excluded}
    if root not in nodes:
        return Tree(root=root, parent={}, distance={}, unreachable=frozenset(nodes))
    dist: dict[RoverId, float] = {root: 0.0}
    parent: dict[RoverId, RoverId] = {}
    done: set[RoverId] = set()
    heap: list[tuple[float, RoverId]] = [(0.0, root)]
    while heap:
        d_u, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        for v, attrs in graph.adj[u].items():
            if v in excluded or v in done:
                continue
            d_v = d_u + max(float(attrs.get("weight", 1.0)), MIN_WEIGHT)
            best = dist.get(v)
            if best is None or d_v < best - _TIE_REL * best:
                dist[v], parent[v] = d_v, u
                heapq.heappush(heap, (d_v, v))
            elif d_v <= best + _TIE_REL * best and u < parent[v]:
                parent[v] = u
    return Tree(root=root, parent=parent, distance=dist, unreachable=frozenset(nodes - set(dist)))
