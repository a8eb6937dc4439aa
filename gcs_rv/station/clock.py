"""The station's clock in a simulated run: the simulator's own time, read off its rovers.

With `--speedup X` the world runs X times faster than real time only as long as the machine
keeps up; when it lags, wall time x X runs ahead of the world and every timeout of the core
(staleness, loss, faults) fires early. So in a simulation the station takes its time from the
autopilots' own clocks (ATTITUDE.time_boot_ms: the simulator's time, every rover booted at
0) and interpolates between their messages at X, never more than `max_ahead_s` past the
latest one: if the world stalls, the station's time stalls with it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass(slots=True)
class VehicleClock:
    speedup: float
    wall: Callable[[], float] = time.monotonic
    max_ahead_s: float = 1.0
    _sim_s: float | None = None
    _wall_at: float = field(default=0.0)

    def observe(self, vehicle_time_s: float) -> None:
        """A rover's own time (its boot time is the simulator's start)."""
        if self._sim_s is None or vehicle_time_s > self._sim_s:
            self._sim_s, self._wall_at = vehicle_time_s, self.wall()

    @property
    def synced(self) -> bool:
        return self._sim_s is not None

    def now_s(self) -> float:
        if self._sim_s is None:
            return 0.0
        ahead = (self.wall() - self._wall_at) * self.speedup
        return self._sim_s + min(ahead, self.max_ahead_s)
