"""The core driving point robots on random layouts (the paper's Theorem 1 and Proposition 1).

Sensing within R_m, bearings and ranges from the geometry, optional bearing noise. On every
layout: every rover gathers at D, no commanded speed exceeds S_m, each rover's distance to its
current target never increases between re-targetings, and the true graph stays connected at
every step.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.controller import RendezvousController
from gcs_rv.core.model import RoverId, RoverState
from tests.core.pointworld import SIM_RADIO, PointWorld, Trace, Vec, run, sim_config

R_M = 5.0
S_M = 0.5


def random_layout(n: int, seed: int) -> tuple[dict[RoverId, Vec], np.random.Generator]:
    """n rovers in a square, the disc graph (with a margin below R_m) connected."""
    rng = np.random.default_rng(seed)
    side = math.sqrt(n) * R_M * 0.55
    while True:
        pts = rng.uniform(0.0, side, (n, 2))
        g = nx.random_geometric_graph(n, R_M - 0.3, pos={i: tuple(p) for i, p in enumerate(pts)})
        if nx.is_connected(g):
            return {i + 1: (float(x), float(y)) for i, (x, y) in enumerate(pts)}, rng


def gather(n: int, seed: int, noise_rad: float, with_range: bool = True) -> tuple[Trace, int]:
    positions, rng = random_layout(n, seed)
    yaw = {r: float(rng.uniform(-math.pi, math.pi)) for r in positions}
    world = PointWorld(
        positions, yaw, R_M, SIM_RADIO, with_range, bearing_noise_rad=noise_rad, rng=rng
    )
    root = int(rng.integers(1, n + 1))
    trace = run(world, RendezvousController(root, sim_config()), dt_s=0.1, max_t_s=600.0)
    for rover in positions:
        if rover != root:
            assert world.distance(rover, root) <= 0.1 + 1e-9, f"rover {rover} not at D"
    return trace, root


def assert_paper_properties(trace: Trace, n: int) -> None:
    assert trace.gathered_at_s is not None, "did not gather"
    final = trace.results[-1]
    assert sum(v.state is RoverState.ARRIVED for v in final.views) == n - 1
    assert trace.max_speed_m_s <= S_M + 1e-12
    assert trace.disconnected_at_s == []
    assert trace.distance_increases == []
    assert trace.escorts_lost == []


@settings(max_examples=12, deadline=None)
@given(
    n=st.integers(min_value=2, max_value=25),
    seed=st.integers(min_value=0, max_value=2**32),
    noisy=st.booleans(),
)
def test_random_fleets_gather_with_the_papers_guarantees(n: int, seed: int, noisy: bool) -> None:
    trace, _ = gather(n, seed, math.radians(5.0) if noisy else 0.0)
    assert_paper_properties(trace, n)


def test_sixty_rovers_gather_at_either_leader() -> None:
    """Sec. 7: 60 robots, two trials with different rendezvous points."""
    for seed in (7, 8):
        trace, _ = gather(60, seed, noise_rad=math.radians(3.0))
        assert_paper_properties(trace, 60)


def test_without_range_sensors_the_bfs_tree_still_gathers() -> None:
    trace, _ = gather(15, seed=11, noise_rad=0.0, with_range=False)
    assert_paper_properties(trace, 15)


@pytest.mark.parametrize(
    ("n", "seed", "noisy"),
    [(29, 689995123, False), (34, 3236314158, True)],
)
def test_near_equal_parents_do_not_flap_the_tree_apart(n: int, seed: int, noisy: bool) -> None:
    """Layouts found by the soak run: with exact shortest paths recomputed as ranges change,
    a waiting rover flipped between two near-equal parents, each flip releasing the other,
    until both had driven out of its range and G split. The rebuilt tree keeps parents."""
    trace, _ = gather(n, seed, math.radians(5.0) if noisy else 0.0)
    assert_paper_properties(trace, n)
