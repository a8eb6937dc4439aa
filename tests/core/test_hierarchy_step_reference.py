"""The hierarchy's step and views against their plain first version (hierarchy_reference.py).

Random plans (test_hierarchy_reference's: any state, targets anywhere, loops of merged rovers),
replanned, then stepped tick after tick with random encounters and sensing and rovers
dropped and held for: the same roles, events, views, held-for rovers and gathering after
every tick, and the same early departures."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_rv.core.hierarchy import Hierarchy, Pairwise, Roles, _Role
from gcs_rv.core.model import RoverId
from gcs_rv.core.tree import Tree
from tests.core.hierarchy_reference import ReferenceHierarchy
from tests.core.test_hierarchy_reference import plans

Plan = tuple[Tree, Tree, dict[RoverId, _Role], set[tuple[int, int]]]


def among(pairs: set[tuple[int, int]]) -> Pairwise:
    return lambda a, b: (a, b) in pairs


def stepped(cls: type[Hierarchy], plan: Plan, seed: int, ticks: int) -> list[object]:
    old, new, roles, sensed = plan
    rng = random.Random(seed)
    rovers = sorted(old.members | old.unreachable | new.members | new.unreachable | set(roles))
    h = cls(tree=old, roles=Roles(roles), hold_s=3.0)
    h.dropped = {r: (0.0, rng.choice(rovers)) for r in rovers if rng.random() < 0.2}
    out: list[object] = [h.replan(new, 1.0, among(sensed))]
    p_met = rng.choice([0.1, 0.5, 0.9])
    for k in range(ticks):
        t_s = 1.0 + 0.5 * k
        met = {(a, b) for a in rovers for b in rovers if rng.random() < p_met}
        senses = {(a, b) for a in rovers for b in rovers if rng.random() < 0.5}
        events = h.step(t_s, among(met), among(senses))
        near = {(a, b) for a in rovers for b in rovers if rng.random() < 0.7}
        out.append(
            (
                events,
                {r: (role.state, role.target) for r, role in h.roles.items()},
                h.views(),
                dict(h.dropped),
                h.held_for(t_s),
                h.gathered,
                h.leading(t_s, among(near)),
            )
        )
    return out


@settings(max_examples=200, deadline=None)
@given(plan=plans(), seed=st.integers(0, 2**32 - 1))
def test_steps_equal_the_plain_settle_passes(plan: Plan, seed: int) -> None:
    assert stepped(Hierarchy, plan, seed, 8) == stepped(ReferenceHierarchy, plan, seed, 8)
