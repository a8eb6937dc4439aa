"""The hierarchy's replan against its plain first version (hierarchy_reference.py).

Random trees, and random plans carried into them -- any state, targets anywhere (members,
rovers that left, loops of every length), random sensing -- replanned by both: the same
roles, events and held-for rovers after. `Tree.on_path` against `path_to_root` on its own.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.hierarchy import Hierarchy, Roles, _Role
from gcs_rv.core.model import RoverId, RoverState
from gcs_rv.core.tree import Tree
from tests.core.hierarchy_reference import ReferenceHierarchy

STATES = list(RoverState)


@st.composite
def trees(draw: st.DrawFn, max_rovers: int = 40) -> Tree:
    """A tree over some of the rovers 1..n (a random parent nearer the root for each),
    the rest unreachable; its root may be any of them."""
    n = draw(st.integers(min_value=1, max_value=max_rovers))
    order = draw(st.permutations(list(range(1, n + 1))))
    k = draw(st.integers(max(1, n - 3), n) | st.integers(1, n))  # mostly nearly all in T
    members, unreachable = order[:k], frozenset(order[k:])
    parent: dict[RoverId, RoverId] = {}
    distance: dict[RoverId, float] = {members[0]: 0.0}
    for i, rover in enumerate(members[1:], start=1):
        # mostly a recent member: deep chains, as a geometric graph's tree has
        j = draw(st.integers(min_value=max(0, i - 3), max_value=i - 1) | st.integers(0, i - 1))
        parent[rover] = members[j]
        distance[rover] = distance[members[j]] + 1.0
    return Tree(members[0], parent, distance, unreachable)


# kept targets form loops only through rovers merged beside others (ARRIVED and FOLLOWING
# beside a rover that is no longer the root count as merged): draw those most
KEPT = [RoverState.MERGED, RoverState.ARRIVED, RoverState.FOLLOWING, RoverState.MOVING]


@st.composite
def plans(draw: st.DrawFn) -> tuple[Tree, Tree, dict[RoverId, _Role], set[tuple[int, int]]]:
    old, new = draw(trees()), draw(trees())
    rovers = sorted(old.members | old.unreachable | new.members | new.unreachable)
    roles: dict[RoverId, _Role] = {}
    for rover in rovers:
        if draw(st.integers(0, 3)) == 0:
            continue  # no role yet
        state = draw(st.sampled_from(KEPT) | st.sampled_from(STATES))
        # mostly a rover close by in id: loops and chains into loops, as a replan meets them
        near = st.integers(max(1, rover - 3), rover + 3)
        others = st.none() | st.sampled_from(rovers) | st.integers(1, 60)
        target = draw(st.one_of(near, near, near, others))
        roles[rover] = _Role(state, target)
    # loops of merged rovers, and chains into them
    for _ in range(draw(st.integers(0, 3)) if len(rovers) > 1 else 0):
        size = st.integers(2, min(6, len(rovers)))
        ring = draw(size.flatmap(lambda k: st.permutations(rovers).map(lambda p: p[:k])))
        tail = draw(st.lists(st.sampled_from(rovers), max_size=3, unique=True))
        chain = tail + ring
        for a, b in zip(chain, [*chain[1:], ring[0]], strict=True):
            roles[a] = _Role(RoverState.MERGED if a in ring else draw(st.sampled_from(KEPT)), b)
    pairs = st.tuples(st.sampled_from(rovers), st.sampled_from(rovers))
    sensed = draw(st.sets(pairs, max_size=4 * len(rovers)) | st.just(set()))
    return old, new, roles, sensed


def replanned(
    cls: type[Hierarchy],
    plan: tuple[Tree, Tree, dict[RoverId, _Role], set[tuple[int, int]]],
    all_sensed: bool,
    told: bool = False,
) -> tuple[object, ...]:
    """The plan replanned by `cls`; if `told`, told whom each rover may sense, or be sensed
    by, either way (the reference does not read it)."""
    old, new, roles, sensed = plan
    everyone = set(roles) | old.members | new.members | old.unreachable | new.unreachable

    def senses(a: RoverId, b: RoverId) -> bool:
        return all_sensed or (a, b) in sensed

    def linked(rover: RoverId) -> set[RoverId]:
        if all_sensed:
            return everyone
        return {b for a, b in sensed if a == rover} | {a for a, b in sensed if b == rover}

    h = cls(tree=old, roles=Roles(roles), hold_s=30.0)
    h.dropped = {r: (0.0, r % 7 + 1) for r in sorted(roles)[::3]}
    events = h.replan(new, 5.0, senses, linked if told else None)
    return (
        {r: (role.state, role.target) for r, role in h.roles.items()},
        events,
        dict(h.dropped),
        h.gathered,
        h.views(),
    )


@settings(max_examples=300, deadline=None)
@given(plan=plans(), all_sensed=st.booleans(), told=st.booleans())
def test_replan_equals_the_plain_walks(
    plan: tuple[Tree, Tree, dict[RoverId, _Role], set[tuple[int, int]]],
    all_sensed: bool,
    told: bool,
) -> None:
    expected = replanned(ReferenceHierarchy, plan, all_sensed)
    assert replanned(Hierarchy, plan, all_sensed, told) == expected


def test_a_loop_of_kept_targets_is_broken_the_same_way() -> None:
    """A hand-made case the random plans also cover: siblings 2 and 3 each merged beside the
    other (each kept: neither is on the other's path to the root), a loop of targets that
    only the walk finds; 4 on its way to its parent 2."""
    tree = Tree(1, {2: 1, 3: 1, 4: 2}, {1: 0.0, 2: 1.0, 3: 1.0, 4: 2.0}, frozenset())
    roles = {
        2: _Role(RoverState.MERGED, 3),
        3: _Role(RoverState.MERGED, 2),
        4: _Role(RoverState.MOVING, 2),
    }
    plan = (tree, tree, roles, set[tuple[int, int]]())
    fast, ref = replanned(Hierarchy, plan, True), replanned(ReferenceHierarchy, plan, True)
    assert fast == ref
    targets = fast[0]
    assert targets == {
        1: (RoverState.ROOT, None),
        2: (RoverState.MOVING, 1),
        3: (RoverState.MOVING, 1),
        4: (RoverState.MOVING, 2),
    }


@settings(max_examples=200, deadline=None)
@given(tree=trees(max_rovers=60))
def test_on_path_is_membership_of_the_path_to_the_root(tree: Tree) -> None:
    rovers = [*sorted(tree.members | tree.unreachable), 99]
    for start in sorted(tree.members):
        path = tree.path_to_root(start)
        for rover in rovers:
            assert tree.on_path(rover, start) == (rover in path), (rover, start)


def test_on_path_of_a_start_not_in_the_tree_is_a_key_error() -> None:
    """As path_to_root: even asked of itself, before and after the depth-first numbering."""
    tree = Tree(1, {2: 1, 3: 2}, {1: 0.0, 2: 1.0, 3: 2.0}, frozenset({7}))
    for _ in range(3):  # (the third call's climb is past the budget: the walk numbers them)
        with pytest.raises(KeyError):
            tree.on_path(7, 7)
        assert tree.on_path(1, 3) and not tree.on_path(3, 2)
