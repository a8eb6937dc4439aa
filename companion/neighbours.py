"""Who is a neighbour: RSSI filtering, detection with hysteresis, encounters (pure).

Why this exists: one sweep's DOA estimates are noisy, and a neighbour at the edge of the
sensing range would come and go every sweep; the neighbour list the station builds its graph
from, and the neighbour set N_i this companion floods (Algorithm 2), must not flap. Per
neighbour, the boresight RSSI of each sweep goes through an exponential filter in dB (time
constant `rssi_tau_s`; the paper filtered its RSSI too; a sensed range goes through the same
filter, so that an edge's weight does not flap with the range sensor's noise), then through
the same hysteresis as the station's edges (DESIGN decision 6):

    DOWN --filtered >= sense_up--> PENDING --held for debounce_s--> UP
    UP --filtered < sense_down, or not heard for stale_s--> DOWN
    PENDING --filtered < sense_up, or stale--> DOWN

Only UP neighbours are listed and flooded; a neighbour that is down and below sense_down is
not tracked at all (a dense fleet hears dozens of far access points). An encounter (DESIGN
decision 7) is range <= epsilon where a range is known, else RSSI >= the encounter
threshold, with the core's release hysteresis (gcs_rv.core.encounter); it is exposed in the
companion's state only, since the station decides encounters itself from the lists. A
neighbour's quality is the DOA confidence times how steadily it was heard over the last
`stability_sweeps` sweeps.

Time is an argument everywhere (`now_s`); nothing here reads a clock.
"""

from __future__ import annotations

import enum
import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field

from companion.doa import DoaEstimate, wrap_rad
from gcs_rv.core.encounter import EncounterConfig, Encounters
from gcs_rv.protocol import NeighbourEntry


@dataclass(frozen=True, slots=True)
class DetectionConfig:
    sense_up_dbm: float = -80.0  # the paper's RSSI_min (R_m = 40 m in the field)
    sense_down_dbm: float = -83.0
    debounce_s: float = 2.0
    stale_s: float = 3.0
    rssi_tau_s: float = 1.0
    stability_sweeps: int = 4
    encounter: EncounterConfig = field(default_factory=EncounterConfig)

    def __post_init__(self) -> None:
        if self.sense_down_dbm > self.sense_up_dbm:
            raise ValueError("sense_down_dbm must not be above sense_up_dbm")
        if min(self.debounce_s, self.stale_s, self.rssi_tau_s) < 0:
            raise ValueError("debounce_s, stale_s and rssi_tau_s must be >= 0")
        if self.stability_sweeps < 1:
            raise ValueError("stability_sweeps must be at least 1")


class Detection(enum.StrEnum):
    DOWN = "down"
    PENDING = "pending"
    UP = "up"


@dataclass(frozen=True, slots=True)
class NeighbourView:
    """What this companion knows of one neighbour (for its state and the neighbour list)."""

    system_id: int
    detection: Detection
    rssi_dbm: float  # filtered
    bearing_rad: float  # relative to the body at the end of the latest sweep
    range_m: float | None
    quality: float
    encountered: bool
    last_heard_s: float


@dataclass(slots=True)
class _Track:
    rssi_dbm: float
    last_heard_s: float
    estimate: DoaEstimate
    yaw_rad: float | None  # the rover's yaw when `estimate` was made
    range_m: float | None
    state: Detection = Detection.DOWN
    since_s: float = 0.0
    heard: deque[bool] = field(default_factory=deque)


def _turned(bearing_rad: float, yaw_then: float | None, yaw_now: float | None) -> float:
    """A bearing measured at yaw_then, as it stands at yaw_now (turning right moves it left)."""
    if yaw_then is None or yaw_now is None:
        return bearing_rad
    return wrap_rad(bearing_rad - (yaw_now - yaw_then))


class NeighbourTracker:
    """Feed it every sweep's estimates with `update`; read `entries` / `views`."""

    def __init__(self, rover_id: int, config: DetectionConfig) -> None:
        self.rover_id = rover_id
        self.config = config
        self._tracks: dict[int, _Track] = {}
        self._encounters = Encounters(config.encounter)
        self._encountered: set[int] = set()
        self.yaw_rad: float | None = None  # the rover's yaw at the end of the latest sweep
        self.t_s: float = 0.0  # when the latest sweep was taken in
        # estimates not taken in: an id that is no rover's (outside 1-250), a non-finite
        # bearing or RSSI (a scan source's bug or a hostile feed; once tracked, such an entry
        # could not be sent, and every neighbour list after it would fail)
        self.ignored = 0

    def update(
        self,
        estimates: Mapping[int, DoaEstimate],
        now_s: float,
        yaw_rad: float | None = None,
        ranges_m: Mapping[int, float] | None = None,
    ) -> None:
        """One sweep's estimates, taken in at `now_s` with the rover's yaw at its end."""
        ranges = ranges_m or {}
        self.yaw_rad, self.t_s = yaw_rad, now_s
        for neighbour, est in estimates.items():
            if neighbour == self.rover_id:
                continue
            if not (
                1 <= neighbour <= 250
                and math.isfinite(est.rssi_dbm)
                and math.isfinite(est.bearing_rad)
            ):
                self.ignored += 1
                continue
            range_m = ranges.get(neighbour)
            if range_m is not None and not (math.isfinite(range_m) and range_m >= 0.0):
                range_m = None  # a range sensor's nonsense: the range is unknown
            self._sample(neighbour, est, now_s, yaw_rad, range_m)
        for neighbour, track in self._tracks.items():
            track.heard.append(neighbour in estimates)
            while len(track.heard) > self.config.stability_sweeps:
                track.heard.popleft()
        self._advance(now_s)

    def _sample(
        self, n: int, est: DoaEstimate, now_s: float, yaw: float | None, range_m: float | None
    ) -> None:
        cfg = self.config
        track = self._tracks.get(n)
        if track is None or now_s - track.last_heard_s > cfg.stale_s:
            if est.rssi_dbm < cfg.sense_down_dbm:
                self._tracks.pop(n, None)
                return  # too weak to become a neighbour: not worth tracking
            track = self._tracks[n] = _Track(est.rssi_dbm, now_s, est, yaw, range_m)
        else:
            dt = max(now_s - track.last_heard_s, 0.0)
            alpha = 1.0 if cfg.rssi_tau_s == 0 else 1.0 - math.exp(-dt / cfg.rssi_tau_s)
            track.rssi_dbm += alpha * (est.rssi_dbm - track.rssi_dbm)
            track.last_heard_s, track.estimate, track.yaw_rad = now_s, est, yaw
            if range_m is None or track.range_m is None:
                track.range_m = range_m
            else:  # filtered as the RSSI is: the weight of an edge must not flap with noise
                track.range_m += alpha * (range_m - track.range_m)
        if track.rssi_dbm >= cfg.sense_up_dbm:
            if track.state is Detection.DOWN:
                track.state, track.since_s = Detection.PENDING, now_s
        elif track.rssi_dbm < cfg.sense_down_dbm or track.state is Detection.PENDING:
            track.state = Detection.DOWN

    def _advance(self, now_s: float) -> None:
        cfg = self.config
        for n in list(self._tracks):
            track = self._tracks[n]
            gone = track.state is Detection.DOWN and track.rssi_dbm < cfg.sense_down_dbm
            if gone or now_s - track.last_heard_s > cfg.stale_s:
                del self._tracks[n]
                self._encounters.forget(n)
                continue
            if track.state is Detection.PENDING and now_s - track.since_s >= cfg.debounce_s:
                track.state = Detection.UP
        me = self.rover_id
        met = set()
        observe = self._encounters.observe
        for n, track in self._tracks.items():
            if track.state is Detection.UP:
                if observe(me, n, track.range_m, track.rssi_dbm):
                    met.add(n)
            elif n in self._encountered:
                self._encounters.forget(n)
        self._encountered = met

    def expire(self, now_s: float) -> None:
        """Advance the hysteresis without a sweep (a source that fell silent)."""
        self._advance(now_s)

    def _bearing_now(self, track: _Track) -> float:
        """The track's bearing as of the latest sweep's yaw."""
        return _turned(track.estimate.bearing_rad, track.yaw_rad, self.yaw_rad)

    @staticmethod
    def _quality(track: _Track) -> float:
        """The estimate's confidence times how steadily the neighbour was heard, in 0..1."""
        steady = sum(track.heard) / max(len(track.heard), 1)
        return min(max(track.estimate.confidence * steady, 0.0), 1.0)

    def _view(self, n: int, track: _Track) -> NeighbourView:
        return NeighbourView(
            system_id=n,
            detection=track.state,
            rssi_dbm=track.rssi_dbm,
            bearing_rad=self._bearing_now(track),
            range_m=track.range_m,
            quality=self._quality(track),
            encountered=n in self._encountered,
            last_heard_s=track.last_heard_s,
        )

    def views(self) -> tuple[NeighbourView, ...]:
        """Every neighbour tracked (any detection state), by system id."""
        return tuple(self._view(n, self._tracks[n]) for n in sorted(self._tracks))

    def view(self, system_id: int) -> NeighbourView | None:
        track = self._tracks.get(system_id)
        return None if track is None else self._view(system_id, track)

    def up(self) -> tuple[NeighbourView, ...]:
        """The neighbours detected (UP), by system id."""
        return tuple(
            self._view(n, t) for n, t in sorted(self._tracks.items()) if t.state is Detection.UP
        )

    def up_ids(self) -> tuple[int, ...]:
        """The system ids of the neighbours detected (UP): `up()` without building views."""
        return tuple(n for n, t in sorted(self._tracks.items()) if t.state is Detection.UP)

    @property
    def encountered(self) -> frozenset[int]:
        return frozenset(self._encountered)

    def entries(self) -> tuple[NeighbourEntry, ...]:
        """The neighbour list: UP neighbours, bearings as of the latest sweep's yaw."""
        return tuple(  # what `up()` gives, without building the views
            NeighbourEntry(n, self._bearing_now(t), t.rssi_dbm, t.range_m, self._quality(t))
            for n, t in sorted(self._tracks.items())
            if t.state is Detection.UP
        )

    def edge_weights(self) -> dict[int, float]:
        """N_i for Algorithm 2: UP neighbours, weighted by range where known, else 1."""
        return {
            n: 1.0 if t.range_m is None else t.range_m
            for n, t in sorted(self._tracks.items())
            if t.state is Detection.UP
        }
