"""The network graph G, built from what each rover senses of the others.

An edge {a, b} exists only where both ends sense each other (the paper's "neighbours",
Sec. 3.2). Each direction a->b goes through a small hysteresis machine so that the tree does
not flap (DESIGN decision 6):

    DOWN --rssi >= sense_up--> PENDING --held >= debounce_s--> UP
    UP --rssi < sense_down, a newer list without b, or no sample for stale_s--> DOWN
    PENDING --rssi < sense_up, or stale--> DOWN
    DOWN, from UP by silence alone --a sample >= sense_down within lost_s of the last--> UP

Silence is no evidence that a link got weak: a companion that stalls for a few seconds (a
loaded computer, a radio hiccup) takes its rover's edges out of G at `stale_s`, and they come
back with its next list, as they were, instead of through a fresh debounce -- which for a
marginal edge can take many lists, and re-parents the rover meanwhile.

The weight of an edge is the mean of both ends' ranges where both report one, else 1, so
without range sensors the shortest-path tree is the BFS tree of the field experiment. A rover
silent (no neighbour list, no heartbeat) for `lost_s` leaves G.

Edges the rovers flooded among themselves (Algorithm 2, `set_forwarded`) fill in where the
station hears no neighbour list of its own from an end: between two rovers it hears, the
direct lists (and their hysteresis) decide; an edge with an end it does not hear comes from
the forwarded graph, which the companions' own hysteresis already filtered.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from math import isfinite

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


_DOWN, _PENDING, _UP = _Sense.DOWN, _Sense.PENDING, _Sense.UP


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
    _edge_data: dict[tuple[RoverId, RoverId], dict[str, object]] = field(
        default_factory=dict, init=False, repr=False
    )

    def __post_init__(self) -> None:
        for a, b in self.graph.edges:
            self._edge_data[(min(a, b), max(a, b))] = self.graph.adj[a][b]

    def note_alive(self, rover_id: RoverId, t_s: float) -> None:
        """A sign of life that is not a neighbour list (a heartbeat)."""
        if t_s > self._alive_t_s.get(rover_id, -math.inf):
            self._alive_t_s[rover_id] = t_s

    def set_forwarded(self, edges: dict[tuple[RoverId, RoverId], float]) -> None:
        """The graph flooded by Algorithm 2, as (a, b) with a < b -> weight."""
        self._forwarded = edges

    def add_report(self, report: NeighbourReport) -> None:
        a, t_s = report.rover_id, report.t_s
        self.note_alive(a, t_s)
        if t_s > self._reported_t_s.get(a, -math.inf):
            self._reported_t_s[a] = t_s
        listed = set()
        links = self._links
        up_dbm, down_dbm = self.config.sense_up_dbm, self.config.sense_down_dbm
        for n in report.neighbours:  # runs for every entry of every list: kept inline
            b, rssi, r = n.rover_id, n.rssi_dbm, n.range_m
            if b == a or not (
                isfinite(rssi)
                and isfinite(n.bearing_rad)
                and (r is None or (isfinite(r) and r >= 0.0))
            ):
                continue
            listed.add(b)
            link = links.get((a, b))
            if link is None:
                link = links[(a, b)] = _Directed(last=n, last_seen_t_s=t_s)
            elif t_s < link.last_seen_t_s:
                continue  # an older sample arriving late changes nothing
            link.last, link.last_seen_t_s, link.omitted = n, t_s, False
            resumes = t_s <= link.resume_by_t_s and rssi >= down_dbm
            link.resume_by_t_s = -math.inf
            if link.state is _DOWN and resumes:
                link.state = _UP
            elif rssi >= up_dbm:
                if link.state is _DOWN:
                    link.state, link.since_t_s = _PENDING, t_s
            elif rssi < down_dbm or link.state is _PENDING:
                link.state = _DOWN
        # A list is whole (its pages are reassembled first): a neighbour left out of a newer
        # list is not sensed any more, at once; silence is what `stale_s` is for.
        before = self._heard.get(a)
        if before is None:
            self._heard[a] = listed
            return
        for b in before - listed:
            link = links.get((a, b))
            if link is not None and link.last_seen_t_s < t_s:
                link.state, link.omitted = _DOWN, True
                link.resume_by_t_s = -math.inf
        self._heard[a] = listed | {b for b in before if (a, b) in links}

    def add_columns(
        self,
        rover_id: RoverId,
        t_s: float,
        rover_ids: Sequence[RoverId],
        bearings_rad: Sequence[float],
        rssis_dbm: Sequence[float],
        ranges_m: Sequence[float | None],
        qualities: Sequence[float],
    ) -> None:
        """`add_report` of a list given as columns (entry i of each)."""
        n = tuple(map(Neighbour, rover_ids, bearings_rad, rssis_dbm, ranges_m, qualities))
        self.add_report(NeighbourReport(rover_id, t_s, n))

    def _direction_up(self, link: _Directed, now_s: float) -> bool:
        """Advance one direction's machine to now_s (staleness, debounce); is it UP?

        (`_advance` in `update` is the same, inlined: it runs for every directed link.)
        """
        cfg = self.config
        if now_s - link.last_seen_t_s > cfg.stale_s:
            if link.state is _UP:
                link.resume_by_t_s = link.last_seen_t_s + cfg.lost_s
            link.state = _DOWN
        elif link.state is _PENDING and link.last_seen_t_s - link.since_t_s >= cfg.debounce_s:
            link.state = _UP
        return link.state is _UP

    def coming_up(self) -> set[tuple[RoverId, RoverId]]:
        """Pairs (a < b) not in G of which one end has a fresh PENDING sense of the other:
        an edge that will be up within `debounce_s` if its samples hold (as of the last
        `update`)."""
        now_s, stale_s, g = self.now_s, self.config.stale_s, self.graph
        found: set[tuple[RoverId, RoverId]] = set()
        for (a, b), link in self._links.items():
            if (
                link.state is _PENDING
                and now_s - link.last_seen_t_s <= stale_s
                and not g.has_edge(a, b)
            ):
                found.add((min(a, b), max(a, b)))
        return found

    def sensed(self, a: RoverId, b: RoverId, now_s: float) -> Neighbour | None:
        """What `a` last sensed of `b`, if that sample is younger than `stale_s`."""
        link = self._links.get((a, b))
        if link is None or link.omitted or now_s - link.last_seen_t_s > self.config.stale_s:
            return None
        return link.last

    def update(self, now_s: float) -> TopologyChange:
        """Advance the hysteresis to `now_s`, rebuild G and say what changed."""
        self.now_s = now_s
        cfg = self.config
        alive = {r for r, t in self._alive_t_s.items() if now_s - t <= cfg.lost_s}
        for rover in [r for r in self._alive_t_s if r not in alive]:
            del self._alive_t_s[rover]
            self._reported_t_s.pop(rover, None)
        # Every link's source has a `_heard` entry; with no silent source among them there is
        # nothing to delete, and the links are walked in place (the usual tick).
        if any(s and a not in alive for a, s in self._heard.items()):
            edges = self._walk_deleting(alive, now_s)
        else:
            edges = self._walk(alive, now_s)
        heard = {r for r, t in self._reported_t_s.items() if now_s - t <= cfg.stale_s}
        for (a, b), weight in self._forwarded.items():
            if a in alive and b in alive and not (a in heard and b in heard):
                edges.setdefault((a, b), weight)
        return self._apply(alive, edges)

    def _walk(self, alive: set[RoverId], now_s: float) -> dict[tuple[RoverId, RoverId], float]:
        """Each pair's edge: both directions UP. `_direction_up` inlined, called exactly
        where `_walk_deleting` calls it (a direction whose reverse is not UP is not advanced:
        the order of advances and samples decides the machine, so it must not change)."""
        links = self._links
        get = links.get
        stale_s, debounce_s, lost_s = (
            self.config.stale_s,
            self.config.debounce_s,
            self.config.lost_s,
        )
        up, pending, down = _UP, _PENDING, _DOWN
        edges: dict[tuple[RoverId, RoverId], float] = {}
        for key, link in links.items():
            a, b = key
            if a < b:
                if b not in alive:
                    continue
                seen = link.last_seen_t_s
                if now_s - seen > stale_s:
                    if link.state is up:
                        link.resume_by_t_s = seen + lost_s
                    link.state = down
                    continue
                if link.state is pending and seen - link.since_t_s >= debounce_s:
                    link.state = up
                elif link.state is not up:
                    continue
                back = get((b, a))
                if back is None:
                    continue
                seen = back.last_seen_t_s
                if now_s - seen > stale_s:
                    if back.state is up:
                        back.resume_by_t_s = seen + lost_s
                    back.state = down
                    continue
                if back.state is pending and seen - back.since_t_s >= debounce_s:
                    back.state = up
                elif back.state is not up:
                    continue
                r_ab, r_ba = link.last.range_m, back.last.range_m
                edges[key] = 1.0 if r_ab is None or r_ba is None else (r_ab + r_ba) / 2.0
            elif (b, a) not in links:  # keep its state current for `sensed`
                seen = link.last_seen_t_s
                if now_s - seen > stale_s:
                    if link.state is up:
                        link.resume_by_t_s = seen + lost_s
                    link.state = down
                elif link.state is pending and seen - link.since_t_s >= debounce_s:
                    link.state = up
        return edges

    def _walk_deleting(
        self, alive: set[RoverId], now_s: float
    ) -> dict[tuple[RoverId, RoverId], float]:
        """`_walk`, forgetting the links of silent rovers as it goes (in iteration order)."""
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
        return edges

    def _apply(
        self, alive: set[RoverId], edges: dict[tuple[RoverId, RoverId], float]
    ) -> TopologyChange:
        """Bring G to `alive` and `edges`. G's edges are mirrored in `_edge_data` (a < b ->
        the edge's own attribute dict), so that a tick touches networkx only for what changed
        and writes the weights straight into the edges' dicts."""
        g = self.graph
        mirror = self._edge_data
        nodes = g.nodes
        joined = tuple(sorted(r for r in alive if r not in nodes))
        lost = tuple(sorted(set(nodes) - alive)) if len(nodes) + len(joined) > len(alive) else ()
        g.remove_nodes_from(lost)
        g.add_nodes_from(joined)
        up = tuple(sorted(e for e in edges if e not in mirror))
        gone = [e for e in mirror if e not in edges]
        down = tuple(sorted(e for e in gone if e[0] in alive and e[1] in alive))
        g.remove_edges_from(down)
        lost_edges = tuple(sorted(e for e in gone if not (e[0] in alive and e[1] in alive)))
        for e in gone:
            del mirror[e]
        for e, w in edges.items():
            data = mirror.get(e)
            if data is None:
                a, b = e
                g.add_edge(a, b, weight=w)
                mirror[e] = g.adj[a][b]
            else:
                data["weight"] = w
        return TopologyChange(edges_up=up, edges_down=down + lost_edges, joined=joined, lost=lost)


def _weight(ab: Neighbour, ba: Neighbour) -> float:
    if ab.range_m is not None and ba.range_m is not None:
        return (ab.range_m + ba.range_m) / 2.0
    return 1.0
