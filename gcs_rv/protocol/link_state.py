"""GCSRV_LINK_STATE: a link-state advertisement <-> its pages on the wire.

Why this exists: Algorithm 2 floods each origin's edges with a sequence number and an age
(as OSPF does). An origin may have more edges than one payload holds (49), so the
advertisement is paged like the neighbour list. Pages of one advertisement may reach a rover
through different forwarders with different ages, so the age of a reassembled advertisement
is the oldest of its pages, and the age is not part of what pages must agree on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from gcs_rv.protocol import units
from gcs_rv.protocol.dialect import load
from gcs_rv.protocol.errors import FieldValueError
from gcs_rv.protocol.model import LinkStateAdvert, LinkStateEdge
from gcs_rv.protocol.paging import AssemblyStats, PageAssembler, PageRef

MSG_ID = 45002
PAGE_CAPACITY = 49
SEQ_MODULUS = 1 << 32
MAX_PAGES = 255


@dataclass(frozen=True, slots=True)
class LinkStatePage:
    """One received page, decoded and checked."""

    origin: int
    seq: int
    age_s: float
    page: int
    page_count: int
    edges: tuple[LinkStateEdge, ...]


def _pad(values: list[Any], fill: float) -> list[Any]:
    return values + [fill] * (PAGE_CAPACITY - len(values))


def encode_link_state(advert: LinkStateAdvert) -> list[Any]:
    """The pages (pymavlink messages, not yet packed) of one advertisement."""
    units.check_system_id("origin", advert.origin)
    age_ds = units.age_to_ds(advert.age_s)
    edges: Sequence[LinkStateEdge] = advert.edges
    chunks = [list(edges[i : i + PAGE_CAPACITY]) for i in range(0, len(edges), PAGE_CAPACITY)] or [
        []
    ]
    if len(chunks) > MAX_PAGES:
        raise FieldValueError(f"{len(edges)} edges do not fit {MAX_PAGES} pages")
    cls = load().MAVLink_gcsrv_link_state_message
    return [
        cls(
            seq=advert.seq % SEQ_MODULUS,
            age=age_ds,
            origin=advert.origin,
            page=index,
            page_count=len(chunks),
            count=len(chunk),
            neighbour_id=_pad([units.check_system_id("edge", e.neighbour_id) for e in chunk], 0),
            weight=_pad([units.check_weight(e.weight) for e in chunk], 0.0),
        )
        for index, chunk in enumerate(chunks)
    ]


def decode_link_state_page(msg: Any) -> LinkStatePage:
    """Check and convert one received page; raises FieldValueError on an absurd field."""
    count = msg.count
    if count > PAGE_CAPACITY:
        raise FieldValueError(f"count {count} > {PAGE_CAPACITY}")
    if msg.page_count < 1 or msg.page >= msg.page_count:
        raise FieldValueError(f"page {msg.page} of {msg.page_count}")
    edges = tuple(
        LinkStateEdge(
            neighbour_id=units.check_system_id("neighbour_id", msg.neighbour_id[i]),
            weight=units.check_weight(msg.weight[i]),
        )
        for i in range(count)
    )
    return LinkStatePage(
        origin=units.check_system_id("origin", msg.origin),
        seq=msg.seq,
        age_s=msg.age / 10.0,
        page=msg.page,
        page_count=msg.page_count,
        edges=edges,
    )


class LinkStateAssembler:
    """Feeds received pages; yields a LinkStateAdvert once all pages of one seq arrived."""

    def __init__(self, forget_after_s: float = 10.0) -> None:
        self._pages: PageAssembler[LinkStatePage] = PageAssembler(SEQ_MODULUS, forget_after_s)

    @property
    def stats(self) -> AssemblyStats:
        return self._pages.stats

    def add(self, msg: Any, now_s: float) -> LinkStateAdvert | None:
        """Add one GCSRV_LINK_STATE message; raises FieldValueError on a bad page."""
        return self.add_page(decode_link_state_page(msg), now_s)

    def add_page(self, page: LinkStatePage, now_s: float) -> LinkStateAdvert | None:
        ref = PageRef(page.origin, page.seq, page.page, page.page_count, None, page)
        done = self._pages.add(ref, now_s)
        if done is None:
            return None
        return LinkStateAdvert(
            origin=page.origin,
            seq=page.seq,
            age_s=max(p.age_s for p in done),
            edges=tuple(edge for p in done for edge in p.edges),
        )

    def forget(self, origin: int) -> None:
        self._pages.forget(origin)
