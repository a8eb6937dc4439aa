"""The simulation clock follows the median source, never runs back, forgets the dead."""

from __future__ import annotations

import pytest

from gcs_rv.station.clock import VehicleClock


class Wall:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_the_median_source_sets_the_time_and_a_lagging_one_does_not() -> None:
    wall = Wall()
    clock = VehicleClock(speedup=10.0, wall=wall, max_ahead_s=1.0, forget_after_wall_s=5.0)
    assert clock.now_s() == 0.0
    for source, t in (("a", 100.0), ("b", 101.0), ("c", 40.0)):  # c lags far behind
        clock.observe(t, source)
    assert clock.now_s() == pytest.approx(100.0)
    wall.t = 0.05  # half a simulated second later, no news
    assert clock.now_s() == pytest.approx(100.5)
    wall.t = 1.0  # much later: extrapolation stops at max_ahead_s past each source
    assert clock.now_s() == pytest.approx(101.0)


def test_dead_sources_are_forgotten_and_time_never_runs_back() -> None:
    wall = Wall()
    clock = VehicleClock(speedup=1.0, wall=wall, max_ahead_s=1.0, forget_after_wall_s=5.0)
    clock.observe(10.0, "a")
    clock.observe(10.0, "b")
    clock.observe(10.0, "dead")
    wall.t = 3.0
    clock.observe(13.0, "a")
    clock.observe(13.0, "b")
    assert clock.now_s() == pytest.approx(13.0)
    wall.t = 6.0  # "dead" last spoke 6 s ago: it no longer counts
    clock.observe(16.0, "a")
    clock.observe(16.0, "b")
    assert clock.now_s() == pytest.approx(16.0)
    clock.observe(2.0, "late-joiner")  # a source far behind cannot pull time back
    clock.observe(2.0, "late-joiner-2")
    clock.observe(2.0, "late-joiner-3")
    wall.t = 6.01
    assert clock.now_s() >= 16.0


def test_the_clock_is_read_once_a_millisecond_and_moves_a_millisecond_later() -> None:
    wall = Wall()
    clock = VehicleClock(speedup=100.0, wall=wall, max_ahead_s=1.0, forget_after_wall_s=5.0)
    clock.observe(10.0, "a")
    assert clock.now_s() == 10.0
    wall.t = 0.0005  # within the millisecond: the same reading
    assert clock.now_s() == 10.0
    wall.t = 0.001  # a millisecond on, exactly: read again
    assert clock.now_s() == pytest.approx(10.1)


def test_a_source_repeating_its_time_does_not_restart_its_extrapolation() -> None:
    """A second message with the same vehicle time (a resend, a stale stamp) is no news:
    the source is still extrapolated from when that time was first heard."""
    wall = Wall()
    clock = VehicleClock(speedup=1.0, wall=wall, max_ahead_s=1.0, forget_after_wall_s=5.0)
    clock.observe(10.0, "a")
    wall.t = 0.5
    clock.observe(10.0, "a")
    wall.t = 0.75
    assert clock.now_s() == pytest.approx(10.75)


def test_a_source_counts_until_exactly_the_forget_time() -> None:
    wall = Wall()
    clock = VehicleClock(speedup=1.0, wall=wall, max_ahead_s=10.0, forget_after_wall_s=5.0)
    clock.observe(10.0, "a")
    wall.t = 5.0  # silent for exactly forget_after_wall_s: still heard
    assert clock.now_s() == pytest.approx(15.0)
    clock.observe(20.0, "b")
    wall.t = 5.25  # a silent for longer: forgotten, b alone sets the time
    assert clock.now_s() == pytest.approx(20.25)
