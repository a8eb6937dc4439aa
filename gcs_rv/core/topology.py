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
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from itertools import chain, repeat
from operator import attrgetter

import networkx as nx
import numpy as np

from gcs_rv.core.blocks import ListBlock
from gcs_rv.core.links import F64, I64, PENDING, LinkStore, Pending, pack_entries
from gcs_rv.core.model import Neighbour, NeighbourReport, ReportColumns, RoverId
from gcs_rv.core.sightings import read_many

_COLUMNS = attrgetter("rover_id", "bearing_rad", "rssi_dbm", "range_m")
_NO_EDGES: dict[tuple[RoverId, RoverId], float] = {}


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
    _pending: list[Pending] = field(init=False, repr=False)  # the store's, appended to here
    # G's edges that are not a direct edge of a slot (`LinkStore.in_g`): forwarded ones, and
    # those G came with -> the edge's own attribute dict
    _other: dict[tuple[RoverId, RoverId], dict[str, object]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        cfg = self.config
        self._links = LinkStore(
            cfg.sense_up_dbm, cfg.sense_down_dbm, cfg.debounce_s, cfg.stale_s, cfg.lost_s
        )
        self._pending = self._links.pending
        self._other = {(min(a, b), max(a, b)): d for a, b, d in self.graph.edges(data=True)}

    def note_alive(self, rover_id: RoverId, t_s: float) -> None:
        """A sign of life that is not a neighbour list (a heartbeat)."""
        if t_s > self._alive_t_s.get(rover_id, -math.inf):
            self._alive_t_s[rover_id] = t_s

    def set_forwarded(self, edges: dict[tuple[RoverId, RoverId], float]) -> None:
        """The graph flooded by Algorithm 2, as (a, b) with a < b -> weight."""
        self._forwarded = edges

    def _listed(self, rovers: Iterable[RoverId], times_s: Iterable[float]) -> None:
        """Lists of `rovers`, measured at `times_s`: each a sign of life, and its rover's
        latest report. (One loop for a block: a call per list was ~0.35 ms of the drain at
        1000 rovers.)"""
        alive, reported, never = self._alive_t_s, self._reported_t_s, -math.inf
        for rover, t_s in zip(rovers, times_s, strict=True):
            if t_s > alive.get(rover, never):
                alive[rover] = t_s
            if t_s > reported.get(rover, never):
                reported[rover] = t_s

    def add_report(self, report: NeighbourReport) -> None:
        # Runs for every list: kept short. The entries are checked and applied at the next
        # read (`LinkStore.flush`), as they would have been here.
        a, t_s, ns = report.rover_id, report.t_s, report.neighbours
        self._listed((a,), (t_s,))
        packed, nones = pack_entries(list(chain.from_iterable(map(_COLUMNS, ns))))
        self._pending.append((a, t_s, packed, ns, None, len(ns), nones))

    def add_columns(self, columns: ReportColumns) -> None:
        """`add_report` of a list given as columns, without a `Neighbour` per entry (`sensed`
        makes its `Neighbour`s from the columns, which are kept, not copied)."""
        rover_id, t_s, rover_ids, bearings_rad, rssis_dbm, ranges_m, qualities, _ = columns
        k = len(rover_ids)
        if not (len(bearings_rad) == len(rssis_dbm) == len(ranges_m) == len(qualities) == k):
            raise ValueError("the columns of a neighbour list must have one length")
        self._listed((rover_id,), (t_s,))
        cols = (rover_ids, bearings_rad, rssis_dbm, ranges_m, qualities)
        rows = zip(rover_ids, bearings_rad, rssis_dbm, ranges_m, strict=True)
        packed, nones = pack_entries(list(chain.from_iterable(rows)))
        self._pending.append((rover_id, t_s, packed, (None,) * k, cols, k, nones))

    def add_block(self, block: ListBlock) -> None:
        """`add_columns` of each list of a block, in its order, with no tuple per list: the
        block goes to the pending lists as it is."""
        self._listed(block.rover_ids.tolist(), block.t_s.tolist())
        if block.lists:
            self._pending.append(block)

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
        if self._pending:
            links.flush()
        asked = links.asked.get((a, b))
        if asked is None:  # (the controller asks for the same pairs many times a tick)
            s = links.slot_of.get((a, b))
            if s is None:
                return None
            asked = links.asked[(a, b)] = (
                links.seen.item(s),
                links.omitted.item(s),
                links.sample(s),
            )
        seen_t_s, omitted, sample = asked
        if omitted or now_s - seen_t_s > self.config.stale_s:
            return None
        return sample

    def edge_arrays(self) -> tuple[I64, I64, I64, F64]:
        """G as `tree_of_edges` takes it, as `tree.edge_arrays(self.graph)` gives it (in
        another order): its rovers, each edge once as (a, b, weight). Read from the slots that
        hold G's direct edges, and the dicts of the others (tests/core/test_topology_reference.py
        holds the two equal)."""
        links, n = self._links, self._links.n
        direct = np.flatnonzero(links.in_g[:n])
        a, b, w = links.src[direct], links.dst[direct], links.weight[direct]
        other = self._other
        if other:
            a = np.concatenate([a, np.fromiter((e[0] for e in other), np.int64, len(other))])
            b = np.concatenate([b, np.fromiter((e[1] for e in other), np.int64, len(other))])
            ws = (d.get("weight", 1.0) for d in other.values())
            w = np.concatenate([w, np.fromiter(ws, np.float64, len(other))])
        nodes = np.fromiter(self.graph, np.int64, len(self.graph))
        return nodes, a, b, w

    def linked(self, rover: RoverId) -> set[RoverId]:
        """Every rover `sensed` may answer of with `rover`, either way round: those it has
        listed, and those that have listed it, since their links were last forgotten (for
        any other pair, `sensed` is None)."""
        if self._pending:
            self._links.flush()
        return self._links.partners(rover)

    def sensed_many(
        self, a: Sequence[RoverId], b: Sequence[RoverId], now_s: float
    ) -> list[Neighbour | None]:
        """`sensed(a[i], b[i], now_s)` for each i, read at once (gcs_rv/core/sightings.py)."""
        links = self._links
        if self._pending:
            links.flush()
        return read_many(links, a, b, now_s, self.config.stale_s)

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
        ids = links.rover_ids
        heard: dict[RoverId, set[RoverId]] = {
            ids[i]: set() for i in np.flatnonzero(links.reported).tolist()
        }
        for a, b in zip(links.src[: links.n].tolist(), links.dst[: links.n].tolist(), strict=True):
            heard[a].add(b)
        return heard

    def update(self, now_s: float) -> TopologyChange:
        """Advance the hysteresis to `now_s`, rebuild G and say what changed."""
        self.now_s = now_s
        cfg = self.config
        times = self._alive_t_s
        rovers = np.fromiter(times, np.int64, len(times))
        fresh = now_s - np.fromiter(times.values(), np.float64, len(times)) <= cfg.lost_s
        if not fresh.all():
            for rover in rovers[~fresh].tolist():
                del times[rover]
                self._reported_t_s.pop(rover, None)
            rovers = rovers[fresh]
        alive = set(rovers.tolist())
        links = self._links
        links.flush()
        alive_ix = np.zeros(len(links.rover_ids), dtype=np.bool_)
        ix = links.known(rovers)
        alive_ix[ix[ix >= 0]] = True
        both, weight = links.walk(alive_ix, now_s)
        extra = self._fill_in(alive, both) if self._forwarded else _NO_EDGES
        change = self._apply(alive, both, weight, extra)
        live = alive_ix[links.src_ix[: links.n]]
        if not live.all():  # a silent rover's links are forgotten
            links.forget(live)
        return change

    def _fill_in(
        self, alive: set[RoverId], both: I64
    ) -> dict[tuple[RoverId, RoverId], float]:  # fmt: skip
        """The forwarded edges G takes: with an end not heard directly, and not direct."""
        now_s, stale_s = self.now_s, self.config.stale_s
        heard = {r for r, t in self._reported_t_s.items() if now_s - t <= stale_s}
        links = self._links
        direct = np.zeros(links.n, dtype=np.bool_)
        direct[both] = True
        slot_of = links.slot_of
        extra: dict[tuple[RoverId, RoverId], float] = {}
        for (a, b), weight in self._forwarded.items():
            if a in alive and b in alive and not (a in heard and b in heard):
                s = slot_of.get((a, b))
                if s is None or not direct[s]:
                    extra[(a, b)] = weight
        return extra

    def _apply(
        self,
        alive: set[RoverId],
        both: I64,
        weight: F64,
        extra: dict[tuple[RoverId, RoverId], float],
    ) -> TopologyChange:
        """Bring G to `alive` and its edges: the direct ones (their forward slots `both`, in
        link order, with `weight`), then `extra`. G is touched only for what changed; the
        weights are written straight into the edges' own dicts."""
        g, links, other = self.graph, self._links, self._other
        nodes = set(g)
        joined = tuple(sorted(alive - nodes))
        lost = tuple(sorted(nodes - alive)) if len(nodes) + len(joined) > len(alive) else ()
        g.remove_nodes_from(lost)
        g.add_nodes_from(joined)
        n = links.n
        was, now = links.in_g[:n], np.zeros(n, dtype=np.bool_)
        now[both] = True
        came, went = both[~was[both]], np.flatnonzero(was & ~now)
        src, dst, edge = links.src, links.dst, links.edge
        gone: list[tuple[RoverId, RoverId]] = []
        for s in went.tolist():
            e = (src.item(s), dst.item(s))
            if e in extra:
                other[e] = edge[s]  # direct no more, forwarded now
            else:
                gone.append(e)
            edge[s] = None
        for e in [e for e in other if e not in extra]:
            slot = links.slot_of.get(e)
            if slot is None or not now[slot]:
                gone.append(e)
                del other[e]
        down = tuple(sorted(e for e in gone if e[0] in alive and e[1] in alive))
        g.remove_edges_from(down)
        lost_edges = tuple(sorted(e for e in gone if not (e[0] in alive and e[1] in alive)))
        up: list[tuple[RoverId, RoverId]] = []
        adj = g.adj
        for s in came.tolist():  # in link order, as the edges were walked
            a, b = src.item(s), dst.item(s)
            data = other.pop((a, b), None)
            if data is None:
                up.append((a, b))
                g.add_edge(a, b)
                data = adj[a][b]
            edge[s] = data
        links.in_g[:n] = now
        links.weight[went] = math.nan
        links.weight[came] = math.nan  # new, or forwarded before: written whatever it was
        # what a tick costs per edge: only changed weights are written (compared bit for bit)
        differs = links.weight[both].view(np.int64) != weight.view(np.int64)
        changed = both[differs]
        if len(changed):
            w = weight[differs]
            deque(map(dict.__setitem__, edge[changed].tolist(), repeat("weight"), w.tolist()), 0)
            links.weight[changed] = w
        for e, w in extra.items():
            data = other.get(e)
            if data is None:
                up.append(e)
                g.add_edge(*e, weight=w)
                other[e] = adj[e[0]][e[1]]
            else:
                data["weight"] = w
        return TopologyChange(
            edges_up=tuple(sorted(up)), edges_down=down + lost_edges, joined=joined, lost=lost
        )
