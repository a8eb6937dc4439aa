"""The companion's clock: wall time times `speedup`, or the simulator's time when there is one.

Why this exists: every duration of the companion (debounce, staleness, flooding rounds and
ages) is in companion time, and `--speedup X` makes it run X times faster, as rv-sitl's world
does. But rv-sitl runs at X only while the machine keeps up: 60 rovers on two cores, or a
test sharing the CPU, run slower, and a companion whose clock ran on at X would see its
neighbours go stale between sweeps. With the `sim` source the clock therefore follows the
simulator: it extrapolates at X from the latest simulated time heard (the sweeps' and the
autopilot's time stamps), but never more than `max_lead_s` past it, so it waits when the
world waits; silent for `silent_wall_s` of wall time, the simulator is taken to be gone and
the clock runs on at X (so what was heard goes stale, as it should). It never goes
backwards; a simulator restarted at 0 (a run of observations all far behind, not one late
datagram) is continued from where the clock was. Time sources are injected (`base`), so
tests drive it by hand.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol


class Clock(Protocol):
    def __call__(self) -> float: ...

    def observe(self, sim_t_s: float) -> None: ...


class SpeedupClock:
    """Seconds since creation, `speedup` times faster than `base` (wall time)."""

    def __init__(self, speedup: float, base: Callable[[], float] = time.monotonic) -> None:
        self.speedup, self._base = speedup, base
        self._t0 = base()

    def __call__(self) -> float:
        return (self._base() - self._t0) * self.speedup

    def observe(self, sim_t_s: float) -> None:
        return None  # a real rover's time is its own


class SimClock:
    """Follows the simulator's time (see the module docstring)."""

    def __init__(
        self,
        speedup: float,
        base: Callable[[], float] = time.monotonic,
        *,
        max_lead_s: float = 0.3,
        restart_s: float = 5.0,
        restart_count: int = 20,
        silent_wall_s: float = 2.0,
    ) -> None:
        self.speedup, self._base = speedup, base
        self.max_lead_s, self.restart_s, self.restart_count = max_lead_s, restart_s, restart_count
        self.silent_wall_s = silent_wall_s
        self._anchor_t = 0.0  # companion time of the latest observation
        self._anchor_wall = base()
        self._offset = 0.0  # companion time - simulated time
        self._last = 0.0
        self._behind = 0  # consecutive observations far behind the clock

    def __call__(self) -> float:
        wall = self._base() - self._anchor_wall
        ahead = wall * self.speedup
        if wall < self.silent_wall_s:  # silent for longer: the simulator is gone, run on
            ahead = min(ahead, self.max_lead_s)
        self._last = max(self._last, self._anchor_t + ahead)
        return self._last

    def observe(self, sim_t_s: float) -> None:
        now = self()
        t = sim_t_s + self._offset
        if t < now - self.restart_s:
            # a late datagram, or the simulator restarted: only a run of them says restart
            self._behind += 1
            if self._behind < self.restart_count:
                return
            self._offset += now - t
            t = now
        self._behind = 0
        if t >= self._anchor_t:
            self._anchor_t, self._anchor_wall = t, self._base()


def clock_for(source: str, speedup: float) -> Clock:
    return SimClock(speedup) if source == "sim" else SpeedupClock(speedup)
