"""A table from int64 keys to int64 values whose look-ups and insertions are array operations.

Why this exists: the topology looks up thousands of (rover, neighbour) pairs a tick
(gcs_rv/core/links.py); a dict would take a Python step per pair. This is open addressing
with linear probing over two numpy arrays, the probes of all the keys at once: each round
settles every key whose place holds it (or holds nothing), and moves the others one place on.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

I64 = npt.NDArray[np.int64]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)  # Fibonacci hashing
EMPTY = np.iinfo(np.int64).min  # the one key that cannot be stored


class KeyIndex:
    """int64 keys -> int64 values: a hash table (open addressing, linear probing) whose
    look-ups and insertions are vectorised."""

    def __init__(self, capacity: int = 32) -> None:
        self._reset(capacity)

    def _reset(self, capacity: int) -> None:
        size = 1 << max(6, (4 * capacity - 1).bit_length())
        self.keys: I64 = np.full(size, EMPTY, dtype=np.int64)
        self.vals: I64 = np.full(size, -1, dtype=np.int64)
        self.shift = np.uint64(64 - (size.bit_length() - 1))
        self.count = 0

    def _slots(self, q: I64) -> I64:
        return ((q.astype(np.uint64) * _GOLDEN) >> self.shift).astype(np.int64)

    def get(self, q: I64) -> I64:
        """The value of each key, -1 where there is none."""
        h = self._slots(q)
        k = self.keys[h]
        hit = k == q
        out = np.where(hit, self.vals[h], -1)
        more = ~hit & (k != EMPTY)
        if not more.any():
            return out
        mask = len(self.keys) - 1
        todo = np.flatnonzero(more)
        h = (h[todo] + 1) & mask
        while len(todo):
            k = self.keys[h]
            hit = k == q[todo]
            out[todo[hit]] = self.vals[h[hit]]
            more = ~hit & (k != EMPTY)
            todo, h = todo[more], (h[more] + 1) & mask
        return out

    def put(self, q: I64, v: I64) -> None:
        """Insert distinct keys that are not in yet."""
        if 4 * (self.count + len(q)) > len(self.keys):
            used = self.keys != EMPTY
            old_k, old_v = self.keys[used], self.vals[used]
            self._reset(self.count + len(q))
            self._place(old_k, old_v)
        self._place(q, v)

    def _place(self, q: I64, v: I64) -> None:
        h, todo, mask = self._slots(q), np.arange(len(q)), len(self.keys) - 1
        self.count += len(q)
        while len(todo):
            free = self.keys[h] == EMPTY
            hf, mine = h[free], todo[free]
            self.keys[hf] = q[mine]  # of keys after one free place, the last write wins it
            won = self.keys[hf] == q[mine]
            self.vals[hf[won]] = v[mine[won]]
            again = ~free
            again[np.flatnonzero(free)[~won]] = True
            todo, h = todo[again], (h[again] + 1) & mask
