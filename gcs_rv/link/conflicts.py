"""System id conflicts: two sources (remote addresses) that speak as one (system, component).

Why this exists: a MAVLink system id is a claim, not a proof. A second device configured
with a rover's id, or a spoofer, sends as that rover from another address, and the link
would route to whichever spoke last and believe both. This tracker tells a restart (the old
source falls silent, a new one takes over: normal, e.g. a companion restarted on a new
port) from a conflict (both keep speaking): a conflict is the older source speaking again
after the newer one first spoke. Order of arrival decides, not time, so no clock is needed.
A conflict stays until the operator trusts one source; from then on the others' frames for
that key are refused. Sans-IO: peers are opaque hashable ids.
"""

from __future__ import annotations

import enum
from collections.abc import Hashable
from dataclasses import dataclass

VehicleKey = tuple[int, int]  # (system id, component id)
PeerId = Hashable


class Verdict(enum.Enum):
    OK = "ok"
    NEW_CONFLICT = "new conflict"  # this message revealed a conflict (deliver, flag)
    REFUSED = "refused"  # from a source other than the one the operator trusts


# Verdict.OK as a module constant: an enum member read off its class costs ~0.11 us (the
# enum's class lookup), twice a frame at 1000 frames a tick
OK = Verdict.OK


@dataclass(frozen=True, slots=True)
class SourceConflict:
    """Two or more sources claim one (system, component)."""

    key: VehicleKey
    peers: tuple[PeerId, ...]


@dataclass(slots=True)
class _Seen:
    first: int
    last: int


class SourceConflicts:
    """Feed every delivered message's (key, peer) to `observe`."""

    def __init__(self, max_sources_per_key: int = 8) -> None:
        self._max = max_sources_per_key
        self._order = 0
        self._sources: dict[VehicleKey, dict[PeerId, _Seen]] = {}
        self._conflicted: dict[VehicleKey, SourceConflict] = {}
        self._trusted: dict[VehicleKey, PeerId] = {}

    def observe(self, key: VehicleKey, peer: PeerId) -> Verdict:
        sources = self._sources.get(key)
        if sources is not None and len(sources) == 1:  # the usual case, once per frame:
            seen = sources.get(peer)  # a key with sources is not trusted (`trust` drops
            if seen is not None:  # them), and one with a single source not conflicted
                seen.last = self._order = self._order + 1
                return OK
        trusted = self._trusted.get(key)
        if trusted is not None:
            return OK if peer == trusted else Verdict.REFUSED
        order = self._order = self._order + 1
        sources = self._sources.get(key)
        if sources is None:
            sources = self._sources[key] = {}
        seen = sources.get(peer)
        if seen is None:
            if len(sources) >= self._max:  # bounded: forget the longest silent
                del sources[min(sources, key=lambda p: sources[p].last)]
            seen = sources[peer] = _Seen(order, order)
        seen.last = order
        if key in self._conflicted:
            if peer not in self._conflicted[key].peers:
                self._conflicted[key] = SourceConflict(key, (*self._conflicted[key].peers, peer))
            return OK
        if len(sources) == 1:  # the usual case: this peer alone speaks for the key
            return OK
        for other, o in sources.items():
            if other == peer:
                continue
            older, newer = (seen, o) if seen.first < o.first else (o, seen)
            if older.last > newer.first:
                self._conflicted[key] = SourceConflict(key, (other, peer))
                return Verdict.NEW_CONFLICT
        return OK

    def conflicted(self, system_id: int) -> bool:
        """Is any component of this system claimed by two sources (and not yet resolved)?"""
        return not self.unconflicted(system_id)

    def conflicted_systems(self) -> set[int]:
        """The systems `conflicted` says yes for (one set a tick, not one call a rover)."""
        return {key[0] for key in self._conflicted}

    def unconflicted(self, system_id: int) -> bool:
        """`not conflicted(system_id)`: the station asks it of every list it receives (one
        call a list at 1000 rovers), so the usual answer, no conflict at all, comes at once."""
        return not self._conflicted or system_id not in self.conflicted_systems()

    def key_conflicted(self, key: VehicleKey) -> bool:
        return key in self._conflicted

    def conflicts(self) -> list[SourceConflict]:
        return list(self._conflicted.values())

    def trust(self, key: VehicleKey, peer: PeerId) -> None:
        """The operator's decision: only `peer` speaks for `key` from now on."""
        self._trusted[key] = peer
        self._conflicted.pop(key, None)
        self._sources.pop(key, None)

    def trusted(self, key: VehicleKey) -> PeerId | None:
        return self._trusted.get(key)
