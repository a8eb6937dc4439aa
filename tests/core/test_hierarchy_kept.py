"""What the hierarchy makes of its roles alone and keeps until they change (the views, the
rovers in order, their targets, the unmet counts, a walk that found no loop of targets): every
write to the roles is counted, a role cannot be changed in place, and what is kept equals what
is made afresh after any sequence of replans, steps, direct writes and new trees."""

from __future__ import annotations

import dataclasses
import random
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.hierarchy import Hierarchy, Roles, _Role
from gcs_rv.core.model import Event, RoverId, RoverState
from gcs_rv.core.tree import Tree
from tests.core.hierarchy_reference import ReferenceHierarchy
from tests.core.test_hierarchy_reference import plans

S = RoverState
Plan = tuple[Tree, Tree, dict[RoverId, _Role], set[tuple[int, int]]]
WRITES: list[Callable[[Roles], object]] = [
    lambda r: r.__setitem__(9, _Role(S.MOVING, 1)),
    lambda r: r.__delitem__(2),
    lambda r: r.pop(2),
    lambda r: r.pop(99, None),
    lambda r: r.popitem(),
    lambda r: r.clear(),
    lambda r: r.setdefault(9, _Role(S.IDLE)),
    lambda r: r.update({9: _Role(S.IDLE)}),
    lambda r: r.__ior__({9: _Role(S.IDLE)}),
]


def chain() -> Tree:
    return Tree(1, {2: 1, 3: 2, 4: 1}, {1: 0.0, 2: 1.0, 3: 2.0, 4: 1.0}, frozenset())


@pytest.mark.parametrize("write", WRITES)
def test_every_write_to_the_roles_is_counted(write: Callable[[Roles], object]) -> None:
    roles = Roles({2: _Role(S.WAITING, 1), 3: _Role(S.MOVING, 2)})
    before = roles.version
    write(roles)
    assert roles.version > before


def test_a_role_cannot_be_changed_in_place_and_a_plain_dict_is_taken_in() -> None:
    h = Hierarchy(tree=chain(), roles={2: _Role(S.WAITING, 1)})  # type: ignore[arg-type]
    assert type(h.roles) is Roles
    with pytest.raises(dataclasses.FrozenInstanceError):
        h.roles[2].state = S.MOVING  # type: ignore[misc]


def test_the_views_follow_a_role_written_to_the_dict_and_a_new_tree() -> None:
    h, _ = Hierarchy.start(chain(), 0.0)
    assert [(v.rover_id, v.target_id, v.parent_id) for v in h.views()] == [
        (1, None, None),
        (2, 1, 1),
        (3, 2, 2),
        (4, 1, 1),
    ]
    h.roles[3] = _Role(S.MOVING, 4)
    got = {v.rover_id: v for v in h.views()}
    assert got[3].target_id == 4 and got[4].children == (3,) and got[2].children == ()
    # the same roles under a tree whose parents differ: the views say the new parents
    h.tree = Tree(1, {2: 1, 3: 4, 4: 1}, {1: 0.0, 2: 1.0, 3: 2.0, 4: 1.0}, frozenset())
    assert {v.rover_id: v.parent_id for v in h.views()}[3] == 4
    assert h.ordered() == tuple(sorted(h.roles.items()))
    assert h.targeting() == ((2, 3, 4), (1, 4, 1))


def test_a_loop_written_after_a_clean_walk_is_found_by_the_next_replan() -> None:
    # the start's replan walked the targets and found no loop; roles written since (2 merged
    # beside 3, 3 beside 4, 4 heading for 2: kept by the carry-over under the tree 1-2-4, 1-3)
    # must be walked again under the very same tree
    tree = Tree(1, {2: 1, 4: 2, 3: 1}, {1: 0.0, 2: 1.0, 4: 2.0, 3: 1.0}, frozenset())
    h, _ = Hierarchy.start(tree, 0.0)
    h.roles[2], h.roles[3], h.roles[4] = _Role(S.MERGED, 3), _Role(S.MERGED, 4), _Role(S.MOVING, 2)
    events = h.replan(tree, 1.0, lambda a, b: True)
    assert any("loop" in e.detail for e in events)
    assert {r: h.target(r) for r in (2, 3, 4)} == {2: 1, 3: 1, 4: 2}


def test_a_walk_that_found_no_loop_holds_for_its_tree_alone() -> None:
    # 5 and 6 merged beside each other: a loop, but no walk under a tree without them
    # reaches it; under a tree with them, the very same roles are walked again
    roles = Roles({2: _Role(S.MOVING, 1), 5: _Role(S.MERGED, 6), 6: _Role(S.MERGED, 5)})
    h = Hierarchy(tree=Tree(1, {2: 1}, {1: 0.0, 2: 1.0}, frozenset()), roles=roles)
    events: list[Event] = []
    h._break_cycles(h.tree, 1.0, events)
    assert events == []
    with_them = Tree(1, {2: 1, 5: 1, 6: 1}, {1: 0.0, 2: 1.0, 5: 1.0, 6: 1.0}, frozenset())
    h._break_cycles(with_them, 2.0, events)
    assert {h.target(5), h.target(6)} == {1}
    assert any("loop" in e.detail for e in events)


def fresh(h: Hierarchy, t_s: float) -> tuple[object, ...]:
    """What `h` keeps, made plainly from its roles, tree and holds as they are now."""
    ordered = tuple(sorted(h.roles.items()))
    with_target = [(r, role.target) for r, role in ordered if role.target is not None]
    plain = ReferenceHierarchy(tree=h.tree, roles=Roles(h.roles), hold_s=h.hold_s)
    plain.dropped = dict(h.dropped)
    return (
        ordered,
        (tuple(r for r, _ in with_target), tuple(t for _, t in with_target)),
        plain.views(),
        plain._unmet(t_s),
    )


def among(pairs: set[tuple[RoverId, RoverId]]) -> Callable[[RoverId, RoverId], bool]:
    return lambda a, b: (a, b) in pairs


def kept(h: Hierarchy, t_s: float) -> tuple[object, ...]:
    return (h.ordered(), h.targeting(), h.views(), h._unmet(t_s))


@settings(max_examples=150, deadline=None)
@given(plan=plans(), seed=st.integers(0, 2**32 - 1))
def test_what_is_kept_equals_what_is_made_afresh(plan: Plan, seed: int) -> None:
    old, new, roles, sensed = plan
    senses = among(sensed)
    rng = random.Random(seed)
    rovers = sorted(old.members | old.unreachable | new.members | new.unreachable | set(roles))
    h = Hierarchy(tree=old, roles=Roles(roles), hold_s=3.0)
    h.dropped = {r: (0.0, rng.choice(rovers)) for r in rovers if rng.random() < 0.2}
    assert kept(h, 0.0) == fresh(h, 0.0)
    h.replan(new, 0.5, senses)  # (a step needs the roles of a replan)
    assert kept(h, 0.5) == fresh(h, 0.5)
    for k in range(10):
        t_s = 1.0 + 0.5 * k
        move = rng.randrange(4)
        if move == 0:  # a replan onto either tree
            h.replan(rng.choice([old, new]), t_s, senses)
        elif move == 1:  # a step with random encounters
            met = {(a, b) for a in rovers for b in rovers if rng.random() < 0.4}
            h.step(t_s, among(met), senses)
        elif move == 2:  # a role written straight into the dict
            target = rng.choice([None, *rovers])
            h.roles[rng.choice(rovers)] = _Role(rng.choice(list(S)), target)
        else:  # the other tree under the roles as they are (and back: a step needs a replan)
            planned, h.tree = h.tree, new if h.tree is old else old
            assert kept(h, t_s) == fresh(h, t_s)
            h.tree = planned
        assert kept(h, t_s) == fresh(h, t_s)
        assert kept(h, t_s) == fresh(h, t_s)  # (asked twice: the second answer is kept)
