"""Algorithm 1's replan as it was first written: the reference for the faster walk.

`_break_cycles` followed every rover's targets to the root with a list for the walk
(O(V x depth^2)) where it now stops at rovers already known to lead there;
`test_hierarchy_reference.py` holds the two equal. (`_carry_over` asked `path_to_root` where
it now asks `Tree.on_path`: the same test file holds `on_path` equal to membership of
`path_to_root` on every member of random trees, so the reference does not copy it.)

`replan` asks `_carry_over` of every rover of the new tree, where it now skips a rover already
heading for its new parent, and seeks a homeless rover's new holder among all of T, where it
now asks only the rovers it is linked with (that test file holds the replans equal). `step`
lists the rovers that count before it asks whether all have arrived, where it now stops at
the first that has not, and `_encounters` reads the states through `RoverState`; the step
test holds them equal.

`_unmet`, `_settle` and `views` are the step's as first written, before the settle passes
looked only at the rovers each rule can change; `test_hierarchy_step_reference.py` holds the
steps equal.
"""

from __future__ import annotations

from gcs_rv.core.hierarchy import (
    ACTIVE,
    DONE,
    EXCLUDED,
    HOLDING,
    Hierarchy,
    Linked,
    Pairwise,
    _Role,
)
from gcs_rv.core.model import Event, EventKind, RoverId, RoverState, RoverView
from gcs_rv.core.tree import Tree


class ReferenceHierarchy(Hierarchy):
    """The plain walk, and the plain settle passes (`_unmet` over every role, each pass over
    every rover) and views, and the replan that carries every rover over, otherwise the
    same state machine."""

    def replan(
        self, tree: Tree, t_s: float, senses: Pairwise, linked: Linked | None = None
    ) -> list[Event]:
        """(`linked` is not read: a homeless rover asks every member of T.)"""
        events: list[Event] = []
        if tree.root != self.tree.root:
            events.append(Event(t_s, EventKind.ROOT_CHANGED, tree.root, self.tree.root))
            self.gathered = False
        self.tree = tree
        for rover in tree.unreachable:
            role = self.roles.get(rover)
            if role and role.target is not None and role.state in ACTIVE | DONE:
                self.dropped.setdefault(rover, (t_s, role.target))
            self._set(rover, RoverState.UNREACHABLE, None, t_s, events)
        for rover in list(self.dropped):
            if rover not in tree.unreachable:
                del self.dropped[rover]  # back in T, or gone (lost)
        if tree.root in tree.members:
            self._set(tree.root, RoverState.ROOT, None, t_s, events)
        for rover in sorted(tree.parent):
            state, target = self._carry_over(rover, tree, senses)
            self._set(rover, state, target, t_s, events)
        self._break_cycles(tree, t_s, events)
        for rover, role in list(self.roles.items()):
            gone = rover not in tree.members and rover not in tree.unreachable
            if gone and role.state not in EXCLUDED:
                self.roles[rover] = _Role(RoverState.LOST)
        self._rehome_holds_plainly(tree, senses)
        return events

    def _rehome_holds_plainly(self, tree: Tree, senses: Pairwise) -> None:
        """`_rehome_holds` as first written: each homeless rover asks every member of T."""
        homeless = sorted(
            r for r, (_, holder) in self.dropped.items() if not self._can_hold(holder)
        )
        if not homeless:
            return
        able = [m for m in sorted(tree.members) if self._can_hold(m)]
        for rover in homeless:
            since_s = self.dropped[rover][0]
            for other in able:
                if other != rover and (senses(rover, other) or senses(other, rover)):
                    self.dropped[rover] = (since_s, other)
                    break

    def step(self, t_s: float, met: Pairwise, senses: Pairwise) -> list[Event]:
        events: list[Event] = []
        self._encounters(t_s, met, events)
        for _ in range(len(self.roles) + 1):
            if not self._settle(t_s, senses, events):
                break
        members = [r for r in self.tree.parent if self.roles[r].state not in EXCLUDED]
        done = bool(members) and all(self._done(r) for r in members) and not self.held_for(t_s)
        if done and not self.gathered:
            detail = f"{len(members)} rovers"
            events.append(Event(t_s, EventKind.GATHERED, self.root, detail=detail))
        self.gathered = done
        return events

    def _encounters(self, t_s: float, met: Pairwise, events: list[Event]) -> None:
        for rover, role in sorted(self.roles.items()):
            if role.target is None:
                continue
            if role.state is RoverState.MOVING and met(rover, role.target):
                arrived = role.target == self.root
                new = RoverState.ARRIVED if arrived else RoverState.MERGED
                events.append(Event(t_s, EventKind.ENCOUNTER, rover, role.target))
                self._set(rover, new, role.target, t_s, events)
            elif role.state in (RoverState.MERGED, RoverState.ARRIVED) and not met(
                rover, role.target
            ):
                self._set(rover, RoverState.MOVING, role.target, t_s, events, "drifted apart")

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

    def _unmet(self, t_s: float) -> dict[RoverId, int]:
        """For each rover, how many rovers targeting it have not settled beside it yet.

        A rover has settled when it has met its target and all of its own children have met
        it; a merged rover still waiting for children keeps its own target waiting too. A
        dropped rover still held for counts as a child on its way.
        """
        unmet: dict[RoverId, int] = {}
        for role in self.roles.values():
            if role.target is not None and role.state in (RoverState.MOVING, RoverState.WAITING):
                unmet[role.target] = unmet.get(role.target, 0) + 1
        for target in self.held_for(t_s).values():
            unmet[target] = unmet.get(target, 0) + 1
        blocked: set[RoverId] = set()
        grew = True
        while grew:
            grew = False
            for rover, role in self.roles.items():
                if role.state in HOLDING and rover not in blocked and unmet.get(rover, 0):
                    blocked.add(rover)
                    if role.target is not None:
                        unmet[role.target] = unmet.get(role.target, 0) + 1
                        grew = True
        return unmet

    def _settle(self, t_s: float, senses: Pairwise, events: list[Event]) -> bool:
        """One pass of the waiting rule and the departure rule; True if anything changed."""
        unmet = self._unmet(t_s)
        changed = False
        for rover, role in sorted(self.roles.items()):
            if role.state is RoverState.MOVING and unmet.get(rover, 0):
                self._set(rover, RoverState.WAITING, role.target, t_s, events)
                changed = True
            elif role.state is RoverState.WAITING and not unmet.get(rover, 0):
                self._set(rover, RoverState.MOVING, role.target, t_s, events, "all children met")
                changed = True
        for rover, role in sorted(self.roles.items()):
            if role.state not in (RoverState.MERGED, RoverState.FOLLOWING) or unmet.get(rover, 0):
                continue
            escort = self.roles.get(role.target) if role.target is not None else None
            if escort is None or escort.target is None or role.target is None:
                continue
            escort_done = self._done(role.target)
            escort_moving = escort.state in (RoverState.MOVING, RoverState.FOLLOWING)
            if role.state is RoverState.MERGED and not (escort_moving or escort_done):
                continue  # holds beside a target that still waits
            # The paper: having met p(u), u becomes the child of p(p(u)). If it cannot sense
            # p(p(u)) yet, it follows p(u) (without p(u) waiting for it) until it can.
            onward = escort.target
            if escort_done or (escort.state is RoverState.MOVING and senses(rover, onward)):
                why = f"with {role.target}"
                self._set(rover, RoverState.MOVING, onward, t_s, events, why)
                changed = True
            elif role.state is RoverState.MERGED:
                why = f"cannot sense {onward} yet"
                self._set(rover, RoverState.FOLLOWING, role.target, t_s, events, why)
                changed = True
        return changed

    def views(self) -> list[RoverView]:
        children: dict[RoverId, list[RoverId]] = {}
        for rover, role in self.roles.items():
            if role.target is not None and role.state not in EXCLUDED:
                children.setdefault(role.target, []).append(rover)
        parent = self.tree.parent
        return [
            RoverView(  # positional: built for every rover every tick
                rover,
                role.state,
                role.target,
                parent.get(rover),
                tuple(sorted(children.get(rover, ()))),
            )
            for rover, role in sorted(self.roles.items())
        ]
