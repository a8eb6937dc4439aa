"""Plain values (SI units) that the dialect messages carry.

Why this exists: the core, the companion and the simulator exchange these frozen dataclasses,
never pymavlink objects; the (en|de)coders of this package are the only code that knows the
wire layout. The core maps them to its own model, so nothing here imports gcs_rv.core.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class NeighbourEntry:
    """One neighbour as a rover senses it.

    bearing_rad is relative to the sensing rover's forward axis, clockwise positive, in
    (-pi, pi]; range_m is None when unknown; quality is a confidence in [0, 1].
    """

    system_id: int
    bearing_rad: float
    rssi_dbm: float
    range_m: float | None
    quality: float


@dataclass(frozen=True, slots=True)
class NeighbourList:
    """A rover's complete neighbour list; t_s is the sender's monotonic clock at the scan.

    yaw_rad is the rover's own heading (clockwise from north) when the scan was taken, None
    when unknown: with its current heading it corrects the bearings for its turn since.
    """

    rover_id: int
    t_s: float
    list_seq: int
    neighbours: tuple[NeighbourEntry, ...]
    yaw_rad: float | None = None


@dataclass(frozen=True, slots=True)
class ObstacleState:
    """A rover's obstacle sensing: is the way toward its target free, else where to drive.

    Bearings are relative to the rover's forward axis, clockwise positive, in (-pi, pi];
    nearest_m and nearest_bearing_rad are None when no obstacle is sensed.
    """

    rover_id: int
    t_s: float
    safe: bool
    safe_bearing_rad: float
    nearest_m: float | None
    nearest_bearing_rad: float | None


@dataclass(frozen=True, slots=True)
class LinkStateEdge:
    """An edge of an origin rover: the neighbour at its far end and its weight (cost)."""

    neighbour_id: int
    weight: float


@dataclass(frozen=True, slots=True)
class LinkStateAdvert:
    """An origin's link-state advertisement (Algorithm 2 as link-state flooding)."""

    origin: int
    seq: int
    age_s: float
    edges: tuple[LinkStateEdge, ...]


class RendezvousState(enum.IntEnum):
    """Mirrors the XML enum GCSRV_RENDEZVOUS_STATE (a test checks they agree)."""

    IDLE = 0
    LEADER = 1
    TRACKING = 2
    WAITING = 3
    MET = 4
    FAULTY = 5
    LOST = 6
    ARRIVED = 7
    FOLLOWING = 8
    UNREACHABLE = 9


@dataclass(frozen=True, slots=True)
class RendezvousStatus:
    """A rover's role: its state, whom it tracks, its tree parent and the leader.

    target_id, parent_id and leader_id are None where the wire says 0 (none); depth is the
    number of hops to the leader, None when unknown.
    """

    rover_id: int
    t_s: float
    state: RendezvousState
    target_id: int | None
    parent_id: int | None
    leader_id: int | None
    depth: int | None
