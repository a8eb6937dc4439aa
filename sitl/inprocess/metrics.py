"""Ground truth for the metrics of an in-process run (never for control).

- The lower bound (Sec. 7's yardstick): in the initial true graph G, weighted by distance,
  each rover's shortest-path length to the leader; no rover can gather faster than along it
  at S_m, so T_lb = max over rovers of that length / S_m.
- Connectivity (the paper's Proposition 1): at every check, the true graph of links up among
  the powered rovers that are not faulty (in truth, or as the station found) nor lost must
  be connected. (A rover powered off can still split the others: that counts.)
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import networkx as nx

from sitl.engine import Simulation


def true_graph(sim: Simulation, exclude: Iterable[int] = ()) -> nx.Graph[int]:
    """Links up right now among the powered rovers not in `exclude`, weighted by distance."""
    skip = set(exclude)
    nodes = {r for r, rv in sim.rovers.items() if rv.powered and r not in skip}
    g: nx.Graph[int] = nx.Graph()
    g.add_nodes_from(nodes)
    for lk in sim.links.values():
        if lk.up and lk.a in nodes and lk.b in nodes:
            g.add_edge(lk.a, lk.b, weight=lk.distance_m)
    return g


@dataclass(frozen=True, slots=True)
class LowerBound:
    shortest_path_m: dict[int, float]  # rover -> its shortest-path length to the leader in G
    time_s: float  # T_lb: the longest of them at S_m (inf if G does not reach every rover)


def lower_bound(sim: Simulation, leader: int, max_speed_m_s: float) -> LowerBound:
    g = true_graph(sim)
    lengths = nx.single_source_dijkstra_path_length(g, leader) if leader in g else {}
    paths = {r: float(lengths.get(r, math.inf)) for r in sim.rovers if r != leader}
    worst = max(paths.values(), default=0.0)
    return LowerBound(paths, worst / max_speed_m_s)


@dataclass(slots=True)
class Connectivity:
    checks: int = 0
    violations: int = 0  # checks at which the graph was disconnected
    first_violation_s: float | None = None
    violation_times_s: list[float] = field(default_factory=list)

    def check(self, sim: Simulation, excluded: Iterable[int]) -> None:
        g = true_graph(sim, excluded)
        self.checks += 1
        if g.number_of_nodes() > 1 and not nx.is_connected(g):
            self.violations += 1
            if self.first_violation_s is None:
                self.first_violation_s = sim.now_s
            if len(self.violation_times_s) < 100:
                self.violation_times_s.append(sim.now_s)
