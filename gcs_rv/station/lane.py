"""The station's end of the raw lane: the neighbour-list pages kept as bytes, taken in bulk.

Why this exists: at 1000 rovers the per-list Python of `Inbound._neighbour_page` (a message,
a tuple per column, a `ReportColumns`, the topology's packing) was about half the station's
tick. With the lane (gcs_rv/link/connection.py `on_raw`) the link hands over each page's
payload, checked as it would check the message; `Inbound.keeper` does per page what depends on
the moment it arrived (its source, its trust, the station's time), and `drain` the rest for
every page kept since the last drain, in arrival order, with the same outcomes as the
per-page way: one decode over the joined payloads (gcs_rv/protocol/neighbour_raw.py), the
decoder's yaw check, the assembler's bookkeeping page by page (`add_whole` for a one-page
list; a page of several goes the assembler's own way with its `PageColumns`), the screening
as array operations (the same first fault per list as screening.py's walk), and the lists
that pass handed to the core as one `ListBlock` (or, for a list of several pages, as its
`ReportColumns`, in order between blocks).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from gcs_rv.core.blocks import ListBlock
from gcs_rv.protocol.neighbour_raw import Pages, Payload, decode_payloads, page_columns
from gcs_rv.station import screening

if TYPE_CHECKING:
    from gcs_rv.station.inputs import Inbound

Kept = tuple[Payload, float]  # a page's payload, the station's time at arrival


def first_faults(pages: Pages, rows: npt.NDArray[np.int64]) -> list[str | None]:
    """`screening.columns_fault` of each one-page list `rows`: the first entry that lists the
    rover itself, repeats an earlier one or has an absurd RSSI decides, in that order.

    A list with no fault (the usual one) is passed by whole-row tests (a repeat shows as two
    equal neighbours side by side once the row's ids are sorted); only the others are walked
    entry against entry to find which fault comes first."""
    if not len(rows):
        return []
    m = max(int(pages.counts[rows].max()), 1)
    valid = pages.valid[rows, :m]
    ids = pages.ids[rows, :m]
    rover = pages.raw["rover_id"][rows].astype(np.int64)
    rssi = pages.rssi_dbm[rows, :m]
    itself = valid & (ids == rover[:, None])
    absurd = valid & ~(
        (rssi >= screening.MIN_PLAUSIBLE_RSSI_DBM) & (rssi <= screening.MAX_PLAUSIBLE_RSSI_DBM)
    )
    listed = np.sort(np.where(valid, ids, -1 - np.arange(m)), axis=1)  # empty slots distinct
    suspect = np.flatnonzero(
        itself.any(1) | absurd.any(1) | (listed[:, 1:] == listed[:, :-1]).any(1)
    )
    out: list[str | None] = [None] * len(rows)
    if not len(suspect):
        return out
    ids, valid, itself, absurd = ids[suspect], valid[suspect], itself[suspect], absurd[suspect]
    earlier = np.tri(m, m, -1, dtype=np.bool_)  # [j, k]: k before j
    same = (ids[:, :, None] == ids[:, None, :]) & earlier[None] & valid[:, None, :]
    repeated = valid & same.any(2)
    fault = itself | repeated | absurd
    for i, row in enumerate(suspect.tolist()):
        j = int(np.argmax(fault[i]))
        out[row] = (
            screening.LISTS_ITSELF
            if itself[i, j]
            else screening.DUPLICATE_NEIGHBOUR
            if repeated[i, j]
            else screening.ABSURD_RSSI
        )
    return out


def drain(inbound: Inbound, kept: list[Kept]) -> None:
    """Take the pages `kept` (in arrival order) as `Inbound._neighbour_page` would have taken
    each when it arrived, once its source and trust were checked."""
    payloads, times_s = zip(*kept, strict=True)
    pages = decode_payloads(payloads)
    times: list[float] = list(times_s)
    raw = pages.raw
    if (raw["page_count"] == 1).all():  # the usual tick: no page of a longer list
        _drain_whole(inbound, pages, times)
        return
    rovers = raw["rover_id"].tolist()
    seqs = raw["list_seq"].tolist()
    single = (raw["page_count"] == 1) & ~pages.bad_yaw
    faults = dict(
        zip(
            np.flatnonzero(single).tolist(),
            first_faults(pages, np.flatnonzero(single)),
            strict=True,
        )
    )
    bad_yaw = pages.bad_yaw.tolist()
    assembler, drops = inbound.assembler, inbound.counted_drops
    add_whole = assembler.whole_adder()
    run: list[int] = []  # one-page lists that pass, not yet handed over
    for i, (rover, seq, t_s) in enumerate(zip(rovers, seqs, times, strict=True)):
        if bad_yaw[i]:  # decode_page_columns raises: before the assembler sees the page
            drops[screening.BAD_PAGE] += 1
            continue
        if i in faults:
            if not add_whole(rover, seq, t_s):
                continue
            fault = faults[i]
            if fault is not None:
                drops[fault] += 1
                continue
            run.append(i)
            continue
        done = assembler.add_page_columns(page_columns(pages, i), t_s)
        if done is None:
            continue
        if run:  # the lists before this one go first
            _hand(inbound, pages, run, times)
            run = []
        inbound.take_list(done, t_s)
    if run:
        _hand(inbound, pages, run, times)


def _drain_whole(inbound: Inbound, pages: Pages, times: list[float]) -> None:
    """`drain` of pages that are all one-page lists: the assembler takes each (`whole_adder`; a
    page with a bad yaw never reaches it), the lists that pass go to the core as one block."""
    drops = inbound.counted_drops
    rows = np.flatnonzero(~pages.bad_yaw)
    if len(rows) < len(times):  # decode_page_columns raises: before the assembler sees them
        drops[screening.BAD_PAGE] += len(times) - len(rows)
    at = rows.tolist()
    raw = pages.raw
    add_whole = inbound.assembler.whole_adder()
    delivered = list(
        map(
            add_whole,
            raw["rover_id"][rows].tolist(),
            raw["list_seq"][rows].tolist(),
            times if len(at) == len(times) else [times[i] for i in at],
        )
    )
    faults = first_faults(pages, rows)
    if all(delivered) and faults.count(None) == len(faults):  # the usual tick: all pass
        run = at
    else:
        run = []
        for i, taken, fault in zip(at, delivered, faults, strict=True):
            if taken:
                if fault is None:
                    run.append(i)
                else:
                    drops[fault] += 1
    if run:
        _hand(inbound, pages, run, times)


def _hand(inbound: Inbound, pages: Pages, rows: list[int], times: list[float]) -> None:
    """One-page lists `rows` (passed) to the core as one block, and to the rovers' inputs."""
    at = np.array(rows, dtype=np.int64)
    taken = np.zeros(len(pages.counts), dtype=np.bool_)
    taken[at] = True
    entries = pages.valid & taken[:, None]  # rows ascending: row-major is the lists' order
    starts = np.zeros(len(rows) + 1, dtype=np.int64)
    np.cumsum(pages.counts[at], out=starts[1:])
    block = ListBlock(
        pages.raw["rover_id"][at].astype(np.int64),
        np.array(times, dtype=np.float64)[at],
        pages.yaw_rad[at],
        starts,
        pages.ids[entries],
        pages.bearing_rad[entries],
        pages.rssi_dbm[entries],
        pages.range_m[entries],
        pages.quality[entries],
    )
    inbound.take_block(block)
