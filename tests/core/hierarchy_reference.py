"""Algorithm 1's replan as it was first written: the reference for the faster walks.

`_carry_over` asked `path_to_root` of a rover (O(depth)) where the tree now answers in O(1)
(`Tree.on_path`), and `_break_cycles` followed every rover's targets to the root with a list
for the walk (O(V x depth^2)) where it now stops at rovers already known to lead there.
`test_hierarchy_reference.py` holds the two equal.
"""

from __future__ import annotations

from gcs_rv.core.hierarchy import ACTIVE, Hierarchy, Pairwise
from gcs_rv.core.model import Event, RoverId, RoverState
from gcs_rv.core.tree import Tree


class ReferenceHierarchy(Hierarchy):
    """The plain walks, otherwise the same state machine."""

    def _carry_over(
        self, rover: RoverId, tree: Tree, senses: Pairwise
    ) -> tuple[RoverState, RoverId]:
        parent = tree.parent[rover]
        role = self.roles.get(rover)
        if role is None or role.target is None or role.target not in tree.members:
            return RoverState.MOVING, parent
        old, target = role.state, role.target
        if old in (RoverState.ARRIVED, RoverState.FOLLOWING):
            if target == tree.root:
                return old, target
            old = RoverState.MERGED
        if old in ACTIVE and target == parent:
            return old, target
        if not senses(rover, target):
            return RoverState.MOVING, parent
        if old is RoverState.MERGED and rover not in tree.path_to_root(target):
            return old, target
        if old is not RoverState.MERGED and target in tree.path_to_root(rover):
            return old, target
        return RoverState.MOVING, parent

    def _break_cycles(self, tree: Tree, t_s: float, events: list[Event]) -> None:
        for start in sorted(tree.parent):
            seen: list[RoverId] = []
            rover: RoverId | None = start
            while rover is not None and rover != tree.root and rover not in seen:
                seen.append(rover)
                role = self.roles.get(rover)
                rover = role.target if role else None
            if rover is not None and rover in seen:
                for member in seen[seen.index(rover) :]:
                    if member in tree.parent:
                        self._set(
                            member,
                            RoverState.MOVING,
                            tree.parent[member],
                            t_s,
                            events,
                            "replanned: targets formed a loop",
                        )
