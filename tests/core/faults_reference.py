"""The fault monitor as it was before its check was made faster (gcs_rv/core/faults.py's
`FaultMonitor` at commit 6b65470): both rules asked of every rover, records made eagerly.
tests/core/test_faults_reference.py holds the fast one equal to it.

Kept plain on purpose: do not optimise it.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field

from gcs_rv.core.faults import (
    _STATIONARY,
    STILL,
    Fault,
    FaultConfig,
    RoverInputs,
    _Progress,
    _Still,
)
from gcs_rv.core.model import RoverId, RoverState, wrap_rad


@dataclass(slots=True)
class FaultMonitor:
    config: FaultConfig = field(default_factory=FaultConfig)
    _progress: dict[RoverId, _Progress] = field(default_factory=dict)
    _still: dict[RoverId, _Still] = field(default_factory=dict)
    _bearings: dict[tuple[RoverId, RoverId], deque[tuple[float, float]]] = field(
        default_factory=dict
    )

    def check(self, rovers: Mapping[RoverId, RoverInputs], now_s: float) -> list[Fault]:
        """Faults found at `now_s`; a rover is reported once per entry into its state."""
        faults: list[Fault] = []
        stationary = {r for r, i in rovers.items() if i.state in _STATIONARY}
        for rover, inputs in sorted(rovers.items()):
            reason = self._check_still(rover, inputs, now_s)
            reason = reason or self._check_progress(rover, inputs, stationary, now_s)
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
        for key in [k for k in self._bearings if rover in k]:
            del self._bearings[key]

    def _check_still(self, rover: RoverId, inputs: RoverInputs, now_s: float) -> str | None:
        cfg = self.config
        if inputs.state not in STILL:
            self._still.pop(rover, None)
            return None
        still = self._still.setdefault(rover, _Still(since_t_s=now_s))
        speed = inputs.ground_speed_m_s
        if now_s - still.since_t_s < cfg.settle_s or speed is None:
            return None
        if speed <= cfg.moving_speed_m_s:
            still.fast_since_t_s = None
            return None
        if still.fast_since_t_s is None:
            still.fast_since_t_s = now_s
        if now_s - still.fast_since_t_s >= cfg.still_window_s:
            return f"moves at {speed:.2f} m/s while it should hold still ({inputs.state})"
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
        cfg = self.config
        obs = inputs.to_target
        target = inputs.target
        prog = self._progress.get(rover)
        if inputs.state in STILL or inputs.state is RoverState.ARRIVED:
            self._progress.pop(rover, None)  # it got there, or holds for its children
            return None
        judged = inputs.state is RoverState.MOVING and target in stationary and obs is not None
        if not judged or inputs.avoiding or obs is None or target is None:
            # Not judged now (and Proposition 2's caveat: with obstacle avoidance in the
            # loop a detour is no evidence of a fault): the clock pauses.
            if prog is not None and inputs.avoiding:
                prog.best_t_s = now_s
            return None
        # Closeness grows as the rover closes in: minus the range, or the RSSI.
        sample = -obs.range_m if obs.range_m is not None else obs.rssi_dbm
        gain = cfg.min_range_gain_m if obs.range_m is not None else cfg.min_rssi_gain_db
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

    def _settled(self, rover: RoverId, now_s: float) -> bool:
        still = self._still.get(rover)
        return still is not None and now_s - still.since_t_s >= self.config.settle_s

    def _check_bearings(
        self, rovers: Mapping[RoverId, RoverInputs], now_s: float
    ) -> dict[tuple[RoverId, RoverId], str]:
        """Children holding still (waiting) watch the bearing to a parent that holds still,
        once both have held still for `settle_s`: a rover told to stop brakes first, and a
        child a metre away sees a braking parent (or sees it while braking itself) swing by
        tens of degrees -- with a bearing sensor read at 10 Hz that was a false fault."""
        cfg = self.config
        found: dict[tuple[RoverId, RoverId], str] = {}
        live: set[tuple[RoverId, RoverId]] = set()
        for child, inputs in rovers.items():
            parent, obs = inputs.target, inputs.to_target
            if inputs.state is not RoverState.WAITING or parent is None or obs is None:
                continue
            if rovers.get(parent) is None or rovers[parent].state not in STILL:
                continue
            if not (self._settled(child, now_s) and self._settled(parent, now_s)):
                continue
            key = (child, parent)
            live.add(key)
            history = self._bearings.setdefault(key, deque())
            history.append((now_s, obs.bearing_rad))
            while history and now_s - history[0][0] > cfg.still_window_s:
                history.popleft()
            ref = history[0][1]
            drift = max(abs(wrap_rad(b - ref)) for _, b in history)
            if drift > cfg.bearing_drift_rad:
                found[key] = f"bearing drifted {math.degrees(drift):.0f} deg while holding still"
        for key in [k for k in self._bearings if k not in live]:
            del self._bearings[key]
        return found
