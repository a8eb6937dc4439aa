"""The rendezvous controller: the core's one entry point for the station.

    controller.add_report(...); controller.add_telemetry(...); ...
    result = controller.step(now_s)     # -> commands, events, views, tree

It joins the pure parts -- topology, shortest-path tree, hierarchy, encounters, faults, the
control law and the goal drive -- and still does no I/O and reads no clock: the caller passes
every input and the time. It never sees a position.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from gcs_rv.core.blocks import ListBlock
from gcs_rv.core.columns import build_many
from gcs_rv.core.control import ControlConfig, correct_bearing, speed_toward, stop, velocity
from gcs_rv.core.encounter import EncounterConfig, Encounters
from gcs_rv.core.faults import SIGHTED, FaultConfig, FaultMonitor, RoverInputs
from gcs_rv.core.goal import GoalDrive
from gcs_rv.core.hierarchy import EXCLUDED, Hierarchy
from gcs_rv.core.model import (
    Event,
    EventKind,
    Goal,
    Neighbour,
    NeighbourReport,
    ObstacleAdvice,
    ObstacleScan,
    ReportColumns,
    RoverId,
    RoverState,
    RoverView,
    Telemetry,
    VelocityCommand,
)
from gcs_rv.core.scanyaws import ScanYaws
from gcs_rv.core.topology import Topology, TopologyChange, TopologyConfig
from gcs_rv.core.tree import Tree, tree_of_edges

DRIVEN = frozenset({RoverState.MOVING, RoverState.FOLLOWING})
_MOVING = RoverState.MOVING  # (a global reads faster than an enum's member, per rover)
_NO_COMMAND = VelocityCommand(0, 0.0, 0.0)  # a place held in `_commands`' output
_UNREAD = Neighbour(0, 0.0, 0.0)  # a pair not in the step's memo yet
_WITH_LEADER = frozenset({RoverState.MOVING, RoverState.MERGED})
# commanded, and with nobody leading told to hold still whatever they sense
_HELD = frozenset(
    {RoverState.WAITING, RoverState.MERGED, RoverState.ARRIVED, RoverState.UNREACHABLE}
)


@dataclass(frozen=True, slots=True)
class EarlyDeparture:
    """A variant of Algorithm 1 (off by default): a waiting parent whose children are all on
    their way and near it (range <= near_range_m, else RSSI >= near_rssi_dbm) sets off toward
    its own target instead of holding still until they have met it.

    Its pace: `speed_fraction` of S_m, and at most `pace_fraction` of its slowest such
    child's own ground speed (a child that stops, to turn, stops it too); zero while a child
    is within `hold_range_m` (else RSSI >= hold_rssi_dbm), so that the last of each approach,
    where the law slows the child down, is onto a rover at rest -- in the full simulation a
    parent that kept going made those last metres drag. Each child (and each rover merged
    beside the parent) adds that pace to what the control law gives it toward the parent
    (capped at S_m), so it still closes in as fast as it would on a parent at rest. Why the
    tree's edges hold: see `Hierarchy.leading`."""

    enabled: bool = False
    near_range_m: float = 4.0
    near_rssi_dbm: float = -75.0
    speed_fraction: float = 0.5
    # A child drives forward and turns (DESIGN sec. 7): with a heading error e it closes in
    # at v cos(e) only, and pivots on the spot past 60 deg; at half its speed the parent
    # recedes no faster than the child gains up to that angle. (0.9 was tried: in the full
    # simulation a 60-rover fleet lost connectivity.)
    pace_fraction: float = 0.5
    # ...and it stops again while a child is this close (range, else RSSI at or above), so
    # that the last of each approach, where the law slows a child down, is onto a rover at
    # rest (0 m and +inf dBm: never)
    hold_range_m: float = 0.0
    hold_rssi_dbm: float = math.inf

    def __post_init__(self) -> None:
        if not 0.0 < self.speed_fraction < 1.0 or not 0.0 < self.pace_fraction < 1.0:
            raise ValueError(
                "speed_fraction and pace_fraction must be in (0, 1): children must gain on it"
            )


@dataclass(frozen=True, slots=True)
class RendezvousConfig:
    topology: TopologyConfig = field(default_factory=TopologyConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    encounter: EncounterConfig = field(default_factory=EncounterConfig)
    faults: FaultConfig = field(default_factory=FaultConfig)
    detect_faults: bool = True
    goal_speed_fraction: float = 0.5  # the leader drives to a goal at this fraction of S_m
    # A rebuilt tree keeps a rover's parent unless a path this much shorter exists (relative).
    tree_keep_tolerance: float = 0.2
    # A rover that drops out of the tree mid-plan is waited for this long (hierarchy.py).
    unreachable_hold_s: float = 30.0
    early_departure: EarlyDeparture = field(default_factory=EarlyDeparture)


@dataclass(frozen=True, slots=True)
class StepResult:
    t_s: float
    commands: tuple[VelocityCommand, ...]
    events: tuple[Event, ...]
    views: tuple[RoverView, ...]
    tree: Tree
    rebuilt: bool
    gathered: bool


@dataclass(slots=True)
class _Latest:
    telemetry: dict[RoverId, Telemetry] = field(default_factory=dict)
    obstacles: dict[RoverId, ObstacleScan] = field(default_factory=dict)
    advice: dict[RoverId, ObstacleAdvice] = field(default_factory=dict)
    scan_yaws: ScanYaws = field(default_factory=ScanYaws)  # eq. 1's R(theta) of each pair


class RendezvousController:
    """Algorithm 1 over the live topology; call `step(now_s)` at the control rate."""

    def __init__(self, root: RoverId, config: RendezvousConfig | None = None) -> None:
        self.config = config or RendezvousConfig()
        self.topology = Topology(self.config.topology)
        self.encounters = Encounters(self.config.encounter)
        self.monitor = FaultMonitor(self.config.faults)
        self.root = root
        self.faulty: set[RoverId] = set()
        self.tree = tree_of_edges(*self.topology.edge_arrays(), root)
        self.hierarchy: Hierarchy | None = None
        self.goal: GoalDrive | None = None
        self._latest = _Latest()
        self._replan_due = False
        self.tree_rebuilds = 0
        self._avoided_t_s: dict[RoverId, float] = {}  # when each last steered round something
        self.paused = False
        self._leading: dict[RoverId, tuple[RoverId, ...]] = {}  # early departures this tick
        # what each rover senses of another, as asked this tick (G and the time are fixed
        # within a step: each pair is read from the topology once)
        self._sight: dict[tuple[RoverId, RoverId], Neighbour | None] = {}
        self.root_lost = False  # started, and the root has left G: every rover waits
        self._stops: dict[RoverId, VelocityCommand] = {}  # each rover's stop(rover), kept

    # -- inputs -----------------------------------------------------------------------------

    def add_report(self, report: NeighbourReport) -> None:
        self.topology.add_report(report)
        ids = [n.rover_id for n in report.neighbours]
        self._latest.scan_yaws.note(report.rover_id, ids, report.yaw_rad)

    def add_columns(self, columns: ReportColumns) -> None:
        """`add_report` of a list given as columns (no `Neighbour` built)."""
        self.topology.add_columns(columns)
        self._latest.scan_yaws.note(columns.rover_id, columns.rover_ids, columns.yaw_rad)

    def add_block(self, block: ListBlock) -> None:
        """`add_columns` of each list of a block (the station's raw lane), in order, the
        block handed to the topology as it is."""
        self.topology.add_block(block)
        self._latest.scan_yaws.note_block(block)

    def add_telemetry(self, telemetry: Telemetry) -> None:
        """The autopilot's own state; it does not keep a rover in G (its neighbour lists do:
        a rover whose companion is silent senses nothing and cannot take part)."""
        self._latest.telemetry[telemetry.rover_id] = telemetry

    def add_obstacles(self, scan: ObstacleScan) -> None:
        self._latest.obstacles[scan.rover_id] = scan

    def add_obstacle_advice(self, advice: ObstacleAdvice) -> None:
        self._latest.advice[advice.rover_id] = advice

    def note_alive(self, rover_id: RoverId, t_s: float) -> None:
        self.topology.note_alive(rover_id, t_s)

    def set_forwarded_edges(self, edges: dict[tuple[RoverId, RoverId], float]) -> None:
        """Edges the companions flooded among themselves (Algorithm 2), a < b -> weight."""
        self.topology.set_forwarded(edges)

    # -- operator ---------------------------------------------------------------------------

    @property
    def started(self) -> bool:
        return self.hierarchy is not None

    def start(self) -> None:
        if self.hierarchy is None:
            self.hierarchy = Hierarchy(
                tree=Tree(self.root, {}, {}, frozenset()), hold_s=self.config.unreachable_hold_s
            )
            self._replan_due = True

    def set_root(self, rover: RoverId) -> None:
        if rover != self.root:
            self.root, self.goal = rover, None
            self._replan_due = True
            self.root_lost = False

    def set_goal(self, heading_rad: float, distance_m: float) -> None:
        speed = self.config.goal_speed_fraction * self.config.control.max_speed_m_s
        self.goal = GoalDrive(Goal(heading_rad, distance_m, speed))

    def pause(self, paused: bool) -> None:
        """While the operator holds the fleet nobody moves, so nobody is judged for it: fault
        detection stops, and its windows start afresh on resume."""
        if self.paused and not paused:
            self.monitor = FaultMonitor(self.config.faults)
        self.paused = paused

    def clear_fault(self, rover: RoverId) -> None:
        if rover in self.faulty:
            self.faulty.discard(rover)
            self._replan_due = True

    # -- the tick ---------------------------------------------------------------------------

    def step(self, now_s: float) -> StepResult:
        self._sight.clear()
        change = self.topology.update(now_s)
        events = _topology_events(change, now_s)
        rebuilt = change.changed or self._replan_due
        if rebuilt:
            self._rebuild(now_s, events)
        h = self.hierarchy
        if h is None:
            views = tuple(
                RoverView(r, RoverState.IDLE, None, self.tree.parent.get(r), self.tree.children(r))
                for r in sorted(self.topology.graph.nodes)
            )
            return StepResult(now_s, (), tuple(events), views, self.tree, rebuilt, False)
        self._watch_root(now_s, events)
        self._read_targets(h)
        events += h.step(now_s, self._met, self._senses)
        self._lead(h, now_s)
        if self.config.detect_faults and not self.paused and self._check_faults(now_s, events):
            rebuilt = True
            self._lead(h, now_s)  # the plan changed
        events += self._drive_goal(now_s)
        views = tuple(h.views())  # once a step: nothing changes the plan from here on
        commands = self._commands(views, now_s)
        for cmd in commands:
            if cmd.avoiding_obstacle:
                self._avoided_t_s[cmd.rover_id] = now_s
        return StepResult(now_s, commands, tuple(events), views, self.tree, rebuilt, h.gathered)

    def _watch_root(self, now_s: float, events: list[Event]) -> None:
        """The leader lost mid-run: with no root there is no tree, every rover is unreachable
        and so waits (zero velocity); say so once, until a new leader is named or it is back."""
        gone = self.root not in self.topology.graph
        if gone and not self.root_lost:
            detail = "every rover waits until a new leader is named"
            events.append(Event(now_s, EventKind.LEADER_LOST, self.root, detail=detail))
        self.root_lost = gone

    def _rebuild(self, now_s: float, events: list[Event]) -> None:
        self._replan_due = False
        h = self.hierarchy
        keep = self.tree.parent if h is not None and self.tree.root == self.root else None
        self.tree = tree_of_edges(
            *self.topology.edge_arrays(),
            self.root,
            exclude=self.faulty,
            keep=keep,
            keep_tolerance=self.config.tree_keep_tolerance,
        )
        if h is None:
            return
        self.tree_rebuilds += 1
        for rover in sorted(h.roles.keys() - self.topology.graph.nodes - self.faulty):
            self.encounters.forget(rover)  # (out of G, not faulty; as sets: 1000 a rebuild)
            self.monitor.forget(rover)
        h.mark(sorted(self.faulty), RoverState.FAULTY)
        events += h.replan(self.tree, now_s, self._senses, self.topology.linked)
        events.append(
            Event(
                now_s,
                EventKind.TREE_REBUILT,
                self.root,
                detail=f"{len(self.tree.parent)} rovers in the tree, "
                f"{len(self.tree.unreachable)} unreachable",
            )
        )

    def _check_faults(self, now_s: float, events: list[Event]) -> bool:
        h = self.hierarchy
        assert h is not None
        inputs = self._fault_inputs(h, now_s)
        faults = [f for f in self.monitor.check(inputs, now_s) if f.rover_id != self.root]
        if not faults:
            return False
        for fault in faults:
            self.faulty.add(fault.rover_id)
            events.append(Event(now_s, EventKind.FAULT, fault.rover_id, detail=fault.reason))
        self._rebuild(now_s, events)
        events += h.step(now_s, self._met, self._senses)
        return True

    def _fault_inputs(self, h: Hierarchy, now_s: float) -> dict[RoverId, RoverInputs]:
        """What the monitor is told of each rover not excluded, in the order of h.views()
        (without building them); tests/core/test_fault_inputs.py holds it equal to the same
        read plainly from the views."""
        inputs: dict[RoverId, RoverInputs] = {}
        telemetry, avoided_t_s, leading = self._latest.telemetry, self._avoided_t_s, self._leading
        window_s = self.config.faults.still_window_s  # steered round something this lately
        moving, excluded, any_avoided = RoverState.MOVING, EXCLUDED, bool(avoided_t_s)
        seen, read = self._seen, self._sight.get  # (the memo read first: most pairs are in it)
        make = tuple.__new__
        for rover, role in h.ordered():
            state, target = role.state, role.target
            if state in excluded:
                continue
            if leading and rover in leading:  # one that sets off early is judged as moving
                state = moving
            tel = telemetry.get(rover)
            sight = None
            if target is not None and state in SIGHTED:
                sight = read((rover, target), _UNREAD)
                if sight is _UNREAD:
                    sight = seen(rover, target)
            avoiding = any_avoided and now_s - avoided_t_s.get(rover, -math.inf) <= window_s
            speed = tel.ground_speed_m_s if tel is not None else None
            # RoverInputs(state, ...) without its generated __new__'s frame: all five given
            inputs[rover] = make(RoverInputs, (state, target, speed, sight, avoiding))
        return inputs

    def _drive_goal(self, now_s: float) -> list[Event]:
        h = self.hierarchy
        if self.goal is None or h is None or (not h.gathered and self.goal.last_t_s is None):
            return []
        tel = self._latest.telemetry.get(self.root)
        started = self.goal.last_t_s is None
        self.goal.advance(now_s, tel.ground_speed_m_s if tel else None)
        if started:
            goal = self.goal.goal
            detail = f"heading {math.degrees(goal.heading_rad):.0f} deg, {goal.distance_m:.1f} m"
            started_event = Event(now_s, EventKind.GOAL_STARTED, self.root, detail=detail)
            return [started_event, *h.follow_leader(True, now_s)]
        if self.goal.reached:
            self.goal = None
            return [Event(now_s, EventKind.GOAL_REACHED, self.root), *h.follow_leader(False, now_s)]
        return []

    # -- commands ---------------------------------------------------------------------------

    def _commands(self, views: tuple[RoverView, ...], now_s: float) -> tuple[VelocityCommand, ...]:
        """`_command` for every commanded rover, with its common cases -- a rover that holds
        still, or one driving toward a target it senses with no obstacle in the way and
        nobody leading -- taken here in one loop (1000 rovers a tick): a stop is the rover's
        one stop value, kept across ticks, and the drives are eq. (1) as `velocity` gives it
        without sectors, built a column at a time; any other case goes to `_command`
        (tests/core/test_commands.py holds the two equal)."""
        if self._leading:
            return tuple(self._command(v, now_s) for v in views if _commanded(v.state))
        latest = self._latest
        telemetry, scan_yaw, obstacles, advice = (
            latest.telemetry,
            latest.scan_yaws,
            latest.obstacles,
            latest.advice,
        )
        cfg = self.config.control
        top, cos, sin = cfg.max_speed_m_s, math.cos, math.sin
        seen, command, stops = self._seen, self._command, self._stops
        out: list[VelocityCommand] = []
        driven: list[int] = []  # where in `out` each drive goes, its rover and velocity
        rovers: list[RoverId] = []
        vxs: list[float] = []
        vys: list[float] = []
        for view in views:
            state, rover, target = view.state, view.rover_id, view.target_id
            if state in _HELD:
                out.append(stops.get(rover) or self._stop(rover))
                continue
            if state is not _MOVING or rover in obstacles or rover in advice:
                if _commanded(state):
                    out.append(command(view, now_s))
                continue
            obs = None if target is None else seen(rover, target)
            if obs is None or target is None:
                out.append(stops.get(rover) or self._stop(rover))
                continue
            tel = telemetry.get(rover)
            bearing = correct_bearing(
                obs.bearing_rad, scan_yaw.get(rover, target), tel.yaw_rad if tel else None
            )
            speed = min(max(speed_toward(obs.range_m, obs.rssi_dbm, cfg), 0.0), top)
            driven.append(len(out))
            out.append(_NO_COMMAND)
            rovers.append(rover)
            vxs.append(speed * cos(bearing))
            vys.append(speed * sin(bearing))
        made = build_many(VelocityCommand, rovers, vxs, vys, [False] * len(rovers))
        for i, cmd in zip(driven, made, strict=True):
            out[i] = cmd
        return tuple(out)

    def _stop(self, rover: RoverId) -> VelocityCommand:
        """`stop(rover)`, made once per rover and kept (a value: a tick holds most rovers)."""
        cmd = self._stops[rover] = stop(rover)
        return cmd

    def _command(self, view: RoverView, now_s: float) -> VelocityCommand:
        rover = view.rover_id
        if view.state is RoverState.ROOT:
            if self.goal is not None and self.goal.last_t_s is not None:
                tel = self._latest.telemetry.get(rover)
                return self.goal.command(rover, tel.yaw_rad if tel else None)
            return stop(rover)
        target = view.target_id
        leading = self._leading  # (empty unless early departure is enabled)
        pace = self._pace(rover) if leading and view.state is RoverState.WAITING else None
        # on its way to (or merged beside) a parent that sets off early: keeps up with it
        lead = (
            self._pace(target)
            if leading and view.state in _WITH_LEADER and target is not None
            else None
        )
        if (view.state not in DRIVEN and pace is None and lead is None) or target is None:
            return stop(rover)
        obs = self._seen(rover, target)
        if obs is None or (view.state is RoverState.FOLLOWING and self._met(rover, target)):
            return stop(rover)
        tel = self._latest.telemetry.get(rover)
        bearing = correct_bearing(
            obs.bearing_rad,
            self._latest.scan_yaws.get(rover, target),
            tel.yaw_rad if tel else None,
        )
        cfg = self.config.control
        scan = self._latest.obstacles.get(rover)
        fresh = scan is not None and now_s - scan.t_s <= self.config.topology.stale_s
        sectors = scan.sectors if scan is not None and fresh else ()
        speed = speed_toward(obs.range_m, obs.rssi_dbm, cfg)
        if pace is not None:
            speed = min(speed, pace)
        elif lead is not None:
            speed = min(speed + lead, cfg.max_speed_m_s)
        detour = None if sectors else self._advised_detour(rover, now_s)
        if detour is not None:
            cmd = velocity(rover, detour, speed, cfg)
            return VelocityCommand(rover, cmd.vx_m_s, cmd.vy_m_s, avoiding_obstacle=True)
        return velocity(rover, bearing, speed, cfg, sectors, obs.range_m)

    def _advised_detour(self, rover: RoverId, now_s: float) -> float | None:
        """The companion's safe bearing, while its fresh advice says the way is blocked."""
        advice = self._latest.advice.get(rover)
        if advice is None or advice.safe or now_s - advice.t_s > self.config.topology.stale_s:
            return None
        return advice.safe_bearing_rad

    def _lead(self, h: Hierarchy, now_s: float) -> None:
        enabled = self.config.early_departure.enabled
        self._leading = h.leading(now_s, self._near) if enabled else {}

    def _pace(self, rover: RoverId) -> float | None:
        """An early departure's speed (see EarlyDeparture); None if it does not lead."""
        children = self._leading.get(rover)
        if not children:
            return None
        speeds = []
        for child in children:
            tel = self._latest.telemetry.get(child)
            speeds.append(tel.ground_speed_m_s if tel is not None else 0.0)
        cfg = self.config.early_departure
        if any(self._within(rover, c, cfg.hold_range_m, cfg.hold_rssi_dbm) for c in children):
            return 0.0
        # a child steering round an obstacle is not closing in: wait for it
        recent = self._now - self.config.faults.still_window_s
        if any(self._avoided_t_s.get(c, -math.inf) >= recent for c in children):
            return 0.0
        top = cfg.speed_fraction * self.config.control.max_speed_m_s
        return min(top, cfg.pace_fraction * min(speeds))

    # -- predicates handed to the hierarchy ---------------------------------------------------

    def _read_targets(self, h: Hierarchy) -> None:
        """What each rover senses of its target, read at once into this step's memo: the
        pairs the encounters, the fault check and the commands ask first (a thousand a tick
        at 1000 rovers; `Topology.sensed_many` equals `sensed` pair by pair)."""
        rovers, targets = h.targeting()
        if rovers:
            got = self.topology.sensed_many(rovers, targets, self._now)
            self._sight.update(zip(zip(rovers, targets, strict=True), got, strict=True))

    def _seen(self, a: RoverId, b: RoverId) -> Neighbour | None:
        """`Topology.sensed(a, b)` at this step's time, read once a step."""
        got = self._sight.get((a, b), _UNREAD)
        if got is _UNREAD:
            got = self._sight[(a, b)] = self.topology.sensed(a, b, self._now)
        return got

    def _senses(self, a: RoverId, b: RoverId) -> bool:
        return self._seen(a, b) is not None

    def _near(self, a: RoverId, b: RoverId) -> bool:
        """Close enough for an early departure, from either end's sensing."""
        cfg = self.config.early_departure
        return self._within(a, b, cfg.near_range_m, cfg.near_rssi_dbm)

    def _within(self, a: RoverId, b: RoverId, range_m: float, rssi_dbm: float) -> bool:
        obs = self._seen(a, b) or self._seen(b, a)
        if obs is None:
            return False
        if obs.range_m is not None:
            return obs.range_m <= range_m
        return obs.rssi_dbm >= rssi_dbm

    def _met(self, a: RoverId, b: RoverId) -> bool:
        return self.encounters.met(a, b, self._seen)

    @property
    def _now(self) -> float:
        return self.topology.now_s


def _commanded(state: RoverState) -> bool:
    return state not in (RoverState.FAULTY, RoverState.LOST, RoverState.IDLE)


def _topology_events(change: TopologyChange, now_s: float) -> list[Event]:
    events = [Event(now_s, EventKind.ROVER_JOINED, r) for r in change.joined]
    events += [Event(now_s, EventKind.ROVER_LOST, r, detail="silent") for r in change.lost]
    events += [Event(now_s, EventKind.EDGE_UP, a, b) for a, b in change.edges_up]
    events += [Event(now_s, EventKind.EDGE_DOWN, a, b) for a, b in change.edges_down]
    return events
