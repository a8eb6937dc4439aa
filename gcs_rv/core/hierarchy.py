"""Algorithm 1 as an explicit state machine per rover.

Each rover other than the leader D has a *target*: at first its parent p(u) in the tree T.

- MOVING: drives toward its target. On encountering it, it is ARRIVED if the target is D, else
  MERGED (it holds still beside the target: DESIGN decision 7).
- WAITING: some rover that targets it has not met it yet (its children, in the paper's words):
  it holds still (the paper's "a parent does not move until it encounters all its children",
  which is what keeps every tree edge shrinking, Proposition 1).
- When a waiting rover has met all its children it heads for its own target, and every rover
  MERGED with it re-targets to that same rover -- the paper's "after encountering p(u), u
  becomes the child of p(p(u))"; they go on together.
- Done when every rover of T other than D is ARRIVED.
- A rover of the plan that drops out of T (UNREACHABLE: a link of G went down, the rover still
  talks) keeps its former target holding for it for `hold_s`, as if it were still a child on
  its way: a parent that drove off the moment a child's link flickered would leave it behind
  for good, and "gathered" is not declared while such a rover may come back. When its former
  target can hold no more (it dropped out too, or is lost), a rover of T that it senses, or
  that senses it, holds instead. After `hold_s` (or once it is LOST or FAULTY) it no longer
  counts.

A replan (new graph, new leader, a rover excluded) assigns each rover its new tree parent,
except that a rover keeps what it had when that is still sound: a rover merged beside another
stays merged with it (unless that would make a cycle), a rover heading for one of its new
ancestors that it still senses keeps heading there, an arrived rover stays arrived. A rover that
gains a child that has not met it stops and waits (the paper's Scenario 3) by the same rule as
always.

Pure: encounters and sensing come in as predicates; the caller owns the sensing.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable
from dataclasses import dataclass, field
from typing import Any

from gcs_rv.core.columns import build_many
from gcs_rv.core.model import Event, EventKind, RoverId, RoverState, RoverView
from gcs_rv.core.tree import Tree

Pairwise = Callable[[RoverId, RoverId], bool]
# the rovers a pairwise sensing can be true of with a rover, either way round (a superset)
Linked = Callable[[RoverId], Collection[RoverId]]

HOLDING = frozenset({RoverState.MERGED, RoverState.ARRIVED, RoverState.FOLLOWING})
DONE = frozenset({RoverState.ARRIVED, RoverState.FOLLOWING})
ACTIVE = frozenset({RoverState.MOVING, RoverState.WAITING, RoverState.MERGED})
EXCLUDED = frozenset({RoverState.FAULTY, RoverState.LOST})
# (a module global is read several times faster than an enum's member, in the loops per rover)
_MOVING, _WAITING = RoverState.MOVING, RoverState.WAITING
_MERGED, _FOLLOWING = RoverState.MERGED, RoverState.FOLLOWING
_ARRIVED = RoverState.ARRIVED
_MISSING = object()  # nothing kept (`Hierarchy._recall`)


@dataclass(frozen=True, slots=True)
class _Role:
    """A rover's place in the plan: a value (a change is a new `_Role`, written to `roles`)."""

    state: RoverState
    target: RoverId | None = None


_IDLE = _Role(RoverState.IDLE)  # a rover the plan has no role for yet


class Roles(dict[RoverId, _Role]):
    """The plan's roles: a dict that counts its writes (`version`), so that what is made of
    the roles alone -- the views, the rovers in order, the unmet counts -- is made once and
    kept until they change (at 1000 rovers most ticks change no role). Reads are a dict's;
    every way to write one is counted, and a `_Role` cannot be changed in place."""

    __slots__ = ("version",)

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.version = 0

    def __setitem__(self, key: RoverId, value: _Role) -> None:
        self.version += 1
        super().__setitem__(key, value)

    def __delitem__(self, key: RoverId) -> None:
        self.version += 1
        super().__delitem__(key)

    def __ior__(self, other: Any) -> Roles:  # type: ignore[override,misc]  # (counted too)
        self.update(other)
        return self

    def pop(self, *args: Any) -> Any:
        self.version += 1
        return super().pop(*args)

    def popitem(self) -> tuple[RoverId, _Role]:
        self.version += 1
        return super().popitem()

    def clear(self) -> None:
        self.version += 1
        super().clear()

    def setdefault(self, key: RoverId, default: Any = None) -> Any:
        self.version += 1
        return super().setdefault(key, default)

    def update(self, *args: Any, **kwargs: Any) -> None:
        self.version += 1
        super().update(*args, **kwargs)


@dataclass(slots=True)
class Hierarchy:
    """The rendezvous plan over the current tree; `replan` on change, `step` every tick."""

    tree: Tree
    roles: Roles = field(default_factory=Roles)  # (a plain dict given is copied into one)
    gathered: bool = False
    hold_s: float = 30.0
    # rovers that dropped out of T mid-plan: when, and the target that holds for them
    dropped: dict[RoverId, tuple[float, RoverId]] = field(default_factory=dict)
    # name -> what was made of the roles alone (and of a key): (roles, version, key, value)
    _kept: dict[str, tuple[Roles, int, object, Any]] = field(
        default_factory=dict, init=False, repr=False
    )

    def __post_init__(self) -> None:
        if type(self.roles) is not Roles:
            self.roles = Roles(self.roles)

    def _recall(self, name: str, key: object = None) -> Any:
        """What `_remember(name, value, key)` kept, while the roles are the same dict at the
        same version and `key` is (or equals) the one given then; else `_MISSING`."""
        kept = self._kept.get(name)
        roles = self.roles
        if kept is None or kept[0] is not roles or kept[1] != roles.version:
            return _MISSING
        if kept[2] is not key and kept[2] != key:
            return _MISSING
        return kept[3]

    def _remember(self, name: str, value: Any, key: object = None) -> Any:
        self._kept[name] = (self.roles, self.roles.version, key, value)
        return value

    def ordered(self) -> tuple[tuple[RoverId, _Role], ...]:
        """`sorted(self.roles.items())`, made once while no role changes (several loops a
        tick walk the roles in rover order)."""
        got = self._recall("ordered")
        if got is _MISSING:
            got = self._remember("ordered", tuple(sorted(self.roles.items())))
        return got  # type: ignore[no-any-return]

    def targeting(self) -> tuple[tuple[RoverId, ...], tuple[RoverId, ...]]:
        """Every rover with a target, in rover order, and its target; made once while no role
        changes."""
        got = self._recall("targeting")
        if got is _MISSING:
            pairs = [(r, role.target) for r, role in self.ordered() if role.target is not None]
            rovers, targets = tuple(r for r, _ in pairs), tuple(t for _, t in pairs)
            got = self._remember("targeting", (rovers, targets))
        return got  # type: ignore[no-any-return]

    @classmethod
    def start(cls, tree: Tree, t_s: float, hold_s: float = 30.0) -> tuple[Hierarchy, list[Event]]:
        h = cls(tree=Tree(tree.root, {}, {}, frozenset()), hold_s=hold_s)
        return h, h.replan(tree, t_s, senses=lambda a, b: False)

    @property
    def root(self) -> RoverId:
        return self.tree.root

    def state(self, rover: RoverId) -> RoverState | None:
        role = self.roles.get(rover)
        return role.state if role else None

    def target(self, rover: RoverId) -> RoverId | None:
        role = self.roles.get(rover)
        return role.target if role else None

    def mark(self, rovers: Iterable[RoverId], state: RoverState) -> None:
        """Record rovers excluded from the tree (faulty or lost); call `replan` after."""
        role = _Role(state)
        for rover in rovers:
            if self.roles.get(rover) != role:  # (the faulty are marked at every rebuild)
                self.roles[rover] = role
            self.dropped.pop(rover, None)

    def held_for(self, t_s: float) -> dict[RoverId, RoverId]:
        """Dropped rovers still held for at t_s -> the rover holding for each."""
        return {
            rover: target
            for rover, (since_s, target) in self.dropped.items()
            if t_s - since_s < self.hold_s and self._can_hold(target)
        }

    # -- replanning -------------------------------------------------------------------------

    def replan(
        self, tree: Tree, t_s: float, senses: Pairwise, linked: Linked | None = None
    ) -> list[Event]:
        """Carry the plan into `tree`. `linked(rover)`, if given, names every rover that
        `senses` can be true of with `rover`, either way round (any superset will do): a
        rover's new holder is then sought among those alone, not among all of T."""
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
        roles, parents = self.roles, tree.parent
        for rover in sorted(parents):
            role = roles.get(rover)
            if role is not None and role.target == parents[rover] and role.state in ACTIVE:
                continue  # (`_carry_over` keeps it as it is, so `_set` would change nothing)
            state, target = self._carry_over(rover, tree, senses)
            self._set(rover, state, target, t_s, events)
        self._break_cycles(tree, t_s, events)
        members, unreachable = tree.members, tree.unreachable  # (a property: read once)
        lost = [
            rover
            for rover, role in self.roles.items()
            if rover not in members and rover not in unreachable and role.state not in EXCLUDED
        ]
        for rover in lost:
            self.roles[rover] = _Role(RoverState.LOST)
        self._rehome_holds(tree, senses, linked)
        return events

    def _can_hold(self, rover: RoverId) -> bool:
        role = self.roles.get(rover)
        return role is not None and role.state not in EXCLUDED | {RoverState.UNREACHABLE}

    def _rehome_holds(self, tree: Tree, senses: Pairwise, linked: Linked | None) -> None:
        """A dropped rover whose holder can hold no more (it dropped out of T too, or is lost
        or faulty) is held for by a rover of T it senses, or that senses it, the lowest id
        first: that rover is the one whose driving off would leave it behind (the paper's
        Scenario 3 when R1 powers off just as R2's marginal link to R3 flickers). The hold
        keeps its start: a rover is held for `hold_s` in all, however often it is rehomed.
        (Asked of all of T, a homeless rover cost two `senses` per member at every replan:
        at 1000 rovers, with a dozen homeless, half a tick; `linked` names the few it may
        sense, or be sensed by.)"""
        homeless = sorted(
            r for r, (_, holder) in self.dropped.items() if not self._can_hold(holder)
        )
        if not homeless:
            return
        members, can_hold = tree.members, self._can_hold
        everyone = sorted(members) if linked is None else []  # (read only without `linked`)
        for rover in homeless:
            since_s = self.dropped[rover][0]
            near = everyone if linked is None else sorted(linked(rover))
            for other in near:
                if other == rover or other not in members or not can_hold(other):
                    continue
                if senses(rover, other) or senses(other, rover):
                    self.dropped[rover] = (since_s, other)
                    break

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
            old = RoverState.MERGED  # beside the former leader, now an ordinary rover
        if old in ACTIVE and target == parent:
            return old, target
        if not senses(rover, target):
            return RoverState.MOVING, parent
        if old is RoverState.MERGED and not tree.on_path(rover, target):
            return old, target  # still beside it, and no loop
        if old is not RoverState.MERGED and tree.on_path(target, rover):
            return old, target  # heading for an ancestor it still senses
        return RoverState.MOVING, parent

    def _break_cycles(self, tree: Tree, t_s: float, events: list[Event]) -> None:
        """Targets kept across a replan must still lead to the root; reset any that loop.

        Each rover's walk stops at a rover already known to lead to the root (`sound`): a
        reset only changes the targets of rovers on a loop, never on a sound chain, so what
        was sound stays sound and each target is followed about once, O(V) in all
        (tests/core/test_hierarchy_reference.py holds it equal to the plain walk). After a
        walk no loop is left; it is not walked again until a role or a parent changed (at
        1000 rovers most rebuilds change neither)."""
        key = (tree.root, tree.parent)
        if self._recall("no loops", key) is not _MISSING:
            return  # no role and no parent changed since a walk that found no loop
        sound: set[RoverId] = set()
        roles = self.roles
        root = tree.root
        for start in sorted(tree.parent):
            if start in sound:
                continue
            role = roles.get(start)
            onward = role.target if role else None
            if onward is None or onward == root or onward in sound:
                sound.add(start)  # (the walk's first step ends it, the most common walk)
                continue
            seen: dict[RoverId, None] = {}  # the walk, in order
            rover: RoverId | None = start
            while rover is not None and rover != root and rover not in seen and rover not in sound:
                seen[rover] = None
                role = roles.get(rover)
                rover = role.target if role else None
            if rover is None or rover not in seen:
                sound.update(seen)
                continue
            walk = list(seen)
            self._reset_loop(walk[walk.index(rover) :], tree, t_s, events)
        self._remember("no loops", None, key)  # (what was reset heads for its tree parent)

    def _reset_loop(self, loop: list[RoverId], tree: Tree, t_s: float, events: list[Event]) -> None:
        """Every rover of a loop of targets heads for its tree parent again."""
        for member in loop:
            if member in tree.parent:
                reason = "replanned: targets formed a loop"
                self._set(member, RoverState.MOVING, tree.parent[member], t_s, events, reason)

    # -- stepping ---------------------------------------------------------------------------

    def step(self, t_s: float, met: Pairwise, senses: Pairwise) -> list[Event]:
        events: list[Event] = []
        self._encounters(t_s, met, events)
        for _ in range(len(self.roles) + 1):
            if not self._settle(t_s, senses, events):
                break
        # done: some rover of T counts, and every one that counts has arrived (the count is
        # complete only then: the walk stops at the first that has not)
        roles, members, done = self.roles, 0, True
        for rover in self.tree.parent:
            if roles[rover].state in EXCLUDED:
                continue
            if not self._done(rover):
                done = False
                break
            members += 1
        done = done and members > 0 and not self.held_for(t_s)
        if done and not self.gathered:
            detail = f"{members} rovers"
            events.append(Event(t_s, EventKind.GATHERED, self.root, detail=detail))
        self.gathered = done
        return events

    def _done(self, rover: RoverId) -> bool:
        role = self.roles[rover]
        return role.state is RoverState.ARRIVED or (
            role.state is RoverState.FOLLOWING and role.target == self.root
        )

    def _encounters(self, t_s: float, met: Pairwise, events: list[Event]) -> None:
        for rover, role in self.ordered():
            state, target = role.state, role.target
            if target is None:
                continue
            if state is _MOVING and met(rover, target):
                new = _ARRIVED if target == self.root else _MERGED
                events.append(Event(t_s, EventKind.ENCOUNTER, rover, target))
                self._set(rover, new, target, t_s, events)
            elif (state is _MERGED or state is _ARRIVED) and not met(rover, target):
                self._set(rover, _MOVING, target, t_s, events, "drifted apart")

    def _unmet(self, t_s: float) -> dict[RoverId, int]:
        """For each rover, how many rovers targeting it have not settled beside it yet.

        A rover has settled when it has met its target and all of its own children have met
        it; a merged rover still waiting for children keeps its own target waiting too. A
        dropped rover still held for counts as a child on its way. Made again only when a
        role or the holds changed; not to be changed by the caller.
        """
        held = self.held_for(t_s)
        got = self._recall("unmet", held)
        if got is _MISSING:
            got = self._remember("unmet", self._count_unmet(held), held)
        return got  # type: ignore[no-any-return]

    def _count_unmet(self, held: dict[RoverId, RoverId]) -> dict[RoverId, int]:
        unmet: dict[RoverId, int] = {}
        holding: list[tuple[RoverId, _Role]] = []  # (states do not change in here)
        for rover, role in self.roles.items():
            state, target = role.state, role.target
            if state in HOLDING:
                holding.append((rover, role))
            elif target is not None and (state is _MOVING or state is _WAITING):
                unmet[target] = unmet.get(target, 0) + 1
        for target in held.values():
            unmet[target] = unmet.get(target, 0) + 1
        blocked: set[RoverId] = set()
        grew = bool(holding)
        while grew:
            grew = False
            for rover, role in holding:
                if rover not in blocked and unmet.get(rover, 0):
                    blocked.add(rover)
                    if role.target is not None:
                        unmet[role.target] = unmet.get(role.target, 0) + 1
                        grew = True
        return unmet

    def leading(self, t_s: float, near: Pairwise) -> dict[RoverId, tuple[RoverId, ...]]:
        """Waiting rovers that may set off before their children have met them (the paper's
        future work; the controller's `EarlyDeparture`, off by default) -> the children that
        pace each.

        A waiting rover p qualifies when every rover still on its way to it is MOVING toward
        it -- none waits for children of its own, none merged beside it is held up, no
        dropped rover is held for -- and each is `near(p, child)`. Then p may drive toward
        its own target no faster than a fraction of its slowest such child, and each child
        (and each rover merged beside p) adds p's pace to its own: every edge from a child
        to p still shrinks (the child gains on p), and p's edge to its own target shrinks as
        p drives along it; p's target, having p unmet, holds still, and no rover targeting p
        is left standing. Only one rover of a chain leads at a time: its parent sees it
        WAITING, which is not a child on its way.
        """
        unmet = self._unmet(t_s)
        on_way: dict[RoverId, list[RoverId]] = {}
        for rover, role in self.roles.items():
            if role.state is RoverState.MOVING and role.target is not None:
                on_way.setdefault(role.target, []).append(rover)
        out: dict[RoverId, tuple[RoverId, ...]] = {}
        for rover, role in self.ordered():
            if role.state is not RoverState.WAITING or role.target is None:
                continue
            children = on_way.get(rover, [])
            if (
                children
                and unmet.get(rover, 0) == len(children)
                and all(near(rover, c) for c in children)
            ):
                out[rover] = tuple(sorted(children))
        return out

    def _settle(self, t_s: float, senses: Pairwise, events: list[Event]) -> bool:
        """One pass of the waiting rule and the departure rule; True if anything changed."""
        unmet = self._unmet(t_s)
        changed = False
        # The waiting rule changes only moving and waiting rovers, the departure rule looks
        # only at merged and following ones: which those are does not change in between.
        escorted: list[tuple[RoverId, _Role]] = []
        for rover, role in self.ordered():
            state = role.state
            if state is _MOVING:
                if unmet.get(rover, 0):
                    self._set(rover, RoverState.WAITING, role.target, t_s, events)
                    changed = True
            elif state is _WAITING:
                if not unmet.get(rover, 0):
                    why = "all children met"
                    self._set(rover, RoverState.MOVING, role.target, t_s, events, why)
                    changed = True
            elif state is _MERGED or state is _FOLLOWING:
                escorted.append((rover, role))
        for rover, role in escorted:
            if unmet.get(rover, 0):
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

    def _set(
        self,
        rover: RoverId,
        state: RoverState,
        target: RoverId | None,
        t_s: float,
        events: list[Event],
        why: str = "",
    ) -> None:
        role = self.roles.get(rover) or _IDLE
        if role.target != target and target is not None:
            events.append(Event(t_s, EventKind.RETARGETED, rover, target, why))
        if role.state is not state:
            detail = f"{role.state} -> {state}" + (f" ({why})" if why else "")
            events.append(Event(t_s, EventKind.STATE_CHANGED, rover, target, detail))
        if role is _IDLE or role.state is not state or role.target != target:
            self.roles[rover] = _Role(state, target)

    def follow_leader(self, following: bool, t_s: float) -> list[Event]:
        """Arrived rovers track the leader while it drives to a goal, and hold after."""
        events: list[Event] = []
        old, new = (
            (RoverState.ARRIVED, RoverState.FOLLOWING)
            if following
            else (RoverState.FOLLOWING, RoverState.ARRIVED)
        )
        for rover, role in self.ordered():
            if role.state is old:
                self._set(rover, new, role.target, t_s, events)
        return events

    # -- views ------------------------------------------------------------------------------

    def views(self) -> list[RoverView]:
        """Each rover's view, in rover order: made again only when a role or the tree's
        parents changed (a new list each call)."""
        parent = self.tree.parent
        got = self._recall("views", parent)
        if got is _MISSING:
            got = self._remember("views", self._make_views(), parent)
        return list(got)

    def _make_views(self) -> list[RoverView]:
        ordered = self.ordered()
        rovers = [rover for rover, _ in ordered]
        roles = [role for _, role in ordered]
        children: dict[RoverId, list[RoverId]] = {}  # each list in ascending order
        for rover, role in ordered:
            if role.target is not None and role.state not in EXCLUDED:
                children.setdefault(role.target, []).append(rover)
        # column by column: for every rover, whenever a role changed
        return build_many(
            RoverView,
            rovers,
            [role.state for role in roles],
            [role.target for role in roles],
            list(map(self.tree.parent.get, rovers)),
            [tuple(children[r]) if r in children else () for r in rovers],
        )
