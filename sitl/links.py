"""The radio links of the world at one instant, as arrays.

Why this exists: with 60 rovers gathered, every pair is within reach (1,770 links, 3,540
directed), and the simulator needs them at 10-20 Hz: each reading asks for the links of one
rover, the air relay for the peers of one rover, the ground truth for all of them. Built pair by
pair in Python that was most of rv-sitl's time; here a step's links are a handful of numpy
operations over every pair at once, the line of sight (the costly part) is kept for pairs whose
ends have not moved, and `LinkTruth` objects are made only when someone asks for the whole set.

Rovers are kept in one fixed order (the scenario's); a link is (a, b) with a before b in it,
and each rover's links are listed in that order of the other end, so the fast noise the
simulator draws per reading comes in the same order whatever the fleet's state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from sitl.radio import Radio
from sitl.world import World

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class LinkTruth:
    a: int
    b: int
    distance_m: float
    rssi_dbm: float  # boresight mean, no fast noise
    los: bool
    up: bool


@dataclass(frozen=True, slots=True)
class Heard:
    """One rover's links not cut, in the order of the other end: what its sensors can hear."""

    others: list[int]
    rssi_dbm: FloatArray  # boresight means
    bearing_world_rad: FloatArray  # the world direction toward each
    distance_m: FloatArray  # the true distance to each


class LinkTable:
    """Compute with `update(positions, powered, cut)`; then ask."""

    def __init__(self, ids: list[int], world: World, radio: Radio, sense_dbm: float) -> None:
        self.ids = list(ids)
        self._slot = {r: i for i, r in enumerate(self.ids)}
        self._ids = np.array(self.ids, dtype=np.intp)
        self.world, self.radio, self.sense_dbm = world, radio, sense_dbm
        n = len(self.ids)
        self._last_xy = np.full((n, 2), np.nan)
        self._los_known = np.zeros((n, n), dtype=bool)
        self._los = np.zeros((n, n), dtype=bool)
        empty_i, empty_f = np.zeros(0, dtype=np.intp), np.zeros(0)
        self._a, self._b, self._d, self._rssi = empty_i, empty_i, empty_f, empty_f
        self._los_ab, self._up = np.zeros(0, dtype=bool), np.zeros(0, dtype=bool)
        self._src, self._dst, self._angle = empty_i, empty_i, empty_f
        self._dir_rssi, self._dir_up, self._dir_cut = empty_f, self._up, self._up
        self._dir_d = empty_f
        self._offsets = np.zeros(n + 1, dtype=np.intp)
        self._truth: dict[tuple[int, int], LinkTruth] | None = None

    def update(
        self,
        xy: FloatArray,
        powered: npt.NDArray[np.bool_],
        cut: set[tuple[int, int]],
        reach_m: float,
    ) -> None:
        """The links of every pair of powered rovers within `reach_m`; xy and powered are in
        the order of `ids`."""
        moved = ~np.all(xy == self._last_xy, axis=1)
        self._last_xy = xy.copy()
        if moved.any():
            self._los_known[moved, :] = False
            self._los_known[:, moved] = False
        on = np.flatnonzero(powered)
        iu, ju = np.triu_indices(len(on), 1)
        a, b = on[iu], on[ju]
        delta = xy[b] - xy[a]
        d = np.hypot(delta[:, 0], delta[:, 1])
        keep = d <= reach_m
        a, b, d, delta = a[keep], b[keep], d[keep], delta[keep]
        need = ~self._los_known[a, b]
        if need.any():  # line of sight for every pair that moved, in one go
            na, nb = a[need], b[need]
            clear = self.world.line_of_sight_many(xy[na], xy[nb])
            self._los[na, nb] = clear
            self._los_known[na, nb] = True
        los = self._los[a, b]
        ids = self.ids
        pairs = (
            [(ids[i], ids[j]) for i, j in zip(a.tolist(), b.tolist(), strict=True)]
            if self.radio.config.shadowing_db > 0
            else []
        )  # only a shadowed radio needs the ids of each link
        rssi = self.radio.mean_rssi_many_dbm(pairs, d, los)
        cut_ab = np.zeros(len(a), dtype=bool)
        for x, y in cut:
            if x in self._slot and y in self._slot:
                i, j = sorted((self._slot[x], self._slot[y]))
                cut_ab |= (a == i) & (b == j)
        up = (rssi >= self.sense_dbm) & ~cut_ab
        self._a, self._b, self._d, self._rssi, self._los_ab, self._up = a, b, d, rssi, los, up
        # Directed: each link from both ends, sorted by (from, to).
        src, dst = np.concatenate([a, b]), np.concatenate([b, a])
        angle = np.concatenate(
            [np.arctan2(delta[:, 1], delta[:, 0]), np.arctan2(-delta[:, 1], -delta[:, 0])]
        )
        order = np.lexsort((dst, src))
        self._src, self._dst, self._angle = src[order], dst[order], angle[order]
        self._dir_rssi = np.concatenate([rssi, rssi])[order]
        self._dir_d = np.concatenate([d, d])[order]
        self._dir_up = np.concatenate([up, up])[order]
        self._dir_cut = np.concatenate([cut_ab, cut_ab])[order]
        self._offsets = np.searchsorted(self._src, np.arange(len(self.ids) + 1))
        self._truth = None

    def heard(self, rover: int) -> Heard:
        """`rover`'s links not cut, in the order of the other end."""
        i = self._slot[rover]
        lo, hi = self._offsets[i], self._offsets[i + 1]
        sel = np.arange(lo, hi)[~self._dir_cut[lo:hi]]
        others = self._ids[self._dst[sel]].tolist()
        return Heard(others, self._dir_rssi[sel], self._angle[sel], self._dir_d[sel])

    def peers(self, rover: int) -> tuple[int, ...]:
        """The rovers `rover`'s link to is up."""
        i = self._slot.get(rover)
        if i is None:
            return ()
        lo, hi = self._offsets[i], self._offsets[i + 1]
        sel = np.arange(lo, hi)[self._dir_up[lo:hi]]
        return tuple(self._ids[self._dst[sel]].tolist())

    def truth(self) -> dict[tuple[int, int], LinkTruth]:
        """Every link as (a, b) -> LinkTruth (made once per update, when asked for)."""
        if self._truth is None:
            ids = self.ids
            self._truth = {
                (ids[i], ids[j]): LinkTruth(ids[i], ids[j], d, r, los, up)
                for i, j, d, r, los, up in zip(
                    self._a.tolist(),
                    self._b.tolist(),
                    self._d.tolist(),
                    self._rssi.tolist(),
                    self._los_ab.tolist(),
                    self._up.tolist(),
                    strict=True,
                )
            }
        return self._truth
