"""The controller's loop over the commanded rovers (`_commands`, which takes the common cases
itself) gives exactly what `_command` gives rover by rover, on random fleets with telemetry,
scan yaws, obstacle scans, obstacle advice and rovers close enough to meet; and again with
the moving and merged rovers made following."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.controller import EarlyDeparture, RendezvousController, _commanded
from gcs_rv.core.model import (
    Neighbour,
    NeighbourReport,
    ObstacleAdvice,
    ObstacleScan,
    RoverState,
    Telemetry,
)
from gcs_rv.core.profile import FIELD, SIM


def feed(c: RendezvousController, pos: np.ndarray, rng: np.random.Generator, t_s: float) -> None:
    n = len(pos)
    with_range = rng.random() < 0.7
    for a in range(n):
        yaw = float(rng.uniform(-math.pi, math.pi)) if rng.random() < 0.8 else None
        neighbours = []
        for b in range(n):
            d = float(np.hypot(*(pos[b] - pos[a])))
            if a != b and d <= SIM.sensing_range_m:
                bearing = float(np.arctan2(*(pos[b] - pos[a])[::-1]))
                rssi = SIM.rssi_at(d) + float(rng.normal(0.0, 1.0))
                neighbours.append(Neighbour(b + 1, bearing, rssi, d if with_range else None))
        c.add_report(NeighbourReport(a + 1, t_s, tuple(neighbours), yaw))
        c.note_alive(a + 1, t_s)
        if rng.random() < 0.8:
            yaw_now = float(rng.uniform(-math.pi, math.pi)) if rng.random() < 0.8 else None
            c.add_telemetry(Telemetry(a + 1, t_s, float(rng.uniform(0.0, 0.3)), yaw_now))
        if rng.random() < 0.15:
            sectors = tuple(
                (math.radians(b), float(rng.uniform(0.2, 4.0))) for b in range(-90, 91, 10)
            )
            c.add_obstacles(ObstacleScan(a + 1, t_s - float(rng.uniform(0.0, 2.0)), sectors))
        if rng.random() < 0.15:
            safe = bool(rng.random() < 0.5)
            bearing = float(rng.uniform(-1.0, 1.0))
            c.add_obstacle_advice(
                ObstacleAdvice(a + 1, t_s - float(rng.uniform(0.0, 2.0)), safe, bearing)
            )


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(2, 25),
    seed=st.integers(0, 2**32 - 1),
    early=st.booleans(),
    field_profile=st.booleans(),
)
def test_the_commands_loop_equals_command_rover_by_rover(
    n: int, seed: int, early: bool, field_profile: bool
) -> None:
    rng = np.random.default_rng(seed)
    config = (FIELD if field_profile else SIM).core_config()
    config = dataclasses.replace(config, early_departure=EarlyDeparture(enabled=early))
    c = RendezvousController(1, config)
    side = math.sqrt(n) * 2.0
    pos = rng.uniform(0.0, side, (n, 2))
    pos[1::4] = pos[0::4][: len(pos[1::4])] + 0.05  # some pairs close enough to meet
    states = set()
    t_s = 0.0
    for k in range(40):
        if k == 5:
            c.start()
        if k == 25 and rng.random() < 0.5:
            c.set_goal(0.5, 3.0)
        feed(c, pos, rng, t_s)
        avoided = dict(c._avoided_t_s)  # as the step's commands saw it (it notes their detours)
        result = c.step(t_s)
        avoided, c._avoided_t_s = c._avoided_t_s, avoided
        plain = tuple(c._command(v, t_s) for v in result.views if _commanded(v.state))
        c._avoided_t_s = avoided
        assert result.commands == plain
        # following rovers (rare in random fleets: a merged rover whose escort set off before
        # it senses the escort's target): the moving and merged ones, as if following
        following = tuple(
            dataclasses.replace(v, state=RoverState.FOLLOWING)
            if v.state in (RoverState.MOVING, RoverState.MERGED)
            else v
            for v in result.views
        )
        one_by_one = tuple(c._command(v, t_s) for v in following if _commanded(v.state))
        assert c._commands(following, t_s) == one_by_one
        states |= {v.state for v in result.views}
        pos += rng.normal(0.0, 0.05, pos.shape)
        t_s += 0.5
    assert RoverState.MOVING in states or n < 3


def test_random_fleets_reach_every_branch_of_the_loop() -> None:
    """The property above is not vacuous: its fleets hold rovers moving, waiting, merged or
    arrived, with and without obstacle scans and advice."""
    states: set[RoverState] = set()
    for seed in range(6):
        rng = np.random.default_rng(seed)
        c = RendezvousController(1, SIM.core_config())
        pos = rng.uniform(0.0, 8.0, (16, 2))
        pos[1::4] = pos[0::4] + 0.05
        for k in range(30):
            if k == 5:
                c.start()
            feed(c, pos, rng, 0.5 * k)
            states |= {v.state for v in c.step(0.5 * k).views}
    assert {RoverState.MOVING, RoverState.WAITING, RoverState.ROOT} <= states
    assert states & {RoverState.MERGED, RoverState.ARRIVED}


def test_a_bearing_of_minus_pi_is_driven_as_pi() -> None:
    """wrap_rad's one special case, which random bearings never hit: the loop's drive gives
    what `_command` gives (sin(pi) and sin(-pi) differ in sign)."""
    c = RendezvousController(1, SIM.core_config())
    rssi = SIM.rssi_at(4.0)
    for k in range(40):
        t_s = 0.5 * k
        if k == 10:
            c.start()
        c.add_report(NeighbourReport(1, t_s, (Neighbour(2, 0.0, rssi, 4.0),)))
        c.add_report(NeighbourReport(2, t_s, (Neighbour(1, -math.pi, rssi, 4.0),)))
        result = c.step(t_s)
    views = {v.rover_id: v for v in result.views}
    assert views[2].state is RoverState.MOVING
    cmd = next(cmd for cmd in result.commands if cmd.rover_id == 2)
    assert cmd == c._command(views[2], t_s)
    assert cmd.vy_m_s > 0.0
