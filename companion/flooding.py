"""Algorithm 2 between companions: the core's link-state database on the wire (sans-IO).

Why this exists: `gcs_rv.core.linkstate.LinkStateDb` is the algorithm (flooding with sequence
numbers, ages, two-way check and expiry) and knows nothing of MAVLink; the wire carries
GCSRV_LINK_STATE pages (`gcs_rv.protocol`). This is the one place that converts between the
two advert types (edge tuples vs LinkStateEdge) and that runs a flooding round:

    round(neighbours, now_s): expire, originate if N_i changed or a refresh is due,
                              and return the pages of every advert new since the last round
    receive(msg, sender, now_s): reassemble pages, hand complete adverts to the database

The companion sends a round's pages to the other companions (the radio) and, so that the
station knows edges between rovers it cannot hear, to the station too. What arrives between
rounds is passed on at once (`flush`, a quarter round later, to batch what arrives
together), as OSPF floods: a change then crosses the graph in diam(G) hops of network
latency rather than diam(G) rounds, which stays the bound when rounds are all there is. It
also remembers the round in which its own neighbour set last changed and the round in which
its graph last changed, which is what "converges within diam(G) rounds" is measured by.
"""

from __future__ import annotations

import re
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

from gcs_rv.core import linkstate as core
from gcs_rv.protocol import (
    FieldValueError,
    LinkStateAdvert,
    LinkStateAssembler,
    LinkStateEdge,
    encode_link_state,
    load_dialect,
)

LINK_STATE_MSG_ID = 45002


@cache
def _payload_offsets() -> dict[str, int]:
    """Byte offset of each GCSRV_LINK_STATE field in its payload, from the generated class
    (MAVLink 2 orders fields by size, so they are not in the XML's order)."""
    cls = load_dialect().MAVLink_gcsrv_link_state_message
    tokens = re.findall(r"(\d*)([a-zA-Z])", cls.unpacker.format.lstrip("<"))
    offsets, at = {}, 0
    for name, (count, code) in zip(cls.ordered_fieldnames, tokens, strict=True):
        offsets[name] = at
        at += struct.calcsize(f"<{count}{code}")
    return offsets


_F32 = struct.Struct("<f")


def as_float32(value: float) -> float:
    """`value` as GCSRV_LINK_STATE carries a weight (float32). The database compares adverts
    of one seq by their edges, so an origin that held float64 weights took each copy of its
    own advert passed back by a neighbour for a newer one and re-originated: a storm the
    radio's raw-payload prefilter hid (docs/benchmarks.md, Bandwidth)."""
    try:
        return float(_F32.unpack(_F32.pack(value))[0])
    except OverflowError:
        return value  # past float32's range: the encoder refuses it, as before


def to_wire(advert: core.LinkStateAdvert) -> LinkStateAdvert:
    return LinkStateAdvert(
        origin=advert.origin,
        seq=advert.seq,
        age_s=advert.age_s,
        edges=tuple(LinkStateEdge(n, w) for n, w in advert.edges),
    )


def from_wire(advert: LinkStateAdvert) -> core.LinkStateAdvert | None:
    """The core's advert (edges sorted by id); None if the edges repeat a neighbour or
    list the origin itself (a malformed list is dropped whole: no edge of it is believed)."""
    if any(e.neighbour_id == advert.origin for e in advert.edges):
        return None
    edges = tuple(sorted((e.neighbour_id, float(e.weight)) for e in advert.edges))
    try:
        return core.LinkStateAdvert(advert.origin, advert.seq, advert.age_s, edges)
    except ValueError:
        return None


@dataclass(frozen=True, slots=True)
class FloodConfig:
    period_s: float = 1.0  # one round of Algorithm 2 (the paper's 1 Hz topology update)
    refresh_s: float = 5.0  # re-originate an unchanged list this often
    max_age_s: float = 15.0  # an advert older than this is dropped: its rover is gone
    weight_abs_tol_m: float = 0.1  # a range that moved less than this is no change to flood
    # Self-pruning: an advert heard from a rover whose two-way neighbours include all of ours
    # is not passed on over the radio (each of ours heard that broadcast too); it still goes
    # to the station. The paper's Algorithm 2 passes every new advert on: prune=False.
    prune: bool = False
    # max_age_s must outlast a refresh crossing the graph, refresh_s + (diam(G) + 1) *
    # period_s, or the far side sees a live origin blink out just before its refresh lands.

    def __post_init__(self) -> None:
        if self.period_s <= 0:
            raise ValueError("period_s must be positive")
        if not 0 < self.refresh_s < self.max_age_s:
            raise ValueError("need 0 < refresh_s < max_age_s")


@dataclass(slots=True)
class FloodCounters:
    rounds: int = 0
    adverts_sent: int = 0
    pages_received: int = 0
    bad_pages: int = 0
    malformed_adverts: int = 0
    own_echoes: int = 0
    copies_skipped: int = 0  # pages of an advert held already, dropped before decoding
    adverts_pruned: int = 0  # new adverts not passed on over the radio (`FloodConfig.prune`)


class Flooder:
    """One companion's side of Algorithm 2."""

    def __init__(self, rover_id: int, config: FloodConfig) -> None:
        self.rover_id = rover_id
        self.config = config
        self.db = core.LinkStateDb(
            rover_id,
            max_age_s=config.max_age_s,
            refresh_s=config.refresh_s,
            weight_abs_tol=config.weight_abs_tol_m,
        )
        self._pages = LinkStateAssembler(forget_after_s=config.max_age_s)
        self.counters = FloodCounters()
        self._own_ids: frozenset[int] = frozenset()
        self._graph_key: tuple[frozenset[int], frozenset[tuple[int, int]]] = (
            frozenset(),
            frozenset(),
        )
        self._graph_shape = self.db.shape  # the database's shape the key was computed at
        # origins whose advert, new since the last flush, came from a rover that covers us
        self._pruned: set[int] = set()
        self._station_only: dict[int, core.LinkStateAdvert] = {}  # pruned, for the station
        self.round_index = 0  # the index of the latest round run
        self.own_changed_round: int | None = None
        self._graph_changed_round: int | None = None

    def round(self, neighbours: Mapping[int, float], now_s: float, index: int) -> list[Any]:
        """Run round `index` (rounds of all companions share the index of the same time)."""
        self._note_graph()  # what arrived since the last round changed it in that round
        self.round_index = index
        self.counters.rounds += 1
        self.db.expire(now_s)
        # as the wire carries them: a float64 range would come back from a neighbour as a
        # float32 copy of the same seq that reads as another advert (see `as_float32`)
        wire = {n: as_float32(w) for n, w in neighbours.items()}
        self.db.originate(wire, now_s)
        ids = frozenset(neighbours)
        if ids != self._own_ids:
            if ids - self._own_ids:
                self._pruned.clear()  # a new neighbour is sent everything held (the database)
            self._own_ids = ids
            self.own_changed_round = index
        return self.flush(now_s)

    def flush(self, now_s: float) -> list[Any]:
        """The pages of every advert to pass on over the radio now (new since the last flush).
        Pruned adverts wait for `take_station_only` (the latest of each origin)."""
        radio = []
        for advert in self.db.take_outgoing(now_s):
            if advert.origin in self._pruned:
                self._station_only[advert.origin] = advert
                self.counters.adverts_pruned += 1
            else:
                radio.append(advert)
        self._pruned.clear()
        self.counters.adverts_sent += len(radio)
        return [page for advert in radio for page in encode_link_state(to_wire(advert))]

    def take_station_only(self) -> list[Any]:
        """The pages of the adverts pruned from the radio since the last call: the station
        hears every new advert from every companion that reaches it, pruned or not."""
        adverts, self._station_only = self._station_only, {}
        return [page for advert in adverts.values() for page in encode_link_state(to_wire(advert))]

    def receive(self, msg: Any, sender: int, now_s: float) -> bool:
        """One GCSRV_LINK_STATE page heard from companion `sender` (the frame's source);
        True when it completed an advert, which may have left something to pass on (a newer
        advert to forward, or our newer copy for a sender that sent a stale one): `flush`."""
        self.counters.pages_received += 1
        if sender == self.rover_id:
            self.counters.own_echoes += 1  # our own broadcast, heard back
            return False
        try:
            advert = self._pages.add(msg, now_s)
        except FieldValueError:
            self.counters.bad_pages += 1
            return False
        if advert is None:
            return False
        converted = from_wire(advert)
        if converted is None:
            self.counters.malformed_adverts += 1
            return False
        stale_before = self.db.stale_dropped
        if self.db.receive(converted, now_s, sender=sender):
            origin = converted.origin
            if self.config.prune and origin != self.rover_id and self.db.covers(sender, now_s):
                self._pruned.add(origin)
            else:
                self._pruned.discard(origin)
        elif self.db.stale_dropped != stale_before:
            self._pruned.clear()  # a stale copy is answered, maybe with everything held
        return True

    def already_held(self, sender: int, payload: bytes) -> bool:
        """True when a GCSRV_LINK_STATE payload (raw bytes, not yet decoded or checked) from
        companion `sender` would change nothing: a page of the advert held (one more copy
        from another neighbour) or of an older one that a neighbour passes on while the
        newer one is still on its way. In a dense fleet every advert arrives once from each
        neighbour; skipping these before pymavlink decodes them is most of what Algorithm 2
        costs. Decoded still: anything newer, and an older advert sent by its own origin
        (that rover restarted: it must be told its newer copy, see gcs_rv.core.linkstate).
        Given up with it: answering an older copy passed on by a third rover with ours; on a
        broadcast radio that rover hears the newer one from its other neighbours, and the
        refresh repairs a loss."""
        at = _payload_offsets()
        if len(payload) <= at["origin"]:
            return False
        origin = payload[at["origin"]]
        held = self.db.advert(origin)
        if held is None:
            return False
        seq = int.from_bytes(payload[at["seq"] : at["seq"] + 4], "little")
        if seq != held.seq and (sender == origin or not core.seq_newer(held.seq, seq)):
            return False
        self.counters.copies_skipped += 1
        return True

    def _note_graph(self) -> None:
        """Recompute the graph's key if the database's shape changed (it costs O(edges), so
        not at every advert: at the next round or when someone looks; and not when a refresh
        only moved weights, which leaves nodes and edges as they were)."""
        if self.db.shape == self._graph_shape:
            return
        self._graph_shape = self.db.shape
        edges = frozenset(self.db.edge_weights())
        key = (self.db.origins, edges)
        if key != self._graph_key:
            self._graph_key = key
            self._graph_changed_round = self.round_index

    @property
    def nodes(self) -> frozenset[int]:
        self._note_graph()
        return self._graph_key[0]

    @property
    def edges(self) -> frozenset[tuple[int, int]]:
        """The graph's edges (a, b) with a < b: where both ends list each other."""
        self._note_graph()
        return self._graph_key[1]

    @property
    def graph_changed_round(self) -> int | None:
        """The round in which the graph last changed (None: never)."""
        self._note_graph()
        return self._graph_changed_round
