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
from gcs_rv.core.model import RoverId, RoverState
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
