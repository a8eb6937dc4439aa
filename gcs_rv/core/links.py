"""The directed links of the topology as arrays, and the neighbour lists waiting for them.

Why this exists: the station runs the hysteresis machine of gcs_rv/core/topology.py over
every directed link of the fleet every tick (about 6000 at 1000 rovers). Here each link a->b
is a slot in a set of numpy arrays (its state, its times, its last sample), so that a tick
is a few array operations instead of a Python loop, and a neighbour list is only buffered
when it arrives: the buffered lists are applied in bulk at the next read (`flush`), exactly
as if each had been applied on arrival, in arrival order.

Order is kept where it decides something. Lists of different rovers touch disjoint links, so
only one rover's lists are ordered among themselves: they are applied in rounds (round k holds
each rover's k-th buffered list), and a list naming the same neighbour twice in sub-rounds.
Slots are created in arrival order and keep it (as the keys of a dict would): the order in
which links were first heard decides which reverse of a forgotten link went first
(`walk`), and the order in which edges enter G.

Rover ids must fit a signed 32-bit integer (MAVLink's are 1-250): a pair is the key
(a << 32) + b, ordered as (a, b) is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from gcs_rv.core.model import Neighbour, RoverId

DOWN, PENDING, UP = 0, 1, 2

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
Mask = npt.NDArray[np.bool_]

_FIELDS: tuple[tuple[str, Any, Any], ...] = (  # name, dtype, value of a fresh slot
    ("src", np.int64, 0),
    ("dst", np.int64, 0),
    ("src_ix", np.int64, 0),  # dense rover indices (`LinkStore.rix`)
    ("dst_ix", np.int64, 0),
    ("rev", np.int64, -1),  # the slot of b->a, or -1
    ("state", np.int8, DOWN),
    ("since", np.float64, 0.0),
    ("seen", np.float64, -math.inf),
    ("resume", np.float64, -math.inf),
    ("omitted", np.bool_, False),
    ("bearing", np.float64, 0.0),
    ("rssi", np.float64, 0.0),
    ("range", np.float64, math.nan),  # NaN: unknown
    ("quality", np.float64, 0.0),
    ("obj", object, None),  # the reported Neighbour itself, or None: built on demand
)


def pair_keys(a: I64, b: I64) -> I64:
    return (a << 32) + b


def key_pairs(keys: I64) -> tuple[list[int], list[int]]:
    """(a list, b list) of keys made by `pair_keys`."""
    a = (keys + (1 << 31)) >> 32
    return a.tolist(), (keys - (a << 32)).tolist()


class LinkStore:
    """Every directed link a->b ever listed (and not forgotten), one slot each."""

    def __init__(
        self, sense_up_dbm: float, sense_down_dbm: float, debounce_s: float, stale_s: float,
        lost_s: float,
    ) -> None:  # fmt: skip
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
        self.bearing: F64
        self.rssi: F64
        self.range: F64
        self.quality: F64
        self.obj: npt.NDArray[np.object_]
        self.sorted_keys: I64 = np.zeros(0, np.int64)  # every slot's key, ascending
        self.sorted_slots: I64 = np.zeros(0, np.int64)  # ... and its slot
        self.slot_of: dict[tuple[RoverId, RoverId], int] = {}
        self.rix: dict[RoverId, int] = {}  # rover id -> dense index, in order of appearance
        self.reporters: set[RoverId] = set()  # every rover that sent a list
        # the buffer: one entry per list, and their entries end to end
        self.rep_a: list[RoverId] = []
        self.rep_t: list[float] = []
        self.rep_n: list[int] = []
        self.ids: list[RoverId] = []
        self.bearings: list[float] = []
        self.rssis: list[float] = []
        self.ranges: list[float | None] = []
        self.qualities: list[float] = []
        self.objs: list[Neighbour | None] = []

    # -- slots ------------------------------------------------------------------------------

    def _resize(self, capacity: int) -> None:
        n = self.n
        for name, dtype, fresh in _FIELDS:
            grown = np.full(capacity, fresh, dtype=dtype)
            grown[:n] = getattr(self, name)[:n]
            setattr(self, name, grown)

    def _dense(self, ids: list[RoverId]) -> I64:
        rix = self.rix
        for r in ids:
            if r not in rix:
                rix[r] = len(rix)
        return np.array([rix[r] for r in ids], dtype=np.int64)

    def _create(self, keys: I64, a: I64, b: I64) -> None:
        """New slots for these (unknown, distinct) keys, in this order."""
        k, n = len(keys), self.n
        if n + k > len(self.src):
            self._resize(max(2 * len(self.src), n + k))
        new = np.arange(n, n + k, dtype=np.int64)
        self.src[n : n + k], self.dst[n : n + k] = a, b
        a_list, b_list = a.tolist(), b.tolist()
        self.src_ix[n : n + k] = self._dense(a_list)
        self.dst_ix[n : n + k] = self._dense(b_list)
        self.slot_of.update(zip(zip(a_list, b_list, strict=True), new.tolist(), strict=True))
        order = np.argsort(keys, kind="stable")
        at = np.searchsorted(self.sorted_keys, keys[order])
        self.sorted_keys = np.insert(self.sorted_keys, at, keys[order])
        self.sorted_slots = np.insert(self.sorted_slots, at, new[order])
        self.n = n + k
        back = self.find(pair_keys(b, a))
        has = back >= 0
        self.rev[new[has]] = back[has]
        self.rev[back[has]] = new[has]

    def find(self, keys: I64) -> I64:
        """The slot of each key, -1 where there is none."""
        sk = self.sorted_keys
        if len(sk) == 0:
            return np.full(len(keys), -1, dtype=np.int64)
        at = np.minimum(np.searchsorted(sk, keys), len(sk) - 1)
        return np.where(sk[at] == keys, self.sorted_slots[at], -1)

    def forget(self, keep: Mask) -> None:
        """Keep only the slots where `keep`, in their order."""
        n = self.n
        for name, _dtype, _fresh in _FIELDS:
            arr = getattr(self, name)
            kept = arr[:n][keep]
            arr[: len(kept)] = kept
            arr[len(kept) : n] = _fresh
        self.n = m = int(keep.sum())
        keys = pair_keys(self.src[:m], self.dst[:m])
        self.sorted_slots = np.argsort(keys, kind="stable")
        self.sorted_keys = keys[self.sorted_slots]
        pairs = zip(self.src[:m].tolist(), self.dst[:m].tolist(), strict=True)
        self.slot_of = {pair: i for i, pair in enumerate(pairs)}
        self.rev[:m] = self.find(pair_keys(self.dst[:m], self.src[:m]))

    # -- lists ------------------------------------------------------------------------------

    def buffer(
        self,
        a: RoverId,
        t_s: float,
        ids: Sequence[RoverId],
        bearings: Sequence[float],
        rssis: Sequence[float],
        ranges: Sequence[float | None],
        qualities: Sequence[float],
        objs: Sequence[Neighbour] | None,
    ) -> None:
        k = len(ids)
        if not (len(bearings) == len(rssis) == len(ranges) == len(qualities) == k):
            raise ValueError("the columns of a neighbour list must have one length")
        self.rep_a.append(a)
        self.rep_t.append(t_s)
        self.rep_n.append(k)
        self.ids.extend(ids)
        self.bearings.extend(bearings)
        self.rssis.extend(rssis)
        self.ranges.extend(ranges)
        self.qualities.extend(qualities)
        if objs is None:
            self.objs.extend([None] * k)
        else:
            self.objs.extend(objs)

    def flush(self) -> None:
        """Apply the buffered lists, as if each had been applied when it arrived."""
        if not self.rep_a:
            return
        rep_a = np.array(self.rep_a, dtype=np.int64)
        rep_t = np.array(self.rep_t, dtype=np.float64)
        counts = np.array(self.rep_n, dtype=np.int64)
        e = len(self.ids)
        ids = np.fromiter(self.ids, np.int64, e)
        bearing = np.fromiter(self.bearings, np.float64, e)
        rssi = np.fromiter(self.rssis, np.float64, e)
        quality = np.fromiter(self.qualities, np.float64, e)
        nones = self.ranges.count(None)
        if nones == 0:
            rng, unknown = np.fromiter(self.ranges, np.float64, e), np.zeros(e, np.bool_)
        elif nones == e:
            rng, unknown = np.full(e, math.nan), np.ones(e, np.bool_)
        else:
            unknown = np.fromiter((r is None for r in self.ranges), np.bool_, e)
            rng = np.array(self.ranges, dtype=np.float64)  # None -> NaN
        objs = np.empty(e, dtype=object)
        objs[:] = self.objs
        self.reporters.update(self.rep_a)
        rep_ix = self._dense(self.rep_a)
        repeated = len(set(self.rep_a)) < len(rep_a)  # a rover with two lists in the batch
        self.rep_a, self.rep_t, self.rep_n = [], [], []
        self.ids, self.bearings, self.rssis, self.ranges, self.qualities, self.objs = (
            [], [], [], [], [], []
        )  # fmt: skip

        of = np.repeat(np.arange(len(rep_a)), counts)  # each entry's list
        a, t = rep_a[of], rep_t[of]
        fine = (ids != a) & np.isfinite(rssi) & np.isfinite(bearing)
        fine &= unknown | (np.isfinite(rng) & (rng >= 0.0))
        valid = np.flatnonzero(fine)  # in arrival order
        a, t, ids = a[valid], t[valid], ids[valid]
        keys = pair_keys(a, ids)
        slots = self.find(keys)
        if (slots < 0).any():
            fresh = np.flatnonzero(slots < 0)
            _, first = np.unique(keys[fresh], return_index=True)
            at = fresh[np.sort(first)]  # each new key's first entry, in arrival order
            self._create(keys[at], a[at], ids[at])
            slots = self.find(keys)
        columns = (bearing[valid], rssi[valid], rng[valid], quality[valid], objs[valid])
        if not repeated and (len(slots) == 0 or np.bincount(slots).max() == 1):
            self._samples(slots, t, list(columns))  # the usual batch: one list per rover
            self._omissions(rep_ix, rep_t, slots)
            return
        rep_round = _ranks_within(np.zeros(len(rep_a), np.int64), rep_a)
        rounds = rep_round[of[valid]]  # round k: each rover's k-th list
        sub = _ranks_within(rounds, keys)  # the same neighbour twice in one list
        for k in range(int(rep_round.max()) + 1):
            in_round = rounds == k
            for j in range(int(sub[in_round].max(initial=0)) + 1):
                pick = np.flatnonzero(in_round & (sub == j))
                self._samples(slots[pick], t[pick], [c[pick] for c in columns])
            lists = np.flatnonzero(rep_round == k)
            self._omissions(rep_ix[lists], rep_t[lists], slots[in_round])

    def _samples(self, s: I64, t: F64, columns: list[npt.NDArray[Any]]) -> None:
        """One sample each for distinct slots `s`: the machine's sample step."""
        late = t < self.seen[s]  # an older sample arriving late changes nothing
        keep = ~late
        s, t = s[keep], t[keep]
        bearing, rssi, rng, quality, objs = (c[keep] for c in columns)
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
        self.bearing[s], self.rssi[s], self.range[s] = bearing, rssi, rng
        self.quality[s], self.obj[s] = quality, objs

    def _omissions(self, a_ix: I64, t: F64, listed: I64) -> None:
        """Lists of distinct rovers (dense indices `a_ix`) at `t` listed the slots `listed`:
        a link of theirs left out, older than its list, is DOWN at once."""
        n = self.n
        by_rover = np.full(len(self.rix), math.nan)
        by_rover[a_ix] = t
        t_of = by_rover[self.src_ix[:n]]
        out = self.seen[:n] < t_of  # NaN (not in these lists) compares False
        out[listed] = False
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
        """Advance the machines to `now_s` where `topology.py`'s walk does, forget the links
        of rovers not `alive` (by dense index); each edge's forward slot (a < b, in slot
        order) and its weight."""
        self.flush()
        n = self.n
        src, dst, rev = self.src[:n], self.dst[:n], self.rev[:n]
        live, dst_live = alive[self.src_ix[:n]], alive[self.dst_ix[:n]]
        forward = src < dst
        ahead = np.flatnonzero(forward & live & dst_live)
        self._advance(ahead, now_s)
        up_ahead = ahead[self.state[ahead] == UP]
        back = rev[up_ahead]
        back = back[back >= 0]
        slot = np.arange(n)
        # a link b->a (a < b) with no a->b of its own, or whose a->b is forgotten before it
        gone_first = ~live[rev] & (rev < slot) if not live.all() else np.zeros(n, np.bool_)
        alone = np.flatnonzero(~forward & live & ((rev < 0) | gone_first))
        self._advance(np.concatenate((back, alone)), now_s)
        both = up_ahead[(rev[up_ahead] >= 0)]
        both = both[self.state[rev[both]] == UP]
        r_ab, r_ba = self.range[both], self.range[rev[both]]
        weight = (r_ab + r_ba) / 2.0
        weight[np.isnan(weight)] = 1.0
        if not live.all():
            self.forget(live)
            both = np.cumsum(live)[both] - 1
        return both, weight

    # -- reads ------------------------------------------------------------------------------

    def sample(self, s: int) -> Neighbour:
        """Slot s's last sample, as reported."""
        obj = self.obj[s]
        if obj is None:
            r = self.range.item(s)
            obj = self.obj[s] = Neighbour(
                int(self.dst.item(s)),
                self.bearing.item(s),
                self.rssi.item(s),
                None if math.isnan(r) else r,
                self.quality.item(s),
            )
        assert isinstance(obj, Neighbour)
        return obj

    def keys(self) -> I64:
        return pair_keys(self.src[: self.n], self.dst[: self.n])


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
