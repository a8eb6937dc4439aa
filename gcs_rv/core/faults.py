"""Mobility-fault detection (the paper's Sec. 4.3.3 and Proposition 2).

Algorithm 1 promises two things a healthy rover does, and a rover that breaks either is faulty:

- *A waiting parent does not move.* A rover told to hold still (waiting, or merged beside its
  target) whose own ground speed stays above `moving_speed_m_s` for `still_window_s` (after
  `settle_s` to brake), or whose bearing as measured by a child that is itself holding still
  drifts by more than `bearing_drift_rad` within `still_window_s`, is faulty.
- *A moving rover closes on its target.* A rover driving toward a stationary target whose
  filtered range (or RSSI, when no range is known) to it has not improved by
  `min_range_gain_m` (or `min_rssi_gain_db`) within `progress_window_s` is faulty -- unless
  it has been steering round an obstacle, which the paper notes hides faults (Prop. 2).

The monitor only reads what the rovers sense and report of themselves (no positions).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

from gcs_rv.core.bearing_windows import BearingWindows
from gcs_rv.core.model import Neighbour, RoverId, RoverState


@dataclass(frozen=True, slots=True)
class FaultConfig:
    moving_speed_m_s: float = 0.1
    settle_s: float = 5.0
    still_window_s: float = 5.0
    bearing_drift_rad: float = math.radians(60.0)
    progress_window_s: float = 30.0
    min_range_gain_m: float = 0.3
    min_rssi_gain_db: float = 2.0
    rssi_smoothing: float = 0.3  # weight of a new sample in the RSSI/range filter
    level_s: float = 3.0  # after a new best, its level is the lowest the filter reads this long


@dataclass(frozen=True, slots=True)
class Fault:
    rover_id: RoverId
    reason: str


@dataclass(slots=True)
class _Progress:
    target: RoverId
    best: float
    best_t_s: float  # when it last came closer (to this or an earlier target)
    filtered: float
    seen_t_s: float  # when it was last judged
    left_t_s: dict[RoverId, float] = field(default_factory=dict)  # earlier targets, when left
    level_t_s: float = -math.inf  # when `best` was last set (it settles for `level_s`)


@dataclass(slots=True)
class _Still:
    since_t_s: float
    fast_since_t_s: float | None = None


class RoverInputs(NamedTuple):
    """What the monitor needs of one rover at one tick (a named tuple: the controller builds
    one for every rover every tick)."""

    state: RoverState
    target: RoverId | None
    ground_speed_m_s: float | None
    to_target: Neighbour | None  # its latest fresh observation of its target
    avoiding: bool = False  # steering round an obstacle lately: progress is not judged


STILL = frozenset({RoverState.WAITING, RoverState.MERGED})
_STATIONARY = STILL | {RoverState.ROOT}  # a target that holds still (progress is judged)
# The states whose `to_target` the monitor reads (progress while moving, the bearing to a
# parent while waiting): for the others it may be left None, unsensed.
SIGHTED = frozenset({RoverState.MOVING, RoverState.WAITING})
# (a module global is read several times faster than an enum's member, in the loops per rover)
_MOVING, _WAITING, _ARRIVED = RoverState.MOVING, RoverState.WAITING, RoverState.ARRIVED


@dataclass(slots=True)
class FaultMonitor:
    config: FaultConfig = field(default_factory=FaultConfig)
    _progress: dict[RoverId, _Progress] = field(default_factory=dict)
    _still: dict[RoverId, _Still] = field(default_factory=dict)
    _windows: BearingWindows = field(init=False)  # (child, parent) -> its bearings

    def __post_init__(self) -> None:
        self._windows = BearingWindows(self.config.still_window_s)

    def check(self, rovers: Mapping[RoverId, RoverInputs], now_s: float) -> list[Fault]:
        """Faults found at `now_s`; a rover is reported once per entry into its state."""
        faults: list[Fault] = []
        stationary = {r for r, i in rovers.items() if i.state in _STATIONARY}
        # each rover is judged by one of the two rules, and the other's record dropped
        still_rule, progress_rule = self._check_still, self._check_progress
        drop_still, drop_progress = self._still.pop, self._progress.pop
        for rover, inputs in sorted(rovers.items()):
            if inputs[0] in STILL:  # (its state)
                drop_progress(rover, None)  # it got there, or holds for its children
                reason = still_rule(rover, inputs, now_s)
            else:
                drop_still(rover, None)
                reason = progress_rule(rover, inputs, stationary, now_s)
            if reason:
                faults.append(Fault(rover, reason))
        for (child, parent), reason in self._check_bearings(rovers, now_s).items():
            if parent not in {f.rover_id for f in faults}:
                faults.append(Fault(parent, f"{reason} (seen by {child})"))
        for fault in faults:
            self.forget(fault.rover_id)
        return faults

    def forget(self, rover: RoverId) -> None:
        self._progress.pop(rover, None)
        self._still.pop(rover, None)
        for key in [k for k in self._windows.pairs() if rover in k]:
            self._windows.drop(key)

    def bearing_windows(self) -> dict[tuple[RoverId, RoverId], list[tuple[float, float]]]:
        """Each watched (child, parent)'s bearings, (t_s, bearing_rad) oldest first."""
        return {k: self._windows.samples(k) for k in self._windows.pairs()}

    def _check_still(self, rover: RoverId, inputs: RoverInputs, now_s: float) -> str | None:
        cfg = self.config
        state, _, speed, _, _ = inputs  # (unpacked once: a rule runs for every rover)
        if state not in STILL:
            self._still.pop(rover, None)
            return None
        still = self._still.get(rover)
        if still is None:
            still = self._still[rover] = _Still(since_t_s=now_s)
        if now_s - still.since_t_s < cfg.settle_s or speed is None:
            return None
        if speed <= cfg.moving_speed_m_s:
            still.fast_since_t_s = None
            return None
        if still.fast_since_t_s is None:
            still.fast_since_t_s = now_s
        if now_s - still.fast_since_t_s >= cfg.still_window_s:
            return f"moves at {speed:.2f} m/s while it should hold still ({state})"
        return None

    def _check_progress(
        self, rover: RoverId, inputs: RoverInputs, stationary: set[RoverId], now_s: float
    ) -> str | None:
        """The time without progress runs while the rover drives toward a stationary target
        and sees it, and pauses otherwise. A new target restarts the measure of closeness; it
        restarts the time too unless the rover had that target within the last window, so a
        re-parented rover gets a whole window toward its new parent (paper-3: R2 re-parented
        to a far R3 was called faulty before it could close 2 dB on it) while a fault cannot
        hide behind a tree that flaps between two parents."""
        state, target, _, obs, avoiding = inputs  # (unpacked once: ~460 rovers a tick)
        prog = self._progress.get(rover)
        if state in STILL or state is _ARRIVED:
            self._progress.pop(rover, None)  # it got there, or holds for its children
            return None
        judged = state is _MOVING and target in stationary and obs is not None
        if not judged or avoiding or obs is None or target is None:
            # Not judged now (and Proposition 2's caveat: with obstacle avoidance in the
            # loop a detour is no evidence of a fault): the clock pauses.
            if prog is not None and avoiding:
                prog.best_t_s = now_s
            return None
        cfg = self.config
        # Closeness grows as the rover closes in: minus the range, or the RSSI.
        range_m = obs.range_m
        if range_m is not None:
            sample, gain = -range_m, cfg.min_range_gain_m
        else:
            sample, gain = obs.rssi_dbm, cfg.min_rssi_gain_db
        if prog is None:
            self._progress[rover] = _Progress(target, sample, now_s, sample, now_s, level_t_s=now_s)
            return None
        prog.best_t_s += max(now_s - prog.seen_t_s - 1.0, 0.0)  # a pause does not count
        prog.seen_t_s = now_s
        if prog.target != target:
            prog.left_t_s[prog.target] = now_s
            recent = now_s - prog.left_t_s.get(target, -math.inf) < cfg.progress_window_s
            if not recent:  # a parent it has not had lately: a whole window toward it
                prog.best_t_s = now_s
            prog.target, prog.best, prog.filtered = target, sample, sample
            prog.level_t_s = now_s
            return None
        prog.filtered += cfg.rssi_smoothing * (sample - prog.filtered)
        if prog.filtered >= prog.best + gain:
            prog.best, prog.best_t_s, prog.level_t_s = prog.filtered, now_s, now_s
            return None
        if now_s - prog.level_t_s < cfg.level_s:
            # A best is set by one sample (the first, or the one that crossed the gain: a high
            # one, by selection): its level is where the filter settles, or a healthy rover
            # far out, where RSSI rises slowest, must close the noise as well as the gain.
            prog.best = min(prog.best, prog.filtered)
        if now_s - prog.best_t_s >= cfg.progress_window_s:
            return f"no progress toward {target} for {now_s - prog.best_t_s:.0f} s"
        return None

    def _check_bearings(
        self, rovers: Mapping[RoverId, RoverInputs], now_s: float
    ) -> dict[tuple[RoverId, RoverId], str]:
        """Children holding still (waiting) watch the bearing to a parent that holds still,
        once both have held still for `settle_s`: a rover told to stop brakes first, and a
        child a metre away sees a braking parent (or sees it while braking itself) swing by
        tens of degrees -- with a bearing sensor read at 10 Hz that was a false fault."""
        cfg = self.config
        keys: list[tuple[RoverId, RoverId]] = []
        bearings: list[float] = []
        still_of, settle_s = self._still.get, cfg.settle_s
        for child, (state, parent, _, obs, _) in rovers.items():  # (unpacked: every rover)
            if state is not _WAITING or parent is None or obs is None:
                continue
            held = rovers.get(parent)
            if held is None or held.state not in STILL:
                continue
            # both held still for settle_s
            mine, its = still_of(child), still_of(parent)
            if mine is None or its is None:
                continue
            if not (now_s - mine.since_t_s >= settle_s and now_s - its.since_t_s >= settle_s):
                continue
            keys.append((child, parent))
            bearings.append(obs.bearing_rad)
        windows = self._windows
        near = windows.near(windows.add(now_s, keys, bearings), cfg.bearing_drift_rad)
        found: dict[tuple[RoverId, RoverId], str] = {}
        remainder, tau = math.remainder, math.tau
        for i in near.tolist():  # (in the order of `rovers`)
            key = keys[i]
            history = windows.samples(key)
            ref = history[0][1]
            # |wrap_rad(x)| is |remainder(x, tau)| (wrap_rad moves only -pi, to pi)
            drift = max([abs(remainder(b - ref, tau)) for _, b in history])
            if drift > cfg.bearing_drift_rad:
                found[key] = f"bearing drifted {math.degrees(drift):.0f} deg while holding still"
        return found
