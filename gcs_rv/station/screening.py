"""Which neighbour lists the station believes, and why it drops the others (pure).

Why this exists: the link layer drops what is not MAVLink or not our dialect's ranges (see
gcs_rv.link.codec and gcs_rv.protocol.validate); a frame can pass both and still be a lie or
a bug: a rover listing itself, the same neighbour twice, an RSSI no radio receives, a list
sent from one system id about another, or a list from a system id two sources claim. Such a
list is dropped whole, never in part: an entry that is absurd says the rest is not to be
trusted either, so no edge of the core's graph ever comes from a malformed list. Every drop
is counted by its reason, for the summary and the tests.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from math import isfinite

from gcs_rv.protocol.model import NeighbourList
from gcs_rv.protocol.neighbour_list import NeighbourColumns

# What any Wi-Fi receiver can report: below the thermal floor nothing is heard, and no legal
# transmitter (30 dBm EIRP at most) arrives stronger than it left.
MIN_PLAUSIBLE_RSSI_DBM = -130.0
MAX_PLAUSIBLE_RSSI_DBM = 30.0

# the reasons, as counted in `Drops`
BAD_PAGE = "bad_page"  # a field out of range (FieldValueError from the decoder)
WRONG_SOURCE = "wrong_source"  # rover_id is not the sender's system id
UNTRUSTED_SOURCE = "untrusted_source"  # the sender's system id is in conflict (two sources)
LISTS_ITSELF = "lists_itself"
DUPLICATE_NEIGHBOUR = "duplicate_neighbour"
ABSURD_RSSI = "absurd_rssi"
ABSURD_TELEMETRY = "absurd_telemetry"  # a NaN or infinite yaw, a NaN or negative speed


class Drops(Counter[str]):
    """Messages the station dropped, by reason (only ever grows)."""


def list_fault(done: NeighbourList) -> str | None:
    """Why a complete neighbour list must not reach the core, or None if it may."""
    return _first_fault(done.rover_id, [(n.system_id, n.rssi_dbm) for n in done.neighbours])


def columns_fault(done: NeighbourColumns) -> str | None:
    """`list_fault` of a list received as columns (the same walk, over the columns; a list
    with no fault, the usual one, is passed by three whole-column tests first)."""
    ids, rssis = done.system_ids, done.rssis_dbm
    if not ids or (
        done.rover_id not in ids
        and len(set(ids)) == len(ids)
        and isfinite(sum(rssis))  # no NaN, which min and max would pass over
        and min(rssis) >= MIN_PLAUSIBLE_RSSI_DBM
        and max(rssis) <= MAX_PLAUSIBLE_RSSI_DBM
    ):
        return None
    return _first_fault(done.rover_id, zip(ids, rssis, strict=True))


def _first_fault(rover_id: int, entries: Iterable[tuple[int, float]]) -> str | None:
    seen: set[int] = set()
    for system_id, rssi_dbm in entries:
        if system_id == rover_id:
            return LISTS_ITSELF
        if system_id in seen:
            return DUPLICATE_NEIGHBOUR
        seen.add(system_id)
        if not MIN_PLAUSIBLE_RSSI_DBM <= rssi_dbm <= MAX_PLAUSIBLE_RSSI_DBM:
            return ABSURD_RSSI
    return None
