"""Who leads when the leader is gone: the rule `gcs-rv run --on-leader-lost next` applies.

A leader lost mid-run (powered off, its companion dead, out of everyone's range) leaves a tree
with no root: every rover waits. An operator names the next leader; or the station does, by
this rule, which reads only the graph G (who senses whom), never a position:

1. only rovers in G that are not excluded (faulty) count;
2. of the connected parts of G, the largest (most rovers) -- the most rovers can still gather;
   on a tie, the part holding the lowest system id;
3. in it, the rover with the most neighbours (the most rovers one hop away, the fewest that
   must travel through others); on a tie, the lowest system id.

Pure: a graph in, a system id (or None: nobody left) out.
"""

from __future__ import annotations

from collections.abc import Iterable

import networkx as nx

from gcs_rv.core.model import RoverId

RULE = (
    "the rover with the most neighbours in the largest connected part of G "
    "(lowest system id on a tie)"
)


def next_leader(graph: nx.Graph[RoverId], exclude: Iterable[RoverId] = ()) -> RoverId | None:
    """The rover that should lead now, by the rule above; None if no rover is left."""
    excluded = set(exclude)
    g = graph.subgraph(n for n in graph.nodes if n not in excluded)
    parts = [set(c) for c in nx.connected_components(g)]
    if not parts:
        return None
    part = max(parts, key=lambda c: (len(c), -min(c)))
    return max(part, key=lambda r: (g.degree(r), -r))
