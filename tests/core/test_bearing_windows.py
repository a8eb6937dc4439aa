"""The bearing windows keep what a deque per pair keeps, and `near` never misses a drift.

Random checks: pairs come and go (more than the first rows hold), time steps from tiny (more
samples in a window than the first columns hold) to longer than the window, now and then a
time that goes back, NaN bearings, and bearings of any size. After every check each window
holds what a deque popped from its front holds, and `near` names every window whose drift
(each sample's turn from the oldest, as the monitor reads it) passes the threshold, and none
that is not within twice its margin of it."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.bearing_windows import BearingWindows

WINDOW_S = 1.0
THRESHOLD_RAD = math.radians(60.0)


def drift(history: deque[tuple[float, float]]) -> float:
    ref = history[0][1]
    return max(abs(math.remainder(b - ref, math.tau)) for _, b in history)


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), pairs=st.integers(1, 40), wide=st.booleans())
def test_windows_keep_what_deques_keep(seed: int, pairs: int, wide: bool) -> None:
    rng = np.random.default_rng(seed)
    windows = BearingWindows(WINDOW_S, columns=4)
    plain: dict[tuple[int, int], deque[tuple[float, float]]] = {}
    bearing = {(c, c + 1): float(rng.uniform(-math.pi, math.pi)) for c in range(pairs)}
    t_s = 0.0
    for _ in range(120):
        t_s += float(rng.choice([0.004, 0.01, 0.1, 0.3, 1.5, -0.05]))
        keys = [k for k in bearing if rng.random() < 0.85]
        samples = []
        for k in keys:
            bearing[k] += float(rng.normal(0.0, 0.4))
            b = bearing[k] * (7.0 if wide else 1.0)  # (7: past a turn either way)
            samples.append(math.nan if rng.random() < 0.05 else b)
        for k in [k for k in plain if k not in keys]:
            del plain[k]
        for k, b in zip(keys, samples, strict=True):
            history = plain.setdefault(k, deque())
            history.append((t_s, b))
            while history and t_s - history[0][0] > WINDOW_S:
                history.popleft()
        near = windows.near(windows.add(t_s, keys, samples), THRESHOLD_RAD).tolist()
        assert sorted(windows.pairs()) == sorted(plain)
        for k, history in plain.items():
            got = windows.samples(k)
            assert [(t, repr(b)) for t, b in got] == [(t, repr(b)) for t, b in history]
        passed = [i for i, k in enumerate(keys) if drift(plain[k]) > THRESHOLD_RAD]
        assert set(passed) <= set(near), (passed, near)
        near_enough = [i for i, k in enumerate(keys) if drift(plain[k]) > THRESHOLD_RAD - 2e-6]
        assert set(near) <= set(near_enough), (near, near_enough)  # (and no other)
        if rng.random() < 0.05 and keys:
            gone = keys[int(rng.integers(len(keys)))]
            windows.drop(gone)
            del plain[gone]


def test_near_names_windows_near_the_threshold_and_no_other() -> None:
    """Threshold 1 rad: bearings within 0.1 rad are not named; a turn of 1 rad less 1e-7 is
    (within the margin: it is read); one across the wrap counts the short way round; a NaN
    oldest sample hides the rest (as the monitor's max does)."""
    windows = BearingWindows(WINDOW_S)
    keys = [(1, 2), (3, 4), (5, 6), (7, 8), (9, 10)]
    rows = [
        [0.0, 0.1, -0.05],
        [0.0, 0.5, 1.0 - 1e-7],
        [3.0, -3.0, -2.5],  # 0.28 rad, then 0.78 rad past the wrap: not near
        [3.0, -3.0, 2.0],  # 1.0 rad back from 3.0: near
        [math.nan, 0.0, 3.0],
    ]
    named = []
    for i in range(3):
        at = windows.add(0.1 * i, keys, [r[i] for r in rows])
        named.append(windows.near(at, 1.0).tolist())
    assert named == [[], [], [1, 3]]


def test_the_rows_of_pairs_let_go_are_used_again() -> None:
    """Pairs come and go all run long (children re-parent, rovers are lost): the rows stay as
    many as the pairs watched at once, not as every pair ever watched."""
    windows = BearingWindows(5.0)
    rows = len(windows._start)
    for k in range(50):  # 12 pairs a check, each for 3 checks, then 12 others
        pairs = [(100 * (k // 3) + i, 1) for i in range(12)]
        windows.add(0.1 * k, pairs, [0.0] * len(pairs))
    assert len(windows._start) == rows == 16
    for _ in range(3):  # 40 at once: grown to 64 rows, then those used again
        windows.add(10.0, [(i, 2) for i in range(40)], [0.0] * 40)
        windows.add(10.1, [(i, 3) for i in range(40)], [0.0] * 40)
    assert len(windows._start) == 64
