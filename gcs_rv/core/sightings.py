"""Many `Topology.sensed` reads at once: what each rover senses of its target, for a whole tick.

Why this exists: at 1000 rovers the controller reads about a thousand pairs a tick, each for
the first time since the lists were flushed, and each first read found its slot, its batch and
its list one by one and made its `Neighbour` from five scalar reads (about 3 ms a tick). Here
the slots, the freshness and, for samples held in a raw-lane `ListBlock`, the entries are
found with array operations, and the `Neighbour`s made from whole columns (`build_many`); any
other sample (a list given as a report or as columns, or one its slot keeps itself) is read as
`sensed` reads it. The answers equal `sensed`'s pair by pair (tests/core/test_sightings.py).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gcs_rv.core.blocks import ListBlock
from gcs_rv.core.columns import build_many
from gcs_rv.core.links import LinkStore
from gcs_rv.core.model import Neighbour, RoverId


def read_many(
    links: LinkStore,
    a: Sequence[RoverId],
    b: Sequence[RoverId],
    now_s: float,
    stale_s: float,
) -> list[Neighbour | None]:
    """For each pair (a[i], b[i]): what a last sensed of b, if that sample is younger than
    `stale_s` and b was not left out of a's latest list (`links` flushed)."""
    out: list[Neighbour | None] = [None] * len(a)
    if not a:
        return out
    a_ix = links.known(np.asarray(a, dtype=np.int64))
    b_ix = links.known(np.asarray(b, dtype=np.int64))
    pairs = np.flatnonzero((a_ix >= 0) & (b_ix >= 0))
    slots = links.find(a_ix[pairs], b_ix[pairs])
    has = slots >= 0
    pairs, slots = pairs[has], slots[has]
    fresh = ~links.omitted[slots] & ~(now_s - links.seen[slots] > stale_s)
    pairs, slots = pairs[fresh], slots[fresh]
    where = links.where[slots]
    for i, s in zip(pairs[where < 0].tolist(), slots[where < 0].tolist(), strict=True):
        out[i] = links.sample(s)  # the slot keeps its sample itself
    held = where >= 0
    pairs, slots, where = pairs[held], slots[held], where[held]
    bases = np.asarray(links.bases, dtype=np.int64)
    batch_of = np.searchsorted(bases, where, side="right") - 1
    for k in np.unique(batch_of).tolist():
        base = int(bases[k])
        batch = links.batches[base]
        in_batch = batch_of == k
        offsets = where[in_batch] - base
        starts = np.asarray(batch.list_starts(), dtype=np.int64)
        list_of = np.searchsorted(starts, offsets, side="right") - 1
        ps, ss = pairs[in_batch], slots[in_batch]
        for j in np.unique(list_of).tolist():
            in_list = list_of == j
            item = batch.lists[j]
            if type(item) is ListBlock:
                _from_block(item, offsets[in_list] - starts[j], ps[in_list].tolist(), out)
            else:
                for i, s in zip(ps[in_list].tolist(), ss[in_list].tolist(), strict=True):
                    out[i] = links.sample(s)
    return out


def _from_block(
    block: ListBlock, entries: np.ndarray, at: list[int], out: list[Neighbour | None]
) -> None:
    """The block's `entries` as the `Neighbour`s `ListBlock.neighbour` makes, into out[at]."""
    ranges = block.ranges_m[entries].tolist()
    made = build_many(
        Neighbour,
        block.ids[entries].tolist(),
        block.bearings_rad[entries].tolist(),
        block.rssis_dbm[entries].tolist(),
        [None if r != r else r for r in ranges],
        block.qualities[entries].tolist(),
    )
    for i, n in zip(at, made, strict=True):
        out[i] = n
