"""The companion service against the simulator over loopback UDP (real sockets, 127.0.0.1).

- paper-1 (the field set-up: 180 deg sweeps, 1 s each, RSSI only): the neighbour lists the
  station receives match the simulator's true links, with bearings and levels near the truth;
  obstacle states arrive at the sonar rate, and the safe flag follows the target the station
  names in GCSRV_RENDEZVOUS_STATUS;
- a ladder of 8 rovers (the simulation set-up: 360 deg sweeps, ranges): every companion's
  graph from Algorithm 2 equals the true graph, within diam(G) rounds of the last change of
  any companion's own neighbour set (round by round, exactly diam(G) - 1 and not sooner, is
  pinned by test_flooding.py); killing one companion removes its rover from every
  other graph (its adverts age out), while the station keeps getting everyone's adverts,
  forwarded by companions other than their origin.
"""

from __future__ import annotations

import asyncio
import math
import time
from dataclasses import replace

import networkx as nx
import pytest

from gcs_rv.protocol import RendezvousState, RendezvousStatus, encode_rendezvous_status
from sitl.scenario import RoverSpec, Scenario, paper_1, sim_60
from sitl.world import Circle
from tests.companion.live import World, until, world

pytestmark = pytest.mark.slow


def true_bearing_deg(w: World, a: int, b: int) -> float:
    ra, rb = w.sim.rovers[a].body, w.sim.rovers[b].body
    angle = math.atan2(rb.y_m - ra.y_m, rb.x_m - ra.x_m) - ra.yaw_rad
    return math.degrees(math.remainder(angle, math.tau))


def lists_match_truth(w: World) -> bool:
    return all(
        rover in w.heard.lists
        and {e.system_id for e in w.heard.lists[rover].neighbours} == w.true_neighbours(rover)
        for rover in w.sim.rovers
    )


def paper_1_with_a_post_ahead_of_r3() -> Scenario:
    base = paper_1()
    post = Circle((33.75, 14.0), 0.3, blocks_los=False)  # 0.4 m in front of R3 (id 4)
    return replace(base, obstacles=(*base.obstacles, post))


async def test_paper_1_lists_match_the_true_links_and_the_safe_flag_follows_the_target() -> None:
    async with world(paper_1_with_a_post_ahead_of_r3(), speedup=10.0) as w:
        await until(lambda: lists_match_truth(w), 20.0, "neighbour lists equal the true links")
        assert w.true_edges() == {(1, 2), (1, 4), (2, 3), (3, 4)}  # the paper's initial graph
        for rover, nl in w.heard.lists.items():
            assert nl.yaw_rad == pytest.approx(w.sim.rovers[rover].body.yaw_rad, abs=1e-3)
            for e in nl.neighbours:
                truth = w.sim.link(rover, e.system_id)
                assert truth is not None and e.range_m is None
                assert (
                    abs(math.degrees(e.bearing_rad) - true_bearing_deg(w, rover, e.system_id))
                    < 10.0
                )
                assert e.rssi_dbm == pytest.approx(truth.rssi_dbm, abs=1.5)
                assert e.quality > 0.5
        assert all(w.station.registry.get((r, 191)) is not None for r in w.sim.rovers)

        # sonar at 10 Hz: obstacle states at that rate (counted where they are sent: a loaded
        # test machine may drop datagrams); R3's way ahead is blocked
        sent = {r: c.obstacle_states_sent for r, c in w.companions.items()}
        await w.sim_advance(2.0)
        assert all(c.obstacle_states_sent - sent[r] >= 15 for r, c in w.companions.items())
        await until(lambda: all(w.heard.obstacles[r] for r in w.sim.rovers), 5.0, "obstacles")
        assert not w.heard.obstacles[4][-1].safe
        assert w.heard.obstacles[4][-1].nearest_m == pytest.approx(0.4, abs=0.1)

        # the station names R0 (id 1) as R3's target: R3 senses it at about -66 deg, clear
        status = encode_rendezvous_status(
            RendezvousStatus(4, 1.0, RendezvousState.TRACKING, 1, 1, 1, 1)
        )
        for _ in range(50):  # resent as a station does (a datagram may be lost)
            w.station.send(status)
            await asyncio.sleep(0.1)
            if w.companions[4].target_id == 1:
                break
        assert w.companions[4].target_id == 1
        learnt_t_s = w.companions[4].clock()
        await until(lambda: w.heard.obstacles[4][-1].t_s > learnt_t_s, 5.0, "a newer state")
        latest = w.heard.obstacles[4][-1]
        assert latest.safe
        assert math.degrees(latest.safe_bearing_rad) == pytest.approx(
            true_bearing_deg(w, 4, 1), abs=10.0
        )


def ladder() -> Scenario:
    """Two rows of four rovers 4 m apart (R_m 5 m): a ladder graph, diameter 4."""
    rovers = tuple(
        RoverSpec(1 + col + 4 * row, 4.0 * col, 4.0 * row, 47.0 * (col + 3 * row), f"R{col}{row}")
        for row in (0, 1)
        for col in range(4)
    )
    return replace(
        sim_60(),
        name="ladder",
        description="2 x 4 rovers, 4 m apart",
        rovers=rovers,
        leader=1,
        obstacles=(),
    )


def graphs_equal(w: World, alive: set[int]) -> bool:
    truth = w.true_edges(alive)
    return all(
        w.companions[r].flooder.nodes == alive and w.companions[r].flooder.edges == truth
        for r in alive
    )


# Rounds of 1 s (the paper's 1 Hz): the air relay of an in-process simulator reads one
# datagram per turn of the event loop, and on a loaded machine a hop through it can take
# half a second of simulated time; a round must outlast a hop for "diam(G) rounds" to mean
# anything. max_age must outlast a refresh crossing the graph: refresh + (diam + 1) rounds.
# Lists and obstacle states at 2 Hz: only the graph is under test here.
FLOOD = {
    "profile": "sim",
    "flooding.period_s": 1.0,
    "flooding.refresh_s": 3.0,
    "flooding.max_age_s": 9.0,
    "neighbour_rate_hz": 2.0,
    "obstacles.max_rate_hz": 2.0,
}


async def test_algorithm_2_converges_within_diam_rounds_and_a_dead_companion_leaves() -> None:
    async with world(ladder(), speedup=4.0, overrides=FLOOD) as w:
        everyone = set(w.sim.rovers)
        truth: nx.Graph[int] = nx.Graph(list(w.true_edges()))
        assert truth.number_of_nodes() == 8 and nx.diameter(truth) == 4
        await until(lambda: graphs_equal(w, everyone), 20.0, "every graph equals the truth")
        await until(lambda: lists_match_truth(w), 10.0, "neighbour lists equal the true links")
        states = [c.state() for c in w.companions.values()]
        last_own_change = max(s.own_changed_round or 0 for s in states)
        last_graph_change = max(s.graph_changed_round or 0 for s in states)
        # the bound is diam(G) rounds; passing adverts on as they arrive (a hold of a quarter
        # of a round per hop) takes about diam(G) / 4 rounds on a quiet machine
        assert last_graph_change - last_own_change <= nx.diameter(truth)
        assert all(s.up == w.true_neighbours(s.rover_id) for s in states)
        for s in states:  # ranges as the edge weights (Dijkstra trees), near the truth
            for v in s.neighbours:
                if v.detection == "up":
                    assert v.range_m == pytest.approx(
                        w.sim.true_range_m(s.rover_id, v.system_id), abs=0.1
                    )

        # the station hears every origin's advert also through companions other than it
        await until(
            lambda: {o for o, s in w.heard.forwarded if o != s} >= everyone,
            10.0,
            "forwarded adverts of every origin",
        )

        await w.kill(1)
        t_kill = time.monotonic()
        rest = everyone - {1}
        await until(lambda: graphs_equal(w, rest), 20.0, "rover 1 gone from every graph")
        waited_sim_s = (time.monotonic() - t_kill) * w.speedup
        assert waited_sim_s >= 5.0  # it left by ageing out (max_age 9 s, refresh 3 s)
