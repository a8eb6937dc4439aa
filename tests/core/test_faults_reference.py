"""The fault monitor equals its plain first version (tests/core/faults_reference.py) tick by
tick: the same faults in the same order, and the same records kept (progress, stillness,
bearing windows), over random fleets whose states, targets, speeds, sightings and obstacle
detours change now and then, with windows short enough that faults are found."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.faults import FaultConfig, FaultMonitor, RoverInputs
from gcs_rv.core.model import Neighbour, RoverState
from tests.core import faults_reference

STATES = list(RoverState)
CONFIG = FaultConfig(
    settle_s=0.5, still_window_s=1.0, progress_window_s=3.0, level_s=0.5, min_rssi_gain_db=1.0
)


def fleet(
    rng: np.random.Generator, n: int, ticks: int
) -> list[tuple[float, dict[int, RoverInputs]]]:
    states = {r: STATES[int(rng.integers(len(STATES)))] for r in range(1, n + 1)}
    targets: dict[int, int | None] = {r: int(rng.integers(1, n + 1)) for r in states}
    bearing = {r: float(rng.uniform(-math.pi, math.pi)) for r in states}
    closeness = {r: float(rng.uniform(1.0, 10.0)) for r in states}
    t_s, out = 0.0, []
    for _ in range(ticks):
        t_s += float(rng.choice([0.1, 0.1, 0.3, 1.5]))
        inputs = {}
        for r in states:
            if rng.random() < 0.08:
                states[r] = STATES[int(rng.integers(len(STATES)))]
            if rng.random() < 0.05:
                targets[r] = None if rng.random() < 0.2 else int(rng.integers(1, n + 1))
            bearing[r] += float(rng.normal(0.0, 0.6))
            closeness[r] += float(rng.normal(-0.05, 0.3))
            if rng.random() < 0.15:
                continue  # not among the rovers judged this tick
            sight = None
            if targets[r] is not None and rng.random() < 0.85:
                ranged = rng.random() < 0.5
                sight = Neighbour(
                    targets[r],  # type: ignore[arg-type]
                    math.remainder(bearing[r], 2 * math.pi),
                    -60.0 - 3.0 * closeness[r],
                    closeness[r] if ranged else None,
                )
            speed = None if rng.random() < 0.1 else float(rng.choice([0.0, 0.05, 0.5]))
            avoiding = bool(rng.random() < 0.1)
            inputs[r] = RoverInputs(states[r], targets[r], speed, sight, avoiding)
        out.append((t_s, inputs))
    return out


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 12), seed=st.integers(0, 2**32 - 1))
def test_the_monitor_equals_the_plain_reference(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    fast, plain = FaultMonitor(CONFIG), faults_reference.FaultMonitor(CONFIG)
    for t_s, inputs in fleet(rng, n, 80):
        assert fast.check(inputs, t_s) == plain.check(inputs, t_s)
        assert fast._progress == plain._progress
        assert fast._still == plain._still
        assert windows(fast.bearing_windows()) == windows(plain._bearings)
        if rng.random() < 0.05:
            gone = int(rng.integers(1, n + 1))
            fast.forget(gone)
            plain.forget(gone)


def windows(
    of: Mapping[tuple[int, int], Iterable[tuple[float, float]]],
) -> dict[tuple[int, int], list[tuple[float, str]]]:
    """Each window's samples, the bearings as repr (a NaN equals a NaN)."""
    return {k: [(t, repr(b)) for t, b in w] for k, w in of.items()}


def test_the_fleets_find_faults_of_every_kind() -> None:
    """The generator is not too tame: over some seeds each rule fires."""
    reasons = []
    for seed in range(30):
        monitor = FaultMonitor(CONFIG)
        for t_s, inputs in fleet(np.random.default_rng(seed), 8, 80):
            reasons += [f.reason for f in monitor.check(inputs, t_s)]
    assert any("hold still" in r for r in reasons)
    assert any("no progress" in r for r in reasons)
    assert any("bearing drifted" in r for r in reasons)


@pytest.mark.parametrize("turn", [1.5, -1.5, math.pi, 0.9])
def test_a_nan_bearing_in_the_window_hides_no_drift(turn: float) -> None:
    """A child holding still reads its parent's bearing 0, 0.1, NaN, 0.2, then `turn`: the
    fast monitor says what the reference says at every tick (a NaN read is passed over by the
    drift, not by the rest of the window), and the reference finds the drift beyond 60 deg."""
    fast, plain = FaultMonitor(CONFIG), faults_reference.FaultMonitor(CONFIG)
    bearings = [0.0] * 8 + [0.1, math.nan, 0.2, turn]
    found = []
    for i, bearing in enumerate(bearings):
        t_s = 0.1 * i
        inputs = {
            1: RoverInputs(RoverState.WAITING, 2, 0.0, Neighbour(2, bearing, -60.0, 1.0)),
            2: RoverInputs(RoverState.WAITING, None, 0.0, None),
        }
        got = fast.check(inputs, t_s)
        assert got == plain.check(inputs, t_s), f"tick {i}"
        found += got
    drifted = [f for f in found if "bearing drifted" in f.reason]
    assert (len(drifted) == 1) is (abs(turn) > CONFIG.bearing_drift_rad)
