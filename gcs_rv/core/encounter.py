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
        key = (a, b)
        was = key in self._met
        now = obs is not None and self._close(obs, was)
        if now:
            self._met.add(key)
        else:
            self._met.discard(key)
        return now

    def _close(self, obs: Neighbour, was_met: bool) -> bool:
        cfg = self.config
        if obs.range_m is not None:
            limit = cfg.release_range_m if was_met else cfg.encounter_range_m
            return obs.range_m <= limit
        threshold = cfg.encounter_rssi_dbm - (cfg.release_db if was_met else 0.0)
        return obs.rssi_dbm >= threshold

    def forget(self, rover: RoverId) -> None:
        self._met = {k for k in self._met if rover not in k}
