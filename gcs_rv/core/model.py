"""Plain values that flow into and out of the rendezvous core.

Everything is SI (m, s, rad, m/s, dBm) with the unit in the name. Bearings are relative to
the rover's own forward axis, clockwise positive, in (-pi, pi] -- the sense of MAVLink's body
frame (x forward, y right), so a body-frame velocity toward bearing b is (v cos b, v sin b).
A rover is its MAVLink system id. Nothing here is a position: the core is coordinate-free.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

RoverId = int


def wrap_rad(angle_rad: float) -> float:
    """The same angle in (-pi, pi]."""
    wrapped = math.remainder(angle_rad, math.tau)
    return math.pi if wrapped == -math.pi else wrapped


@dataclass(frozen=True, slots=True)
class Neighbour:
    """What one rover senses of another in one scan."""

    rover_id: RoverId
    bearing_rad: float
    rssi_dbm: float
    range_m: float | None = None
    quality: float = 1.0


@dataclass(frozen=True, slots=True)
class NeighbourReport:
    """One rover's whole neighbour list, as measured at `t_s`.

    `yaw_rad` is the rover's own heading when the scan was taken (orientation, from its own
    ATTITUDE, not a position); with the current yaw it corrects a stale bearing for the turn
    the rover made since (the paper's R(theta_i) in eq. 1).
    """

    rover_id: RoverId
    t_s: float
    neighbours: tuple[Neighbour, ...]
    yaw_rad: float | None = None


class ReportColumns(NamedTuple):
    """A `NeighbourReport` as columns: entry i of each sequence is one neighbour (a range None
    where unknown). What the station hands the core for every list it receives, with no
    `Neighbour` built per entry (a named tuple: one is built for every list). The sequences
    are kept as they are, not copied: they must not change afterwards."""

    rover_id: RoverId
    t_s: float
    rover_ids: Sequence[RoverId]
    bearings_rad: Sequence[float]
    rssis_dbm: Sequence[float]
    ranges_m: Sequence[float | None]
    qualities: Sequence[float]
    yaw_rad: float | None = None

    @classmethod
    def of(cls, report: NeighbourReport) -> ReportColumns:
        n = report.neighbours
        return cls(
            report.rover_id,
            report.t_s,
            tuple(x.rover_id for x in n),
            tuple(x.bearing_rad for x in n),
            tuple(x.rssi_dbm for x in n),
            tuple(x.range_m for x in n),
            tuple(x.quality for x in n),
            report.yaw_rad,
        )

    def report(self) -> NeighbourReport:
        """The same list as a `NeighbourReport` (one `Neighbour` per entry)."""
        neighbours = tuple(
            map(
                Neighbour,
                self.rover_ids,
                self.bearings_rad,
                self.rssis_dbm,
                self.ranges_m,
                self.qualities,
            )
        )
        return NeighbourReport(self.rover_id, self.t_s, neighbours, self.yaw_rad)


@dataclass(frozen=True, slots=True)
class Telemetry:
    """A rover's own state as its autopilot reports it (no position)."""

    rover_id: RoverId
    t_s: float
    ground_speed_m_s: float
    yaw_rad: float | None = None


@dataclass(frozen=True, slots=True)
class ObstacleScan:
    """Per-sector obstacle distances over the rover's front, as the sonar ring sees them.

    `sectors` holds (bearing_rad, distance_m) pairs, bearings in the body frame.
    """

    rover_id: RoverId
    t_s: float
    sectors: tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class ObstacleAdvice:
    """The companion's own reading of eqs. (8)-(10) for its current target.

    `safe` is False when an obstacle is in the way toward the target; then the rover drives
    toward `safe_bearing_rad` (body frame) instead.
    """

    rover_id: RoverId
    t_s: float
    safe: bool
    safe_bearing_rad: float


@dataclass(frozen=True, slots=True)
class VelocityCommand:
    """A body-frame velocity setpoint (x forward, y right)."""

    rover_id: RoverId
    vx_m_s: float
    vy_m_s: float
    avoiding_obstacle: bool = False

    @property
    def speed_m_s(self) -> float:
        return math.hypot(self.vx_m_s, self.vy_m_s)

    @property
    def heading_rad(self) -> float:
        return math.atan2(self.vy_m_s, self.vx_m_s)


class RoverState(enum.StrEnum):
    """A rover's role in the hierarchy (Algorithm 1)."""

    IDLE = "idle"  # before the rendezvous starts
    ROOT = "root"  # the leader D: holds still (or drives to the goal after gathering)
    MOVING = "moving"  # driving toward its current target
    WAITING = "waiting"  # has children that have not met it yet: holds still
    MERGED = "merged"  # has met its target, which still waits: holds still beside it
    ARRIVED = "arrived"  # has met D
    FOLLOWING = "following"  # tracks a rover that drives on without waiting for it: D on its
    # way to a goal, or the rover it merged with while it cannot sense that one's target yet
    UNREACHABLE = "unreachable"  # not connected to D in G: held, never driven
    FAULTY = "faulty"  # excluded after a mobility fault
    LOST = "lost"  # silent: left G


# A rover that has met the leader, or follows it (as a summary reads a final state's value)
DONE_STATES = frozenset({RoverState.ARRIVED.value, RoverState.FOLLOWING.value})


def left_behind(rovers: Mapping[str, Mapping[str, Any]]) -> list[int]:
    """The rovers of a run summary's table whose last state is UNREACHABLE: cut off from the
    tree while still talking, held for longer than the hierarchy waits (`hold_s`), and then
    no longer counted, so a gathering was declared without them."""
    return sorted(
        int(rover)
        for rover, row in rovers.items()
        if row["states"] and row["states"][-1] == RoverState.UNREACHABLE.value
    )


def run_outcome(outcome: str, rovers: Mapping[str, Mapping[str, Any]]) -> str:
    """`outcome` as the summary gives it: "partial" for a gathering that left rovers behind
    (what the operator must not read as "gathered": one of theirs is out there, alone)."""
    return "partial" if outcome == "gathered" and left_behind(rovers) else outcome


class EventKind(enum.StrEnum):
    EDGE_UP = "edge_up"
    EDGE_DOWN = "edge_down"
    ROVER_JOINED = "rover_joined"
    ROVER_LOST = "rover_lost"
    TREE_REBUILT = "tree_rebuilt"
    RETARGETED = "retargeted"
    STATE_CHANGED = "state_changed"
    ENCOUNTER = "encounter"
    FAULT = "fault"
    ROOT_CHANGED = "root_changed"
    GATHERED = "gathered"
    GOAL_STARTED = "goal_started"
    GOAL_REACHED = "goal_reached"
    LEADER_LOST = "leader_lost"  # the root left G mid-run: nobody has a rendezvous point


@dataclass(frozen=True, slots=True)
class Event:
    """Something the operator and the log should know, with the reason in words."""

    t_s: float
    kind: EventKind
    rover_id: RoverId | None = None
    other_id: RoverId | None = None
    detail: str = ""


@dataclass(frozen=True, slots=True)
class Goal:
    """Where the leader drives the gathered group: a heading and a distance.

    `heading_rad` is in the leader's own yaw frame (the frame of ATTITUDE.yaw) when its yaw is
    known, else relative to its forward axis when the goal starts. Distance is measured by
    integrating the leader's own ground speed: no position is used.
    """

    heading_rad: float
    distance_m: float
    speed_m_s: float


@dataclass(frozen=True, slots=True)
class RoverView:
    """One rover's place in the plan after a step (what a display or log shows)."""

    rover_id: RoverId
    state: RoverState
    target_id: RoverId | None
    parent_id: RoverId | None
    children: tuple[RoverId, ...] = field(default=())
