"""GCSRV_NEIGHBOUR_LIST pages as bytes: checked one by one, decoded many at once.

Why this exists: at 1000 rovers the station receives a list per rover per tick, and building
a pymavlink message and a tuple per column for each one cost more than the rest of the
receive. Here a page stays its payload (the link's raw lane, gcs_rv/link/codec.py): the
validator's rules are checked on the bytes as they arrive (`check_payload`, the same outcome
as validate.check_neighbour_page on the decoded message), and the pages kept are decoded
together by one structured dtype over their joined payloads (`decode_payloads`), with the
conversions of `decode_page_columns` done as array operations (the same doubles: the same
IEEE operations on the same integers). `page_columns` cuts one page's `PageColumns` out, for
the pages that go the assembler's way (lists of more than one page).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from gcs_rv.protocol import units
from gcs_rv.protocol.neighbour_list import PAGE_CAPACITY, YAW_UNKNOWN, PageColumns

# the payload in wire order (MAVLink 2 sorts the base fields by size; yaw is an extension)
PAYLOAD = np.dtype(
    [
        ("time_boot_ms", "<u4"),
        ("list_seq", "<u2"),
        ("bearing", "<i2", PAGE_CAPACITY),
        ("rssi", "<i2", PAGE_CAPACITY),
        ("distance", "<u2", PAGE_CAPACITY),
        ("rover_id", "u1"),
        ("page", "u1"),
        ("page_count", "u1"),
        ("count", "u1"),
        ("neighbour_id", "u1", PAGE_CAPACITY),
        ("quality", "u1", PAGE_CAPACITY),
        ("yaw", "<i2"),
    ]
)
SIZE = PAYLOAD.itemsize  # 252
_AT: dict[str, int] = {name: int(v[1]) for name, v in (PAYLOAD.fields or {}).items()}
ROVER_ID_AT: int = _AT["rover_id"]
_IDS_AT: int = _AT["neighbour_id"]
_QUALITY_AT: int = _AT["quality"]
_BEARING_AT: int = _AT["bearing"]
_PAGE_AT, _PAGES_AT, _COUNT_AT = ROVER_ID_AT + 1, ROVER_ID_AT + 2, ROVER_ID_AT + 3
_ZEROS = bytes(SIZE)
# the zeros that make a payload of each length up to SIZE: looked up, not sliced, per page
_PADS = [_ZEROS[n:] for n in range(SIZE + 1)]

Payload = bytes | bytearray
F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]


def time_boot_ms(payload: Payload) -> int:
    return int.from_bytes(payload[:4], "little")  # (little-endian: trimmed zeros are high)


def _byte_in(lo: int, hi: int) -> bytes:
    """A regex class of one byte in lo..hi."""
    return b"[" + re.escape(bytes([lo])) + b"-" + re.escape(bytes([hi])) + b"]"


# A bearing, int16 little-endian in -18000..18000 (0xB9B0..0x4650): a high byte of 0x00-0x45
# or 0xBA-0xFF (one class, one branch: the bearings of nearly every entry, either sign), or
# at the edges 0x46 with a low byte up to 0x50, 0xB9 with one from 0xB0.
_BEARING = (
    b"(?:.[" + re.escape(b"\x00") + b"-" + re.escape(b"\x45") + re.escape(b"\xba") + b"-"
    + re.escape(b"\xff") + b"]|" + _byte_in(0x00, 0x50) + b"\x46|" + _byte_in(0xB0, 0xFF) + b"\xb9)"
)  # fmt: skip


def _page_rule(count: int) -> re.Pattern[bytes]:
    """The fields the check reads, for a page of `count` entries, as one match: `count`
    bearings in range, the rover id 1-250, then (page, page count, count skipped) `count`
    ids 1-250 and `count` qualities 0-100."""
    return re.compile(
        b".{%d}" % _BEARING_AT
        + _BEARING + b"{%d}" % count
        + b".{%d}" % (ROVER_ID_AT - _BEARING_AT - 2 * count)
        + _byte_in(1, 250)
        + b".{%d}" % (_IDS_AT - ROVER_ID_AT - 1)
        + _byte_in(1, 250) + b"{%d}" % count
        + b".{%d}" % (_QUALITY_AT - _IDS_AT - count)
        + _byte_in(0, 100) + b"{%d}" % count,
        re.DOTALL,
    )  # fmt: skip


_PAGE_RULES = [_page_rule(count) for count in range(PAGE_CAPACITY + 1)]


def check_payload(payload: Payload) -> bool:
    """Does this payload pass `validate.check_neighbour_page` (decoded, would it raise)?

    Run on every page as it arrives, before the link accounts for its frame: the count and
    the page numbers are read here, the rest is one match of the count's rule (one C call
    where reading the columns in Python cost twice as much)."""
    n = len(payload)
    count = payload[_COUNT_AT] if n > _COUNT_AT else 0
    if count > PAGE_CAPACITY:
        return False
    # the trimmed zeros put back only where the count's rule reads past the payload (its
    # last quality): a copy less for the usual page, whose payload ends at that quality
    p = payload if n >= _QUALITY_AT + count else payload + _PADS[n]
    return p[_PAGE_AT] < p[_PAGES_AT] and _PAGE_RULES[count].match(p) is not None


class Pages(NamedTuple):
    """Pages decoded together: one row each (see `decode_payloads`)."""

    raw: npt.NDArray[Any]  # the structured rows, PAYLOAD
    counts: I64
    valid: npt.NDArray[np.bool_]  # [row, slot]: slot < count (slots: the longest page's)
    ids: I64  # [row, slot]
    bearing_rad: F64
    rssi_dbm: F64
    range_m: F64  # NaN where unknown
    quality: F64
    yaw_rad: F64  # NaN where unknown
    bad_yaw: npt.NDArray[np.bool_]  # a yaw `decode_page_columns` refuses (outside +-18000)


def decode_payloads(payloads: Sequence[Payload]) -> Pages:
    """Decode pages that passed `check_payload`, converted as `decode_page_columns` does."""
    # each payload as the decoder reads it: the trailing zeros MAVLink 2 trims put back,
    # bytes past the message's size ignored; joined with its padding, not padded and joined
    # (half the join's time at 250 pages)
    pads, size = _PADS, SIZE
    if not payloads or max(map(len, payloads)) <= size:
        joined = b"".join([part for p in payloads for part in (p, pads[len(p)])])
    else:
        joined = b"".join([p + pads[len(p)] if len(p) < size else p[:size] for p in payloads])
    a = np.frombuffer(joined, PAYLOAD)
    count = a["count"].astype(np.int64)
    # the entry columns only as wide as the longest page (a tick's lists are short: ~6 of 30)
    m = max(int(count.max()), 1) if len(a) else 1
    valid = np.arange(m)[None, :] < count[:, None]
    cdeg = a["bearing"][:, :m].astype(np.float64)
    bearing = np.where(np.abs(cdeg) == 18000.0, math.pi, cdeg * units.RAD_PER_CDEG)
    distance = a["distance"][:, :m]
    range_m = np.where(distance == units.UINT16_MAX, math.nan, distance / 100.0)
    yaw = a["yaw"].astype(np.float64)
    yaw_rad = np.where(
        yaw == YAW_UNKNOWN,
        math.nan,
        np.where(np.abs(yaw) == 18000.0, math.pi, yaw * units.RAD_PER_CDEG),
    )
    return Pages(
        a,
        count,
        valid,
        a["neighbour_id"][:, :m].astype(np.int64),
        bearing,
        a["rssi"][:, :m] / 100.0,
        range_m,
        a["quality"][:, :m] / 100.0,
        yaw_rad,
        (yaw != YAW_UNKNOWN) & (np.abs(yaw) > 18000.0),
    )


def page_columns(pages: Pages, i: int) -> PageColumns:
    """Row i as `decode_page_columns` gives it (a page of a list of several pages)."""
    row = pages.raw[i]
    k = int(pages.counts[i])
    yaw = pages.yaw_rad.item(i)
    ranges = pages.range_m[i, :k].tolist()
    return PageColumns(
        int(row["rover_id"]),
        int(row["time_boot_ms"]),
        int(row["list_seq"]),
        int(row["page"]),
        int(row["page_count"]),
        tuple(pages.ids[i, :k].tolist()),
        tuple(pages.bearing_rad[i, :k].tolist()),
        tuple(pages.rssi_dbm[i, :k].tolist()),
        tuple(None if r != r else r for r in ranges),
        tuple(pages.quality[i, :k].tolist()),
        None if yaw != yaw else yaw,
    )
