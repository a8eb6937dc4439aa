"""The companion clock: speedup on wall time, or following the simulator's time."""

from __future__ import annotations

import pytest

from companion.clock import SimClock, SpeedupClock


class Wall:
    def __init__(self) -> None:
        self.t_s = 100.0

    def __call__(self) -> float:
        return self.t_s


def test_the_speedup_clock_runs_x_times_faster_from_zero() -> None:
    wall = Wall()
    clock = SpeedupClock(4.0, wall)
    wall.t_s += 2.5
    assert clock() == pytest.approx(10.0)


def test_the_sim_clock_extrapolates_but_waits_for_a_lagging_simulator() -> None:
    wall = Wall()
    clock = SimClock(4.0, wall, max_lead_s=0.3)
    clock.observe(10.0)
    assert clock() == 10.0
    wall.t_s += 0.05
    assert clock() == pytest.approx(10.2)  # 4 x 0.05 s of wall time
    wall.t_s += 1.0
    assert clock() == pytest.approx(10.3)  # no further than max_lead past the simulator
    clock.observe(10.1)  # the world is behind the clock: the clock holds still
    wall.t_s += 0.01
    assert clock() == pytest.approx(10.3)
    wall.t_s += 0.1
    assert clock() == pytest.approx(10.4)  # 10.1 + 0.3, the lead from the new observation


def test_a_silent_simulator_is_taken_to_be_gone_and_the_clock_runs_on() -> None:
    wall = Wall()
    clock = SimClock(4.0, wall, max_lead_s=0.3, silent_wall_s=2.0)
    clock.observe(10.0)
    wall.t_s += 1.9
    assert clock() == pytest.approx(10.3)
    wall.t_s += 0.6
    assert clock() == pytest.approx(20.0)  # 2.5 s of wall time at 4x
    clock.observe(20.5)
    assert clock() == pytest.approx(20.5)


def test_a_late_datagram_is_not_a_restart_but_a_run_of_them_is() -> None:
    wall = Wall()
    clock = SimClock(1.0, wall, restart_count=3)
    clock.observe(100.0)
    clock.observe(3.0)  # queued for a long time somewhere
    clock.observe(100.2)
    wall.t_s += 0.2
    assert clock() == pytest.approx(100.4)
    for t in (0.0, 0.1, 0.2):  # the simulator restarted
        clock.observe(t)
    wall.t_s += 0.1
    before = clock()
    clock.observe(0.3)
    wall.t_s += 0.1
    assert before <= clock() <= before + 0.3  # carried on, neither stuck nor jumping
