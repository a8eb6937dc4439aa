"""The yaw each (rover, neighbour) pair was last listed at: eq. (1)'s R(theta) of the scan.

Why this exists: the control law corrects a sensed bearing for the rover's turn since the
scan, by the yaw of the list the pair was last in. Kept as a dict of pairs, that was some
6000 (rover, neighbour) keys rewritten a tick at 1000 rovers (about 1.9 ms, the largest piece
of the station's receive). Here each rover keeps the yaw of its latest list and that list's
ids; a pair its latest list left out keeps the yaw of the last list it was in (a pin, made
when the list that leaves it out arrives; `get` reads the latest list first). A block of the
raw lane whose lists name the same neighbours as each rover's last list (the usual tick) is
taken as array operations, with only the rovers' yaws stored; any other list goes the way of
`note`. `get` answers as the dict of pairs would (tests/core/test_scanyaws.py holds the two
equal).
"""

from __future__ import annotations

from collections.abc import Iterable
from itertools import compress

import numpy as np
import numpy.typing as npt

from gcs_rv.core.blocks import ListBlock
from gcs_rv.core.model import RoverId

I64 = npt.NDArray[np.int64]
_NONE = np.iinfo(np.int64).min  # an empty place in a row of sorted ids (no rover's id)
_ROWS_MAX = 1 << 16


class ScanYaws:
    """(rover, neighbour) -> the yaw (rad, None: unknown) of the last list that named the
    neighbour; None for a pair never listed."""

    def __init__(self) -> None:
        self._yaw: dict[RoverId, float | None] = {}  # each rover's latest list's yaw
        self._ids: dict[RoverId, frozenset[RoverId]] = {}  # ... and whom it named
        self._pins: dict[RoverId, dict[RoverId, float | None]] = {}  # named before, not since
        # for blocks: rover r's latest list as row r, its ids sorted and padded in front (ids
        # from 0 to _ROWS_MAX; a block naming any other rover goes list by list)
        self._rows: I64 = np.full((0, 1), _NONE, dtype=np.int64)
        self._stale: set[RoverId] = set()  # rows not rewritten since `note`

    def get(self, rover: RoverId, neighbour: RoverId) -> float | None:
        ids = self._ids.get(rover)
        if ids is None:
            return None
        if neighbour in ids:
            return self._yaw[rover]
        pins = self._pins.get(rover)
        return None if pins is None else pins.get(neighbour)

    def note(self, rover: RoverId, ids: Iterable[RoverId], yaw_rad: float | None) -> None:
        """A list of `rover`'s, naming `ids`, scanned at `yaw_rad`."""
        named = frozenset(ids)
        before = self._ids.get(rover)
        if before is not None and before != named:
            gone = before - named
            if gone:  # (a pin of a neighbour named again is shadowed by the latest list)
                pins = self._pins.setdefault(rover, {})
                was = self._yaw[rover]
                for n in gone:
                    pins[n] = was
        self._ids[rover] = named
        self._yaw[rover] = yaw_rad
        self._stale.add(rover)

    def note_block(self, block: ListBlock) -> None:
        """`note` of each list of the block, in order."""
        if not block.lists:
            return
        rover_ids = block.rover_ids
        rovers: list[RoverId] = rover_ids.tolist()
        counts = np.diff(block.starts)
        width = max(int(counts.max()), 1)
        if width > self._rows.shape[1]:  # wider rows: the padding goes in front, still sorted
            pad = np.full((len(self._rows), width - self._rows.shape[1]), _NONE, np.int64)
            self._rows = np.hstack([pad, self._rows])
        width = self._rows.shape[1]
        lists = np.repeat(np.arange(len(rovers)), counts)
        place = np.arange(block.entries) - np.repeat(block.starts[:-1], counts)
        named = np.full((len(rovers), width), _NONE, dtype=np.int64)
        named[lists, place] = block.ids
        named.sort(axis=1)
        top = int(rover_ids.max())
        if len(set(rovers)) < len(rovers) or int(rover_ids.min()) < 0 or top >= _ROWS_MAX:
            same = np.zeros(len(rovers), dtype=np.bool_)  # a rover twice: each list in turn
        else:
            self._grow(top)
            same = (self._rows[rover_ids] == named).all(1)
            if self._stale:
                stale = self._stale
                same &= np.array([r not in stale for r in rovers])
        yaws: list[float | None] = block.yaw_rad.tolist()
        if np.isnan(block.yaw_rad).any():
            yaws = [None if y != y else y for y in yaws]
        if same.all():  # the usual tick: the same neighbours as each rover's last list
            self._yaw.update(zip(rovers, yaws, strict=True))
            return
        self._yaw.update(zip(compress(rovers, same), compress(yaws, same), strict=True))
        ids = block.ids.tolist()
        starts = block.starts.tolist()
        changed = np.flatnonzero(~same).tolist()
        for i in changed:  # in order; then each one's row is its last list's
            self.note(rovers[i], ids[starts[i] : starts[i + 1]], yaws[i])
        for i in changed:
            rover = rovers[i]
            self._stale.discard(rover)
            if 0 <= rover < _ROWS_MAX:
                self._grow(rover)
                self._rows[rover] = named[i]

    def _grow(self, rover: RoverId) -> None:
        """Rows (one per rover id, from 0) up to `rover`'s."""
        n = len(self._rows)
        if rover >= n:
            grown = np.full((max(rover + 1, 2 * n), self._rows.shape[1]), _NONE, np.int64)
            grown[:n] = self._rows
            self._rows = grown

    def as_dict(self) -> dict[tuple[RoverId, RoverId], float | None]:
        """Every pair ever listed -> its yaw, as the dict of pairs held it."""
        out: dict[tuple[RoverId, RoverId], float | None] = {}
        for rover, pins in self._pins.items():
            out.update(((rover, n), y) for n, y in pins.items())
        for rover, ids in self._ids.items():
            y = self._yaw[rover]
            out.update(((rover, n), y) for n in ids)
        return out
