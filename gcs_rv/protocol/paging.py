"""Reassembly of paged lists (neighbour lists, link-state advertisements).

Why this exists: a list longer than one 255-byte payload travels as pages that share a
sequence number, over a lossy link that may drop, duplicate or reorder datagrams. This
assembler delivers a list exactly once, only when every page of one sequence arrived, and
drops the rest cleanly: a set overtaken by a newer sequence (incomplete), pages of an older
sequence (stale), repeats (duplicate) and pages that disagree with their set (inconsistent).
State is one partial set per source, so memory is bounded by the number of sources. Time
comes in as `now_s` so tests drive it with a fake clock.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Generic, TypeVar

from gcs_rv.protocol.errors import FieldValueError

P = TypeVar("P")


@dataclass(frozen=True, slots=True)
class PageRef(Generic[P]):
    """What the assembler needs to know of one page; `meta` must agree across a set."""

    source: int
    seq: int
    index: int
    count: int
    meta: object
    page: P


@dataclass(slots=True)
class AssemblyStats:
    """What happened to pages so far (counters only ever grow)."""

    completed: int = 0
    duplicate: int = 0
    stale: int = 0
    incomplete: int = 0
    inconsistent: int = 0


@dataclass(slots=True)
class _Partial(Generic[P]):
    seq: int
    count: int
    meta: object
    pages: dict[int, P] = field(default_factory=dict)


@dataclass(slots=True)
class _Source(Generic[P]):
    last_seen_s: float
    delivered_seq: int | None = None
    partial: _Partial[P] | None = None


def is_newer(seq: int, than: int, modulus: int) -> bool:
    """Serial-number arithmetic (RFC 1982): `seq` is after `than` modulo `modulus`."""
    return 0 < (seq - than) % modulus < modulus // 2


class PageAssembler(Generic[P]):
    """Collects pages per source; `add` returns the ordered pages of a completed set."""

    def __init__(self, seq_modulus: int, forget_after_s: float = 3.0) -> None:
        self._modulus = seq_modulus
        self._forget_after_s = forget_after_s
        self._sources: dict[int, _Source[P]] = {}
        self.stats = AssemblyStats()

    def add(self, ref: PageRef[P], now_s: float) -> list[P] | None:
        if ref.count < 1 or not 0 <= ref.index < ref.count:
            raise FieldValueError(f"page {ref.index} of {ref.count} is not a valid page")
        src = self._sources.get(ref.source)
        if src is None or now_s - src.last_seen_s > self._forget_after_s:
            # A silent source is forgotten, so a rebooted sender that restarts its
            # sequence numbers is heard again after forget_after_s.
            src = self._sources[ref.source] = _Source(last_seen_s=now_s)
        src.last_seen_s = now_s
        if src.delivered_seq is not None:
            if ref.seq == src.delivered_seq:
                self.stats.duplicate += 1
                return None
            if not is_newer(ref.seq, src.delivered_seq, self._modulus):
                self.stats.stale += 1
                return None
        part = src.partial
        if part is not None and part.seq != ref.seq:
            if not is_newer(ref.seq, part.seq, self._modulus):
                self.stats.stale += 1
                return None
            self.stats.incomplete += 1
            part = src.partial = None
        if part is None:
            part = src.partial = _Partial(ref.seq, ref.count, ref.meta)
        elif part.count != ref.count or part.meta != ref.meta:
            self.stats.inconsistent += 1
            src.partial = None
            return None
        if ref.index in part.pages:
            self.stats.duplicate += 1
            return None
        part.pages[ref.index] = ref.page
        if len(part.pages) < part.count:
            return None
        src.partial = None
        src.delivered_seq = ref.seq
        self.stats.completed += 1
        return [part.pages[i] for i in range(part.count)]

    def add_whole(self, source: int, seq: int, now_s: float) -> bool:
        """`add` of a set of one page (page 0 of 1), with no `PageRef` built: is it delivered
        (the caller has the page)? The same checks and counts as `add`."""
        src = self._sources.get(source)
        if src is None or now_s - src.last_seen_s > self._forget_after_s:
            src = self._sources[source] = _Source(last_seen_s=now_s)
        src.last_seen_s = now_s
        delivered = src.delivered_seq
        if delivered is not None:
            if seq == delivered:
                self.stats.duplicate += 1
                return False
            if not is_newer(seq, delivered, self._modulus):
                self.stats.stale += 1
                return False
        part = src.partial
        if part is not None:
            if part.seq == seq:  # a partial set is never of one page: it disagrees
                self.stats.inconsistent += 1
                src.partial = None
                return False
            if not is_newer(seq, part.seq, self._modulus):
                self.stats.stale += 1
                return False
            self.stats.incomplete += 1
            src.partial = None
        src.delivered_seq = seq
        self.stats.completed += 1
        return True

    def forget(self, source: int) -> None:
        """Drop all state of a source (for instance when the registry marks it lost)."""
        self._sources.pop(source, None)
