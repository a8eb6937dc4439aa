"""The controller as the station uses it: start, hold the unreachable, re-root, goal, lost."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pytest

from gcs_rv.core.controller import RendezvousController
from gcs_rv.core.model import (
    EventKind,
    Neighbour,
    NeighbourReport,
    ObstacleAdvice,
    RoverState,
    Telemetry,
)
from tests.core.pointworld import SIM_RADIO, PointWorld, Trace, Vec, run, sim_config

LINE: dict[int, Vec] = {1: (0.0, 0.0), 2: (4.0, 0.0), 3: (8.0, 0.0), 4: (8.0, 4.0), 5: (0.0, 4.0)}


def world(positions: dict[int, Vec] = LINE) -> PointWorld:
    rng = np.random.default_rng(3)
    yaw = {r: float(rng.uniform(-math.pi, math.pi)) for r in positions}
    return PointWorld(dict(positions), yaw, 5.0, SIM_RADIO, with_range=True, rng=rng)


def test_nothing_is_commanded_before_start() -> None:
    w, c = world(), RendezvousController(1, sim_config())
    for t in (0.0, 0.1, 0.2, 0.3):
        for r in w.reports(t):
            c.add_report(r)
        result = c.step(t)
        assert result.commands == ()
    assert {v.state for v in result.views} == {RoverState.IDLE}
    assert dict(result.tree.parent) == {2: 1, 3: 2, 4: 3, 5: 1}


def test_rovers_cut_off_from_the_leader_are_held_never_driven() -> None:
    far = dict(LINE) | {6: (40.0, 40.0), 7: (42.0, 40.0)}
    w, c = world(far), RendezvousController(1, sim_config())
    trace = run(w, c, dt_s=0.1, max_t_s=120.0)
    assert trace.gathered_at_s is not None
    for r in trace.results[5:]:
        held = {v.rover_id for v in r.views if v.state is RoverState.UNREACHABLE}
        assert held == {6, 7}
        assert all(c.speed_m_s == 0.0 for c in r.commands if c.rover_id in held)
    assert w.positions[6] == (40.0, 40.0) and w.positions[7] == (42.0, 40.0)


def test_a_new_leader_mid_run_gathers_everyone_there() -> None:
    w, c = world(), RendezvousController(1, sim_config())

    def re_root(_: PointWorld) -> None:
        c.set_root(3)

    trace = run(w, c, dt_s=0.1, max_t_s=300.0, hooks={3.0: re_root})
    assert trace.gathered_at_s is not None and trace.gathered_at_s > 3.0
    assert any(e.kind is EventKind.ROOT_CHANGED for r in trace.results for e in r.events)
    for rover in (1, 2, 4, 5):
        assert w.distance(rover, 3) <= 0.1 + 1e-9
    assert trace.disconnected_at_s == []


def test_after_gathering_the_group_follows_the_leader_to_the_goal() -> None:
    w, c = world(), RendezvousController(1, sim_config())
    gathered = run(w, c, dt_s=0.1, max_t_s=300.0)
    assert gathered.gathered_at_s is not None
    start = w.positions[1]
    c.set_goal(heading_rad=math.radians(45.0), distance_m=3.0)
    trace = Trace()
    t = gathered.results[-1].t_s
    speeds: dict[int, float] = {}
    for _ in range(600):
        t = round(t + 0.1, 9)
        for r in w.reports(t):
            c.add_report(r)
        for rover, v in speeds.items():
            c.add_telemetry(Telemetry(rover, t, v, w.yaw_rad[rover]))
        result = c.step(t)
        trace.record(result)
        speeds = w.apply(result, 0.1)
    kinds = [e.kind for r in trace.results for e in r.events]
    assert EventKind.GOAL_STARTED in kinds and EventKind.GOAL_REACHED in kinds
    assert RoverState.FOLLOWING in trace.states[2]
    moved = (w.positions[1][0] - start[0], w.positions[1][1] - start[1])
    assert math.hypot(*moved) == pytest.approx(3.0, abs=0.1)
    assert math.atan2(moved[1], moved[0]) == pytest.approx(math.radians(45), abs=0.02)
    for rover in (2, 3, 4, 5):
        assert w.distance(rover, 1) <= 0.15
    assert trace.results[-1].gathered


def test_a_rover_that_goes_silent_is_lost_and_the_rest_gather() -> None:
    w, c = world(), RendezvousController(1, sim_config())
    trace = run(w, c, 0.1, 300.0, hooks={1.0: lambda world: world.silent.add(4)})
    assert trace.final_state(4) is RoverState.LOST
    assert trace.gathered_at_s is not None
    for rover in (2, 3, 5):
        assert w.distance(rover, 1) <= 0.1 + 1e-9


def test_a_lost_rover_leaves_no_record_in_the_encounters_or_the_fault_monitor() -> None:
    """Rover 5 goes silent while it drives to the leader (the fault monitor judges its
    progress), rover 4 after it met rover 2: once each is out of G the rebuild forgets what
    the monitor and the encounters kept of it (a rover id heard again starts afresh)."""
    w = world()
    c = RendezvousController(1, dataclasses.replace(sim_config(), detect_faults=True))
    kept: list[bool] = []

    def silence(rover: int) -> Callable[[PointWorld], None]:
        def hook(world: PointWorld) -> None:
            kept.append(any(rover in pair for pair in c.encounters._met))
            kept.append(rover in c.monitor._progress or rover in c.monitor._still)
            world.silent.add(rover)

        return hook

    trace = run(w, c, 0.1, 300.0, hooks={3.0: silence(5), 16.0: silence(4)})
    assert trace.gathered_at_s is not None
    assert kept == [False, True, True, True]  # something to forget of each
    for rover in (4, 5):
        assert trace.final_state(rover) is RoverState.LOST
        assert not any(rover in pair for pair in c.encounters._met)
        assert rover not in c.monitor._progress and rover not in c.monitor._still


def test_bearings_are_corrected_for_the_turn_since_the_scan() -> None:
    c = RendezvousController(1, sim_config())
    for t in (0.0, 0.1, 0.2, 0.3):
        c.add_report(NeighbourReport(2, t, (Neighbour(1, math.radians(30), -40.0, 2.0),), 0.0))
        c.add_report(NeighbourReport(1, t, (Neighbour(2, 0.0, -40.0, 2.0),), 0.0))
        c.step(t)
    c.start()
    c.add_telemetry(Telemetry(2, 0.4, 0.0, yaw_rad=math.radians(50)))
    (cmd,) = [x for x in c.step(0.4).commands if x.rover_id == 2]
    assert math.degrees(cmd.heading_rad) == pytest.approx(-20.0)


def test_the_companions_obstacle_advice_turns_the_rover_while_it_lasts() -> None:
    c = RendezvousController(1, sim_config())
    for t in (0.0, 0.1, 0.2, 0.3):
        c.add_report(NeighbourReport(2, t, (Neighbour(1, 0.0, -40.0, 2.0),)))
        c.add_report(NeighbourReport(1, t, (Neighbour(2, 0.0, -40.0, 2.0),)))
        c.step(t)
    c.start()
    c.add_obstacle_advice(ObstacleAdvice(2, 0.4, safe=False, safe_bearing_rad=math.radians(-70)))
    (cmd,) = [x for x in c.step(0.4).commands if x.rover_id == 2]
    assert cmd.avoiding_obstacle
    assert math.degrees(cmd.heading_rad) == pytest.approx(-70.0)
    c.add_report(NeighbourReport(2, 1.2, (Neighbour(1, math.radians(10), -40.0, 2.0),)))
    c.add_report(NeighbourReport(1, 1.2, (Neighbour(2, 0.0, -40.0, 2.0),)))
    (later,) = [x for x in c.step(1.2).commands if x.rover_id == 2]  # advice now stale
    assert not later.avoiding_obstacle
    assert later.speed_m_s > 0
    assert math.degrees(later.heading_rad) == pytest.approx(10.0)


def test_while_paused_nobody_is_judged_faulty() -> None:
    """A rover the operator holds makes no progress; that is no mobility fault."""
    from tests.core.pointworld import field_config

    c = RendezvousController(1, field_config())
    for t in range(0, 120):
        now = float(t)
        c.add_report(NeighbourReport(2, now, (Neighbour(1, 0.0, -70.0),)))
        c.add_report(NeighbourReport(1, now, (Neighbour(2, 0.0, -70.0),)))
        if t == 5:
            c.start()
        if t == 10:
            c.pause(True)
        result = c.step(now)
    assert c.faulty == set()
    assert not any(e.kind is EventKind.FAULT for e in result.events)
    c.pause(False)
    for t in range(120, 160):  # resumed, and still held still: now it is judged
        now = float(t)
        c.add_report(NeighbourReport(2, now, (Neighbour(1, 0.0, -70.0),)))
        c.add_report(NeighbourReport(1, now, (Neighbour(2, 0.0, -70.0),)))
        c.step(now)
    assert c.faulty == {2}
