"""What the controller tells the fault monitor of each rover (`_fault_inputs`, which reads the
step's memo first and the topology only for a pair not in it) equals the same read plainly
from the views and the topology, on random fleets, with and without the memo, with rovers
that steered round obstacles lately and rovers that set off early; and the memo itself holds
what the topology senses of each pair it keeps, every rover's target among them."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.controller import EarlyDeparture, RendezvousController
from gcs_rv.core.faults import SIGHTED, RoverInputs
from gcs_rv.core.model import Neighbour, NeighbourReport, RoverId, RoverState, Telemetry
from gcs_rv.core.profile import SIM
from tests.core.test_commands import feed


def plain_inputs(c: RendezvousController, now_s: float) -> dict[RoverId, RoverInputs]:
    assert c.hierarchy is not None
    window_s = c.config.faults.still_window_s
    out = {}
    for v in c.hierarchy.views():
        if v.state in (RoverState.FAULTY, RoverState.LOST):
            continue
        state = RoverState.MOVING if v.rover_id in c._leading else v.state
        tel = c._latest.telemetry.get(v.rover_id)
        sight = None
        if v.target_id is not None and state in SIGHTED:
            sight = c.topology.sensed(v.rover_id, v.target_id, c.topology.now_s)
        avoiding = now_s - c._avoided_t_s.get(v.rover_id, -math.inf) <= window_s
        speed = tel.ground_speed_m_s if tel is not None else None
        out[v.rover_id] = RoverInputs(state, v.target_id, speed, sight, avoiding)
    return out


@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 20), seed=st.integers(0, 2**32 - 1), early=st.booleans())
def test_the_fault_inputs_equal_the_plain_reading(n: int, seed: int, early: bool) -> None:
    rng = np.random.default_rng(seed)
    config = dataclasses.replace(SIM.core_config(), early_departure=EarlyDeparture(enabled=early))
    c = RendezvousController(1, config)
    pos = rng.uniform(0.0, math.sqrt(n) * 2.0, (n, 2))
    pos[1::4] = pos[0::4][: len(pos[1::4])] + 0.05
    t_s = 0.0
    for k in range(30):
        if k == 3:
            c.start()
        feed(c, pos, rng, t_s)
        c.step(t_s)
        # the step's memo (`_read_targets` fills it at once) holds what `sensed` says, pair
        # by pair, each under its own (rover, target) order
        memo = dict(c._sight)
        assert memo == {(a, b): c.topology.sensed(a, b, t_s) for a, b in memo}
        if c.hierarchy is not None:
            views = c.hierarchy.views()
            assert {(v.rover_id, v.target_id) for v in views if v.target_id is not None} <= set(
                memo
            )
            for r in range(1, n + 1):  # some detours, lately or long ago
                if rng.random() < 0.2:
                    c._avoided_t_s[r] = t_s - float(rng.choice([0.0, 1.0, 10.0]))
            if rng.random() < 0.5:
                c._sight.clear()  # every pair read from the topology
            fast = c._fault_inputs(c.hierarchy, t_s)
            assert fast == plain_inputs(c, t_s)
            assert all(type(i) is RoverInputs for i in fast.values())
        pos += rng.normal(0.0, 0.05, pos.shape)
        t_s += 0.5


def test_a_lost_rover_and_a_faulty_one_are_not_judged() -> None:
    """Rover 4's companion falls silent at 2 s: it leaves G and is LOST. Rover 2 waits for
    its child 3 but reports 0.5 m/s: the monitor finds it faulty. Neither is among what the
    monitor is told afterwards (the fleets above never lose a rover or find a fault, so they
    could not tell)."""
    c = RendezvousController(1, dataclasses.replace(SIM.core_config(), detect_faults=True))
    pos = {1: (0.0, 0.0), 2: (3.0, 0.0), 3: (6.0, 0.0), 4: (3.0, 3.0)}
    t_s = 0.0
    for k in range(150):
        if k == 3:
            c.start()
        alive = [r for r in pos if t_s < 2.0 or r != 4]
        for a in alive:
            near = []
            for b in alive:
                d = math.dist(pos[a], pos[b])
                if a != b and d <= SIM.sensing_range_m:
                    bearing = math.atan2(pos[b][1] - pos[a][1], pos[b][0] - pos[a][0])
                    near.append(Neighbour(b, bearing, SIM.rssi_at(d), d))
            c.add_report(NeighbourReport(a, t_s, tuple(near), 0.0))
            c.note_alive(a, t_s)
            c.add_telemetry(Telemetry(a, t_s, 0.5 if a == 2 else 0.0, 0.0))
        c.step(t_s)
        t_s += 0.1
    assert c.hierarchy is not None
    states = {v.rover_id: v.state for v in c.hierarchy.views()}
    assert states[4] is RoverState.LOST and states[2] is RoverState.FAULTY
    told = c._fault_inputs(c.hierarchy, t_s)
    assert set(told) == {1, 3}  # neither 2 (faulty) nor 4 (lost)
    assert told == plain_inputs(c, t_s)
