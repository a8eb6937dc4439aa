"""The controller senses a rover's target only where the fault monitor reads it (`SIGHTED`):
a monitor given no observation in every other state finds exactly the same faults."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.faults import SIGHTED, Fault, FaultConfig, FaultMonitor, RoverInputs
from gcs_rv.core.model import Neighbour, RoverState

CFG = FaultConfig(
    settle_s=1.0,
    still_window_s=2.0,
    bearing_drift_rad=math.radians(30.0),
    progress_window_s=4.0,
    level_s=1.0,
)
STATES = list(RoverState)


def random_ticks(seed: int, rovers: int, ticks: int) -> list[dict[int, RoverInputs]]:
    """Sticky random states and targets (so that windows fill), noisy observations."""
    rng = np.random.default_rng(seed)
    state = {r: STATES[int(rng.integers(len(STATES)))] for r in range(1, rovers + 1)}
    target = {r: int(rng.integers(1, rovers + 1)) for r in state}
    out = []
    for _ in range(ticks):
        tick = {}
        for r in state:
            if rng.random() < 0.08:
                state[r] = STATES[int(rng.integers(len(STATES)))]
            if rng.random() < 0.05:
                target[r] = int(rng.integers(1, rovers + 1))
            has_target = state[r] not in (RoverState.ROOT, RoverState.UNREACHABLE)
            obs = None
            if has_target and rng.random() < 0.9:
                range_m = float(rng.uniform(0.0, 10.0)) if rng.random() < 0.5 else None
                bearing = float(rng.normal(0.0, 0.5))
                obs = Neighbour(target[r], bearing, float(rng.uniform(-90.0, -20.0)), range_m)
            speed = float(rng.choice([0.0, 0.05, 0.3])) if rng.random() < 0.9 else None
            tick[r] = RoverInputs(
                state[r], target[r] if has_target else None, speed, obs, rng.random() < 0.1
            )
        out.append(tick)
    return out


def unsighted(tick: dict[int, RoverInputs]) -> dict[int, RoverInputs]:
    return {r: i if i.state in SIGHTED else i._replace(to_target=None) for r, i in tick.items()}


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 12))
def test_a_monitor_blind_outside_the_sighted_states_finds_the_same_faults(
    seed: int, rovers: int
) -> None:
    full, blind = FaultMonitor(CFG), FaultMonitor(CFG)
    for k, tick in enumerate(random_ticks(seed, rovers, 60)):
        now_s = 0.5 * k
        assert full.check(tick, now_s) == blind.check(unsighted(tick), now_s)


def test_the_random_ticks_find_faults_of_every_kind() -> None:
    """The property above is not vacuous: these inputs make all three kinds of fault."""
    found: list[Fault] = []
    for seed in range(20):
        mon = FaultMonitor(CFG)
        for k, tick in enumerate(random_ticks(seed, 8, 60)):
            found += mon.check(tick, 0.5 * k)
    reasons = " ".join(f.reason for f in found)
    assert "hold still" in reasons and "no progress" in reasons and "bearing drifted" in reasons
