"""GCSRV_NEIGHBOUR_LIST: a rover's neighbour list <-> its pages on the wire.

Why this exists: a neighbour list has any length, a MAVLink payload at most 30 entries. This
module pages a `NeighbourList` out (SI units in, wire units out) and turns received pages back
into plain values, checking every field, and `NeighbourListAssembler` reassembles the pages
of one list (see paging.py for what is dropped and why).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from gcs_rv.protocol import units
from gcs_rv.protocol.dialect import load
from gcs_rv.protocol.errors import FieldValueError
from gcs_rv.protocol.model import NeighbourEntry, NeighbourList
from gcs_rv.protocol.paging import AssemblyStats, PageAssembler, PageRef

MSG_ID = 45000
PAGE_CAPACITY = 30
SEQ_MODULUS = 1 << 16
MAX_PAGES = 255


@dataclass(frozen=True, slots=True)
class NeighbourListPage:
    """One received page, decoded and checked."""

    rover_id: int
    time_boot_ms: int
    list_seq: int
    page: int
    page_count: int
    neighbours: tuple[NeighbourEntry, ...]
    yaw_rad: float | None = None


YAW_UNKNOWN = 0x7FFF  # INT16_MAX


def _pad(values: list[int]) -> list[int]:
    return values + [0] * (PAGE_CAPACITY - len(values))


def encode_neighbour_list(
    rover_id: int,
    t_s: float,
    neighbours: Sequence[NeighbourEntry],
    *,
    list_seq: int,
    yaw_rad: float | None = None,
) -> list[Any]:
    """The pages (pymavlink messages, not yet packed) of one neighbour list."""
    units.check_system_id("rover_id", rover_id)
    yaw = YAW_UNKNOWN if yaw_rad is None else units.bearing_to_cdeg(yaw_rad)
    time_ms = units.time_to_ms(t_s)
    seq = list_seq % SEQ_MODULUS
    chunks = [
        list(neighbours[i : i + PAGE_CAPACITY]) for i in range(0, len(neighbours), PAGE_CAPACITY)
    ] or [[]]
    if len(chunks) > MAX_PAGES:
        raise FieldValueError(f"{len(neighbours)} neighbours do not fit {MAX_PAGES} pages")
    cls = load().MAVLink_gcsrv_neighbour_list_message
    pages = []
    for index, chunk in enumerate(chunks):
        pages.append(
            cls(
                time_boot_ms=time_ms,
                list_seq=seq,
                rover_id=rover_id,
                page=index,
                page_count=len(chunks),
                count=len(chunk),
                neighbour_id=_pad([units.check_system_id("system_id", n.system_id) for n in chunk]),
                bearing=_pad([units.bearing_to_cdeg(n.bearing_rad) for n in chunk]),
                rssi=_pad([units.rssi_to_cdbm(n.rssi_dbm) for n in chunk]),
                distance=_pad([units.distance_to_cm(n.range_m) for n in chunk]),
                quality=_pad([units.quality_to_percent(n.quality) for n in chunk]),
                yaw=yaw,
            )
        )
    return pages


def decode_neighbour_page(msg: Any) -> NeighbourListPage:
    """Check and convert one received page; raises FieldValueError on an absurd field."""
    count = msg.count
    if count > PAGE_CAPACITY:
        raise FieldValueError(f"count {count} > {PAGE_CAPACITY}")
    if msg.page_count < 1 or msg.page >= msg.page_count:
        raise FieldValueError(f"page {msg.page} of {msg.page_count}")
    entries = tuple(
        NeighbourEntry(
            system_id=units.check_system_id("neighbour_id", msg.neighbour_id[i]),
            bearing_rad=units.bearing_from_cdeg(msg.bearing[i]),
            rssi_dbm=units.rssi_from_cdbm(msg.rssi[i]),
            range_m=units.distance_from_cm(msg.distance[i]),
            quality=units.quality_from_percent(msg.quality[i]),
        )
        for i in range(count)
    )
    return NeighbourListPage(
        rover_id=units.check_system_id("rover_id", msg.rover_id),
        time_boot_ms=msg.time_boot_ms,
        list_seq=msg.list_seq,
        page=msg.page,
        page_count=msg.page_count,
        neighbours=entries,
        yaw_rad=None if msg.yaw == YAW_UNKNOWN else units.bearing_from_cdeg(msg.yaw),
    )


class NeighbourListAssembler:
    """Feeds received pages; yields a NeighbourList once all pages of one list arrived."""

    def __init__(self, forget_after_s: float = 3.0) -> None:
        self._pages: PageAssembler[NeighbourListPage] = PageAssembler(SEQ_MODULUS, forget_after_s)

    @property
    def stats(self) -> AssemblyStats:
        return self._pages.stats

    def add(self, msg: Any, now_s: float) -> NeighbourList | None:
        """Add one GCSRV_NEIGHBOUR_LIST message; raises FieldValueError on a bad page."""
        return self.add_page(decode_neighbour_page(msg), now_s)

    def add_page(self, page: NeighbourListPage, now_s: float) -> NeighbourList | None:
        ref = PageRef(
            page.rover_id, page.list_seq, page.page, page.page_count, page.time_boot_ms, page
        )
        done = self._pages.add(ref, now_s)
        if done is None:
            return None
        return NeighbourList(
            rover_id=page.rover_id,
            t_s=page.time_boot_ms / 1000.0,
            list_seq=page.list_seq,
            neighbours=tuple(entry for p in done for entry in p.neighbours),
            yaw_rad=done[0].yaw_rad,
        )

    def forget(self, rover_id: int) -> None:
        self._pages.forget(rover_id)
