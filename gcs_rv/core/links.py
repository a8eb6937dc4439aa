"""The directed links of the topology as arrays, and the neighbour lists waiting for them.

Why this exists: the station runs the hysteresis machine of gcs_rv/core/topology.py over
every directed link of the fleet every tick (about 6000 at 1000 rovers). Here each link a->b
is a slot in a set of numpy arrays (its state, its times, its last sample), so that a tick
is a few array operations instead of a Python loop, and a neighbour list is only kept when it
arrives: the kept lists are applied in bulk at the next read (`flush`), exactly as if each had
been applied on arrival, in arrival order.

Order is kept where it decides something. Lists of different rovers touch disjoint links, so
only one rover's lists are ordered among themselves: they are applied in rounds (round k holds
each rover's k-th list), and a list naming the same neighbour twice in sub-rounds. Slots are
created in arrival order and keep it (as the keys of a dict would): the order in which links
were first heard decides which reverse of a forgotten link went first (`walk`), and the order
in which edges enter G.

A link's last sample is not copied out of its list: the slot points at it (its entry, counted
over every list ever flushed), so that `sensed` returns what was reported, as reported. Only
the latest flushes' lists are kept: a slot whose sample is older keeps that sample itself.

A rover id is an int below 2**53 in size (MAVLink's are 1-250); each rover has a dense index,
in order of appearance, and a pair (a, b) is the key (index of a << 32) + index of b.
"""

from __future__ import annotations

import math
import struct
from bisect import bisect_right
from collections.abc import Sequence
from itertools import accumulate, chain
from operator import itemgetter
from typing import Any

import numpy as np
import numpy.typing as npt

from gcs_rv.core.blocks import ListBlock
from gcs_rv.core.keyindex import KeyIndex
from gcs_rv.core.model import Neighbour, RoverId

DOWN, PENDING, UP = 0, 1, 2

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
Mask = npt.NDArray[np.bool_]
Objects = npt.NDArray[np.object_]

# One list as kept until the flush: (rover, t_s, its entries packed as doubles, four each
# (id, bearing, rssi, range; see `packer`, `pack_with_nones`), the Neighbours themselves (None
# each where given as columns), the columns (ids, bearings, rssis, ranges, qualities) where
# given so, its length, whether a NaN range in the packing stands for None).
Columns = tuple[
    Sequence[RoverId], Sequence[float], Sequence[float], Sequence[float | None], Sequence[float]
]
Entry = tuple[
    RoverId, float, bytes, Sequence[Neighbour | None], Columns | None, int, bool
]  # fmt: skip
_A, _T, _PACKED, _LEN, _UNKNOWN = (itemgetter(i) for i in (0, 1, 2, 5, 6))
# ... or many lists as one `ListBlock` (the station's raw lane), kept in order with the rest
Pending = Entry | ListBlock

_FIELDS: tuple[tuple[str, Any, Any], ...] = (  # name, dtype, value of a fresh slot
    ("src", np.int64, 0),
    ("dst", np.int64, 0),
    ("src_ix", np.int64, 0),  # dense rover indices (`LinkStore.rovers`)
    ("dst_ix", np.int64, 0),
    ("rev", np.int64, -1),  # the slot of b->a, or -1
    ("state", np.int8, DOWN),
    ("since", np.float64, 0.0),
    ("seen", np.float64, -math.inf),
    ("resume", np.float64, -math.inf),
    ("omitted", np.bool_, False),
    ("rssi", np.float64, 0.0),
    ("range", np.float64, math.nan),  # NaN: unknown
    ("where", np.int64, -1),  # the last sample's entry, counted over all flushed lists,
    ("obj", object, None),  # ... or -1 where its batch is gone, and it is kept here
    ("in_g", np.bool_, False),  # a direct edge of G, this slot its forward (a < b) link
    ("edge", object, None),  # ... and that edge's attribute dict
    ("weight", np.float64, math.nan),  # ... and the weight last written into it (NaN: none)
)
_PACKERS: dict[int, struct.Struct] = {}
_SMALL = 1 << 16  # rover ids below this are looked up in a table, not hashed
_BATCHES_KEPT = 2  # the latest flushes' lists; a slot keeps an older sample itself
_GRID_MAX = 2048  # rovers: a grid of pairs -> slot takes 4 bytes * (this, rounded up) ** 2


def pair_keys(a: I64, b: I64) -> I64:
    return (a << 32) + b


class LinkStore:
    """Every directed link a->b ever listed (and not forgotten), one slot each."""

    def __init__(
        self,
        sense_up_dbm: float,
        sense_down_dbm: float,
        debounce_s: float,
        stale_s: float,
        lost_s: float,
    ) -> None:
        self.up_dbm, self.down_dbm = sense_up_dbm, sense_down_dbm
        self.debounce_s, self.stale_s, self.lost_s = debounce_s, stale_s, lost_s
        self.n = 0
        for name, dtype, fresh in _FIELDS:
            setattr(self, name, np.full(16, fresh, dtype=dtype))
        self.src: I64
        self.dst: I64
        self.src_ix: I64
        self.dst_ix: I64
        self.rev: I64
        self.state: npt.NDArray[np.int8]
        self.since: F64
        self.seen: F64
        self.resume: F64
        self.omitted: Mask
        self.rssi: F64
        self.range: F64
        self.where: I64
        self.obj: Objects
        self.in_g: Mask
        self.edge: Objects
        self.weight: F64
        self.index = KeyIndex()  # pair key -> slot
        # ... and while the fleet is small enough, a grid of dense index pairs -> slot, which
        # is quicker to look up
        self.gridded, self.cap, self.grid = True, 0, np.zeros(0, dtype=np.int32)
        self.slot_of: dict[tuple[RoverId, RoverId], int] = {}
        # (last_seen_t_s, omitted, last sample) of the pairs asked for since the last flush
        self.asked: dict[tuple[RoverId, RoverId], tuple[float, bool, Neighbour]] = {}
        self.rovers = KeyIndex()  # rover id -> dense index, in order of appearance
        self.by_id: I64 = np.full(256, -1, dtype=np.int64)  # the same, for ids < _SMALL
        self.rover_ids: list[RoverId] = []
        self.reported: Mask = np.zeros(0, dtype=np.bool_)  # by dense index: sent a list
        self.pending: list[Pending] = []  # kept in place: the topology appends to it
        # the lists that hold the slots' samples, by the count of entries flushed before them
        self.batches: dict[int, _Batch] = {}
        self.bases: list[int] = []  # their keys, ascending
        self.entries = 0  # entries flushed so far
        self.flushes = 0

    # -- slots ------------------------------------------------------------------------------

    def _resize(self, capacity: int) -> None:
        n = self.n
        for name, dtype, fresh in _FIELDS:
            grown = np.full(capacity, fresh, dtype=dtype)
            grown[:n] = getattr(self, name)[:n]
            setattr(self, name, grown)

    def dense(self, ids: I64) -> I64:
        """Each rover's dense index, given one at its first appearance."""
        small = len(ids) == 0 or (ids.min() >= 0 and ids.max() < _SMALL)
        ix = self._dense(ids, small)
        if (ix < 0).any():
            new = np.array(list(dict.fromkeys(ids[ix < 0].tolist())), dtype=np.int64)
            first = len(self.rover_ids)
            self.rover_ids += new.tolist()
            given = np.arange(first, len(self.rover_ids), dtype=np.int64)
            self.rovers.put(new, given)
            fits = (new >= 0) & (new < _SMALL)
            if fits.any():
                top = int(new[fits].max()) + 1
                if top > len(self.by_id):
                    grown = np.full(max(top, 2 * len(self.by_id)), -1, dtype=np.int64)
                    grown[: len(self.by_id)] = self.by_id
                    self.by_id = grown
                self.by_id[new[fits]] = given[fits]
            reported = np.zeros(len(self.rover_ids), dtype=np.bool_)
            reported[: len(self.reported)] = self.reported
            self.reported = reported
            self._fit_grid()
            ix = self._dense(ids, small)
        return ix

    def known(self, ids: I64) -> I64:
        """Each rover's dense index, -1 for a rover not seen in a list."""
        return self._dense(ids, len(ids) == 0 or (ids.min() >= 0 and ids.max() < _SMALL))

    def _dense(self, ids: I64, small: bool) -> I64:
        if not small:
            return self.rovers.get(ids)
        table = self.by_id
        if len(ids) and ids.max() >= len(table):
            return np.where(ids < len(table), table[np.minimum(ids, len(table) - 1)], -1)
        return table[ids]

    def find(self, a_ix: I64, b_ix: I64) -> I64:
        """The slot of each pair (by dense indices), -1 where there is none."""
        if self.gridded:
            slots: I64 = self.grid[a_ix * self.cap + b_ix].astype(np.int64)
            return slots
        return self.index.get(pair_keys(a_ix, b_ix))

    def _fit_grid(self) -> None:
        d = len(self.rover_ids)
        if not self.gridded or d <= self.cap:
            return
        if d > _GRID_MAX:  # too big for a grid: the hash table alone from now on
            self.gridded, self.cap, self.grid = False, 0, np.zeros(0, dtype=np.int32)
            return
        cap = max(64, 2 * self.cap)
        while cap < d:
            cap *= 2
        self.cap, self.grid = cap, np.full(cap * cap, -1, dtype=np.int32)
        self._fill_grid()

    def _fill_grid(self) -> None:
        if self.gridded:
            n = self.n
            self.grid[self.src_ix[:n] * self.cap + self.dst_ix[:n]] = np.arange(n)

    def _create(self, a: I64, b: I64, a_ix: I64, b_ix: I64) -> None:
        """New slots for these (unknown, distinct) pairs, in this order."""
        k, n = len(a), self.n
        if n + k > len(self.src):
            self._resize(max(2 * len(self.src), n + k))
        new = np.arange(n, n + k, dtype=np.int64)
        self.src[n : n + k], self.dst[n : n + k] = a, b
        self.src_ix[n : n + k], self.dst_ix[n : n + k] = a_ix, b_ix
        pairs = zip(a.tolist(), b.tolist(), strict=True)
        self.slot_of.update(zip(pairs, range(n, n + k), strict=True))
        self.index.put(pair_keys(a_ix, b_ix), new)
        if self.gridded:
            self.grid[a_ix * self.cap + b_ix] = new
        self.n = n + k
        back = self.find(b_ix, a_ix)
        has = back >= 0
        self.rev[new[has]] = back[has]
        self.rev[back[has]] = new[has]

    def partners(self, rover: RoverId) -> set[RoverId]:
        """The rovers with a slot from `rover` or to it."""
        n = self.n
        src, dst = self.src[:n], self.dst[:n]
        return set(dst[src == rover].tolist()).union(src[dst == rover].tolist())

    def forget(self, keep: Mask) -> None:
        """Keep only the slots where `keep`, in their order."""
        n = self.n
        for name, _dtype, fresh in _FIELDS:
            arr = getattr(self, name)
            kept = arr[:n][keep]
            arr[: len(kept)] = kept
            arr[len(kept) : n] = fresh
        self.n = m = int(keep.sum())
        src_ix, dst_ix = self.src_ix[:m], self.dst_ix[:m]
        self.index = KeyIndex(m)
        self.index.put(pair_keys(src_ix, dst_ix), np.arange(m, dtype=np.int64))
        pairs = zip(self.src[:m].tolist(), self.dst[:m].tolist(), strict=True)
        self.slot_of = {pair: i for i, pair in enumerate(pairs)}
        if self.gridded:
            self.grid[:] = -1
            self._fill_grid()
        self.rev[:m] = self.find(dst_ix, src_ix)
        self.asked.clear()

    # -- lists ------------------------------------------------------------------------------

    def flush(self) -> None:
        """Apply the kept lists, as if each had been applied when it arrived."""
        pend = self.pending
        if not pend:
            return
        batch = list(pend)
        pend.clear()
        self.asked.clear()
        rep_a, rep_t, counts, flat, unknown = _gathered(batch)
        r, e = len(rep_a), len(flat)
        ids, bearing, rssi, rng = flat[:, 0].astype(np.int64), flat[:, 1], flat[:, 2], flat[:, 3]
        ok: Mask = np.isfinite(bearing) & np.isfinite(rssi)
        nan = np.isnan(rng)
        if nan.any():  # an unknown range (None) is fine, a NaN one is not
            ok &= ~nan | np.repeat(unknown, counts)
        ok &= ~(rng < 0.0) & ~np.isinf(rng)
        rep_ix = self.dense(rep_a)
        self.reported[rep_ix] = True
        base = self.entries
        self.entries += e
        self.flushes += 1
        if e:  # (a batch without entries is never pointed into, and would share a base)
            self.batches[base] = _Batch(batch)
            self.bases.append(base)

        of = np.repeat(np.arange(r), counts)  # each entry's list
        ok &= ids != rep_a[of]
        valid = np.flatnonzero(ok)  # in arrival order
        of, ids = of[valid], ids[valid]
        a_ix, b_ix = rep_ix[of], self.dense(ids)
        slots = self.find(a_ix, b_ix)
        fresh = np.flatnonzero(slots < 0)
        if len(fresh):
            first: dict[int, int] = {}
            for k, i in zip(pair_keys(a_ix, b_ix)[fresh].tolist(), fresh.tolist(), strict=True):
                first.setdefault(k, i)
            at = np.array(list(first.values()), dtype=np.int64)  # first entries, in order
            self._create(rep_a[of[at]], ids[at], a_ix[at], b_ix[at])
            slots[fresh] = self.find(a_ix[fresh], b_ix[fresh])
        t = rep_t[of]
        cols = (rssi[valid], rng[valid], valid + base)
        repeated = r > 1 and np.bincount(rep_ix).max() > 1  # a rover with two lists
        if not repeated and (len(slots) == 0 or np.bincount(slots).max() == 1):
            self._samples(slots, t, cols)  # the usual batch: one list per rover
            self._omissions(rep_ix, rep_t, slots)
        else:
            rep_round = _ranks_within(np.zeros(r, dtype=np.int64), rep_a)
            rounds = rep_round[of]  # round k: each rover's k-th list
            sub = _ranks_within(rounds, slots)  # the same neighbour twice in one list
            for k in range(int(rep_round.max()) + 1):
                in_round = rounds == k
                for j in range(int(sub[in_round].max(initial=0)) + 1):
                    pick = np.flatnonzero(in_round & (sub == j))
                    self._samples(slots[pick], t[pick], tuple(c[pick] for c in cols))
                lists = np.flatnonzero(rep_round == k)
                self._omissions(rep_ix[lists], rep_t[lists], slots[in_round])
        if len(self.bases) > _BATCHES_KEPT:
            self._let_go(self.bases[-_BATCHES_KEPT])

    def _let_go(self, first: int) -> None:
        """Keep only the batches from `first` on: a slot whose last sample is older (a link
        its rover no longer lists, or whose rover is silent) keeps that sample itself."""
        n = self.n
        where = self.where[:n]
        old = np.flatnonzero((where >= 0) & (where < first))
        for s in old.tolist():
            self.obj[s] = self._read(self.where.item(s))
        where[old] = -1
        self.bases = [b for b in self.bases if b >= first]
        self.batches = {b: self.batches[b] for b in self.bases}

    def _samples(self, s: I64, t: F64, cols: tuple[npt.NDArray[Any], ...]) -> None:
        """One sample each for distinct slots `s`: the machine's sample step."""
        late = t < self.seen[s]  # an older sample arriving late changes nothing
        if late.any():
            keep = ~late
            s, t, cols = s[keep], t[keep], tuple(c[keep] for c in cols)
        rssi, rng, where = cols
        state = self.state[s]
        resumes = (t <= self.resume[s]) & (rssi >= self.down_dbm)
        to_up = (state == DOWN) & resumes
        strong = ~to_up & (rssi >= self.up_dbm)
        to_pending = strong & (state == DOWN)
        to_down = ~to_up & ~strong & ((rssi < self.down_dbm) | (state == PENDING))
        state[to_up] = UP
        state[to_pending] = PENDING
        state[to_down] = DOWN
        self.state[s] = state
        self.since[s[to_pending]] = t[to_pending]
        self.seen[s], self.omitted[s], self.resume[s] = t, False, -math.inf
        self.rssi[s], self.range[s] = rssi, rng
        self.where[s] = where

    def _omissions(self, a_ix: I64, t: F64, listed: I64) -> None:
        """Lists of distinct rovers (dense indices `a_ix`) at `t` listed the slots `listed`:
        a link of theirs left out, older than its list, is DOWN at once."""
        n = self.n
        by_rover = np.full(len(self.rover_ids), math.nan)
        by_rover[a_ix] = t
        out = self.seen[:n] < by_rover[self.src_ix[:n]]  # NaN (no list here) compares False
        out[listed] = False
        if out.any():
            self.state[:n][out], self.omitted[:n][out] = DOWN, True
            self.resume[:n][out] = -math.inf

    # -- the tick ---------------------------------------------------------------------------

    def _advance(self, s: I64, now_s: float) -> None:
        """Staleness and debounce to `now_s`, for distinct slots `s`."""
        seen, state = self.seen[s], self.state[s]
        stale = now_s - seen > self.stale_s
        went = s[stale & (state == UP)]
        self.resume[went] = self.seen[went] + self.lost_s
        done = ~stale & (state == PENDING) & (seen - self.since[s] >= self.debounce_s)
        state[stale] = DOWN
        state[done] = UP
        self.state[s] = state

    def walk(self, alive: Mask, now_s: float) -> tuple[I64, F64]:
        """Advance the machines to `now_s` where `topology.py`'s walk does, with the rovers
        (by dense index) `alive`; each edge's forward slot (a < b, in slot order) and its
        weight. The links of rovers not alive are left for `forget`."""
        n = self.n
        src, dst, rev = self.src[:n], self.dst[:n], self.rev[:n]
        live, dst_live = alive[self.src_ix[:n]], alive[self.dst_ix[:n]]
        forward = src < dst
        ahead = np.flatnonzero(forward & live & dst_live)
        self._advance(ahead, now_s)
        up_ahead = ahead[self.state[ahead] == UP]
        back = rev[up_ahead]
        back = back[back >= 0]
        # b->a (a < b) with no a->b, or with an a->b forgotten before it comes in link order
        lone = rev < 0
        if not live.all():
            lone |= ~live[rev] & (rev < np.arange(n))
        alone = np.flatnonzero(~forward & live & lone)
        self._advance(np.concatenate((back, alone)), now_s)
        both = up_ahead[rev[up_ahead] >= 0]
        both = both[self.state[rev[both]] == UP]
        weight = (self.range[both] + self.range[rev[both]]) / 2.0
        weight[np.isnan(weight)] = 1.0
        return both, weight

    # -- reads ------------------------------------------------------------------------------

    def sample(self, s: int) -> Neighbour:
        """Slot s's last sample, as it was reported."""
        where = self.where.item(s)
        if where < 0:  # its batch is gone: the slot keeps it
            kept = self.obj[s]
            assert isinstance(kept, Neighbour)
            return kept
        bases = self.bases
        base = bases[bisect_right(bases, where) - 1]
        batch = self.batches[base]
        objs = batch.objs
        if objs is None:
            objs = batch.objs = list(chain.from_iterable(map(_objs, batch.lists)))
        got = objs[where - base]
        if got is None:  # given as columns
            got = objs[where - base] = batch.made(where - base)
        return got

    def _read(self, where: int) -> Neighbour:
        """The sample `where`, without making its batch's list of Neighbours."""
        base = self.bases[bisect_right(self.bases, where) - 1]
        batch = self.batches[base]
        if batch.objs is not None and batch.objs[where - base] is not None:
            got = batch.objs[where - base]
            assert got is not None
            return got
        return batch.made(where - base)


def packer(k: int) -> struct.Struct:
    """Packs a list of k entries (id, bearing, rssi, range), end to end, as doubles; it raises
    struct.error on a None (an unknown range: then `pack_with_nones`)."""
    got = _PACKERS.get(k)
    if got is None:
        got = _PACKERS[k] = struct.Struct(f"={4 * k}d")
    return got


def pack_with_nones(values: list[Any]) -> bytes:
    """`packer`'s packing where a range is None: None is packed as NaN, and a NaN range (which
    makes its entry malformed) as -1 (malformed too), so that here a NaN range means None.
    Anything else that is not a number raises TypeError, as the plain reading does."""
    ranges = values[3::4]
    if ranges.count(None) == len(ranges):  # no range sensor: the usual case here
        values[3::4] = [math.nan] * len(ranges)
    else:
        for j in range(3, len(values), 4):
            r = values[j]
            if r is None:
                values[j] = math.nan
            elif r != r:
                values[j] = -1.0
    try:
        return packer(len(ranges)).pack(*values)
    except struct.error as e:
        raise TypeError(f"a neighbour entry that is not numbers: {e}") from None


def pack_entries(values: list[Any]) -> tuple[bytes, bool]:
    """A list's entries, (id, bearing, rssi, range) each end to end, packed as `packer` packs
    them, and whether a NaN range in the packing stands for None (`pack_with_nones`)."""
    if len(values) >= 4 and values[3] is None:  # no range sensor, most likely
        return pack_with_nones(values), True
    try:
        return packer(len(values) // 4).pack(*values), False
    except struct.error:  # a range None (a malformed entry raises TypeError there)
        return pack_with_nones(values), True


def _gathered(batch: list[Pending]) -> tuple[I64, F64, I64, F64, Mask]:
    """The pending lists' rovers, times, lengths, entries (id, bearing, rssi, range; one row
    each) and whether a NaN range stands for None, in order."""
    if not any(type(item) is ListBlock for item in batch):
        entries: list[Entry] = batch  # type: ignore[assignment]
        return _gathered_entries(entries)
    parts: list[tuple[I64, F64, I64, F64, Mask]] = []
    run: list[Entry] = []
    for item in batch:
        if type(item) is ListBlock:
            if run:
                parts.append(_gathered_entries(run))
                run = []
            flat: F64 = np.column_stack(
                (item.ids, item.bearings_rad, item.rssis_dbm, item.ranges_m)
            ).astype(np.float64)
            lists = item.lists
            parts.append(  # a block's NaN ranges are all None (its wire has no NaN)
                (item.rover_ids, item.t_s, np.diff(item.starts), flat, np.ones(lists, np.bool_))
            )
        else:
            run.append(item)  # type: ignore[arg-type]
    if run:
        parts.append(_gathered_entries(run))
    a, t, counts, flats, unknown = zip(*parts, strict=True)
    return (
        np.concatenate(a).astype(np.int64, copy=False),
        np.concatenate(t).astype(np.float64, copy=False),
        np.concatenate(counts).astype(np.int64, copy=False),
        np.concatenate(flats).reshape(-1, 4),
        np.concatenate(unknown),
    )


def _gathered_entries(batch: list[Entry]) -> tuple[I64, F64, I64, F64, Mask]:
    r = len(batch)
    counts = np.fromiter(map(_LEN, batch), np.int64, r)
    flat = np.frombuffer(b"".join(map(_PACKED, batch)), np.float64).reshape(-1, 4)
    return (
        np.fromiter(map(_A, batch), np.int64, r),
        np.fromiter(map(_T, batch), np.float64, r),
        counts,
        flat,
        np.fromiter(map(_UNKNOWN, batch), np.bool_, r),
    )


def _size(item: Pending) -> int:
    return item.entries if type(item) is ListBlock else item[5]  # type: ignore[return-value]


def _objs(item: Pending) -> Sequence[Neighbour | None]:
    return [None] * item.entries if type(item) is ListBlock else item[3]  # type: ignore[return-value]


class _Batch:
    """The lists of one flush, end to end."""

    def __init__(self, lists: list[Pending]) -> None:
        self.lists = lists
        self.starts: list[int] | None = None  # each item's first entry, made when asked
        self.objs: list[Neighbour | None] | None = None  # each entry's Neighbour, the same

    def list_starts(self) -> list[int]:
        """Each list's (or block's) first entry, counted over the batch."""
        if self.starts is None:
            self.starts = list(accumulate(map(_size, self.lists), initial=0))
        return self.starts

    def made(self, i: int) -> Neighbour:
        """Entry i's Neighbour: the one reported, or one made from the columns given."""
        starts = self.list_starts()
        j = bisect_right(starts, i) - 1
        rec, k = self.lists[j], i - starts[j]
        if type(rec) is ListBlock:
            return rec.neighbour(k)
        got, cols = rec[3][k], rec[4]
        if got is not None:
            return got
        assert cols is not None
        ids, bearings, rssis, ranges, qualities = cols
        return Neighbour(ids[k], bearings[k], rssis[k], ranges[k], qualities[k])


def _ranks_within(groups: I64, keys: I64) -> I64:
    """Each key's count of equal keys before it in its group."""
    order = np.lexsort((np.arange(len(keys)), keys, groups))
    g, k = groups[order], keys[order]
    new = np.r_[True, (g[1:] != g[:-1]) | (k[1:] != k[:-1])]
    starts = np.flatnonzero(new)
    run = np.repeat(starts, np.diff(np.r_[starts, len(k)]))
    ranks = np.empty(len(keys), np.int64)
    ranks[order] = np.arange(len(k)) - run
    return ranks
