"""When has a rover met another (DESIGN decision 7)?

An encounter is range <= epsilon where a range is known, else RSSI >= the encounter threshold
(the paper: -22 dBm, about 2 m). Once met, a pair stays met until the range grows past
`release_range_m` or the RSSI falls `release_db` below the threshold, so that noise at the
threshold does not make a merged rover flap between merged and moving.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from gcs_rv.core.model import Neighbour, RoverId


@dataclass(frozen=True, slots=True)
class EncounterConfig:
    encounter_range_m: float = 2.0  # epsilon
    release_range_m: float = 3.0
    encounter_rssi_dbm: float = -22.0
    release_db: float = 6.0

    def __post_init__(self) -> None:
        if self.release_range_m < self.encounter_range_m or self.release_db < 0:
            raise ValueError("the release thresholds must be looser than the encounter ones")


Sensing = Callable[[RoverId, RoverId], Neighbour | None]


@dataclass(slots=True)
class Encounters:
    config: EncounterConfig = field(default_factory=EncounterConfig)
    _met: set[tuple[RoverId, RoverId]] = field(default_factory=set)

    def met(self, a: RoverId, b: RoverId, sensed: Sensing) -> bool:
        """Has `a` met `b`? From a's own sensing of b, else b's sensing of a."""
        obs = sensed(a, b) or sensed(b, a)
        if obs is None:
            self._met.discard((a, b))
            return False
        return self.observe(a, b, obs.range_m, obs.rssi_dbm)

    def observe(self, a: RoverId, b: RoverId, range_m: float | None, rssi_dbm: float) -> bool:
        """`met` for one observation of b by a, given as its range and RSSI (the companion's
        tracker calls this for every neighbour of every sweep: no Neighbour built)."""
        key = (a, b)
        cfg = self.config
        was = key in self._met
        if range_m is not None:
            now = range_m <= (cfg.release_range_m if was else cfg.encounter_range_m)
        else:
            now = rssi_dbm >= cfg.encounter_rssi_dbm - (cfg.release_db if was else 0.0)
        if now:
            self._met.add(key)
        elif was:
            self._met.discard(key)
        return now

    def forget(self, rover: RoverId) -> None:
        self._met = {k for k in self._met if rover not in k}
