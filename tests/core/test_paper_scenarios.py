"""The paper's three field scenarios (Sec. 5.4), at the level of the pure core.

R0 is the static leader (system id 1), R1-R3 have ids 2-4. The initial graph of the paper
(Fig. 5): edges R0-R1, R0-R3, R1-R2, R2-R3 only. Here R2 is out of R0's range and a wall (a
row of trees) stands between R1 and R3; a second wall keeps R0 from seeing R2 on its way to R3
in Scenario 3. No rover has a range sensor: every edge weighs 1 (the BFS tree of the field
experiment) and encounters are decided by RSSI (-22 dBm, about 2 m).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_rv.core.controller import RendezvousController
from gcs_rv.core.model import EventKind, RoverId, RoverState
from tests.core.pointworld import FIELD_RADIO, PointWorld, Trace, Vec, field_config, run

R0, R1, R2, R3 = 1, 2, 3, 4
START: dict[RoverId, Vec] = {R0: (0.0, 0.0), R1: (37.5, 0.0), R2: (67.5, 0.0), R3: (33.75, 15.0)}
WALLS = [((34.0, 5.0), (40.0, 5.0)), ((19.7, 3.5), (18.4, 7.7))]
S_M = 0.2


def field_world(seed: int = 0) -> PointWorld:
    rng = np.random.default_rng(seed)
    yaw = {r: float(rng.uniform(-math.pi, math.pi)) for r in START}
    return PointWorld(dict(START), yaw, 40.0, FIELD_RADIO, with_range=False, walls=WALLS, rng=rng)


def states(trace: Trace, rover: RoverId) -> list[RoverState]:
    return [s for s in trace.states[rover] if s is not RoverState.UNREACHABLE]


def first_time(trace: Trace, rover: RoverId, state: RoverState, after_s: float = 0.0) -> float:
    return next(t for t, s in trace.state_times[rover] if s is state and t >= after_s)


def test_initial_graph_is_the_papers() -> None:
    g = field_world().true_graph()
    assert sorted(g.edges) == [(R0, R1), (R0, R3), (R1, R2), (R2, R3)]


def test_scenario_1_r2_meets_r1_then_both_go_to_r0() -> None:
    world = field_world()
    controller = RendezvousController(R0, field_config())
    trace = run(world, controller, dt_s=0.5, max_t_s=1500.0)

    assert trace.gathered_at_s is not None
    assert trace.targets[R3] == [R0]
    assert trace.targets[R2] == [R1, R0]
    assert trace.targets[R1] == [R0]
    # R1 waits for R2, and sets off for R0 the moment R2 has met it.
    assert states(trace, R1) == [RoverState.WAITING, RoverState.MOVING, RoverState.ARRIVED]
    met = [e for r in trace.results for e in r.events if e.kind is EventKind.ENCOUNTER]
    r2_meets_r1 = next(e.t_s for e in met if (e.rover_id, e.other_id) == (R2, R1))
    assert first_time(trace, R1, RoverState.MOVING) == r2_meets_r1
    # R3 drives straight to R0 from the start and arrives first.
    assert states(trace, R3) == [RoverState.MOVING, RoverState.ARRIVED]
    assert first_time(trace, R3, RoverState.ARRIVED) < first_time(trace, R1, RoverState.ARRIVED)
    for rover in (R1, R2, R3):
        assert trace.final_state(rover) is RoverState.ARRIVED
        assert world.distance(rover, R0) <= 2.0 + 1e-6
    assert trace.max_speed_m_s <= S_M + 1e-12
    assert trace.disconnected_at_s == []
    assert trace.distance_increases == []


def wander_when_driven(home: Vec, world: PointWorld):  # type: ignore[no-untyped-def]
    """R1's mobility fault: told to drive, it wanders at random around where it was."""

    def misbehave(
        rover: RoverId, t_s: float, cmd: tuple[float, float], rng: np.random.Generator
    ) -> Vec | None:
        if math.hypot(*cmd) < 1e-9:
            return None
        a = rng.uniform(0.0, 2.0 * math.pi)
        x, y = world.positions[rover]
        return (0.1 * math.cos(a) + 0.05 * (home[0] - x), 0.1 * math.sin(a) + 0.05 * (home[1] - y))

    return misbehave


def test_scenario_2_r1_mobility_fault_is_detected_and_excluded() -> None:
    world = field_world()
    world.misbehave[R1] = wander_when_driven(START[R1], world)
    controller = RendezvousController(R0, field_config())
    trace = run(world, controller, dt_s=0.5, max_t_s=1500.0)

    faults = [e for r in trace.results for e in r.events if e.kind is EventKind.FAULT]
    assert [f.rover_id for f in faults] == [R1]
    assert "no progress" in faults[0].detail
    assert trace.final_state(R1) is RoverState.FAULTY
    assert R1 in controller.faulty
    final_tree = trace.results[-1].tree
    assert R1 not in final_tree.members | final_tree.unreachable  # it left the tree
    # R2 reaches R1, then goes on to R0; R3 goes to R0 from the beginning.
    assert trace.targets[R2] == [R1, R0]
    assert trace.targets[R3] == [R0]
    assert trace.gathered_at_s is not None
    assert trace.gathered_at_s > faults[0].t_s
    for rover in (R2, R3):
        assert trace.final_state(rover) is RoverState.ARRIVED
        assert world.distance(rover, R0) <= 2.0 + 1e-6
    # R1 stayed around its original position, and was never sent anywhere after the fault.
    assert world.distance(R1, R0) > 30.0
    assert all(
        v.target_id != R1
        for r in trace.results
        if r.t_s > faults[0].t_s
        for v in r.views
        if v.rover_id != R1
    )
    assert trace.disconnected_at_s == []


def test_scenario_3_r1_powered_off_r2_reparents_to_r3_which_waits() -> None:
    world = field_world()
    off_s = 20.0
    controller = RendezvousController(R0, field_config())
    trace = run(world, controller, 0.5, 1500.0, hooks={off_s: lambda w: w.silent.add(R1)})

    assert trace.final_state(R1) is RoverState.LOST
    lost = [e for r in trace.results for e in r.events if e.kind is EventKind.ROVER_LOST]
    assert [e.rover_id for e in lost] == [R1]
    # R2's parent becomes R3; R3 stops and waits for it; then both go to R0.
    assert trace.targets[R2] == [R1, R3, R0]
    assert states(trace, R3) == [
        RoverState.MOVING,
        RoverState.WAITING,
        RoverState.MOVING,
        RoverState.ARRIVED,
    ]
    waits_at = first_time(trace, R3, RoverState.WAITING)
    assert off_s <= waits_at <= off_s + 5.0  # the others stop listing R1 at once
    met = [e for r in trace.results for e in r.events if e.kind is EventKind.ENCOUNTER]
    r2_meets_r3 = next(e.t_s for e in met if (e.rover_id, e.other_id) == (R2, R3))
    assert first_time(trace, R3, RoverState.MOVING, after_s=waits_at) == r2_meets_r3
    assert trace.gathered_at_s is not None
    for rover in (R2, R3):
        assert trace.final_state(rover) is RoverState.ARRIVED
        assert world.distance(rover, R0) <= 2.0 + 1e-6
    assert trace.disconnected_at_s == []
    # R2 meets R3 where the second wall hides R0 from it, so it follows R3 (without R3
    # waiting for it) until R0 comes into sight, and never loses R3 meanwhile.
    assert RoverState.FOLLOWING in trace.states[R2]
    assert trace.following_steps > 0
    assert trace.escorts_lost == []
    assert trace.distance_increases == []


def test_scenario_3_when_r3_stops_hearing_r2_just_as_r1_goes_off() -> None:
    """R2-R3 is a marginal link (36.5 m of 40): in the demo, R3's lists sometimes leave R2
    out. When that happens as R1 powers off, R2 drops out of T together with its target R1,
    and no edge leads R3 to wait for it. R2 still senses R3, so R3 must hold for it: had R3
    driven on to R0 it would have left R2 out of range for good (CI, 2026-12-14)."""
    world = field_world()
    off_s, heard_s = 20.0, 45.0  # R3 hears R2 again 25 s on: within the 30 s hold

    def off(w: PointWorld) -> None:
        w.silent.add(R1)
        w.deaf.add((R3, R2))

    hooks = {off_s: off, heard_s: lambda w: w.deaf.discard((R3, R2))}
    controller = RendezvousController(R0, field_config())
    trace = run(world, controller, 0.5, 1500.0, hooks=hooks)

    waits = [t for t, s in trace.state_times[R3] if s is RoverState.WAITING]
    assert waits, "R3 drove on with R2 left behind"
    waits_at = waits[0]
    assert off_s <= waits_at <= off_s + 5.0
    assert first_time(trace, R3, RoverState.MOVING, after_s=waits_at) > heard_s
    lost = [e for r in trace.results for e in r.events if e.kind is EventKind.ROVER_LOST]
    assert [e.rover_id for e in lost] == [R1]
    assert trace.targets[R2] == [R1, R3, R0]
    # R3 waits for R2 and sets off the moment R2 has met it (the paper's Scenario 3)
    met = [e for r in trace.results for e in r.events if e.kind is EventKind.ENCOUNTER]
    r2_meets_r3 = next(e.t_s for e in met if (e.rover_id, e.other_id) == (R2, R3))
    assert first_time(trace, R3, RoverState.MOVING, after_s=waits_at) == r2_meets_r3
    assert trace.disconnected_at_s == []
    assert trace.gathered_at_s is not None
    for rover in (R2, R3):
        assert trace.final_state(rover) is RoverState.ARRIVED


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_scenarios_hold_whatever_way_the_rovers_face(seed: int) -> None:
    """Bearings are body-frame: the outcome must not depend on the rovers' headings."""
    world = field_world(seed)
    trace = run(world, RendezvousController(R0, field_config()), 0.5, 1500.0)
    assert trace.targets[R2] == [R1, R0]
    assert trace.gathered_at_s is not None
