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

The machine runs over arrays (gcs_rv/core/links.py), and a list is applied lazily, at the next
update or read, exactly as if it had been applied on arrival; tests/core/topology_reference.py
is the same machine written plainly, and the two must agree tick by tick.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from operator import attrgetter

import networkx as nx
import numpy as np

from gcs_rv.core.links import I64, PENDING, LinkStore, key_pairs, pair_keys
from gcs_rv.core.model import Neighbour, NeighbourReport, RoverId

_COLUMNS = attrgetter("rover_id", "bearing_rad", "rssi_dbm", "range_m", "quality")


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
    _alive_t_s: dict[RoverId, float] = field(default_factory=dict)
    now_s: float = -math.inf  # the time of the last update
    _forwarded: dict[tuple[RoverId, RoverId], float] = field(default_factory=dict)
    _reported_t_s: dict[RoverId, float] = field(default_factory=dict)
    _links: LinkStore = field(init=False, repr=False)
    # G's edges, mirrored: their keys (a < b, ascending) and each edge's own attribute dict
    _edge_keys: I64 = field(init=False, repr=False)
    _edge_data: np.ndarray[tuple[int], np.dtype[np.object_]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        cfg = self.config
        self._links = LinkStore(
            cfg.sense_up_dbm, cfg.sense_down_dbm, cfg.debounce_s, cfg.stale_s, cfg.lost_s
        )
        pairs = sorted((min(a, b), max(a, b)) for a, b in self.graph.edges)
        self._edge_keys = np.array([(a << 32) + b for a, b in pairs], dtype=np.int64)
        self._edge_data = np.empty(len(pairs), dtype=object)
        for i, (a, b) in enumerate(pairs):
            self._edge_data[i] = self.graph.adj[a][b]

    def note_alive(self, rover_id: RoverId, t_s: float) -> None:
        """A sign of life that is not a neighbour list (a heartbeat)."""
        if t_s > self._alive_t_s.get(rover_id, -math.inf):
            self._alive_t_s[rover_id] = t_s

    def set_forwarded(self, edges: dict[tuple[RoverId, RoverId], float]) -> None:
        """The graph flooded by Algorithm 2, as (a, b) with a < b -> weight."""
        self._forwarded = edges

    def add_report(self, report: NeighbourReport) -> None:
        ns = report.neighbours
        if ns:
            ids, bearings, rssis, ranges, qualities = zip(*map(_COLUMNS, ns), strict=True)
            self._add(report.rover_id, report.t_s, ids, bearings, rssis, ranges, qualities, ns)
        else:
            self._add(report.rover_id, report.t_s, (), (), (), (), (), ns)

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
        """`add_report` of a list given as columns (one entry per neighbour; a range None
        where unknown), without a `Neighbour` per entry."""
        self._add(rover_id, t_s, rover_ids, bearings_rad, rssis_dbm, ranges_m, qualities, None)

    def _add(
        self,
        a: RoverId,
        t_s: float,
        ids: Sequence[RoverId],
        bearings: Sequence[float],
        rssis: Sequence[float],
        ranges: Sequence[float | None],
        qualities: Sequence[float],
        objs: Sequence[Neighbour] | None,
    ) -> None:
        alive = self._alive_t_s
        if t_s > alive.get(a, -math.inf):
            alive[a] = t_s
        reported = self._reported_t_s
        if t_s > reported.get(a, -math.inf):
            reported[a] = t_s
        # The entries are checked and applied at the next read (`LinkStore.flush`). A list is
        # whole (its pages are reassembled first): a neighbour left out of a newer list is not
        # sensed any more, at once; silence is what `stale_s` is for.
        self._links.buffer(a, t_s, ids, bearings, rssis, ranges, qualities, objs)

    def coming_up(self) -> set[tuple[RoverId, RoverId]]:
        """Pairs (a < b) not in G of which one end has a fresh PENDING sense of the other:
        an edge that will be up within `debounce_s` if its samples hold (as of the last
        `update`)."""
        links, g = self._links, self.graph
        links.flush()
        n = links.n
        fresh = self.now_s - links.seen[:n] <= self.config.stale_s
        found: set[tuple[RoverId, RoverId]] = set()
        for s in np.flatnonzero((links.state[:n] == PENDING) & fresh).tolist():
            a, b = links.src.item(s), links.dst.item(s)
            if not g.has_edge(a, b):
                found.add((min(a, b), max(a, b)))
        return found

    def sensed(self, a: RoverId, b: RoverId, now_s: float) -> Neighbour | None:
        """What `a` last sensed of `b`, if that sample is younger than `stale_s`."""
        links = self._links
        if links.rep_a:
            links.flush()
        s = links.slot_of.get((a, b))
        if s is None or links.omitted.item(s) or now_s - links.seen.item(s) > self.config.stale_s:
            return None
        return links.sample(s)

    def _link_states(self) -> dict[tuple[RoverId, RoverId], tuple[int, float, float, bool, float]]:
        """Each directed link's (state, since_t_s, last_seen_t_s, omitted, resume_by_t_s), as
        the plain reference keeps them (for the differential tests)."""
        links = self._links
        links.flush()
        n = links.n
        return dict(
            zip(
                zip(links.src[:n].tolist(), links.dst[:n].tolist(), strict=True),
                zip(
                    links.state[:n].tolist(),
                    links.since[:n].tolist(),
                    links.seen[:n].tolist(),
                    links.omitted[:n].tolist(),
                    links.resume[:n].tolist(),
                    strict=True,
                ),
                strict=True,
            )
        )

    def _heard_sets(self) -> dict[RoverId, set[RoverId]]:
        """Each rover that sent a list -> the rovers it has listed and not forgotten."""
        links = self._links
        links.flush()
        heard: dict[RoverId, set[RoverId]] = {a: set() for a in links.reporters}
        for a, b in zip(links.src[: links.n].tolist(), links.dst[: links.n].tolist(), strict=True):
            heard[a].add(b)
        return heard

    def update(self, now_s: float) -> TopologyChange:
        """Advance the hysteresis to `now_s`, rebuild G and say what changed."""
        self.now_s = now_s
        cfg = self.config
        alive = {r for r, t in self._alive_t_s.items() if now_s - t <= cfg.lost_s}
        for rover in [r for r in self._alive_t_s if r not in alive]:
            del self._alive_t_s[rover]
            self._reported_t_s.pop(rover, None)
        links = self._links
        links.flush()
        rix = links.rix
        alive_ix = np.zeros(len(rix), dtype=np.bool_)
        alive_ix[[rix[r] for r in alive if r in rix]] = True
        both, weight = links.walk(alive_ix, now_s)
        keys = links.keys()[both]  # each pair's edge (both directions UP), in link order
        weights = np.empty(len(keys), dtype=object)
        weights[:] = weight.tolist()
        heard = {r for r, t in self._reported_t_s.items() if now_s - t <= cfg.stale_s}
        extra = [
            (a, b, w)
            for (a, b), w in self._forwarded.items()
            if a in alive and b in alive and not (a in heard and b in heard)
        ]
        if extra:
            keys, weights = _fill_in(keys, weights, extra)
        return self._apply(alive, keys, weights)

    def _apply(
        self,
        alive: set[RoverId],
        keys: I64,
        weights: np.ndarray[tuple[int], np.dtype[np.object_]],
    ) -> TopologyChange:
        """Bring G to `alive` and the edges `keys` (in the order they are added to G) with
        `weights`, touching networkx only for what changed and writing the weights straight
        into the edges' own dicts."""
        g = self.graph
        nodes = g.nodes
        joined = tuple(sorted(r for r in alive if r not in nodes))
        lost = tuple(sorted(set(nodes) - alive)) if len(nodes) + len(joined) > len(alive) else ()
        g.remove_nodes_from(lost)
        g.add_nodes_from(joined)
        old, old_data = self._edge_keys, self._edge_data
        order = np.argsort(keys, kind="stable")
        new = keys[order]
        at = np.minimum(np.searchsorted(old, new), max(len(old) - 1, 0))
        kept = old[at] == new if len(old) else np.zeros(len(new), dtype=np.bool_)
        stays = np.zeros(len(old), dtype=np.bool_)
        stays[at[kept]] = True
        ga, gb = key_pairs(old[~stays])
        gone = list(zip(ga, gb, strict=True))
        down = tuple(e for e in gone if e[0] in alive and e[1] in alive)
        g.remove_edges_from(down)
        lost_edges = tuple(e for e in gone if not (e[0] in alive and e[1] in alive))
        data = np.empty(len(new), dtype=object)
        data[kept] = old_data[at[kept]]
        w = weights[order]
        adj = g.adj
        fresh = np.flatnonzero(~kept)
        ua, ub = key_pairs(new[fresh])
        up = tuple(zip(ua, ub, strict=True))
        for j in np.argsort(order[fresh], kind="stable").tolist():  # in the order of `keys`
            i, a, b = int(fresh[j]), ua[j], ub[j]
            g.add_edge(a, b, weight=w[i])
            data[i] = adj[a][b]
        for d, wi in zip(data[kept].tolist(), w[kept].tolist(), strict=True):
            d["weight"] = wi
        self._edge_keys, self._edge_data = new, data
        return TopologyChange(edges_up=up, edges_down=down + lost_edges, joined=joined, lost=lost)


def _fill_in(
    keys: I64,
    weights: np.ndarray[tuple[int], np.dtype[np.object_]],
    extra: list[tuple[RoverId, RoverId, float]],
) -> tuple[I64, np.ndarray[tuple[int], np.dtype[np.object_]]]:
    """The forwarded edges `extra` after the direct ones `keys`, where they are not one."""
    have = np.sort(keys)
    fa = np.array([a for a, _, _ in extra], dtype=np.int64)
    fb = np.array([b for _, b, _ in extra], dtype=np.int64)
    fk = pair_keys(fa, fb)
    at = np.minimum(np.searchsorted(have, fk), max(len(have) - 1, 0))
    new = ~(have[at] == fk) if len(have) else np.ones(len(fk), dtype=np.bool_)
    fw = np.empty(len(extra), dtype=object)
    fw[:] = [w for _, _, w in extra]
    return np.concatenate((keys, fk[new])), np.concatenate((weights, fw[new]))
