"""The sample values whose wire bytes test_wire_format.py pins (shared with the link tests)."""

from __future__ import annotations

import math

from gcs_rv.protocol import (
    LinkStateAdvert,
    LinkStateEdge,
    NeighbourEntry,
    ObstacleState,
    RendezvousState,
    RendezvousStatus,
)

ROVER = 7
COMPANION = 191

THREE_NEIGHBOURS = (
    NeighbourEntry(
        system_id=3, bearing_rad=math.radians(45.0), rssi_dbm=-61.5, range_m=12.34, quality=0.9
    ),
    NeighbourEntry(
        system_id=12, bearing_rad=math.radians(-170.25), rssi_dbm=-79.99, range_m=None, quality=0.25
    ),
    NeighbourEntry(system_id=250, bearing_rad=math.pi, rssi_dbm=-22.0, range_m=0.0, quality=1.0),
)


def hundred_neighbours() -> tuple[NeighbourEntry, ...]:
    """100 distinct neighbours: every field varies, every fourth range is unknown."""
    return tuple(
        NeighbourEntry(
            system_id=i + 1,
            bearing_rad=math.radians(-178.2 + 3.6 * i),
            rssi_dbm=-30.0 - 0.5 * i,
            range_m=None if i % 4 == 0 else 0.5 + 0.37 * i,
            quality=(i % 101) / 100.0,
        )
        for i in range(100)
    )


OBSTACLE = ObstacleState(
    rover_id=ROVER,
    t_s=12.5,
    safe=False,
    safe_bearing_rad=math.radians(-30.0),
    nearest_m=0.85,
    nearest_bearing_rad=math.radians(10.0),
)
OBSTACLE_CLEAR = ObstacleState(
    rover_id=ROVER,
    t_s=13.0,
    safe=True,
    safe_bearing_rad=0.0,
    nearest_m=None,
    nearest_bearing_rad=None,
)


def link_state(edges: int) -> LinkStateAdvert:
    return LinkStateAdvert(
        origin=ROVER,
        seq=70000,
        age_s=1.5,
        edges=tuple(
            LinkStateEdge(neighbour_id=1 + i % 250, weight=0.25 * (i + 1)) for i in range(edges)
        ),
    )


RENDEZVOUS = RendezvousStatus(
    rover_id=ROVER,
    t_s=99.0,
    state=RendezvousState.TRACKING,
    target_id=3,
    parent_id=3,
    leader_id=1,
    depth=2,
)
RENDEZVOUS_LEADER = RendezvousStatus(
    rover_id=1,
    t_s=0.0,
    state=RendezvousState.LEADER,
    target_id=None,
    parent_id=None,
    leader_id=1,
    depth=0,
)
