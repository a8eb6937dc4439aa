"""The windows of bearings the fault monitor keeps: one a (child, parent) pair it watches.

Why this exists: at 1000 rovers some 400 waiting children watch a parent every tick, and a
window kept per pair as a deque (with two queues to say at once that nothing drifted) cost
about 2 us a pair a tick. Every watched pair gets one sample a check, so here the windows are
rows of one array whose columns are the checks (a ring), and a check's drifts are estimated
for all rows at once; only a row whose estimate comes near the threshold is read as the
monitor reads a window (tests/core/test_faults_reference.py holds the monitor equal to its
plain reference, window by window).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from gcs_rv.core.model import RoverId

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
Pair = tuple[RoverId, RoverId]  # (child, parent)

# How far below the threshold an estimate sends a window to be read: more than the rounding
# of the estimate's wrap (bearings of any size the sensors give)
MARGIN_RAD = 1e-6


class BearingWindows:
    """Each watched pair's bearings of the last `window_s`, oldest first: a sample is let go
    once a later check is more than `window_s` after it (as a deque's front is popped)."""

    def __init__(self, window_s: float, columns: int = 64) -> None:
        self.window_s = window_s
        self._check = -1  # the number of the latest check; its column is check % columns
        self._times: F64 = np.full(columns, math.nan)  # each column's check time
        self._bearings: F64 = np.full((16, columns), math.nan)  # [row, column]
        self._start: I64 = np.zeros(16, dtype=np.int64)  # each row's oldest check kept
        self._rows: dict[Pair, int] = {}
        self._free: list[int] = list(range(15, -1, -1))

    def pairs(self) -> list[Pair]:
        return list(self._rows)

    def drop(self, key: Pair) -> None:
        row = self._rows.pop(key, None)
        if row is not None:
            self._free.append(row)

    def add(self, now_s: float, keys: Sequence[Pair], bearings: Sequence[float]) -> I64:
        """A check at `now_s`: a sample of `bearings[i]` for `keys[i]` (distinct keys), every
        other window dropped. Returns the keys' rows, for `near`."""
        self._check += 1
        check = self._check
        live = set(keys)
        for key in [k for k in self._rows if k not in live]:
            self.drop(key)
        get = self._rows.get
        rows = [get(key) for key in keys]  # (a new pair's row: None until it is given one)
        if None in rows:
            pairs = zip(keys, rows, strict=True)
            rows = [self._new_row(key, check) if r is None else r for key, r in pairs]
        at = np.array(rows, dtype=np.int64)
        self._let_go(at, now_s)
        if len(at) and check - int(self._start[at].min()) >= len(self._times):
            self._widen()  # (else the new sample would overwrite the oldest kept)
        column = check % len(self._times)
        self._times[column] = now_s
        self._bearings[at, column] = bearings
        return at

    def near(self, at: I64, threshold_rad: float) -> I64:
        """Of the rows `at` (as `add` returned them), the indices of those whose greatest turn
        from their oldest sample may exceed `threshold_rad` (an estimate that may err above
        it, never below it by more than MARGIN_RAD; a NaN oldest sample: none)."""
        if not len(at):
            return np.zeros(0, dtype=np.int64)
        columns = len(self._times)
        check = self._check
        start = self._start[at]
        calls = check - (check - np.arange(columns)) % columns  # each column's check number
        window = self._bearings[at]
        window[calls[None, :] < start[:, None]] = math.nan  # not (or no longer) in the window
        turn = window - self._bearings[at, start % columns][:, None]
        turn = np.abs(turn - math.tau * np.rint(turn / math.tau))
        drift = np.fmax.reduce(turn, axis=1)  # (NaN passed over; all NaN: NaN)
        return np.flatnonzero(drift > threshold_rad - MARGIN_RAD)

    def samples(self, key: Pair) -> list[tuple[float, float]]:
        """The key's window, (t_s, bearing_rad) oldest first."""
        row = self._rows[key]
        columns = len(self._times)
        calls = range(int(self._start[row]), self._check + 1)
        times, bearings = self._times.tolist(), self._bearings[row].tolist()
        return [(times[c % columns], bearings[c % columns]) for c in calls]

    def _new_row(self, key: Pair, check: int) -> int:
        """A row for a pair not watched before `check`: its window starts there."""
        if not self._free:
            self._grow()
        row = self._rows[key] = self._free.pop()
        self._start[row] = check
        return row

    def _let_go(self, at: I64, now_s: float) -> None:
        """Each row's oldest samples more than `window_s` before `now_s`, let go (the new
        check's own sample, at `now_s`, is never among them)."""
        columns, check = len(self._times), self._check
        while len(at):
            start = self._start[at]
            old = (start < check) & (now_s - self._times[start % columns] > self.window_s)
            if not old.any():
                return
            self._start[at[old]] += 1

    def _grow(self) -> None:
        n = len(self._start)
        bearings = np.full((2 * n, len(self._times)), math.nan)
        bearings[:n] = self._bearings
        start = np.zeros(2 * n, dtype=np.int64)
        start[:n] = self._start
        self._bearings, self._start = bearings, start
        self._free += range(2 * n - 1, n - 1, -1)

    def _widen(self) -> None:
        """Twice the columns, each check's sample moved to its column in the wider ring."""
        old = len(self._times)
        columns = 2 * old
        calls = (self._check - 1) - (self._check - 1 - np.arange(old)) % old  # before this one
        kept = calls >= 0
        times = np.full(columns, math.nan)
        times[calls[kept] % columns] = self._times[kept]
        bearings = np.full((len(self._start), columns), math.nan)
        bearings[:, calls[kept] % columns] = self._bearings[:, kept]
        self._times, self._bearings = times, bearings
