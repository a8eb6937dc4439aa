"""The leader lost mid-run (issue 9): the core says so once and every rover waits, still, until
a new leader is named; `next_leader` is the rule the station applies by itself with
`--on-leader-lost next`."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np

from gcs_rv.core.controller import RendezvousController
from gcs_rv.core.leader import next_leader
from gcs_rv.core.model import EventKind, RoverState, Telemetry
from tests.core.pointworld import SIM_RADIO, PointWorld, Trace, Vec, sim_config

# 1-2-3-4 in a chain with 5 hanging off the leader 1 (sensing range 5 m, 4 m apart).
LINE: dict[int, Vec] = {1: (0.0, 0.0), 2: (4.0, 0.0), 3: (8.0, 0.0), 4: (8.0, 4.0), 5: (0.0, 4.0)}


def graph(edges: list[tuple[int, int]], nodes: tuple[int, ...] = ()) -> nx.Graph[int]:
    g: nx.Graph[int] = nx.Graph()
    g.add_nodes_from(nodes)
    g.add_edges_from(edges)
    return g


def test_next_leader_is_the_best_connected_rover_of_the_largest_part() -> None:
    # parts {2,3,4,6} and {7,8}: the largest; in it 3 has three neighbours
    g = graph([(2, 3), (3, 4), (3, 6), (7, 8)], nodes=(9,))
    assert next_leader(g) == 3
    # a tie on neighbours goes to the lowest system id; the excluded do not count
    assert next_leader(graph([(5, 6), (6, 7), (7, 8)])) == 6
    assert next_leader(g, exclude={3}) == 7  # now {7,8} (and {2},{4},{6},{9}): 7 < 8
    # two parts of one size: the one holding the lowest id
    assert next_leader(graph([(10, 11), (4, 12)])) == 4
    assert next_leader(graph([])) is None
    assert next_leader(graph([(1, 2)]), exclude={1, 2}) is None


def leaderless(c: RendezvousController) -> bool:
    return c.root_lost


def step_world(
    w: PointWorld, c: RendezvousController, t0_s: float, t1_s: float, trace: Trace
) -> float:
    t = t0_s
    speeds: dict[int, float] = {}
    while t < t1_s:
        for report in w.reports(t):
            c.add_report(report)
        for rover, speed in speeds.items():
            c.add_telemetry(Telemetry(rover, t, speed, w.yaw_rad[rover]))
        result = c.step(t)
        trace.record(result)
        speeds = w.apply(result, 0.1)
        t = round(t + 0.1, 9)
    return t


def test_a_lost_leader_holds_every_rover_until_a_new_one_is_named() -> None:
    rng = np.random.default_rng(3)
    yaw = {r: float(rng.uniform(-math.pi, math.pi)) for r in LINE}
    w = PointWorld(dict(LINE), yaw, 5.0, SIM_RADIO, with_range=True, rng=rng)
    c = RendezvousController(1, sim_config())
    c.start()
    before = Trace()
    t = step_world(w, c, 0.0, 1.0, before)
    assert any(cmd.speed_m_s > 0 for r in before.results for cmd in r.commands)  # under way
    w.silent.add(1)  # the leader is powered off
    lost = Trace()
    t = step_world(w, c, t, 40.0, lost)
    events = [e for r in lost.results for e in r.events if e.kind is EventKind.LEADER_LOST]
    assert len(events) == 1 and events[0].rover_id == 1  # said once
    assert leaderless(c) and c.root == 1
    when = next(r.t_s for r in lost.results if any(e in events for e in r.events))
    held = [r for r in lost.results if r.t_s >= when]
    assert len(held) > 100  # tens of seconds without a leader
    for r in held:
        assert r.commands and all(cmd.speed_m_s == 0.0 for cmd in r.commands)
        assert not r.gathered
        assert {v.state for v in r.views if v.rover_id != 1} == {RoverState.UNREACHABLE}
    frozen = dict(w.positions)
    t = step_world(w, c, t, t + 5.0, lost)
    assert w.positions == frozen  # nobody moved while leaderless
    assert c.faulty == set()  # and nobody was judged for holding still

    c.set_root(3)  # the operator names R3 (what `l` in the TUI does)
    assert not leaderless(c)
    after = Trace()
    step_world(w, c, t, t + 200.0, after)
    assert any(r.gathered for r in after.results)
    for rover in (2, 4):
        assert w.distance(rover, 3) <= 0.1 + 1e-9
    assert after.final_state(5) is RoverState.UNREACHABLE  # its only link was the old leader
    assert not any(e.kind is EventKind.LEADER_LOST for r in after.results for e in r.events)
