"""The shortest-path tree as it was first written (gcs_rv/core/tree.py before it was made
faster): Dijkstra over networkx's adjacency, then the `keep` rule, then each path's length
walked along the parents. tests/core/test_tree_reference.py holds the fast one equal to it.

Three rules changed when the fast tree came to be made by scipy's Dijkstra (the order it
finds rovers in is not this one's, and within `_TIE_REL` its lengths may differ in the last
bit): `distance` is always the length walked along the parents (before, without `keep` it was
Dijkstra's own); a kept parent is nearer the root by more than a tie (before, by anything);
and an edge of infinite weight is no edge (before, it reached a rover at an infinite
distance).

Kept plain on purpose: do not optimise it.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Mapping
from typing import Any

import networkx as nx

from gcs_rv.core.model import RoverId
from gcs_rv.core.tree import _TIE_REL, MIN_WEIGHT, Tree


def shortest_path_tree(
    graph: nx.Graph[RoverId],
    root: RoverId,
    exclude: Iterable[RoverId] = (),
    keep: Mapping[RoverId, RoverId] | None = None,
    keep_tolerance: float = 0.0,
) -> Tree:
    """T rooted at `root` over `graph` without the rovers in `exclude`.

    If the root itself is excluded or absent, every rover is unreachable.
    """
    excluded = set(exclude)
    nodes = {n for n in graph.nodes if n not in excluded}
    if root not in nodes:
        return Tree(root=root, parent={}, distance={}, unreachable=frozenset(nodes))
    dist, parent = _dijkstra(graph, root, excluded)
    if keep:
        for v, u in keep.items():
            if v == root or u not in dist or v not in dist or not _edge(graph, u, v):
                continue
            via = dist[u] + _weight(graph, u, v)
            nearer = dist[u] + _TIE_REL * dist[v] < dist[v]  # (by more than a tie)
            if nearer and via <= dist[v] * (1.0 + keep_tolerance) + _TIE_REL:
                parent[v] = u
    dist = _path_lengths(graph, root, parent, nan_as_min=not keep)
    return Tree(root=root, parent=parent, distance=dist, unreachable=frozenset(nodes - set(dist)))


def _weight(graph: nx.Graph[RoverId], u: RoverId, v: RoverId) -> float:
    return max(float(_adjacency(graph)[u][v].get("weight", 1.0)), MIN_WEIGHT)


def _edge(graph: nx.Graph[RoverId], u: RoverId, v: RoverId) -> bool:
    """An edge of G that a path may take: not of infinite weight."""
    return graph.has_edge(u, v) and _weight(graph, u, v) != math.inf


def _adjacency(graph: nx.Graph[RoverId]) -> dict[RoverId, dict[RoverId, dict[str, Any]]]:
    """The plain dicts behind `graph.adj` (networkx's own algorithms read them so), to be read
    only: `graph.adj[u]` builds a view per node and iterates through it in Python."""
    return graph._adj  # type: ignore[attr-defined,no-any-return]


def _dijkstra(
    graph: nx.Graph[RoverId], root: RoverId, excluded: set[RoverId]
) -> tuple[dict[RoverId, float], dict[RoverId, RoverId]]:
    dist: dict[RoverId, float] = {root: 0.0}
    parent: dict[RoverId, RoverId] = {}
    done: set[RoverId] = set()
    heap: list[tuple[float, RoverId]] = [(0.0, root)]
    adj = _adjacency(graph)
    while heap:
        d_u, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        for v, data in adj[u].items():
            if v in excluded or v in done:
                continue
            w = float(data.get("weight", 1.0))  # _weight, inlined: this runs for every edge
            if w == math.inf:
                continue  # no edge
            d_v = d_u + (w if w > MIN_WEIGHT else MIN_WEIGHT)
            best = dist.get(v)
            if best is None or d_v < best - _TIE_REL * best:
                dist[v], parent[v] = d_v, u
                heapq.heappush(heap, (d_v, v))
            elif d_v <= best + _TIE_REL * best and u < parent[v]:
                parent[v] = u
    return dist, parent


def _path_lengths(
    graph: nx.Graph[RoverId], root: RoverId, parent: Mapping[RoverId, RoverId], nan_as_min: bool
) -> dict[RoverId, float]:
    """Length of each rover's path to the root along `parent` (parents are nearer the root),
    a NaN weight counted as MIN_WEIGHT if `nan_as_min` (as Dijkstra counts it), else as NaN."""
    dist: dict[RoverId, float] = {root: 0.0}

    def weight(u: RoverId, v: RoverId) -> float:
        w = _weight(graph, u, v)
        return MIN_WEIGHT if nan_as_min and w != w else w

    def length(v: RoverId) -> float:
        chain = []
        while v not in dist:
            chain.append(v)
            v = parent[v]
        for w in reversed(chain):
            dist[w] = dist[parent[w]] + weight(parent[w], w)
        return dist[chain[0]] if chain else dist[v]

    for v in parent:
        length(v)
    return dist
