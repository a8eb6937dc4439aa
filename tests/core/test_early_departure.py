"""The early-departure variant of Algorithm 1 (EarlyDeparture, off by default).

Which waiting parents may set off (Hierarchy.leading, on hand-made trees), and on random
point-robot layouts: with the variant on, parents do set off before their children have met
them, and still every rover gathers, the true graph stays connected at every step, and no
rover on its way (or waiting) ever sees its distance to its target grow -- every tree edge is
kept. A rover merged beside a parent that sets off may drift from it up to the encounter's
release range (then it is on its way again, and gains on it). Off, nothing leads.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from gcs_rv.core.controller import EarlyDeparture, RendezvousController
from gcs_rv.core.model import RoverId, RoverState
from gcs_rv.core.profile import SIM
from tests.core.pointworld import SIM_RADIO, PointWorld, Trace, run, sim_config
from tests.core.test_hierarchy import Sensing, started
from tests.core.test_rendezvous_loop import R_M, S_M, random_layout

EARLY = EarlyDeparture(True, near_range_m=0.8 * R_M, near_rssi_dbm=-75.0, speed_fraction=0.5)
HOLDING = dataclasses.replace(EARLY, hold_range_m=0.25 * R_M)  # stops for a child's last metres


def near_all(a: RoverId, b: RoverId) -> bool:
    return True


def test_a_parent_whose_children_are_all_on_their_way_and_near_may_lead() -> None:
    # 1 <- 2 <- {3, 4}: 3 and 4 drive to 2, which waits for them
    h = started([(1, 2), (2, 3), (2, 4)], Sensing())
    assert h.state(2) is RoverState.WAITING
    assert h.leading(0.0, near_all) == {2: (3, 4)}
    assert h.leading(0.0, lambda a, b: b != 4) == {}  # one child still far


def test_no_parent_leads_for_a_child_that_waits_or_for_the_leader() -> None:
    # 1 <- 2 <- 3 <- 4: 3 waits for 4, so 2 must hold for 3; 1 is the leader
    h = started([(1, 2), (2, 3), (3, 4)], Sensing())
    assert h.state(2) is RoverState.WAITING and h.state(3) is RoverState.WAITING
    assert h.leading(0.0, near_all) == {3: (4,)}
    # the leader's children drive to it; the leader never leads anywhere
    h = started([(1, 2), (1, 3)], Sensing())
    assert h.leading(0.0, near_all) == {}


def test_a_parent_with_a_blocked_rover_beside_it_does_not_lead() -> None:
    # 1 <- 2 <- 3 <- 4 and 2 <- 5: 3 has met 2 but still waits for 4 (held up beside 2)
    sensing = Sensing()
    h = started([(1, 2), (2, 3), (3, 4), (2, 5)], sensing)
    sensing.met_pairs.add((3, 2))
    h.step(1.0, sensing.met, sensing.senses)
    assert h.state(5) is RoverState.MOVING
    assert 2 not in h.leading(1.0, near_all)


def test_the_speed_fraction_must_let_children_gain() -> None:
    with pytest.raises(ValueError, match="speed_fraction"):
        EarlyDeparture(True, speed_fraction=1.0)
    assert SIM.early_departure().near_range_m == pytest.approx(4.0)
    assert SIM.early_departure().enabled and not SIM.core_config().early_departure.enabled


def led_early(trace: Trace) -> int:
    """Steps at which some waiting rover was commanded to move (a parent setting off early)."""
    steps = 0
    for result in trace.results:
        waiting = {v.rover_id for v in result.views if v.state is RoverState.WAITING}
        steps += any(c.rover_id in waiting and c.speed_m_s > 0 for c in result.commands)
    return steps


def gather(n: int, seed: int, early: bool, variant: EarlyDeparture = EARLY) -> Trace:
    positions, rng = random_layout(n, seed)
    yaw = {r: float(rng.uniform(-math.pi, math.pi)) for r in positions}
    world = PointWorld(positions, yaw, R_M, SIM_RADIO, True, bearing_noise_rad=0.03, rng=rng)
    cfg = sim_config()
    if early:
        cfg = dataclasses.replace(cfg, early_departure=variant)
    return run(world, RendezvousController(1, cfg), dt_s=0.1, max_t_s=600.0)


def grown_beyond_release(trace: Trace, dt_s: float) -> list[str]:
    """Distances to a target that grew, except a merged rover's within the release range."""
    release_m = sim_config().encounter.release_range_m + S_M * dt_s
    out = []
    for line in trace.distance_increases:
        grown_to_m = float(line.split("-> ")[-1].split(" m")[0])
        if not (line.endswith("(merged)") and grown_to_m <= release_m):
            out.append(line)
    return out


@pytest.mark.parametrize(
    ("n", "seed", "variant"), [(12, 3, EARLY), (20, 11, EARLY), (30, 5, HOLDING)]
)
def test_with_the_variant_every_tree_edge_is_kept(
    n: int, seed: int, variant: EarlyDeparture
) -> None:
    early = gather(n, seed, early=True, variant=variant)
    assert early.gathered_at_s is not None
    final = early.results[-1]
    assert sum(v.state is RoverState.ARRIVED for v in final.views) == n - 1
    assert early.disconnected_at_s == []
    assert grown_beyond_release(early, 0.1) == []
    assert early.escorts_lost == []
    assert early.max_speed_m_s <= S_M + 1e-12
    assert led_early(early) > 0


def test_without_the_variant_no_waiting_rover_moves() -> None:
    assert led_early(gather(20, 11, early=False)) == 0
