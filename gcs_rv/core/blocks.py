"""Many neighbour lists at once, as arrays: what the station's raw lane hands the topology.

Why this exists: at 1000 rovers a list per rover per tick, each one handed over as its own
`ReportColumns` (a tuple per column) and packed by the topology one by one, cost more than
the rest of its way. A `ListBlock` holds a tick's lists end to end, entry columns flat (list j
is entries `starts[j]` to `starts[j + 1]`), and goes into the topology's pending lists as it
is (`Topology.add_block`); a list's `ReportColumns` or an entry's `Neighbour` are made only
when asked (the display, `sensed`), equal to what the per-list way would have kept.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from gcs_rv.core.model import Neighbour, ReportColumns

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]


class ListBlock(NamedTuple):
    """Lists in arrival order. Per list: `rover_ids`, `t_s`, `yaw_rad` (NaN: unknown),
    `starts` (one more than lists); per entry: `ids`, `bearings_rad`, `rssis_dbm`,
    `ranges_m` (NaN: unknown), `qualities`."""

    rover_ids: I64
    t_s: F64
    yaw_rad: F64
    starts: I64
    ids: I64
    bearings_rad: F64
    rssis_dbm: F64
    ranges_m: F64
    qualities: F64

    @property
    def lists(self) -> int:
        return len(self.rover_ids)

    @property
    def entries(self) -> int:
        return len(self.ids)

    def neighbour(self, i: int) -> Neighbour:
        """Entry i (counted over the block) as a `Neighbour`."""
        r = self.ranges_m.item(i)
        return Neighbour(
            self.ids.item(i),
            self.bearings_rad.item(i),
            self.rssis_dbm.item(i),
            None if r != r else r,
            self.qualities.item(i),
        )

    def columns(self, j: int) -> ReportColumns:
        """List j as the `ReportColumns` the station would have handed over for it."""
        a, b = self.starts.item(j), self.starts.item(j + 1)
        yaw = self.yaw_rad.item(j)
        return ReportColumns(
            self.rover_ids.item(j),
            self.t_s.item(j),
            tuple(self.ids[a:b].tolist()),
            tuple(self.bearings_rad[a:b].tolist()),
            tuple(self.rssis_dbm[a:b].tolist()),
            tuple(None if r != r else r for r in self.ranges_m[a:b].tolist()),
            tuple(self.qualities[a:b].tolist()),
            None if yaw != yaw else yaw,
        )
