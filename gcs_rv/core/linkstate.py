"""Algorithm 2 of the paper as link-state flooding, so that edges and rovers can also go away.

The paper's Algorithm 2 floods *delta* neighbour lists that only ever add: a lost link or a
dead rover never leaves anyone's graph. Here, as in OSPF (RFC 2328), each rover floods its
whole neighbour list as a `LinkStateAdvert` with a sequence number and an age, only when the
list (or a weight, beyond a tolerance) changed or a refresh is due. Every rover forwards an
advert once, the first time it is newer than what it holds, so a change still reaches every
rover within diam(G) rounds, as the paper's bound says. Departures from the paper:

- a newer list from an origin replaces its older one, and an edge is believed only when both
  ends list each other (two-way check), so a link that either end drops leaves at once;
- an advert whose age passes `max_age_s` is dropped, which removes a silent (dead) rover;
- a rover that restarts with seq 0 learns its old seq (a neighbour answers a stale advert
  with the newer copy it holds, RFC 2328 §13 step 8) and jumps above it;
- a rover that gains a neighbour, or hears a neighbour's own advert go back in seq (it
  restarted), sends everything it holds: OSPF's database exchange, simplified, since a radio
  broadcast reaches every neighbour anyway. Only then is anything not new forwarded;
- equal seq with different edges (possible only after a restart) is ordered by the edges, as
  OSPF orders by checksum, so every rover settles on the same copy; equal seq with equal
  edges is a duplicate (our own echo, too) and is dropped.

Sequence numbers compare by RFC 1982 serial arithmetic on 32 bits (the wire field). Pure:
time is the argument `now_s` (non-decreasing per rover), never read from a clock.
`FloodingNetwork` is the synchronous round simulator the tests and benchmarks use.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from operator import ge

import networkx as nx

MIN_ROVER_ID = 1
MAX_ROVER_ID = 250
SEQ_MODULUS = 1 << 32
_SEQ_HALF = 1 << 31

# Wire-size estimate of one advert as MAVLink 2 frames, until gcs_rv/protocol's dialect message
# replaces it: an unsigned frame costs 10 header + 2 CRC bytes; the payload holds origin (u8),
# seq (u32), age in deciseconds (u16), page index and page count (u8 each), then per edge a
# neighbour id (u8) and a float32 weight. 48 edges fill 9 + 48 * 5 = 249 of the 255 bytes.
MAVLINK2_FRAME_OVERHEAD_BYTES = 12
ADVERT_FIXED_PAYLOAD_BYTES = 9
ADVERT_EDGE_BYTES = 5
ADVERT_EDGES_PER_PAGE = 48

Edges = tuple[tuple[int, float], ...]


def seq_newer(a: int, b: int) -> bool:
    """True when 32-bit sequence number `a` is after `b` (RFC 1982, SERIAL_BITS = 32).

    RFC 1982 leaves a difference of exactly 2**31 undefined; the larger raw value wins there.
    """
    diff = (a - b) % SEQ_MODULUS
    if diff == _SEQ_HALF:
        return a > b
    return 0 < diff < _SEQ_HALF


# The ground station keeps a database too, to learn what the rovers flooded; it only listens
# (it originates nothing), under its own MAVLink system id.
LISTENER_ID = 255


def _check_rover_id(rover_id: int) -> None:
    if not MIN_ROVER_ID <= rover_id <= MAX_ROVER_ID:
        raise ValueError(f"rover id {rover_id} is not a MAVLink system id 1..250")


@dataclass(frozen=True, slots=True)
class LinkStateAdvert:
    """One origin's whole neighbour list: (neighbour id, edge weight), sorted by id."""

    origin: int
    seq: int
    age_s: float
    edges: Edges

    def __post_init__(self) -> None:
        _check_rover_id(self.origin)
        if not 0 <= self.seq < SEQ_MODULUS:
            raise ValueError(f"seq {self.seq} does not fit 32 bits")
        if not self.age_s >= 0.0:
            raise ValueError(f"age {self.age_s} s is negative or NaN")
        ids = [neighbour for neighbour, _ in self.edges]
        if any(map(ge, ids, ids[1:])):
            raise ValueError("edges must be sorted by neighbour id without repeats")


def _order(new: LinkStateAdvert, held: LinkStateAdvert) -> int:
    """+1 when `new` supersedes `held`, 0 for a duplicate, -1 when it is older."""
    if new.seq == held.seq:
        if new.edges == held.edges:
            return 0
        return 1 if new.edges > held.edges else -1
    return 1 if seq_newer(new.seq, held.seq) else -1


@dataclass(slots=True)
class LinkStateCounters:
    """What a `LinkStateDb` did with the adverts it was handed."""

    received: int = 0
    accepted: int = 0
    duplicates: int = 0
    stale_dropped: int = 0  # older than the copy held (answered with that copy)
    too_old_dropped: int = 0  # age already past max_age_s on arrival
    expired: int = 0  # held entries removed by expire()
    restarts: int = 0  # own-origin adverts that made this rover jump its seq


@dataclass(slots=True)
class _Entry:
    advert: LinkStateAdvert
    received_at_s: float
    expires_at_s: float  # when its age passes max_age_s
    weights: dict[int, float]

    def age_s(self, now_s: float) -> float:
        return self.advert.age_s + (now_s - self.received_at_s)


class LinkStateDb:
    """One rover's link-state database: its own adverts and the newest one of every origin."""

    def __init__(
        self,
        rover_id: int,
        *,
        max_age_s: float,
        refresh_s: float,
        weight_rel_tol: float = 0.05,
        weight_abs_tol: float = 0.0,
    ) -> None:
        if rover_id != LISTENER_ID:
            _check_rover_id(rover_id)
        if not 0.0 < refresh_s < max_age_s:
            raise ValueError("need 0 < refresh_s < max_age_s, or live rovers would expire")
        self.rover_id = rover_id
        self.max_age_s = max_age_s
        self.refresh_s = refresh_s
        self.weight_rel_tol = weight_rel_tol
        self.weight_abs_tol = weight_abs_tol
        self._seq = 0
        self._own_edges: Edges = ()
        self._last_originated_s: float | None = None
        self._entries: dict[int, _Entry] = {}
        self._outgoing: dict[int, None] = {}  # origins to forward, in order, without repeats
        self._next_expiry_s = math.inf  # no entry of another origin expires before this
        self._counters = LinkStateCounters()
        self._shape = 0  # counts the changes of origins held or of an origin's neighbour ids

    @property
    def seq(self) -> int:
        """Sequence number of this rover's latest own advert (0 before the first)."""
        return self._seq

    @property
    def counters(self) -> LinkStateCounters:
        return replace(self._counters)

    @property
    def stale_dropped(self) -> int:
        """`counters.stale_dropped` without copying the counters (read per advert)."""
        return self._counters.stale_dropped

    @property
    def shape(self) -> int:
        """A number that changes whenever an origin comes or goes or an origin's neighbour
        ids change, and only then: what `graph()`'s nodes and edges depend on (weights
        aside). A refresh that only moves weights leaves it as it was."""
        return self._shape

    @property
    def origins(self) -> frozenset[int]:
        """Origins held, this rover's own included (expired ones until expire() runs)."""
        return frozenset(self._entries)

    def originate(self, neighbours: Mapping[int, float], now_s: float) -> LinkStateAdvert | None:
        """A new own advert when the neighbour list changed or a refresh is due, else None."""
        edges = self._edges_from(neighbours)
        last_s = self._last_originated_s
        due = last_s is None or now_s - last_s >= self.refresh_s
        if not due and self._same_edges(edges):
            return None
        if {n for n, _ in edges} - {n for n, _ in self._own_edges}:
            self._queue_all()  # a new neighbour may know none of what we hold
        return self._originate_edges(edges, now_s)

    def receive(self, advert: LinkStateAdvert, now_s: float, *, sender: int | None = None) -> bool:
        """Store and queue `advert` when it is newer than what is held; True if so.

        An own-origin advert newer than our own (we restarted) makes us re-originate above it.
        A stale advert queues our newer copy, so that its sender learns it; a stale advert
        sent by its own origin (`sender`, from the frame header) means that neighbour restarted
        with an empty database, so everything we hold is queued for it.
        """
        self._counters.received += 1
        if advert.age_s > self.max_age_s:
            self._counters.too_old_dropped += 1
            return False
        held = self._entries.get(advert.origin)
        if held is None or (advert.origin != self.rover_id and now_s > held.expires_at_s):
            order = 1  # absent, or aged out: counts as absent
        else:
            order = _order(advert, held.advert)
        if order == 0:
            self._counters.duplicates += 1
            return False
        if order < 0:
            self._counters.stale_dropped += 1
            if sender == advert.origin != self.rover_id:
                self._queue_all()
            self._outgoing[advert.origin] = None
            return False
        if advert.origin == self.rover_id:
            self._counters.restarts += 1
            self._seq = advert.seq
            self._originate_edges(self._own_edges, now_s)
            return True
        self._counters.accepted += 1
        self._store(advert, now_s)
        self._outgoing[advert.origin] = None
        return True

    def expire(self, now_s: float) -> list[int]:
        """Drop the entries of other origins older than max_age_s; returns those origins."""
        if now_s <= self._next_expiry_s:
            return []
        dropped = [
            origin
            for origin, entry in self._entries.items()
            if origin != self.rover_id and self._aged_out(entry, now_s)
        ]
        for origin in dropped:
            del self._entries[origin]
            self._outgoing.pop(origin, None)
        self._shape += len(dropped)
        self._counters.expired += len(dropped)
        self._next_expiry_s = min(
            (e.expires_at_s for o, e in self._entries.items() if o != self.rover_id),
            default=math.inf,
        )
        return dropped

    def take_outgoing(self, now_s: float) -> list[LinkStateAdvert]:
        """The adverts new since the last call, with their current ages, to send to neighbours."""
        outgoing = []
        for origin in self._outgoing:
            entry = self._entries.get(origin)
            if entry is None or self._aged_out(entry, now_s):
                continue
            outgoing.append(replace(entry.advert, age_s=entry.age_s(now_s)))
        self._outgoing.clear()
        return outgoing

    def covers(self, sender: int, now_s: float) -> bool:
        """True when every neighbour of ours (our latest advert) other than `sender` is a
        two-way neighbour of `sender` by the adverts held and not aged out: then whatever
        `sender` broadcast, each of our neighbours heard it from `sender` as we did, and
        passing it on over a broadcast radio tells nobody anything (self-pruning, as MANET
        broadcast does it). Unsure (no advert held, one aged out) counts as False."""
        held = self._entries.get(sender)
        if held is None or self._aged_out(held, now_s):
            return False
        theirs = held.weights
        for neighbour, _ in self._own_edges:
            if neighbour == sender:
                continue
            if neighbour not in theirs:
                return False
            entry = self._entries.get(neighbour)
            if entry is None or self._aged_out(entry, now_s) or sender not in entry.weights:
                return False
        return True

    def advert(self, origin: int) -> LinkStateAdvert | None:
        """The held advert of `origin` (with its age at receipt), or None."""
        entry = self._entries.get(origin)
        return None if entry is None else entry.advert

    def graph(self) -> nx.Graph[int]:
        """Origins held (call expire() first), edge {a, b} where both list each other, with
        weight = the mean of their two weights."""
        graph: nx.Graph[int] = nx.Graph()
        graph.add_nodes_from(self._entries)
        for (a, b), weight in self.edge_weights().items():
            graph.add_edge(a, b, weight=weight)
        return graph

    def edge_weights(self) -> dict[tuple[int, int], float]:
        """The edges of graph() as {(a, b): weight} with a < b, without building a graph."""
        edges = {}
        for a, entry_a in self._entries.items():
            for b, weight_ab in entry_a.weights.items():
                entry_b = self._entries.get(b)
                if a < b and entry_b is not None and a in entry_b.weights:
                    edges[a, b] = (weight_ab + entry_b.weights[a]) / 2.0
        return edges

    @staticmethod
    def _aged_out(entry: _Entry, now_s: float) -> bool:
        return now_s > entry.expires_at_s

    def _edges_from(self, neighbours: Mapping[int, float]) -> Edges:
        for neighbour, weight in neighbours.items():
            _check_rover_id(neighbour)
            if neighbour == self.rover_id:
                raise ValueError(f"rover {neighbour} cannot be its own neighbour")
            if not (math.isfinite(weight) and weight >= 0.0):
                raise ValueError(f"edge weight {weight} to {neighbour} is not finite and >= 0")
        return tuple(sorted((n, float(w)) for n, w in neighbours.items()))

    def _same_edges(self, edges: Edges) -> bool:
        if [n for n, _ in edges] != [n for n, _ in self._own_edges]:
            return False
        return all(
            math.isclose(new, old, rel_tol=self.weight_rel_tol, abs_tol=self.weight_abs_tol)
            for (_, new), (_, old) in zip(edges, self._own_edges, strict=True)
        )

    def _originate_edges(self, edges: Edges, now_s: float) -> LinkStateAdvert:
        self._seq = (self._seq + 1) % SEQ_MODULUS
        advert = LinkStateAdvert(self.rover_id, self._seq, 0.0, edges)
        self._own_edges = edges
        self._last_originated_s = now_s
        self._store(advert, now_s)
        self._outgoing[self.rover_id] = None
        return advert

    def _queue_all(self) -> None:
        self._outgoing.update(dict.fromkeys(self._entries))

    def _store(self, advert: LinkStateAdvert, now_s: float) -> None:
        expires_at_s = now_s - advert.age_s + self.max_age_s
        weights = dict(advert.edges)
        old = self._entries.get(advert.origin)
        if old is None or old.weights.keys() != weights.keys():
            self._shape += 1
        self._entries[advert.origin] = _Entry(advert, now_s, expires_at_s, weights)
        if advert.origin != self.rover_id:
            self._next_expiry_s = min(self._next_expiry_s, expires_at_s)


def mavlink_wire_bytes(advert: LinkStateAdvert) -> int:
    """Estimated bytes of `advert` as paged MAVLink 2 frames (see the constants above)."""
    edge_count = len(advert.edges)
    pages = max(1, math.ceil(edge_count / ADVERT_EDGES_PER_PAGE))
    frame_bytes = MAVLINK2_FRAME_OVERHEAD_BYTES + ADVERT_FIXED_PAYLOAD_BYTES
    return pages * frame_bytes + edge_count * ADVERT_EDGE_BYTES


class FloodingNetwork:
    """Synchronous rounds of flooding over a physical graph of rovers (for tests, benches).

    In a round every live rover expires old entries, originates if needed (its neighbours are
    its live neighbours in the physical graph, weighted by the edge's "weight", default 1.0),
    then every advert it has to send is delivered to each live neighbour. A dead rover neither
    sends nor receives.
    """

    def __init__(
        self,
        graph: nx.Graph[int],
        *,
        max_age_s: float,
        refresh_s: float,
        wire_bytes: Callable[[LinkStateAdvert], int] = mavlink_wire_bytes,
        weight_rel_tol: float = 0.05,
    ) -> None:
        self._max_age_s = max_age_s
        self._refresh_s = refresh_s
        self._wire_bytes = wire_bytes
        self._weight_rel_tol = weight_rel_tol
        self._graph: nx.Graph[int] = nx.Graph()
        self._dbs: dict[int, LinkStateDb] = {}
        self._live: set[int] = set()
        self._rounds = 0
        self._messages = 0
        self._bytes = 0
        self.set_graph(graph)

    @property
    def rounds(self) -> int:
        return self._rounds

    @property
    def messages(self) -> int:
        """Adverts delivered, one per advert per receiving neighbour."""
        return self._messages

    @property
    def bytes(self) -> int:
        """Sum of `wire_bytes` over the adverts delivered."""
        return self._bytes

    @property
    def live(self) -> frozenset[int]:
        return frozenset(self._live)

    def db(self, rover: int) -> LinkStateDb:
        return self._dbs[rover]

    def set_graph(self, graph: nx.Graph[int]) -> None:
        """Replace the physical graph; new rovers start live, rovers left out are killed."""
        for rover in graph:
            if rover not in self._dbs:
                self._dbs[rover] = self._new_db(rover)
                self._live.add(rover)
        self._live &= set(graph)
        self._graph = graph.copy()

    def kill(self, rover: int) -> None:
        self._live.discard(rover)

    def restart(self, rover: int) -> None:
        """Bring `rover` (back) to life with an empty database and seq 0."""
        self._dbs[rover] = self._new_db(rover)
        self._live.add(rover)

    def true_graph(self) -> nx.Graph[int]:
        return nx.Graph(self._graph.subgraph(self._live))

    def converged(self) -> bool:
        """Every live rover's graph() is true_graph(), weights within the tolerance."""
        truth = {
            (min(a, b), max(a, b)): float(weight)
            for a, b, weight in self.true_graph().edges(data="weight", default=1.0)
        }
        for rover in self._live:
            db, believed = self._dbs[rover], self._dbs[rover].edge_weights()
            if db.origins != self._live or believed.keys() != truth.keys():
                return False
            if not all(
                math.isclose(w, truth[e], rel_tol=self._weight_rel_tol) for e, w in believed.items()
            ):
                return False
        return True

    def round(self, now_s: float) -> int:
        """Run one round at time `now_s`; returns the adverts delivered in it."""
        outgoing: dict[int, list[LinkStateAdvert]] = {}
        for rover in sorted(self._live):
            db = self._dbs[rover]
            db.expire(now_s)
            db.originate(self._neighbours(rover), now_s)
            outgoing[rover] = db.take_outgoing(now_s)
        delivered = 0
        for rover, adverts in outgoing.items():
            receivers = [self._dbs[n].receive for n in self._graph.adj[rover] if n in self._live]
            for advert in adverts:
                for receive in receivers:
                    receive(advert, now_s, sender=rover)
                self._bytes += self._wire_bytes(advert) * len(receivers)
                delivered += len(receivers)
        self._rounds += 1
        self._messages += delivered
        return delivered

    def _neighbours(self, rover: int) -> dict[int, float]:
        return {
            n: float(data.get("weight", 1.0))
            for n, data in self._graph.adj[rover].items()
            if n in self._live
        }

    def _new_db(self, rover: int) -> LinkStateDb:
        return LinkStateDb(
            rover,
            max_age_s=self._max_age_s,
            refresh_s=self._refresh_s,
            weight_rel_tol=self._weight_rel_tol,
        )
