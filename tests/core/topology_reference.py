"""The topology as first written (gcs_rv/core/topology.py before it was made fast for the
station-scale benchmark), kept as the reference the fast one must agree with, tick by tick
(tests/core/test_topology_reference.py). Do not optimise this file: its worth is that it is
the plain reading of the hysteresis machine.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import networkx as nx

from gcs_rv.core.model import Neighbour, NeighbourReport, RoverId


@dataclass(frozen=True, slots=True)
class TopologyConfig:
    sense_up_dbm: float = -78.0
    sense_down_dbm: float = -82.0
    debounce_s: float = 2.0
    stale_s: float = 3.0
    lost_s: float = 5.0

    def __post_init__(self) -> None:
        if self.sense_down_dbm > self.sense_up_dbm:
            raise ValueError("sense_down_dbm must not be above sense_up_dbm")
        if min(self.debounce_s, self.stale_s, self.lost_s) < 0:
            raise ValueError("debounce_s, stale_s and lost_s must be >= 0")


class _Sense(enum.Enum):
    DOWN = 0
    PENDING = 1
    UP = 2


@dataclass(slots=True)
class _Directed:
    """What rover a knows of rover b: the hysteresis state and the last sample."""

    last: Neighbour
    last_seen_t_s: float
    state: _Sense = _Sense.DOWN
    since_t_s: float = 0.0
    omitted: bool = False  # a newer list of a's left b out
    resume_by_t_s: float = -math.inf  # went DOWN by silence alone: a sample by then resumes


@dataclass(frozen=True, slots=True)
class TopologyChange:
    """What changed in G at one update."""

    edges_up: tuple[tuple[RoverId, RoverId], ...] = ()
    edges_down: tuple[tuple[RoverId, RoverId], ...] = ()
    joined: tuple[RoverId, ...] = ()
    lost: tuple[RoverId, ...] = ()

    @property
    def changed(self) -> bool:
        return bool(self.edges_up or self.edges_down or self.joined or self.lost)


def _valid(n: Neighbour, reporter: RoverId) -> bool:
    return (
        n.rover_id != reporter
        and math.isfinite(n.rssi_dbm)
        and math.isfinite(n.bearing_rad)
        and (n.range_m is None or (math.isfinite(n.range_m) and n.range_m >= 0.0))
    )


@dataclass(slots=True)
class Topology:
    """G from neighbour reports, with hysteresis; call `update(now_s)` once per tick."""

    config: TopologyConfig = field(default_factory=TopologyConfig)
    graph: nx.Graph[RoverId] = field(default_factory=nx.Graph)
    _links: dict[tuple[RoverId, RoverId], _Directed] = field(default_factory=dict)
    _alive_t_s: dict[RoverId, float] = field(default_factory=dict)
    now_s: float = -math.inf  # the time of the last update
    _forwarded: dict[tuple[RoverId, RoverId], float] = field(default_factory=dict)
    _reported_t_s: dict[RoverId, float] = field(default_factory=dict)
    _heard: dict[RoverId, set[RoverId]] = field(default_factory=dict)  # a -> b's a has sensed

    def note_alive(self, rover_id: RoverId, t_s: float) -> None:
        """A sign of life that is not a neighbour list (a heartbeat)."""
        if t_s > self._alive_t_s.get(rover_id, -math.inf):
            self._alive_t_s[rover_id] = t_s

    def set_forwarded(self, edges: dict[tuple[RoverId, RoverId], float]) -> None:
        """The graph flooded by Algorithm 2, as (a, b) with a < b -> weight."""
        self._forwarded = edges

    def add_report(self, report: NeighbourReport) -> None:
        self.note_alive(report.rover_id, report.t_s)
        if report.t_s > self._reported_t_s.get(report.rover_id, -math.inf):
            self._reported_t_s[report.rover_id] = report.t_s
        listed = set()
        for n in report.neighbours:
            if _valid(n, report.rover_id):
                self._sample(report.rover_id, n, report.t_s)
                listed.add(n.rover_id)
        # A list is whole (its pages are reassembled first): a neighbour left out of a newer
        # list is not sensed any more, at once; silence is what `stale_s` is for.
        for b in self._heard.get(report.rover_id, set()) - listed:
            link = self._links.get((report.rover_id, b))
            if link is not None and link.last_seen_t_s < report.t_s:
                link.state, link.omitted = _Sense.DOWN, True
                link.resume_by_t_s = -math.inf
        self._heard[report.rover_id] = listed | {
            b
            for b in self._heard.get(report.rover_id, set())
            if (report.rover_id, b) in self._links
        }

    def _sample(self, a: RoverId, n: Neighbour, t_s: float) -> None:
        cfg = self.config
        link = self._links.get((a, n.rover_id))
        if link is None:
            link = self._links[(a, n.rover_id)] = _Directed(last=n, last_seen_t_s=t_s)
        elif t_s < link.last_seen_t_s:
            return  # an older sample arriving late changes nothing
        link.last, link.last_seen_t_s, link.omitted = n, t_s, False
        resumes = t_s <= link.resume_by_t_s and n.rssi_dbm >= cfg.sense_down_dbm
        link.resume_by_t_s = -math.inf
        if link.state is _Sense.DOWN and resumes:
            link.state = _Sense.UP
        elif n.rssi_dbm >= cfg.sense_up_dbm:
            if link.state is _Sense.DOWN:
                link.state, link.since_t_s = _Sense.PENDING, t_s
        elif n.rssi_dbm < cfg.sense_down_dbm or link.state is _Sense.PENDING:
            link.state = _Sense.DOWN

    def _direction_up(self, link: _Directed, now_s: float) -> bool:
        cfg = self.config
        if now_s - link.last_seen_t_s > cfg.stale_s:
            if link.state is _Sense.UP:
                link.resume_by_t_s = link.last_seen_t_s + cfg.lost_s
            link.state = _Sense.DOWN
        elif link.state is _Sense.PENDING and link.last_seen_t_s - link.since_t_s >= cfg.debounce_s:
            link.state = _Sense.UP
        return link.state is _Sense.UP

    def sensed(self, a: RoverId, b: RoverId, now_s: float) -> Neighbour | None:
        """What `a` last sensed of `b`, if that sample is younger than `stale_s`."""
        link = self._links.get((a, b))
        if link is None or link.omitted or now_s - link.last_seen_t_s > self.config.stale_s:
            return None
        return link.last

    def _link_states(self) -> dict[tuple[RoverId, RoverId], tuple[int, float, float, bool, float]]:
        """Each directed link's (state, since_t_s, last_seen_t_s, omitted, resume_by_t_s): the
        facts the fast topology's own `_link_states` must agree on."""
        return {
            k: (v.state.value, v.since_t_s, v.last_seen_t_s, v.omitted, v.resume_by_t_s)
            for k, v in self._links.items()
        }

    def _heard_sets(self) -> dict[RoverId, set[RoverId]]:
        return self._heard

    def update(self, now_s: float) -> TopologyChange:
        """Advance the hysteresis to `now_s`, rebuild G and say what changed."""
        self.now_s = now_s
        alive = {r for r, t in self._alive_t_s.items() if now_s - t <= self.config.lost_s}
        for rover in [r for r in self._alive_t_s if r not in alive]:
            del self._alive_t_s[rover]
            self._reported_t_s.pop(rover, None)
        edges: dict[tuple[RoverId, RoverId], float] = {}
        for (a, b), link in list(self._links.items()):
            if a not in alive:
                del self._links[(a, b)]
                self._heard.get(a, set()).discard(b)
                continue
            if a < b and b in alive and self._direction_up(link, now_s):
                back = self._links.get((b, a))
                if back is not None and self._direction_up(back, now_s):
                    edges[(a, b)] = _weight(link.last, back.last)
            elif a > b and (b, a) not in self._links:
                self._direction_up(link, now_s)  # keep its state current for `sensed`
        heard = {r for r, t in self._reported_t_s.items() if now_s - t <= self.config.stale_s}
        for (a, b), weight in self._forwarded.items():
            if a in alive and b in alive and not (a in heard and b in heard):
                edges.setdefault((a, b), weight)
        return self._apply(alive, edges)

    def _apply(
        self, alive: set[RoverId], edges: dict[tuple[RoverId, RoverId], float]
    ) -> TopologyChange:
        g = self.graph
        joined = tuple(sorted(alive - set(g.nodes)))
        lost = tuple(sorted(set(g.nodes) - alive))
        old = {(min(a, b), max(a, b)) for a, b in g.edges}
        g.remove_nodes_from(lost)
        g.add_nodes_from(joined)
        up = tuple(sorted(set(edges) - old))
        down = tuple(sorted(e for e in old - set(edges) if e[0] in alive and e[1] in alive))
        g.remove_edges_from(down)
        adj = g.adj
        for (a, b), w in edges.items():
            if b in adj[a]:
                adj[a][b]["weight"] = w
            else:
                g.add_edge(a, b, weight=w)
        lost_edges = tuple(sorted(e for e in old - set(edges) if e not in down))
        return TopologyChange(edges_up=up, edges_down=down + lost_edges, joined=joined, lost=lost)


def _weight(ab: Neighbour, ba: Neighbour) -> float:
    if ab.range_m is not None and ba.range_m is not None:
        return (ab.range_m + ba.range_m) / 2.0
    return 1.0
