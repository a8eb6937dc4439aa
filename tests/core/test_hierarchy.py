"""Algorithm 1's state machine on hand-made trees, with encounters given as predicates."""

from __future__ import annotations

import networkx as nx
import pytest

from gcs_rv.core.hierarchy import Hierarchy, _Role
from gcs_rv.core.model import EventKind, RoverId
from gcs_rv.core.model import RoverState as S
from gcs_rv.core.tree import Tree, shortest_path_tree

Pair = tuple[RoverId, RoverId]


def tree_of(edges: list[Pair], root: RoverId = 1) -> Tree:
    return shortest_path_tree(nx.Graph(edges), root)


class Sensing:
    """Who has met whom and who senses whom, set by the test."""

    def __init__(self, senses_all: bool = True) -> None:
        self.met_pairs: set[Pair] = set()
        self.blind: set[Pair] = set()
        self.senses_all = senses_all

    def met(self, a: RoverId, b: RoverId) -> bool:
        return (a, b) in self.met_pairs

    def senses(self, a: RoverId, b: RoverId) -> bool:
        return self.senses_all and (a, b) not in self.blind


def started(edges: list[Pair], sensing: Sensing, root: RoverId = 1) -> Hierarchy:
    h, _ = Hierarchy.start(tree_of(edges, root), 0.0)
    h.step(0.0, sensing.met, sensing.senses)
    return h


def gathered(h: Hierarchy) -> bool:
    return h.gathered


def states(h: Hierarchy) -> dict[RoverId, S]:
    return {v.rover_id: v.state for v in h.views()}


# 1 - 2 - 3, 1 - 4: the field experiment's tree without the R2-R3 edge.
CHAIN = [(1, 2), (2, 3), (1, 4)]


def test_leaves_move_and_parents_wait() -> None:
    h = started(CHAIN, Sensing())
    assert states(h) == {1: S.ROOT, 2: S.WAITING, 3: S.MOVING, 4: S.MOVING}
    assert (h.target(2), h.target(3), h.target(4)) == (1, 2, 1)


def test_after_meeting_its_parent_a_rover_goes_on_with_it_to_the_grandparent() -> None:
    sensing = Sensing()
    h = started(CHAIN, sensing)
    sensing.met_pairs.add((3, 2))
    events = h.step(1.0, sensing.met, sensing.senses)
    assert states(h)[2] is S.MOVING and states(h)[3] is S.MOVING
    assert h.target(3) == 1 and h.target(2) == 1  # 3 became the child of p(p(3))
    kinds = [(e.kind, e.rover_id, e.other_id) for e in events]
    assert (EventKind.ENCOUNTER, 3, 2) in kinds
    assert (EventKind.RETARGETED, 3, 1) in kinds
    sensing.met_pairs |= {(2, 1), (4, 1)}
    h.step(2.0, sensing.met, sensing.senses)
    assert not gathered(h) and states(h)[3] is S.MOVING
    sensing.met_pairs.add((3, 1))
    events = h.step(3.0, sensing.met, sensing.senses)
    assert gathered(h) and [e.kind for e in events].count(EventKind.GATHERED) == 1
    assert {r: s for r, s in states(h).items() if r != 1} == {
        2: S.ARRIVED,
        3: S.ARRIVED,
        4: S.ARRIVED,
    }


def test_a_parent_waits_for_every_child_and_merged_ones_hold_still() -> None:
    # 2 has children 3 and 5.
    sensing = Sensing()
    h = started([(1, 2), (2, 3), (2, 5)], sensing)
    sensing.met_pairs.add((3, 2))
    h.step(1.0, sensing.met, sensing.senses)
    assert states(h) == {1: S.ROOT, 2: S.WAITING, 3: S.MERGED, 5: S.MOVING}
    sensing.met_pairs.add((5, 2))
    h.step(2.0, sensing.met, sensing.senses)
    assert states(h) == {1: S.ROOT, 2: S.MOVING, 3: S.MOVING, 5: S.MOVING}
    assert {h.target(r) for r in (2, 3, 5)} == {1}


def test_a_merged_rover_still_waiting_for_its_own_children_holds_its_target_too() -> None:
    sensing = Sensing()
    h = started([(1, 2), (2, 3), (2, 5)], sensing)
    sensing.met_pairs.add((3, 2))
    h.step(1.0, sensing.met, sensing.senses)
    assert states(h)[3] is S.MERGED and states(h)[2] is S.WAITING
    # A replan gives 3 (kept merged beside 2) a child 6 that has not met it; then 5 meets 2.
    h.replan(tree_of([(1, 2), (2, 3), (2, 5), (3, 6)]), 2.0, sensing.senses)
    sensing.met_pairs.add((5, 2))
    h.step(2.0, sensing.met, sensing.senses)
    assert states(h)[6] is S.MOVING and h.target(6) == 3
    assert states(h)[3] is S.MERGED and states(h)[5] is S.MERGED
    assert states(h)[2] is S.WAITING, "2 must not leave while 3 still waits for 6"
    sensing.met_pairs.add((6, 3))
    h.step(3.0, sensing.met, sensing.senses)
    assert states(h)[2] is S.MOVING
    assert {h.target(r) for r in (3, 5)} == {1}
    assert states(h)[6] is S.MOVING and h.target(6) == 1  # the whole group goes on to 1


def test_replan_a_rover_that_gains_an_unmet_child_stops_and_waits() -> None:
    """The paper's Scenario 3: R1 vanishes; R2's parent becomes R3, which stops for it."""
    sensing = Sensing()
    field = [(1, 2), (1, 4), (2, 3), (3, 4)]
    h = started(field, sensing)
    assert states(h) == {1: S.ROOT, 2: S.WAITING, 3: S.MOVING, 4: S.MOVING}
    events = h.replan(tree_of([(1, 4), (3, 4), (1, 3 + 10)]), 5.0, sensing.senses)
    h.step(5.0, sensing.met, sensing.senses)
    assert h.state(2) is S.LOST
    assert h.target(3) == 4
    assert states(h)[4] is S.WAITING
    assert any(e.kind is EventKind.RETARGETED and e.rover_id == 3 for e in events)


def test_replan_keeps_a_merged_rover_beside_its_target() -> None:
    sensing = Sensing()
    h = started([(1, 2), (2, 3), (2, 5)], sensing)
    sensing.met_pairs.add((3, 2))
    h.step(1.0, sensing.met, sensing.senses)
    # A new edge 3-1 makes 1 the tree parent of 3; it stays merged beside 2 all the same.
    h.replan(tree_of([(1, 2), (2, 3), (2, 5), (1, 3)]), 2.0, sensing.senses)
    h.step(2.0, sensing.met, sensing.senses)
    assert states(h)[3] is S.MERGED and h.target(3) == 2
    assert states(h)[2] is S.WAITING


def test_replan_never_leaves_targets_in_a_loop() -> None:
    # Targets kept from before (2 merged beside 3, 3 beside 4, 4 heading for 2) that form a
    # loop under the new tree 1-2-4, 1-3 are reset to tree parents.
    h, _ = Hierarchy.start(tree_of([(1, 2), (2, 4), (1, 3)]), 0.0)
    h.roles[2], h.roles[3], h.roles[4] = _Role(S.MERGED, 3), _Role(S.MERGED, 4), _Role(S.MOVING, 2)
    events = h.replan(tree_of([(1, 2), (2, 4), (1, 3)]), 2.0, Sensing().senses)
    for rover in (2, 3, 4):
        seen, r = set(), rover
        while r != 1:
            assert r not in seen, f"loop through {r}"
            seen.add(r)
            t = h.target(r)
            assert t is not None
            r = t
    assert any("loop" in e.detail for e in events)


def test_a_moving_rover_keeps_heading_for_an_ancestor_it_senses() -> None:
    sensing = Sensing()
    h = started([(1, 2), (2, 3)], sensing)
    sensing.met_pairs.add((3, 2))
    h.step(1.0, sensing.met, sensing.senses)
    assert h.target(3) == 1 and h.target(2) == 1
    h.replan(tree_of([(1, 2), (2, 3), (3, 5)]), 2.0, sensing.senses)
    assert h.target(3) == 1  # 1 is still on its path to the root
    sensing.blind.add((3, 1))
    h.replan(tree_of([(1, 2), (2, 3), (3, 6)]), 3.0, sensing.senses)
    assert h.target(3) == 2  # it no longer senses 1: back to its tree parent


def test_unreachable_rovers_have_no_target() -> None:
    h = started([(1, 2), (3, 4)], Sensing())
    assert states(h) == {1: S.ROOT, 2: S.MOVING, 3: S.UNREACHABLE, 4: S.UNREACHABLE}
    assert h.target(3) is None and h.target(4) is None


def test_a_merged_rover_that_cannot_sense_the_next_target_follows_without_being_waited_for() -> (
    None
):
    sensing = Sensing()
    h = started(CHAIN, sensing)
    sensing.blind.add((3, 1))
    sensing.met_pairs.add((3, 2))
    h.step(1.0, sensing.met, sensing.senses)
    assert states(h)[3] is S.FOLLOWING and h.target(3) == 2
    assert states(h)[2] is S.MOVING  # 2 does not wait for its follower
    sensing.blind.clear()
    h.step(2.0, sensing.met, sensing.senses)
    assert states(h)[3] is S.MOVING and h.target(3) == 1


def test_a_new_leader_turns_arrived_rovers_into_followers_of_the_old_one() -> None:
    sensing = Sensing()
    h = started([(1, 2), (1, 3), (3, 4)], sensing)
    sensing.met_pairs |= {(2, 1), (4, 3)}
    h.step(1.0, sensing.met, sensing.senses)
    sensing.met_pairs |= {(3, 1), (4, 1)}
    h.step(2.0, sensing.met, sensing.senses)
    assert gathered(h)
    # Re-rooted at 4: everyone is beside 1; 1 now heads for 4, the others go with it.
    sensing.met_pairs = {(2, 1), (3, 1)}
    events = h.replan(tree_of([(1, 2), (1, 3), (3, 4)], root=4), 3.0, sensing.senses)
    h.step(3.0, sensing.met, sensing.senses)
    assert any(e.kind is EventKind.ROOT_CHANGED for e in events)
    assert not gathered(h)
    assert states(h)[4] is S.ROOT
    assert h.target(1) == 3 and h.target(3) == 4
    assert states(h)[3] is S.WAITING


def tree_with_isolated(edges: list[Pair], isolated: list[RoverId], root: RoverId = 1) -> Tree:
    g = nx.Graph(edges)
    g.add_nodes_from(isolated)
    return shortest_path_tree(g, root)


def test_a_parent_holds_for_a_child_whose_link_dropped_until_the_hold_ends() -> None:
    """3 heads for 4; 3's link flickers out of G. 4 must not drive off and leave it behind
    (nor may the run count as gathered) until `hold_s` has passed."""
    sensing = Sensing()
    h, _ = Hierarchy.start(tree_of([(1, 4), (3, 4)]), 0.0, hold_s=10.0)
    h.step(0.0, sensing.met, sensing.senses)
    assert states(h) == {1: S.ROOT, 3: S.MOVING, 4: S.WAITING}
    h.replan(tree_with_isolated([(1, 4)], [3]), 5.0, sensing.senses)
    h.step(5.0, sensing.met, sensing.senses)
    assert states(h)[3] is S.UNREACHABLE
    assert states(h)[4] is S.WAITING, "4 left a child whose link only flickered"
    assert h.held_for(5.0) == {3: 4}
    h.step(14.9, sensing.met, sensing.senses)
    assert states(h)[4] is S.WAITING
    h.step(15.0, sensing.met, sensing.senses)
    assert states(h)[4] is S.MOVING and h.held_for(15.0) == {}
    sensing.met_pairs.add((4, 1))
    h.step(16.0, sensing.met, sensing.senses)
    assert h.gathered  # the hold is over: the rest gather without 3


def test_a_dropped_child_that_comes_back_finds_its_parent_waiting() -> None:
    sensing = Sensing()
    h, _ = Hierarchy.start(tree_of([(1, 4), (3, 4)]), 0.0, hold_s=10.0)
    h.step(0.0, sensing.met, sensing.senses)
    h.replan(tree_with_isolated([(1, 4)], [3]), 5.0, sensing.senses)
    h.step(5.0, sensing.met, sensing.senses)
    h.replan(tree_of([(1, 4), (3, 4)]), 8.0, sensing.senses)
    h.step(8.0, sensing.met, sensing.senses)
    assert states(h)[3] is S.MOVING and h.target(3) == 4
    assert states(h)[4] is S.WAITING and h.held_for(8.0) == {}
    sensing.met_pairs.add((3, 4))
    h.step(9.0, sensing.met, sensing.senses)
    assert states(h)[4] is S.MOVING


def test_not_gathered_while_a_dropped_rover_is_held_for() -> None:
    sensing = Sensing()
    h, _ = Hierarchy.start(tree_of([(1, 2), (1, 3)]), 0.0, hold_s=10.0)
    h.step(0.0, sensing.met, sensing.senses)
    sensing.met_pairs.add((2, 1))
    h.replan(tree_with_isolated([(1, 2)], [3]), 1.0, sensing.senses)
    h.step(1.0, sensing.met, sensing.senses)
    assert states(h)[2] is S.ARRIVED and not gathered(h)
    h.step(11.0, sensing.met, sensing.senses)
    assert gathered(h)


def test_a_dropped_rover_lost_for_good_is_not_held_for() -> None:
    sensing = Sensing()
    sensing.met_pairs.add((2, 1))
    h2, _ = Hierarchy.start(tree_of([(1, 2), (1, 3)]), 0.0, hold_s=10.0)
    h2.step(0.0, sensing.met, sensing.senses)
    h2.replan(tree_with_isolated([(1, 2)], [3]), 1.0, sensing.senses)
    h2.mark([3], S.LOST)  # lost for good: nobody holds for it
    h2.replan(tree_of([(1, 2)]), 1.0, sensing.senses)
    h2.step(1.0, sensing.met, sensing.senses)
    assert h2.gathered


def only_sensing(*pairs: Pair) -> Sensing:
    """Sensing where only `pairs` (a senses b) hold, among rovers 1-9."""
    sensing = Sensing()
    sensing.blind = {(a, b) for a in range(1, 10) for b in range(1, 10)} - set(pairs)
    return sensing


def test_a_dropped_rover_whose_target_dropped_too_is_held_for_by_a_rover_it_senses() -> None:
    """The paper's Scenario 3 when R2's marginal link to R3 flickers just as R1 powers off:
    3 heads for 2, 4 for 1; 2 and 3 drop out of T together. 3 still senses 4 (one way), so 4
    must hold for it, not drive off and leave it out of range for good."""
    sensing = Sensing()
    h, _ = Hierarchy.start(tree_of(CHAIN), 0.0, hold_s=10.0)
    h.step(0.0, sensing.met, sensing.senses)
    assert (h.target(3), states(h)[4]) == (2, S.MOVING)
    one_way = only_sensing((3, 4), (4, 1), (1, 4))
    h.replan(tree_with_isolated([(1, 4)], [2, 3]), 5.0, one_way.senses)
    h.step(5.0, one_way.met, one_way.senses)
    assert states(h)[2] is S.UNREACHABLE and states(h)[3] is S.UNREACHABLE
    assert h.held_for(5.0) == {2: 1, 3: 4}  # 2's own target, the leader, holds for it
    assert states(h)[4] is S.WAITING, "4 drove off from a rover that still senses it"
    h.mark([2], S.LOST)  # 2 silent for good: the hold for 3 stays with 4
    h.replan(tree_with_isolated([(1, 4)], [3]), 6.0, one_way.senses)
    h.step(6.0, one_way.met, one_way.senses)
    assert h.held_for(6.0) == {3: 4} and states(h)[4] is S.WAITING
    h.replan(tree_of([(1, 4), (3, 4)]), 8.0, one_way.senses)  # the link is back
    h.step(8.0, one_way.met, one_way.senses)
    assert h.target(3) == 4 and states(h)[4] is S.WAITING and h.held_for(8.0) == {}


@pytest.mark.parametrize("told", [False, True])
def test_the_lowest_id_that_senses_a_homeless_rover_holds_for_it(told: bool) -> None:
    """5 heads for 3, 3 for 2; 3 and 5 drop out of T together. 5 senses 2 and 8, so 2 must
    hold for it, the lower id, whether the hierarchy asks all of T or only the rovers 5 is
    linked with; in either, a set comes in some other order (8 first), as the check says."""
    sensing = Sensing()
    h, _ = Hierarchy.start(tree_of([(1, 2), (1, 8), (2, 3), (3, 5)]), 0.0, hold_s=10.0)
    h.step(0.0, sensing.met, sensing.senses)
    assert (h.target(5), h.target(3)) == (3, 2)
    dropped = tree_with_isolated([(1, 2), (1, 8)], [3, 5])
    linked = {5: {8, 2}}
    assert list(dropped.members) != sorted(dropped.members) and list(linked[5]) == [8, 2]
    sees = only_sensing((5, 8), (5, 2))
    h.replan(dropped, 5.0, sees.senses, (lambda r: linked.get(r, set())) if told else None)
    assert h.held_for(5.0) == {3: 2, 5: 2}


def test_a_rehomed_hold_ends_when_the_first_one_would_have() -> None:
    sensing = Sensing()
    h, _ = Hierarchy.start(tree_of(CHAIN), 0.0, hold_s=10.0)
    h.step(0.0, sensing.met, sensing.senses)
    one_way = only_sensing((3, 4))
    h.replan(tree_with_isolated([(1, 4)], [2, 3]), 5.0, one_way.senses)
    h.step(14.9, one_way.met, one_way.senses)
    assert states(h)[4] is S.WAITING
    h.step(15.0, one_way.met, one_way.senses)
    assert states(h)[4] is S.MOVING and h.held_for(15.0) == {}


def test_a_dropped_rover_nobody_senses_is_not_held_for_once_its_target_dropped() -> None:
    sensing = Sensing()
    h, _ = Hierarchy.start(tree_of(CHAIN), 0.0, hold_s=10.0)
    h.step(0.0, sensing.met, sensing.senses)
    blind = only_sensing()
    h.replan(tree_with_isolated([(1, 4)], [2, 3]), 5.0, blind.senses)
    h.step(5.0, blind.met, blind.senses)
    assert h.held_for(5.0) == {2: 1} and states(h)[4] is S.MOVING


def test_a_moving_rover_whose_target_left_its_path_takes_its_new_parent() -> None:
    """4 was on its way to 2 (tree 1-2-4, 1-3); the new tree puts 4 under 3. It still senses
    2, but 2 is neither its parent nor an ancestor in the new tree: it takes its tree parent
    3. A merged rover is kept beside such a target (the replan test of a merged rover, above);
    a moving or a waiting one is not."""
    sensing = Sensing()
    h = started([(1, 2), (2, 4), (1, 3)], sensing)
    assert (states(h)[4], h.target(4)) == (S.MOVING, 2)
    events = h.replan(tree_of([(1, 2), (1, 3), (3, 4)]), 2.0, sensing.senses)
    assert (h.state(4), h.target(4)) == (S.MOVING, 3)
    assert any(e.kind is EventKind.RETARGETED and e.rover_id == 4 for e in events)
    # a waiting rover the same: 4 waits for 6 under 1-2-4-6, 1-3; the new tree 1-2, 1-3-4-6
    # leaves 2 off its path: its target is its parent 3 now
    h = started([(1, 2), (2, 4), (4, 6), (1, 3)], sensing)
    assert (states(h)[4], h.target(4)) == (S.WAITING, 2)
    h.replan(tree_of([(1, 2), (1, 3), (3, 4), (4, 6)]), 2.0, sensing.senses)
    assert h.target(4) == 3


def test_arrived_rovers_follow_a_driving_leader_and_only_they() -> None:
    """While the leader drives to a goal the rovers that have arrived follow it, and arrive
    again when it stops; a rover still on its way, or merged beside another, is left as it
    is."""
    sensing = Sensing()
    h = started([(1, 2), (1, 3), (3, 4), (3, 5)], sensing)
    sensing.met_pairs |= {(2, 1), (4, 3)}
    h.step(1.0, sensing.met, sensing.senses)
    before = states(h)
    assert before == {1: S.ROOT, 2: S.ARRIVED, 3: S.WAITING, 4: S.MERGED, 5: S.MOVING}
    events = h.follow_leader(True, 2.0)
    assert states(h) == {**before, 2: S.FOLLOWING}
    assert [(e.kind, e.rover_id) for e in events] == [(EventKind.STATE_CHANGED, 2)]
    assert h.follow_leader(True, 2.5) == []  # (none arrived: nothing to change)
    events = h.follow_leader(False, 3.0)
    assert states(h) == before
    assert [(e.kind, e.rover_id) for e in events] == [(EventKind.STATE_CHANGED, 2)]


def test_a_gathered_fleet_following_its_leader_stays_gathered() -> None:
    sensing = Sensing()
    h = started([(1, 2), (1, 3)], sensing)
    sensing.met_pairs |= {(2, 1), (3, 1)}
    events = h.step(1.0, sensing.met, sensing.senses)
    assert h.gathered and any(e.kind is EventKind.GATHERED for e in events)
    h.follow_leader(True, 2.0)
    events = h.step(2.0, sensing.met, sensing.senses)
    assert states(h) == {1: S.ROOT, 2: S.FOLLOWING, 3: S.FOLLOWING}
    assert h.gathered and not any(e.kind is EventKind.GATHERED for e in events)
