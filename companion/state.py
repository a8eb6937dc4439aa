"""What one companion knows right now, as one frozen value (for tests, logs and a display).

Why this exists: the service's moving parts (tracker, flooder, links) are mutable and owned
by its tasks; a snapshot is what others may look at without reaching into them.
"""

from __future__ import annotations

from dataclasses import dataclass

from companion.neighbours import NeighbourView
from gcs_rv.protocol import ObstacleState


@dataclass(frozen=True, slots=True)
class CompanionState:
    rover_id: int
    t_s: float
    sweeps: int
    lists_sent: int
    yaw_rad: float | None
    neighbours: tuple[NeighbourView, ...]  # every neighbour tracked, any detection state
    encountered: frozenset[int]  # neighbours met (range <= epsilon, else RSSI >= threshold)
    target_id: int | None  # from the station's GCSRV_RENDEZVOUS_STATUS
    obstacle: ObstacleState | None
    graph_nodes: frozenset[int]  # Algorithm 2: the rovers this companion knows of
    graph_edges: frozenset[tuple[int, int]]  # (a, b), a < b: both list each other
    flood_round: int  # index of the latest round run (round k runs at k * period)
    own_changed_round: int | None  # the round this companion's own neighbour set last changed
    graph_changed_round: int | None  # the round in which its graph last changed
    gcs_open: bool
    autopilot_heard: bool

    @property
    def up(self) -> frozenset[int]:
        """The neighbours listed (and flooded): detection up."""
        return frozenset(v.system_id for v in self.neighbours if v.detection == "up")
