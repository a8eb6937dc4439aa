"""GCSRV_NEIGHBOUR_LIST: a rover's neighbour list <-> its pages on the wire.

Why this exists: a neighbour list has any length, a MAVLink payload at most 30 entries. This
module pages a `NeighbourList` out (SI units in, wire units out) and turns received pages back
into plain values, checking every field, and `NeighbourListAssembler` reassembles the pages
of one list (see paging.py for what is dropped and why).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import chain
from typing import Any, NamedTuple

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


class PageColumns(NamedTuple):
    """One received page, decoded and checked, its neighbours as parallel tuples (SI units):
    what the assembler keeps, with no `NeighbourEntry` built per neighbour."""

    rover_id: int
    time_boot_ms: int
    list_seq: int
    page: int
    page_count: int
    system_ids: tuple[int, ...]
    bearings_rad: tuple[float, ...]
    rssis_dbm: tuple[float, ...]
    ranges_m: tuple[float | None, ...]
    qualities: tuple[float, ...]
    yaw_rad: float | None


class NeighbourColumns(NamedTuple):
    """A complete received list, its neighbours as parallel tuples (entry i is
    `system_ids[i]`, `bearings_rad[i]`, ...): a `NeighbourList` without a `NeighbourEntry` per
    neighbour, for a receiver that builds its own values from the columns (the station). A
    named tuple, not a frozen dataclass: one is built for every list received, and a frozen
    dataclass's `__init__` costs three times as much."""

    rover_id: int
    t_s: float
    list_seq: int
    system_ids: tuple[int, ...]
    bearings_rad: tuple[float, ...]
    rssis_dbm: tuple[float, ...]
    ranges_m: tuple[float | None, ...]
    qualities: tuple[float, ...]
    yaw_rad: float | None = None

    def entries(self) -> tuple[NeighbourEntry, ...]:
        return tuple(
            map(
                NeighbourEntry,
                self.system_ids,
                self.bearings_rad,
                self.rssis_dbm,
                self.ranges_m,
                self.qualities,
            )
        )

    def to_list(self) -> NeighbourList:
        return NeighbourList(self.rover_id, self.t_s, self.list_seq, self.entries(), self.yaw_rad)


def decode_page_columns(msg: Any) -> PageColumns:
    """Check and convert one received page; raises FieldValueError on an absurd field.

    The column forms of units.py's checks and conversions, inlined: this runs for every list
    the station receives (tests/protocol hold it to the per-entry decoders)."""
    count = msg.count
    if count > PAGE_CAPACITY:
        raise FieldValueError(f"count {count} > {PAGE_CAPACITY}")
    page, page_count = msg.page, msg.page_count
    if page_count < 1 or page >= page_count:
        raise FieldValueError(f"page {page} of {page_count}")
    rover_id = units.check_system_id("rover_id", msg.rover_id)
    yaw = msg.yaw
    yaw_rad = None if yaw == YAW_UNKNOWN else units.bearing_from_cdeg(yaw)
    if not count:
        return PageColumns(
            rover_id, msg.time_boot_ms, msg.list_seq, page, page_count, (), (), (), (), (), yaw_rad
        )
    ids = msg.neighbour_id[:count]
    cdeg = msg.bearing[:count]
    percent = msg.quality[:count]
    if not (min(ids) >= 1 and max(ids) <= units.MAX_SYSTEM_ID):
        raise FieldValueError(f"neighbour_id must be in 1-{units.MAX_SYSTEM_ID}, got {ids}")
    if not (min(cdeg) >= -18000 and max(cdeg) <= 18000):
        raise FieldValueError(f"bearing outside [-18000, 18000] cdeg in {cdeg}")
    if not (min(percent) >= 0 and max(percent) <= 100):
        raise FieldValueError(f"quality outside [0, 100] % in {percent}")
    pi, k, unknown = math.pi, units.RAD_PER_CDEG, units.UINT16_MAX
    return PageColumns(
        rover_id,
        msg.time_boot_ms,
        msg.list_seq,
        page,
        page_count,
        tuple(ids),
        tuple([pi if c == 18000 or c == -18000 else c * k for c in cdeg]),
        tuple([c / 100.0 for c in msg.rssi[:count]]),
        tuple([None if c == unknown else c / 100.0 for c in msg.distance[:count]]),
        tuple([p / 100.0 for p in percent]),
        yaw_rad,
    )


def decode_neighbour_page(msg: Any) -> NeighbourListPage:
    """Check and convert one received page; raises FieldValueError on an absurd field."""
    c = decode_page_columns(msg)
    return NeighbourListPage(
        rover_id=c.rover_id,
        time_boot_ms=c.time_boot_ms,
        list_seq=c.list_seq,
        page=c.page,
        page_count=c.page_count,
        neighbours=tuple(
            map(NeighbourEntry, c.system_ids, c.bearings_rad, c.rssis_dbm, c.ranges_m, c.qualities)
        ),
        yaw_rad=c.yaw_rad,
    )


def _page_columns(page: NeighbourListPage) -> PageColumns:
    n = page.neighbours
    return PageColumns(
        page.rover_id,
        page.time_boot_ms,
        page.list_seq,
        page.page,
        page.page_count,
        tuple(e.system_id for e in n),
        tuple(e.bearing_rad for e in n),
        tuple(e.rssi_dbm for e in n),
        tuple(e.range_m for e in n),
        tuple(e.quality for e in n),
        page.yaw_rad,
    )


def _joined(pages: list[PageColumns], column: str) -> tuple[Any, ...]:
    if len(pages) == 1:
        return getattr(pages[0], column)  # type: ignore[no-any-return]
    return tuple(chain.from_iterable(getattr(p, column) for p in pages))


class NeighbourListAssembler:
    """Feeds received pages; yields a NeighbourList once all pages of one list arrived."""

    def __init__(self, forget_after_s: float = 3.0) -> None:
        self._pages: PageAssembler[PageColumns] = PageAssembler(SEQ_MODULUS, forget_after_s)

    @property
    def stats(self) -> AssemblyStats:
        return self._pages.stats

    def add(self, msg: Any, now_s: float) -> NeighbourList | None:
        """Add one GCSRV_NEIGHBOUR_LIST message; raises FieldValueError on a bad page."""
        done = self.add_columns(msg, now_s)
        return None if done is None else done.to_list()

    def add_columns(self, msg: Any, now_s: float) -> NeighbourColumns | None:
        """`add`, the list given as columns (no `NeighbourEntry` built)."""
        return self._add(decode_page_columns(msg), now_s)

    def add_page_columns(self, page: PageColumns, now_s: float) -> NeighbourColumns | None:
        """`add_columns` of a page already decoded (and checked) as columns."""
        return self._add(page, now_s)

    def whole_adder(self) -> Callable[[int, int, float], bool]:
        """`add_whole(rover_id, list_seq, now_s)`: the assembler's bookkeeping of a one-page
        list whose page the caller keeps; is it delivered (`_add` of page 0 of 1)?"""
        return self._pages.add_whole

    def add_page(self, page: NeighbourListPage, now_s: float) -> NeighbourList | None:
        done = self._add(_page_columns(page), now_s)
        return None if done is None else done.to_list()

    def _add(self, page: PageColumns, now_s: float) -> NeighbourColumns | None:
        if page.page_count == 1:  # the usual list: one page, no set to keep
            if not self._pages.add_whole(page.rover_id, page.list_seq, now_s):
                return None
            return NeighbourColumns(
                page.rover_id,
                page.time_boot_ms / 1000.0,
                page.list_seq,
                page.system_ids,
                page.bearings_rad,
                page.rssis_dbm,
                page.ranges_m,
                page.qualities,
                page.yaw_rad,
            )
        ref = PageRef(
            page.rover_id, page.list_seq, page.page, page.page_count, page.time_boot_ms, page
        )
        done = self._pages.add(ref, now_s)
        if done is None:
            return None
        return NeighbourColumns(
            page.rover_id,
            page.time_boot_ms / 1000.0,
            page.list_seq,
            _joined(done, "system_ids"),
            _joined(done, "bearings_rad"),
            _joined(done, "rssis_dbm"),
            _joined(done, "ranges_m"),
            _joined(done, "qualities"),
            done[0].yaw_rad,
        )

    def forget(self, rover_id: int) -> None:
        self._pages.forget(rover_id)
