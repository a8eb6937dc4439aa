"""The station's clock in a simulated run: the simulator's own time, read off its rovers.

With `--speedup X` the world runs X times faster than real time only as long as the machine
keeps up; when it lags, wall time x X runs ahead of the world and every timeout of the core
(staleness, loss, faults) fires early. So in a simulation the station takes its time from the
companions' neighbour lists, whose times follow the sweeps the simulator feeds them: the
station's clock runs with the inputs it decides on, not ahead of them. (The autopilots' own
clocks run ahead of the companions whenever the companions lag, and a station following them
would declare lagging companions lost.) Each source is extrapolated at X from its last
message, never more than `max_ahead_s`; the clock is the median over the sources heard
lately, so one dead rover does not stop it and a few starved processes hold it back instead
of being declared lost. It never runs backwards.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field


@dataclass(slots=True)
class VehicleClock:
    speedup: float
    wall: Callable[[], float] = time.monotonic
    max_ahead_s: float = 1.0
    forget_after_wall_s: float = 5.0
    _sources: dict[Hashable, tuple[float, float]] = field(default_factory=dict)
    _last: float = 0.0
    _cached_at: float = -1.0

    def observe(self, vehicle_time_s: float, source: Hashable = None) -> None:
        """A source's own time now (its clock started with the simulator)."""
        held = self._sources.get(source)
        if held is None or vehicle_time_s > held[0]:
            self._sources[source] = (vehicle_time_s, self.wall())
            self._cached_at = -1.0

    @property
    def synced(self) -> bool:
        return bool(self._sources)

    def now_s(self) -> float:
        wall = self.wall()
        if wall - self._cached_at < 0.001:  # called for every message: once a millisecond
            return self._last
        self._cached_at = wall
        live = [
            t + min((wall - at) * self.speedup, self.max_ahead_s)
            for t, at in self._sources.values()
            if wall - at <= self.forget_after_wall_s
        ]
        if live:
            self._last = max(self._last, statistics.median(live))
        return self._last
