"""Algorithm 1's replan as it was first written: the reference for the faster walk.

`_break_cycles` followed every rover's targets to the root with a list for the walk
(O(V x depth^2)) where it now stops at rovers already known to lead there;
`test_hierarchy_reference.py` holds the two equal. (`_carry_over` asked `path_to_root` where
it now asks `Tree.on_path`: the same test file holds `on_path` equal to membership of
`path_to_root` on every member of random trees, so the reference does not copy it.)
"""

from __future__ import annotations

from gcs_rv.core.hierarchy import Hierarchy
from gcs_rv.core.model import Event, RoverId
from gcs_rv.core.tree import Tree


class ReferenceHierarchy(Hierarchy):
    """The plain walk, otherwise the same state machine."""

    def _break_cycles(self, tree: Tree, t_s: float, events: list[Event]) -> None:
        for start in sorted(tree.parent):
            seen: list[RoverId] = []
            rover: RoverId | None = start
            while rover is not None and rover != tree.root and rover not in seen:
                seen.append(rover)
                role = self.roles.get(rover)
                rover = role.target if role else None
            if rover is not None and rover in seen:
                self._reset_loop(seen[seen.index(rover) :], tree, t_s, events)
